import json
import math
from decimal import Decimal, getcontext
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from fxshade.model.fixed import FixedFormat
from fxshade.model.rsqrt import RsqrtConfig, reduce, rsqrt_evaluate, rsqrt_reference, rsqrt_steps


def reference(code, config):
    """``(y, e, h codes)`` of one ``x`` code, re-derived from the definitions in Python
    integers and Fractions (not from the model's shifts)."""
    x = Fraction(code, 2 ** config.x.frac_bits)
    # e = floor(log4(2 x)): the largest e with 4**e <= 2 x.
    e = 0
    while Fraction(4) ** (e + 1) <= 2 * x:
        e += 1
    while Fraction(4) ** e > 2 * x:
        e -= 1
    m = x / Fraction(4) ** e
    assert Fraction(1, 2) <= m < 2
    assert (m * 2 ** config.m_frac).denominator == 1, "m is exact at m_frac bits"
    # The table's interval: m's top table_bits bits, from its 2**0 bit down.
    y = config.table[math.floor(m * 2 ** (config.table_bits - 1))]
    y_frac = config.table_frac
    hs = []
    for frac in config.steps:
        scale = 2 ** frac
        value = Fraction(y, 2 ** y_frac)
        m_t = Fraction(math.floor(m * scale), scale)
        y2_t = Fraction(math.floor(value * value * scale), scale)
        h = scale - math.floor(m_t * y2_t * scale)
        hs.append(h)
        y = math.floor((value + value * Fraction(h, scale) / 2) * scale + Fraction(1, 2))
        y_frac = frac
    return y, e, hs


def table_reference(config):
    """The seed table re-derived in 40-digit decimals: for each interval [a, b) of m, the
    constant 2 / (sqrt(a) + sqrt(b)) (equal relative errors at both ends), rounded."""
    getcontext().prec = 40
    entries = []
    width = Decimal(2) / Decimal(2 ** config.table_bits)
    for index in range(2 ** config.table_bits):
        if index < 2 ** (config.table_bits - 2):
            entries.append(0)
            continue
        low, high = index * width, (index + 1) * width
        c = 2 / (low.sqrt() + high.sqrt())
        entries.append(int((c * 2 ** config.table_frac).to_integral_value()))
    return tuple(entries)


def interval_ends(config):
    """x codes at both ends of every table interval, for every shift, and the range ends."""
    codes = {config.x_min_code, config.x_max_code}
    step = config.m_frac + 1 - config.table_bits
    for index in range(2 ** (config.table_bits - 2), 2 ** config.table_bits):
        for m_code in (index << step, ((index + 1) << step) - 1):
            for e in config.shifts:
                x = Fraction(m_code, 2 ** config.m_frac) * Fraction(4) ** e
                x_code = x * 2 ** config.x.frac_bits
                if x_code.denominator == 1 and \
                        config.x_min_code <= x_code <= config.x_max_code:
                    codes.add(int(x_code))
    return sorted(codes)


CONFIGS = {
    "default": RsqrtConfig(),
    "lighting": RsqrtConfig(x=FixedFormat(False, 32, 28), x_min=0.25, x_max=1.0, table_bits=10,
                            table_frac=12, steps=(22,)),
    "two-steps": RsqrtConfig(x=FixedFormat(False, 20, 16), x_min=2 ** -16, x_max=15.0,
                             table_bits=4, table_frac=6, steps=(11, 23)),
    "table-only": RsqrtConfig(x=FixedFormat(False, 14, 12), x_min=0.5, x_max=3.0,
                              table_bits=12, table_frac=14, steps=()),
    "three-steps": RsqrtConfig(x=FixedFormat(False, 24, 22), x_min=0.3, x_max=3.9,
                               table_bits=2, table_frac=3, steps=(6, 12, 26)),
}


@pytest.mark.parametrize("name", CONFIGS)
def test_model_equals_the_definition_at_interval_ends_and_random_codes(name):
    config = CONFIGS[name]
    assert config.table == table_reference(config)
    rng = np.random.default_rng(1)
    codes = interval_ends(config) + list(rng.integers(config.x_min_code, config.x_max_code,
                                                      size=500, endpoint=True))
    y, e = rsqrt_evaluate(np.array(codes, dtype=np.int64), config)
    assert y.dtype == np.int64 and e.dtype == np.int64
    want = [reference(int(code), config) for code in codes]
    assert y.tolist() == [w[0] for w in want]
    assert e.tolist() == [w[1] for w in want]


SMALL = [
    dict(table_bits=7, table_frac=9, steps=(19,)),
    dict(table_bits=4, table_frac=6, steps=(10,)),
    dict(table_bits=3, table_frac=5, steps=(8, 14)),
    dict(table_bits=2, table_frac=3, steps=(6, 12, 20)),
    dict(table_bits=5, table_frac=8, steps=()),
    dict(table_bits=10, table_frac=12, steps=(22,)),
    dict(table_bits=6, table_frac=4, steps=(5,)),
    dict(table_bits=12, table_frac=30, steps=(30, 30)),
]


@pytest.mark.parametrize("widths", SMALL, ids=[str(w) for w in SMALL])
def test_every_code_of_a_small_format(widths):
    config = RsqrtConfig(x=FixedFormat(False, 16, 12), x_min=2 ** -12, x_max=15.99, **widths)
    x = np.arange(config.x_min_code, config.x_max_code + 1, dtype=np.int64)
    y, e = rsqrt_evaluate(x, config)
    # y and e in their formats.
    assert y.min() > 0 and y.max() <= config.y_format.max_code
    assert set(np.unique(e)) == set(config.shifts)
    assert config.shift_format.holds(int(e.min())) and config.shift_format.holds(int(e.max()))
    # The relative error within the proven bound (float64 is exact to 1e-15 here).
    value = y * 2.0 ** -config.y_format.frac_bits * np.exp2(-e.astype(np.float64))
    relative = np.abs(value * np.sqrt(x * 2.0 ** -12) - 1)
    assert relative.max() <= float(config.error_bound) * (1 + 1e-9)
    # The model equal to the definition on a sample, and its h within the hardware width
    # (every code: test_h_within_its_width_on_every_code).
    limits = [2 ** (bits - 1) - 1 for bits in config.h_bits]
    worst = [0] * len(config.steps)
    for code, got in zip(x[::61].tolist(), y[::61].tolist()):
        want, _, hs = reference(code, config)
        assert got == want
        worst = [max(w, abs(h)) for w, h in zip(worst, hs)]
    assert all(w <= limit for w, limit in zip(worst, limits))
    assert all(w <= bound * 2 ** frac
               for w, bound, frac in zip(worst, config.h_bounds, config.steps))


def test_h_within_its_width_on_every_code():
    # Every code (not a sample) through the same integer steps, vectorized in int64: |h| at
    # each step and the relative error after each stage within their bounds.
    for widths in SMALL:
        config = RsqrtConfig(x=FixedFormat(False, 16, 12), x_min=2 ** -12, x_max=15.99,
                             **widths)
        x = np.arange(config.x_min_code, config.x_max_code + 1, dtype=np.int64)
        e, m = reduce(x, config)
        m_value = m * 2.0 ** -config.m_frac
        y = np.asarray(config.table, dtype=np.int64)[m >> (config.m_frac + 1 -
                                                           config.table_bits)]
        y_frac = config.table_frac
        stages = [(y, y_frac)]
        for step, frac in enumerate(config.steps):
            m_t = m >> (config.m_frac - frac) if config.m_frac >= frac else \
                m << (frac - config.m_frac)
            y2 = y * y
            y2_t = y2 >> (2 * y_frac - frac) if 2 * y_frac >= frac else \
                y2 << (frac - 2 * y_frac)
            h = (1 << frac) - ((m_t * y2_t) >> frac)
            assert np.abs(h).max() <= 2 ** (config.h_bits[step] - 1) - 1
            y = rsqrt_steps(m, RsqrtConfig(x=config.x, x_min=config.x_min, x_max=config.x_max,
                                           table_bits=config.table_bits,
                                           table_frac=config.table_frac,
                                           steps=config.steps[:step + 1]))
            y_frac = frac
            stages.append((y, y_frac))
        for (codes, frac), bound in zip(stages, config.error_bounds):
            relative = np.abs(codes * 2.0 ** -frac * np.sqrt(m_value) - 1)
            assert relative.max() <= float(bound) * (1 + 1e-9)


def test_default_figures():
    config = RsqrtConfig()
    assert config.shifts == (-1, 0) and config.m_frac == 28
    assert config.h_bits == (15,)
    # One step from a 7-bit table of 9 fraction bits: within 2**-13 of rsqrt.
    assert config.error_bound < 2 ** -13
    assert len(config.error_bounds) == 2 and config.error_bounds[0] > config.error_bounds[1]
    lighting = CONFIGS["lighting"]
    assert lighting.error_bound < 2 ** -18


@pytest.mark.parametrize("x", [
    FixedFormat(False, 48, 24), FixedFormat(False, 48, 0), FixedFormat(False, 48, 48),
    FixedFormat(False, 48, 46)])
def test_widest_configs_stay_within_int64(x):
    # The widest table and steps on the widest x formats: the model equals the Python-integer
    # definition at the range ends, the interval ends of the top shifts and random codes.
    config = RsqrtConfig(x=x, x_min=x.lsb, x_max=x.max_value, table_bits=12, table_frac=30,
                         steps=(30, 30, 30))
    rng = np.random.default_rng(2)
    codes = [config.x_min_code, config.x_max_code, config.x_max_code - 1,
             config.x_min_code + 1]
    codes += [int(c) for c in rng.integers(config.x_min_code, config.x_max_code, size=200)]
    # Every power of two and its neighbours: the ends of every shift.
    codes += [c for k in range(x.word_bits) for c in ((1 << k) - 1, 1 << k, (1 << k) + 1)
              if config.x_min_code <= c <= config.x_max_code]
    y, e = rsqrt_evaluate(np.array(codes, dtype=np.int64), config)
    want = [reference(code, config) for code in codes]
    assert y.tolist() == [w[0] for w in want] and e.tolist() == [w[1] for w in want]
    assert max(w[0] for w in want) < 2 ** 31


@settings(max_examples=40, deadline=None)
@given(st.integers(4, 48), st.data())
def test_random_configs_equal_the_definition(word_bits, data):
    frac = data.draw(st.integers(0, word_bits))
    x = FixedFormat(False, word_bits, frac)
    low = data.draw(st.integers(1, x.max_code))
    high = data.draw(st.integers(low, x.max_code))
    table_bits = data.draw(st.integers(2, 12))
    table_frac = data.draw(st.integers(2, 30))
    steps = tuple(data.draw(st.lists(st.integers(2, 30), max_size=3)))
    try:
        config = RsqrtConfig(x=x, x_min=low * x.lsb, x_max=high * x.lsb, table_bits=table_bits,
                             table_frac=table_frac, steps=steps)
    except ValueError as error:
        # Refused: a table wider than m, or a table or step too coarse for the next.
        assert any(name in str(error) for name in ("table_bits", "table_frac", "steps["))
        return
    codes = sorted({config.x_min_code, config.x_max_code,
                    *data.draw(st.lists(st.integers(config.x_min_code, config.x_max_code),
                                        max_size=20))})
    y, e = rsqrt_evaluate(np.array(codes, dtype=np.int64), config)
    want = [reference(code, config) for code in codes]
    assert y.tolist() == [w[0] for w in want] and e.tolist() == [w[1] for w in want]
    assert all(0 < w[0] <= config.y_format.max_code for w in want)
    for _, _, hs in want:
        assert all(abs(h) <= 2 ** (bits - 1) - 1 for h, bits in zip(hs, config.h_bits))


def test_reference_and_shapes():
    config = RsqrtConfig()
    x = np.array([[config.x_min_code, config.x_max_code], [3 << 26, 1 << 27]])
    y, e = rsqrt_evaluate(x, config)
    assert y.shape == e.shape == (2, 2)
    want = rsqrt_reference(x, config)
    got = y * 2.0 ** -config.y_format.frac_bits * np.exp2(-e.astype(np.float64))
    assert np.all(np.abs(got / want - 1) <= float(config.error_bound))
    assert rsqrt_evaluate(np.array([], dtype=np.int64), config)[0].size == 0


@pytest.mark.parametrize("x_code, message", [
    ([(1 << 26) - 1], "x_code must lie in \\[0.25, 1.0\\] \\(codes 67108864 to 268435456\\), "
                      "not code 67108863"),
    ([(1 << 28) + 1], "x_code must lie in \\[0.25, 1.0\\]"),
    ([-1], "x_code must lie in \\[0, 536870911\\]"),
    ([1 << 29], "x_code must lie in \\[0, 536870911\\]"),
    (np.array([0.5]), "x_code must be an array of integer codes, not of dtype float64"),
    (np.array([np.nan]), "x_code must be an array of integer codes"),
    (np.array([True]), "x_code must be an array of integer codes, not of dtype bool"),
    ([2 ** 70], "x_code must be an array of integer codes, not of dtype object"),
])
def test_bad_inputs(x_code, message):
    with pytest.raises(ValueError, match=message):
        rsqrt_evaluate(x_code)


@pytest.mark.parametrize("changes, message", [
    ({"x": FixedFormat(True, 29, 28)}, "x must be an unsigned FixedFormat"),
    ({"x": "u29.28"}, "x must be an unsigned FixedFormat"),
    ({"x": FixedFormat(False, 49, 28)}, "x must have at most 48 bits, not 49"),
    ({"x_min": float("nan")}, "x_min must be a finite number"),
    ({"x_max": float("inf")}, "x_max must be a finite number"),
    ({"x_min": True}, "x_min must be a finite number"),
    ({"x_min": 0.0}, "x_min and x_max must satisfy 0 < x_min <= x_max <= 1.99"),
    ({"x_min": 0.5, "x_max": 0.25}, "x_min and x_max must satisfy"),
    ({"x_max": 2.5}, "x_min and x_max must satisfy 0 < x_min <= x_max <= 1.99"),
    ({"x": FixedFormat(False, 6, 4), "x_min": 0.3, "x_max": 0.31},
     "\\[x_min, x_max\\] = \\[0.3, 0.31\\] holds no code"),
    ({"table_bits": 1}, "table_bits must be an int in \\[2, 12\\], not 1"),
    ({"table_bits": 13}, "table_bits must be an int in \\[2, 12\\], not 13"),
    ({"table_bits": 7.0}, "table_bits must be an int"),
    ({"table_frac": 1}, "table_frac must be an int in \\[2, 30\\], not 1"),
    ({"table_frac": 31}, "table_frac must be an int in \\[2, 30\\]"),
    ({"steps": [19]}, "steps must be a tuple of at most 3"),
    ({"steps": (10, 20, 24, 28)}, "steps must be a tuple of at most 3"),
    ({"steps": (1,)}, "steps\\[0\\] must be an int in \\[2, 30\\], not 1"),
    ({"steps": (19, 31)}, "steps\\[1\\] must be an int in \\[2, 30\\], not 31"),
    # Impossible: a step too coarse for y's format, a table too coarse for a step.
    ({"steps": (2,)}, "steps\\[0\\] = 2 fraction bits leave y a relative error of up to"),
    ({"steps": (3, 20)}, "steps\\[0\\] = 3 fraction bits leave y"),
    ({"table_bits": 2, "table_frac": 2, "steps": (4, 20)}, "steps\\[0\\] = 4"),
    # m has 1 + 2 + 2 = 5 bits for 4-bit integer x codes up to 15: a 7-bit table is wider.
    ({"x": FixedFormat(False, 4, 0), "x_min": 1, "x_max": 15},
     "table_bits must be at most 5 \\(the bits of m for the x format u4.0\\), not 7"),
])
def test_config_validation(changes, message):
    with pytest.raises(ValueError, match=message):
        RsqrtConfig(**changes)


def test_impossible_table_for_a_step():
    # A 2-bit table of 2 fraction bits leaves y0 within 30 % of rsqrt: a step may follow.
    assert RsqrtConfig(table_bits=2, table_frac=2, steps=(10, 24)).error_bounds[0] < 0.5
    # The refusal of a table too coarse names table_frac; no table in range is that coarse,
    # so check the rule on the analysis itself: every accepted stage before a step <= 1/2.
    for table_bits in (2, 3, 4, 6):
        for table_frac in (2, 3, 30):
            config = RsqrtConfig(table_bits=table_bits, table_frac=table_frac, steps=(30,))
            assert config.error_bounds[0] <= Fraction(1, 2)


def test_dict_round_trip():
    for config in CONFIGS.values():
        data = json.loads(json.dumps(config.to_dict()))
        again = RsqrtConfig.from_dict(data)
        assert again == config and again.table == config.table
        assert again.h_bits == config.h_bits
    assert RsqrtConfig.from_dict({}) == RsqrtConfig()
    with pytest.raises(ValueError, match="unknown rsqrt configuration keys: \\['step'\\]"):
        RsqrtConfig.from_dict({"step": [19]})
    with pytest.raises(ValueError, match="rsqrt.steps must be a list"):
        RsqrtConfig.from_dict({"steps": 19})
    with pytest.raises(ValueError, match="an rsqrt configuration must be an object"):
        RsqrtConfig.from_dict([])
    with pytest.raises(ValueError, match="rsqrt.x"):
        RsqrtConfig.from_dict({"x": {"signed": False}})
