"""PyDy's two models as fixtures for its test suite: PyDy's KanesMethod in a multibody.System.

PyDy's own test files import ``multi_mass_spring_damper`` and
``n_link_pendulum_on_cart`` from ``pydy.models``; run against multibody, they
get the same equations (derived by PyDy) wrapped in :class:`multibody.System`.
"""

import pydy.models

from multibody import System


def multi_mass_spring_damper(n=1, apply_gravity=False, apply_external_forces=False):
    return System(pydy.models.multi_mass_spring_damper(
        n, apply_gravity=apply_gravity, apply_external_forces=apply_external_forces).eom_method)


def n_link_pendulum_on_cart(n=1, cart_force=True, joint_torques=False):
    return System(pydy.models.n_link_pendulum_on_cart(
        n, cart_force=cart_force, joint_torques=joint_torques).eom_method)
