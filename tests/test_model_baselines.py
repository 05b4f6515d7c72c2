"""The baseline models against exact rational and float references, and their input checks."""

from fractions import Fraction

import numpy as np
import pytest

from fxshade.model import DatapathConfig, FixedFormat, Rounding, Stage, blinn, schlick
from fxshade.model.baselines import PowConfig, SchlickConfig, pow_evaluate, schlick_evaluate


def small_schlick(rounding="nearest", n_frac=1):
    return SchlickConfig(cos=FixedFormat(True, 8, 6), n=FixedFormat(False, 5, n_frac),
                         out=Stage(FixedFormat(False, 7, 6), Rounding.parse(rounding)))


def exact_schlick_code(c, n, config):
    """Schlick's quotient on the clamped inputs as an exact fraction, rounded as configured."""
    c = Fraction(min(max(c, 0), config.cos.one), config.cos.one)
    n = Fraction(n, config.n.one)
    if c == 0:
        return 0
    scaled = c / (n - n * c + c) * config.out.fmt.one
    if config.out.rounding is Rounding.NEAREST:
        scaled += Fraction(1, 2)
    return int(scaled // 1)


@pytest.mark.parametrize("rounding", ["nearest", "truncate"])
@pytest.mark.parametrize("n_frac", [0, 2])
def test_schlick_exhaustive_against_fractions(rounding, n_frac):
    config = small_schlick(rounding, n_frac)
    cos = config.cos.codes()
    n = config.n.codes()
    got = schlick_evaluate(cos[:, None], n[None, :], config)
    want = np.array([[exact_schlick_code(int(c), int(k), config) for k in n] for c in cos])
    np.testing.assert_array_equal(got, want)


def test_schlick_default_close_to_float():
    config = SchlickConfig()
    cos = np.arange(-5, config.cos.one + 5, 13)
    n = np.arange(0, 1024, 7)[:, None]
    got = config.out.fmt.to_float(schlick_evaluate(cos, n, config))
    want = schlick(config.cos.to_float(cos), n)
    assert np.abs(got - want).max() <= 0.5 * config.out.fmt.lsb + 1e-12


def test_schlick_widths():
    config = SchlickConfig()
    assert config.denominator_format == FixedFormat(False, 26, 16)
    assert config.quotient_bits == 18
    assert SchlickConfig(out=Stage(FixedFormat(False, 17, 16), Rounding.TRUNCATE)) \
        .quotient_bits == 17


def exact_pow_code(c, n, config):
    """Square and multiply on Python integers, rounding as the spec says."""
    frac = config.internal.fmt.frac_bits

    def rq(value, from_frac, to_frac, rounding):
        shift = from_frac - to_frac
        if shift <= 0:
            return value << -shift
        if rounding is Rounding.NEAREST:
            value += 1 << (shift - 1)
        return value >> shift
    rounding = config.internal.rounding
    base = rq(min(max(c, 0), config.cos.one), config.cos.frac_bits, frac, rounding)
    result = 1 << frac
    for bit in range(config.stages):
        if n >> bit & 1:
            result = rq(result * base, 2 * frac, frac, rounding)
        base = rq(base * base, 2 * frac, frac, rounding)
    return rq(result, frac, config.out.fmt.frac_bits, config.out.rounding)


@pytest.mark.parametrize("rounding", ["nearest", "truncate"])
def test_pow_exhaustive_against_integers(rounding):
    config = PowConfig(cos=FixedFormat(True, 8, 6), n=FixedFormat(False, 5, 0),
                       internal=Stage(FixedFormat(False, 10, 9), Rounding.parse(rounding)),
                       out=Stage(FixedFormat(False, 7, 6), Rounding.parse(rounding)))
    cos = config.cos.codes()
    n = config.n.codes()
    got = pow_evaluate(cos[:, None], n[None, :], config)
    want = np.array([[exact_pow_code(int(c), int(k), config) for k in n] for c in cos])
    np.testing.assert_array_equal(got, want)


def test_pow_default_close_to_blinn():
    config = PowConfig()
    cos = np.arange(0, config.cos.one + 1, 17)
    n = np.arange(0, 1024, 5)[:, None]
    got = config.out.fmt.to_float(pow_evaluate(cos, n, config))
    want = blinn(config.cos.to_float(cos), n)
    # 22 internal fraction bits: a few output LSBs at worst (measured 3.7 ulp).
    assert np.abs(got - want).max() < 4 * config.out.fmt.lsb
    assert pow_evaluate(0, 0, config) == config.out.fmt.one  # 0**0 = 1


def test_matching_formats():
    seed = DatapathConfig()
    schlick_config = SchlickConfig.matching(seed)
    pow_config = PowConfig.matching(seed)
    for config in (schlick_config, pow_config):
        assert config.cos == seed.cos and config.n == seed.n and config.out == seed.out
    assert pow_config.internal.fmt.frac_bits == seed.squares[0].fmt.frac_bits
    normalized = DatapathConfig.from_widths(normalization="seed")
    assert SchlickConfig.matching(normalized).out.fmt.int_bits == 1


@pytest.mark.parametrize("evaluate,config", [(schlick_evaluate, SchlickConfig()),
                                             (pow_evaluate, PowConfig())])
def test_input_validation(evaluate, config):
    with pytest.raises(ValueError, match="cos_code"):
        evaluate(config.cos.max_code + 1, 0, config)
    with pytest.raises(ValueError, match="n_code"):
        evaluate(0, config.n.max_code + 1, config)
    with pytest.raises(TypeError, match="cos_code"):
        evaluate(0.5, 0, config)
    with pytest.raises(TypeError, match="config"):
        evaluate(0, 0, DatapathConfig())


def test_config_validation():
    with pytest.raises(ValueError, match="n.frac_bits must be 0"):
        PowConfig(n=FixedFormat(False, 8, 2))
    with pytest.raises(ValueError, match="internal.word_bits must be at most 31"):
        PowConfig(internal=Stage(FixedFormat(False, 33, 32)))
    with pytest.raises(ValueError, match="out must hold 1.0"):
        SchlickConfig(out=Stage(FixedFormat(False, 16, 16)))
    with pytest.raises(ValueError, match="dividend"):
        SchlickConfig(cos=FixedFormat(True, 40, 38), out=Stage(FixedFormat(False, 31, 30)))
    with pytest.raises(ValueError, match="n.signed"):
        SchlickConfig(n=FixedFormat(True, 8, 0))
