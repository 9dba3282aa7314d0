"""The catalog's optimal control problems, ``multibody optimize`` and ``multibody demo optimize``.

The swing-up's 15.64155362 (opty's, backward Euler at 501 nodes) is checked in
tests/optimize/test_pendulum.py; here the catalog problems solve to their
known optima at fewer nodes and the command line writes their files.
"""

import csv
import html
import json
import re

import numpy as np
import pytest

pytest.importorskip("cyipopt")

from multibody.cli import main
from multibody.models.problems import (
    cart_double_pendulum_upright,
    pendulum_swing_up,
    scene,
)


def test_swing_up_reaches_its_optimum_upright():
    problem = pendulum_swing_up(nodes=51)
    result = problem.solve(np.random.default_rng(0).normal(size=problem.n_variables))
    assert result.success, result.message
    # Hermite–Simpson's 9.31395 (201 and 401 nodes agree to 1e-5): 51 nodes within 5e-4.
    assert result.objective == pytest.approx(9.31395, rel=1e-3)
    assert result.states[-1] == pytest.approx([np.pi, 0.0], abs=1e-8)
    assert np.abs(result.controls[problem.controls[0]]).max() <= 2 + 1e-7
    assert result.gap() < 0.1            # the torque re-integrated ends near the top


def test_cart_double_pendulum_upright_in_least_time():
    problem = cart_double_pendulum_upright(nodes=100)
    result = problem.solve()
    assert result.success, result.message
    q1, q2, q3, u1, u2, u3 = result.states[-1]
    assert [q2, q3] == pytest.approx([np.pi / 2, np.pi / 2], abs=1e-8)
    assert [u1, u2, u3] == pytest.approx([0, 0, 0], abs=1e-8)
    # opty's 2.2206 s at 300 nodes; backward Euler's damping makes coarser grids faster.
    assert 2.1 < result.duration < 2.2206
    assert result.objective == pytest.approx(result.duration)
    assert abs(result.controls[problem.controls[0]]).max() == pytest.approx(150, rel=1e-6)
    page = scene(result)                 # the upright cart falls open loop: collocated drawn
    assert len(page.times) == 100
    assert [v.name for v in page.visualization_frames] == ["cart", "link1", "mass1", "link2",
                                                           "mass2"]


def _self_contained(path):
    page = path.read_text()
    assert page.count("<html") == 1
    assert "<script src=" not in page and 'href="http' not in page


def test_cli_optimize_writes_the_files(tmp_path, capsys):
    model = tmp_path / "swing.py"
    model.write_text("from multibody.models.problems import pendulum_swing_up as build_problem\n"
                     "from multibody.models.problems import scene as build_scene\n")
    out = tmp_path / "out"
    assert main(["optimize", str(model), "--out", str(out), "--nodes", "41",
                 "--method", "hermite_simpson"]) == 0
    printed = capsys.readouterr().out
    assert "hermite_simpson, 41 nodes" in printed and "wrote" in printed
    for name in ("optimal.csv", "optimization.png", "resimulated.png", "motion.html",
                 ".multibody-output"):
        assert (out / name).is_file(), name
    rows = list(csv.reader((out / "optimal.csv").open()))
    assert rows[0] == ["time", "theta", "omega", "T"]
    assert len(rows) == 42
    assert [float(x) for x in rows[-1][:3]] == pytest.approx([10.0, np.pi, 0.0], abs=1e-8)
    _self_contained(out / "motion.html")
    # Again into the folder it wrote: no --force needed; a stranger's folder needs it.
    assert main(["optimize", str(model), "--out", str(out), "--nodes", "41"]) == 0
    other = tmp_path / "other"
    other.mkdir()
    (other / "mine.txt").write_text("keep")
    assert main(["optimize", str(model), "--out", str(other)]) == 1
    assert "--force" in _one_line_error(capsys)
    assert sorted(p.name for p in other.iterdir()) == ["mine.txt"]   # refused before any work


def _page_data(path):
    found = re.search(r'<script type="application/json" id="mb-data">(.*?)</script>',
                      path.read_text(), re.S)
    assert found, path
    return json.loads(html.unescape(found.group(1)))


def test_demo_optimize(tmp_path, capsys):
    assert main(["demo", "optimize", "--out", str(tmp_path)]) == 0
    assert "pendulum swing-up" in capsys.readouterr().out
    for name in ("optimal.csv", "optimization.png", "resimulated.png", "motion.html"):
        assert (tmp_path / name).stat().st_size > 0, name
    _self_contained(tmp_path / "motion.html")
    # A live page: the found torque is a table of time it plays when a slider moves
    # (tests/viz/test_viz_optimal_motion.py re-simulates it in Chromium).
    live = _page_data(tmp_path / "motion.html")["live"]
    assert live["available"]
    (table,) = live["tables"]
    assert table["kind"] == "quadratic" and len(table["times"]) == 101


_SWING_UP = ("import numpy as np\n"
             "from multibody.models.problems import pendulum_swing_up as build_problem\n")


def test_cli_optimize_starts_from_the_files_guess(tmp_path, capsys):
    model = tmp_path / "swing.py"
    model.write_text(_SWING_UP + "def build_guess(problem):\n"
                     "    return np.random.default_rng(0).normal(size=problem.n_variables)\n")
    out = tmp_path / "out"
    assert main(["optimize", str(model), "--out", str(out), "--nodes", "41"]) == 0
    printed = capsys.readouterr().out
    assert "from build_guess() in swing.py" in printed
    # The optimum opty's random start leads to, not the default guess's (15.03).
    problem = pendulum_swing_up(nodes=41)
    expected = problem.solve(np.random.default_rng(0).normal(size=problem.n_variables))
    assert f"objective {expected.objective:.10g};" in printed
    assert expected.objective == pytest.approx(9.32, abs=0.01)
    default = tmp_path / "default.py"
    default.write_text(_SWING_UP)
    assert main(["optimize", str(default), "--out", str(tmp_path / "o2"), "--nodes", "41"]) == 0
    printed = capsys.readouterr().out
    assert "from the default guess (a straight line between the ends)" in printed
    assert f"objective {expected.objective:.10g};" not in printed


@pytest.mark.parametrize("guess, message", [
    ("build_guess = 3\n", "build_guess in {model} is a int, not a function"),
    ("def build_guess():\n    return None\n", "build_guess() in {model} must take one argument"),
    ("def build_guess(problem):\n    return np.zeros(3)\n", "a guess vector has"),
])
def test_cli_optimize_bad_guess_is_one_line(tmp_path, capsys, guess, message):
    model = tmp_path / "bad.py"
    model.write_text(_SWING_UP + guess)
    assert main(["optimize", str(model), "--out", str(tmp_path / "out"), "--nodes", "11"]) == 1
    assert message.format(model=model) in _one_line_error(capsys)


def _one_line_error(capsys):
    err = capsys.readouterr().err.strip()
    assert err.startswith("multibody: ") and "\n" not in err, err
    return err


@pytest.mark.parametrize("source, argv, message", [
    ("def build_problem():\n    return 42\n", [],
     "build_problem() in {model} returned int, not an optimal control problem"),
    ("x = 1\n", [], "defines no function build_problem()"),
    ("def build_problem():\n    pass\n", ["--nodes", "1"], "--nodes 1: give at least 2 nodes"),
    ("def build_problem():\n    pass\n", ["--nodes", "20"],
     "build_problem() in {model} does not take nodes="),
])
def test_cli_optimize_bad_input_is_one_line(tmp_path, capsys, source, argv, message):
    model = tmp_path / "bad.py"
    model.write_text(source)
    out = tmp_path / "out"
    assert main(["optimize", str(model), "--out", str(out), *argv]) == 1
    assert message.format(model=model) in _one_line_error(capsys)


def test_scene_refuses_another_problem():
    import sympy as sm
    import sympy.physics.mechanics as me

    from multibody import System

    x, v, F = me.dynamicsymbols("x v F")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", x * N.x)
    P.set_vel(N, v * N.x)
    kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
    kane.kanes_equations([me.Particle("p", P, sm.S(1))], [(P, F * N.x)])
    t = me.dynamicsymbols._t
    result = System(kane).optimal_control({F: (-10, 10)}, 1.0, 11, sm.Integral(F ** 2, t),
                                           initial={x: 0, v: 0}, final={x: 1, v: 0}).solve()
    with pytest.raises(ValueError, match="draws the catalog"):
        scene(result)
