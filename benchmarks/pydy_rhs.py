"""The PyDy-style rhs: one call, and odeint driving it, multibody's against PyDy's.

    .venv/bin/python benchmarks/pydy_rhs.py [--out benchmarks/PYDY_RHS.md]

Models: PyDy's documentation example "three link conical pendulum" (12 states,
derived as the example derives it, ``tests/compat/pydy_doc_examples.py``),
whose function is made from the matrices, ``generate_ode_function(
kane.forcing_full, q, u, constants, mass_matrix=kane.mass_matrix_full,
generator=...)``; and PyDy's ``n_link_pendulum_on_cart(2, cart_force=True,
joint_torques=True)`` through ``System(kane).generate_ode_function(...)``
(6 states, 3 specified inputs as an array). The same call is timed with each
generator: multibody's 'cython' (its compiled C; no Cython involved) and
'lambdify', PyDy 0.9.4's 'cython' (needs Cython: ``pip install cython``, in
the bench extra; with the linear solver the example uses, 'sympy', and the
default 'numpy') and 'lambdify'. Per call: the best of 300 rounds of about
1 ms of calls, the functions taking turns (the machine is shared: the best
is the least disturbed). odeint: the
example's own run (600 outputs over 10 s, constants as a dict, odeint's
default tolerances), best of 15 taking turns, beside multibody's own
``integrate()`` (best of 5).
"""

from __future__ import annotations

import argparse
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
from scipy.integrate import odeint

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "compat"))


def per_call(cases: dict, rounds: int = 300, seconds: float = 0.001) -> dict:
    """Best time of one call, in seconds, of each ``{name: (function, args)}``.

    The cases take turns round after round, so a burst of load elsewhere on
    the machine hits them alike; each keeps its best round.
    """
    calls = {}
    for name, (function, args) in cases.items():
        function(*args)
        start, n = time.perf_counter(), 0
        while time.perf_counter() - start < seconds:
            function(*args)
            n += 1
        calls[name] = max(20, n)
    best = dict.fromkeys(cases, np.inf)
    for _ in range(rounds):
        for name, (function, args) in cases.items():
            start = time.perf_counter()
            for _ in range(calls[name]):
                function(*args)
            best[name] = min(best[name], (time.perf_counter() - start) / calls[name])
    return best


def best_of(function, repeats: int = 5) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def has_cython() -> bool:
    try:
        import Cython  # noqa: F401
    except ImportError:
        return False
    return True


def conical_rows(cython: bool) -> tuple[list, list]:
    from pydy.codegen.ode_function_generators import generate_ode_function as pydy_generate
    from pydy_doc_examples import three_link_conical_pendulum

    from multibody import System
    from multibody.codegen.ode_function_generators import generate_ode_function

    m = three_link_conical_pendulum()
    kane = m.kane
    args = (kane.forcing_full, m.q, m.u, m.param_syms)
    matrices = {"mass_matrix": kane.mass_matrix_full}
    functions = {
        "multibody 'cython'": generate_ode_function(*args, generator="cython",
                                                    linear_sys_solver="sympy", **matrices),
        "multibody 'lambdify'": generate_ode_function(*args, generator="lambdify", **matrices),
        "PyDy 'lambdify'": pydy_generate(*args, generator="lambdify", **matrices),
    }
    if cython:
        functions["PyDy 'cython', linear_sys_solver='sympy'"] = pydy_generate(
            *args, generator="cython", linear_sys_solver="sympy", **matrices)
        functions["PyDy 'cython', linear_sys_solver='numpy'"] = pydy_generate(
            *args, generator="cython", **matrices)
    p_dict = dict(zip(m.param_syms, m.param_vals))
    p_array = np.array(m.param_vals, dtype=float)
    x = m.x0 + 0.05
    times = per_call({(name, kind): (f, (x, 0.0, p))
                      for name, f in functions.items()
                      for kind, p in (("dict", p_dict), ("array", p_array))})
    calls = [(name, times[name, "dict"], times[name, "array"]) for name in functions]
    best = dict.fromkeys(functions, np.inf)
    for _ in range(15):
        for name, f in functions.items():
            best[name] = min(best[name],
                             best_of(lambda: odeint(f, m.x0, m.times, args=(p_dict,)), 1))
    runs = [(f"odeint, {name}", seconds) for name, seconds in best.items()]
    sys_ = System(kane, constants=p_dict, initial_conditions=dict(zip(m.q + m.u, m.x0)),
                  times=m.times)
    sys_.integrate()
    runs.append(("multibody integrate() (its own compiled loop, rtol = atol = 1e-9)",
                 best_of(sys_.integrate)))
    return calls, runs


def nlink_rows(cython: bool) -> list:
    from pydy.models import n_link_pendulum_on_cart
    from pydy.system import System as PyDySystem

    from multibody import System

    model = n_link_pendulum_on_cart(2, cart_force=True, joint_torques=True)
    constants = {c: 1.0 + 0.1 * i
                 for i, c in enumerate(sorted(model.constants_symbols, key=str))}
    ours, theirs = System(model.eom_method), PyDySystem(model.eom_method)
    functions = {
        "multibody 'cython'": ours.generate_ode_function(generator="cython"),
        "multibody 'lambdify'": ours.generate_ode_function(generator="lambdify"),
        "PyDy 'lambdify'": theirs.generate_ode_function(generator="lambdify"),
    }
    if cython:
        functions["PyDy 'cython'"] = theirs.generate_ode_function(generator="cython")
    x = np.linspace(-0.3, 0.4, 6)
    r = np.array([0.5, -0.2, 0.1])
    p_array = np.array([constants[c] for c in ours.constants_symbols])
    times = per_call({(name, kind): (f, (x, 0.0, r, p))
                      for name, f in functions.items()
                      for kind, p in (("dict", constants), ("array", p_array))})
    return [(name, times[name, "dict"], times[name, "array"]) for name in functions]


def table(rows) -> list[str]:
    lines = ["| function | p as a dict | p as an array |", "| --- | --- | --- |"]
    lines += [f"| {name} | {d * 1e6:.2f} µs | {a * 1e6:.2f} µs |" for name, d, a in rows]
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=str(HERE / "PYDY_RHS.md"))
    args = parser.parse_args(argv)
    cython = has_cython()
    calls, runs = conical_rows(cython)
    nlink = nlink_rows(cython)
    stamp = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    lines = [f"PyDy-style rhs, one call and odeint, {stamp}", "",
             ("Three link conical pendulum (PyDy's documentation example, 12 states), "
              "`generate_ode_function(kane.forcing_full, q, u, constants, "
              "mass_matrix=kane.mass_matrix_full, generator=...)`, one call `rhs(x, t, p)`:"),
             "", *table(calls), "",
             ("PyDy's `n_link_pendulum_on_cart(2, cart_force=True, joint_torques=True)` "
              "(6 states), `System(kane).generate_ode_function(generator=...)`, one call "
              "`rhs(x, t, r, p)` with `r` an array:"), "", *table(nlink), "",
             ("The example's odeint run (600 outputs over 10 s, `args=(constants_dict,)`, "
              "odeint's default tolerances):"), "", "| run | wall time |", "| --- | --- |"]
    lines += [f"| {name} | {seconds * 1e3:.2f} ms |" for name, seconds in runs]
    if not cython:
        lines += ["", ("PyDy's 'cython' rows are missing: Cython is not installed "
                       "(`pip install cython`).")]
    lines += ["", "Command: `.venv/bin/python benchmarks/pydy_rhs.py`"]
    text = "\n".join(lines) + "\n"
    Path(args.out).write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
