"""Cameras and lights with PyDy's signatures, the up axis, and views that follow the motion."""

from __future__ import annotations

import chromium
import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me

from multibody.viz import (
    OrthoGraphicCamera,
    PerspectiveCamera,
    PointLight,
    Scene,
    VisualizationError,
)
from multibody.viz.scene.description import _up_rotation
from multibody.viz.shapes import Cylinder, Sphere
from multibody.viz.visualization_frame import VisualizationFrame

API = "multibodyViewer"


# -- PyDy's signatures ----------------------------------------------------------------------

def _placements():
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (sm.Symbol("a"), N.z))
    O = me.Point("O")
    P = O.locatenew("P", N.x)
    body = me.RigidBody("body", P, A, sm.Symbol("m"), (me.inertia(A, 1, 1, 1), P))
    particle = me.Particle("pa", P, sm.Symbol("m"))
    return N, O, A, P, [("c", body), ("c", N, particle), ("c", N, O), (N, O)]


@pytest.mark.parametrize("kwargs", [{}, {"fov": 30, "near": 0.5, "far": 50}])
def test_cameras_and_lights_behave_as_pydys(kwargs):
    import pydy.viz.camera as pc
    import pydy.viz.light as pl

    N, O, A, P, calls = _placements()
    for args in calls:
        for ours_cls, theirs_cls, extra in (
                (PerspectiveCamera, pc.PerspectiveCamera, kwargs),
                (OrthoGraphicCamera, pc.OrthoGraphicCamera,
                 {k: v for k, v in kwargs.items() if k != "fov"}),
                (PointLight, pl.PointLight, {"color": "blue"} if kwargs else {})):
            ours, theirs = ours_cls(*args, **extra), theirs_cls(*args, **extra)
            for attribute in ("name", "reference_frame", "origin", "fov", "near", "far",
                              "color"):
                if hasattr(theirs, attribute):
                    assert getattr(ours, attribute) == getattr(theirs, attribute), attribute
            assert (str(ours), repr(ours)) == (str(theirs), repr(theirs))
            # settable as in PyDy
            ours.name, ours.reference_frame, ours.origin = "x1", A, P
            assert (ours.name, ours.reference_frame, ours.origin) == ("x1", A, P)
    camera = PerspectiveCamera(N, O)
    camera.fov, camera.near, camera.far = 30, 10, 500
    assert (camera.fov, camera.near, camera.far) == (30.0, 10.0, 500.0)
    with pytest.raises(TypeError):
        PointLight(N, O).color = 3
    with pytest.raises(TypeError, match="unexpected keyword argument 'zoom'"):
        PerspectiveCamera(N, O, zoom=2)
    with pytest.raises(VisualizationError, match="PerspectiveCamera takes"):
        PerspectiveCamera(N)


# -- the up axis ----------------------------------------------------------------------------

@pytest.mark.parametrize("up", ["z", "-y", "x+y", "-z"])
def test_up_rotation_turns_up_to_the_page_up(up):
    N = me.ReferenceFrame("N")
    vector = {"z": N.z, "-y": -N.y, "x+y": N.x + N.y, "-z": -N.z}[up]
    m = np.array(_up_rotation(N, vector)).reshape(4, 4).T
    u = np.array([float(c) for c in vector.to_matrix(N)])
    np.testing.assert_allclose(m[:3, :3] @ (u / np.linalg.norm(u)), [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(m[:3, :3] @ m[:3, :3].T, np.eye(3), atol=1e-15)
    assert np.linalg.det(m[:3, :3]) == pytest.approx(1.0)
    for bad in (N.x * sm.Symbol("a"), 0 * N.x, "z"):
        with pytest.raises(VisualizationError, match="up must be"):
            _up_rotation(N, bad)


def _z_up_pendulum():
    """A pendulum hanging along -N.z (gravity along -z, as z-up models have it)."""
    q = me.dynamicsymbols("q")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (q, N.y))
    O = me.Point("O")
    bob = O.locatenew("P", -2 * A.z)
    times = np.linspace(0, 2, 21)
    return Scene(N, O, VisualizationFrame("rod", A, O.locatenew("R", -A.z), Cylinder(2, 0.02)),
                 VisualizationFrame("bob", A, bob, Sphere(0.2)), times=times, states_symbols=[q],
                 states_trajectories=0.5 * np.sin(3 * times)[:, None], up=N.z)


def test_a_z_up_model_hangs_down_on_the_page(browser, tmp_path):
    path = _z_up_pendulum().save_html(tmp_path / "z.html", autoplay=False)
    watched = chromium.open_page(browser, path.as_uri())
    try:
        page = watched.page
        page.evaluate(f"{API}.setTime(0)")
        scene_frame = page.evaluate(f"{API}.matrix('bob')")[12:15]
        on_page = page.evaluate(f"{API}.worldMatrix('bob')")[12:15]
        np.testing.assert_allclose(scene_frame, [0, 0, -2], atol=1e-12)
        np.testing.assert_allclose(on_page, [0, -2, 0], atol=1e-12)      # down on the screen
        assert watched.console_errors == []
    finally:
        watched.page.close()


# -- cameras and lights in the page -----------------------------------------------------------

def test_a_camera_riding_on_a_body_and_a_light_on_the_bob(browser, tmp_path, seed):
    from multibody.models.multidof_holonomic import derive, multidof_holonomic
    from multibody.viz.seed_scene import scene as seed_scene

    m = derive()
    base = seed_scene(m, multidof_holonomic(m))
    camera = PerspectiveCamera("on B", m.B, m.Pab.locatenew("cam", 6 * m.B.z), fov=50,
                               near=0.1, far=100)
    top = OrthoGraphicCamera("top", m.N.orientnew("T", "Axis", (-sm.pi / 2, m.N.x)),
                             m.O.locatenew("above", 10 * m.N.y))
    lamp = PointLight("lamp", m.C, m.Pc, color="lightyellow")
    scene = Scene(m.N, m.O, *base.visualization_frames, system=base.system,
                  cameras=[camera, top], lights=[lamp])
    path = scene.save_html(tmp_path / "cameras.html", autoplay=False)
    watched = chromium.open_page(browser, path.as_uri())
    try:
        page = watched.page
        assert page.evaluate(f"{API}.view()") == "on B"                 # the first camera
        assert page.evaluate(f"{API}.views") == ["fit", "follow", "follow:block",
                                                 "follow:cpendulum", "follow:spendulum",
                                                 "follow:bob", "on B", "top"]
        times = scene.trajectory()[0]
        matrices = scene.matrices()
        for i in (0, 123, 400):
            page.evaluate(f"{API}.setTime({times[i]})")
            got = np.array(page.evaluate(
                f"{API}.activeCamera().updateMatrixWorld(true), "
                f"Array.from({API}.activeCamera().matrixWorld.elements)")).reshape(4, 4).T
            block, plate = matrices["block"][i], matrices["cpendulum"][i]
            np.testing.assert_allclose(got[:3, :3], plate[:3, :3], atol=1e-9)   # B's axes
            np.testing.assert_allclose(got[:3, 3], block[:3, 3] + 6 * plate[:3, 2], atol=1e-9)
            light = page.evaluate(f"{API}.world.children.find(c => c.isPointLight)"
                                  ".position.toArray()")
            np.testing.assert_allclose(light, matrices["bob"][i][:3, 3], atol=1e-9)
        assert page.evaluate(f"{API}.activeCamera().fov") == 50
        assert not page.evaluate(f"{API}.controls.enabled")      # the camera rides the body
        page.select_option("#mb-view", "top")
        assert page.evaluate(f"{API}.activeCamera().isOrthographicCamera")
        ndc = page.evaluate(f"""() => {{ const v = {API}, out = [];
            for (const t of v.times.filter((_, i) => i % 25 === 0)) {{
                v.setTime(t);
                for (const name of v.names) {{
                    const m = v.worldMatrix(name);
                    const p = new v.THREE.Vector3(m[12], m[13], m[14]);
                    out.push(p.project(v.activeCamera()).toArray());
                }} }}
            return out; }}""")
        assert np.abs(np.array(ndc)[:, :2]).max() < 1.0                # all in the top view
        page.select_option("#mb-view", "fit")
        assert page.evaluate(f"{API}.controls.enabled")
        assert watched.console_errors == []
    finally:
        watched.page.close()
    with pytest.raises(VisualizationError, match=r"cameras: .* is not a PerspectiveCamera"):
        Scene(m.N, m.O, *base.visualization_frames, system=base.system, cameras=[lamp])
    with pytest.raises(VisualizationError, match="view 'nope' is not one of"):
        scene.to_html(view="nope")


def _travelling_disc():
    """A disc rolling 100 m along N.x in 20 s: the whole travel makes it a speck."""
    x, spin = me.dynamicsymbols("x spin")
    N = me.ReferenceFrame("N")
    D = N.orientnew("D", "Axis", (spin, N.z))
    O = me.Point("O")
    centre = O.locatenew("C", x * N.x + 0.3 * N.y)
    times = np.linspace(0, 20, 201)
    return Scene(N, O, VisualizationFrame("disc", D.orientnew("E", "Axis", (sm.pi / 2, D.x)),
                                          centre, Cylinder(0.05, 0.3)),
                 times=times, states_symbols=[x, spin],
                 states_trajectories=np.c_[5 * times, -5 * times / 0.3])


def _projected(page, name, size):
    """Where ``name``'s centre is on screen (NDC) and how big ``size`` metres look there."""
    return page.evaluate(f"""([name, size]) => {{ const v = {API};
        const m = v.worldMatrix(name), c = new v.THREE.Vector3(m[12], m[13], m[14]);
        const side = c.clone().add(new v.THREE.Vector3(size, 0, 0));
        const a = c.project(v.activeCamera()), b = side.project(v.activeCamera());
        return [a.x, a.y, Math.hypot(b.x - a.x, b.y - a.y)]; }}""", [name, size])


def test_a_travelling_mechanism_is_followed_not_a_speck(browser, tmp_path):
    path = _travelling_disc().save_html(tmp_path / "disc.html", autoplay=False)
    watched = chromium.open_page(browser, path.as_uri())
    try:
        page = watched.page
        assert page.evaluate(f"{API}.view()") == "follow"              # chosen for the travel
        for t in (0.0, 7.3, 20.0):
            page.evaluate(f"{API}.setTime({t})")
            x, y, size = _projected(page, "disc", 0.3)
            assert abs(x) < 0.2 and abs(y) < 0.3, t                     # kept in view
            assert size > 0.1, t                                         # and big
        assert page.evaluate(f"{API}.scene.children.find(c => c.type === 'GridHelper').visible")
        page.evaluate(f"{API}.setView('fit')")
        page.evaluate(f"{API}.setTime(10)")
        assert _projected(page, "disc", 0.3)[2] < 0.02                   # the speck
        assert watched.console_errors == []
    finally:
        watched.page.close()


def test_following_one_object(browser, seed_page):
    watched = chromium.open_page(browser, seed_page.as_uri())
    try:
        page = watched.page
        page.evaluate(f"{API}.setView('follow:bob')")
        for t in (0.0, 3.3, 11.0):
            page.evaluate(f"{API}.setTime({t})")
            x, y, _ = _projected(page, "bob", 0.2)
            assert abs(x) < 1e-6 and abs(y) < 1e-6
        assert watched.console_errors == []
    finally:
        watched.page.close()
