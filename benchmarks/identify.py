"""Parameter identification (issue 20 item 3): System.identify beside plain SciPy least_squares.

Two problems, each from simulated data with Gaussian noise (seeded):

- the seed (multidof_holonomic): k, c, k_T from its six states at 200 times
  over 20 s, noise 0.01, started from k = 50, c = 8, k_T = 8;
- the seed again from a far guess (k = 300, c = 50, k_T = 80), where single
  shooting stops at a local minimum, with multiple shooting (20 segments);
- the oscillator (mass_spring_damper, c = 0.4, k = 4): c, k and the initial
  x, v from x alone at 101 times over 10 s, noise 0.01.

The baseline is what one writes by hand: ``scipy.optimize.least_squares``
with the same bounds and start, its residuals ``integrate() - data`` on the
system itself (constants and initial conditions set in place). Reported:
wall time (best of ``--repeats``, compiled library cached), iterations
(Jacobian evaluations), integrations (finite differences included) and the
largest error over the standard error (identify) of the values found.

Usage::

    python benchmarks/identify.py
    python benchmarks/identify.py --out benchmarks/OPTIMIZE.md    # append/replace its section
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from multibody.models import mass_spring_damper, multidof_holonomic
from multibody.models.mass_spring_damper import closed_form

SECTION = "## Parameter identification (System.identify)"


def problems() -> list[dict]:
    seed = multidof_holonomic()
    seed.times = np.linspace(0.0, 20.0, 200)
    exact = seed.integrate()
    seed_data = exact + np.random.default_rng(0).normal(0.0, 0.01, exact.shape)
    msd = mass_spring_damper(c=0.4, k=4.0, x0=1.0, v0=0.0)
    t = np.linspace(0.0, 10.0, 101)
    msd.times = t
    x = closed_form(t, 1.0, 0.4, 4.0, 0.7, 0.3)
    msd_data = (x + np.random.default_rng(1).normal(0.0, 0.01, x.shape))[:, None]
    return [
        dict(name="seed: k, c, k_T from 6 states x 200 times", system=seed,
             unknowns={"k": (1.0, 200.0), "c": (0.1, 50.0), "k_T": (0.1, 50.0)},
             guess={"k": 50.0, "c": 8.0, "k_T": 8.0}, truth=[60.0, 10.0, 10.0],
             data=seed_data, columns=list(range(6)), times=seed.times),
        dict(name="seed, far guess k = 300, c = 50, k_T = 80", system=seed,
             unknowns={"k": (1.0, 500.0), "c": (0.01, 100.0), "k_T": (0.01, 100.0)},
             guess={"k": 300.0, "c": 50.0, "k_T": 80.0}, truth=[60.0, 10.0, 10.0],
             data=seed_data, columns=list(range(6)), times=seed.times, segments=20),
        dict(name="oscillator: c, k, x0, v0 from x x 101 times", system=msd,
             unknowns={"c": (0.0, 5.0), "k": (0.1, 20.0), "x": (-2.0, 2.0), "v": (-2.0, 2.0)},
             guess={"c": 1.0, "k": 2.0, "x": 0.0, "v": 0.0}, truth=[0.4, 4.0, 0.7, 0.3],
             data=msd_data, columns=[0], times=t),
    ]


def baseline(p: dict) -> tuple[np.ndarray, int, int]:
    """Plain least_squares on integrate(), the system changed in place."""
    system = p["system"]
    names = list(p["unknowns"])
    states = {str(s)[:-3]: s for s in system.states}
    lo = [p["unknowns"][n][0] for n in names]
    hi = [p["unknowns"][n][1] for n in names]
    calls = [0]

    def residuals(x: np.ndarray) -> np.ndarray:
        calls[0] += 1
        for name, value in zip(names, x):
            if name in states:
                system.initial_conditions[states[name]] = value
            else:
                system.constants[name] = value
        return (system.integrate(progress=False)[:, p["columns"]] - p["data"]).ravel()

    fit = least_squares(residuals, [p["guess"][n] for n in names], bounds=(lo, hi))
    return fit.x, int(fit.njev), calls[0]


def ours(p: dict, segments: int | None = None) -> tuple[np.ndarray, int, int, np.ndarray, float]:
    system = p["system"]
    names = [str(s)[:-3] for s in system.states]
    data = {names[j]: p["data"][:, i] for i, j in enumerate(p["columns"])}
    fit = system.identify(p["unknowns"], data, p["times"], guess=p["guess"], segments=segments)
    return (np.array(list(fit.values.values())), fit.iterations, fit.evaluations,
            np.array(list(fit.standard_errors.values())), fit.sigma)


def best(run, repeats: int):
    times, out = [], None
    for _ in range(repeats):
        began = time.perf_counter()
        out = run()
        times.append(time.perf_counter() - began)
    return min(times), out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--out", type=Path, help="append (or replace) the section in this file")
    args = parser.parse_args()
    rows = [("| problem | method | wall | iterations | integrations | sigma | "
             "max \\|error\\| / SE |"), "|---|---|---:|---:|---:|---:|---:|"]
    for p in problems():
        p["system"].integrate(progress=False)          # compile (or load) first
        ics, constants = dict(p["system"].initial_conditions), dict(p["system"].constants)
        for segments in [None] + ([p["segments"]] if "segments" in p else []):
            wall_ours, (x, iterations, integrations, se, sigma) = best(
                lambda segments=segments: ours(p, segments), args.repeats)
            ratio = np.max(np.abs(x - p["truth"]) / se)
            method = "System.identify" + (f", segments={segments}" if segments else "")
            rows.append(f"| {p['name'] if segments is None else ''} | {method} | "
                        f"{wall_ours:.3f} s | {iterations} | {integrations} | {sigma:.4f} | "
                        f"{ratio:.3g} |")

        def run_baseline(p=p, ics=ics, constants=constants):
            p["system"].initial_conditions, p["system"].constants = ics, constants
            return baseline(p)

        wall_base, (xb, iterations, integrations) = best(run_baseline, args.repeats)
        p["system"].initial_conditions, p["system"].constants = ics, constants
        rows.append(f"| | least_squares on integrate() | {wall_base:.3f} s | {iterations} | "
                    f"{integrations} | | {np.max(np.abs(xb - p['truth']) / se):.3g} |")
    notes = [
        "", ("Single shooting: SciPy's `least_squares` (trust-region reflective, bounds, 2-point "
        "finite-difference Jacobian) on the compiled integrator (DOP853, rtol 1e-9) of a copy of "
        "the system; `x_scale='jac'`. `segments=`: multiple shooting first (each segment from "
        "the measured states, continuity defects penalized), then single shooting; iterations "
        "and the SE are the final single shooting's. Wall times best of "
        f"{args.repeats}, library cached. Made by `python benchmarks/identify.py`."),
    ]
    text = "\n".join(rows + notes)
    print(text)
    if args.out is not None:
        old = args.out.read_text() if args.out.exists() else ""
        kept = old.split(SECTION)[0].rstrip("\n")
        args.out.write_text(f"{kept}\n\n{SECTION}\n\n{text}\n")


if __name__ == "__main__":
    main()
