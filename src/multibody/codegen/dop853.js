// multibody: the Dormand-Prince 8(5,3) integrator with its order-7 dense output, in
// JavaScript: the compiled engine's default method, for the live page.
//
// The loop of integrators/dopri.c for MB_DOP853, step for step: the initial step of
// Hairer, Norsett & Wanner II.4 for order 8; 12 stages; the 5th- and 3rd-order error
// estimates combined; step-size control with alpha = 1/8, no PI term, factors in
// [0.333, 6], safety 0.9, no growth right after a rejection; on a step that passes, f at
// its end, the 3 dense stages and the check of the interpolant's defect at theta = 0.8
// (the step is accepted only if that is within the tolerance too). The coefficients and
// the stage sums, term by term in the C order, come from multibodyDop853Tables
// (multibody.integrators.tableaux.dop853_js), defined before this file. The stiffness
// test of the C loop is not here: the page has no stiff method to switch to.
//
// Same interface as Dopri5 (see dopri.js): constructor(rhs, t0, tEnd, x0, options),
// advance(deadline), .trajectory (a Dop853Trajectory), .t, .y, and
// options.onStep(t0, t1).
/* eslint-disable no-var */
multibodyRuntime.Dop853 = (function () {
  'use strict';
  const T = multibodyDop853Tables, C = T.C;
  const { DenseTrajectory, EPS, TINY } = multibodyRuntime;

  // The dense output of DOP853: per step y, F0 .. F6 (dopri.c dp8_dense_prepare).
  class Dop853Trajectory extends DenseTrajectory {
    constructor(n, t0, x0) { super(n, t0, x0, 8); this.kind = 'dop853'; }
    stateAt(t, out) {                         // dopri.c dp8_dense_eval, the same nesting
      const n = this.n, lo = this.find(t);
      if (lo < 0) { out.set(this.x0); return out; }
      const th = Math.min(1, (t - this.starts[lo]) / this.steps[lo]), th1 = 1 - th;
      const d = this.data, base = lo * 8 * n;
      for (let i = 0; i < n; i++) {
        const b = base + n + i;
        let v = d[b + 6 * n];
        v = d[b + 5 * n] + th * v;
        v = d[b + 4 * n] + th1 * v;
        v = d[b + 3 * n] + th * v;
        v = d[b + 2 * n] + th1 * v;
        v = d[b + n] + th * v;
        v = d[b] + th1 * v;
        out[i] = d[base + i] + th * v;
      }
      return out;
    }
  }
  multibodyRuntime.Dop853Trajectory = Dop853Trajectory;

  class Dop853 {
    constructor(rhs, t0, tEnd, x0, options) {
      const n = x0.length;
      this.rhs = rhs; this.n = n; this.t = t0; this.tEnd = tEnd;
      this.rtol = options.rtol; this.atol = options.atol;
      this.maxStep = options.maxStep || Infinity;
      this.maxSteps = options.maxSteps || 5e6;
      this.onStep = options.onStep || null;
      this.y = Float64Array.from(x0); this.y1 = new Float64Array(n);
      this.ytmp = new Float64Array(n);
      this.a3 = new Float64Array(n); this.a5 = new Float64Array(n);
      this.k = []; for (let s = 0; s < 17; s++) this.k.push(new Float64Array(n));
      this.F = []; for (let r = 0; r < 7; r++) this.F.push(new Float64Array(n));
      this.trajectory = new Dop853Trajectory(n, t0, x0);
      this.steps = 0; this.rejected = 0; this.status = 'running';
      this.errOld = 1e-4; this.lastRejected = false; this.lastNonfinite = false;
      if (n === 0 || !(tEnd > t0)) { this.status = 'done'; return; }
      if (!rhs.eval(t0, this.y, this.k[0])) {
        this.fail('the state derivative is not finite at the start (or the mass matrix is singular)');
        return;
      }
      this.h = this.initialStep();
    }
    fail(message) { this.status = 'failed'; this.message = message; this.time = this.t; }
    initialStep() {                           // loop.c mb_initial_step, order 8
      const { n, y, rtol, atol } = this, f0 = this.k[0];
      let d0 = 0, d1 = 0;
      for (let i = 0; i < n; i++) {
        const sc = atol + rtol * Math.abs(y[i]);
        d0 += (y[i] / sc) * (y[i] / sc); d1 += (f0[i] / sc) * (f0[i] / sc);
      }
      d0 = Math.sqrt(d0 / n); d1 = Math.sqrt(d1 / n);
      let h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
      h0 = Math.min(h0, Math.min(this.maxStep, this.tEnd - this.t));
      const f1 = this.k[1];
      for (let i = 0; i < n; i++) this.ytmp[i] = y[i] + h0 * f0[i];
      let d2 = 1e300;
      if (this.rhs.eval(this.t + h0, this.ytmp, f1)) {
        d2 = 0;
        for (let i = 0; i < n; i++) {
          const sc = atol + rtol * Math.abs(y[i]), e = (f1[i] - f0[i]) / sc;
          d2 += e * e;
        }
        d2 = Math.sqrt(d2 / n) / h0;
      }
      const dmax = Math.max(d1, d2);
      const h1 = dmax <= 1e-15 ? Math.max(1e-6, h0 * 1e-3) : Math.pow(0.01 / dmax, 1 / 9);
      return Math.min(Math.min(100 * h0, h1), Math.min(this.maxStep, this.tEnd - this.t));
    }
    rms(v) {                                  // loop.c mb_rms_scaled over y and y1
      const { n, y, y1, rtol, atol } = this;
      let s = 0;
      for (let i = 0; i < n; i++) {
        const e = v[i] / (atol + rtol * Math.max(Math.abs(y[i]), Math.abs(y1[i])));
        s += e * e;
      }
      return Math.sqrt(s / (n > 0 ? n : 1));
    }
    // dopri.c dp8_step: y1 and the error norm (Infinity if a stage was not finite).
    attempt(h) {
      const { n, y, ytmp, k, t, rtol, atol, a3, a5, y1 } = this;
      for (let s = 1; s < 12; s++) {
        T.stage[s](k, ytmp, n, y, h);
        if (!this.rhs.eval(t + C[s] * h, ytmp, k[s])) return Infinity;
      }
      T.b(k, y1, n, y, h);
      T.e3(k, a3, n);
      T.e5(k, a5, n);
      let e5 = 0, e3 = 0;
      for (let i = 0; i < n; i++) {
        const sc = atol + rtol * Math.max(Math.abs(y[i]), Math.abs(y1[i]));
        e3 += (a3[i] / sc) * (a3[i] / sc);
        e5 += (a5[i] / sc) * (a5[i] / sc);
      }
      if (!Number.isFinite(e3) || !Number.isFinite(e5)) return Infinity;
      for (let i = 0; i < n; i++) if (!Number.isFinite(y1[i])) return Infinity;
      let den = e5 + 0.01 * e3;
      if (den <= 0) den = 1;
      return Math.abs(h) * e5 / Math.sqrt(den * n);
    }
    // dopri.c dp8_dense_prepare: needs k[12] = f(t + h, y1); false if a stage is not finite.
    dense(h) {
      const { n, y, y1, ytmp, k, t, F } = this;
      for (let s = 13; s < 16; s++) {
        T.stage[s](k, ytmp, n, y, h);
        if (!this.rhs.eval(t + C[s] * h, ytmp, k[s])) return false;
      }
      for (let r = 0; r < 4; r++) T.d[r](k, F[3 + r], n);
      const k0 = k[0], k12 = k[12];
      for (let i = 0; i < n; i++) {
        const dy = y1[i] - y[i];
        F[0][i] = dy;
        F[1][i] = h * k0[i] - dy;
        F[2][i] = 2.0 * dy - h * (k12[i] + k0[i]);
        for (let r = 3; r < 7; r++) F[r][i] *= h;
      }
      return true;
    }
    // dopri.c dp8_dense_defect: (h/3) |u' - f(t + theta h, u)|, scaled (Infinity: not finite).
    defect(h, theta) {
      const { n, y, F } = this, th = theta, th1 = 1 - theta;
      const u = this.ytmp, du = this.a3, fu = this.k[16];
      for (let i = 0; i < n; i++) {
        let v = F[6][i], dv = 0;
        dv = v + th * dv; v = F[5][i] + th * v;
        dv = -v + th1 * dv; v = F[4][i] + th1 * v;
        dv = v + th * dv; v = F[3][i] + th * v;
        dv = -v + th1 * dv; v = F[2][i] + th1 * v;
        dv = v + th * dv; v = F[1][i] + th * v;
        dv = -v + th1 * dv; v = F[0][i] + th1 * v;
        u[i] = y[i] + th * v;
        du[i] = (v + th * dv) / h;
      }
      if (!this.rhs.eval(this.t + th * h, u, fu)) return Infinity;
      for (let i = 0; i < n; i++) du[i] = (h / 3.0) * (du[i] - fu[i]);
      return this.rms(du);
    }
    advance(deadline) {
      const alpha = 1 / 8, facMin = 0.333, facMax = 6, safe = 0.9;
      const { n } = this;
      let counter = 0;
      while (this.status === 'running') {
        if ((++counter & 15) === 0 && performance.now() > deadline) return this.status;
        if (this.steps >= this.maxSteps) {
          this.fail(`more than ${this.maxSteps} steps were needed`); break;
        }
        let h = this.h;
        const t = this.t, tEnd = this.tEnd;
        if (h < 16 * EPS * Math.abs(t) || h < TINY) {
          this.fail(this.lastNonfinite
            ? 'the state derivative is not finite (or the mass matrix is singular)'
            : 'the step size became too small (step size underflow)');
          break;
        }
        const last = t + 1.01 * h >= tEnd && tEnd - t <= this.maxStep;
        if (last) h = tEnd - t;
        let err = this.attempt(h);
        this.steps++;
        const tNew = last ? tEnd : t + h;
        let nonfinite = false;
        if (err <= 1) {
          if (!this.rhs.eval(tNew, this.y1, this.k[12]) || !this.dense(h)) nonfinite = true;
          else {
            const defect = this.defect(h, 0.8);
            if (!Number.isFinite(defect)) nonfinite = true;
            else err = Math.max(err, defect);
          }
        }
        if (nonfinite) {                       // dopri.c reject_nonfinite
          this.rejected++;
          this.lastNonfinite = true; this.lastRejected = true;
          this.h = h * facMin;
          continue;
        }
        if (!(err <= 1)) {
          this.rejected++;
          this.lastNonfinite = !Number.isFinite(err);
          const fac = Number.isFinite(err) ? Math.max(facMin, safe * Math.pow(err, -alpha)) : facMin;
          this.h = h * Math.min(fac, 1);
          this.lastRejected = true;
          continue;
        }
        const F = this.F, y = this.y;
        this.trajectory.push(t, h, y, F[0], F[1], F[2], F[3], F[4], F[5], F[6]);
        y.set(this.y1);
        this.k[0].set(this.k[12]);
        this.t = tNew;
        let fac = safe * Math.pow(err, -alpha);   // * errOld^0: no PI term for DOP853
        if (!(err > 0)) fac = facMax;
        fac = Math.min(facMax, Math.max(facMin, fac));
        if (this.lastRejected) fac = Math.min(fac, 1);
        this.h = Math.min(h * fac, this.maxStep);
        this.errOld = Math.max(err, 1e-4);
        this.lastRejected = false;
        this.lastNonfinite = false;
        if (last) this.status = 'done';
        if (this.onStep && this.onStep(t, this.t) === true) this.status = 'stopped';
      }
      return this.status;
    }
  }
  return Dop853;
})();
