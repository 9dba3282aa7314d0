// multibody: the inputs given as tables of time (multibody.tabulated.Tabulated), for the
// live page that re-simulates in the browser: only pages that have such inputs carry it.
//
// makeTable(spec) -> fill(t, r), which writes the table's value at t into its slots of r
// with the arithmetic of the Python class; playing(model, tables) is a generated model
// (js_printer.model_source) whose evaluate() fills r from the tables first.
/* eslint-disable no-var */
var multibodyTables = (function () {
  'use strict';

  function makeTable(spec) {
    const times = Float64Array.from(spec.times), n = times.length, k = spec.width;
    const values = Float64Array.from(spec.values), slots = spec.slots;
    const mids = spec.midpoints ? Float64Array.from(spec.midpoints) : null;
    const kind = spec.kind;
    return function fill(t, r) {
      let lo = 0, hi = n;              // the first time >= t (NumPy's searchsorted, 'left')
      while (lo < hi) { const c = (lo + hi) >> 1; if (times[c] < t) lo = c + 1; else hi = c; }
      const i = Math.min(Math.max(lo - 1, 0), n - 2);
      if (kind === 'hold') {
        for (let j = 0; j < k; j++) r[slots[j]] = values[i * k + j];
        return;
      }
      const s = Math.min(Math.max((t - times[i]) / (times[i + 1] - times[i]), 0), 1);
      for (let j = 0; j < k; j++) {
        const a = values[i * k + j], b = values[(i + 1) * k + j];
        r[slots[j]] = kind === 'linear' ? (1 - s) * a + s * b
          : a * (1 - s) * (1 - 2 * s) + mids[i * k + j] * 4 * s * (1 - s) + b * s * (2 * s - 1);
      }
    };
  }

  function playing(model, tables) {
    const fills = tables.map(makeTable);
    return Object.assign({}, model, {
      evaluate(t, x, p, k, r, kin, M, f) {
        for (let i = 0; i < fills.length; i++) fills[i](t, r);
        model.evaluate(t, x, p, k, r, kin, M, f);
      },
    });
  }

  return { makeTable, playing };
})();
