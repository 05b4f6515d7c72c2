import numpy as np

from fxshade.model import DatapathConfig, error_bound, error_ulp, evaluate, seed_exact


def test_default_configuration_is_faithful_over_every_input():
    bound = error_bound(DatapathConfig())
    assert bound.exhaustive and bound.inputs == (1 << 18) * 1024
    assert bound.faithful and 0.5 <= bound.max_ulp < 1.0
    config = DatapathConfig()
    worst = error_ulp(bound.worst_cos_code, bound.worst_n_code, config)
    assert float(worst) == bound.max_ulp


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
