// multibody: runs that jump (events with resets, impacts, resting contact) in the live page,
// segment by segment, as integrators/hybrid.py does in Python.
//
// A segment is one run of the page's integrator in one mode (the set of contacts held).
// After each accepted step (options.onStep) the mode's event functions are checked at the
// step's end and at SAMPLES interior points of its dense output, with the rules of the C
// loop (integrators/loop.c mb_events_step): a sign change in the direction asked for, a
// function that starts at exactly 0 not reported until it leaves 0; the earliest crossing
// is located by Brent's method on the dense output. The segment ends there; the state is
// reset (the user's expressions), or the contacts are settled (contact/modes.py resolve:
// Newton's impulses, resting contact when impacts accumulate, release when the held force
// would pull), and the next segment starts from the new state with a new first step.
// The motion is the list of segments (SegmentedTrajectory): nothing is interpolated across
// a jump, and at a jump's time the state shown is the one after it.
//
// What it evaluates is generated from the same SymPy expressions as the C path
// (viz/live_hybrid.py): hybrid.models (a held mode's equations, a sliding contact's Coulomb
// friction in them), hybrid.events (each mode's event functions g(t, x, p, r, out): a free
// contact's impact, a held one's release, a sticking one's slip, a sliding one's stick) and
// hybrid.quantities (per contact, where spec.layout says: gap, normal speed, its Jacobian,
// bias, the speeds after a Newton and a plastic impulse, each followed by the impulse, the
// slip speed, the speeds with the point stopped; then the resets' values). After each
// settle a sticking contact whose friction cannot hold it slides (integrators/hybrid.py
// settle), and a segment's steps stay below a quarter of a bounce's flight (FLIGHT_STEPS).
// It runs the page's jobs that have a hybrid spec (codegen/simulate.js setRunner), in the
// Worker or on the main thread, with the job's method.
/* eslint-disable no-var */
var multibodyHybrid = (function () {
  'use strict';

  const SAMPLES = 3;                   // MB_EVENT_SAMPLES of the C loop
  const EPS = 2.220446049250313e-16;
  const MAX_SEQUENCE = 10000;          // impulses at one time (contact/modes.py)
  const MAX_STALLED = 1000;            // segments ending without the time moving on
  const MAX_SEGMENTS = 1000000;

  class HybridError extends Error {}

  // The motion of a run that jumps: one dense trajectory per segment, each over [start, end].
  class SegmentedTrajectory {
    constructor(n, t0, x0) {
      this.n = n; this.t0 = t0; this.t1 = t0; this.x0 = Float64Array.from(x0);
      this.starts = []; this.ends = []; this.parts = [];
    }
    add(dense, start, end) {
      if (!(end > start)) return;      // a segment that did not move on holds nothing
      this.starts.push(start); this.ends.push(end); this.parts.push(dense);
      this.t1 = end;
    }
    get count() { return this.parts.length; }
    // The state at t into out: from the last segment starting at or before t (at a jump,
    // the one after it), clamped to its end.
    stateAt(t, out) {
      const m = this.parts.length;
      if (m === 0) { out.set(this.x0); return out; }
      let lo = 0, hi = m - 1;
      while (lo < hi) {
        const mid = (lo + hi + 1) >> 1;
        if (this.starts[mid] <= t) lo = mid; else hi = mid - 1;
      }
      return this.parts[lo].stateAt(Math.min(Math.max(t, this.starts[lo]), this.ends[lo]), out);
    }
    // As plain data for postMessage (codegen/simulate.js trajectoryArrays), and back.
    toArrays(arrays) {
      return { kind: 'segmented', n: this.n, t0: this.t0, t1: this.t1, x0: Float64Array.from(this.x0),
        starts: this.starts.slice(), ends: this.ends.slice(), parts: this.parts.map(arrays),
        events: this.events || null };
    }
    static fromArrays(a, from) {
      const d = new SegmentedTrajectory(a.n, a.t0, a.x0);
      Object.assign(d, { t1: a.t1, starts: a.starts, ends: a.ends, parts: a.parts.map(from) });
      if (a.events) d.events = a.events;
      return d;
    }
  }

  // The zero of f in [a, b], fa and fb of opposite signs (or fb = 0): Brent's zeroin, as
  // mb_event_root in integrators/loop.c.
  function brent(f, a, fa, b, fb, tol) {
    let c = a, fc = fa, d = b - a, e = d;
    for (let iter = 0; iter < 400; iter++) {
      if (Math.abs(fc) < Math.abs(fb)) { a = b; b = c; c = a; fa = fb; fb = fc; fc = fa; }
      const tol1 = 2 * EPS * Math.abs(b) + 0.5 * tol, xm = 0.5 * (c - b);
      if (Math.abs(xm) <= tol1 || fb === 0) break;
      if (Math.abs(e) >= tol1 && Math.abs(fa) > Math.abs(fb)) {
        let p, q;
        const s = fb / fa;
        if (a === c) { p = 2 * xm * s; q = 1 - s; } else {
          const qa = fa / fc, r = fb / fc;
          p = s * (2 * xm * qa * (qa - r) - (b - a) * (r - 1));
          q = (qa - 1) * (r - 1) * (s - 1);
        }
        if (p > 0) q = -q; else p = -p;
        if (2 * p < 3 * xm * q - Math.abs(tol1 * q) && p < Math.abs(0.5 * e * q)) { e = d; d = p / q; } else { d = xm; e = d; }
      } else { d = xm; e = d; }
      a = b; fa = fb;
      b += Math.abs(d) > tol1 ? d : (xm > 0 ? tol1 : -tol1);
      fb = f(b);
      if ((fb > 0) === (fc > 0)) { c = a; fc = fa; d = b - a; e = d; }
    }
    return b;
  }

  const keyOf = (held) => (held.length ? held.slice().sort((a, b) => a - b).join(',') : ',');
  const contactOf = (h) => (h >= 0 ? h : -h - 1);

  // A run from t0 to tEnd with the integrator class Integrator (constructor(rhs, t0, tEnd,
  // x0, options) with options.onStep, advance(deadline) -> 'running' | 'done' | 'failed' |
  // 'stopped', .trajectory.stateAt, .t, .y), in slices like the integrator's:
  // advance(deadline) -> status. rhs is the free mode's (parameters set); makeRhs(model)
  // makes a held mode's. Found: events (rows as sys.results.events: event, t, contact,
  // impulse) and jumps ({t, before, after}).
  class HybridRun {
    constructor(Integrator, rhs, makeRhs, code, spec, p, r, t0, tEnd, x0, options) {
      this.Integrator = Integrator; this.makeRhs = makeRhs; this.code = code; this.spec = spec;
      this.p = Float64Array.from(p); this.r = Float64Array.from(r);
      this.tEnd = tEnd; this.options = options;
      this.n = x0.length; this.nq = spec.nQ; this.nu = spec.nU;
      this.rhsOf = { 0: rhs };
      this.xdot = new Float64Array(this.n);
      this.events = []; this.jumps = []; this.held = [];
      this.steps = 0; this.rejected = 0; this.segments = 0; this.stalled = 0;
      this.status = 'running'; this.stoppedBy = null;
      this.trajectory = new SegmentedTrajectory(this.n, t0, x0);
      this.trajectory.events = this.events;     // what the contacts did, for the page's arrows
      this.integ = null; this.tNow = t0;
      try {
        this.checkNumbers();
        let x = Float64Array.from(x0);
        if (spec.contacts.length) {
          this.checkStart(t0, x);
          x = this.settle(t0, x, []);
          if (x.some((v, i) => v !== x0[i])) this.jumps.push({ t: t0, before: Array.from(x0), after: Array.from(x) });
        }
        this.startSegment(t0, x);
      } catch (error) { this.failWith(error); }
    }
    get t() { return this.integ ? this.integ.t : this.tNow; }
    get y() { return this.integ ? this.integ.y : this.trajectory.x0; }
    fail(message) { this.status = 'failed'; this.message = message; this.time = this.t; }
    failWith(error) {
      if (!(error instanceof HybridError)) throw error;
      this.fail(error.message);
    }
    checkNumbers() {                   // a slider may set a contact's number out of range
      for (const c of this.spec.contacts) {
        const e = c.restitution === null ? null : this.p[c.restitution];
        if (e !== null && !(e >= 0 && e <= 1)) {
          throw new HybridError(`the Impact '${c.name}' has restitution ${e}: e must be in [0, 1] (1: elastic, 0: plastic)`);
        }
        const mu = c.friction === null ? null : this.p[c.friction];
        if (mu !== null && !(mu >= 0)) throw new HybridError(`the Impact '${c.name}' has friction ${mu}: mu must be >= 0`);
      }
    }
    quantities(t, x) {
      const out = new Float64Array(Math.max(this.spec.nQuantities, 1));
      this.code.quantities(t, x, this.p, this.r, out);
      return out;
    }
    // contact/modes.py _split, where spec.layout (viz/live_hybrid.py, from _split itself)
    // says: per contact gap, vn, J, bias, bounce and plastic (the speeds, then the impulse),
    // slip, stuck (the speeds with the point stopped on its plane).
    parts(values) {
      return this.spec.layout.map((at) => {
        const part = {};
        for (const name in at) {
          const where = at[name];
          part[name] = Array.isArray(where) ? values.subarray(where[0], where[1]) : values[where];
        }
        return part;
      });
    }
    checkStart(t, x) {
      this.parts(this.quantities(t, x)).forEach((part, k) => {
        if (part.gap < -this.spec.gapTolerance) {
          throw new HybridError(`the contact '${this.spec.contacts[k].name}' starts with its gap at ${part.gap.toPrecision(6)}: the initial conditions put it inside; start it touching (gap 0) or apart`);
        }
      });
    }
    modeIndex(held) {
      const index = this.spec.modes[keyOf(held)];
      if (index === undefined) {
        const names = held.map((h) => `'${this.spec.contacts[contactOf(h)].name}'`).join(' and ');
        throw new HybridError(`the contacts ${names} would be held at once, and the page has the equations of at most one held contact (the Python result has all)`);
      }
      return index;
    }
    rhsFor(index) {
      if (!this.rhsOf[index]) {
        const rhs = this.makeRhs(this.code.models[index]);
        rhs.setParameters(this.p, this.r);
        this.rhsOf[index] = rhs;
      }
      return this.rhsOf[index];
    }
    acceleration(held, t, x) {
      if (!this.rhsFor(this.modeIndex(held)).eval(t, x, this.xdot)) {
        throw new HybridError('the state derivative is not finite at an impact (or the mass matrix is singular)');
      }
      return this.xdot.subarray(this.nq);
    }
    speedScale(x) {
      let big = 0;
      for (let i = this.nq; i < this.n; i++) big = Math.max(big, Math.abs(x[i]));
      return this.spec.speedTolerance * (1 + big);
    }
    normalAcceleration(k, held, t, x) {  // J u' + bias, rounding taken as none
      const part = this.parts(this.quantities(t, x))[k];
      const udot = this.acceleration(held, t, x);
      let a = part.bias, size = Math.abs(part.bias);
      for (let i = 0; i < this.nu; i++) { a += part.J[i] * udot[i]; size += Math.abs(part.J[i] * udot[i]); }
      return Math.abs(a) > 1e-9 * size + 1e-12 ? a : 0;
    }
    hold(k, held, t, x) {              // sticking if friction stopped the slip, else sliding
      if (!this.spec.contacts[k].tangents || this.parts(this.quantities(t, x))[k].slip <= this.speedScale(x)) return [...held, k];
      return [...held, -k - 1];
    }
    record(kind, k, t, impulse) {
      this.events.push({ event: kind, t, contact: k >= 0 ? this.spec.contacts[k].name : '', impulse });
    }
    // contact/modes.py ContactModes.resolve: impulses and switches at (t, x) until none acts.
    resolve(t, x, released) {
      const { nq, nu } = this, letGo = new Set(released);
      let held = this.held;
      const without = (h, k) => h.filter((v) => v !== k && v !== -k - 1);
      for (let iter = 0; iter < MAX_SEQUENCE; iter++) {
        const parts = this.parts(this.quantities(t, x)), scale = this.speedScale(x);
        let acted = false;
        for (let k = 0; k < parts.length && !acted; k++) {
          const part = parts[k], vn = part.vn;
          if (held.some((h) => contactOf(h) === k)) {
            if (vn > scale) {                        // lifted off by an impulse elsewhere
              held = without(held, k); letGo.add(k); this.record('release', k, t, 0);
            } else if (vn < -scale) {                // pushed in: stopped, stays held
              this.record('rest', k, t, part.plastic[nu]);
              x = Float64Array.from(x); x.set(part.plastic.subarray(0, nu), nq);
              held = this.hold(k, without(held, k), t, x);
            } else if (held.includes(k) && part.slip > scale) {   // set sliding by an impulse
              this.record('slip', k, t, 0);
              held = [...without(held, k), -k - 1];
            } else continue;
            acted = true;
            break;
          }
          if (part.gap > this.spec.gapTolerance || letGo.has(k)) continue;
          if (vn < -scale) {
            const after = Float64Array.from(x);
            after.set(part.bounce.subarray(0, nu), nq);
            let vnAfter = 0;
            for (let i = 0; i < nu; i++) vnAfter += part.J[i] * part.bounce[i];
            const a = this.normalAcceleration(k, held, t, after);
            if (a < 0 && vnAfter * vnAfter <= 2 * -a * this.spec.restHeight) {
              this.record('rest', k, t, part.plastic[nu]);
              x = Float64Array.from(x); x.set(part.plastic.subarray(0, nu), nq);
              held = this.hold(k, held, t, x);
            } else {
              this.record('impact', k, t, part.bounce[nu]);
              x = after;
            }
            acted = true;
          } else if (Math.abs(vn) <= scale && this.normalAcceleration(k, held, t, x) < 0) {
            this.record('rest', k, t, part.plastic[nu]);   // touching, at rest, pushed in
            x = Float64Array.from(x); x.set(part.plastic.subarray(0, nu), nq);
            held = this.hold(k, held, t, x);
            acted = true;
          }
        }
        if (!acted) { this.held = held; return x; }
      }
      throw new HybridError(`the contacts did not settle after ${MAX_SEQUENCE} impulses at t = ${t}`);
    }
    // integrators/hybrid.py settle: the impulses and switches of resolve, then a sticking
    // contact whose friction cannot hold it at x (its cone event below -coneTolerance) slides.
    settle(t, x, released) {
      x = this.resolve(t, x, released);
      for (let round = 0; round < this.spec.contacts.length; round++) {
        const index = this.modeIndex(this.held), evs = this.spec.modeEvents[index];
        const slips = evs.map((e, i) => [e, i]).filter(([e]) => e.kind === 'slip');
        if (!slips.length) break;
        const values = new Float64Array(evs.length);
        this.code.events[index](t, x, this.p, this.r, values);
        const sliding = slips.filter(([, i]) => values[i] < -this.spec.coneTolerance).map(([e]) => e.contact);
        if (!sliding.length) break;
        for (const k of sliding) {
          this.record('slip', k, t, 0);
          this.held = [...this.held.filter((h) => h !== k), -k - 1];
        }
      }
      return x;
    }
    // contact/modes.py ContactModes.flight: the shortest time a free contact at its surface
    // leaving it (v_n > 0) against a normal acceleration a_n < 0 takes to close, 2 v_n / |a_n|.
    flight(t, x) {
      let shortest = Infinity;
      const held = this.held;
      this.parts(this.quantities(t, x)).forEach((part, k) => {
        if (held.some((h) => contactOf(h) === k) || Math.abs(part.gap) > this.spec.gapTolerance || !(part.vn > 0)) return;
        const a = this.normalAcceleration(k, held, t, x);
        if (a < 0) shortest = Math.min(shortest, 2 * part.vn / -a);
      });
      return shortest;
    }
    startSegment(t, x) {
      if (++this.segments > MAX_SEGMENTS) throw new HybridError(`more than ${MAX_SEGMENTS} events reset the state`);
      this.tNow = t; this.segStart = t;
      this.mode = this.modeIndex(this.held);
      this.evs = this.spec.modeEvents[this.mode];
      this.g = this.code.events[this.mode];
      const ne = this.evs.length;
      this.gOld = new Float64Array(ne); this.gNew = new Float64Array(ne);
      this.gSamp = new Float64Array(SAMPLES * ne); this.gTmp = new Float64Array(ne);
      this.xTmp = new Float64Array(this.n); this.sign = new Int8Array(ne);
      this.pending = null;
      this.evaluate(t, x, this.gOld);
      for (let i = 0; i < ne; i++) this.sign[i] = this.gOld[i] > 0 ? 1 : (this.gOld[i] < 0 ? -1 : 0);
      // After an impact the steps stay below a quarter of the bounce's flight (integrators/
      // hybrid.py FLIGHT_STEPS), or a small bounce is stepped over between the samples.
      let maxStep = this.options.maxStep || Infinity;
      if (this.spec.contacts.length) maxStep = Math.min(maxStep, this.flight(t, x) / this.spec.flightSteps);
      this.integ = new this.Integrator(this.rhsFor(this.mode), t, this.tEnd, x,
        { ...this.options, maxStep, onStep: ne ? (a, b) => this.onStep(a, b) : null });
    }
    evaluate(t, x, out) {
      this.g(t, x, this.p, this.r, out);
      for (let i = 0; i < out.length; i++) {
        if (Number.isNaN(out[i])) throw new HybridError(`the event function '${this.evs[i].label}' is NaN (not a number) at t = ${t}`);
      }
    }
    // After an accepted step ta -> tb: the earliest crossing in it (mb_events_step); true
    // stops the segment there.
    onStep(ta, tb) {
      try { return this.crossing(ta, tb); } catch (error) {
        if (!(error instanceof HybridError)) throw error;
        this.pending = { error };
        return true;
      }
    }
    crossing(ta, tb) {
      const ne = this.evs.length, h = tb - ta, dense = this.integ.trajectory;
      this.evaluate(tb, this.integ.y, this.gNew);
      const sampleTimes = [];
      for (let k = 0; k < SAMPLES; k++) {
        const tk = ta + h * (k + 1) / (SAMPLES + 1);
        sampleTimes.push(tk);
        dense.stateAt(tk, this.xTmp);
        this.evaluate(tk, this.xTmp, this.gTmp);
        this.gSamp.set(this.gTmp, k * ne);
      }
      let best = -1, bestT = Infinity;
      const tol = 4 * EPS * (Math.abs(ta) + Math.abs(h));
      for (let i = 0; i < ne; i++) {
        let s = this.sign[i], tPrev = ta, gPrev = this.gOld[i];
        for (let k = 0; k <= SAMPLES && s !== 0; k++) {
          const tk = k < SAMPLES ? sampleTimes[k] : tb;
          const gk = k < SAMPLES ? this.gSamp[k * ne + i] : this.gNew[i];
          if (!(gk * s > 0)) {
            const crossing = s < 0 ? 1 : -1, direction = this.evs[i].direction;
            if (direction === 0 || direction === crossing) {
              let root = tk;
              if (gk !== 0) {
                const f = (tq) => {
                  dense.stateAt(tq, this.xTmp);
                  this.evaluate(tq, this.xTmp, this.gTmp);
                  return this.gTmp[i];
                };
                root = brent(f, tPrev, gPrev, tk, gk, tol);
              }
              root = Math.min(Math.max(root, ta), tb);
              if (root < bestT) { bestT = root; best = i; }
              break;
            }
            s = gk > 0 ? 1 : (gk < 0 ? -1 : 0);
          }
          tPrev = tk; gPrev = gk;
        }
      }
      if (best >= 0) { this.pending = { which: best, t: bestT }; return true; }
      for (let i = 0; i < ne; i++) {
        const gn = this.gNew[i];
        this.gOld[i] = gn;
        this.sign[i] = gn > 0 ? 1 : (gn < 0 ? -1 : 0);
      }
      return false;
    }
    advance(deadline) {
      while (this.status === 'running') {
        const status = this.integ.advance(deadline);
        if (status === 'running') return this.status;
        this.steps += this.integ.steps; this.rejected += this.integ.rejected;
        if (status === 'failed') {
          this.status = 'failed'; this.message = this.integ.message; this.time = this.integ.time;
          break;
        }
        if (status === 'done') {
          this.trajectory.add(this.integ.trajectory, this.segStart, this.tEnd);
          this.status = 'done';
          break;
        }
        const pending = this.pending;         // 'stopped': an event in the last step
        if (pending.error) { this.failWith(pending.error); break; }
        const xc = new Float64Array(this.n);
        if (pending.t === this.integ.t) xc.set(this.integ.y); else this.integ.trajectory.stateAt(pending.t, xc);
        this.trajectory.add(this.integ.trajectory, this.segStart, pending.t);
        try { this.jump(this.evs[pending.which], pending.t, xc); } catch (error) {
          this.tNow = pending.t; this.integ = null; this.failWith(error); break;
        }
        if (performance.now() > deadline) return this.status;
      }
      return this.status;
    }
    // What an event does where it fires (integrators/hybrid.py integrate_hybrid's loop).
    jump(event, t, before) {
      this.stalled = t <= this.segStart ? this.stalled + 1 : 0;
      if (this.stalled > MAX_STALLED) throw new HybridError(`the event '${event.label}' fires again and again without the time moving on`);
      let x = Float64Array.from(before), released = [];
      if (event.kind === 'user') {
        const reset = this.spec.resets[event.label];
        this.events.push({ event: event.label, t, contact: '', impulse: NaN });
        if (!reset) {                           // a terminal event: the run ends here
          this.stoppedBy = event.label; this.tNow = t; this.integ = null;
          this.status = 'done';
          return;
        }
        const values = this.quantities(t, x), [offset, slots] = reset;
        slots.forEach((slot, j) => { x[slot] = values[offset + j]; });
        if (!x.every(Number.isFinite)) throw new HybridError(`the reset of the event '${event.label}' gave a non-finite state ${Array.from(x)}`);
      } else if (event.kind === 'release') {
        this.record('release', event.contact, t, 0);
        this.held = this.held.filter((h) => contactOf(h) !== event.contact);
        released = [event.contact];
      } else if (event.kind === 'slip') {      // sticking no more: it slides, with friction
        this.record('slip', event.contact, t, 0);
        this.held = [...this.held.filter((h) => h !== event.contact), -event.contact - 1];
      } else if (event.kind === 'stick') {     // the slip stopped where friction holds it
        const k = event.contact;
        this.record('stick', k, t, 0);
        this.held = [...this.held.filter((h) => h !== -k - 1), k];
        x.set(this.parts(this.quantities(t, x))[k].stuck, this.nq);   // ContactModes.stick
      }
      if (this.spec.contacts.length) x = this.settle(t, x, released);
      if (x.some((v, i) => v !== before[i])) this.jumps.push({ t, before: Array.from(before), after: Array.from(x) });
      this.startSegment(t, x);
    }
  }

  // The held modes' rhs, made once per model and tables (the JIT keeps what it learnt); the
  // parameters are set per run.
  const made = new Map();
  function heldRhs(R, model, tables) {
    const key = JSON.stringify(tables || []);
    if (!made.has(model)) made.set(model, new Map());
    const mine = made.get(model);
    if (!mine.has(key)) mine.set(key, R.makeRhs(tables && tables.length ? multibodyTables.playing(model, tables) : model));
    return mine.get(key);
  }

  // The page's runs (codegen/simulate.js, in the Worker or on the main thread): a job with a
  // hybrid spec runs segment by segment here with the job's method (DOP853 or RK45), the
  // others as the plain integration.
  function runner(R) {
    return (rhs, model, job, x0) => {
      if (!job.hybrid) return R.integrateJob(rhs, model, job, x0);
      const Method = job.method === 'RK45' ? R.Dopri5 : R.Dop853;
      return new HybridRun(Method, rhs, (m) => heldRhs(R, m, job.tables), multibodyModel.hybrid,
        job.hybrid, job.p, job.r, job.t0, job.tEnd, x0,
        { rtol: job.rtol, atol: job.atol, maxStep: job.maxStep || Infinity, maxSteps: job.maxSteps });
    };
  }
  if (typeof multibodyRuntime !== 'undefined' && multibodyRuntime.setRunner) {
    multibodyRuntime.setRunner(runner(multibodyRuntime));
  }

  return { HybridRun, SegmentedTrajectory, brent };
})();
