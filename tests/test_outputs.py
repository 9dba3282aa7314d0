"""Results by name, as a table and CSV; plots; the command line."""

import subprocess
import sys as python

import numpy as np
import pandas as pd
import pytest

from multibody.cli import main
from multibody.models import mass_spring_damper, multidof_holonomic, n_link_pendulum_on_cart
from multibody.plot import plot_coordinates, plot_states, save_plots


def test_results_by_name_dataframe_and_csv(tmp_path, seed_model):
    sys = multidof_holonomic(seed_model)
    with pytest.raises(RuntimeError, match="integrate"):
        sys.results
    x = sys.integrate()
    results = sys.results
    assert results.names == ("q1", "q2", "q3", "u1", "u2", "u3")
    np.testing.assert_array_equal(results["q2"], x[:, 1])
    np.testing.assert_array_equal(results[seed_model.u[2]], x[:, 5])
    with pytest.raises(KeyError, match="q9"):
        results["q9"]
    frame = results.to_dataframe()
    assert list(frame.columns) == list(results.names)
    assert frame.index.name == "time"
    path = tmp_path / "run.csv"
    results.to_csv(path)
    back = pd.read_csv(path, index_col="time")
    np.testing.assert_array_equal(back.to_numpy(), x)
    np.testing.assert_array_equal(back.index.to_numpy(), sys.times)


def test_results_are_of_the_last_run(seed_model):
    sys = multidof_holonomic(seed_model)
    sys.integrate()
    first = sys.results
    sys.initial_conditions[seed_model.q[0]] = 5.0
    sys.integrate()
    assert sys.results is not first
    assert sys.results["q1"][0] == 5.0 and first["q1"][0] == 1.0


def test_seed_figures(seed_model, tmp_path):
    sys = multidof_holonomic(seed_model)
    fig = plot_coordinates(sys)
    top, bottom = fig.axes
    assert top.get_ylabel() == "$q_{1}$ [m]"
    assert bottom.get_ylabel() == "Angle [deg]"
    angles = np.column_stack([line.get_ydata() for line in bottom.get_lines()])
    np.testing.assert_allclose(angles, np.rad2deg(sys.results.states[:, 1:3]))
    assert [t.get_text() for t in bottom.get_legend().get_texts()] == ["$q_{2}$", "$q_{3}$"]
    assert len(plot_states(sys).axes[0].get_lines()) == 6
    paths = save_plots(sys.results, tmp_path)
    assert [p.name for p in paths] == ["states.png", "coordinates.png"]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in paths)


def test_coordinates_plot_with_only_angles():
    fig = plot_coordinates(n_link_pendulum_on_cart(2))
    assert [ax.get_ylabel() for ax in fig.axes] == ["$q_{0}$ [m]", "Angle [deg]"]


def test_cli_demo(tmp_path, capsys):
    assert main(["demo", "--no-video", "--out", str(tmp_path)]) == 0   # video: tests/viz
    out = capsys.readouterr().out
    assert "final state" in out and "q1 = -0.047" in out
    # Compiling and integrating reported apart (issue 17 item 7: on an empty cache
    # the compile time read "integrate 2477 ms"): the integrate figure is the
    # loop's own time, the one of the integrator's line.
    import re

    summary = re.search(r"compile \(.*\) ([\d.]+) ms; integrate ([\d.]+) ms\n"
                        r"  integrator: DOP853 \(C\): \d+ steps, \d+ rejected, \d+ "
                        r"evaluations, ([\d.]+) ms", out)
    assert summary, out
    assert float(summary[2]) == pytest.approx(float(summary[3]), rel=0.01, abs=0.01)
    frame = pd.read_csv(tmp_path / "trajectory.csv")
    assert list(frame.columns) == ["time", "q1", "q2", "q3", "u1", "u2", "u3"]
    assert len(frame) == 500
    assert (tmp_path / "states.png").exists() and (tmp_path / "coordinates.png").exists()
    page = (tmp_path / "animation.html").read_text()
    assert page.startswith("<!DOCTYPE html>") and "multibodyViewer" in page


MODEL = '''
import numpy as np
from multibody import System
from multibody.models.mass_spring_damper import derive
from multibody.viz import Scene
from multibody.viz.shapes import Cube
from multibody.viz.visualization_frame import VisualizationFrame

MODEL = derive()

def build_system():
    return System(MODEL.kane, constants={MODEL.m: 1.0, MODEL.c: 0.5, MODEL.k: 4.0},
                  specifieds={MODEL.F: 0.0}, initial_conditions={MODEL.x: 1.0},
                  times=np.linspace(0.0, 10.0, 201))

def build_scene(system):
    return Scene(MODEL.N, MODEL.O, VisualizationFrame('mass', MODEL.N, MODEL.P, Cube(0.2)),
                 system=system)

def not_a_system():
    return 42
'''


def test_cli_run_model_file(tmp_path, capsys, monkeypatch):
    model = tmp_path / "model.py"
    model.write_text(MODEL)
    assert main(["run", str(model), "--out", str(tmp_path / "out")]) == 0
    frame = pd.read_csv(tmp_path / "out" / "trajectory.csv")
    np.testing.assert_allclose(frame["x"], mass_spring_damper(c=0.5).integrate()[:, 0])
    assert "multibodyViewer" in (tmp_path / "out" / "animation.html").read_text()
    capsys.readouterr()
    for argv, message in [
            (["--function", "not_a_system"], "returned int, not a multibody.System"),
            (["--function", "missing"], "defines no function missing")]:
        assert main(["run", str(model), "--out", str(tmp_path / "out"), *argv]) == 1
        assert message in capsys.readouterr().err
    monkeypatch.chdir(tmp_path)                          # where the default --out would be
    assert main(["run", str(tmp_path / "absent.py")]) == 1
    assert "no model file" in capsys.readouterr().err
    assert not (tmp_path / "multibody-run").exists()     # no --out made for nothing
    (tmp_path / "model.txt").write_text(MODEL)          # Python imports only a .py file
    assert main(["run", str(tmp_path / "model.txt")]) == 1
    assert "is not a Python file" in capsys.readouterr().err


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.count("\n") == 1, err
    return err


def test_cli_model_imports_a_module_beside_it(tmp_path, capsys):
    (tmp_path / "parameters_of_my_model.py").write_text("STIFFNESS = 9.0\n")
    (tmp_path / "model.py").write_text(MODEL.replace(
        "MODEL.k: 4.0", "MODEL.k: __import__('parameters_of_my_model').STIFFNESS"))
    assert main(["run", str(tmp_path / "model.py"), "--out", str(tmp_path / "out")]) == 0
    frame = pd.read_csv(tmp_path / "out" / "trajectory.csv")
    np.testing.assert_allclose(frame["x"], mass_spring_damper(c=0.5, k=9.0).integrate()[:, 0])


def test_cli_errors_are_one_line(tmp_path, capsys):
    (tmp_path / "syntax.py").write_text("def build_system(:\n    pass\n")
    assert main(["run", str(tmp_path / "syntax.py"), "--out", str(tmp_path / "o")]) == 1
    assert "syntax.py, line 1: SyntaxError" in _one_line_error(capsys)
    (tmp_path / "raises.py").write_text("def build_system():\n    return 1 / 0\n")
    assert main(["run", str(tmp_path / "raises.py"), "--out", str(tmp_path / "o")]) == 1
    err = _one_line_error(capsys)
    assert "raises.py, line 2, in build_system: ZeroDivisionError: division by zero" in err
    (tmp_path / "in_numpy.py").write_text(
        "import numpy as np\ndef build_system():\n    return np.linspace(0, 1, -3)\n")
    assert main(["run", str(tmp_path / "in_numpy.py"), "--out", str(tmp_path / "o")]) == 1
    assert "in_numpy.py, line 3, in build_system: ValueError" in _one_line_error(capsys)
    (tmp_path / "model.py").write_text(MODEL)
    (tmp_path / "a_file").write_text("")
    assert main(["run", str(tmp_path / "model.py"), "--out", str(tmp_path / "a_file")]) == 1
    assert "is a file, not a folder" in _one_line_error(capsys)


def test_cli_scene_failure_keeps_the_plots_and_trajectory(tmp_path, capsys):
    (tmp_path / "model.py").write_text(MODEL + """
def build_scene(system):
    raise ValueError('no shapes for this one')
""")
    out = tmp_path / "out"
    assert main(["run", str(tmp_path / "model.py"), "--out", str(out)]) == 1
    captured = capsys.readouterr()
    assert "build_scene failed" in captured.err and "no shapes for this one" in captured.err
    assert (out / "trajectory.csv").exists() and (out / "states.png").exists()
    assert not (out / "animation.html").exists()


def test_cli_out_refuses_a_folder_of_other_files_without_force(tmp_path, capsys):
    """--out never overwrites what multibody did not write there, unless --force says so."""
    (tmp_path / "model.py").write_text(MODEL)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "trajectory.csv").write_text("my own numbers\n")        # a name the run writes
    (mine / "notes.txt").write_text("keep me\n")
    assert main(["run", str(tmp_path / "model.py"), "--out", str(mine)]) == 1
    err = _one_line_error(capsys)
    assert f"--out {mine} holds files multibody did not write" in err and "--force" in err
    assert (mine / "trajectory.csv").read_text() == "my own numbers\n"   # before any work
    assert main(["sweep", str(tmp_path / "model.py"), "--set", "k=1,2", "--out",
                 str(mine)]) == 1
    assert "did not write" in _one_line_error(capsys)
    assert main(["run", str(tmp_path / "model.py"), "--out", str(mine), "--force"]) == 0
    assert "writing into" in capsys.readouterr().out
    assert (mine / "trajectory.csv").read_text() != "my own numbers\n"
    assert (mine / "notes.txt").read_text() == "keep me\n"             # only its own files
    # What multibody wrote is its own to write again (make demo twice in a row), saying so.
    out = tmp_path / "out"
    for _ in range(2):
        assert main(["run", str(tmp_path / "model.py"), "--out", str(out)]) == 0
    assert f"replacing the outputs multibody wrote in {out}" in capsys.readouterr().out
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["run", str(tmp_path / "model.py"), "--out", str(empty)]) == 0


def test_cli_integration_options_and_version(tmp_path, capsys):
    (tmp_path / "model.py").write_text(MODEL)
    out = tmp_path / "out"
    assert main(["run", str(tmp_path / "model.py"), "--out", str(out), "--method", "RK45",
                 "--rtol", "1e-4", "--atol", "1e-4"]) == 0
    frame = pd.read_csv(out / "trajectory.csv")
    loose = mass_spring_damper(c=0.5).integrate(method="RK45", rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(frame["x"], loose[:, 0], atol=1e-15)
    capsys.readouterr()
    with pytest.raises(SystemExit):
        main(["--version"])
    assert capsys.readouterr().out.startswith("multibody 0.")
    done = subprocess.run([python.executable, "-m", "multibody", "--version"],
                          capture_output=True, text=True, check=True)
    assert done.stdout.startswith("multibody ")


def test_cli_cache_info_and_clear(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("MULTIBODY_CACHE_DIR", str(tmp_path / "cache"))
    mass_spring_damper().integrate()
    assert main(["cache", "info"]) == 0
    assert "compiled models: 1," in capsys.readouterr().out
    assert main(["cache", "clear"]) == 0
    assert "removed 1 compiled model(s)" in capsys.readouterr().out
    assert main(["cache", "info"]) == 0
    assert "compiled models: 0," in capsys.readouterr().out


def test_cli_reports_our_errors_in_one_line(tmp_path, capsys):
    model = tmp_path / "broken.py"
    model.write_text(MODEL + """
def missing_constant():
    system = build_system()
    del system.constants[MODEL.k]
    return system
""")
    assert main(["run", str(model), "--function", "missing_constant",
                 "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("multibody: MissingConstantError: no value for the constant(s) k")
    assert "Traceback" not in err


def test_cli_help_teaches():
    out = subprocess.run([python.executable, "-m", "multibody.cli", "run", "--help"],
                         capture_output=True, text=True, check=True).stdout
    assert "def build_system():" in out and "--out" in out


def test_cli_angles_and_a_plot_failure_keeps_the_trajectory(tmp_path, capsys, monkeypatch):
    import multibody.plot

    (tmp_path / "model.py").write_text(MODEL)
    out = tmp_path / "out"
    seen = []
    real = multibody.plot.save_plots
    monkeypatch.setattr(multibody.plot, "save_plots",
                        lambda system, where, angles=None: seen.append(angles)
                        or real(system, where, angles=angles))
    for argv, angles in (([], None), (["--angles", "x"], ["x"]), (["--angles", "none"], [])):
        assert main(["run", str(tmp_path / "model.py"), "--out", str(out), *argv]) == 0
        assert seen[-1] == angles
    capsys.readouterr()
    assert main(["run", str(tmp_path / "model.py"), "--out", str(tmp_path / "o2"),
                 "--angles", "q9"]) == 1
    assert "--angles: q9 is not a coordinate (the coordinates are: x)" in _one_line_error(capsys)
    assert not (tmp_path / "o2" / "trajectory.csv").exists()      # refused before any work

    def broken(system, where, angles=None):
        raise ValueError("mathtext cannot draw this")
    monkeypatch.setattr(multibody.plot, "save_plots", broken)
    (out / "trajectory.csv").unlink()
    assert main(["run", str(tmp_path / "model.py"), "--out", str(out)]) == 1
    frame = pd.read_csv(out / "trajectory.csv")                  # the numbers were written
    np.testing.assert_allclose(frame["x"], mass_spring_damper(c=0.5).integrate()[:, 0])


def test_cli_error_location_from_the_models_own_folder(tmp_path, capsys, monkeypatch):
    """An error raised inside the standard library is placed at the model's line."""
    (tmp_path / "model.py").write_text(
        "import os\ndef build_system():\n    os.makedirs('.')\n")
    monkeypatch.chdir(tmp_path)
    assert main(["run", "model.py", "--out", str(tmp_path / "out")]) == 1
    assert "model.py, line 3, in build_system: FileExistsError" in _one_line_error(capsys)


def test_legend_labels_that_typeset_alike_or_not_at_all_are_plain_names():
    import sympy.physics.mechanics as me

    from multibody import System

    q1, q_1, slip = me.dynamicsymbols("q1 q_1 slip%")
    u1, u2, u3 = me.dynamicsymbols("u1:4")
    N = me.ReferenceFrame("N")
    P = me.Point("O").locatenew("P", q1 * N.x + q_1 * N.y + slip * N.z)
    P.set_vel(N, u1 * N.x + u2 * N.y + u3 * N.z)
    kane = me.KanesMethod(N, [q1, q_1, slip], [u1, u2, u3],
                          kd_eqs=[q1.diff() - u1, q_1.diff() - u2, slip.diff() - u3])
    kane.kanes_equations([me.Particle("p", P, 1)], [(P, -q1 * N.x - q_1 * N.y - slip * N.z)])
    system = System(kane, initial_conditions={q1: 1.0}, times=np.linspace(0, 1, 11))
    labels = [t.get_text() for t in plot_states(system).axes[0].get_legend().get_texts()]
    assert labels == ["q1", "q_1", "slip%", "u1", "u2", "u3"]
    figure = plot_coordinates(system, angles="q1")               # one name, not its letters
    assert figure.axes[1].get_ylabel() == "Angle [deg]"


def test_cli_a_failed_integration_keeps_the_trajectory_up_to_it(tmp_path, capsys):
    (tmp_path / "model.py").write_text(MODEL.replace("MODEL.c: 0.5", "MODEL.c: -500.0"))
    out = tmp_path / "out"
    assert main(["run", str(tmp_path / "model.py"), "--out", str(out), "--method", "RK45",
                 "--rtol", "1e-3", "--atol", "1e-3"]) == 1
    err = _one_line_error(capsys)
    assert "IntegrationError" in err and "trajectory-until-failure.csv" in err
    kept = pd.read_csv(out / "trajectory-until-failure.csv")
    assert list(kept.columns) == ["time", "x", "v"] and len(kept) > 1
    assert kept["x"].iloc[0] == 1.0
