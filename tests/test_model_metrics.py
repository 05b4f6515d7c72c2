import numpy as np
import pytest

from fxshade.model import DatapathConfig, blinn, error_bound, evaluate, lyon, schlick, seed
from fxshade.model.metrics import (APPROXIMATIONS, approximation_error, cos_sample,
                                   quantization_error, support_sizes)


SMALL = DatapathConfig.from_widths(cos_frac=10, n_bits=8, internal_frac=13,
                                   rounding="truncate", out_frac=12)


def test_quantization_error_is_the_exhaustive_bound_within_budget():
    assert quantization_error(SMALL, budget=1 << 24) == error_bound(SMALL, limit=1 << 24)
    assert quantization_error(SMALL).exhaustive


def test_sampled_quantization_error_estimates_the_exhaustive_one():
    exact = error_bound(SMALL, limit=1 << 24)
    sampled = quantization_error(SMALL, budget=1 << 14)
    assert not sampled.exhaustive
    assert sampled.evaluated < exact.evaluated
    assert sampled.inputs == exact.inputs
    assert 0.8 * exact.max_ulp <= sampled.max_ulp <= exact.max_ulp
    assert sampled.mean_ulp == pytest.approx(exact.mean_ulp, rel=0.1)
    # Deterministic for a given seed.
    assert quantization_error(SMALL, budget=1 << 14) == sampled


def test_support_sizes_bound_the_non_zero_outputs():
    config = SMALL
    n_codes = np.array([0, 1, 16, 17, 100, 255])
    sizes = support_sizes(config, n_codes)
    one = config.cos.one
    for n_code, size in zip(n_codes, sizes):
        y = evaluate(np.arange(one + 1), n_code, config)
        lit = np.flatnonzero(y[::-1])
        assert lit.size == 0 or lit.max() < size
        assert size <= one + 1


def test_cos_sample():
    codes, every = cos_sample(SMALL)
    assert every and np.array_equal(codes, np.arange(SMALL.cos.one + 1))
    wide = DatapathConfig.from_widths(cos_frac=20)
    codes, every = cos_sample(wide, 1 << 10)
    assert not every and len(codes) == (1 << 10) + 1
    assert codes[-1] == wide.cos.one and codes.min() >= 0
    assert (np.diff(codes) > 0).all()


def _by_hand(values, reference):
    err = np.abs(values - reference)
    core50, core10 = reference >= 0.5, reference >= 0.1
    return (err.max(), np.sqrt(np.mean(err ** 2)), (err[core50] / reference[core50]).max(),
            (err[core10] / reference[core10]).max())


@pytest.mark.parametrize("lobe", ["seed", "schlick", "lyon-8", "lyon-32"])
def test_float_lobe_metrics_by_hand(lobe):
    n = np.array([1.0, 5.0, 64.0, 255.0])
    c = SMALL.cos.to_float(np.arange(SMALL.cos.one + 1))
    functions = {"seed": seed, "schlick": schlick, "lyon-8": lambda c, n: lyon(c, n, 8),
                 "lyon-32": lambda c, n: lyon(c, n, 32)}
    values = functions[lobe](c[None, :], n[:, None])
    expected = _by_hand(values, blinn(c[None, :], n[:, None]))
    result = approximation_error(lobe, SMALL, n_codes=SMALL.n.quantize(n))
    assert result.all_cos_codes and result.inputs == values.size
    np.testing.assert_allclose([result.max_abs, result.rms, result.max_rel_core50,
                                result.max_rel_core10], expected, rtol=1e-12)


def test_unit_metrics_by_hand_and_against_the_float_seed():
    n = np.array([1.0, 16.0, 200.0])
    codes = np.arange(SMALL.cos.one + 1)
    y = SMALL.out.fmt.to_float(evaluate(codes[None, :], SMALL.n.quantize(n)[:, None], SMALL))
    c = SMALL.cos.to_float(codes)
    expected = _by_hand(y, blinn(c[None, :], n[:, None]))
    unit = approximation_error("unit", SMALL, n_codes=SMALL.n.quantize(n))
    np.testing.assert_allclose([unit.max_abs, unit.rms, unit.max_rel_core50,
                                unit.max_rel_core10], expected, rtol=1e-12)
    # The unit differs from the float seed function by its quantization error only.
    float_seed = approximation_error("seed", SMALL, n_codes=SMALL.n.quantize(n))
    bound = error_bound(SMALL).max_ulp * SMALL.out.fmt.lsb
    assert abs(unit.max_abs - float_seed.max_abs) <= bound


def test_normalized_unit_is_compared_with_normalized_blinn():
    config = DatapathConfig.from_widths(normalization="corrected")
    n_codes = config.n.quantize(np.array([32.0, 500.0]))
    raw = approximation_error("unit", DatapathConfig(), n_codes=n_codes)
    normalized = approximation_error("unit", config, n_codes=n_codes)
    assert normalized.max_rel_core50 == pytest.approx(raw.max_rel_core50, rel=1e-3)
    assert normalized.max_abs > 10 * raw.max_abs


def test_known_trade_offs_of_the_default_configuration():
    n_codes = DatapathConfig().n.quantize(np.arange(16.0, 1001.0, 8.0))
    results = {lobe: approximation_error(lobe, n_codes=n_codes, max_cos_codes=1 << 12)
               for lobe in APPROXIMATIONS}
    # Schlick's tail: the largest RMS error of all; Lyon's error shrinks with g.
    assert results["schlick"].rms > 3 * results["seed"].rms
    assert results["lyon-32"].max_abs < results["seed"].max_abs < results["lyon-8"].max_abs


def test_bad_input_names_the_parameter():
    with pytest.raises(ValueError, match="lobe must be one of"):
        approximation_error("phong")
    with pytest.raises(ValueError, match="n_codes must be"):
        approximation_error("seed", SMALL, n_codes=[1 << 12])
    with pytest.raises(ValueError, match="budget must be"):
        quantization_error(SMALL, budget=10)
    with pytest.raises(ValueError, match="max_cos_codes must be"):
        cos_sample(SMALL, 3)
