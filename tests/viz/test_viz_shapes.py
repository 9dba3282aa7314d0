"""Shapes: dimensions, colours, opacity, meshes, and the errors for bad input."""

import struct

import numpy as np
import pytest
import sympy as sm

from multibody.viz import shapes
from multibody.viz.shapes import (
    Box,
    Circle,
    Cone,
    Cube,
    Cylinder,
    Icosahedron,
    Mesh,
    Octahedron,
    Plane,
    ShapeError,
    Sphere,
    Tetrahedron,
    Torus,
    TorusKnot,
    Tube,
)

ALL = [Box(1, 2, 3), Cube(1), Cylinder(2, 0.5), Cone(2, 0.5), Sphere(1), Circle(1),
       Plane(2, 1), Tetrahedron(1), Octahedron(1), Icosahedron(1), Torus(1, 0.2),
       TorusKnot(1, 0.2), Tube(0.1, [(0, 0, 0), (1, 1, 0), (2, 0, 0)])]


def test_all_fourteen_shapes_are_exported():
    for name in ["Box", "Cube", "Cylinder", "Cone", "Sphere", "Circle", "Plane", "Tetrahedron",
                 "Octahedron", "Icosahedron", "Torus", "TorusKnot", "Tube", "Mesh"]:
        assert name in shapes.__all__ and isinstance(getattr(shapes, name), type)


@pytest.mark.parametrize("shape", ALL, ids=lambda s: type(s).__name__)
def test_spec_names_a_three_geometry_with_positive_arguments(shape):
    spec = shape.spec()
    assert spec["geometry"].endswith("Geometry")
    assert all(a > 0 for a in spec["args"])
    assert spec["color"] == "#808080" and spec["opacity"] == 1.0
    assert shape.bounding_radius() > 0


def test_pydy_conventions_for_the_seed_shapes():
    # three.js PlaneGeometry(width, height): a Plane's length runs along local y
    assert Plane(2.0, 0.5).spec()["args"] == [0.5, 2.0]
    # CylinderGeometry(radiusTop, radiusBottom, height): along local y
    assert Cylinder(2.0, 0.02).spec()["args"][:3] == [0.02, 0.02, 2.0]
    assert Cube(0.25).spec()["args"] == [0.25, 0.25, 0.25]
    assert Sphere(0.2).spec()["args"][0] == 0.2
    assert Plane(1, 1).spec()["doubleSided"]


def test_dimensions_may_be_expressions_of_constants():
    l = sm.Symbol("l")
    plate = Plane(l, l / 4, color="mediumpurple", name="cpendulum")
    assert plate.free_symbols == {l}
    assert plate.evaluated({l: 2.0}) == {"length": 2.0, "width": 0.5}
    with pytest.raises(ShapeError, match="depends on l"):
        plate.evaluated({})
    with pytest.raises(ShapeError, match=r"must be positive.*-2"):
        plate.evaluated({l: -2.0})


@pytest.mark.parametrize("bad", [0, -1.0, float("nan"), float("inf"), "wide", None])
def test_non_positive_or_non_numeric_size_is_an_error(bad):
    with pytest.raises(ShapeError, match="Cube length"):
        Cube(bad)


def test_colors_names_and_hex():
    # the colour as given (PyDy's); the page gets its hex
    assert Sphere(1, color="azure").color == "azure"
    assert Sphere(1, color="azure").spec()["color"] == "#f0ffff"
    assert Sphere(1, color="MediumPurple").spec()["color"] == "#9370db"
    assert Sphere(1, color="#ABC").spec()["color"] == "#aabbcc"
    assert Sphere(1, color="#12aB34").spec()["color"] == "#12ab34"
    with pytest.raises(ShapeError, match="unknown color 'bluish'"):
        Sphere(1, color="bluish")
    with pytest.raises(ShapeError, match="unknown color '#12345'"):
        Sphere(1, color="#12345")
    with pytest.raises(ShapeError):
        Sphere(1, color=0xff0000)
    shape = Sphere(1, color="red")
    with pytest.raises(ValueError):
        shape.color = "puke"
    assert shape.color == "red"


def test_materials_are_pydys_names_in_any_case():
    assert shapes.MATERIALS == ("default", "checkerboard", "metal", "dirt", "foil", "water",
                                "grass")
    for name in shapes.MATERIALS:
        for given in (name, name.upper(), name.title()):
            shape = Cube(1, material=given)
            assert shape.material == given and shape.spec()["material"] == name
    assert Cube(1).material == "default" and Cube(1).spec()["material"] == "default"
    with pytest.raises(ShapeError, match="unknown material 'fluffy cloth': use one of default, "
                                         "checkerboard, metal"):
        Cube(1, material="fluffy cloth")
    with pytest.raises(TypeError, match="material must be a str"):
        Cube(1, material=3)


def test_a_name_that_is_not_a_string_is_a_type_error():
    shape = Sphere(1)
    with pytest.raises(TypeError, match="name must be a str, not 1"):
        shape.name = 1
    with pytest.raises(TypeError):
        Sphere(1, name=None)
    assert shape.name == "unnamed"


def _both(cls_name, *args, **kwargs):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import pydy.viz.shapes as theirs
    return getattr(shapes, cls_name)(*args, **kwargs), getattr(theirs, cls_name)(*args, **kwargs)


V, W = sm.symbols("V W")
PYDY_SHAPES = [("Shape", (), {}), ("Shape", (), {"name": "s", "color": "blue", "material": "DIRT"}),
               ("Box", (1.0, 2.0, 3.0), {"material": "water"}), ("Cube", (2,), {}),
               ("Cube", (V ** (1 / 3),), {"color": "red", "material": "Metal"}),
               ("Cylinder", (1.5, 0.5), {"name": "c", "material": "FOIL"}),
               ("Cone", (V, 0.5), {}), ("Sphere", (), {}), ("Sphere", (V / 10,), {}),
               ("Circle", (0.3,), {"color": "gold"}), ("Plane", (), {}),
               ("Plane", (V, W), {"color": "lavender"}), ("Tetrahedron", (1.0,), {}),
               ("Octahedron", (2.0,), {}), ("Icosahedron", (W,), {}),
               ("Torus", (1.0, 0.25), {}), ("TorusKnot", (1.0, W), {"material": "grass"}),
               ("Tube", (0.1, [[2, 4, 5], [2., 6., 4.], [1., 5., 8.]]), {"name": "t"})]


@pytest.mark.parametrize("cls_name, args, kwargs", PYDY_SHAPES,
                         ids=lambda x: x if isinstance(x, str) else "")
def test_str_repr_attributes_and_generate_dict_are_pydys(cls_name, args, kwargs):
    """PyDy (the test oracle) and multibody describe the same shape the same way."""
    ours, theirs = _both(cls_name, *args, **kwargs)
    assert str(ours) == str(theirs)
    assert repr(ours) == repr(theirs)
    assert ours.geometry_attrs == theirs.geometry_attrs
    for attribute in ["name", "color", "material", *theirs.geometry_attrs]:
        assert getattr(ours, attribute) == getattr(theirs, attribute), attribute
    constants = {V: 27.0, W: 0.5}
    mine, pydys = ours.generate_dict(constant_map=constants), \
        theirs.generate_dict(constant_map=constants)
    assert mine.keys() == pydys.keys()
    for key, value in pydys.items():
        if key == "points":
            np.testing.assert_array_equal(mine[key], value)
        else:
            assert mine[key] == value and type(mine[key]) is type(value), key


def test_generate_dict_carries_added_geometry_attributes_and_says_what_is_missing():
    shape = shapes.Shape()
    shape.length = sm.Symbol("l1") + sm.Symbol("l2") ** 2
    shape.geometry_attrs.append("length")
    assert shape.generate_dict(constant_map={sm.Symbol("l1"): 4.0, sm.Symbol("l2"): 4.0}) == {
        "color": "grey", "type": "Shape", "name": "unnamed", "length": 20.0,
        "material": "default"}
    assert str(shape) == "Shape unnamed color:grey material:default length:l1 + l2**2"
    with pytest.raises(ShapeError, match="depends on l2, which has no numerical value"):
        shape.generate_dict(constant_map={sm.Symbol("l1"): 4.0})


def test_opacity_and_name():
    assert Sphere(1, opacity=0.5).spec()["opacity"] == 0.5
    with pytest.raises(ShapeError, match=r"opacity must be from 0 to 1, not 1.5"):
        Sphere(1, opacity=1.5)
    with pytest.raises(ShapeError, match="name must not be empty"):
        Sphere(1, name="")
    s = Sphere(1, name="bob")
    with pytest.raises(ShapeError):
        s.radius = -3


def test_tube_points():
    tube = Tube(0.1, [(0, 0, 0), (sm.Symbol("a"), 0, 0)])
    assert tube.spec({sm.Symbol("a"): 2.0})["points"][1] == [2.0, 0.0, 0.0]
    with pytest.raises(ShapeError, match="at least two"):
        Tube(0.1, [(0, 0, 0)])


def test_mesh_from_obj_and_binary_and_ascii_stl(tmp_path):
    obj = tmp_path / "quad.obj"
    obj.write_text("# a square\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")
    quad = Mesh(obj, scale=2.0, color="tan")
    assert quad.triangles.shape == (2, 3, 3)
    positions = np.frombuffer(__import__("base64").b64decode(quad.spec()["positions"]), "<f4")
    assert positions.reshape(-1, 3).max() == 2.0

    ascii_stl = tmp_path / "tri.stl"
    ascii_stl.write_text("solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                         "vertex 0 1 0\nendloop\nendfacet\nendsolid t\n")
    assert Mesh(ascii_stl).triangles.tolist() == [[[0, 0, 0], [1, 0, 0], [0, 1, 0]]]

    binary = tmp_path / "bin.stl"
    binary.write_bytes(b"\0" * 80 + struct.pack("<I", 1)
                       + struct.pack("<12fH", 0, 0, 1, 0, 0, 0, 3, 0, 0, 0, 3, 0, 0))
    assert Mesh(binary).triangles[0, 1].tolist() == [3, 0, 0]

    with pytest.raises(ShapeError, match="does not exist"):
        Mesh(tmp_path / "missing.stl")
    (tmp_path / "x.ply").write_text("ply")
    with pytest.raises(ShapeError, match=r"neither .stl nor .obj"):
        Mesh(tmp_path / "x.ply")
    (tmp_path / "bad.obj").write_text("v 0 0 0\nf 1 2 3\n")
    with pytest.raises(ShapeError, match="out of range"):
        Mesh(tmp_path / "bad.obj")


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), "1", True])
def test_tube_points_must_be_finite_numbers(bad):
    with pytest.raises(ShapeError, match="Tube point"):
        Tube(0.1, [(0, 0, 0), (bad, 0, 0)])


def test_tube_point_expressions_must_evaluate_to_finite_numbers():
    a = sm.Symbol("a")
    tube = Tube(0.1, [(0, 0, 0), (a, 0, 0)])
    with pytest.raises(ShapeError, match=r"point \(a, 0, 0\) coordinate must be finite.*inf"):
        tube.spec({a: float("inf")})
    with pytest.raises(ShapeError, match="depends on a"):
        tube.spec({})


@pytest.mark.parametrize("bad", [True, False, "0.5"])
def test_opacity_must_be_a_number_not_a_bool_or_string(bad):
    with pytest.raises(ShapeError, match="opacity must be a number from 0 to 1"):
        Sphere(1, opacity=bad)


def test_obj_vertex_with_two_coordinates_is_a_shape_error(tmp_path):
    path = tmp_path / "flat.obj"
    path.write_text("v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(ShapeError, match=r"line 2 is not valid OBJ: 'v 1 0'"):
        Mesh(path)


def test_binary_stl_whose_header_says_solid_and_with_trailing_bytes(tmp_path):
    facet = struct.pack("<12fH", 0, 0, 1, 0, 0, 0, 3, 0, 0, 0, 3, 0, 0)
    header = b"solid exported by some CAD tool".ljust(80, b" ")
    path = tmp_path / "cad.stl"
    path.write_bytes(header + struct.pack("<I", 2) + facet + facet + b"\0\0\0\0")
    triangles = Mesh(path).triangles
    assert triangles.shape == (2, 3, 3) and triangles[1, 2].tolist() == [0, 3, 0]
    (tmp_path / "short.stl").write_bytes(header + struct.pack("<I", 3) + facet)
    with pytest.raises(ShapeError, match="not a valid STL"):
        Mesh(tmp_path / "short.stl")


def test_css_colour_table_is_built_once():
    assert shapes._css_colors() is shapes._css_colors()


def test_plane_normal_is_pydys_z_by_default_and_may_be_given():
    assert Plane(2.0, 1.0).normal == (0.0, 0.0, 1.0)
    assert "geometryMatrix" not in Plane(2.0, 1.0).spec()        # PyDy's page, unchanged
    for normal, expected in (("y", (0, 1, 0)), ("-x", (-1, 0, 0)), ((0, 3, 4), (0, 0.6, 0.8)),
                             ("-z", (0, 0, -1))):
        plane = Plane(2.0, 1.0, normal=normal)
        np.testing.assert_allclose(plane.normal, expected)
        turn = np.array(plane.spec()["geometryMatrix"]).reshape(4, 4).T   # column-major
        np.testing.assert_allclose(turn[:3, :3] @ [0, 0, 1], expected, atol=1e-15)
        np.testing.assert_allclose(turn[:3, :3].T @ turn[:3, :3], np.eye(3), atol=1e-15)
        assert np.linalg.det(turn[:3, :3]) == pytest.approx(1.0)
    for bad in ("w", (0, 0, 0), (1, 2), (1, np.nan, 0), None):
        with pytest.raises(ShapeError, match="Plane normal must be"):
            Plane(1.0, 1.0, normal=bad)
