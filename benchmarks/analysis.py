"""Measure the analysis tools: linearization time and error, event-time errors, drift.

    .venv/bin/python benchmarks/analysis.py [--repeat 20] [--sympy-timeout 900]

Prints (nothing is asserted: tests/ do that):

- the seed's linearization at a point away from equilibrium: time (best of
  --repeat, after the first call that compiles) and the largest difference
  from sympy's symbolic ``KanesMethod.linearize`` with every value numeric,
  and sympy's time;
- the Whipple bicycle (models.whipple_bicycle): derivation, first
  linearization (code generation and compiling, unless cached), then the
  time per linearization; the errors of the eigenvalues against Meijaard et
  al. (2007) Table 2 and of the weave and capsize speeds; and sympy's
  ``Linearizer`` on the same KanesMethod at v = 5 m/s, run in a subprocess
  for at most --sympy-timeout seconds;
- event-time errors on x'' = -x (zero at pi/2) for every method and three
  tolerances;
- the constraint drift of the four-bar and the bicycle along a run.

Timings on a shared machine are noisy: best of N, and ratios in one run.
"""

from __future__ import annotations

import argparse
import multiprocessing
import time

import numpy as np


def best_of(function, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def seed(repeat: int) -> None:
    import sympy as sm
    import sympy.physics.mechanics as me

    from multibody.models.multidof_holonomic import derive, multidof_holonomic

    model = derive()
    sys = multidof_holonomic(model)
    point = {"q1": 0.3, "q2": 0.5, "q3": -0.2, "u1": 0.4, "u2": -0.7, "u3": 1.1,
             "F": 2.0, "T": -1.5}
    start = time.perf_counter()
    lin = sys.linearize(point)
    first = time.perf_counter() - start
    per_call = best_of(lambda: sys.linearize(point), repeat)
    kane, t = model.kane, me.dynamicsymbols._t
    values = {s: lin.operating_point[s] for s in (*sys.states, model.F, model.T)}
    op = dict(values)
    op.update({u.diff(t): v for u, v in zip(model.u, lin.xdot[3:])})
    qdot = kane.kindiffdict()
    constants = dict(sys.constants)
    op.update({q.diff(t): float(sm.sympify(qdot[q.diff(t)]).subs(constants).subs(values))
               for q in model.q})
    start = time.perf_counter()
    a, b, _ = kane.linearize(op_point=[op, constants], A_and_B=True, linear_solver="CRAMER")
    sympy_seconds = time.perf_counter() - start
    a, b = np.array(a.evalf(), dtype=float), np.array(b.evalf(), dtype=float)
    print("seed (6 states, 2 inputs), away from equilibrium:")
    print(f"  multibody linearize: first {first * 1e3:.1f} ms (compiling or cache), then "
          f"{per_call * 1e3:.3f} ms (best of {repeat})")
    print(f"  sympy KanesMethod.linearize (numeric point): {sympy_seconds:.2f} s")
    print(f"  max |A - A_sympy| = {np.abs(lin.A - a).max():.2e} (max |A| "
          f"{np.abs(a).max():.1f}); max |B - B_sympy| = {np.abs(lin.B - b).max():.2e}")


TABLE_2 = {  # Meijaard et al. 2007, Table 2: weave re, im; capsize; castering
    0: None, 1: (3.52696170990070, 0.80774027519930, -3.13423125066578, -7.11008014637442),
    2: (2.68234517512745, 1.68066296590675, -3.07158645641514, -8.67387984831735),
    3: (1.70675605663975, 2.31582447384325, -2.63366137253667, -10.35101467245920),
    4: (0.41325331521125, 3.07910818603206, -1.42944427361326, -12.15861426576447),
    5: (-0.77534188219585, 4.46486771378823, -0.32286642900409, -14.07838969279822),
    6: (-1.52644486584142, 5.87673060598709, -0.00406690076970, -16.08537123098026),
    7: (-2.13875644258362, 7.19525913329805, 0.10268170574766, -18.15788466125262),
    8: (-2.69348683581097, 8.46037971396931, 0.14327879765713, -20.27940894394569),
    9: (-3.21675402252485, 9.69377351531791, 0.15790184030917, -22.43788559040858),
    10: (-3.72016840437287, 10.90681139476287, 0.16105338653172, -24.62459635017404),
}


def _sympy_bicycle(queue) -> None:
    """In a subprocess: sympy's Linearizer on our bicycle at v = 5, every value numeric."""
    import sympy as sm
    import sympy.physics.mechanics as me

    from multibody.models.whipple_bicycle import BENCHMARK, derive

    m = derive()
    kane = m.kane
    t = me.dynamicsymbols._t
    constants = {m.constants[k]: v for k, v in BENCHMARK.items()}
    v = 5.0
    q1, q5, q6, q8 = m.q[0], m.q[4], m.q[5], m.q[7]  # m.q is q1..q8
    u3, u4, u5, u6, u7, u8 = m.u
    op = dict.fromkeys(m.q, 0.0)
    op[q5] = sm.pi / 10
    op.update({u3: 0, u4: 0, u5: 0, u6: -v / 0.3, u7: 0, u8: -v / 0.35})
    op.update({q.diff(t): 0 for q in m.q})
    op.update({q1.diff(t): v, q6.diff(t): -v / 0.3, q8.diff(t): -v / 0.35})
    op.update({u.diff(t): 0 for u in m.u})
    op.update({m.T_roll: 0, m.T_steer: 0})
    start = time.perf_counter()
    linearizer = kane.to_linearizer(linear_solver="CRAMER")
    setup = time.perf_counter() - start
    mass, a, _ = linearizer.linearize(op_point=[op, constants], A_and_B=False)
    perm = linearizer.perm_mat
    matrix = np.array(perm.T * mass.evalf().LUsolve(a.evalf()), dtype=float)
    queue.put((setup, time.perf_counter() - start, matrix))


def bicycle(model, derivation: float, repeat: int, sympy_timeout: float) -> None:
    from multibody.demos import lean_steer_matrix, weave_and_capsize_speeds
    from multibody.models.whipple_bicycle import whipple_bicycle

    sys = whipple_bicycle(model)
    point = {"q4": 0.0, "q7": 0.0, "u4": 0.0, "u7": 0.0, "u6": -5.0 / 0.3}
    start = time.perf_counter()
    lin = sys.linearize(point)
    first = time.perf_counter() - start
    per_call = best_of(lambda: sys.linearize(point), repeat)
    errors = []
    for v, row in TABLE_2.items():
        if row is None:
            continue
        re, im, capsize, castering = row
        expected = np.sort_complex([re + 1j * im, re - 1j * im, capsize, castering])
        got = np.sort_complex(np.linalg.eigvals(lean_steer_matrix(sys, v)))
        errors.append(np.abs(got - expected).max())
    v_weave, v_capsize = weave_and_capsize_speeds(sys)
    print(f"Whipple bicycle ({len(sys.states)} states, {len(lin.states)} independent):")
    print(f"  derivation (Kane's method, sympy) {derivation:.1f} s")
    print(f"  multibody linearize: first {first:.1f} s (code generation and compiling, or the "
          f"cache), then {per_call * 1e3:.2f} ms (best of {repeat})")
    print(f"  eigenvalues v = 1..10 m/s vs Table 2: max abs error {max(errors):.1e}")
    print(f"  weave speed {v_weave:.14f} (error {v_weave - 4.29238253634111:.1e}), capsize "
          f"speed {v_capsize:.14f} (error {v_capsize - 6.02426201538837:.1e})")
    if sympy_timeout <= 0:
        print("  sympy Linearizer: skipped (--sympy-timeout 0)")
        return
    queue = multiprocessing.get_context("spawn").Queue()
    process = multiprocessing.get_context("spawn").Process(target=_sympy_bicycle,
                                                           args=(queue,))
    start = time.perf_counter()
    process.start()
    process.join(sympy_timeout)
    if process.is_alive():
        process.terminate()
        process.join()
        print(f"  sympy Linearizer (numeric point, v = 5): not finished after "
              f"{time.perf_counter() - start:.0f} s (stopped)")
        return
    setup, seconds, a_sympy = queue.get()
    difference = np.abs(lin.A - a_sympy).max()
    rows = [lin.state_names.index(n) for n in ("q4", "q7", "u4", "u7")]
    values = np.sort_complex(np.linalg.eigvals(a_sympy[np.ix_(rows, rows)]))
    print(f"  sympy Linearizer (numeric point, v = 5): {seconds:.1f} s ({setup:.1f} s of it "
          f"to_linearizer), max |A - A_sympy| = {difference:.1e}; sympy's roll/steer "
          f"eigenvalues {np.array2string(values, precision=6)} (Table 2: -14.078390, "
          "-0.775342 +- 4.464868j, -0.322866)")


def events() -> None:
    from multibody import Event
    from multibody.models import mass_spring_damper

    sys = mass_spring_damper(k=1.0)
    sys.times = np.linspace(0.0, 2.0, 3)
    x = sys.states[0]
    print("event time errors, x'' = -x, x(0) = 1, zero at pi/2 (direction -1):")
    tolerances = ((1e-3, 1e-6), (1e-6, 1e-9), (1e-10, 1e-12))
    print("  method  " + "".join(f"  rtol {r:g}".ljust(16) for r, _ in tolerances))
    for method in ("RK45", "DOP853", "LSODA", "BDF", "Radau"):
        cells = []
        for rtol, atol in tolerances:
            sys.integrate(method=method, rtol=rtol, atol=atol,
                          events=[Event(x, direction=-1, terminal=True)])
            cells.append(f"  {sys.results.events['t'][0] - np.pi / 2: .2e}".ljust(16))
        print(f"  {method:7s}" + "".join(cells))


def drift(model) -> None:
    from multibody.models import four_bar, whipple_bicycle

    sys = four_bar(q1=1.0, duration=10.0)
    print("constraint drift (largest |residual| along the run):")
    for rtol in (1e-6, 1e-9, 1e-12):
        sys.integrate(rtol=rtol, atol=rtol)
        residual = np.abs(sys.results.residuals)
        print(f"  four-bar, 10 s, rtol = atol = {rtol:g}: configuration "
              f"{residual[:, :2].max():.1e}, velocity {residual[:, 2:].max():.1e}")
    bike = whipple_bicycle(model, speed=5.0)
    for rtol in (1e-6, 1e-9, 1e-12):
        bike.integrate(rtol=rtol, atol=rtol)
        residual = np.abs(bike.results.residuals)
        print(f"  bicycle, 5 m/s, 5 s, rtol = atol = {rtol:g}: configuration "
              f"{residual[:, 0].max():.1e}, velocity {residual[:, 1:].max():.1e}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=20)
    parser.add_argument("--sympy-timeout", type=float, default=900.0,
                        help="seconds to let sympy's Linearizer run on the bicycle (0: skip)")
    args = parser.parse_args()
    from multibody.models.whipple_bicycle import derive

    seed(args.repeat)
    events()
    start = time.perf_counter()
    model = derive()
    derivation = time.perf_counter() - start
    drift(model)
    bicycle(model, derivation, args.repeat, args.sympy_timeout)


if __name__ == "__main__":
    main()
