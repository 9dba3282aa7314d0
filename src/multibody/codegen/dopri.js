// multibody: the linear solve M w = f and an adaptive Dormand-Prince 5(4) integrator with
// dense output, in JavaScript, for the viewer page that re-simulates in the browser.
//
// The same algorithms as the compiled engine: Cholesky when the mass matrix is
// symmetric, else (or when a pivot is not positive) LU with partial pivoting
// (codegen/solve.c); Dormand-Prince 5(4) with the initial step of Hairer,
// Norsett & Wanner II.4, PI step-size control and the order-4 continuous
// extension (method 0 of integrators/dopri.c). Every accepted step keeps its
// dense-output coefficients, so the state is known at any time of the span.
//
// No imports, no globals but `multibodyRuntime`; plain numbers and Float64Arrays.
/* eslint-disable no-var */
var multibodyRuntime = (function () {
  'use strict';

  // Right-hand side of a generated model (js_printer.model_source):
  // rhs.setParameters(p, r) once per run, then rhs.eval(t, x, xdot) -> true if finite.
  function makeRhs(model) {
    const { NX, NQ, NU, NM, SYMMETRIC } = model;
    const kin = new Float64Array(Math.max(NQ, 1));
    const M = new Float64Array(Math.max(NM * NM, 1));
    const f = new Float64Array(Math.max(NM, 1));
    const A = new Float64Array(Math.max(NM * NM, 1));
    const piv = new Int32Array(Math.max(NM, 1));
    const k = new Float64Array(Math.max(model.NK, 1));
    let p = new Float64Array(model.NP), r = new Float64Array(model.NR);
    let evaluations = 0;

    function cholesky() {            // A = L (lower, row-major) from M's lower triangle
      const n = NM;
      for (let j = 0; j < n; j++) {
        let d = M[j * n + j];
        for (let q = 0; q < j; q++) d -= A[j * n + q] * A[j * n + q];
        if (!(d > 0) || !Number.isFinite(d)) return false;
        d = Math.sqrt(d);
        A[j * n + j] = d;
        const inv = 1 / d;
        for (let i = j + 1; i < n; i++) {
          let s = M[i * n + j];
          for (let q = 0; q < j; q++) s -= A[i * n + q] * A[j * n + q];
          A[i * n + j] = s * inv;
        }
      }
      return true;
    }
    function lu() {                  // A = LU of M in place, partial pivoting
      const n = NM;
      if (SYMMETRIC) {               // mirror the lower triangle first
        for (let i = 0; i < n; i++) for (let j = i + 1; j < n; j++) M[i * n + j] = M[j * n + i];
      }
      A.set(M.subarray(0, n * n));
      for (let c = 0; c < n; c++) {
        let pr = c, big = Math.abs(A[c * n + c]);
        for (let i = c + 1; i < n; i++) {
          const v = Math.abs(A[i * n + c]);
          if (v > big) { big = v; pr = i; }
        }
        if (!(big > 0) || !Number.isFinite(big)) return false;
        piv[c] = pr;
        if (pr !== c) {
          for (let j = 0; j < n; j++) {
            const tmp = A[c * n + j]; A[c * n + j] = A[pr * n + j]; A[pr * n + j] = tmp;
          }
        }
        const inv = 1 / A[c * n + c];
        for (let i = c + 1; i < n; i++) {
          const lik = A[i * n + c] * inv;
          A[i * n + c] = lik;
          if (lik !== 0) for (let j = c + 1; j < n; j++) A[i * n + j] -= lik * A[c * n + j];
        }
      }
      return true;
    }
    function solveCholesky(b) {
      const n = NM;
      for (let i = 0; i < n; i++) {
        let s = b[i];
        for (let q = 0; q < i; q++) s -= A[i * n + q] * b[q];
        b[i] = s / A[i * n + i];
      }
      for (let i = n - 1; i >= 0; i--) {
        let s = b[i];
        for (let q = i + 1; q < n; q++) s -= A[q * n + i] * b[q];
        b[i] = s / A[i * n + i];
      }
    }
    function solveLU(b) {
      const n = NM;
      for (let c = 0; c < n; c++) {
        const pr = piv[c];
        if (pr !== c) { const tmp = b[c]; b[c] = b[pr]; b[pr] = tmp; }
      }
      for (let i = 0; i < n; i++) {
        let s = b[i];
        for (let q = 0; q < i; q++) s -= A[i * n + q] * b[q];
        b[i] = s;
      }
      for (let i = n - 1; i >= 0; i--) {
        let s = b[i];
        for (let q = i + 1; q < n; q++) s -= A[i * n + q] * b[q];
        b[i] = s / A[i * n + i];
      }
    }

    return {
      NX,
      setParameters(pValues, rValues) {
        p = Float64Array.from(pValues);
        r = Float64Array.from(rValues);
        model.constants(p, k);
      },
      evaluations: () => evaluations,
      resetCount() { evaluations = 0; },
      // dx/dt at (t, x) into xdot; false if M is singular or a value is not finite.
      eval(t, x, xdot) {
        evaluations++;
        model.evaluate(t, x, p, k, r, kin, M, f);
        if (NM > 0) {
          if (SYMMETRIC && cholesky()) solveCholesky(f);
          else if (lu()) solveLU(f);
          else return false;
        }
        for (let i = 0; i < NQ; i++) xdot[i] = kin[i];
        for (let i = 0; i < NU; i++) xdot[NQ + i] = f[i];
        for (let i = 0; i < NX; i++) if (!Number.isFinite(xdot[i])) return false;
        return true;
      },
    };
  }

  // ---- Dormand-Prince 5(4) ------------------------------------------------------------
  const C = [0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1, 1];
  const Acoef = [
    [],
    [1 / 5],
    [3 / 40, 9 / 40],
    [44 / 45, -56 / 15, 32 / 9],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
    [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
  ];
  const E = [35 / 384 - 5179 / 57600, 0, 500 / 1113 - 7571 / 16695, 125 / 192 - 393 / 640,
    -2187 / 6784 + 92097 / 339200, 11 / 84 - 187 / 2100, -1 / 40];
  const D = [-12715105075 / 11282082432, 0, 87487479700 / 32700410799,
    -10690763975 / 1880347072, 701980252875 / 199316789632, -1453857185 / 822651844,
    69997945 / 29380423];
  const EPS = 2.220446049250313e-16, TINY = 2.2250738585072014e-308;

  // Dense output of a run: per accepted step its start t, its h and the 5 vectors
  // y, dy, bs, r4, r5 of the continuous extension (dopri.c dp5_dense_prepare).
  class DenseTrajectory {
    constructor(n, t0, x0) {
      this.n = n; this.count = 0; this.t0 = t0; this.t1 = t0;
      this.x0 = Float64Array.from(x0);
      this.starts = new Float64Array(256); this.steps = new Float64Array(256);
      this.data = new Float64Array(256 * 5 * n);
    }
    push(t, h, y, dy, bs, r4, r5) {
      const n = this.n;
      if (this.count === this.starts.length) {
        const grow = (a) => { const b = new Float64Array(a.length * 2); b.set(a); return b; };
        this.starts = grow(this.starts); this.steps = grow(this.steps); this.data = grow(this.data);
      }
      const i = this.count++, base = i * 5 * n;
      this.starts[i] = t; this.steps[i] = h;
      this.data.set(y, base); this.data.set(dy, base + n); this.data.set(bs, base + 2 * n);
      this.data.set(r4, base + 3 * n); this.data.set(r5, base + 4 * n);
      this.t1 = t + h;
    }
    // The state at time t (clamped to the span) into out.
    stateAt(t, out) {
      const n = this.n;
      if (this.count === 0 || t <= this.t0) { out.set(this.x0); return out; }
      let lo = 0, hi = this.count - 1;
      while (lo < hi) {                      // the last step starting at or before t
        const mid = (lo + hi + 1) >> 1;
        if (this.starts[mid] <= t) lo = mid; else hi = mid - 1;
      }
      const h = this.steps[lo];
      const th = Math.min(1, (t - this.starts[lo]) / h), th1 = 1 - th;
      const d = this.data, base = lo * 5 * n;
      for (let i = 0; i < n; i++) {
        out[i] = d[base + i] + th * (d[base + n + i] + th1 * (d[base + 2 * n + i]
          + th * (d[base + 3 * n + i] + th1 * d[base + 4 * n + i])));
      }
      return out;
    }
  }

  // An integration from t0 to tEnd that can run in slices: advance(deadline) takes steps
  // until tEnd, a failure or performance.now() passes deadline. status: 'running', 'done',
  // 'stopped' (by options.onStep) or 'failed' (then message and time say why and when).
  class Dopri5 {
    constructor(rhs, t0, tEnd, x0, options) {
      const n = x0.length;
      this.rhs = rhs; this.n = n; this.t = t0; this.tEnd = tEnd;
      this.rtol = options.rtol; this.atol = options.atol;
      this.maxStep = options.maxStep || Infinity;
      this.maxSteps = options.maxSteps || 5e6;
      this.onStep = options.onStep;      // (t0, t1) after a step; true: stop ('stopped')
      this.y = Float64Array.from(x0); this.y1 = new Float64Array(n);
      this.ytmp = new Float64Array(n);
      this.k = []; for (let s = 0; s < 7; s++) this.k.push(new Float64Array(n));
      this.dy = new Float64Array(n); this.bs = new Float64Array(n);
      this.r4 = new Float64Array(n); this.r5 = new Float64Array(n);
      this.trajectory = new DenseTrajectory(n, t0, x0);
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
    scale(i, a, b) { return this.atol + this.rtol * Math.max(Math.abs(a), Math.abs(b)); }
    initialStep() {
      const { n, y, rtol, atol } = this, f0 = this.k[0];
      let d0 = 0, d1 = 0;
      for (let i = 0; i < n; i++) {
        const sc = atol + rtol * Math.abs(y[i]);
        d0 += (y[i] / sc) ** 2; d1 += (f0[i] / sc) ** 2;
      }
      d0 = Math.sqrt(d0 / n); d1 = Math.sqrt(d1 / n);
      let h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
      h0 = Math.min(h0, this.maxStep, this.tEnd - this.t);
      const f1 = this.k[1];
      for (let i = 0; i < n; i++) this.ytmp[i] = y[i] + h0 * f0[i];
      let d2 = 1e300;
      if (this.rhs.eval(this.t + h0, this.ytmp, f1)) {
        d2 = 0;
        for (let i = 0; i < n; i++) {
          const sc = atol + rtol * Math.abs(y[i]);
          d2 += ((f1[i] - f0[i]) / sc) ** 2;
        }
        d2 = Math.sqrt(d2 / n) / h0;
      }
      const dmax = Math.max(d1, d2);
      const h1 = dmax <= 1e-15 ? Math.max(1e-6, h0 * 1e-3) : Math.pow(0.01 / dmax, 1 / 6);
      return Math.min(100 * h0, h1, this.maxStep, this.tEnd - this.t);
    }
    // One attempted step of size h: fills y1 and k[1..6]; the error norm (Infinity if a
    // stage was not finite).
    attempt(h) {
      const { n, y, ytmp, k, t } = this;
      for (let s = 1; s < 7; s++) {
        const a = Acoef[s];
        for (let i = 0; i < n; i++) {
          let acc = 0;
          for (let j = 0; j < s; j++) acc += a[j] * k[j][i];
          ytmp[i] = y[i] + h * acc;
        }
        if (!this.rhs.eval(t + C[s] * h, ytmp, k[s])) return Infinity;
        if (s === 6) this.y1.set(ytmp);
      }
      let sum = 0;
      for (let i = 0; i < n; i++) {
        if (!Number.isFinite(this.y1[i])) return Infinity;
        let acc = 0;
        for (let j = 0; j < 7; j++) acc += E[j] * k[j][i];
        const e = h * acc / (this.atol + this.rtol * Math.max(Math.abs(y[i]), Math.abs(this.y1[i])));
        sum += e * e;
      }
      return Math.sqrt(sum / n);
    }
    advance(deadline) {
      const alpha = 0.2 - 0.04 * 0.75, beta = 0.04, facMin = 0.2, facMax = 10, safe = 0.9;
      const { n } = this;
      let counter = 0;
      while (this.status === 'running') {
        if ((++counter & 63) === 0 && performance.now() > deadline) return this.status;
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
        const err = this.attempt(h);
        this.steps++;
        if (!(err <= 1)) {
          this.rejected++;
          this.lastNonfinite = !Number.isFinite(err);
          const fac = Number.isFinite(err) ? Math.max(facMin, safe * Math.pow(err, -alpha)) : facMin;
          this.h = h * Math.min(fac, 1);
          this.lastRejected = true;
          continue;
        }
        const k = this.k, y = this.y, y1 = this.y1;
        for (let i = 0; i < n; i++) {          // dopri.c dp5_dense_prepare
          const dy = y1[i] - y[i];
          this.dy[i] = dy;
          this.bs[i] = h * k[0][i] - dy;
          this.r4[i] = dy - h * k[6][i] - this.bs[i];
          let acc = 0;
          for (let j = 0; j < 7; j++) acc += D[j] * k[j][i];
          this.r5[i] = h * acc;
        }
        this.trajectory.push(t, h, y, this.dy, this.bs, this.r4, this.r5);
        y.set(y1);
        k[0].set(k[6]);
        this.t = last ? tEnd : t + h;
        let fac = safe * Math.pow(err, -alpha) * Math.pow(this.errOld, beta);
        if (!(err > 0)) fac = facMax;
        fac = Math.min(facMax, Math.max(facMin, fac));
        if (this.lastRejected) fac = Math.min(fac, 1);
        this.h = Math.min(h * fac, this.maxStep);
        this.errOld = Math.max(err, 1e-4);
        this.lastRejected = false;
        this.lastNonfinite = false;
        if (this.onStep && this.onStep(t, this.t)) this.status = 'stopped';
        else if (last) this.status = 'done';
      }
      return this.status;
    }
  }

  function slopesOf(times, states, n, slopes) {
    const m = times.length;
    if (m < 2) return;
    const h = new Float64Array(m - 1);
    for (let i = 0; i < m - 1; i++) h[i] = times[i + 1] - times[i];
    const delta = (i, c) => (states[(i + 1) * n + c] - states[i * n + c]) / h[i];
    if (m === 2) {
      for (let c = 0; c < n; c++) slopes[c] = slopes[n + c] = delta(0, c);
      return;
    }
    if (m === 3) {                        // the parabola through the three points
      for (let c = 0; c < n; c++) {
        const d0 = delta(0, c), d1 = delta(1, c), a = (d1 - d0) / (h[0] + h[1]);
        slopes[c] = d0 - a * h[0];
        slopes[n + c] = d0 + a * h[0];
        slopes[2 * n + c] = d1 + a * h[1];
      }
      return;
    }
    // Tridiagonal system for the slopes: sub, diag, sup; rows 0 and m-1 not-a-knot.
    const sub = new Float64Array(m), diag = new Float64Array(m), sup = new Float64Array(m);
    diag[0] = h[1]; sup[0] = h[0] + h[1];
    for (let i = 1; i < m - 1; i++) {
      sub[i] = h[i]; diag[i] = 2 * (h[i - 1] + h[i]); sup[i] = h[i - 1];
    }
    sub[m - 1] = h[m - 2] + h[m - 3]; diag[m - 1] = h[m - 3];
    // Thomas algorithm, factor once for all columns.
    const cp = new Float64Array(m), den = new Float64Array(m);
    den[0] = diag[0]; cp[0] = sup[0] / den[0];
    for (let i = 1; i < m; i++) {
      den[i] = diag[i] - sub[i] * cp[i - 1];
      cp[i] = sup[i] / den[i];
    }
    const rhs = new Float64Array(m);
    for (let c = 0; c < n; c++) {
      const s = h[0] + h[1], e = h[m - 2] + h[m - 3];
      rhs[0] = ((h[0] + 2 * s) * h[1] * delta(0, c) + h[0] * h[0] * delta(1, c)) / s;
      for (let i = 1; i < m - 1; i++) rhs[i] = 3 * (h[i] * delta(i - 1, c) + h[i - 1] * delta(i, c));
      rhs[m - 1] = (h[m - 2] * h[m - 2] * delta(m - 3, c)
        + (2 * e + h[m - 2]) * h[m - 3] * delta(m - 2, c)) / e;
      rhs[0] /= den[0];
      for (let i = 1; i < m; i++) rhs[i] = (rhs[i] - sub[i] * rhs[i - 1]) / den[i];
      for (let i = m - 2; i >= 0; i--) rhs[i] -= cp[i] * rhs[i + 1];
      for (let i = 0; i < m; i++) slopes[i * n + c] = rhs[i];
    }
  }

  // A not-a-knot cubic spline through (times, states) (as scipy's CubicSpline), for the
  // motion computed in Python: states row-major (times.length x n). A time twice (a jump:
  // before, after) starts a new spline (slopesOf above).
  class SplineTrajectory {
    constructor(times, states, n) {
      const m = times.length;
      this.n = n; this.times = times; this.states = states; this.t0 = times[0];
      this.t1 = times[m - 1];
      this.slopes = new Float64Array(m * n);
      for (let a = 0, b = 1; b <= m; b++) {
        if (b < m && times[b] > times[b - 1]) continue;
        slopesOf(times.subarray(a, b), states.subarray(a * n, b * n), n, this.slopes.subarray(a * n));
        a = b;
      }
    }
    stateAt(t, out) {
      const { n, times, states, slopes } = this, m = times.length;
      if (m === 1 || t <= times[0]) { for (let c = 0; c < n; c++) out[c] = states[c]; return out; }
      if (t >= times[m - 1]) {
        for (let c = 0; c < n; c++) out[c] = states[(m - 1) * n + c];
        return out;
      }
      let lo = 0, hi = m - 1;
      while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (times[mid] <= t) lo = mid; else hi = mid; }
      const h = times[lo + 1] - times[lo], s = (t - times[lo]) / h;
      const h00 = (1 + 2 * s) * (1 - s) * (1 - s), h10 = s * (1 - s) * (1 - s);
      const h01 = s * s * (3 - 2 * s), h11 = s * s * (s - 1);
      for (let c = 0; c < n; c++) {
        out[c] = h00 * states[lo * n + c] + h10 * h * slopes[lo * n + c]
          + h01 * states[(lo + 1) * n + c] + h11 * h * slopes[(lo + 1) * n + c];
      }
      return out;
    }
  }

  return { makeRhs, Dopri5, DenseTrajectory, SplineTrajectory };
})();
