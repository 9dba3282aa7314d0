"""Scene: transforms against SymPy (and PyDy as an oracle), errors, caching, the page."""

import base64
import json
import re

import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me
from helpers import require, viewer_data

from multibody.viz import Scene, VisualizationError
from multibody.viz.shapes import Cube, Sphere
from multibody.viz.visualization_frame import VisualizationFrame


def _direct(seed, name, i):
    """The transform of object ``name`` at output ``i``, by substituting numbers in SymPy."""
    m = seed.model
    _times, states, symbols, constants = seed.scene.trajectory()
    values = dict(zip(symbols, states[i]))
    item = {v.name: v for v in seed.scene.visualization_frames}[name]
    R = m.N.dcm(item.frame)
    p = item.origin.pos_from(m.O).to_matrix(m.N)
    out = np.eye(4)
    out[:3, :3] = np.array(R.subs(values).subs(constants), dtype=float)
    out[:3, 3] = np.array(p.subs(values).subs(constants), dtype=float).ravel()
    return out


@pytest.mark.parametrize("i", [0, 137, 499])
def test_seed_transforms_match_sympy(seed, i):
    matrices = seed.scene.matrices()
    for name in ["block", "cpendulum", "spendulum", "bob"]:
        np.testing.assert_allclose(matrices[name][i], _direct(seed, name, i), atol=1e-12)


def test_seed_transforms_are_rigid_and_where_the_seed_says(seed):
    matrices = seed.scene.matrices()
    _times, states, _symbols, constants = seed.scene.trajectory()
    q1, q2, q3 = states[:, 0], states[:, 1], states[:, 2]
    l = constants[seed.model.l]
    for m in matrices.values():
        R = m[:, :3, :3]
        np.testing.assert_allclose(R @ R.transpose(0, 2, 1), np.broadcast_to(np.eye(3), R.shape),
                                   atol=1e-12)
    np.testing.assert_allclose(matrices["block"][:, 0, 3], q1)
    bob = matrices["bob"][:, :3, 3]
    np.testing.assert_allclose(bob[:, 0], q1 + l * np.sin(q2) + l * np.sin(q2 + q3), atol=1e-12)
    np.testing.assert_allclose(bob[:, 1], -l * np.cos(q2) - l * np.cos(q2 + q3), atol=1e-12)
    # the plate's local y axis (its length) is B.y: (-sin q2, cos q2, 0) in N
    np.testing.assert_allclose(matrices["cpendulum"][:, :2, 1],
                               np.c_[-np.sin(q2), np.cos(q2)], atol=1e-12)


def test_seed_transforms_match_pydy(seed):
    """PyDy (test oracle only) builds the same matrices, row-major of three.js column-major."""
    require("pydy", "the test oracle")
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from pydy.viz.shapes import Sphere as PydySphere
        from pydy.viz.visualization_frame import VisualizationFrame as PydyFrame
    m = seed.model
    _times, states, symbols, constants = seed.scene.trajectory()
    ours = seed.scene.matrices()
    for item in seed.scene.visualization_frames:
        frame = PydyFrame(item.name, item.frame, item.origin, PydySphere(1.0))
        frame.generate_transformation_matrix(m.N, m.O)
        frame.generate_numeric_transform_function(symbols, list(constants))
        theirs = np.array(frame.evaluate_transformation_matrix(states, list(constants.values())))
        column_major = ours[item.name].transpose(0, 2, 1).reshape(-1, 16)
        np.testing.assert_allclose(column_major, theirs, atol=1e-12)


def _pendulum():
    q, u = me.dynamicsymbols("q u")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (q, N.z))
    O = me.Point("O")
    P = O.locatenew("P", -sm.Symbol("L") * A.y)
    return q, u, N, A, O, P


def test_direct_data_and_time_dependence():
    q, u, N, A, O, P = _pendulum()
    L = sm.Symbol("L")
    t = me.dynamicsymbols._t
    mover = O.locatenew("M", t * N.x)
    times = np.linspace(0, 2, 5)
    scene = Scene(N, O, VisualizationFrame("bob", A, P, Sphere(L / 10)),
                  VisualizationFrame("mover", N, mover, Cube(0.1)),
                  times=times, states_symbols=[q, u],
                  states_trajectories=np.c_[times, np.zeros(5)], constants={L: 2.0})
    m = scene.matrices()
    np.testing.assert_allclose(m["bob"][:, 0, 3], 2.0 * np.sin(times), atol=1e-12)
    np.testing.assert_allclose(m["mover"][:, 0, 3], times)
    assert scene.page_data()["objects"][0]["args"][0] == pytest.approx(0.2)


def test_errors_name_the_offending_thing():
    q, u, N, A, O, P = _pendulum()
    L = sm.Symbol("L")
    times = np.linspace(0, 1, 3)
    data = {"times": times, "states_symbols": [q, u], "states_trajectories": np.zeros((3, 2)),
                "constants": {L: 1.0}}
    ball = Sphere(0.1)
    with pytest.raises(VisualizationError, match="two visualization frames are named 'a'"):
        Scene(N, O, VisualizationFrame("a", A, P, ball), VisualizationFrame("a", N, O, ball),
              **data)
    w = me.dynamicsymbols("w")
    D = N.orientnew("D", "Axis", (w, N.x))
    with pytest.raises(VisualizationError, match=r"'d' depends on w\(t\), which the system's "
                                                 r"states do not determine"):
        Scene(N, O, VisualizationFrame("d", D, O, ball), **data)
    with pytest.raises(VisualizationError, match="depends on k, which is not a constant"):
        Scene(N, O, VisualizationFrame("k", N, O.locatenew("K", sm.Symbol("k") * N.x), ball),
              **data)
    with pytest.raises(VisualizationError, match=r"orientation of frame E .* not defined"):
        Scene(N, O, VisualizationFrame("e", me.ReferenceFrame("E"), O, ball), **data)
    with pytest.raises(VisualizationError, match=r"position of point Q .* not defined"):
        Scene(N, O, VisualizationFrame("q", N, me.Point("Q"), ball), **data)
    with pytest.raises(VisualizationError, match="shape of VisualizationFrame 's' depends on r"):
        Scene(N, O, VisualizationFrame("s", N, O, Sphere(sm.Symbol("r"))), **data)
    with pytest.raises(VisualizationError, match=r"'s' depends on q\(t\): a shape's size is"):
        Scene(N, O, VisualizationFrame("s", N, O, Sphere(1 + q ** 2)), **data)
    with pytest.raises(VisualizationError, match="not a VisualizationFrame"):
        Scene(N, O, ball, **data)
    with pytest.raises(VisualizationError, match="either system= or times="):
        Scene(N, O, VisualizationFrame("b", A, P, ball), system=object(), **data)
    with pytest.raises(VisualizationError, match="shape"):
        Scene(N, O, VisualizationFrame("b", A, P, ball), times=times, states_symbols=[q, u],
              states_trajectories=np.zeros((2, 2)), constants={L: 1.0})
    scene = Scene(N, O, VisualizationFrame("b", A, P, ball), **data)
    with pytest.raises(VisualizationError,
                       match="axes_arrow_length must be a positive number, not -1"):
        scene.to_html(axes_arrow_length=-1)
    with pytest.raises(VisualizationError, match="trails: 'x' is neither a Point nor one of"):
        scene.to_html(trails=["x"])
    with pytest.raises(VisualizationError, match="plot: 'z' is not a state"):
        scene.to_html(plot=["z"])


def test_visualization_frame_call_forms():
    _q, _u, _N, A, _O, P = _pendulum()
    body = me.RigidBody("rod", P, A, 1, (me.inertia(A, 1, 1, 1), P))
    particle = me.Particle("p", P, 1)
    for v in [VisualizationFrame(body, Sphere(1, name="s1")),
              VisualizationFrame("x", A, particle, Sphere(1)),
              VisualizationFrame(A, P, Sphere(1, name="s1"))]:
        assert v.frame is A and v.origin is P
    assert VisualizationFrame(body, Sphere(1, name="s1")).name == "s1"
    with pytest.raises(VisualizationError, match="is not a Point"):
        VisualizationFrame("x", A, 3.0, Sphere(1))
    with pytest.raises(VisualizationError, match="not a shape"):
        VisualizationFrame("x", A, P, "sphere")
    with pytest.raises(VisualizationError, match="takes"):
        VisualizationFrame("x", A)


class _CountingSystem:
    """Wraps a System to count integrations."""

    def __init__(self, system):
        self.system, self.calls = system, 0

    def __getattr__(self, name):
        return getattr(self.system, name)

    def integrate(self):
        self.calls += 1
        return self.system.integrate()


def test_trajectory_is_cached_until_the_system_changes(seed):
    from multibody.models.multidof_holonomic import multidof_holonomic
    from multibody.viz.seed_scene import scene as seed_scene

    counting = _CountingSystem(multidof_holonomic(seed.model))
    scene = seed_scene(seed.model, counting)
    first = scene.matrices()["block"][0, 0, 3]
    scene.to_html()
    scene.matrices()
    assert counting.calls == 1 and first == pytest.approx(1.0)
    counting.initial_conditions[seed.model.q[0]] = 5.0
    assert scene.matrices()["block"][0, 0, 3] == pytest.approx(5.0)
    assert counting.calls == 2
    counting.constants[seed.model.l] = 3.0
    scene.to_html()
    assert counting.calls == 3
    counting.system.times = np.linspace(0, 1, 11)
    assert scene.matrices()["bob"].shape == (11, 4, 4)


def test_page_is_self_contained_and_small(seed):
    page = seed.scene.to_html(axes_arrow_length=1.0)
    # three.js: only what the viewer uses (was 0.93 MB); 700,159 with the spline split at jumps,
    # 700,527 with the integrators' onStep (DOP853 and the Worker are in live pages only);
    # 691,933 with the sliders' code (static/live.js) in live pages only
    assert len(page) < 693_000
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", page, re.I)
    assert "<script src" not in page
    assert "Content-Security-Policy" in page and "default-src 'none'" in page
    scripts = re.findall(r"<script([^>]*)>(.*?)</script>", page, re.S)
    assert [attrs for attrs, _ in scripts] == [' type="application/json" id="mb-data"', "",
                                              ' id="mb-code"', ' type="module"']
    three, code = scripts[1][1], scripts[2][1]
    assert "var THREE=" in three and "OrbitControls" in three and "WebGLRenderer" in three
    assert "var multibodyRuntime" in code and "function poses(t, x, p, out)" in code
    assert "const model = null" in code           # not live: no equations of motion
    assert not re.search(r"^\s*import\b", scripts[3][1], re.M)     # nothing to fetch
    data = viewer_data(page)
    assert [o["name"] for o in data["objects"]] == ["block", "cpendulum", "spendulum", "bob"]
    assert data["axes"] == 1.0
    # the states once, float64; no transforms (the page computes them)
    states = np.frombuffer(base64.b64decode(data["states"]), "<f8").reshape(500, 6)
    np.testing.assert_array_equal(states, seed.scene.trajectory()[1])
    assert "transforms" not in data and data["thinned"] is None
    assert [s["name"] for s in data["plot"]] == ["q1", "q2", "q3"]
    # p: the generated code's parameters, the system's constants and the numbers
    # taken out of its (traced) input functions
    _, equations, p, _ = seed.system._start_plan()
    assert data["p"] == list(p)
    for c in seed.system.constants_symbols:
        assert data["p"][equations.constants.index(c)] == seed.system.constants[c]


def test_many_output_times_are_thinned_to_max_frames():
    """1e6 output times made a 299 MB page; the page keeps max_frames of them and says so."""
    import sympy.physics.mechanics as me

    q = me.dynamicsymbols("q")
    N, O = me.ReferenceFrame("N"), me.Point("O")
    A = N.orientnew("A", "Axis", (q, N.z))
    times = np.linspace(0.0, 20.0, 1_000_000)
    scene = Scene(N, O, VisualizationFrame("bob", A, O.locatenew("P", -A.y), Sphere(0.1)),
                  times=times, states_symbols=[q], states_trajectories=np.sin(times)[:, None])
    page = scene.to_html()
    assert len(page) < 800_000
    data = viewer_data(page)
    assert data["thinned"] == {"shown": 3000, "total": 1_000_000}
    kept = np.frombuffer(base64.b64decode(data["times"]), "<f8")
    assert kept[0] == 0.0 and kept[-1] == 20.0 and len(kept) == 3000
    np.testing.assert_array_equal(np.isin(kept, times), True)     # output times, not new ones
    small = viewer_data(scene.to_html(max_frames=50))
    assert small["thinned"] == {"shown": 50, "total": 1_000_000}
    for bad in (1, 2.5, True, "10"):
        with pytest.raises(VisualizationError, match="max_frames"):
            scene.to_html(max_frames=bad)


def test_iframe_srcdoc_and_display_jupyter(seed, monkeypatch):
    import html

    shown = []
    monkeypatch.setattr("IPython.display.display", lambda obj: shown.append(obj))
    seed.scene.display_jupyter(axes_arrow_length=1.0)
    (obj,) = shown
    text = obj.data
    assert text.startswith('<div class="multibody-viewer"><div class="multibody-untrusted">')
    assert 'sandbox="allow-scripts"' in text
    srcdoc = html.unescape(re.search(r'srcdoc="([^"]*)"', text).group(1))
    assert srcdoc == seed.scene.to_html(axes_arrow_length=1.0)


def test_display_without_browser_prints_the_path(seed, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr("webbrowser.open", lambda url: False)
    path = seed.scene.display(tmp_path / "a.html")
    assert path.is_file() and str(path) in capsys.readouterr().out
    opened = []
    monkeypatch.setattr("webbrowser.open", lambda url: opened.append(url) or True)
    path = seed.scene.display()
    assert opened == [path.as_uri()] and path.suffix == ".html"
    path.unlink()


def test_trails_of_objects_and_points(seed):
    """A trail follows an object's centre (offset 9 of its pose) or a point's own position,
    which the page's generated code computes (browser tests check the numbers)."""
    m = seed.model
    data = seed.scene.page_data(trails=["bob", m.Bo])
    bob, mass_center = data["trails"]
    assert bob == {"name": "bob", "offset": 3 * 12 + 9, "color": bob["color"]}
    # one name or point is one trail (not the letters of the name); one state, one plot
    assert seed.scene.page_data(trails="bob")["trails"] == [bob]
    (alone,) = seed.scene.page_data(trails=m.Bo)["trails"]
    assert (alone["name"], alone["offset"]) == ("B_o", 4 * 12)
    assert [p["name"] for p in seed.scene.page_data(plot="q2")["plot"]] == ["q2"]
    assert [p["name"] for p in seed.scene.page_data(plot=m.q[0])["plot"]] == ["q1"]
    assert mass_center["name"] == "B_o" and mass_center["offset"] == 4 * 12
    assert f"out[{4 * 12 + 2}]" in data["code"] and f"out[{4 * 12 + 3}]" not in data["code"]
    with pytest.raises(VisualizationError, match="point Q"):
        seed.scene.page_data(trails=[me.Point("Q")])


def _forced_mass(radius=None, **constants):
    """A scene of the mass-spring-damper (driven by the specified ``F``), counting integrations."""
    from multibody import System
    from multibody.models.mass_spring_damper import derive

    m = derive()
    system = System(m.kane, constants={m.m: 1.0, m.c: 0.0, m.k: 4.0},
                    initial_conditions={m.x: 0.0, m.v: 0.0}, times=np.linspace(0, 1, 11))
    counting = _CountingSystem(system)
    shape = Cube(0.1) if radius is None else Sphere(radius)
    scene = Scene(m.N, m.O, VisualizationFrame("mass", m.N, m.P, shape), system=counting,
                  **constants)
    return m, counting, scene


def _end(scene):
    return scene.matrices()["mass"][-1, 0, 3]


def test_a_new_specified_function_simulates_again_even_at_a_reused_address():
    m, counting, scene = _forced_mass()

    def force(value):
        return lambda x, t: value

    counting.specifieds[m.F] = force(1.0)
    pushed = _end(scene)
    assert pushed > 0.1 and counting.calls == 1
    for _ in range(5):
        counting.specifieds[m.F] = 0.0            # frees the function before...
        counting.specifieds[m.F] = force(-1.0)    # ...one likely made at its address
        assert _end(scene) == pytest.approx(-pushed)
        counting.specifieds[m.F] = 0.0
        counting.specifieds[m.F] = force(1.0)
        assert _end(scene) == pytest.approx(pushed)
    assert counting.calls == 11


def test_callables_are_compared_by_identity_and_invalidate_simulates_again():
    m, counting, scene = _forced_mass()
    gain = [1.0]
    counting.specifieds[m.F] = lambda x, t: gain[0]
    pushed = _end(scene)
    gain[0] = -1.0                     # the same function, another result: the cache can't see
    assert _end(scene) == pushed and counting.calls == 1
    scene.invalidate()
    assert _end(scene) == pytest.approx(-pushed) and counting.calls == 2
    assert _end(scene) == pytest.approx(-pushed) and counting.calls == 2


def test_numpy_scalars_are_compared_by_value():
    m, counting, scene = _forced_mass()
    counting.constants[m.k] = np.float32(2.5)
    counting.initial_conditions[m.x] = np.int64(1)
    scene.matrices()
    counting.constants[m.k] = np.float32(2.5)        # another object, the same number
    counting.initial_conditions[m.x] = np.int64(1)
    scene.to_html()
    assert counting.calls == 1
    counting.constants[m.k] = np.float32(3.5)
    scene.matrices()
    assert counting.calls == 2


def test_drawing_constants_with_a_system():
    r = sm.Symbol("r")
    with pytest.raises(VisualizationError, match=r"depends on r, which is not a constant of the "
                                                 r"system \(give its value with "
                                                 r"Scene\(\.\.\., constants="):
        _forced_mass(radius=r)
    m, counting, scene = _forced_mass(radius=r, constants={r: 0.2})
    assert scene.page_data()["objects"][0]["args"][0] == pytest.approx(0.2)
    assert scene.trajectory()[3][m.k] == 4.0 and scene.trajectory()[3][r] == 0.2
    with pytest.raises(VisualizationError, match="constants= gives k, which the system has"):
        _forced_mass(radius=r, constants={r: 0.2, m.k: 3.0})
    counting.constants[r] = 0.3          # later, in the system too: still one value only
    with pytest.raises(VisualizationError, match="constants= gives r, which the system has"):
        scene.matrices()


@pytest.mark.parametrize("bad", ["x", "1.0", True, None, float("nan"), [1.0]])
def test_a_constant_that_is_not_a_number_is_a_visualization_error(bad):
    q, u, N, A, O, P = _pendulum()
    L = sm.Symbol("L")
    with pytest.raises(VisualizationError, match=r"constants: the value of L must be a finite"):
        Scene(N, O, VisualizationFrame("bob", A, P, Sphere(0.1)), times=[0.0, 1.0],
              states_symbols=[q, u], states_trajectories=np.zeros((2, 2)), constants={L: bad})


def test_direct_data_are_copied_and_read_only():
    q, u, N, A, O, P = _pendulum()
    L = sm.Symbol("L")
    times = np.linspace(0, 1, 3)
    states = np.c_[times, times]
    scene = Scene(N, O, VisualizationFrame("bob", A, P, Sphere(0.1)), times=times,
                  states_symbols=[q, u], states_trajectories=states, constants={L: 1.0})
    before = scene.matrices()["bob"].copy()
    states[:] = 7.0
    times[:] = [5, 6, 7]
    np.testing.assert_array_equal(scene.matrices()["bob"], before)
    np.testing.assert_array_equal(scene.trajectory()[0], [0, 0.5, 1])
    for array in scene.trajectory()[:2]:
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 1.0


def test_visualization_frames_is_a_list_that_may_be_set(seed):
    from multibody.viz.seed_scene import scene as seed_scene

    frames = seed.scene.visualization_frames
    assert isinstance(frames, list) and next(v.name for v in frames) == "block"
    scene = seed_scene(seed.model, seed.system)
    scene.visualization_frames = scene.visualization_frames[:1]
    assert list(scene.matrices()) == ["block"]
    assert [o["name"] for o in scene.page_data()["objects"]] == ["block"]
    with pytest.raises(VisualizationError, match="two visualization frames are named 'block'"):
        scene.visualization_frames = frames[:1] * 2
    scene.visualization_frames.append(frames[0])        # in place: checked when drawn
    with pytest.raises(VisualizationError, match="two visualization frames are named 'block'"):
        scene.matrices()


def _small_scene(name="bob", title="multibody"):
    q, u, N, A, O, P = _pendulum()
    times = np.linspace(0, 1, 3)
    return Scene(N, O, VisualizationFrame(name, A, P, Sphere(0.1)), times=times,
                 states_symbols=[q, u], states_trajectories=np.zeros((3, 2)),
                 constants={sm.Symbol("L"): 1.0}, name=title)


@pytest.mark.parametrize("options, match", [
    ({"axes_arrow_length": "x"}, "axes_arrow_length must be a positive number, not 'x'"),
    ({"axes_arrow_length": True}, "axes_arrow_length must be a positive number, not True"),
    ({"axes_arrow_length": float("nan")}, "axes_arrow_length must be a positive number"),
    ({"height": "100%"}, r"height must be a positive whole number of pixels, not '100%'"),
    ({"height": 0}, "height must be a positive whole number of pixels, not 0"),
])
def test_bad_page_options_are_visualization_errors(options, match):
    with pytest.raises(VisualizationError, match=match):
        _small_scene().to_iframe(**options)


def test_names_cannot_break_out_of_the_data_script():
    from multibody.viz import page

    name = "</script><!--<script>&"
    text = _small_scene(name, title=name).to_html()
    data = re.search(r'id="mb-data">(.*?)</script>', text, re.S).group(1)
    assert "<" not in data and ">" not in data and "&" not in data
    assert json.loads(data)["objects"][0]["name"] == name
    with pytest.raises(VisualizationError, match="not finite"):
        page.render({"title": "t", "transforms": float("nan")})


def test_point_positions_of_fixed_moving_and_constant_points(seed):
    m = seed.model
    times, _states, _symbols, constants = seed.scene.trajectory()
    np.testing.assert_array_equal(seed.scene.point_positions(m.O), np.zeros((len(times), 3)))
    fixed = m.O.locatenew("F", m.l * m.N.y + 0.5 * m.N.z)
    np.testing.assert_allclose(seed.scene.point_positions(fixed),
                               np.tile([0.0, constants[m.l], 0.5], (len(times), 1)))
    np.testing.assert_allclose(seed.scene.point_positions(m.Pc), seed.scene.matrices()["bob"]
                               [:, :3, 3], atol=1e-12)


def test_frames_and_points_changed_in_place_are_drawn_as_they_are_now():
    """SymPy's set_pos / orient_axis change a point or frame in place: the scene follows."""
    q = me.dynamicsymbols("q")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (q, N.z))
    O = me.Point("O")
    P = O.locatenew("P", -A.y)
    times = np.linspace(0, 1, 3)
    scene = Scene(N, O, VisualizationFrame("bob", A, P, Sphere(0.1)), times=times,
                  states_symbols=[q], states_trajectories=times[:, None])
    first = scene.to_html()
    np.testing.assert_allclose(scene.matrices()["bob"][2, :3, 3], [np.sin(1), -np.cos(1), 0])
    P.set_pos(O, -3 * A.y)
    A.orient_axis(N, N.x, q)
    # -3 A.y with A turned by q about N.x: (0, -3 cos q, -3 sin q)
    np.testing.assert_allclose(scene.matrices()["bob"][2, :3, 3],
                               [0, -3 * np.cos(1), -3 * np.sin(1)], atol=1e-15)
    np.testing.assert_allclose(scene.matrices()["bob"][2, :3, :3],
                               [[1, 0, 0], [0, np.cos(1), -np.sin(1)], [0, np.sin(1), np.cos(1)]],
                               atol=1e-15)
    assert scene.to_html() != first


def test_a_pose_that_is_not_a_number_is_an_error_before_anything_is_written(tmp_path,
                                                                            monkeypatch):
    """sqrt(q) with q < 0: the page would draw nothing and fit its view to NaN."""
    q = me.dynamicsymbols("q")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    times = np.linspace(0, 1, 11)
    data = {"times": times, "states_symbols": [q], "states_trajectories": (times - 0.5)[:, None]}
    ball = Scene(N, O, VisualizationFrame("ball", N, O.locatenew("P", sm.sqrt(q) * N.x),
                                          Sphere(0.1)), **data)
    with pytest.raises(VisualizationError, match="the pose of 'ball' is not finite at t = 0"):
        ball.to_html()
    turned = Scene(N, O, VisualizationFrame("arm", N.orientnew("A", "Axis", (sm.acos(4 * q), N.z)),
                                            O, Sphere(0.1)), **data)
    with pytest.raises(VisualizationError, match="the pose of 'arm' is not finite at t = 0"):
        turned.to_html()
    trail = Scene(N, O, VisualizationFrame("fine", N, O, Sphere(0.1)), **data)
    with pytest.raises(VisualizationError, match=r"position of point R is not finite at t = 0.7"):
        trail.to_html(trails=[O.locatenew("R", sm.sqrt(0.15 - q) * N.y)])
    monkeypatch.chdir(tmp_path)
    with pytest.raises(VisualizationError, match="not finite"):
        ball.create_static_html(overwrite=True, silent=True)
    assert not list(tmp_path.iterdir())


def test_the_plot_has_one_unit_per_axis(seed):
    """Lengths in m, angles in degrees (as the angle boxes show them), a speed that is one
    coordinate's rate in m/s or deg/s; a speed that is neither (the seed's u2: q2' =
    3 (u2 - u1 cos q2) / (2 l)) has no unit. They were all drawn on one axis, m with rad."""
    states = seed.system.states
    plot = seed.scene.page_data(plot=states)["plot"]
    assert [(p["name"], p["unit"]) for p in plot] == [
        ("q1", "m"), ("q2", "deg"), ("q3", "deg"), ("u1", "m/s"), ("u2", ""), ("u3", "deg/s")]
    assert [p["scale"] for p in plot] == [1.0, 180 / np.pi, 180 / np.pi, 1.0, 1.0, 180 / np.pi]
    # without a system: the coordinates are the states the poses use, angles those in a sine
    q, x, w = me.dynamicsymbols("q x w")
    N, O = me.ReferenceFrame("N"), me.Point("O")
    A = N.orientnew("A", "Axis", (q, N.z))
    times = np.linspace(0.0, 1.0, 3)
    scene = Scene(N, O, VisualizationFrame("arm", A, O.locatenew("P", x * N.x), Sphere(0.1)),
                  times=times, states_symbols=[q, x, w],
                  states_trajectories=np.zeros((3, 3)))
    assert [(p["name"], p["unit"]) for p in scene.page_data(plot=[q, x, w])["plot"]] == [
        ("q", "deg"), ("x", "m"), ("w", "")]
