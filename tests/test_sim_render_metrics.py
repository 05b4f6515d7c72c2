import numpy as np
import pytest

from fxshade.model.lighting import LightingConfig
from fxshade.sim.render.comparison import compare_renderings
from fxshade.sim.render.gbuffer import scene_gbuffer
from fxshade.sim.render.metrics import banding, distinct_levels, flip_map, flip_stats, \
    highlight_mask, largest_step, lsb_errors, psnr
from fxshade.sim.render.quality import scene_quality
from fxshade.sim.render.scene import DEFAULT_SCENE
from fxshade.sim.render.shading import prepare, render_seed, render_unit


def test_psnr_and_lsb_errors_of_a_known_difference():
    reference = np.full((4, 4, 3), 100.0)
    test = reference.copy()
    mask = np.zeros((4, 4), dtype=bool)
    mask[:2] = True
    test[0] += 2.0          # 8 pixels in the mask: half off by 2 LSBs
    test[3] += 50.0         # outside the mask: ignored
    # MSE = 2**2 / 2 = 2; PSNR = 10 log10(255**2 / 2).
    assert psnr(reference, test, 255, mask) == pytest.approx(10 * np.log10(255 ** 2 / 2))
    assert lsb_errors(reference, test, mask) == {"max_lsb": 2.0, "mean_lsb": 1.0}
    assert psnr(reference, reference, 255, mask) == float("inf")


def test_banding_on_a_synthetic_profile():
    assert largest_step([3, 3, 5, 6, 6, 2]) == 4.0
    assert largest_step([7]) == 0.0
    assert distinct_levels([1, 1, 2, 5, 5, 5]) == 3


def test_flip_of_identical_images_is_zero_and_of_different_ones_positive():
    rng = np.random.default_rng(0)
    image = rng.uniform(0, 255, size=(32, 32, 3))
    mask = np.ones((32, 32), dtype=bool)
    assert flip_stats(flip_map(image, image, 255), mask) == {
        "flip_mean": 0.0, "flip_p50": 0.0, "flip_p95": 0.0, "flip_p99": 0.0}
    assert flip_stats(flip_map(image, np.clip(image + 40, 0, 255), 255), mask)["flip_mean"] > 0


def test_flip_on_a_crop_equals_flip_on_the_whole_image():
    config = LightingConfig(colour_bits=5)
    frame = prepare(scene_gbuffer("sphere", 96), DEFAULT_SCENE, config)
    unit, seed = render_unit(frame), render_seed(frame)
    small = np.zeros_like(frame.shaded)
    small[40:60, 30:50] = frame.shaded[40:60, 30:50]
    cropped = flip_map(seed, unit, config.colour_max, small)
    whole = flip_map(seed, unit, config.colour_max)
    assert np.array_equal(cropped[small], whole[small]) and whole[small].max() > 0


def test_banding_counts_the_highlight_levels():
    config = LightingConfig(colour_bits=5)
    frame = prepare(scene_gbuffer("sphere", 64), DEFAULT_SCENE, config)
    unit, seed = render_unit(frame), render_seed(frame)
    band = banding(frame, unit, seed)
    region = highlight_mask(frame)
    row, col = band["centre"]
    first, last = band["profile_cols"]
    assert region[row, first:last + 1].all() and first <= col <= last
    assert band["levels"]["g"] == len(np.unique(unit[..., 1][region]))
    assert band["max_step_lsb"]["r"] == np.abs(np.diff(unit[row, first:last + 1, 0])).max()
    assert band["highlight_pixels"] == region.sum() > 0


def test_comparison_metrics_of_unit_against_seed():
    config = LightingConfig()
    comparison = compare_renderings("sphere", scene_gbuffer("sphere", 32), DEFAULT_SCENE,
                                    config)
    metrics = comparison.metrics["unit_vs_seed"]
    mask = comparison.frame.shaded
    diff = np.abs(comparison.unit - comparison.seed)[mask]
    assert metrics["max_lsb"] == diff.max() < 1  # the default unit is faithful
    assert metrics["psnr"] == pytest.approx(10 * np.log10(255 ** 2 / np.mean(diff ** 2)))
    assert 0 < metrics["flip_mean"] < comparison.metrics["unit_vs_blinn_phong"]["flip_mean"]


def test_scene_quality_is_deterministic_and_shaped():
    config = LightingConfig(colour_bits=6)
    first = scene_quality(config, scenes=("sphere", "torus"), size=32)
    assert first == scene_quality(config, scenes=("sphere", "torus"), size=32)
    assert sorted(first["scenes"]) == ["sphere", "torus"]
    keys = {"flip_mean", "flip_p50", "flip_p95", "flip_p99", "psnr", "max_lsb", "mean_lsb"}
    assert all(set(row) == keys for row in first["scenes"].values())
    assert first["flip_mean"] == pytest.approx(np.mean([row["flip_mean"] for row in
                                                        first["scenes"].values()]))
    coarse = scene_quality(LightingConfig(colour_bits=6, cos_frac=8, lobe_internal_frac=8),
                           scenes="sphere", size=32)
    assert coarse["scenes"]["sphere"]["max_lsb"] > first["scenes"]["sphere"]["max_lsb"]
    with pytest.raises(TypeError, match="config must be a LightingConfig"):
        scene_quality({"colour_bits": 6})
    with pytest.raises(ValueError, match="scenes must be among sphere, torus, terrain"):
        scene_quality(config, scenes=("cube",))
