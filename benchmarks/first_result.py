"""From ``System(...)`` to the first result on an empty compile cache (issue 17, item 5).

Every measurement is a fresh Python process with its own empty
``MULTIBODY_CACHE_DIR``; the model's SymPy derivation is done before the
clock starts (it is the model's, not multibody's). Measured:

- first integrate: ``System(...)`` (with constants, initial conditions and
  times) to the first ``integrate()`` returning, default settings;
- bicycle: ``whipple_bicycle(derived)`` to the first ``linearize()`` +
  ``eigenvalues()``;
- optimized ready: from the same start until the -O2 library built in the
  background is in use (``CEngine.wait_optimized()``);
- warm: a new ``System(...)`` of the same model in the same process once the
  optimized library is in use, to the first ``integrate()`` (the cache hit);
- new process: a second fresh process on the same cache (the optimized library
  published), ``System(...)`` to the first ``integrate()``, its imports of
  multibody's compiled-engine modules included.

Each row is run in two settings: ``MULTIBODY_QUICK=0`` (the optimized
library is compiled before the first result: the behaviour before this
change) and the default (a quick library first: tcc when installed, else
gcc -O0). ``--baseline SRC`` measures another source tree (e.g. main's
``src``) as a third column. A second table compares the options per model:
compile time of the whole library with tcc, gcc -O0, -O1, -O2 and the time
of one ``integrate()`` with each library, and the NumPy engine (lambdify, an
interpreter of the same expressions) as the no-compiler option.

Run::

    PYTHONPATH=src python benchmarks/first_result.py [--repeat 3] [--baseline /path/src]

and it prints the tables and writes ``benchmarks/FIRST_RESULT.md`` (medians).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
SRC = HERE.parent / "src"

MODELS = ["sympy msd (1 mass)", "sympy 3 masses, gravity, forces", "sympy cart + 3 links",
          "sympy rolling disc", "seed (multidof_holonomic)", "sympy cart + 9 links",
          "bicycle", "bicycle eigenvalues"]


def _rolling_disc():
    """SymPy's test_kane.py rolling disc (4 coordinates, 3 speeds + 3 auxiliary... as there)."""
    import sympy as sm
    import sympy.physics.mechanics as me

    q1, q2, q3 = me.dynamicsymbols("q1 q2 q3")
    u1, u2, u3 = me.dynamicsymbols("u1 u2 u3")
    r, m, g = sm.symbols("r m g")
    N = me.ReferenceFrame("N")
    Y = N.orientnew("Y", "Axis", [q1, N.z])
    L = Y.orientnew("L", "Axis", [q2, Y.x])
    R = L.orientnew("R", "Axis", [q3, L.y])
    w_R_N_qd = R.ang_vel_in(N)
    R.set_ang_vel(N, u1 * L.x + u2 * L.y + u3 * L.z)
    C = me.Point("C")
    C.set_vel(N, 0)
    Dmc = C.locatenew("Dmc", r * L.z)
    Dmc.v2pt_theory(C, N, R)
    I = me.inertia(L, m / 4 * r**2, m / 2 * r**2, m / 4 * r**2)
    kd = [me.dot(R.ang_vel_in(N) - w_R_N_qd, uv) for uv in L]
    BodyD = me.RigidBody("BodyD", Dmc, R, m, (I, Dmc))
    kane = me.KanesMethod(N, q_ind=[q1, q2, q3], u_ind=[u1, u2, u3], kd_eqs=kd)
    kane.kanes_equations([BodyD], [(Dmc, -m * g * Y.z)])
    return kane, {q2: 0.1, u1: 0.0, u2: 4.0, u3: 0.2}


def _derive(name):
    """(build, derived): ``build(derived)`` makes the System (the timed part)."""
    import numpy as np
    from sympy.physics.mechanics import models as sympy_models

    from multibody import System

    def plain(kane, initial=None):
        def build(kane):
            system = System(kane)
            system.constants = dict.fromkeys(system.constants_symbols, 1.0)
            system.specifieds = dict.fromkeys(system.specifieds_symbols, 0.0)
            system.initial_conditions = initial or {}
            system.times = np.linspace(0.0, 10.0, 1001)
            return system
        return build, kane

    if name == "sympy msd (1 mass)":
        return plain(sympy_models.multi_mass_spring_damper(1))
    if name == "sympy 3 masses, gravity, forces":
        return plain(sympy_models.multi_mass_spring_damper(3, True, True))
    if name == "sympy cart + 3 links":
        kane = sympy_models.n_link_pendulum_on_cart(3, True, True)
        return plain(kane, dict.fromkeys(kane.q, 0.1))
    if name == "sympy cart + 9 links":
        kane = sympy_models.n_link_pendulum_on_cart(9, True, False)
        return plain(kane, dict.fromkeys(kane.q, 0.1))
    if name == "sympy rolling disc":
        kane, initial = _rolling_disc()
        return plain(kane, initial)
    if name == "seed (multidof_holonomic)":
        from multibody.models import multidof_holonomic
        from multibody.models.multidof_holonomic import derive
        return multidof_holonomic, derive()
    if name in ("bicycle", "bicycle eigenvalues"):
        from multibody.models import whipple_bicycle
        from multibody.models.whipple_bicycle import derive
        return whipple_bicycle, derive()
    raise ValueError(name)


def _cpu() -> float:
    """CPU seconds of this process and of its finished children (the compilers waited for)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _child(name: str) -> dict:
    """One cold measurement in this (fresh) process; the cache folder is the env's."""
    build, derived = _derive(name)
    out = {}
    cpu = _cpu()
    start = time.perf_counter()
    system = build(derived)
    if name == "bicycle eigenvalues":
        system.linearize().eigenvalues()
        out["first eigenvalues"] = time.perf_counter() - start
        out["cpu"] = _cpu() - cpu
        out.update(_warm(name, (build, derived), "warm"))
        return out
    system.integrate()
    out["first integrate"] = time.perf_counter() - start
    out["cpu"] = _cpu() - cpu
    engines = list(system._engines.values())
    waiter = getattr(engines[0], "wait_optimized", None) if engines else None
    if waiter is not None:
        waiter()
    out["optimized ready"] = time.perf_counter() - start
    out.update(_warm(name, (build, derived), "warm"))
    return out


def _warm(name: str, derivation=None, label: str = "new process") -> dict:
    build, derived = derivation or _derive(name)
    start = time.perf_counter()
    system = build(derived)
    if name == "bicycle eigenvalues":
        system.linearize().eigenvalues()
    else:
        system.integrate()
    return {label: time.perf_counter() - start}


def _run(kind: str, name: str, cache: str, env: dict, src: Path) -> dict:
    env = dict(os.environ, **env, MULTIBODY_CACHE_DIR=cache, PYTHONPATH=str(src))
    done = subprocess.run([sys.executable, __file__, f"--{kind}", name], env=env,
                          capture_output=True, text=True, timeout=900)
    if done.returncode != 0:
        raise RuntimeError(f"{kind} {name} failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def _measure(name: str, env: dict, src: Path, repeat: int) -> dict:
    rows: dict[str, list] = {}
    for _ in range(repeat):
        cache = tempfile.mkdtemp(prefix="mb-first-")
        try:
            for key, value in _run("child", name, cache, env, src).items():
                rows.setdefault(key, []).append(value)
            for key, value in _run("warm", name, cache, env, src).items():
                rows.setdefault(key, []).append(value)
        finally:
            shutil.rmtree(cache, ignore_errors=True)
    return {key: statistics.median(values) for key, values in rows.items()}


def _options(name: str) -> dict:
    """Per compiler: seconds to compile the model's library, and one integrate() with it."""
    import sympy  # noqa: F401

    from multibody.codegen.c_engine import CEngine
    from multibody.codegen.compile import Compiler, find_compiler

    os.environ["MULTIBODY_QUICK"] = "0"
    build, derived = _derive(name)
    system = build(derived)
    gcc = find_compiler()
    compilers = {"gcc -O2": gcc}
    for level in ("-O1", "-O0"):
        compilers[f"gcc {level}"] = Compiler(gcc.path, gcc.version, (level, "-fno-math-errno"))
    if shutil.which("tcc"):
        compilers["tcc"] = Compiler(os.path.realpath(shutil.which("tcc")), "tcc", ())
    out = {}
    import multibody.system as system_module

    for label, compiler in compilers.items():
        os.environ["MULTIBODY_CACHE_DIR"] = tempfile.mkdtemp(prefix="mb-opt-")
        engine = CEngine(system.equations, {}, compiler)       # generates once (not timed)
        folder = Path(tempfile.mkdtemp(prefix="mb-opt-build-"))
        engine._build_rhs(folder)                               # warms the code generation
        start = time.perf_counter()
        engine._build_rhs(folder, compiler)
        compile_s = time.perf_counter() - start
        original = system_module.build_engine
        system_module.build_engine = lambda eom, expressions, backend, c=compiler: \
            CEngine(eom, expressions, c)
        system._engines.clear()
        try:
            system.integrate()
            start = time.perf_counter()
            system.integrate()
            run_s = time.perf_counter() - start
        finally:
            system_module.build_engine = original
        out[label] = (compile_s, run_s)
        shutil.rmtree(folder, ignore_errors=True)
        shutil.rmtree(os.environ["MULTIBODY_CACHE_DIR"], ignore_errors=True)
    system.backend = "numpy"
    system._engines.clear()
    start = time.perf_counter()
    system.integrate()
    out["NumPy (lambdify)"] = (None, time.perf_counter() - start)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--child")
    parser.add_argument("--warm")
    parser.add_argument("--options-child")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--baseline", type=Path, help="another src tree to measure as 'before'")
    parser.add_argument("--models", nargs="*", default=MODELS)
    parser.add_argument("--no-options", action="store_true")
    args = parser.parse_args()
    if args.child:
        print(json.dumps(_child(args.child)))
        return
    if args.warm:
        print(json.dumps(_warm(args.warm)))
        return
    if args.options_child:
        print(json.dumps(_options(args.options_child)))
        return

    settings = [("optimized first (MULTIBODY_QUICK=0)", {"MULTIBODY_QUICK": "0"}, SRC),
                ("quick first (default)", {}, SRC)]
    if args.baseline:
        settings.insert(0, (f"baseline {args.baseline}", {}, args.baseline))
    results = {}
    for name in args.models:
        for label, env, src in settings:
            results[name, label] = _measure(name, env, src, args.repeat)
            print(name, "|", label, "|",
                  ", ".join(f"{k} {v:.3f} s" for k, v in results[name, label].items()),
                  flush=True)
    options = {}
    if not args.no_options:
        for name in args.models:
            if name.startswith("bicycle"):
                continue
            env = dict(os.environ, MULTIBODY_CACHE_DIR=tempfile.mkdtemp(prefix="mb-opt-"),
                       PYTHONPATH=str(SRC))
            done = subprocess.run([sys.executable, __file__, "--options-child", name], env=env,
                                  capture_output=True, text=True, timeout=1800)
            if done.returncode != 0:
                print(f"options {name} failed:\n{done.stderr[-2000:]}")
                continue
            options[name] = json.loads(done.stdout.strip().splitlines()[-1])
            print(name, "|", ", ".join(
                f"{k}: compile {'-' if c is None else f'{c:.3f}'} s, integrate {r * 1e3:.1f} ms"
                for k, (c, r) in options[name].items()), flush=True)
    _write(results, settings, options, args.repeat)


def _write(results, settings, options, repeat) -> None:
    def cell(value):
        return "-" if value is None else f"{value:.2f}"

    lines = ["# First result on an empty cache (issue 17, item 5)", "",
             (f"Made by `benchmarks/first_result.py` (median of {repeat}; each a fresh process "
              f"with an empty cache); {platform.processor() or platform.machine()}, "
              f"{os.cpu_count()} cores, Python {platform.python_version()}, "
              f"tcc {'installed' if shutil.which('tcc') else 'not installed'}. "
              "Seconds from `System(...)` (the model's SymPy derivation done before) "
              "to the first `integrate()`; for the bicycle also to its first "
              "`linearize().eigenvalues()`; 'optimized' is when the -O2 library is in use; "
              "'warm' a new `System` in the same process on the warm cache, 'new process' the "
              "same in a fresh process. "
              "'its CPU': CPU seconds of the first result (the process and the compilers it "
              f"waited for); on a loaded machine (load average {os.getloadavg()[0]:.1f} at the "
              "end) the wall times are longer by the waits for a core."), "",
             "Command: `PYTHONPATH=src python benchmarks/first_result.py "
             + " ".join(sys.argv[1:]) + "`" + (" ('baseline': that source tree, another "
                                               "version of multibody)." if "--baseline" in
                                               sys.argv else ""), ""]
    header = ("| model | setting | first eigenvalues | first integrate | its CPU | optimized | "
              "warm | new process |")
    lines += [header, "|---|---|---|---|---|---|---|---|"]
    for (name, label), row in results.items():
        lines.append(f"| {name} | {label} | {cell(row.get('first eigenvalues'))} | "
                     f"{cell(row.get('first integrate'))} | {cell(row.get('cpu'))} | "
                     f"{cell(row.get('optimized ready'))} "
                     f"| {row['warm'] * 1e3:.0f} ms | {row['new process'] * 1e3:.0f} ms |")
    if options:
        lines += ["", "## The options, per model", "",
                  ("Compile: the whole library (model, solver, integrators) from its written "
                   "source, seconds. Integrate: one `integrate()` (10 s, 1001 outputs, "
                   "default 'auto') with that library, warm, ms. NumPy: the lambdify engine "
                   "(an interpreter of the same expressions: no compiler)."), ""]
        labels = list(next(iter(options.values())))
        lines.append("| model | " + " | ".join(labels) + " |")
        lines.append("|---|" + "---|" * len(labels))
        for name, row in options.items():
            cells = []
            for label in labels:
                c, r = row.get(label, (None, None))
                cells.append(("" if c is None else f"{c:.3f} s / ") + f"{r * 1e3:.1f} ms")
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
    (HERE / "FIRST_RESULT.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
