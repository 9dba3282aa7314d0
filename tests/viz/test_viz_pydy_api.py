"""PyDy's Scene and VisualizationFrame API: attributes set after construction, PyDy's
transformation-matrix methods and JSON files (PyDy as the oracle), pydy-resources."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me
from helpers import require, viewer_data

from multibody import System
from multibody.viz import (
    OrthoGraphicCamera,
    PerspectiveCamera,
    PointLight,
    Scene,
    VisualizationError,
    VisualizationFrame,
)
from multibody.viz.shapes import Cube, Sphere


def _pendulum():
    q, u = me.dynamicsymbols("q u")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (q, N.z))
    O = me.Point("O")
    L = sm.Symbol("L")
    return q, u, N, A, O, O.locatenew("P", -L * A.y), L


def _mass_spring_damper():
    """PyDy's own test model (its test_scene.py), as symbols a PyDy System can take too."""
    m, k, c, g = sm.symbols("m, k, c, g")
    x, v = me.dynamicsymbols("x v")
    N = me.ReferenceFrame("N")
    O = me.Point("origin")
    O.set_vel(N, 0)
    P = O.locatenew("center", x * N.x)
    P.set_vel(N, v * N.x)
    block = me.Particle("block", P, m)
    kane = me.KanesMethod(N, q_ind=[x], u_ind=[v], kd_eqs=[v - x.diff()])
    kane.kanes_equations([block], [(P, (m * g - k * x - c * v) * N.x)])
    return {"kane": kane, "N": N, "O": O, "P": P, "block": block, "x": x, "v": v,
                "constants": {m: 1.0, k: 2.0, c: 3.0, g: 9.8}, "initial": {x: 0.1, v: -1.0},
                "m": m}


TIMES = np.linspace(0.0, 1.0, 11)


def _system(model, times=TIMES):
    return System(model["kane"], constants=model["constants"],
                  initial_conditions=model["initial"], times=times)


# -- a scene built up after construction ------------------------------------------------

def test_a_scene_may_be_built_up_after_construction():
    q, u, N, A, O, P, L = _pendulum()
    scene = Scene(N, O)
    assert (scene.name, scene.frames_per_second, scene.visualization_frames) == \
        ("unnamed", 30, [])
    assert all(getattr(scene, a) is None for a in
               ("system", "times", "constants", "states_symbols", "states_trajectories"))
    with pytest.raises(VisualizationError, match="no VisualizationFrame to draw"):
        scene.to_html()
    scene.visualization_frames = [VisualizationFrame("bob", A, P, Sphere(L / 10))]
    with pytest.raises(VisualizationError, match=r"no motion to show.*\(times, states_symbols, "
                                                 r"states_trajectories missing\)"):
        scene.to_html()
    times = np.linspace(0, 1, 5)
    scene.times = times
    scene.states_symbols = [q, u]
    with pytest.raises(VisualizationError, match=r"\(states_trajectories missing\)"):
        scene.matrices()
    scene.states_trajectories = np.c_[times, 0 * times]
    with pytest.raises(VisualizationError, match="depends on L, which is not a constant"):
        scene.matrices()
    scene.constants = {L: 2.0}
    np.testing.assert_allclose(scene.matrices()["bob"][:, 0, 3], 2 * np.sin(times), atol=1e-12)
    data = viewer_data(scene.to_html())
    assert data["title"] == "multibody" and data["objects"][0]["args"][0] == 0.2
    scene.constants[L] = 3.0                 # in place, as PyDy lets you
    np.testing.assert_allclose(scene.matrices()["bob"][:, 0, 3], 3 * np.sin(times), atol=1e-12)
    scene.name = "pendulum"
    assert viewer_data(scene.to_html())["title"] == "pendulum"
    with pytest.raises(TypeError, match="name must be a str"):
        scene.name = 3


def test_frames_given_as_a_tuple_and_attributes_set_later_are_drawn():
    q, u, N, A, O, P, L = _pendulum()
    B = N.orientnew("B", "Axis", (2 * q, N.z))
    ball, block = VisualizationFrame("ball", A, P, Sphere(0.1)), \
        VisualizationFrame("block", N, O, Cube(0.2))
    times = np.linspace(0, 1, 3)
    scene = Scene(N, O, (ball, block), times=times, states_symbols=[q, u],
                  states_trajectories=np.c_[times, 0 * times], constants={L: 1.0})
    assert scene.visualization_frames == [ball, block]
    np.testing.assert_allclose(scene.matrices()["ball"][:, 1, 3], -np.cos(times), atol=1e-12)
    ball.reference_frame = B                 # a frame's attributes, then the scene's
    ball.origin = O.locatenew("Q", N.x)
    m = scene.matrices()["ball"]
    np.testing.assert_allclose(m[:, 0, 0], np.cos(2 * times), atol=1e-12)
    np.testing.assert_allclose(m[:, :3, 3], np.tile([1.0, 0, 0], (3, 1)), atol=1e-12)
    scene.reference_frame = B
    np.testing.assert_allclose(scene.matrices()["block"][:, 0, 1], np.sin(2 * times),
                               atol=1e-12)
    with pytest.raises(TypeError, match="ReferenceFrame"):
        scene.reference_frame = O
    with pytest.raises(TypeError, match="not a VisualizationFrame"):
        scene.visualization_frames = [ball, "block"]


def test_system_and_given_trajectories_do_not_mix():
    model = _mass_spring_damper()
    system = _system(model)
    frame = VisualizationFrame("block", model["N"], model["P"], Cube(0.1))
    scene = Scene(model["N"], model["O"], frame, times=system.times)
    with pytest.raises(VisualizationError, match="the scene's times is set, so a system cannot "
                                                 r"be.*clear_trajectories\(\)"):
        scene.system = system
    scene.clear_trajectories()
    scene.system = system
    assert scene.times is system.times and scene.states_symbols == system.states
    assert scene.constants is system.constants
    np.testing.assert_allclose(scene.states_trajectories, system.integrate())
    for attribute, value in (("times", [0, 1]), ("states_symbols", system.states),
                             ("states_trajectories", np.zeros((11, 2)))):
        with pytest.raises(ValueError, match=f"the scene shows a system, so its {attribute} "
                                             "cannot be set"):
            setattr(scene, attribute, value)
    assert len(scene.times) == 11                      # never silently ignored or kept
    with pytest.raises(VisualizationError, match="either system= or times="):
        Scene(model["N"], model["O"], frame, system=system, times=system.times)
    with pytest.raises(TypeError, match=r"system must be a multibody.System"):
        Scene(model["N"], model["O"], frame, system="sys")
    # given trajectories are checked against each other, in any order
    scene = Scene(model["N"], model["O"], frame, states_trajectories=np.zeros((3, 2)))
    with pytest.raises(VisualizationError, match="times has 4 values but states_trajectories "
                                                 "3 rows"):
        scene.times = [0, 1, 2, 3]
    with pytest.raises(VisualizationError, match="states_symbols has 1 states but "
                                                 "states_trajectories 2 columns"):
        scene.states_symbols = [model["x"]]
    scene.states_trajectories = None
    scene.times = [0, 1, 2, 3]
    with pytest.raises(VisualizationError, match=r"shape \(len\(times\), len\(states_symbols\)\) "
                                                 r"= \(4, 'm'\), not \(3, 2\)"):
        scene.states_trajectories = np.zeros((3, 2))
    with pytest.raises(VisualizationError, match="strictly increasing"):
        scene.times = [0, 2, 1, 3]


def test_constants_with_a_system_are_its_own_and_the_drawings():
    model = _mass_spring_damper()
    system = _system(model)
    r = sm.Symbol("r")
    scene = Scene(model["N"], model["O"],
                  VisualizationFrame("block", model["N"], model["P"], Sphere(r)),
                  system=system, constants={r: 0.2})
    assert dict(scene.constants) == {**system.constants, r: 0.2}
    with pytest.raises(TypeError):
        scene.constants[r] = 0.3                       # a view: set system.constants
    with pytest.raises(VisualizationError, match="constants= gives m, which the system has"):
        scene.constants = {model["m"]: 2.0}
    scene.constants = {r: 0.3}
    assert scene.page_data()["objects"][0]["args"][0] == 0.3


# -- cameras, lights, frames per second -------------------------------------------------

def test_pydys_default_camera_and_light_are_the_pages_own_view_and_lamp(seed):
    m = seed.model
    scene = seed.scene
    (camera,), (light,) = scene.cameras, scene.lights
    assert (camera.name, light.name) == ("DefaultCamera", "DefaultLight")
    assert isinstance(camera, PerspectiveCamera) and camera.reference_frame is m.N
    assert camera.origin.pos_from(m.O) == 10 * m.N.z == light.origin.pos_from(m.O)
    data = scene.page_data()
    assert data["cameras"] == [] and data["lights"] == [] and data["view"] is None
    mine = PerspectiveCamera("side", m.N, m.O.locatenew("C", 8 * m.N.z))
    lamp = PointLight("lamp", m.N, m.O.locatenew("L", 5 * m.N.y))
    other = Scene(m.N, m.O, *scene.visualization_frames, system=seed.system)
    other.cameras = [mine, *other.cameras]           # its own default camera is the page's
    other.lights.append(lamp)
    data = other.page_data()
    assert [c["name"] for c in data["cameras"]] == ["side"] and data["view"] == "side"
    assert [light["name"] for light in data["lights"]] == ["lamp"]
    other.cameras = [camera]                         # another scene's default: a camera here
    assert [c["name"] for c in other.page_data()["cameras"]] == ["DefaultCamera"]
    assert Scene(m.N, m.O, *scene.visualization_frames, system=seed.system,
                 cameras=[], lights=[]).page_data()["cameras"] == []
    with pytest.raises(TypeError, match=r"cameras: .* is not a PerspectiveCamera or "
                                        "OrthoGraphicCamera"):
        other.cameras = [lamp]


def test_frames_per_second_is_the_videos_default(seed, monkeypatch):
    asked = []
    monkeypatch.setattr("multibody.viz.video.save_video",
                        lambda scene, path, fps, **kwargs: asked.append(fps))
    from multibody.viz.seed_scene import scene as seed_scene

    scene = seed_scene(seed.model, seed.system)
    scene.save_video("a.mp4")
    scene.frames_per_second = 12
    scene.save_video("a.mp4")
    scene.save_video("a.mp4", fps=24)
    assert asked == [30.0, 12.0, 24.0]
    with pytest.raises(VisualizationError, match="frames_per_second must be a positive number"):
        scene.frames_per_second = 0


# -- PyDy's transformation-matrix methods, against PyDy ---------------------------------

def _pydy_viz():
    require("pydy", "the test oracle")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import pydy.viz.camera
        import pydy.viz.light
        import pydy.viz.shapes
        import pydy.viz.visualization_frame
    return pydy.viz


def test_transformation_matrix_methods_are_pydys(seed):
    viz = _pydy_viz()
    m = seed.model
    _times, states, symbols, constants = seed.scene.trajectory()
    rows = states[::50]
    for item in seed.scene.visualization_frames:
        theirs = viz.visualization_frame.VisualizationFrame(item.name, item.frame, item.origin,
                                                            viz.shapes.Sphere(1.0))
        expected = theirs.generate_transformation_matrix(m.N, m.O)
        assert item.generate_transformation_matrix(m.N, m.O) == expected
        functions = item.generate_numeric_transform_function(symbols, list(constants))
        theirs.generate_numeric_transform_function(symbols, list(constants))
        mine = item.evaluate_transformation_matrix(rows, constants.values())
        np.testing.assert_allclose(mine, theirs.evaluate_transformation_matrix(
            rows, list(constants.values())), atol=1e-12)
        assert len(functions) == 16
        np.testing.assert_allclose([f(*rows[3], *constants.values()) for f in functions],
                                   mine[3], atol=1e-15)
        one = item.evaluate_transformation_matrix(rows[3], list(constants.values()))
        assert len(one) == 1 and np.allclose(one[0], mine[3], atol=1e-15)
        # the same numbers as the scene's own (three.js column-major)
        np.testing.assert_allclose(mine, seed.scene.matrices()[item.name][::50]
                                   .transpose(0, 2, 1).reshape(-1, 16), atol=1e-12)


def test_transformation_matrix_methods_say_what_is_missing():
    q, u, N, A, O, P, L = _pendulum()
    frame = VisualizationFrame("bob", A, P, Sphere(0.1))
    with pytest.raises(VisualizationError, match=r"call generate_transformation_matrix\("):
        frame.generate_numeric_transform_function([q], [L])
    frame.generate_transformation_matrix(N, O)
    with pytest.raises(VisualizationError, match=r"call generate_numeric_transform_function"):
        frame.evaluate_transformation_matrix([0.0], [1.0])
    with pytest.raises(VisualizationError, match="depends on L, which is neither among the "
                                                 "dynamic variables nor the constants"):
        frame.generate_numeric_transform_function([q], [])
    with pytest.raises(VisualizationError, match=r"depends on q\(t\)"):
        frame.generate_numeric_transform_function([u], [L])
    frame.generate_numeric_transform_function([q], [L])
    with pytest.raises(VisualizationError, match=r"shape \(1,\) or \(n, 1\), not \(2,\)"):
        frame.evaluate_transformation_matrix([0.0, 1.0], [1.0])
    with pytest.raises(VisualizationError, match="2 constant value"):
        frame.evaluate_transformation_matrix([0.0], [1.0, 2.0])
    with pytest.raises(RuntimeError, match="no numbers yet"):
        VisualizationFrame(N, O, Sphere()).generate_scene_dict()


def test_scene_dicts_of_frames_cameras_and_lights_are_pydys():
    viz = _pydy_viz()
    q, u, N, A, O, P, L = _pendulum()
    C = N.orientnew("C", "Body", (0.3, 0.2, 0.1), "XYZ")
    at = O.locatenew("at", 3 * N.z + N.x)
    pairs = [(VisualizationFrame("bob", A, P, Sphere(L / 10, color="red", material="METAL")),
              viz.visualization_frame.VisualizationFrame(
                  "bob", A, P, viz.shapes.Sphere(L / 10, color="red", material="METAL"))),
             (PerspectiveCamera("c1", C, at, fov=30),
              viz.camera.PerspectiveCamera("c1", C, at, fov=30)),
             (OrthoGraphicCamera("c2", C, at, far=50), viz.camera.OrthoGraphicCamera(
                 "c2", C, at, far=50)),
             (PointLight("l", A, P, color="blue"), viz.light.PointLight("l", A, P, color="blue"))]
    for ours, theirs in pairs:
        for item in (ours, theirs):
            item.generate_transformation_matrix(N, O)
            item.generate_numeric_transform_function([q, u], [L])
            item.evaluate_transformation_matrix([[0.3, 0.0], [0.4, 0.0]], [2.0])
        if isinstance(ours, VisualizationFrame):
            mine, pydys = ours.generate_scene_dict(constant_map={L: 2.0}), \
                theirs.generate_scene_dict(constant_map={L: 2.0})
        else:
            mine, pydys = ours.generate_scene_dict(), theirs.generate_scene_dict()
        (mine,), (pydys,) = mine.values(), pydys.values()
        assert mine.pop("simulation_id") == id(ours) and pydys.pop("simulation_id") == id(theirs)
        orientation = mine.pop("init_orientation")
        np.testing.assert_allclose(orientation, pydys.pop("init_orientation"), atol=1e-15)
        assert mine == pydys
        assert ours.generate_simulation_dict()[id(ours)] == ours._visualization_matrix


# -- PyDy's JSON files and pydy-resources -----------------------------------------------

def _pydys_json(model, tmp_path, **kwargs):
    """The two JSON files PyDy itself writes for the model (the oracle)."""
    viz = _pydy_viz()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from pydy.system import System as PydySystem
        from pydy.viz.scene import Scene as PydyScene
    system = PydySystem(model["kane"], constants=model["constants"],
                        initial_conditions=model["initial"], **kwargs)
    frame = viz.visualization_frame.VisualizationFrame(
        model["N"], model["block"], viz.shapes.Sphere(model["m"] / 10, material="water"))
    scene = PydyScene(model["N"], model["O"], frame)
    (tmp_path / "pydy").mkdir()
    import os

    here = os.getcwd()
    os.chdir(tmp_path / "pydy")
    try:
        scene.generate_visualization_json_system(system, fps=20, outfile_prefix="x")
    finally:
        os.chdir(here)
    return [json.loads((tmp_path / "pydy" / f"x_{n}.json").read_text())
            for n in ("scene_desc", "simulation_data")]


def _by_name(group: dict) -> dict:
    """A group of PyDy's scene description keyed by name, without its ids."""
    return {v["name"]: {k: x for k, x in v.items() if k != "simulation_id"}
            for v in group.values()}


def test_json_files_are_pydys(tmp_path, monkeypatch):
    model = _mass_spring_damper()
    times = np.linspace(0.0, 1.0, 11)
    pydy_scene, pydy_data = _pydys_json(model, tmp_path, times=times)
    frame = VisualizationFrame(model["N"], model["block"],
                               Sphere(model["m"] / 10, material="water"))
    scene = Scene(model["N"], model["O"], frame)
    (tmp_path / "ours").mkdir()
    monkeypatch.chdir(tmp_path / "ours")
    paths = scene.generate_visualization_json_system(_system(model, times), fps=20,
                                                     outfile_prefix="x")
    assert [p.name for p in paths] == ["x_scene_desc.json", "x_simulation_data.json"]
    ours, data = (json.loads(p.read_text()) for p in paths)
    assert ours.keys() == pydy_scene.keys()
    for key in ("objects", "cameras", "lights"):
        mine, theirs = _by_name(ours[key]), _by_name(pydy_scene[key])
        assert mine.keys() == theirs.keys()
        for name in mine:
            np.testing.assert_allclose(mine[name].pop("init_orientation"),
                                       theirs[name].pop("init_orientation"), atol=1e-7)
            assert mine[name] == theirs[name]
    for key in ("source", "name", "newtonian_frame", "workspaceSize", "fps", "timeSteps",
                "constant_map", "simulationData"):
        assert ours[key] == pydy_scene[key], key
    for key in ("timeDelta", "startTime", "speedup"):
        assert ours[key] == pytest.approx(pydy_scene[key], rel=1e-12), key
    # the simulation data: the same matrices (odeint's motion there, to its tolerance)
    ids = {v["name"]: k for k, v in ours["objects"].items()}
    ids.update({v["name"]: k for group in ("cameras", "lights")
                for k, v in ours[group].items()})
    theirs = {v["name"]: k for group in ("objects", "cameras", "lights")
              for k, v in pydy_scene[group].items()}
    assert data.keys() == set(ids.values())
    for name, key in ids.items():
        np.testing.assert_allclose(data[key], pydy_data[theirs[name]], atol=1e-7)
    np.testing.assert_allclose(np.array(data[ids["unnamed"]])[:, 12],
                               scene.states_trajectories[:, 0], atol=1e-15)


def test_uneven_times_are_warned_about_in_pydys_json(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    q, u, N, A, O, P, L = _pendulum()
    times = np.array([0.0, 0.1, 0.5])
    scene = Scene(N, O, VisualizationFrame("bob", A, P, Sphere(0.1)), times=times,
                  states_symbols=[q, u], states_trajectories=np.zeros((3, 2)),
                  constants={L: 1.0})
    with pytest.warns(RuntimeWarning, match="not evenly spaced.*timeDelta = 0.25"):
        scene._generate_json(prefix="u")
    assert json.loads((tmp_path / "u_scene_desc.json").read_text())["timeSteps"] == 3


def test_create_and_remove_static_html(seed, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    scene = seed.scene
    index = scene.create_static_html(prefix="seed")
    folder = tmp_path / "pydy-resources"
    assert index == folder / "index.html"
    assert index.read_text() == scene.to_html()        # the one-file page, as save_html writes
    assert sorted(p.name for p in folder.iterdir()) == [
        "index.html", "seed_scene_desc.json", "seed_simulation_data.json"]
    assert str(index) in capsys.readouterr().out
    # not interactive here: no question, an error, and nothing written
    with pytest.raises(FileExistsError, match="pass overwrite=True"):
        scene.create_static_html(prefix="again")
    assert not (folder / "again_scene_desc.json").exists()
    scene.create_static_html(overwrite=True, silent=True, prefix="again")
    assert (folder / "again_scene_desc.json").exists() and capsys.readouterr().out == ""
    with pytest.raises(RuntimeError, match="pass force=True"):
        scene.remove_static_html()
    assert folder.is_dir()
    # in a terminal, PyDy's questions
    monkeypatch.setattr("multibody.viz.scene.pydy_files._interactive", lambda: True)
    monkeypatch.setattr("builtins.input", lambda prompt: "n")
    assert scene.create_static_html(prefix="third") is None
    assert "Aborted!" in capsys.readouterr().out and not (folder / "third_scene_desc.json")\
        .exists()
    scene.remove_static_html()
    assert folder.is_dir()
    monkeypatch.setattr("builtins.input", lambda prompt: "y")
    scene.remove_static_html()
    assert not folder.exists()
    scene.remove_static_html(force=True)               # nothing there: nothing to do


def test_display_jupyter_takes_pydys_window_size(seed, monkeypatch):
    shown = []
    monkeypatch.setattr("IPython.display.display", lambda obj: shown.append(obj.data))
    seed.scene.display_jupyter(window_size=(800, 600))
    assert 'style="width: 800px; height: 600px;' in shown[0]
    assert 'style="width: 100%; height: 560px;' in seed.scene.to_iframe()
    for bad in ((800,), (0, 600), "800x600"):
        with pytest.raises(VisualizationError, match=r"window_size|width|height"):
            seed.scene.to_iframe(window_size=bad)
