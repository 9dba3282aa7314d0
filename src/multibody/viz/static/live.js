// multibody viewer, live pages only: the sliders and the re-simulations in the browser.
// viewer.js makeLive calls make(data, view, panel, badge, message) for a page that can
// re-simulate; it is in the page's code script (viz/scene/page_data.py) only then, so a
// page that does not re-simulate does not carry it (the Worker's copy is never called).
/* eslint-disable no-var */
var multibodyLive = (function () {
  'use strict';
  const $ = (id) => document.getElementById(id);

  function make(data, view, panel, badge, message) {
    const runtime = multibodyRuntime, code = multibodyModel;
    const spec = data.live, model = code.dynamics;
    const degrees = 180 / Math.PI;
    const params = spec.parameters.map((q) => ({ ...q, default: q.value }));
    let generation = 0, startScheduled = false, lastSimulation = null, simulations = 0;
    let timeLimit = 30;                           // seconds a re-simulation may take
    const waiters = [];

    const shown = (q, v) => (q.angle ? v * degrees : v);
    const fromShown = (q, v) => (q.angle ? v / degrees : v);
    // A value in its box: 6 significant digits, in exponent form where plain digits would not
    // fit (1e7 is 1e+7, not a cut 1000000); what the user typed stays as typed (q.typed).
    const fmt = (v) => {
      const a = Math.abs(v);
      if (a !== 0 && (a >= 1e6 || a < 1e-4)) return v.toExponential(5).replace(/\.?0+e/, 'e');
      return String(Number(v.toPrecision(6)));
    };
    const container = $('mb-params');
    let heading = null;
    params.forEach((q) => {
      const kind = q.kind === 'constant' ? 'constants' : 'initial conditions';
      if (kind !== heading) {
        heading = kind;
        const h = document.createElement('h3'); h.textContent = kind; container.appendChild(h);
      }
      const row = document.createElement('div');
      row.className = 'mb-param';
      row.dataset.name = q.name;
      const label = document.createElement('label');
      label.textContent = q.name + (q.angle ? ' (deg)' : '');
      const range = document.createElement('input');
      range.type = 'range';
      range.min = shown(q, q.min); range.max = shown(q, q.max);
      range.step = String(Number(((shown(q, q.max) - shown(q, q.min)) / 1000).toPrecision(3)));
      range.setAttribute('aria-label', q.name);
      const box = document.createElement('input');
      box.type = 'number'; box.step = 'any';
      box.setAttribute('aria-label', q.name + ' value');
      const reset = document.createElement('button');
      reset.type = 'button'; reset.innerHTML = '&#8634;'; reset.title = `reset ${q.name} to ${q.default}`;
      row.append(label, range, box, reset);
      container.appendChild(row);
      q.ui = { row, label, range, box };
      range.addEventListener('input', () => {
        const step = parseFloat(range.step);
        const v = Number((Math.round(parseFloat(range.value) / step) * step).toPrecision(12));
        setParameter(q.name, fromShown(q, v));
      });
      box.addEventListener('change', () => {
        const v = parseFloat(box.value);
        if (!Number.isFinite(v)) { refresh(q); return; }
        const value = fromShown(q, v);
        q.typed = { text: box.value, value };
        setParameter(q.name, value);
      });
      reset.addEventListener('click', () => setParameter(q.name, q.default));
      refresh(q);
    });
    function refresh(q) {
      q.ui.range.value = shown(q, q.value);
      if (document.activeElement !== q.ui.box) {
        q.ui.box.value = q.typed && q.typed.value === q.value ? q.typed.text : fmt(shown(q, q.value));
      }
      q.ui.label.classList.toggle('mb-modified', q.value !== q.default);
    }
    function setBadge(kind, text) {
      badge.className = kind === 'python' ? '' : 'mb-' + kind;
      badge.textContent = text;
    }
    const error = $('mb-error');
    function clearFailure() { error.style.display = 'none'; error.textContent = ''; }

    function finish(g, result) {
      for (let i = waiters.length - 1; i >= 0; i--) {
        if (waiters[i].g <= g) { waiters[i].resolve(result); waiters.splice(i, 1); }
      }
    }
    function setParameter(name, value) {
      const q = params.find((item) => item.name === name);
      if (!q) return Promise.reject(new Error(`no parameter named ${name} (they are: ${params.map((item) => item.name).join(', ')})`));
      if (typeof value !== 'number' || !Number.isFinite(value)) {
        return Promise.reject(new TypeError(`the value of ${name} must be a finite number, not ${String(value)}`));
      }
      q.value = value;
      refresh(q);
      generation++;
      const g = generation;
      const promise = new Promise((resolve) => waiters.push({ g, resolve }));
      if (!startScheduled) { startScheduled = true; setTimeout(start, 0); }   // coalesces drags
      return promise;
    }
    function resetAll() {
      params.forEach((q) => { q.value = q.default; refresh(q); });
      generation++;
      const g = generation;
      const promise = new Promise((resolve) => waiters.push({ g, resolve }));
      if (!startScheduled) { startScheduled = true; setTimeout(start, 0); }
      return promise;
    }
    // The runs: in a Web Worker made from this page's generated script, else here in slices
    // (codegen/simulate.js makeSimulator).
    const sims = runtime.makeSimulator(model, $('mb-code').textContent, {
      noWorker: !!globalThis.multibodyNoWorker, done: complete,
      busy: (job) => { if (job.id === generation) setBadge('busy', 're-simulating ...'); },
    });
    let method = spec.method;
    let maxSteps = spec.maxSteps;             // integrate()'s max_steps, settable
    function jobFor(g, pValues, x0) {
      return { type: 'run', id: g, method, t0: view.t0, tEnd: view.t1,
        x0: Array.from(x0), p: Array.from(pValues), r: spec.r, tables: spec.tables,
        rtol: spec.rtol, atol: spec.atol, maxSteps, timeLimit,
        hybrid: spec.hybrid || null };      // a motion that jumps: codegen/hybrid.js runs it
    }
    function start() {
      startScheduled = false;
      const g = generation;
      const pValues = Float64Array.from(view.pDefault);
      const x0 = Float64Array.from(spec.x0);
      params.forEach((q) => { if (q.kind === 'constant') pValues[q.index] = q.value; else x0[q.index] = q.value; });
      if (params.every((q) => q.value === q.default)) {
        clearFailure();
        view.show(view.python, 'python', view.pDefault);
        setBadge('python', 'Python result');
        finish(g, { source: 'python', ok: true });
        return;
      }
      simulations++;
      sims.run(jobFor(g, pValues, x0), () => generation);
    }
    // A run's end, from the Worker or from here: show it, or say in words what failed.
    function complete(job, res, trajectory) {
      const g = job.id, engine = sims.engine;
      if (g !== generation) { finish(g, { source: 'stale', ok: false }); return; }
      if (res.status === 'failed') {
        const at = Number.isFinite(res.time) ? ` at t = ${res.time.toPrecision(6)} s` : '';
        const text = `the simulation with these values failed${at}: ` +
          `${res.message}. The motion shown is the last one that worked.`;
        error.textContent = text; error.style.display = 'block';
        setBadge('failed', 'simulation failed');
        message.textContent = text;
        finish(g, { source: 'failed', ok: false, message: text });
        return;
      }
      clearFailure();
      view.show(trajectory, 'browser', job.p);
      const ms = performance.now() - job.began;      // to the new motion shown, as before
      lastSimulation = { ms, integrateMs: res.ms, steps: res.steps, rejected: res.rejected,
        evaluations: res.evaluations, method: job.method, engine,
        events: res.events, jumps: res.jumps };
      setBadge('browser', `browser result (${job.method}, ${ms.toFixed(1)} ms)`);
      message.textContent = `re-simulated ${view.t0}..${view.t1} s in the browser` +
        `${engine === 'worker' ? ' (in a Worker)' : ''}: ${res.steps} steps of ${job.method}, ` +
        `rtol ${spec.rtol}, atol ${spec.atol}`;
      finish(g, { source: 'browser', ok: true, ms });
    }
    function pythonText() {
      const number = (v) => (Number.isInteger(v) ? v.toFixed(1) : String(v));
      const items = params.map((q) => `    ${JSON.stringify(q.name).replace(/^"|"$/g, "'")}: ${number(q.value)},`);
      return ['# constants and initial conditions (radians for angles), from the multibody page',
        'values = {', ...items, '}',
        '# multibody.viz.apply_values(sys, values) sets sys.constants and sys.initial_conditions'].join('\n');
    }
    $('mb-reset-all').addEventListener('click', resetAll);
    $('mb-copy').addEventListener('click', () => {
      const area = $('mb-copy-text');
      area.value = pythonText();
      area.style.display = 'block';
      area.select();
      const copied = () => { message.textContent = 'the values are copied as Python (and shown below)'; };
      if (navigator.clipboard && navigator.clipboard.writeText) {
        navigator.clipboard.writeText(area.value).then(copied, () => { if (document.execCommand('copy')) copied(); });
      } else if (document.execCommand('copy')) copied();
    });
    setBadge('python', 'Python result');
    message.textContent = 'move a slider to re-simulate in the browser';
    // Once, soon after loading: the default values through the integrator and the poses,
    // so that the JavaScript engine has optimised them before the first slider moves (in the
    // Worker too: there, only its integration).
    setTimeout(() => {
      if (generation === 0) view.warm(sims.warm(jobFor(0, view.pDefault, spec.x0)) || view.python);
    }, 0);
    return {
      api: {
        live: { available: true },
        get parameters() {
          return params.map((q) => ({ name: q.name, value: q.value, min: q.min, max: q.max,
            default: q.default, kind: q.kind, angle: q.angle }));
        },
        setParameter,
        resetParameters: resetAll,
        get lastSimulationMs() { return lastSimulation ? lastSimulation.ms : null; },
        get lastSimulation() { return lastSimulation; },
        get simulations() { return simulations; },      // re-simulations started
        get simulationTimeLimit() { return timeLimit; },
        get engine() { return sims.engine; },          // 'worker' or 'main thread'
        // The method of the next re-simulation: the Python run's at first ('DOP853' or 'RK45').
        get method() { return method; },
        set method(name) {
          if (name !== 'DOP853' && name !== 'RK45') throw new Error(`the page integrates with DOP853 or RK45, not ${name}`);
          method = name;
        },
        set simulationTimeLimit(seconds) { timeLimit = seconds; },
        // Attempted steps a re-simulation may take (integrate()'s max_steps, 200000).
        get maxSteps() { return maxSteps; },
        set maxSteps(steps) {
          if (!(Number.isInteger(steps) && steps > 0)) throw new Error(`maxSteps must be a positive whole number, not ${steps}`);
          maxSteps = steps;
        },
        pythonValues: pythonText,
      },
    };
  }

  return { make };
})();
