import numpy as np
import pytest

from fxshade.model.fragments import (corner_fragments, quantize_directions, random_fragments,
                                     stress_fragments)
from fxshade.model.fixed import FixedFormat
from fxshade.model.lighting import (DIRECTION_LENGTH_MAX, LightingConfig, lighting_error_lsb,
                                    lighting_evaluate, lighting_fields)

AXES = "xyz"

CONFIGS = {
    "default": LightingConfig(),
    "three-lights": LightingConfig(lights=3, colour_bits=10, n_max=1000),
    "coarse": LightingConfig(normal_frac=6, direction_frac=6, dot_frac=8, length_min=0.9,
                             length_max=1.1, n_max=16, colour_bits=4),
    "fine": LightingConfig(normal_frac=20, direction_frac=20, dot_frac=30, length_min=0.25,
                           length_max=1.9),
}


def vectors(inputs, prefix):
    return np.stack([inputs[f"{prefix}{a}"] for a in AXES], axis=1).astype(np.float64)


def lengths(inputs, prefix, frac):
    return np.sqrt(np.sum(vectors(inputs, prefix) ** 2, axis=1)) * 2.0 ** -frac


def dot(inputs, a, b):
    return np.sum(vectors(inputs, a).astype(np.int64) * vectors(inputs, b).astype(np.int64),
                  axis=1)


def in_formats(inputs, config):
    formats, _ = lighting_fields(config)
    assert list(inputs) == list(formats)
    count = len(inputs["n"])
    for name, fmt in formats.items():
        codes = inputs[name]
        assert codes.dtype == np.int64 and codes.shape == (count,)
        if count:
            assert fmt.min_code <= codes.min() and codes.max() <= fmt.max_code, name
    normal = lengths(inputs, "n", config.normal_frac)
    assert ((config.length_min <= normal) & (normal <= config.length_max)).all()
    for light in range(config.lights):
        for vector in "lh":
            assert (lengths(inputs, f"{vector}{light}", config.direction_frac)
                    <= DIRECTION_LENGTH_MAX).all()
    assert ((0 <= inputs["n"]) & (inputs["n"] <= config.n_max)).all()


@pytest.mark.parametrize("name", CONFIGS)
def test_random_fragments_are_deterministic_and_in_range(name):
    config = CONFIGS[name]
    a = random_fragments(config, 3000, seed=7)
    b = random_fragments(config, 3000, seed=7)
    c = random_fragments(config, 3000, seed=8)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert not all(np.array_equal(a[k], c[k]) for k in a)
    in_formats(a, config)
    empty = random_fragments(config, 0)
    in_formats(empty, config)


@pytest.mark.parametrize("name", ["default", "three-lights"])
def test_random_fragments_shares(name):
    config = CONFIGS[name]
    count = 40_000
    inputs = random_fragments(config, count, seed=3)
    c_max = config.colour_max
    n = inputs["n"]
    # n: an eighth at 0 and at n_max, the rest uniform over [0, n_max].
    assert abs((n == 0).mean() - 1 / 8) < 0.01
    assert abs((n == config.n_max).mean() - 1 / 8) < 0.01
    assert abs(n[(n > 0) & (n < config.n_max)].mean() - config.n_max / 2) < config.n_max * 0.02
    # Normal lengths: an eighth at each end (within the quantization's reach).
    normal = lengths(inputs, "n", config.normal_frac)
    lsb = 2.0 ** -config.normal_frac
    assert abs((normal < config.length_min + 2 * lsb).mean() - 1 / 8) < 0.01
    assert abs((normal > config.length_max - 2 * lsb).mean() - 1 / 8) < 0.01
    for light in range(config.lights):
        # L above the surface for seven eighths.
        lit = dot(inputs, "n", f"l{light}") > 0
        assert abs(lit.mean() - 7 / 8) < 0.01
        # H near N for at least half: (1 - N^.H) n within [0, 20] (and the half vectors of
        # random viewers that fall there; test_highlight_fraction_moves_the_half_vectors).
        cos = dot(inputs, "n", f"h{light}") / (
            lengths(inputs, "n", 0) * lengths(inputs, f"h{light}", 0))
        near = (1 - cos) * np.maximum(n, 1) <= 20.5
        assert near.mean() > 0.5
        # The unit vectors are unit, to their quantization.
        for vector in "lh":
            length = lengths(inputs, f"{vector}{light}", config.direction_frac)
            assert np.abs(length - 1).max() < 2.0 ** -config.direction_frac
    # Colours: uniform, a sixteenth saturated besides.
    for name in ("kar", "kdg", "ksb", "lag", "lc0r"):
        codes = inputs[name]
        assert abs((codes == c_max).mean() - (1 / 16 + 15 / 16 / (c_max + 1))) < 0.006
        assert abs(codes[codes < c_max].mean() - c_max / 2) < c_max * 0.02


def test_random_fragments_share_their_geometry_across_widths():
    # The same seed at two normal widths: the same fragments, quantized differently (and the
    # lengths drawn between ends an LSB inside the range: a shift of up to an LSB).
    coarse = random_fragments(LightingConfig(normal_frac=10), 500, seed=2)
    fine = random_fragments(LightingConfig(normal_frac=18, dot_frac=24), 500, seed=2)
    assert np.array_equal(coarse["n"], fine["n"]) and np.array_equal(coarse["l0x"], fine["l0x"])
    assert np.abs(coarse["nx"] * 2.0 ** -10 - fine["nx"] * 2.0 ** -18).max() < 2 * 2.0 ** -10


@pytest.mark.parametrize("name", CONFIGS)
def test_corner_fragments_hold_the_named_corners(name):
    config = CONFIGS[name]
    corners = corner_fragments(config)
    in_formats(corners, config)
    assert all(np.array_equal(a, b) for a, b in zip(corners.values(),
                                                     corner_fragments(config).values()))
    normals = np.unique(vectors(corners, "n"), axis=0)
    assert len(normals) == 6
    normal = lengths(corners, "n", config.normal_frac)
    lsb = 2.0 ** -config.normal_frac
    # Both length ends, within the LSBs the rounding of the components needs.
    assert normal.min() < config.length_min + 4 * lsb
    assert normal.max() > config.length_max - 4 * lsb
    c_max = config.colour_max
    for light in range(config.lights):
        dl = dot(corners, "n", f"l{light}")
        for codes in normals:
            this = (vectors(corners, "n") == codes).all(axis=1)
            # N.L exactly 0, one LSB either side, along N and opposite.
            assert (dl[this] == 0).any() and (dl[this] > 0).any() and (dl[this] < 0).any()
            # H along N: the nearest codes to its direction.
            h = vectors(corners, f"h{light}")[this]
            along = quantize_directions(codes[None] / np.linalg.norm(codes),
                                        config.direction_format)
            assert (h == along).all(axis=1).any()
        # The grazing L is a unit vector, to a sixteenth.
        grazing = lengths(corners, f"l{light}", config.direction_frac)[dl == 0]
        assert np.abs(grazing - 1).max() < 1 / 16
    assert set(np.unique(corners["n"])) == {0, 1, config.n_max}
    for name in ("ka", "kd", "ks", "la", "lc0"):
        full = np.stack([corners[f"{name}{c}"] for c in "rgb"], axis=1) == c_max
        assert full.all(axis=1).any() and (~full).all(axis=1).any()


@pytest.mark.parametrize("n_max", [1, 4, 7, 8, 9])
def test_corner_fragments_of_small_n_max(n_max):
    # Below n_max = 8 the lit range (1 - cos) n < 16 covers every direction: the edge H is
    # the one opposite N, still a unit vector.
    config = LightingConfig(n_max=n_max)
    corners = corner_fragments(config)
    in_formats(corners, config)
    length = lengths(corners, "h0", config.direction_frac)
    assert np.abs(length - 1).max() < 1 / 16  # the grazing H within 1/16, the others unit


def test_corner_fragments_every_n_and_colour_at_each_geometry():
    config = LightingConfig()
    corners = corner_fragments(config)
    geometry = np.concatenate([vectors(corners, p) for p in ("n", "l0", "h0")], axis=1)
    for row in np.unique(geometry, axis=0):
        this = (geometry == row).all(axis=1)
        assert set(corners["n"][this]) == {0, 1, config.n_max}
        assert len(np.unique(corners["kar"][this])) == 2  # 0 and C (r of (C, C // 2, 1))


def test_quantize_directions():
    fmt = FixedFormat(True, 8, 6)
    codes = quantize_directions(np.array([[0.5, -0.5, 3.0], [-3.0, 0.0, 1 / 128]]), fmt)
    assert codes.dtype == np.int64
    assert codes.tolist() == [[32, -32, 127], [-128, 0, 0]]


@pytest.mark.parametrize("kwargs, message", [
    ({"count": -1}, "count must be an int >= 0, not -1"),
    ({"count": 1.5}, "count must be an int >= 0"),
    ({"count": True}, "count must be an int >= 0"),
    ({"count": 10, "seed": -2}, "seed must be an int >= 0, not -2"),
    ({"count": 10, "highlight_fraction": 1.5}, "highlight_fraction must lie in \\[0, 1\\]"),
])
def test_random_fragments_refuses_bad_arguments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        random_fragments(LightingConfig(), **kwargs)


def test_highlight_fraction_moves_the_half_vectors():
    config = LightingConfig()
    none = random_fragments(config, 20_000, seed=1, highlight_fraction=0.0)
    half = random_fragments(config, 20_000, seed=1)
    every = random_fragments(config, 20_000, seed=1, highlight_fraction=1.0)

    def near(inputs):
        cos = dot(inputs, "n", "h0") / (lengths(inputs, "n", 0) * lengths(inputs, "h0", 0))
        n = np.maximum(inputs["n"], 1)
        return ((1 - cos) * n <= 20.5)[inputs["n"] >= 64].mean()

    # Where n >= 64, a random half vector is within the lit range for about a sixth.
    assert near(every) > 0.99 and near(none) < 0.25
    assert abs(near(half) - (near(every) + near(none)) / 2) < 0.02


@pytest.mark.parametrize("name", ["default", "three-lights", "coarse"])
def test_stress_fragments(name):
    config = CONFIGS[name]
    inputs = stress_fragments(config, 20_000, seed=4)
    assert all(np.array_equal(a, b)
               for a, b in zip(inputs.values(), stress_fragments(config, 20_000, 4).values()))
    in_formats(inputs, config)
    c_max = config.colour_max
    n = inputs["n"]
    # n_max for half, the rest within [n_max / 2, n_max].
    assert (n[::2] == config.n_max).all() and (n >= config.n_max // 2).all()
    # Every light lit (but where the quantization of a grazing L lands on the surface), H
    # within (1 - N^.H) n <= 1 of N (and the quantization).
    for light in range(config.lights):
        assert (dot(inputs, "n", f"l{light}") > 0).mean() > 0.99
        cos = dot(inputs, "n", f"h{light}") / (
            lengths(inputs, "n", 0) * lengths(inputs, f"h{light}", 0))
        assert ((1 - cos) * n <= 1 + n * 2.0 ** (2 - config.direction_frac)).all()
    # Full ks, small kd, ka, la; light colours that put the specular peak near saturation.
    for c in "rgb":
        assert (inputs[f"ks{c}"] == c_max).all()
        for name in ("kd", "ka", "la"):
            assert inputs[f"{name}{c}"].max() <= c_max // 8
    factor = config.lobe.normalization.factor(n.astype(float)) \
        if config.lobe.normalization.enabled else 1.0
    peak = sum(inputs[f"lc{light}r"] for light in range(config.lights)) / c_max * factor
    clipped = inputs["lc0r"] == c_max
    assert ((peak[~clipped] > 0.75) & (peak[~clipped] < 1.05)).all()


def test_stress_fragments_find_larger_errors_than_random_ones():
    # A configuration with narrow widths: the stress set finds its worst errors.
    config = LightingConfig(cos_frac=15, lobe_out_frac=9, lobe_internal_frac=14, dot_frac=16,
                            table_bits=8, table_frac=8, rsqrt_steps=(16,))
    random = lighting_error_lsb(random_fragments(config, 50_000, seed=1), config).max()
    stress = lighting_error_lsb(stress_fragments(config, 50_000, seed=1), config).max()
    assert stress > random > 0.5
    # Hardly any stress fragment saturates.
    out = lighting_evaluate(stress_fragments(config, 20_000, seed=2), config)
    assert np.mean(out["r"] == config.colour_max) < 0.01
    with pytest.raises(ValueError, match="count must be an int >= 0"):
        stress_fragments(config, -1)
