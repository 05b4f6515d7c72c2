import numpy as np
import pytest

from fxshade.model import DatapathConfig, error_bound, error_ulp, evaluate, seed_exact


def literal_enumeration(config):
    """Max and mean error over every cos code times every n code, evaluated one by one."""
    worst, total = 0.0, 0.0
    cos = config.cos.codes()
    for n in config.n.codes().reshape(-1, 16):
        err = error_ulp(cos[:, None], n[None, :], config)
        worst = max(worst, float(err.max()))
        total += float(err.sum())
    return worst, total / (cos.size * (1 << config.n.word_bits))


def test_default_configuration_is_faithful_over_every_input():
    config = DatapathConfig()
    worst, mean = literal_enumeration(config)
    assert worst < 1.0
    bound = error_bound(config)
    assert bound.exhaustive and bound.inputs == (1 << 18) * 1024
    assert bound.faithful and bound.max_ulp == worst
    assert np.isclose(bound.mean_ulp, mean, rtol=1e-9)
    assert float(error_ulp(bound.worst_cos_code, bound.worst_n_code, config)) == worst


@pytest.mark.parametrize("config", [
    DatapathConfig.from_widths(cos_frac=9, n_bits=7, internal_frac=10, normalization="seed",
                               recip_frac_bits=14),
    DatapathConfig.from_widths(cos_frac=9, n_bits=6, n_frac=2, squarings=3, internal_frac=12,
                               rounding="truncate"),
])
def test_bound_equals_literal_enumeration(config):
    worst, mean = literal_enumeration(config)
    bound = error_bound(config)
    assert bound.max_ulp == worst and np.isclose(bound.mean_ulp, mean, rtol=1e-9)


def test_bound_is_the_maximum_over_an_enumeration():
    config = DatapathConfig.from_widths(cos_frac=8, n_bits=6, internal_frac=9,
                                        rounding="truncate")
    cos, n = np.meshgrid(config.cos.codes(), config.n.codes(), indexing="ij")
    y = config.out.fmt.to_float(evaluate(cos, n, config))
    err = np.abs(y - seed_exact(cos, n, config)) / config.out.fmt.lsb
    bound = error_bound(config)
    assert bound.exhaustive and bound.inputs == cos.size
    assert bound.max_ulp == err.max() and np.isclose(bound.mean_ulp, err.mean())
    assert not bound.faithful


def test_truncation_without_guard_bits_is_not_faithful():
    bound = error_bound(DatapathConfig.from_widths(cos_frac=10, n_bits=8, internal_frac=16,
                                                   rounding="truncate"))
    assert bound.max_ulp > 4


def test_sampled_when_too_large():
    config = DatapathConfig.from_widths(cos_frac=12, n_bits=10)
    bound = error_bound(config, limit=1000, samples=50_000)
    assert not bound.exhaustive and bound.inputs == 50_000 and bound.faithful


def test_refuses_what_float64_cannot_measure():
    wide_out = DatapathConfig.from_widths(out_frac=60, internal_frac=100, n_bits=4, cos_frac=12)
    with pytest.raises(ValueError, match="out.word_bits must be at most 42"):
        error_bound(wide_out)
    with pytest.raises(ValueError, match="out.word_bits must be at most 42"):
        error_ulp(4062, 1, wide_out)
    wide_t = DatapathConfig.from_widths(cos_frac=40, n_frac=2, n_bits=8)
    with pytest.raises(ValueError, match="squarings must be at most 42"):
        error_ulp(1, 1, wide_t)
