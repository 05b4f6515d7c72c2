import numpy as np
import pytest

from fxshade.model.lighting import CHANNELS, LightingConfig, lighting_evaluate, \
    lighting_reference
from fxshade.model.reference import lyon
from fxshade.sim.render.comparison import compare_renderings, comparison_files
from fxshade.sim.render.encode import srgb8, srgb_encode
from fxshade.sim.render.gbuffer import scene_gbuffer
from fxshade.sim.render.scene import DEFAULT_SCENE
from fxshade.sim.render.shading import float_lighting, prepare, render_blinn_phong, \
    render_seed, render_unit

CONFIG = LightingConfig(colour_bits=6, cos_frac=12, lobe_internal_frac=14)


@pytest.fixture(scope="module")
def frame():
    return prepare(scene_gbuffer("sphere", 32), DEFAULT_SCENE, CONFIG)


def test_unit_rendering_is_lighting_evaluate_of_the_gbuffer_codes(frame):
    image = render_unit(frame)
    normals = frame.normals
    codes = dict(frame.inputs)
    assert np.array_equal(np.stack([codes[f"n{a}"] for a in "xyz"], 1), normals.codes)
    want = lighting_evaluate(codes, CONFIG)
    flat = image.reshape(-1, 3)
    for k, c in enumerate(CHANNELS):
        assert np.array_equal(flat[normals.pixels, k], want[c])
    outside = np.ones(32 * 32, dtype=bool)
    outside[normals.pixels] = False
    assert not flat[outside].any() and frame.shaded.sum() == len(normals.pixels)


def test_float_renderings_differ_only_in_the_lobe(frame):
    seed = render_seed(frame)
    want = lighting_reference(frame.inputs, CONFIG)
    seed_lobe = float_lighting(frame.inputs, CONFIG, lambda c, n: lyon(c, n, 16))
    for k, c in enumerate(CHANNELS):
        assert np.allclose(seed.reshape(-1, 3)[frame.normals.pixels, k], want[c])
        assert np.allclose(seed_lobe[c], want[c])
    blinn = render_blinn_phong(frame)
    # The same gating, ambient and diffuse: equal wherever the light is behind the surface.
    inputs = frame.inputs
    unlit = sum(inputs[f"n{a}"] * inputs[f"l0{a}"] for a in "xyz") <= 0
    shaded_blinn = blinn.reshape(-1, 3)[frame.normals.pixels]
    shaded_seed = seed.reshape(-1, 3)[frame.normals.pixels]
    assert unlit.any() and np.array_equal(shaded_blinn[unlit], shaded_seed[unlit])
    assert np.abs(shaded_blinn - shaded_seed)[~unlit].max() > 0.1


def test_blinn_phong_is_cos_power_n_with_the_seed_normalization():
    config = LightingConfig()
    frame = prepare(scene_gbuffer("sphere", 16), DEFAULT_SCENE, config)
    got = float_lighting(frame.inputs, config, lambda c, n: np.maximum(c, 0) ** n)
    inputs = frame.inputs
    n = np.float64(DEFAULT_SCENE.material.n)
    normal = np.stack([inputs[f"n{a}"] for a in "xyz"], 1) * 2.0 ** -14
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    light = np.stack([inputs[f"l0{a}"] for a in "xyz"], 1) * 2.0 ** -14
    half = np.stack([inputs[f"h0{a}"] for a in "xyz"], 1) * 2.0 ** -14
    nl, nh = (normal * light).sum(1), (normal * half).sum(1)
    s = (n + 6) / 24.55
    spec = np.where(nl > 0, np.maximum(np.minimum(nh, 1), 0) ** n * s, 0)
    diffuse = np.where(nl > 0, nl, 0)
    for c in CHANNELS:
        kd, ks = inputs[f"kd{c}"] / 255, inputs[f"ks{c}"] / 255
        want = inputs[f"ka{c}"] * inputs[f"la{c}"] / 255 ** 2 + \
            inputs[f"lc0{c}"] / 255 * (kd * diffuse + ks * spec)
        assert np.allclose(got[c], np.clip(want, 0, 1) * 255)


def test_srgb_encoding():
    assert srgb_encode([0.0, 1.0]) == pytest.approx([0.0, 1.0], abs=1e-15)
    assert srgb_encode(0.002) == pytest.approx(0.02584)
    assert srgb_encode(0.5) == pytest.approx(0.735357, abs=1e-6)
    assert srgb8(np.array([0.0, 63.0, 31.5]), 63).tolist() == [0, 255, 188]


def test_renders_are_deterministic_and_complete():
    gbuffer = scene_gbuffer("torus", 24)
    files = [comparison_files(compare_renderings("torus", gbuffer, DEFAULT_SCENE, CONFIG))
             for _ in range(2)]
    assert files[0] == files[1]
    assert sorted(files[0]) == ["blinn_phong.png", "comparison.png", "difference.png",
                                "difference_unit_seed.png", "flip.png", "highlight.png",
                                "metrics.json", "seed.png", "unit.png"]
    assert all(files[0][name].startswith(b"\x89PNG") for name in files[0] if
               name.endswith(".png"))
    assert b"Software" not in files[0]["comparison.png"]
