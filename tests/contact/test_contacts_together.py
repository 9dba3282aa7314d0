"""Compliant contacts and impacts in one ``sys.contacts`` list, and compliant contacts in sweeps."""

from __future__ import annotations

import numpy as np
import pytest

from multibody import System
from multibody.contact import Contact, Impact
from multibody.errors import InputError
from multibody.models.resting_ball import derive, resting_penetration


def ball():
    """resting_ball()'s system, with its model's symbols, frame and points at hand."""
    model = derive()
    sys = System(model.kane, initial_conditions={model.y: 0.12, model.v: 0.0})
    sys.contacts = [model.contact]
    sys.constants = {model.m: 0.1, model.g: 9.81, model.r: 0.02, model.k: 1e5, model.c: 2e5}
    sys.times = np.linspace(0.0, 3.0, 401)
    return sys, model


def test_a_sweep_of_the_floor_stiffness_rests_at_each_closed_form_penetration():
    sys, model = ball()
    stiffnesses = np.array([5e4, 1e5, 2e5])
    data = sys.sweep({model.k: stiffnesses}, output="final")
    y = data["y"].values.ravel()
    expected = 0.02 - np.array([resting_penetration(0.1, 9.81, k, 1.5) for k in stiffnesses])
    assert np.allclose(y, expected, rtol=0, atol=1e-8)


def test_a_sweep_takes_an_impact_beside_a_compliant_contact():
    sys, model = ball()
    # a hard ceiling 0.05 above the start: the ball, thrown up, hits it once, then rests
    ceiling = Impact(model.P, plane=(model.O.locatenew("C", 0.17 * model.N.y), -model.N.y),
                     restitution=0.5, name="ceiling")
    sys.contacts = [model.contact, ceiling]
    sys.initial_conditions[model.v] = 2.0
    data = sys.sweep({model.k: [5e4, 1e5]}, output="final")
    assert list(data["status"].values) == ["ok", "ok"]
    for run in range(2):
        hits = data["event_time"].values[(data["event_run"].values == run)
                                         & (data["event_contact"].values == "ceiling")]
        # up 0.05 m from 2 m/s against gravity: v^2 = 4 - 2 g 0.05, t = (2 - v)/g
        v = np.sqrt(4.0 - 2 * 9.81 * 0.05)
        np.testing.assert_allclose(hits[:1], [(2.0 - v) / 9.81], rtol=0, atol=1e-9)


def test_one_list_holds_both_kinds_and_an_appended_contact_joins_at_the_next_run():
    sys, model = ball()
    floor = sys.contacts[0]
    assert isinstance(floor, Contact)
    # a hard ceiling 0.3 above the floor: the compliant floor's loads stay in the equations
    ceiling = Impact(model.P, plane=(model.O.locatenew("C", 0.3 * model.N.y), -model.N.y),
                     restitution=1.0, name="ceiling")
    sys.contacts.append(ceiling)
    sys.initial_conditions = {model.y: 0.05, model.v: 3.0}     # up, into the ceiling
    sys.integrate()
    events = sys.results.events
    assert list(events["contact"]) and set(events["contact"]) == {"ceiling"}
    # the ball still rests on the floor at (m g / k)^(2/3) below its radius at the end
    y_end = sys.results["y"][-1]
    assert y_end == pytest.approx(0.02 - resting_penetration(0.1, 9.81, 1e5, 1.5), abs=1e-7)
    assert "floor_penetration" in sys.outputs


def test_a_refused_list_leaves_the_contacts_as_they_were():
    sys, _ = ball()
    before = list(sys.contacts)
    with pytest.raises(InputError, match="named 'floor'"):
        sys.contacts = [before[0], before[0]]
    assert sys.contacts == before


def test_a_compliant_contact_on_an_articulated_chain_is_added_to_its_dense_equations():
    # the recursion's f is u' (M = 1): the contact's Jᵀ F needs the dense M and f
    import warnings

    from multibody.models.n_link_pendulum_on_cart import derive as derive_n_link

    def chain(formulation):
        model = derive_n_link(3)
        constants = {**dict.fromkeys(model.m, 0.5), **dict.fromkeys(model.l[1:], 0.5),
                     model.g: 9.81}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sys = System(model.system, constants=constants, specifieds={model.F: 0.0},
                         formulation=formulation)
        tip = model.points[-1]
        floor = model.O.locatenew("floor", -1.2 * model.N.y)
        sys.contacts = [Contact(tip, plane=(floor, model.N.y), stiffness=1e4, damping=10.0)]
        return sys

    articulated, dense = chain("articulated"), chain("dense")
    x = np.array([0.1, 0.2, -0.1, 0.05, 0.0, 1.0, -0.5, 0.2])   # the tip below the floor
    assert np.allclose(articulated.rhs(x, 0.0), dense.rhs(x, 0.0), rtol=1e-12, atol=1e-12)
    free = chain("dense")
    free.contacts = []
    assert np.abs(dense.rhs(x, 0.0) - free.rhs(x, 0.0)).max() > 1.0     # the floor pushes
