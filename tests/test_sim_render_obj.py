from pathlib import Path

import numpy as np
import pytest

from fxshade.sim.render.gbuffer import obj_gbuffer
from fxshade.sim.render.obj import load_obj, parse_obj

DATA = Path(__file__).parent / "data"


def test_obj_with_normals():
    mesh = load_obj(DATA / "render_octahedron.obj")
    assert mesh.triangles.shape == (8, 3) and len(mesh.positions) == 6
    assert np.allclose(mesh.normals, mesh.positions)
    gbuffer = obj_gbuffer(DATA / "render_octahedron.obj", 32)
    assert gbuffer.mask.any() and gbuffer.lengths[gbuffer.mask].max() <= 1


def test_obj_without_normals_gets_area_weighted_normals():
    mesh = load_obj(DATA / "render_pyramid.obj")
    # The quad base is split into two triangles: 2 + 4 triangles.
    assert mesh.triangles.shape == (6, 3)
    # Apex: four side faces, symmetric: straight up. Corner (-1, -1, 0): the base triangle
    # (0, 0, -4) and the side faces (0, -2, 2) and (-2, 0, 2) sum to (-2, -2, 0).
    assert np.allclose(mesh.normals[4], [0, 0, 1])
    assert np.allclose(mesh.normals[0], np.array([-1, -1, 0]) / np.sqrt(2))


def test_obj_negative_indices_and_polygons():
    mesh = parse_obj("v 0 0 0\nv 1 0 0\nv 1.5 0.8 0\nv 0.5 1.5 0\nv -0.5 0.8 0\n"
                     "f -5 -4 -3 -2 -1\n")
    assert mesh.triangles.tolist() == [[0, 1, 2], [0, 2, 3], [0, 3, 4]]
    assert np.allclose(mesh.normals, [0, 0, 1])


@pytest.mark.parametrize("text, message", [
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", r"m.obj line 4: the vertex index 4 is out of range"),
    ("v 0 0 0\nv 1 0\n", r"m.obj line 2: 'v' needs 3 numbers, got 2"),
    ("v 0 0 0\nv 1 x 0\n", r"m.obj line 2: 'v' has a non-numeric value"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", r"m.obj line 4: 'f' needs at least 3 vertices"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3//9\n", r"m.obj line 4: the normal index 9 is out"),
    ("v 0 0 0\nbogus 1\n", r"m.obj line 2: unknown record 'bogus'"),
    ("v 0 0 0\n", r"m.obj: the file has no faces"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 0\nf 1//1 2//1 3//1\n",
     r"m.obj line 4: the normal 'vn' is the zero vector"),
])
def test_malformed_obj_names_the_line(text, message):
    with pytest.raises(ValueError, match=message):
        parse_obj(text, "m.obj")
