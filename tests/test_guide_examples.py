"""The guides' runnable examples (docs/guides/*.md) run as printed.

The blocks that need only the seed's names (``N``, ``q1``, ``bodies``, ...)
are executed verbatim in a namespace holding them, so a renamed argument or
a changed result in the guides' examples fails here instead of on a
reader's machine. The fragments with ``...`` (descriptions elided) are not run.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me

ROOT = Path(__file__).resolve().parents[1]
GUIDES = ROOT / "docs" / "guides"


def python_blocks(path: Path) -> list[str]:
    """The ``python`` fenced blocks of a Markdown file (a guide, or the README)."""
    return re.findall(r"^```python\n(.*?)^```", path.read_text(), re.S | re.M)


def block_with(line: str) -> str:
    """The guides' one ``python`` block that has ``line`` as a line of its own."""
    found = [b for guide in sorted(GUIDES.glob("*.md")) for b in python_blocks(guide)
             if line in (text.strip() for text in b.splitlines())]
    assert len(found) == 1, f"the guides have {len(found)} python blocks with {line!r}"
    return found[0]


@pytest.fixture
def seed_names(seed_model, tmp_path, monkeypatch):
    """The seed's symbols, frames, points and bodies by their names in the guides, and ``sys``."""
    from multibody.models.multidof_holonomic import multidof_holonomic

    monkeypatch.chdir(tmp_path)                      # the examples write seed.csv, out/
    names = dict(vars(seed_model), np=np, sm=sm, me=me, t=me.dynamicsymbols._t)
    names.update(zip(("q1", "q2", "q3"), seed_model.q))
    names.update(zip(("u1", "u2", "u3"), seed_model.u))
    names["sys"] = multidof_holonomic(seed_model)
    return names


def run(source: str, names: dict) -> dict:
    exec(compile(source, str(GUIDES), "exec"), names)
    return names


def test_results_and_plots_example(seed_names):
    seed_names["sys"].integrate()
    run(block_with("from multibody.plot import plot_states, plot_coordinates, save_plots"),
        seed_names)
    assert Path("seed.csv").read_text().splitlines()[0] == "time,q1,q2,q3,u1,u2,u3"
    assert {p.name for p in Path("out").iterdir()} >= {"states.png", "coordinates.png"}


def test_outputs_example(seed_names):
    line = "sys.outputs['power'] = F * u1                         # an input times a speed"
    names = run(block_with(line), seed_names)
    results = names["sys"].results
    assert {"energy", "bob_x", "bob_y", "bob_z", "power", "accel"} <= set(results.to_dataframe())
    # The bob's position from the states by the seed's geometry (B at q2 from N, C at q3
    # from B, links of length l), not from the output code.
    q1, q2, q3 = (results[name] for name in ("q1", "q2", "q3"))
    length = names["sys"].constants[names["l"]]
    assert np.allclose(results["bob_x"], q1 + length * (np.sin(q2) + np.sin(q2 + q3)), atol=1e-12)
    assert np.allclose(results["bob_y"], -length * (np.cos(q2) + np.cos(q2 + q3)), atol=1e-12)


def test_events_example(seed_names):
    names = run(block_with("from multibody import Event"), seed_names)
    events, message = names["sys"].results.events, names["sys"].results.message
    assert list(events["event"]) == ["block through 0", "block through 0", "swung back"]
    assert np.allclose(events["q1"][:2], 0.0, atol=1e-9)
    assert events["q2"].iloc[-1] == pytest.approx(-0.3, abs=1e-9)
    assert "terminal event 'swung back'" in message
    assert f"{events['t'].iloc[-1]:.8f}" in message          # the guide quotes this time
    assert f"{events['t'].iloc[-1]:.8f}" in block_with("from multibody import Event")


def test_constrained_example():
    names = run(block_with("from multibody.models import four_bar"), {})
    assert names["sys"].results.constraint_residuals.abs().max().max() < 1e-6


def test_analysis_example():
    pytest.importorskip("control")
    line = "eq = sys.equilibrium()                     # where every u' vanishes (Gauss-Newton)"
    names = run(block_with(line), {"np": np})
    lin, gain = names["lin"], names["K"]
    # r = -K x makes the closed loop stable, and the open loop is stable (damped).
    assert np.all(np.linalg.eigvals(lin.A - lin.B @ gain).real < 0)
    assert np.all(lin.eigenvalues().real < 0)


def test_sweep_example():
    line = ("rng = np.random.default_rng(0)                                     "
            "# Monte Carlo: zip samples")
    names = run(block_with(line), {})
    assert names["grid"]["q2"].dims == ("time", "k", "c")
    assert names["ds"].sizes["run"] == 1000


def test_sweep_example_runs_from_any_directory(tmp_path):
    # run from outside the repository, with --out in a directory that does not exist yet;
    # the default (the guide's figure) is the repository's docs/, not the working one's
    import os
    import runpy
    import subprocess
    import sys

    example = ROOT / "examples" / "sweep_seed.py"
    out = tmp_path / "figures" / "spread.png"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(ROOT / "src"), os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run([sys.executable, str(example), "--out", str(out)], cwd=tmp_path,
                          env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert out.read_bytes()[:4] == b"\x89PNG"
    assert runpy.run_path(str(example))["DEFAULT_OUT"] == ROOT / "docs" / \
        "sweep-spread.png"


def test_trajectory_optimization_example():
    names = run(block_with("problem = sys.optimal_control({T: (-2, 2)}, 10.0, 101, "
                           "sm.Integral(T**2, t),"), {})
    result, T = names["result"], names["T"]
    assert result.success
    assert result.controls[T].shape == (101,)
    assert np.abs(result.controls[T]).max() <= 2 + 1e-8
    assert names["gap"] < 1e-2      # "about 4e-3 here"


def test_identification_example():
    names = run(block_with("fit = sys.identify({'k': (1, 200), 'c': (0.1, 50), "
                           "'k_T': (0.1, 50)}, measured, t,"), {})
    fit = names["fit"]
    assert fit.success
    found = {str(s): round(v, 3) for s, v in fit.constants.items()}
    assert found == {"k": 60.049, "c": 9.991, "k_T": 9.998}      # as printed, rounded
    errors = {str(s): v for s, v in fit.standard_errors.items()}
    assert 0.030 < errors["k"] < 0.034 and 0.0030 < errors["k_T"] < 0.0034
    assert 0.0095 < fit.sigma < 0.0105


def test_optys_api_example():
    names = run(block_with("from multibody.opty import Problem"), {})
    assert names["info"]["obj_val"] == pytest.approx(15.6415537, abs=1e-6)


def test_compliant_contact_example():
    from multibody.models.sliding_block import coulomb_distance

    names = run(block_with("sys.contacts = [Contact(P, plane=(O, N.y), stiffness=k, "
                           "damping=c, friction=mu,"), {})
    assert names["states"][-1, 0] == pytest.approx(coulomb_distance(2.0, 0.5, 9.81), abs=1e-5)
    assert names["sys"].results["floor_normal_force"][-1] == pytest.approx(9.81, rel=1e-6)
    assert "DOP853, then Radau (switched at t = 0.434248)" in str(names["sys"].results.stats)


def test_event_reset_example():
    names = run(block_with("ball = derive_ball()                       "
                           "# x, z, v_x, v_z; gravity -g N.z"), {})
    times = names["sys"].results.events["t"].to_numpy()
    t1 = np.sqrt(2 / 9.81)                         # then flights of 2 e^n v1 / g, e = 0.5
    assert np.allclose(times[:3], [t1, 2 * t1, 2.5 * t1], atol=1e-8)
    assert [f"{v:.4f}" for v in times[:3]] == ["0.4515", "0.9030", "1.1288"]


def test_impact_catalog_example():
    names = run(block_with("from multibody.models import bouncing_ball, newtons_cradle, "
                           "rimless_wheel"), {})
    ev = names["ev"]
    assert ev.event.iloc[-1] == "rest"
    assert f"{ev.t.iloc[-1]:.5f}" == "1.35446"
    t1 = np.sqrt(2 / 9.81)
    assert abs(ev.t.iloc[-1] - 3 * t1) < 1e-3        # t∞ = t1 (1 + e) / (1 - e), e = 0.5


def test_live_contact_example(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)                      # it writes two pages
    names = run(block_with("scene.contact_forces = True                    "
                           "# the impulses, then the floor's force"), {})
    for page in ("ball-live.html", "bounce-live.html"):
        html = (tmp_path / page).read_text()
        assert "multibodyHybrid" in html and '"available":true' in html
    assert [a["name"] for a in names["scene"].page_data()["arrows"]["specs"]] == ["floor"]
    # the user's bounce, in Python: t1 = sqrt(2h/g), then 2 t1 (e = 0.5)
    times = names["user"].results.events["t"].to_numpy()
    assert np.allclose(times[:2], [np.sqrt(2 / 9.81), 2 * np.sqrt(2 / 9.81)], atol=1e-8)


def test_tabulated_example(seed_names):
    from multibody import Tabulated

    names = run(block_with("from multibody import Tabulated"), seed_names)
    assert isinstance(names["sys"].specifieds[names["F"]], Tabulated)
    sys = names["sys"]
    sys.specifieds = {**sys.specifieds, names["T"]: 0.0}
    sys.integrate()                     # the last table (kind='quadratic') plays


@pytest.mark.slow
def test_optimal_motion_page_example(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    names = run(block_with('scene.save_html("swing-up.html", live=True)'), {})
    assert names["result"].success
    assert Path("swing-up.html").stat().st_size > 10_000


@pytest.mark.slow
def test_articulated_example():
    names = run(block_with("sys.equations.mass_matrix.is_Identity        "
                           "# True: f is u' itself"), {})
    assert names["sys"].equations.mass_matrix.is_Identity
    assert np.isfinite(names["x"]).all()
