import json

import numpy as np
import pytest

from fxshade.model.lighting import LightingConfig, check_fragments
from fxshade.sim.render.scene import DEFAULT_SCENE, Light, load_scene, parse_light, \
    scene_fragments, scene_from_dict


def test_scene_file_round_trip(tmp_path):
    path = tmp_path / "s.json"
    data = {"geometry": "mesh.obj", **DEFAULT_SCENE.to_dict()}
    path.write_text(json.dumps(data))
    geometry, scene = load_scene(path)
    assert geometry == str(tmp_path / "mesh.obj")
    assert scene == DEFAULT_SCENE
    _, two = scene_from_dict({"lights": [{"direction": [0, 0, 2]},
                                         {"direction": [1, 0, 1], "colour": [1, 0, 0]}]})
    assert two.lights[0].direction == (0.0, 0.0, 1.0)
    assert two.lights[1].direction == pytest.approx((2 ** -0.5, 0, 2 ** -0.5))


@pytest.mark.parametrize("data, message", [
    ({"lamps": []}, r"s.json: unknown keys lamps"),
    ({"lights": []}, r"s.json: lights must be a list of 1 to 8 lights"),
    ({"lights": [{"direction": [0, 0, 1], "colour": [2, 0, 0]}]},
     r"s.json: lights\[0\]: colour must lie in \[0, 1\]"),
    ({"lights": [{"direction": [0, 0, 0]}]}, r"s.json: lights\[0\]: direction must not be"),
    ({"lights": [{"colour": [1, 1, 1]}]}, r"s.json: lights\[0\] must be an object with"),
    ({"material": {"kd": [0.5, 0.5]}}, r"s.json: material: kd must be a list of 3 numbers"),
    ({"material": {"n": -1}}, r"s.json: material: n must be an integer >= 0"),
    ({"material": {"shine": 3}}, r"s.json: material must be an object with the keys"),
    ({"ambient": "grey"}, r"s.json: ambient must be a list of 3 numbers"),
    ({"geometry": 3}, r"s.json: geometry must be a scene name or an OBJ path"),
])
def test_scene_errors_name_the_key(tmp_path, data, message):
    path = tmp_path / "s.json"
    path.write_text(json.dumps({"geometry": "sphere", **data}))
    with pytest.raises(ValueError, match=message):
        load_scene(path)


def test_scene_file_needs_geometry_and_valid_json(tmp_path):
    path = tmp_path / "s.json"
    path.write_text("{}")
    with pytest.raises(ValueError, match="s.json: geometry is required"):
        load_scene(path)
    path.write_text('{"geometry": "sphere",\n "lights": [}')
    with pytest.raises(ValueError, match="s.json: invalid JSON at line 2"):
        load_scene(path)


def test_parse_light():
    light = parse_light("0,3,4:1,0.5,0")
    assert light.direction == pytest.approx((0, 0.6, 0.8)) and light.colour == (1, 0.5, 0)
    assert parse_light("1,0,0").colour == (1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="--light must be X,Y,Z or X,Y,Z:R,G,B, not 'a,b'"):
        parse_light("a,b")
    with pytest.raises(ValueError, match="--light '0,0,-1': direction must not point away"):
        parse_light("0,0,-1")


def test_scene_fragments_codes_and_spare_lanes():
    config = LightingConfig(lights=2)
    normals = np.array([[0, 0, 1 << 14], [0, 1 << 13, 1 << 13]])
    inputs = check_fragments(scene_fragments(normals, DEFAULT_SCENE, config), config)
    light = np.array(DEFAULT_SCENE.lights[0].direction)
    half = (light + [0, 0, 1]) / np.linalg.norm(light + [0, 0, 1])
    assert inputs["l0x"][0] == round(light[0] * 2 ** 14)
    assert inputs["h0z"][1] == round(half[2] * 2 ** 14)
    assert inputs["kdr"][0] == round(DEFAULT_SCENE.material.kd[0] * 255)
    assert inputs["n"].tolist() == [64, 64]
    assert inputs["lc1r"].tolist() == [0, 0]  # the spare lane is black
    with pytest.raises(ValueError, match="the scene has 2 lights and the configuration 1"):
        scene = scene_from_dict({"lights": [{"direction": [0, 0, 1]}] * 2})[1]
        scene_fragments(normals, scene, LightingConfig())
    with pytest.raises(ValueError, match=r"n \(64\) exceeds the configuration's n_max \(32\)"):
        scene_fragments(normals, DEFAULT_SCENE, LightingConfig(n_max=32))
    assert Light((0, 0, 1)).colour == (1.0, 1.0, 1.0)
