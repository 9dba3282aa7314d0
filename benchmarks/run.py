"""Benchmark multibody against PyDy 0.9.4 and a hand-written C reference (issue 3, item 4).

One command, one process (plus a few short subprocesses for the fresh-process
start-up targets)::

    .venv/bin/python benchmarks/run.py                # seed + n = 1 ... 32, minutes
    .venv/bin/python benchmarks/run.py --quick        # seed + n <= 4, a fast check
    .venv/bin/python benchmarks/run.py --max-n 8 --out benchmarks/RESULTS.md

Cases: (a) the seed (PyDy's multidof-holonomic example, its inputs the seed's
Python function ``F = 5 sin 2 pi t, T = 10 cos 2 pi t``, 500 times over 20 s)
and (b) the n-link pendulum on a cart (10 s at 1001 times, links tilted
0.1 rad, F = 0), PyDy's model ``pydy.models.n_link_pendulum_on_cart`` against
``multibody.models.n_link_pendulum_on_cart`` (PyDy measures its angles from
the horizontal, multibody from straight down: PyDy's initial angles are
``0.1 - pi/2`` and its trajectories are shifted back before comparing).

Columns: PyDy with the lambdify and the Cython generators, and multibody with
each engine ``System(..., backend=...)`` accepts (discovered with
:func:`inspect.signature`; 'n/a' where there is none). Accuracy settings are
each package's defaults (PyDy: ``odeint`` rtol = atol = 1.49e-8; multibody:
``method='auto'``, which is DOP853 at its default rtol = atol = 1e-9). The
hand-written C reference is Dormand-Prince 5(4) at rtol = atol = 1e-9, so the
ratio to it is taken with multibody's ``method='RK45'`` at the same tolerances.

Stages (seconds):

- derivation: KanesMethod.kanes_equations, the same SymPy work for both sides
  (the PyDy model function derives too), timed once per side.
- codegen cold / warm: from the formed KanesMethod to a function ready to
  integrate: ``System(...)`` + PyDy's ``generate_ode_function`` / multibody's
  first ``rhs()`` (which builds the engine), with an empty
  ``MULTIBODY_CACHE_DIR`` (cold) and then again in a new ``System`` with the
  same directory (warm). PyDy and the NumPy engine have no cache: their warm
  figure is simply a second build.
- rhs: one evaluation of the function the integrator calls, best of many.
- integrate: ``integrate()`` with the code already built, best of repeats.
- pipeline: derivation + codegen cold + the first ``integrate()``.

Ratios are PyDy's time over multibody's (``12x`` = multibody 12 times faster).
Benchmarks only measure: the tests never time anything.
"""

from __future__ import annotations

import argparse
import contextlib
import inspect
import json
import math
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
FULL_NS = (1, 2, 4, 8, 12, 16, 24, 32)
QUICK_NS = (1, 2, 4)
COLUMN_LIMIT_S = 300.0  # stop a column for larger n once one case took longer
STAGES = ("derivation", "codegen cold", "codegen warm", "rhs", "integrate", "pipeline",
          "max |dx| vs PyDy-Cython")


NOTES = """## How to read it

- Times are wall-clock seconds on one process, the best of repeats for the
  fast stages (rhs: of batches of calls; integrate: of 3 to 7 runs, or the one
  run when it took over 3 s); ratios are PyDy's time over multibody's, measured in the same run
  (`12x` = multibody 12 times faster; below 1x multibody is slower).
- derivation: `kanes_equations()` (best of 3 when under 1 s); for the seed both sides run the
  seed's own SymPy code once (one figure), for the n-link each side derives its model.
- codegen cold / warm: `System(...)` + PyDy's `generate_ode_function(generator=...)`
  or multibody's first `rhs()` (which builds the engine), with an empty
  `MULTIBODY_CACHE_DIR`, then again in a new `System` with the same directory.
  PyDy and the NumPy engine have no cache, so their warm figure is just a second
  build (PyDy's is not repeated, = cold, when the first took over 10 s).
- rhs: the function the integrator calls (PyDy's generated `rhs(x, t, r, p)`,
  which calls the seed's input function; multibody's `Engine.rhs` with the
  input plan's values, through `System._prepare`).
- integrate: `integrate()` with the code built; PyDy: `odeint`, rtol = atol =
  1.49e-8 (its defaults); multibody: its defaults, `method='auto'` (DOP853 at
  rtol = atol = 1e-9). "integrate, RK45": the seed with `method='RK45'` at the
  same tolerances, the method and tolerances of the hand-written C reference.
  For the seed, multibody's inputs are the seed's Python function, compiled in
  by tracing (`System.trace_inputs`, on by default); the row "integrate,
  inputs called back" is the same with tracing off.
- pipeline: derivation + codegen cold + the first `integrate()`.
- The seed's inputs are the seed's Python function. PyDy calls it at every
  rhs evaluation (its rhs and integrate include that call); multibody traces it
  into the generated code (its rhs and integrate do not). That is the target's
  "inputs as in the seed". The like-for-like figure with the function called
  back on both sides is the row "integrate, inputs called back" against PyDy's
  integrate.
- codegen cold is cold for multibody's compile cache (an empty
  `MULTIBODY_CACHE_DIR`), not for SymPy's own cache, which earlier columns in
  the same process have warmed.
- max |dx| vs PyDy-Cython: largest difference between the trajectories, a
  sanity check only (different integrators and tolerances; the long chains are
  chaotic, so their trajectories drift apart in 10 s).
- The fresh-process targets run `System(...)` + the first `integrate()` of the
  seed in a new Python process (the derivation before the clock starts), with
  a new empty `MULTIBODY_CACHE_DIR` (cold) and then the same one again (warm);
  medians of 3.
- "No stage worse than PyDy-Cython at any n": for every case and every stage
  (derivation, codegen cold and warm, rhs, integrate, pipeline), multibody's
  time over PyDy-Cython's is at most 1; the row shows the worst.
- A column stops for larger n once one of its cases took over 5 minutes.
- The machine is shared (2 cores, other jobs running), so single figures are
  noisy (between two runs a figure moved by up to 2x under load); ratios
  within one run are the figures to compare.
"""


# -- timing helpers --------------------------------------------------------------------

def clock(function):
    start = time.perf_counter()
    value = function()
    return time.perf_counter() - start, value


def clock_best(function, repeats: int = 3, under: float = 1.0):
    """Best of up to ``repeats`` runs when one takes under ``under`` seconds.

    For derivations: SymPy's cache, warmed by whichever side runs first,
    would otherwise favour the side measured second.
    """
    best, value = clock(function)
    if best < under:
        for _ in range(repeats - 1):
            elapsed, value = clock(function)
            best = min(best, elapsed)
    return best, value


def per_call(function, budget: float = 0.3) -> float:
    """Best time of one call, over batches that each last >= ~10 ms.

    The best rather than the median: the machine is shared, and other jobs
    only ever add time.
    """
    function()
    once, _ = clock(function)
    batch = max(1, int(0.01 / max(once, 1e-9)))
    samples = []
    deadline = time.perf_counter() + budget
    while len(samples) < 5 or (time.perf_counter() < deadline and len(samples) < 50):
        start = time.perf_counter()
        for _ in range(batch):
            function()
        samples.append((time.perf_counter() - start) / batch)
    return min(samples)


def repeated(function, first: float, budget: float = 3.0, most: int = 7) -> float:
    """Best of repeats of a run that already took ``first`` seconds once."""
    if first > budget:
        return first
    samples = []
    deadline = time.perf_counter() + budget
    while len(samples) < 3 or (time.perf_counter() < deadline and len(samples) < most):
        samples.append(clock(function)[0])
    return min(samples)


# -- the multibody side ----------------------------------------------------------------

@contextlib.contextmanager
def temporary_cache(prefix: str):
    """An empty ``MULTIBODY_CACHE_DIR`` for the block, removed after it."""
    cache = tempfile.mkdtemp(prefix=prefix)
    old = os.environ.get("MULTIBODY_CACHE_DIR")
    os.environ["MULTIBODY_CACHE_DIR"] = cache
    try:
        yield cache
    finally:
        if old is None:
            os.environ.pop("MULTIBODY_CACHE_DIR", None)
        else:
            os.environ["MULTIBODY_CACHE_DIR"] = old
        shutil.rmtree(cache, ignore_errors=True)


def multibody_backends() -> list[str | None]:
    """Engines ``System`` can use: [None] (the default) if it takes no ``backend``."""
    from multibody import System

    if "backend" not in inspect.signature(System).parameters:
        return [None]
    found = []
    with temporary_cache("mb-bench-probe-"):  # not the user's cache
        for name in ("numpy", "c"):
            try:
                from multibody.models import mass_spring_damper
                probe = mass_spring_damper()
                System(probe.eom_method, constants=probe.constants,
                       initial_conditions=probe.initial_conditions, times=probe.times,
                       backend=name).rhs([1.0, 0.0])
                found.append(name)
            except Exception as error:  # not built, no compiler, ...
                print(f"  backend {name!r} unavailable: {error!r}", file=sys.stderr)
    return found


def column_name(backend: str | None) -> str:
    return f"mb {backend or 'numpy'}"


def make_system(kane, config: dict, backend: str | None):
    from multibody import System

    extra = {} if backend is None else {"backend": backend}
    return System(kane, constants=config["constants"], specifieds=config["specifieds"],
                  initial_conditions=config["initial_conditions"], times=config["times"],
                  **extra)


def engine_rhs(sys_):
    """The rhs the integrator calls, with its arguments (private API: see notes)."""
    try:
        times, p, x0, plan, engine = sys_._prepare()
        t0 = float(times[0])
        return lambda: engine.rhs(t0, x0, p, plan.values(x0, t0))
    except AttributeError:  # internals changed: fall back to the public, slower path
        x0 = np.array([sys_.initial_conditions.get(s, 0.0) for s in sys_.states])
        return lambda: sys_.rhs(x0, float(sys_.times[0]))


def measure_multibody(kane, config: dict, backend: str | None, derivation: float) -> dict:
    with temporary_cache("mb-bench-cache-"):
        x0 = np.array([config["initial_conditions"].get(s, 0.0) for s in config["states"]])

        def build():
            s = make_system(kane, config, backend)
            s.rhs(x0, float(config["times"][0]))
            return s
        cold, sys_ = clock(build)
        warm, sys_ = clock(build)
        rhs = per_call(engine_rhs(sys_))
        first, states = clock(sys_.integrate)
        integrate = repeated(sys_.integrate, first)
    return {"derivation": derivation, "codegen cold": cold, "codegen warm": warm,
            "rhs": rhs, "integrate": integrate, "pipeline": derivation + cold + first,
            "states": states, "system": sys_}


# -- the PyDy side ---------------------------------------------------------------------

def measure_pydy(kane, config: dict, generator: str, derivation: float) -> dict:
    from pydy.system import System as PyDySystem

    def build():
        s = PyDySystem(kane, constants=config["constants"],
                       specifieds=config["specifieds"],
                       initial_conditions=config["initial_conditions"],
                       times=config["times"])
        s.generate_ode_function(generator=generator)
        return s
    cold, sys_ = clock(build)
    # PyDy has no code cache: a second build is its "warm" figure. Skipped when
    # the first was slow, so one case cannot take ten minutes for nothing.
    warm = clock(build)[0] if cold < 10.0 else cold
    x0, args = sys_._prep_for_evaluate()
    x0 = np.asarray(x0, dtype=float)
    t0 = float(config["times"][0])
    function = sys_.evaluate_ode_function
    rhs = per_call(lambda: function(x0, t0, *args))
    first, states = clock(sys_.integrate)
    integrate = repeated(sys_.integrate, first)
    return {"derivation": derivation, "codegen cold": cold, "codegen warm": warm,
            "rhs": rhs, "integrate": integrate, "pipeline": derivation + cold + first,
            "states": np.asarray(states)}


# -- the cases -------------------------------------------------------------------------

def seed_case():
    """Both sides derive the seed with the seed's own KanesMethod code."""
    from multibody.models.multidof_holonomic import derive, multidof_holonomic

    derivation, model = clock(derive)
    configured = multidof_holonomic(model)  # the seed's numbers, from the model module
    config = {"constants": dict(configured.constants),
              "specifieds": dict(configured.specifieds),
              "initial_conditions": dict(configured.initial_conditions),
              "times": configured.times.copy(), "states": configured.states}
    # The same derivation serves both sides: it is the seed's SymPy code.
    return {"pydy": (model.kane, config, derivation, None),
            "multibody": (model.kane, config, derivation)}


def n_link_case(n: int):
    from pydy.models import n_link_pendulum_on_cart as pydy_n_link

    from multibody.models.n_link_pendulum_on_cart import derive

    derivation_mb, model = clock_best(lambda: derive(n, formed=True))
    # The numbers of multibody.models.n_link_pendulum_on_cart(n), given here
    # explicitly because PyDy's side needs them too.
    constants = dict.fromkeys(model.m, 1.0)
    constants.update(dict.fromkeys(model.l[1:], 1.0))
    constants[model.g] = 9.81
    times = np.linspace(0.0, 10.0, 1001)
    mb_config = {"constants": constants, "specifieds": {model.F: 0.0},
                 "initial_conditions": dict.fromkeys(model.q[1:], 0.1),
                 "times": times, "states": tuple(model.q) + tuple(model.u)}

    derivation_pydy, pydy_sys = clock_best(lambda: pydy_n_link(n))
    kane = pydy_sys.eom_method
    by_name = {str(s): s for s in pydy_sys.constants_symbols}
    p_constants = {by_name["g"]: 9.81}
    p_constants.update({by_name[f"m{i}"]: 1.0 for i in range(n + 1)})
    p_constants.update({by_name[f"l{i}"]: 1.0 for i in range(n)})
    p_states = pydy_sys.states
    p_ic = dict.fromkeys(p_states[1:n + 1], 0.1 - math.pi / 2)
    p_ic.update({s: 0.0 for s in p_states if s not in p_ic})
    p_config = {"constants": p_constants,
                "specifieds": dict.fromkeys(pydy_sys.specifieds_symbols, 0.0),
                "initial_conditions": p_ic, "times": times}

    def to_multibody(states):  # PyDy's angles from the horizontal -> from straight down
        shifted = np.array(states, dtype=float)
        shifted[:, 1:n + 1] += math.pi / 2
        return shifted
    return {"pydy": (kane, p_config, derivation_pydy, to_multibody),
            "multibody": (model.kane, mb_config, derivation_mb)}


# -- the C reference and the fresh-process targets -----------------------------------

def c_reference(repeats: int) -> dict | None:
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        return None
    build = Path(tempfile.mkdtemp(prefix="mb-bench-ref-"))
    exe = build / "seed"
    subprocess.run([compiler, "-O2", "-o", str(exe), str(HERE / "reference_c" / "seed.c"),
                    "-lm"], check=True)
    out = subprocess.run([str(exe), str(repeats)], check=True, capture_output=True,
                         text=True).stdout
    shutil.rmtree(build, ignore_errors=True)
    fields = {line.split()[0]: line.split()[1:] for line in out.strip().splitlines()}
    return {"integrate": float(fields["min_s"][0]), "steps": int(fields["steps"][0]),
            "final": np.array(fields["final"], dtype=float)}


FRESH_PROCESS = r"""
import json, sys, time
from multibody import System
from multibody.models.multidof_holonomic import derive, multidof_holonomic
backend = json.loads(sys.argv[1])
model = derive()                       # SymPy derivation: not part of the target
seed = multidof_holonomic(model)       # only to read the seed's numbers
config = dict(constants=dict(seed.constants), specifieds=dict(seed.specifieds),
              initial_conditions=dict(seed.initial_conditions), times=seed.times)
extra = {} if backend is None else {"backend": backend}
start = time.perf_counter()
sys_ = System(model.kane, **config, **extra)
sys_.integrate()
print(json.dumps(time.perf_counter() - start))
"""


def fresh_process(backend: str | None, cache: str) -> float:
    env = dict(os.environ, MULTIBODY_CACHE_DIR=cache)
    out = subprocess.run([sys.executable, "-c", FRESH_PROCESS, json.dumps(backend)],
                         check=True, capture_output=True, text=True, env=env).stdout
    return float(json.loads(out.strip().splitlines()[-1]))


def startup_targets(backend: str | None, runs: int = 3) -> tuple[float, float]:
    """Median over ``runs`` of (cold cache, warm cache) System(...) + first integrate()."""
    colds, warms = [], []
    for _ in range(runs):
        cache = tempfile.mkdtemp(prefix="mb-bench-fresh-")
        try:
            colds.append(fresh_process(backend, cache))
            warms.append(fresh_process(backend, cache))
        finally:
            shutil.rmtree(cache, ignore_errors=True)
    return statistics.median(colds), statistics.median(warms)


# -- the table -------------------------------------------------------------------------

def seconds(value) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, str):
        return value
    if value >= 1.0:
        return f"{value:.2f} s"
    if value >= 1e-3:
        return f"{value * 1e3:.2f} ms"
    return f"{value * 1e6:.1f} µs"


def ratio(pydy, ours) -> str:
    if not isinstance(pydy, float) or not isinstance(ours, float) or ours <= 0:
        return "n/a"
    r = pydy / ours
    return f"{r:.3g}x"


def table(rows: list[list[str]], header: list[str]) -> str:
    widths = [max(len(header[i]), *(len(r[i]) for r in rows)) for i in range(len(header))]
    line = "| " + " | ".join(h.ljust(w) for h, w in zip(header, widths)) + " |"
    rule = "|" + "|".join("-" * (w + 2) for w in widths) + "|"
    body = ["| " + " | ".join(c.ljust(w) for c, w in zip(r, widths)) + " |" for r in rows]
    return "\n".join([line, rule, *body])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="the seed and n <= 4 only")
    parser.add_argument("--max-n", type=int, default=32, help="largest n-link case (32)")
    parser.add_argument("--out", type=Path, default=None,
                        help="write the table and the command to this Markdown file")
    args = parser.parse_args(argv)
    ns = [n for n in (QUICK_NS if args.quick else FULL_NS) if n <= args.max_n]
    command = "python benchmarks/run.py " + " ".join(argv if argv is not None else sys.argv[1:])

    import pydy
    import sympy

    import multibody
    backends = multibody_backends()
    mb_columns = [column_name(b) for b in backends]
    if "mb c" not in mb_columns:
        mb_columns.append("mb c")  # shown as n/a until the C engine exists
    columns = ["PyDy-lambdify", "PyDy-Cython", *mb_columns]
    stopped: set[str] = set()
    results: dict[str, dict[str, dict]] = {}

    cases = [("seed", seed_case)] + [(f"n={n}", lambda n=n: n_link_case(n)) for n in ns]
    for label, make in cases:
        print(f"== {label}", file=sys.stderr, flush=True)
        case = make()
        kane_p, config_p, derivation_p, to_mb = case["pydy"]
        kane_m, config_m, derivation_m = case["multibody"]
        row: dict[str, dict] = {}
        for column, generator in (("PyDy-lambdify", "lambdify"), ("PyDy-Cython", "cython")):
            if column in stopped:
                continue
            start = time.perf_counter()
            row[column] = measure_pydy(kane_p, config_p, generator, derivation_p)
            if to_mb is not None:
                row[column]["states"] = to_mb(row[column]["states"])
            if time.perf_counter() - start + derivation_p > COLUMN_LIMIT_S:
                stopped.add(column)
            print(f"   {column}: " + ", ".join(
                f"{k} {seconds(v)}" for k, v in row[column].items()
                if isinstance(v, float)), file=sys.stderr, flush=True)
        for backend in backends:
            column = column_name(backend)
            if column in stopped:
                continue
            start = time.perf_counter()
            row[column] = measure_multibody(kane_m, config_m, backend, derivation_m)
            if time.perf_counter() - start + derivation_m > COLUMN_LIMIT_S:
                stopped.add(column)
            print(f"   {column}: " + ", ".join(
                f"{k} {seconds(v)}" for k, v in row[column].items()
                if isinstance(v, float)), file=sys.stderr, flush=True)
        reference = row.get("PyDy-Cython", {}).get("states")
        for values in row.values():
            if reference is not None and values["states"].shape == reference.shape:
                dx = np.max(np.abs(values["states"] - reference))
                values["max |dx| vs PyDy-Cython"] = f"{dx:.1e}"
        if label == "seed":
            # The seed with tracing off: the input function called back each step.
            for backend in backends:
                column = column_name(backend)
                sys_ = row[column]["system"]
                sys_.trace_inputs = False
                first = clock(sys_.integrate)[0]
                row[column]["integrate, inputs called back"] = repeated(sys_.integrate, first)
                sys_.trace_inputs = True
                # The hand-written C reference is Dormand-Prince 5(4) at 1e-9: the
                # ratio to it is measured with the same method and tolerances.
                rk45 = lambda: sys_.integrate(method="RK45")
                first = clock(rk45)[0]
                row[column]["integrate, RK45"] = repeated(rk45, first)
        results[label] = row

    # ---- the table
    rows = []
    seed_only = ["integrate, inputs called back", "integrate, RK45"]
    stage_names = list(STAGES[:5]) + seed_only + list(STAGES[5:])
    for label, row in results.items():
        for stage in stage_names:
            if stage in seed_only and label != "seed":
                continue
            cells = [label, stage]
            for column in columns:
                if column in row:
                    value = row[column].get(stage)
                    cells.append("—" if value is None and stage.startswith("integrate, ")
                                 else seconds(value))
                else:
                    cells.append("stopped" if column in stopped else "n/a")
            for column in mb_columns:
                ours = row.get(column, {}).get(stage)
                cells.append(ratio(row.get("PyDy-lambdify", {}).get(stage), ours) + " / "
                             + ratio(row.get("PyDy-Cython", {}).get(stage), ours))
            rows.append(cells)
    header = ["case", "stage", *columns,
              *(f"{c} speed-up: vs PyDy-lambdify / vs PyDy-Cython" for c in mb_columns)]
    main_table = table(rows, header)

    # ---- the targets
    ref = c_reference(201)
    targets = []

    def target(name, value, limit, passed):
        targets.append([name, value, limit, "PASS" if passed else "FAIL"])

    seed = results["seed"]
    for backend in backends:
        column = column_name(backend)
        ours = seed[column]["integrate"]
        lam = seed["PyDy-lambdify"]["integrate"] / ours
        cy = seed["PyDy-Cython"]["integrate"] / ours
        target(f"seed integrate(), {column}: PyDy-lambdify / multibody", f"{lam:.3g}x",
               ">= 200x", lam >= 200)
        target(f"seed integrate(), {column}: PyDy-Cython / multibody", f"{cy:.3g}x",
               ">= 100x", cy >= 100)
        if ref is not None:
            r = seed[column]["integrate, RK45"] / ref["integrate"]
            target(f"seed integrate(method='RK45'), {column}: multibody / hand-written C "
                   "(the same method and tolerances)", f"{r:.3g}x", "<= 2x", r <= 2)
            diff = float(np.max(np.abs(seed[column]["states"][-1] - ref["final"])))
            target(f"seed final state, {column} vs hand-written C", f"{diff:.1e}",
                   "<= 1e-6", diff <= 1e-6)
        cold, warm = startup_targets(backend)
        target(f"seed fresh process, warm cache, {column}: System(...) + first integrate()",
               seconds(warm), "<= 0.1 s", warm <= 0.1)
        target(f"seed fresh process, cold cache, {column}: System(...) + first integrate()",
               seconds(cold), "<= 1.5 s", cold <= 1.5)
        big = max((n for n in ns if f"n={n}" in results and column in results[f"n={n}"]
                   and "PyDy-Cython" in results[f"n={n}"]), default=None)
        if big is not None:
            r_big, b = results[f"n={big}"], f"n={big}"
            for stage, limit in (("codegen cold", 0.5), ("rhs", 0.5), ("integrate", 0.3)):
                q = r_big[column][stage] / r_big["PyDy-Cython"][stage]
                target(f"{b} {stage}, {column} / PyDy-Cython" + ("" if big == 32 else
                       " (target is for n=32)"), f"{q:.3g}", f"<= {limit}", q <= limit)
        worst, where = 0.0, ""
        for label, row in results.items():
            if column not in row or "PyDy-Cython" not in row:
                continue
            for stage in STAGES[:6]:
                q = row[column][stage] / row["PyDy-Cython"][stage]
                if q > worst:
                    worst, where = q, f"{label} {stage}"
        target(f"no stage worse than PyDy-Cython at any n, {column} (worst: {where})",
               f"{worst:.3g}", "<= 1", worst <= 1.0)
    if "mb c" not in [column_name(b) for b in backends]:
        targets.append(["targets for mb c", "n/a", "", "n/a (no C engine on this branch)"])
    targets_table = table(targets, ["target", "measured", "limit", "result"])

    extra = []
    if ref is not None:
        extra.append(f"Hand-written C reference (benchmarks/reference_c/seed.c, cc -O2): "
                     f"integrate() {seconds(ref['integrate'])} best of 201 runs, "
                     f"{ref['steps']} accepted steps.")
    environment = (f"Python {platform.python_version()}, SymPy {sympy.__version__}, NumPy "
                   f"{np.__version__}, PyDy {pydy.__version__}, multibody "
                   f"{getattr(multibody, '__version__', '?')}; {platform.machine()}, "
                   f"{os.cpu_count()} cores; {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
    stopped_note = (f"Columns stopped after a case passed {COLUMN_LIMIT_S:.0f} s: "
                    f"{', '.join(sorted(stopped))}." if stopped else "")
    text = "\n\n".join(x for x in [
        "## Stages", main_table, "## Targets", targets_table, *extra, stopped_note,
        environment] if x)
    print(text)
    text = text + "\n\n" + NOTES.strip()
    if args.out is not None:
        args.out.write_text(f"# Benchmark results\n\nCommand (from the repository root):\n\n"
                            f"    .venv/bin/{command.strip()}\n\n{text}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
