"""Physical checks that need no oracle: conservation of energy and a closed form."""

import numpy as np
import sympy as sm

from multibody.models import multidof_holonomic
from multibody.models.mass_spring_damper import closed_form, mass_spring_damper


def seed_energy(m, sys, x):
    """Kinetic plus potential energy of the seed along a trajectory."""
    kinetic = sum(body.kinetic_energy(m.N) for body in m.bodies)
    potential = (m.mb * m.g * m.Bo.pos_from(m.O).dot(m.N.y)
                 + m.mc * m.g * m.Pc.pos_from(m.O).dot(m.N.y)
                 + m.k * m.q[0] ** 2 / 2 + m.kT * m.q[2] ** 2 / 2)
    energy = sm.lambdify([sys.states, list(sys.constants)],
                         (kinetic + potential).subs(sys.constants))
    return np.array([energy(row, list(sys.constants.values())) for row in x])


def test_energy_is_conserved_without_damping_or_inputs(seed_model):
    m = seed_model
    sys = multidof_holonomic(m)
    sys.constants[m.c] = 0.0
    sys.specifieds = {m.F: 0.0, m.T: 0.0}
    sys.initial_conditions.update({m.q[1]: 0.5, m.q[2]: -0.4, m.u[2]: 1.0})
    energy = seed_energy(m, sys, sys.integrate())
    drift = np.abs(energy - energy[0]).max() / abs(energy[0])
    assert drift < 1e-7, drift  # 3.9e-9 measured
    # The check can fail: with damping, energy is lost.
    sys.constants[m.c] = 10.0
    damped = seed_energy(m, sys, sys.integrate())
    assert damped[-1] < damped[0] - 1.0


def test_mass_spring_damper_matches_closed_form():
    for c, x0, v0 in [(0.0, 1.0, 0.0), (0.5, 0.3, -2.0), (3.0, -1.0, 1.0)]:
        sys = mass_spring_damper(m=2.0, c=c, k=8.0, x0=x0, v0=v0)
        x = sys.integrate()[:, 0]
        np.testing.assert_allclose(x, closed_form(sys.times, 2.0, c, 8.0, x0, v0),
                                   rtol=0, atol=1e-7)


def test_every_method_matches_closed_form():
    sys = mass_spring_damper(c=0.4)
    exact = closed_form(sys.times, 1.0, 0.4, 4.0, 1.0, 0.0)
    for method in ("RK45", "DOP853", "RK23", "LSODA", "BDF", "Radau"):
        x = sys.integrate(method=method, rtol=1e-10, atol=1e-10)[:, 0]
        assert np.abs(x - exact).max() < 1e-6, method
