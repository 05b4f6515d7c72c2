import json
import math
from fractions import Fraction

import numpy as np
import pytest

from fxshade.model.config import Pipeline
from fxshade.model.fragments import corner_fragments, random_fragments
from fxshade.model.lighting import (CHANNELS, DIRECTION_LENGTH_MAX, LightingConfig,
                                    check_fragments, combine, lighting_accumulators,
                                    lighting_error_lsb, lighting_evaluate, lighting_fields,
                                    lighting_reference, round_accumulators)
from fxshade.model.tiling import dsp_blocks

AXES = "xyz"
HALF = Fraction(1, 2)


def rsqrt_definition(x_code, config):
    """``(y, e)`` of the rsqrt unit for one ``x`` code, in Fractions: ``rsqrt(x) ~ y 2**-e``."""
    rsqrt = config.rsqrt
    x = Fraction(x_code, 2 ** rsqrt.x.frac_bits)
    e = 0
    while Fraction(4) ** (e + 1) <= 2 * x:
        e += 1
    while Fraction(4) ** e > 2 * x:
        e -= 1
    m = x / Fraction(4) ** e
    y = Fraction(rsqrt.table[math.floor(m * 2 ** (rsqrt.table_bits - 1))],
                 2 ** rsqrt.table_frac)
    for frac in rsqrt.steps:
        scale = 2 ** frac
        p = Fraction(math.floor(Fraction(math.floor(m * scale), scale) *
                                Fraction(math.floor(y * y * scale), scale) * scale), scale)
        y = Fraction(math.floor((y + y * (1 - p) / 2) * scale + HALF), scale)
    return y, e


def lobe_definition(cos_code, n, config):
    """The lobe unit's output code for one cos code and n, in Fractions."""
    lobe = config.lobe
    c = min(max(Fraction(cos_code, 2 ** config.cos_frac), Fraction(0)), Fraction(1))
    t = max(Fraction(0), 1 - (1 - c) * n / lobe.exponent)
    assert (t * 2 ** lobe.t.fmt.frac_bits).denominator == 1, "t is exact"
    for stage in lobe.squares:
        scale = 2 ** stage.fmt.frac_bits
        t = Fraction(math.floor(t * t * scale + HALF), scale)
    norm = lobe.normalization
    if norm.enabled:
        t *= (n + config.lobe.a_code) * Fraction(norm.recip_code, 2 ** norm.recip_frac_bits)
    return math.floor(t * 2 ** lobe.out.fmt.frac_bits + HALF)


def lighting_definition(fragment, config):
    """``{r, g, b}`` of one fragment (``{field: int}``), from the formula in exact rationals:
    the dot products, their rounded magnitudes scaled by the rsqrt, the lobe, and the colour
    rounded to nearest (ties up) and saturated."""
    normal = [fragment[f"n{a}"] for a in AXES]
    y, e = rsqrt_definition(sum(v * v for v in normal), config)
    exact = 2 ** (config.normal_frac + config.direction_frac)

    def scaled(d):
        magnitude = math.floor(Fraction(abs(d), exact) / Fraction(2) ** e *
                               2 ** config.dot_frac + HALF)
        code = math.floor(Fraction(magnitude, 2 ** config.dot_frac) * y *
                          2 ** config.cos_frac + HALF)
        return -code if d < 0 else code

    c_max = config.colour_max
    terms = []
    for light in range(config.lights):
        dl = sum(v * fragment[f"l{light}{a}"] for v, a in zip(normal, AXES))
        dh = sum(v * fragment[f"h{light}{a}"] for v, a in zip(normal, AXES))
        diffuse = scaled(dl) if dl > 0 else 0
        specular = lobe_definition(scaled(dh), fragment["n"], config) if dl > 0 else 0
        terms.append((Fraction(diffuse, 2 ** config.cos_frac),
                      Fraction(specular, 2 ** config.lobe_out_frac)))
    out = {}
    for c in CHANNELS:
        value = Fraction(fragment[f"ka{c}"] * fragment[f"la{c}"], c_max ** 2)
        for light, (diffuse, specular) in enumerate(terms):
            value += Fraction(fragment[f"lc{light}{c}"], c_max) * (
                Fraction(fragment[f"kd{c}"], c_max) * diffuse +
                Fraction(fragment[f"ks{c}"], c_max) * specular)
        out[c] = min(c_max, math.floor(value * c_max + HALF))
    return out


def rows(inputs):
    names = list(inputs)
    return [dict(zip(names, values)) for values in zip(*(inputs[n].tolist() for n in names))]


def concatenate(*sets):
    return {name: np.concatenate([s[name] for s in sets]) for name in sets[0]}


def take(inputs, index):
    return {name: codes[index] for name, codes in inputs.items()}


CONFIGS = {
    "default": LightingConfig(),
    "three-lights": LightingConfig(lights=3),
    "10-bit-n1000-none": LightingConfig(colour_bits=10, n_max=1000, normalization="none"),
}


@pytest.mark.parametrize("name", CONFIGS)
def test_model_equals_the_definition(name):
    config = CONFIGS[name]
    corners = corner_fragments(config)
    rng = np.random.default_rng(5)
    picked = take(corners, rng.choice(len(corners["n"]), 150, replace=False))
    inputs = concatenate(random_fragments(config, 250, seed=4), picked)
    got = lighting_evaluate(inputs, config)
    for index, fragment in enumerate(rows(inputs)):
        want = lighting_definition(fragment, config)
        assert {c: int(got[c][index]) for c in CHANNELS} == want, (index, fragment)


@pytest.mark.parametrize("colour_bits", [4, 8, 12])
def test_combine_rounds_to_nearest_ties_up(colour_bits):
    # The colour combine alone, on chosen diffuse and specular codes: exact halves included
    # (kd = 1, lc = C and D = (2k + 1) / 2 give (2k + 1) / 2 output LSBs).
    config = LightingConfig(colour_bits=colour_bits, lights=2)
    c_max = config.colour_max
    rng = np.random.default_rng(colour_bits)
    count = 400
    inputs = {name: rng.integers(0, c_max, count, endpoint=True)
              for name in lighting_fields(config)[0]}
    diffuse = [rng.integers(0, config.diffuse_format.max_code, count, endpoint=True)
               for _ in range(2)]
    specular = [rng.integers(0, config.specular_format.max_code, count, endpoint=True)
                for _ in range(2)]
    ties = slice(0, count // 4)
    for c in CHANNELS:
        inputs[f"ka{c}"][ties] = 0
        inputs[f"kd{c}"][ties] = 1
        inputs[f"ks{c}"][ties] = 0
        inputs[f"lc0{c}"][ties] = c_max
        inputs[f"lc1{c}"][ties] = 0
    diffuse[0][ties] = (2 * rng.integers(0, 2, count // 4) + 1) << (config.cos_frac - 1)
    out = combine(inputs, diffuse, specular, config)
    for c in CHANNELS:
        for i in range(count):
            value = Fraction(int(inputs[f"ka{c}"][i] * inputs[f"la{c}"][i]), c_max ** 2)
            for light in range(2):
                value += Fraction(int(inputs[f"lc{light}{c}"][i]), c_max) * (
                    Fraction(int(inputs[f"kd{c}"][i] * diffuse[light][i]),
                             c_max * 2 ** config.cos_frac) +
                    Fraction(int(inputs[f"ks{c}"][i] * specular[light][i]),
                             c_max * 2 ** config.lobe_out_frac))
            if i < count // 4:
                assert (value * c_max).denominator == 2
            assert out[c][i] == min(c_max, math.floor(value * c_max + HALF))


@pytest.mark.parametrize("name", CONFIGS)
def test_accumulators_before_the_rounding(name):
    config = CONFIGS[name]
    inputs = concatenate(random_fragments(config, 3000, seed=6), corner_fragments(config))
    accumulators = lighting_accumulators(inputs, config)
    out = lighting_evaluate(inputs, config)
    assert round_accumulators(accumulators, config).keys() == out.keys()
    assert all(np.array_equal(round_accumulators(accumulators, config)[c], out[c])
               for c in CHANNELS)
    reference = lighting_reference(inputs, config)
    c_max = config.colour_max
    for c in CHANNELS:
        assert 0 <= accumulators[c].min() and accumulators[c].max() < 2 ** config.accumulator_bits
        value = np.minimum(c_max, accumulators[c] / (c_max * 2.0 ** config.combine_frac))
        # Rounded, within half an LSB more than unrounded (which for the default is within
        # half an LSB: faithful).
        unrounded = np.abs(value - reference[c]).max()
        assert np.abs(out[c] - reference[c]).max() <= unrounded + 0.5
        assert unrounded < 0.5 or name != "default"


def test_divide_constants_are_exact():
    for colour_bits in range(4, 13):
        config = LightingConfig(colour_bits=colour_bits)
        magic, shift = config.divide_constants
        c_max = config.colour_max
        b = np.arange(c_max * c_max, dtype=np.int64)
        assert np.array_equal((b * magic) >> shift, b // c_max)
        # The smallest shift: one less fails somewhere below C**2.
        fewer = -(-(1 << (shift - 1)) // c_max)
        assert not np.array_equal((b * fewer) >> (shift - 1), b // c_max)
        # The record that the RTL builds holds M.
        divide = {m.name: m for m in config.multiplications()}["divide"]
        assert divide.constant == magic and divide.b_width == magic.bit_length()


def test_default_is_faithful_over_a_million_fragments():
    config = LightingConfig()
    random = lighting_error_lsb(random_fragments(config, 1_000_000, seed=0), config)
    corners = lighting_error_lsb(corner_fragments(config), config)
    assert random.max() < 1.0 and corners.max() < 1.0
    # The output rounding alone costs up to half an LSB; the datapath adds little more.
    assert 0.5 < random.max() < 0.7


@pytest.mark.slow
def test_default_is_faithful_over_ten_million_fragments():
    config = LightingConfig()
    worst = max(float(lighting_error_lsb(random_fragments(config, 1_000_000, seed=seed),
                                         config).max()) for seed in range(100, 110))
    assert worst < 1.0


def test_gating_at_grazing_light():
    # N.L exactly zero: no diffuse and no specular, even with H along N, full colours and the
    # largest lobe; one LSB of L towards N lights it.
    config = LightingConfig()
    corners = corner_fragments(config)
    dl = sum(corners[f"n{a}"] * corners[f"l0{a}"] for a in AXES)
    grazing = take(corners, dl == 0)
    assert len(grazing["n"]) >= 6 * 27
    out = lighting_evaluate(grazing, config)
    c_max = config.colour_max
    for c in CHANNELS:
        ambient = (2 * grazing[f"ka{c}"] * grazing[f"la{c}"] + c_max) // (2 * c_max)
        assert np.array_equal(out[c], ambient)
    # The same fragments with the light one LSB along N's largest component.
    lit = {name: codes.copy() for name, codes in grazing.items()}
    normal = np.stack([lit[f"n{a}"] for a in AXES], axis=1)
    k = np.argmax(np.abs(normal), axis=1)
    for i, a in enumerate(AXES):
        lit[f"l0{a}"] += np.where(k == i, np.sign(normal[:, i]), 0)
    assert (sum(lit[f"n{a}"] * lit[f"l0{a}"] for a in AXES) > 0).all()
    brighter = lighting_evaluate(lit, config)
    # A specular colour and H along N add to the ambient term, where it is not saturated.
    n_h = sum(lit[f"n{a}"] * lit[f"h0{a}"] for a in AXES)
    h_along = n_h ** 2 > 0.999 * sum(lit[f"n{a}"] ** 2 for a in AXES) * \
        sum(lit[f"h0{a}"] ** 2 for a in AXES)
    for c in CHANNELS:
        assert (brighter[c] >= out[c]).all()
    # Green of the mixed colours (C, C // 2, 1): ambient 63, specular colour 127 * 127.
    adds = h_along & (lit["ksg"] == c_max // 2)
    assert adds.sum() == 6 * 3 and (brighter["g"][adds] > out["g"][adds]).all()


def test_saturation_and_no_wrap():
    # Every colour full, H along N, n = n_max with the seed normalization (s = 5.5 at 128):
    # the sum is far above 1.0 and saturates at C, in the model and the reference.
    config = LightingConfig()
    corners = corner_fragments(config)
    h_dot = sum(corners[f"n{a}"] * corners[f"h0{a}"] for a in AXES)
    l_dot = sum(corners[f"n{a}"] * corners[f"l0{a}"] for a in AXES)
    full = (corners["kag"] == config.colour_max) & (h_dot > 0) & (l_dot > 0) & \
        (corners["n"] == config.n_max)
    inputs = take(corners, full)
    n_norm = sum(inputs[f"n{a}"] ** 2 for a in AXES)
    n_h = sum(inputs[f"n{a}"] * inputs[f"h0{a}"] for a in AXES)
    along = n_h ** 2 > 0.999 * n_norm * sum(inputs[f"h0{a}"] ** 2 for a in AXES)
    inputs = take(inputs, along)
    assert len(inputs["n"]) == 6 * 2  # six normals, L along N and grazing + 1 LSB
    out = lighting_evaluate(inputs, config)
    reference = lighting_reference(inputs, config)
    for c in CHANNELS:
        assert (out[c] == config.colour_max).all()
        assert (reference[c] == config.colour_max).all()


def test_n_zero_gives_the_flat_lobe():
    # n = 0: t = 1 for every cos, so a lit fragment gets s(0) = 6 / 24.55 times ks, at any H.
    config = LightingConfig()
    inputs = random_fragments(config, 2000, seed=9)
    inputs = take(inputs, inputs["n"] == 0)
    lit = sum(inputs[f"n{a}"] * inputs[f"l0{a}"] for a in AXES) > 0
    no_diffuse = dict(inputs, kdr=np.zeros_like(inputs["kdr"]), kar=np.zeros_like(inputs["kar"]))
    out = lighting_evaluate(no_diffuse, config)["r"]
    lobe = config.lobe
    s0 = math.floor(Fraction(lobe.a_code * lobe.normalization.recip_code,
                             2 ** (lobe.normalization.recip_frac_bits - lobe.out.fmt.frac_bits))
                    + HALF)
    c_max = config.colour_max
    value = [Fraction(int(lc) * int(ks) * s0, c_max * 2 ** config.lobe_out_frac)
             for lc, ks in zip(no_diffuse["lc0r"], no_diffuse["ksr"])]
    want = np.array([min(c_max, math.floor(v + HALF)) for v in value])
    assert np.array_equal(out[lit], want[lit]) and (out[~lit] == 0).all()


def extreme_inputs(config):
    """Fragments at the largest terms: every colour full, n = n_max, H along N, L along N at
    1.25 (the longest accepted), and a normal just below a shift boundary of the rsqrt."""
    fmt = config.normal_format
    one = 1 << config.direction_frac
    lengths = [math.floor(config.length_max * fmt.one), math.ceil(config.length_min * fmt.one),
               # Just below |N| = 2**-1/2, where e steps and |N| 2**-e is largest.
               math.isqrt((1 << (2 * config.normal_frac)) // 2 - 1)]
    lengths = [k for k in lengths if config.length_min <= k * fmt.lsb <= config.length_max]
    normals = [(0, 0, k) for k in lengths]
    fields, _ = lighting_fields(config)
    count = len(normals)
    inputs = {name: np.full(count, config.colour_max, dtype=np.int64) for name in fields}
    inputs["n"][:] = config.n_max
    for i, normal in enumerate(normals):
        for a, value in zip(AXES, normal):
            inputs[f"n{a}"][i] = value
    for light in range(config.lights):
        for a, value in zip(AXES, (0, 0, 5 * one // 4)):
            inputs[f"l{light}{a}"][:] = value
            inputs[f"h{light}{a}"][:] = (0, 0, one)[AXES.index(a)]
    return inputs


@pytest.mark.parametrize("changes", [
    {"lights": 8},
    {"lights": 8, "colour_bits": 12, "n_max": 1000, "cos_frac": 24, "lobe_out_frac": 24,
     "lobe_internal_frac": 30},
    {"lights": 8, "colour_bits": 12, "n_max": 1000, "normalization": "blinn", "cos_frac": 27,
     "lobe_out_frac": 27, "normal_frac": 20, "direction_frac": 20, "dot_frac": 30,
     "table_bits": 12, "table_frac": 30, "rsqrt_steps": (30, 30), "lobe_internal_frac": 40},
    {"colour_bits": 4, "n_max": 1, "normal_frac": 6, "direction_frac": 6, "dot_frac": 8,
     "cos_frac": 8, "lobe_internal_frac": 8, "lobe_out_frac": 4, "table_bits": 2,
     "table_frac": 3, "rsqrt_steps": (8,), "length_min": 0.9, "length_max": 1.1},
], ids=["8-lights", "12-bit-n1000", "widest", "narrowest"])
def test_extreme_configs_do_not_overflow(changes):
    config = LightingConfig(**changes)
    assert config.accumulator_bits <= 62
    inputs = extreme_inputs(config)
    got = lighting_evaluate(inputs, config)
    for index, fragment in enumerate(rows(inputs)):
        assert {c: int(got[c][index]) for c in CHANNELS} == \
            lighting_definition(fragment, config)
    # The largest accumulator, exactly, below 2**accumulator_bits.
    c_max = config.colour_max
    for fragment in rows(inputs):
        y, e = rsqrt_definition(sum(fragment[f"n{a}"] ** 2 for a in AXES), config)
        assert 0 < y < 2
    s_max = config.lobe.max_out_code
    d_max = config.diffuse_format.max_code
    f = config.combine_frac
    a_max = c_max * c_max * 2 ** f + config.lights * c_max * (
        c_max * d_max * 2 ** (f - config.cos_frac) +
        c_max * s_max * 2 ** (f - config.lobe_out_frac))
    assert a_max < 2 ** config.accumulator_bits
    # Random fragments too.
    sample = random_fragments(config, 60, seed=3)
    got = lighting_evaluate(sample, config)
    for index, fragment in enumerate(rows(sample)):
        assert {c: int(got[c][index]) for c in CHANNELS} == \
            lighting_definition(fragment, config)


def test_accumulator_refused_beyond_62_bits():
    with pytest.raises(ValueError, match="the colour accumulator needs 65 bits; at most 62"):
        LightingConfig(lights=8, colour_bits=12, n_max=1000, cos_frac=30, lobe_out_frac=30)


def test_direction_length_limit():
    config = LightingConfig()
    inputs = extreme_inputs(config)
    assert DIRECTION_LENGTH_MAX == 1.25
    lighting_evaluate(inputs, config)
    inputs["l0z"] = inputs["l0z"] + 1
    with pytest.raises(ValueError, match="the vector \\(l0x, l0y, l0z\\) must have a length of "
                                         "at most 1.25 \\(a unit vector\\), not 1.25006 at "
                                         "fragment 0"):
        check_fragments(inputs, config)
    inputs = extreme_inputs(LightingConfig(lights=2))
    inputs["h1x"] = inputs["h1x"] + (1 << 14)
    with pytest.raises(ValueError, match="the vector \\(h1x, h1y, h1z\\)"):
        check_fragments(inputs, LightingConfig(lights=2))


def test_check_fragments_refusals():
    config = LightingConfig()
    good = random_fragments(config, 8, seed=1)
    assert check_fragments(good, config).keys() == lighting_fields(config)[0].keys()

    def refused(changes, message, error=ValueError):
        inputs = dict(good, **changes)
        inputs = {name: codes for name, codes in inputs.items() if codes is not None}
        with pytest.raises(error, match=message):
            check_fragments(inputs, config)
        with pytest.raises(error, match=message):
            lighting_evaluate(inputs, config)

    one = 1 << config.normal_frac
    axis = {f"n{a}": np.append(good[f"n{a}"][:7], 0) for a in AXES}
    refused(dict(axis, nz=np.append(good["nz"][:7], one // 2 - 1)),
            "the normal \\(nx, ny, nz\\) must have a length in \\[0.5, 1.0\\] \\(length_min, "
            "length_max\\), not 0.499939 at fragment 7")
    refused(dict(axis, nz=np.append(good["nz"][:7], one + 1)), "not 1.00006 at fragment 7")
    refused({"n": np.full(8, 129)}, "inputs\\['n'\\] must lie in \\[0, 128\\] \\(n_max\\), "
                                    "not 129")
    refused({"n": np.full(8, 256)}, "inputs\\['n'\\] must lie in \\[0, 255\\]")
    refused({"kdg": None}, "inputs lacks kdg \\(the fields of 1 light")
    refused({"kdg": None, "kdq": good["kdg"]}, "inputs lacks kdg and has unknown fields kdq")
    refused({"l1x": good["l0x"]}, "inputs has unknown fields l1x")
    refused({"ksb": good["ksb"][:7]}, "inputs\\['ksb'\\] has 7 codes and inputs\\['nx'\\] 8: "
                                      "every field must have the same length")
    refused({"lc0g": np.full(8, 256)}, "inputs\\['lc0g'\\] must lie in \\[0, 255\\]")
    refused({"h0y": np.full(8, -(1 << 15) - 1)}, "inputs\\['h0y'\\] must lie in")
    refused({"lar": good["lar"].astype(np.float64)}, "inputs\\['lar'\\] must be an array of "
                                                     "integer codes", TypeError)
    with pytest.raises(ValueError, match="inputs must be a dict of the fields nx, ny, nz"):
        check_fragments([1, 2], config)


@pytest.mark.parametrize("changes, message", [
    ({"normal_frac": 5}, "normal_frac must be an int in \\[6, 20\\], not 5"),
    ({"direction_frac": 21}, "direction_frac must be an int in \\[6, 20\\], not 21"),
    ({"colour_bits": 13}, "colour_bits must be an int in \\[4, 12\\], not 13"),
    ({"n_max": 0}, "n_max must be an int in \\[1, 1000\\], not 0"),
    ({"lights": 9}, "lights must be an int in \\[1, 8\\], not 9"),
    ({"dot_frac": 7}, "dot_frac must be an int in \\[8, 30\\], not 7"),
    ({"dot_frac": 27}, "dot_frac must be at most 26 \\(the exact dot's fraction bits less"),
    ({"cos_frac": 31}, "cos_frac must be an int in \\[8, 30\\], not 31"),
    ({"lobe_internal_frac": 7}, "lobe_internal_frac must be an int in \\[8, 40\\], not 7"),
    ({"lobe_out_frac": 31}, "lobe_out_frac must be an int in \\[4, 30\\], not 31"),
    ({"table_bits": 13}, "table_bits must be an int in \\[2, 12\\], not 13"),
    ({"table_frac": 1}, "table_frac must be an int in \\[2, 30\\], not 1"),
    ({"rsqrt_steps": 22}, "rsqrt_steps must be a tuple of at most 3 fraction-bit counts"),
    ({"rsqrt_steps": (10, 12, 14, 16)}, "rsqrt_steps must be a tuple of at most 3"),
    ({"rsqrt_steps": (22, 31)}, "rsqrt_steps\\[1\\] must be an int in \\[2, 30\\], not 31"),
    ({"rsqrt_steps": (2,)}, "rsqrt_steps\\[0\\] = 2 fraction bits leave y a relative error"),
    ({"normalization": "custom"}, "normalization must be one of none, seed, blinn, corrected"),
    ({"normalization": None}, "normalization must be one of"),
    ({"length_min": 0.0}, "length_min and length_max must satisfy 0 < length_min"),
    ({"length_max": 2.0}, "length_min and length_max must satisfy"),
    ({"length_min": float("nan")}, "length_min must be a finite number"),
    ({"length_max": "1"}, "length_max must be a finite number"),
    ({"lights": True}, "lights must be an int"),
])
def test_config_validation_names_the_field(changes, message):
    with pytest.raises(ValueError, match=message):
        LightingConfig(**changes)
    with pytest.raises(TypeError, match="pipeline must be a Pipeline"):
        LightingConfig(pipeline={})


def test_dict_round_trip():
    for config in list(CONFIGS.values()) + [
            LightingConfig(rsqrt_steps=(10, 20), pipeline=Pipeline(multiplier="ecp5"),
                           length_min=0.75, normalization="corrected")]:
        data = json.loads(json.dumps(config.to_dict()))
        assert LightingConfig.from_dict(data) == config
    assert LightingConfig.from_dict({}) == LightingConfig()
    with pytest.raises(ValueError, match="unknown lighting configuration keys: cosfrac"):
        LightingConfig.from_dict({"cosfrac": 18})
    with pytest.raises(ValueError, match="rsqrt_steps must be a list"):
        LightingConfig.from_dict({"rsqrt_steps": 22})
    with pytest.raises(ValueError, match="a lighting configuration must be an object"):
        LightingConfig.from_dict(None)


def test_multiplication_inventory():
    config = LightingConfig()
    records = config.multiplications()
    assert len({m.name for m in records}) == len(records)
    dsps = sum(dsp_blocks(m.a_width, m.b_width, "ecp5", square=m.square)
               for m in records if m.variable and not m.fabric)
    assert dsps == 27
    three = LightingConfig(lights=3).multiplications()
    # Per light: 6 dot products, 2 scalings, the lobe's 7 (d n, four squarings and the
    # normalization's two), 9 colour products (kd, ks and lc per channel).
    assert len(three) - len(records) == 2 * (6 + 2 + 7 + 9)
    assert all(m.fabric for m in records if m.name[:2] in ("ka", "kd", "ks", "lc"))
