"""The seed's "Animate with PyDy and pythreejs" section runs unchanged with multibody imports."""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest
from helpers import viewer_data
from seed_code import seed_cells


def test_seed_animation_section_runs_and_resimulates(monkeypatch):
    matplotlib.use("Agg")
    shown = []
    monkeypatch.setattr("IPython.display.display", lambda obj: shown.append(obj.data))
    cells = seed_cells()
    animation = seed_cells(animation_only=True)
    assert animation[0].startswith("from multibody.viz.shapes import Cube, Cylinder, Sphere, "
                                   "Plane")
    assert animation[-1] == ("sys.initial_conditions[q1] = 5.0  # m\n"
                             "scene.display_jupyter(axes_arrow_length=1.0)")
    namespace: dict = {"__name__": "seed"}
    for cell in cells[:len(cells) - len(animation)]:
        exec(compile(cell, "<seed>", "exec"), namespace)
    integrations = []
    system = namespace["sys"]
    original = system.integrate
    monkeypatch.setattr(system, "integrate", lambda *a, **k: integrations.append(1) or
                        original(*a, **k))
    for cell in animation[:-1]:
        exec(compile(cell, "<seed>", "exec"), namespace)
    scene = namespace["scene"]
    first_block = scene.matrices()["block"][:, 0, 3].copy()
    scene.display_jupyter(axes_arrow_length=1.0)            # cached: no new integration
    assert len(integrations) == 1
    exec(compile(animation[-1], "<seed>", "exec"), namespace)
    assert len(integrations) == 2                           # q1 = 5 m: simulated again

    assert len(shown) == 3 and all('<iframe' in s and 'srcdoc="' in s for s in shown)
    before, cached, after = (viewer_data(s) for s in shown)
    assert before == cached
    assert before["states"] != after["states"] and before["axes"] == after["axes"] == 1.0
    assert first_block[0] == pytest.approx(1.0)
    block = scene.matrices()["block"][:, 0, 3]
    assert block[0] == pytest.approx(5.0) and not np.allclose(block, first_block)
    assert [o["name"] for o in after["objects"]] == ["block", "cpendulum", "spendulum", "bob"]
    assert [o["color"] for o in after["objects"]] == ["#f0ffff", "#9370db", "#f0ffff", "#9370db"]
    assert after["objects"][1]["args"] == [0.5, 2.0]        # Plane(l, l/4) with l = 2 m
