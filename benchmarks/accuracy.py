"""Accuracy figures of the seed and of the mass-spring-damper, printed as a table.

Run from the repository root::

    .venv/bin/python benchmarks/accuracy.py

- the largest difference, at the seed's 500 output times, from PyDy's trajectory
  (``tests/data/pydy_seed.npz``: PyDy's odeint at rtol = atol = 1e-12) for each of
  the seed's four ways of giving the inputs, and for the ``q1 = 5`` variant;
- the largest error of multibody's defaults and of PyDy's defaults against a
  tight reference (DOP853 at rtol = atol = 1e-13);
- the relative drift of the seed's mechanical energy over 20 s with ``c = 0`` and
  no inputs;
- the largest error of the mass-spring-damper against its closed form.
"""

from pathlib import Path

import numpy as np

from multibody.models import multidof_holonomic
from multibody.models.mass_spring_damper import closed_form, mass_spring_damper
from multibody.models.multidof_holonomic import derive, seed_inputs

ROOT = Path(__file__).resolve().parents[1]


def energy(model, sys, x):
    import sympy as sm

    kinetic = sum(body.kinetic_energy(model.N) for body in model.bodies)
    potential = (model.mb * model.g * model.Bo.pos_from(model.O).dot(model.N.y)
                 + model.mc * model.g * model.Pc.pos_from(model.O).dot(model.N.y)
                 + model.k * model.q[0] ** 2 / 2 + model.kT * model.q[2] ** 2 / 2)
    function = sm.lambdify([sys.states], (kinetic + potential).subs(sys.constants))
    return np.array([function(row) for row in x])


def main() -> None:
    reference = np.load(ROOT / "tests" / "data" / "pydy_seed.npz")
    model = derive()
    sys = multidof_holonomic(model)
    F, T = model.F, model.T
    forms = {
        "constants": {F: 0.0, T: 1.0},
        "array": {(F, T): np.array([0.0, 1.0])},
        "function_per_symbol": {F: lambda x, t: 1.0 * np.sin(2 * np.pi * t), T: 1.0},
        "function_for_tuple": {(F, T): seed_inputs},
    }
    rows = []
    for name, specifieds in forms.items():
        sys.specifieds = specifieds
        rows.append((f"seed, {name}: max |x - PyDy|",
                     np.abs(sys.integrate() - reference[name]).max()))
    sys.initial_conditions[model.q[0]] = 5.0
    rows.append(("seed, q1 = 5: max |x - PyDy|",
                 np.abs(sys.integrate() - reference["function_for_tuple_q1_5"]).max()))
    sys.initial_conditions[model.q[0]] = 1.0
    tight = sys.integrate(method="DOP853", rtol=1e-13, atol=1e-13)
    rows.append(("seed, multibody defaults: max error vs tight",
                 np.abs(sys.integrate() - tight).max()))
    rows.append(("seed, multibody RK45 at 1e-9: max error vs tight",
                 np.abs(sys.integrate(method="RK45") - tight).max()))
    rows.append(("seed, PyDy defaults: max error vs tight",
                 np.abs(reference["pydy_defaults"] - tight).max()))

    sys.constants[model.c] = 0.0
    sys.specifieds = {F: 0.0, T: 0.0}
    sys.initial_conditions.update({model.q[1]: 0.5, model.q[2]: -0.4, model.u[2]: 1.0})
    e = energy(model, sys, sys.integrate())
    rows.append(("seed, c = 0, no inputs: max relative energy drift over 20 s",
                 np.abs(e - e[0]).max() / abs(e[0])))

    msd = mass_spring_damper(m=2.0, c=0.5, k=8.0, x0=0.3, v0=-2.0)
    exact = closed_form(msd.times, 2.0, 0.5, 8.0, 0.3, -2.0)
    rows.append(("mass-spring-damper: max |x - closed form|",
                 np.abs(msd.integrate()[:, 0] - exact).max()))

    width = max(len(name) for name, _ in rows)
    for name, value in rows:
        print(f"{name:<{width}}  {value:.2e}")


if __name__ == "__main__":
    main()
