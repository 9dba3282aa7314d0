"""The README's example runs as printed: the front page's pendulum, integrated and plotted.

The guides' examples are tested by ``tests/test_guide_examples.py`` the same way.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from test_guide_examples import python_blocks

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_has_one_example_and_stays_a_front_page():
    assert len(python_blocks(README)) == 1
    assert len(README.read_text().splitlines()) <= 300


def test_readme_example(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)                       # it writes pendulum.csv and out/
    names: dict = {}
    exec(compile(python_blocks(README)[0], str(README), "exec"), names)
    x, sys = names["x"], names["sys"]
    assert x.shape == (501, 2)
    assert Path("pendulum.csv").read_text().splitlines()[0] == "time,theta,omega"
    assert {p.name for p in Path("out").iterdir()} >= {"states.png", "coordinates.png"}
    # The energy of the frictionless pendulum (m = l = 1) is conserved along the run.
    theta, omega = x[:, 0], x[:, 1]
    energy = 0.5 * omega**2 - 9.81 * np.cos(theta)
    assert np.ptp(energy) < 1e-6 * 9.81
    assert sys.results.stats is not None
