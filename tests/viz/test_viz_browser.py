"""The viewer page in a real browser: Debian's Chromium, driven by Playwright."""

from __future__ import annotations

import io
import re

import chromium
import numpy as np
import pytest


def _pixels(png: bytes) -> np.ndarray:
    from matplotlib.image import imread

    return imread(io.BytesIO(png), format="png")[..., :3]


@pytest.fixture(scope="module")
def viewer(browser, seed_page):
    watched = chromium.open_page(browser, seed_page.as_uri())
    yield watched
    watched.page.close()


def test_loads_offline_without_console_errors_or_network(viewer, seed_page):
    viewer.page.wait_for_timeout(300)
    assert viewer.console_errors == []
    assert viewer.failed == []
    assert [url for url in viewer.requests if not url.startswith(("data:", "blob:"))] \
        == [seed_page.as_uri()]
    assert viewer.page.evaluate("document.getElementById('mb-error').style.display") != "block"


def test_webgl_canvas_is_not_blank(viewer):
    viewer.page.evaluate("multibodyViewer.setTime(3.0)")
    image = _pixels(viewer.page.locator("#mb-canvas").screenshot())
    background = np.array([0x2b, 0x30, 0x38]) / 255
    differs = np.abs(image - background).max(axis=2) > 0.05
    assert differs.mean() > 0.005, "the canvas shows only its background"
    purple = np.array([0x93, 0x70, 0xdb]) / 255          # mediumpurple plate and bob, lit
    hue = image / np.maximum(image.max(axis=2, keepdims=True), 1e-6)
    assert (np.abs(hue - purple / purple.max()).max(axis=2) < 0.12).sum() > 200


@pytest.fixture(scope="module")
def seed_fine():
    """The seed simulated at 100 outputs per second: the physics between the page's outputs."""
    from multibody.models.multidof_holonomic import derive, multidof_holonomic
    from multibody.viz.seed_scene import scene

    model = derive()
    system = multidof_holonomic(model)
    system.times = np.linspace(0.0, 20.0, 2001)
    return scene(model, system).matrices()


@pytest.mark.parametrize("t", [0.0, 0.5, 1.23, 3.3, 7.77, 12.0, 19.9, 20.0])
def test_poses_between_output_times_are_the_physics(viewer, seed_fine, t):
    """The page interpolates the states (25 outputs per second) and computes the poses from them:
    at t = 3.3 s, between two output times, every object is where the physics puts it."""
    i = round(t * 100)
    for name, expected in seed_fine.items():
        got = viewer.page.evaluate("([t, name]) => { multibodyViewer.setTime(t); "
                                   "return multibodyViewer.matrix(name); }", [t, name])
        got = np.array(got).reshape(4, 4).T
        np.testing.assert_allclose(got[:3, 3], expected[i][:3, 3], atol=1e-4,
                                   err_msg=f"{name} at t = {t}")
        np.testing.assert_allclose(got[:3, :3], expected[i][:3, :3], atol=1e-4)


def test_poses_at_output_times_match_python(viewer, seed):
    times = seed.scene.trajectory()[0]
    matrices = seed.scene.matrices()
    for i in (0, 17, 250, 499):
        for name, expected in matrices.items():
            got = viewer.page.evaluate("([t, name]) => { multibodyViewer.setTime(t); "
                                       "return multibodyViewer.matrix(name); }",
                                       [float(times[i]), name])
            np.testing.assert_allclose(got, expected[i].T.ravel(), atol=1e-9,
                                       err_msg=f"{name} at t = {times[i]}")


def test_the_last_output_time_pose_is_what_the_old_page_showed_and_it_is_wrong(seed, seed_fine):
    """Why the page interpolates: holding the pose of the last output time put the bob up to
    centimetres from where it is (the issue's 3 cm); the spline is 100 times closer."""
    from scipy.interpolate import CubicSpline

    times, _states = seed.scene.trajectory()[:2]
    fine = np.linspace(0.0, 20.0, 2001)
    held = np.searchsorted(times, fine, side="right") - 1
    bob = seed.scene.matrices()["bob"][:, :3, 3]
    hold_error = np.abs(bob[held] - seed_fine["bob"][:, :3, 3]).max()
    spline = CubicSpline(times, bob)(fine)
    assert hold_error > 0.02 and np.abs(spline - seed_fine["bob"][:, :3, 3]).max() < 1e-3


def test_viewer_api(viewer, seed):
    api = viewer.page.evaluate("({duration: multibodyViewer.duration, "
                               "names: multibodyViewer.names, n: multibodyViewer.times.length})")
    assert api == {"duration": 20.0, "names": ["block", "cpendulum", "spendulum", "bob"],
                   "n": 500}
    viewer.page.evaluate("multibodyViewer.setTime(12.5)")
    assert "t = 12.500 s" in viewer.page.inner_text("#mb-time")
    # two trails, drawn up to the current time, where they end; the second is B's mass centre
    trails = viewer.page.evaluate("""multibodyViewer.world.children.filter(c => c.isLine)
        .map(c => { const n = c.geometry.drawRange.count, a = c.geometry.attributes.position.array;
                    return {count: n, first: Array.from(a.slice(0, 3)),
                            last: Array.from(a.slice(3 * n - 3, 3 * n))}; })""")
    i = int(np.searchsorted(seed.scene.trajectory()[0], 12.5, side="right") - 1)
    assert trails[0]["count"] == trails[1]["count"] > i + 1    # finer than the output times
    expected = seed.scene.point_positions(seed.model.Bo)[0]
    np.testing.assert_allclose(trails[1]["first"], expected, atol=1e-6)
    bob = viewer.page.evaluate("multibodyViewer.matrix('bob')")[12:15]
    np.testing.assert_allclose(trails[0]["last"], bob, atol=1e-6)
    with pytest.raises(Exception, match="no object named nope"):
        viewer.page.evaluate("multibodyViewer.matrix('nope')")


def test_controls(viewer):
    page = viewer.page
    api = "multibodyViewer"
    page.evaluate(f"{api}.pause(); {api}.setTime(1.0)")
    page.select_option("#mb-speed", "4")
    page.click("#mb-play")
    page.wait_for_timeout(400)
    assert page.evaluate(f"{api}.playing()")
    page.click("#mb-play")
    played = page.evaluate(f"{api}.time()")
    assert not page.evaluate(f"{api}.playing()") and played > 1.5   # at 4x speed
    assert "Play" in page.inner_text("#mb-play")

    # arrow keys step one output time
    page.evaluate(f"{api}.setTime(2.0)")
    index = page.evaluate(f"{api}.index()")
    page.focus("#mb-canvas")
    page.keyboard.press("ArrowRight")
    page.keyboard.press("ArrowRight")
    page.keyboard.press("ArrowLeft")
    assert page.evaluate(f"{api}.index()") == index + 1

    # the slider seeks
    page.eval_on_selector("#mb-slider",
                          "s => { s.value = 8; s.dispatchEvent(new Event('input')); }")
    assert page.evaluate(f"{api}.time()") == 8.0

    # the plot seeks too: click at its middle
    box = page.locator("#mb-plot").bounding_box()
    page.mouse.click(box["x"] + 46 + (box["width"] - 56) / 2, box["y"] + box["height"] / 2)
    assert abs(page.evaluate(f"{api}.time()") - 10.0) < 0.2

    # loop: playing past the end wraps around; without loop it stops at the end
    page.evaluate(f"{api}.setTime(19.9)")
    page.click("#mb-play")
    page.wait_for_timeout(300)
    assert page.evaluate(f"{api}.playing()") and page.evaluate(f"{api}.time()") < 5
    page.click("#mb-play")
    page.uncheck("#mb-loop")
    page.evaluate(f"{api}.setTime(19.9)")
    page.click("#mb-play")
    page.wait_for_timeout(300)
    assert not page.evaluate(f"{api}.playing()") and page.evaluate(f"{api}.time()") == 20.0
    page.check("#mb-loop")
    page.select_option("#mb-speed", "1")

    # orbit (drag), zoom (wheel) and reset view
    camera = f"{api}.camera.position.toArray()"
    start = page.evaluate(camera)
    canvas = page.locator("#mb-canvas").bounding_box()
    cx, cy = canvas["x"] + canvas["width"] / 2, canvas["y"] + canvas["height"] / 2
    page.mouse.move(cx, cy)
    page.mouse.down()
    page.mouse.move(cx + 150, cy + 40, steps=8)
    page.mouse.up()
    page.wait_for_timeout(200)
    orbited = page.evaluate(camera)
    assert np.linalg.norm(np.subtract(orbited, start)) > 0.5
    target = np.array(page.evaluate(f"{api}.controls.target.toArray()"))
    before = np.linalg.norm(np.subtract(page.evaluate(camera), target))
    page.mouse.wheel(0, -400)
    page.wait_for_timeout(300)
    after = np.linalg.norm(np.subtract(page.evaluate(camera), target))
    assert after < before
    page.click("#mb-home")
    np.testing.assert_allclose(page.evaluate(camera), start, atol=1e-6)
    assert viewer.console_errors == []


def test_works_inside_an_iframe_srcdoc(browser, seed, tmp_path):
    """As in a notebook, under a host policy (srcdoc inherits it) allowing inline scripts only."""
    path = tmp_path / "notebook-like.html"
    policy = "default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'"
    path.write_text("<!DOCTYPE html><html><head><meta charset='utf-8'>"
                    f'<meta http-equiv="Content-Security-Policy" content="{policy}"></head><body>'
                    "<h1>cell output</h1>" + seed.scene.to_iframe(axes_arrow_length=1.0)
                    + "</body></html>")
    watched = chromium.open_page(browser, path.as_uri(), in_iframe=True)
    try:
        frame = watched.frame
        frame.evaluate("multibodyViewer.pause(); multibodyViewer.setTime(5.0)")
        i = int(np.searchsorted(seed.scene.trajectory()[0], 5.0, side="right") - 1)
        t = float(seed.scene.trajectory()[0][i])
        got = frame.evaluate(f"multibodyViewer.setTime({t}), multibodyViewer.matrix('bob')")
        np.testing.assert_allclose(got, seed.scene.matrices()["bob"][i].T.ravel(), atol=1e-9)
        image = _pixels(watched.page.locator("iframe").screenshot())
        assert image.std() > 0.02
        assert watched.console_errors == []
        assert [u for u in watched.requests if not u.startswith(("data:", "blob:"))] \
            == [path.as_uri()]
    finally:
        watched.page.close()


@pytest.mark.parametrize("width, height", [(1000, 700), (420, 800), (1400, 420)])
def test_initial_view_shows_the_whole_motion(browser, seed_page, width, height):
    """Every object's centre, at every output time, is inside the view, whatever the shape."""
    watched = chromium.open_page(browser, seed_page.as_uri(), width=width, height=height)
    try:
        ndc = watched.page.evaluate("""() => {
            const v = multibodyViewer, out = [];
            for (const t of v.times.filter((_, i) => i % 5 === 0)) {
                v.setTime(t);
                for (const name of v.names) {
                    const m = v.matrix(name);
                    const p = new v.THREE.Vector3(m[12], m[13], m[14]).project(v.camera);
                    out.push([p.x, p.y]);
                }
            }
            return out; }""")
        ndc = np.abs(np.array(ndc))
        assert ndc.max() < 1.0, "an object leaves the initial view"
        assert ndc.max() > 0.45, "the initial view is too far away"
    finally:
        watched.page.close()


def test_every_shape_is_drawn(browser, tmp_path):
    """A gallery of all fourteen shapes: each becomes a mesh with triangles, colour and opacity."""
    import sympy.physics.mechanics as me

    from multibody.viz import Scene
    from multibody.viz import shapes as s
    from multibody.viz.visualization_frame import VisualizationFrame

    obj = tmp_path / "tetra.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
    gallery = [s.Box(0.5, 0.3, 0.2), s.Cube(0.4), s.Cylinder(0.6, 0.1), s.Cone(0.6, 0.2),
               s.Sphere(0.25), s.Circle(0.25), s.Plane(0.6, 0.3), s.Tetrahedron(0.3),
               s.Octahedron(0.3), s.Icosahedron(0.3), s.Torus(0.25, 0.06),
               s.TorusKnot(0.2, 0.05), s.Tube(0.04, [(0, 0, 0), (0.2, 0.3, 0), (0.4, 0, 0.1)]),
               s.Mesh(obj, scale=0.4)]
    q = me.dynamicsymbols("q")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (q, N.y))
    O = me.Point("O")
    frames = []
    for i, shape in enumerate(gallery):
        shape.color = ["tomato", "#4e9af1", "gold", "mediumseagreen"][i % 4]
        shape.opacity = 0.6 if i % 3 == 0 else 1.0
        frames.append(VisualizationFrame(type(shape).__name__, A,
                                         O.locatenew(f"P{i}", (i % 5) * N.x + (i // 5) * N.y),
                                         shape))
    times = np.linspace(0, 2, 21)
    scene = Scene(N, O, *frames, times=times, states_symbols=[q],
                  states_trajectories=times[:, None])
    path = scene.save_html(tmp_path / "gallery.html", autoplay=False)
    watched = chromium.open_page(browser, path.as_uri())
    try:
        meshes = watched.page.evaluate("""multibodyViewer.world.children.filter(c => c.isMesh)
            .map(m => ({name: m.name, vertices: m.geometry.attributes.position.count,
                        color: '#' + m.material.color.getHexString(THREE.SRGBColorSpace),
                        opacity: m.material.opacity}))""".replace(
            "THREE.", "multibodyViewer.THREE."))
        assert [m["name"] for m in meshes] == [type(g).__name__ for g in gallery]
        for mesh, shape in zip(meshes, gallery):
            assert mesh["vertices"] >= 3 * (4 if isinstance(shape, s.Mesh) else 1), mesh
            assert mesh["color"] == s.css_color(shape.color) and mesh["opacity"] == shape.opacity
        watched.page.evaluate("multibodyViewer.setTime(1.0)")
        assert _pixels(watched.page.locator("#mb-canvas").screenshot()).std() > 0.05
        assert watched.console_errors == []
    finally:
        watched.page.close()


def test_names_with_html_in_them_do_not_break_the_page(browser, tmp_path):
    """'<!--<script' in a string would put the HTML parser where </script> ends nothing."""
    import sympy.physics.mechanics as me

    from multibody.viz import Scene
    from multibody.viz.shapes import Sphere
    from multibody.viz.visualization_frame import VisualizationFrame

    q = me.dynamicsymbols("q")
    N, O = me.ReferenceFrame("N"), me.Point("O")
    names = ["<!--<script>", "</script><b>&amp;"]
    frames = [VisualizationFrame(name, N.orientnew(f"A{i}", "Axis", (q, N.z)),
                                 O.locatenew(f"P{i}", i * N.x), Sphere(0.2))
              for i, name in enumerate(names)]
    times = np.linspace(0, 1, 5)
    scene = Scene(N, O, *frames, times=times, states_symbols=[q],
                  states_trajectories=times[:, None], name="<!--<script> title")
    path = scene.save_html(tmp_path / "names.html", autoplay=False)
    watched = chromium.open_page(browser, path.as_uri())
    try:
        assert watched.page.evaluate("multibodyViewer.names") == names
        assert watched.page.inner_text("#mb-title") == "<!--<script> title"
        assert watched.page.title() == "<!--<script> title"
        assert watched.console_errors == []
    finally:
        watched.page.close()


def test_renders_on_demand_only(browser, seed_page):
    """Nothing is drawn while the page is idle; playing, a drag and its damping draw."""
    watched = chromium.open_page(browser, seed_page.as_uri())     # paused: autoplay=False
    page = watched.page
    frames = "multibodyViewer.renderer.info.render.frame"

    def settled(timeout: float = 8000) -> int:
        last, waited = page.evaluate(frames), 0
        while waited < timeout:
            page.wait_for_timeout(400)
            waited += 400
            now = page.evaluate(frames)
            if now == last:
                return now
            last = now
        raise AssertionError("the page never stops rendering")

    try:
        idle = settled()
        page.wait_for_timeout(600)
        assert page.evaluate(frames) == idle, "an idle page renders"
        page.evaluate("multibodyViewer.play()")
        page.wait_for_timeout(600)
        assert page.evaluate(frames) > idle + 5, "playing does not render"
        page.evaluate("multibodyViewer.pause()")
        paused = settled()
        box = page.locator("#mb-canvas").bounding_box()
        cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
        page.mouse.move(cx, cy)
        page.mouse.down()
        page.mouse.move(cx + 120, cy + 30, steps=6)
        page.mouse.up()
        assert settled() > paused + 3, "a drag (and its damping) does not render"
        # a render the caller asks for is on the canvas at once
        page.evaluate("multibodyViewer.setTime(3.0)")
        assert _pixels(page.locator("#mb-canvas").screenshot()).std() > 0.02
        assert watched.console_errors == []
    finally:
        page.close()


@pytest.mark.parametrize("bad", ["NaN", "'3'", "undefined", "null"])
def test_set_time_needs_a_number(viewer, bad):
    viewer.page.evaluate("multibodyViewer.setTime(2.0)")
    with pytest.raises(Exception, match="setTime needs a time in seconds"):
        viewer.page.evaluate(f"multibodyViewer.setTime({bad})")
    assert viewer.page.evaluate("multibodyViewer.time()") == 2.0


def test_page_defines_what_the_viewer_uses(viewer):
    """The vendored bundle exports only some of three.js: every class viewer.js uses is there."""
    from importlib import resources

    from multibody.viz import shapes

    code = resources.files("multibody.viz").joinpath("static", "viewer.js").read_text("utf-8")
    used = set(re.findall(r"\bTHREE\.([A-Za-z0-9_]+)", code))
    used |= {cls.geometry for cls in vars(shapes).values()
             if isinstance(cls, type) and issubclass(cls, shapes.Shape) and cls.geometry}
    used |= {"OrbitControls", "SRGBColorSpace", "Vector3"}        # what the tests read
    assert viewer.page.evaluate("names => names.filter(n => !(n in multibodyViewer.THREE))",
                                sorted(used)) == []


def test_pydys_materials_are_drawn(browser, tmp_path):
    """Each of PyDy's materials is its own MeshStandardMaterial, and the patterned ones show:
    seen through a camera of its own, each sphere's surface (its smooth shading taken away)
    varies more than the plain one's; water lets the background through."""
    import sympy.physics.mechanics as me
    from scipy import ndimage

    from multibody.viz import PerspectiveCamera, Scene
    from multibody.viz.shapes import MATERIALS, Sphere
    from multibody.viz.visualization_frame import VisualizationFrame

    q = me.dynamicsymbols("q")
    N, O = me.ReferenceFrame("N"), me.Point("O")
    A = N.orientnew("A", "Axis", (q, N.y))
    frames, cameras = [], []
    for i, material in enumerate(MATERIALS):
        at = O.locatenew(f"P{i}", 10 * i * N.x)
        frames.append(VisualizationFrame(material, A, at, Sphere(1.0, color="tomato",
                                                                  material=material.upper())))
        cameras.append(PerspectiveCamera(f"see {material}", N, at.locatenew(f"C{i}", 3.2 * N.z),
                                         fov=45, near=0.1))
    times = np.linspace(0, 1, 3)
    scene = Scene(N, O, *frames, times=times, states_symbols=[q],
                  states_trajectories=0.3 + 0 * times[:, None], cameras=cameras)
    path = scene.save_html(tmp_path / "materials.html", autoplay=False, plot=[])
    watched = chromium.open_page(browser, path.as_uri(), width=500, height=500)
    try:
        page = watched.page
        looks = page.evaluate("""multibodyViewer.world.children.filter(c => c.isMesh)
            .map(m => [m.name, m.material.userData.material, m.material.metalness,
                       m.material.roughness, m.material.transparent])""")
        assert [row[:2] for row in looks] == [[m, m] for m in MATERIALS]
        looks = {row[0]: row[2:] for row in looks}
        assert looks["metal"][0] > 0.5 and looks["foil"][0] > 0.5
        assert looks["water"][1] < 0.1 and looks["water"][2] and not looks["default"][2]
        assert looks["dirt"][1] == 1.0 and looks["grass"][1] > 0.8
        background = np.array([0x2b, 0x30, 0x38]) / 255
        roughness, see_through = {}, {}
        for material in MATERIALS:
            page.evaluate(f"multibodyViewer.setView('see {material}')")
            page.evaluate("multibodyViewer.renderAt(0.5)")
            image = _pixels(page.locator("#mb-canvas").screenshot())
            inside = ndimage.binary_erosion(np.abs(image - background).max(axis=2) > 0.04,
                                            iterations=6)
            gray = image.mean(axis=2)
            detail = np.abs(gray - ndimage.uniform_filter(gray, 15))
            roughness[material] = detail[inside].mean()
            red = image[..., 0][inside]
            see_through[material] = float(np.median(red))
            assert inside.mean() > 0.2, material          # the sphere fills the view
        assert watched.console_errors == []               # every shader compiled
        for material in ("checkerboard", "metal", "dirt", "foil", "grass"):
            assert roughness[material] > 2 * roughness["default"], (material, roughness)
        assert see_through["water"] < 0.8 * see_through["default"]
    finally:
        watched.page.close()


def test_a_plane_given_normal_y_is_a_floor(browser, tmp_path):
    """PyDy's Plane lies in its frame's xy plane (a wall in a y-up page); normal='y' lays it
    flat."""
    import sympy.physics.mechanics as me

    from multibody.viz import Scene
    from multibody.viz.shapes import Plane
    from multibody.viz.visualization_frame import VisualizationFrame

    q = me.dynamicsymbols("q")
    N, O = me.ReferenceFrame("N"), me.Point("O")
    floor = Plane(2.0, 1.0, normal="y")
    frames = [VisualizationFrame("wall", N, O, Plane(2.0, 1.0)),
              VisualizationFrame("floor", N, O.locatenew("P", q * N.x), floor)]
    times = np.linspace(0, 1, 5)
    scene = Scene(N, O, *frames, times=times, states_symbols=[q],
                  states_trajectories=times[:, None])
    watched = chromium.open_page(browser, scene.save_html(tmp_path / "floor.html",
                                                          autoplay=False).as_uri())
    try:
        watched.page.evaluate("multibodyViewer.setTime(1.0)")
        spans = watched.page.evaluate("""names => names.map(name => {
            const mesh = multibodyViewer.world.children.find(c => c.name === name);
            mesh.updateWorldMatrix(true, false);
            const at = mesh.geometry.attributes.position, v = new multibodyViewer.THREE.Vector3();
            const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
            for (let i = 0; i < at.count; i++) {
              v.fromBufferAttribute(at, i).applyMatrix4(mesh.matrixWorld);
              v.toArray().forEach((c, a) => {
                lo[a] = Math.min(lo[a], c); hi[a] = Math.max(hi[a], c); });
            }
            return [lo, hi]; })""", ["wall", "floor"])
        (wall_lo, wall_hi), (floor_lo, floor_hi) = np.array(spans)
        np.testing.assert_allclose(wall_hi - wall_lo, [1.0, 2.0, 0.0], atol=1e-6)   # upright
        np.testing.assert_allclose(floor_hi - floor_lo, [1.0, 0.0, 2.0], atol=1e-6)  # flat
        np.testing.assert_allclose((floor_hi + floor_lo) / 2, [1.0, 0.0, 0.0], atol=1e-6)
        assert watched.console_errors == []
    finally:
        watched.page.close()


def test_trails_follow_the_interpolated_motion_not_the_output_times(browser, tmp_path):
    """A point three times round a circle in 2 s, 25 output times (54 degrees apart): its
    trail was their polygon; it is the circle, to the pixel, ending where the point is."""
    import sympy as sm
    import sympy.physics.mechanics as me

    from multibody.viz import Scene
    from multibody.viz.shapes import Sphere
    from multibody.viz.visualization_frame import VisualizationFrame

    q = me.dynamicsymbols("q")
    N, O = me.ReferenceFrame("N"), me.Point("O")
    P = O.locatenew("P", sm.cos(q) * N.x + sm.sin(q) * N.y)
    times = np.linspace(0.0, 2.0, 21)
    omega = 3 * 2 * np.pi / 2.0
    scene = Scene(N, O, VisualizationFrame("dot", N, P, Sphere(0.05)), times=times,
                  states_symbols=[q], states_trajectories=(omega * times)[:, None])
    path = scene.save_html(tmp_path / "circle.html", trails=["dot"], autoplay=False,
                           plot=[])
    watched = chromium.open_page(browser, path.as_uri())
    try:
        for t in (0.0, 0.37, 1.9):
            watched.page.evaluate(f"multibodyViewer.setTime({t})")
            drawn = np.array(watched.page.evaluate("""() => {
                const g = multibodyViewer.world.children.find(c => c.isLine).geometry;
                return Array.from(g.attributes.position.array.slice(0, 3 * g.drawRange.count));
            }""")).reshape(-1, 3)
            np.testing.assert_allclose(drawn[-1], [np.cos(omega * t), np.sin(omega * t), 0],
                                       atol=1e-6)                        # where the dot is
            if t == 0.0:                       # the start, and the dot there
                np.testing.assert_allclose(drawn, [[1, 0, 0]] * len(drawn), atol=1e-6)
                continue
            np.testing.assert_allclose(np.hypot(drawn[:, 0], drawn[:, 1]), 1.0, atol=1e-6)
            heading = np.unwrap(np.arctan2(*np.diff(drawn[:, 1::-1], axis=0).T[::-1]))
            turns = np.degrees(np.abs(np.diff(heading)))
            assert turns.max() < 6.0, turns.max()                 # was 54 degrees a corner
            swept = np.unwrap(np.arctan2(drawn[:, 1], drawn[:, 0]))
            assert swept[-1] == pytest.approx(omega * t, abs=1e-5) and np.all(np.diff(swept) >= 0)
        assert watched.console_errors == []
    finally:
        watched.page.close()


def test_the_plot_draws_one_unit_per_axis(viewer, seed):
    """The seed's plot: q1 on a metre axis, q2 and q3 on a degree axis (the angle boxes'
    unit), each spanning its own values; it was one axis of metres and radians."""
    _times, states, _, _ = seed.scene.trajectory()
    axes = viewer.page.evaluate("multibodyViewer.plotAxes()")
    assert [(a["unit"], a["names"]) for a in axes] == [("m", ["q1"]), ("deg", ["q2", "q3"])]
    q1, angles = states[:, 0], 180 / np.pi * states[:, 1:3]
    np.testing.assert_allclose([axes[0]["low"], axes[0]["high"]], [q1.min(), q1.max()],
                               rtol=1e-12)
    np.testing.assert_allclose([axes[1]["low"], axes[1]["high"]], [angles.min(), angles.max()],
                               rtol=1e-12)
    legend = _pixels(viewer.page.locator("#mb-plot").screenshot())
    assert legend.std() > 0.02
