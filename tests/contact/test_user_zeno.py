"""A bounce written as a user's reset accumulates (Zeno): the failure says where and why."""

import math
import re

import numpy as np
import pytest

from multibody import Event, System
from multibody.errors import IntegrationError
from multibody.models.contact_models import derive_ball


def test_a_users_bouncing_reset_fails_naming_the_accumulation_point():
    m = derive_ball()
    sys = System(m.kane, constants={m.m: 1.0, m.g: 9.81}, initial_conditions={m.z: 1.0},
                 times=np.linspace(0.0, 3.0, 301))
    bounce = Event(m.z, direction=-1, reset={m.vz: -0.5 * m.vz}, name="bounce")
    with pytest.raises(IntegrationError) as caught:
        sys.integrate(events=[bounce])
    message = str(caught.value)
    assert "resets of the event 'bounce'" in message and "Zeno" in message
    assert "multibody.contact.Impact" in message
    t_inf = math.sqrt(2 / 9.81) * (1 + 0.5) / (1 - 0.5)        # t1 (1 + e) / (1 - e)
    said = float(re.search(r"accumulate at t = ([0-9.]+)", message).group(1))
    assert said == pytest.approx(t_inf, abs=1e-7)
    # Nothing lost: the outputs up to there, the ball never below the floor.
    error = caught.value
    assert error.times[-1] == pytest.approx(1.35, abs=1e-12)
    assert np.all(error.states[:, 1] >= -1e-9)


def test_a_reset_with_a_constant_the_equations_lack_says_to_write_a_number():
    m = derive_ball()
    sys = System(m.kane, constants={m.m: 1.0, m.g: 9.81}, initial_conditions={m.z: 1.0})
    with pytest.raises(Exception, match=r"uses e: .*constants \(g, m\).*as a number"):
        sys.integrate(events=[Event(m.z, direction=-1, reset={m.vz: -m.e * m.vz})])
