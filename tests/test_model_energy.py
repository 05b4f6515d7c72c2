import math

import numpy as np
import pytest

from fxshade.model import DatapathConfig, Normalization
from fxshade.model.energy import (LOBES, energy_findings, fit_normalization,
                                  quadrature_error, reflectance, reflectance_fixed,
                                  ring_weight, smallest_b)


def _gauss_integral(fun, cuts, nodes=200):
    x, w = np.polynomial.legendre.leggauss(nodes)
    total = 0.0
    for lo, hi in zip(cuts[:-1], cuts[1:]):
        c = lo + (hi - lo) * (x + 1) / 2
        total += float(np.sum(fun(c) * w) * (hi - lo) / 2)
    return total


@pytest.mark.parametrize("incidence", [0.0, 10.0, 37.0, 60.0, 85.0, 89.0])
def test_ring_weight_of_a_constant_lobe_is_pi(incidence):
    # f = 1 reflects the integral of N.V over the hemisphere: pi, at every incidence.
    t = math.radians(incidence)
    cuts = sorted({0.0, math.cos((math.pi / 2 - t) / 2), math.cos((math.pi / 2 + t) / 2), 1.0})
    total = _gauss_integral(lambda c: ring_weight(c, incidence), cuts)
    assert total == pytest.approx(math.pi, abs=1e-7)


def test_ring_weight_at_normal_incidence_is_closed_form():
    c = np.linspace(0, 1, 101)
    expected = np.where(c > math.sqrt(0.5), 8 * math.pi * c * (2 * c * c - 1), 0.0)
    np.testing.assert_allclose(ring_weight(c, 0.0), expected, atol=1e-12)


def _raw_normal_incidence_exact(n):
    # R = 8 pi * integral of t^16 c (2c^2 - 1) dc over c > 1/sqrt(2), t = 1 - n(1 - c)/16 > 0;
    # in the variable t (c = 1 - 16(1 - t)/n, dc = 16/n dt) the polynomial is well conditioned.
    P = np.polynomial.Polynomial
    c = P([1 - 16 / n, 16 / n])
    integrand = P([0] * 16 + [1]) * c * (2 * c * c - 1) * (16 / n)
    t_lo = max(0.0, 1 - n * (1 - math.sqrt(0.5)) / 16)
    antiderivative = integrand.integ()
    return 8 * math.pi * (antiderivative(1.0) - antiderivative(t_lo))


@pytest.mark.parametrize("n", [1.0, 5.0, 17.0, 18.58, 54.0, 55.0, 200.0, 1000.0])
def test_raw_seed_at_normal_incidence_matches_polynomial_integral(n):
    assert reflectance("raw", n, 0.0) == pytest.approx(_raw_normal_incidence_exact(n),
                                                       rel=1e-10)


@pytest.mark.parametrize("n", [1.0, 2.0, 7.5, 100.0, 1000.0])
def test_exact_blinn_normalization_integrates_to_one_at_normal_incidence(n):
    assert reflectance("blinn-exact", n, 0.0) == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize("n", [1.0, 8.0, 64.0, 1000.0])
def test_blinn_normalization_closed_form(n):
    # (n + 8)/(8 pi) * 8 pi (n + 2^(-n/2)) / ((n + 2)(n + 4))
    expected = (n + 8) * (n + 2 ** (-n / 2)) / ((n + 2) * (n + 4))
    assert reflectance("blinn", n, 0.0) == pytest.approx(expected, abs=1e-9)


def test_narrow_lobe_falls_as_cos_squared_of_incidence():
    incidence = np.array([0.0, 30.0, 60.0])
    r = reflectance("blinn-exact", 1000.0, incidence)
    np.testing.assert_allclose(r / r[0], np.cos(np.radians(incidence)) ** 2, rtol=0.02)


def test_quadrature_converges_far_below_the_stated_accuracy():
    n = np.array([1.0, 3.0, 17.0, 18.0, 100.0, 1000.0])
    incidence = np.array([0.0, 1.0, 30.0, 60.0, 85.0])
    for lobe in ("raw", "blinn-exact", "blinn", "corrected"):
        assert quadrature_error(lobe, n, incidence, nodes=32).max() < 1e-7
    # Doubling from 8 nodes already changes little; the default is far converged.
    assert quadrature_error("raw", n, incidence, nodes=8).max() < 1e-4


def test_normalized_lobes_are_the_raw_one_times_their_factor():
    n = np.array([1.0, 18.0, 500.0])
    raw = reflectance("raw", n, [0.0, 45.0])
    seed = reflectance("seed", n, [0.0, 45.0])
    np.testing.assert_allclose(seed, raw * ((n + 6) / 24.55)[:, None], rtol=1e-12)


def _fixed_by_fine_cells(n, incidence, config):
    # Every cell of the staircase integrated with 32 Gauss points on each side of the kinks
    # of G, for comparison.
    from fxshade.model import evaluate
    h = config.cos.lsb
    k = np.arange(config.cos.one + 1)
    y = config.out.fmt.to_float(evaluate(k, config.n.quantize(n), config))
    t = math.radians(incidence)
    kinks = [math.cos((math.pi / 2 - t) / 2), math.cos((math.pi / 2 + t) / 2)]
    total = 0.0
    for i in range(len(k)):
        lo, hi = max(0.0, (i - 0.5) * h), min(1.0, (i + 0.5) * h)
        cuts = sorted({lo, hi, *[c for c in kinks if lo < c < hi]})
        total += y[i] * _gauss_integral(lambda c: ring_weight(c, incidence), cuts, nodes=32)
    return total * (n + 7) / 25.82


@pytest.mark.parametrize("n,incidence", [(1.0, 0.0), (8.0, 40.0), (100.0, 85.0)])
def test_fixed_lobe_staircase_is_integrated_exactly(n, incidence):
    config = DatapathConfig.from_widths(cos_frac=8, internal_frac=12)
    assert reflectance_fixed(n, incidence, config) == pytest.approx(
        _fixed_by_fine_cells(n, incidence, config), abs=1e-9)


def test_fixed_lobe_approaches_the_float_lobe():
    n = np.array([1.0, 18.0, 128.0, 1000.0])
    incidence = [0.0, 45.0]
    float_r = reflectance("corrected", n, incidence)
    wide = DatapathConfig.from_widths(cos_frac=20, internal_frac=28)
    assert np.abs(reflectance_fixed(n, incidence, wide) - float_r).max() < 1e-5
    coarse = DatapathConfig.from_widths(cos_frac=8, internal_frac=28)
    assert np.abs(reflectance_fixed(n, incidence, coarse) - float_r).max() > 1e-2


def test_fixed_lobe_hardware_and_float_normalization_agree():
    n = np.array([1.0, 18.0, 1000.0])
    hardware = DatapathConfig.from_widths(normalization="corrected")
    r_hw = reflectance("fixed", n, [0.0], config=hardware)
    r_float = reflectance("fixed", n, [0.0], config=DatapathConfig(), norm="corrected")
    np.testing.assert_allclose(r_hw, r_float, atol=1e-4)
    assert r_hw.max() <= 1.0


def test_fit_normalization_recovers_an_exact_factor():
    n = np.arange(1.0, 1001.0)
    raw_peak = 5.0 / (n + 3.0)
    fit = fit_normalization(raw_peak, n)
    assert fit["a"] == pytest.approx(3.0, abs=1e-6)
    assert fit["b"] == pytest.approx(5.0, rel=1e-6)
    assert fit["min_peak"] == pytest.approx(1.0, abs=1e-6)
    assert smallest_b(3.0, raw_peak, n) == pytest.approx(5.0)
    assert fit_normalization(raw_peak, n, integer_a=True)["a"] == 3.0


@pytest.fixture(scope="module")
def findings():
    return energy_findings(np.arange(1.0, 1001.0), [0.0, 2.0, 5.0, 30.0, 60.0, 85.0])


def test_seed_claims(findings):
    raw = findings["raw_claim"]
    assert raw["holds"]
    # Raw R > 1 beyond the claimed [1, 17]: up to n = 18.588.
    assert len(raw["n_above_1"]) == 1
    lo, hi = raw["n_above_1"][0]
    assert lo == 1.0 and hi == pytest.approx(18.588, abs=1e-3)
    seed = findings["seed_claim"]
    assert not seed["holds"]
    assert seed["max_R"] == pytest.approx(1.0016, abs=1e-4)
    assert seed["n_max_R"] == pytest.approx(17.85, abs=0.01)
    assert seed["incidence_max_R_deg"] == 0.0
    (lo, hi), = seed["n_above_1"]
    assert lo == pytest.approx(14.303, abs=1e-3) and hi == pytest.approx(23.056, abs=1e-3)
    by_incidence = {row["incidence_deg"]: row for row in findings["per_incidence"]}
    assert by_incidence[0.0]["seed_n_above_1"] == [15.0, 23.0]
    assert by_incidence[5.0]["seed_n_above_1"] is None
    assert findings["peak_incidence_deg"] == [0.0]


def test_corrected_normalization(findings):
    assert findings["smallest_b_a6"]["b"] == pytest.approx(24.5893, abs=1e-4)
    best = findings["best_ab_integer"]
    preset = Normalization("corrected")
    assert (preset.a, preset.b) == (best["a"], math.ceil(best["b"] * 100) / 100)
    assert findings["corrected"]["max_R"] <= 1.0
    assert findings["corrected"]["min_peak_R"] > findings["seed_claim"]["min_peak_R"]
    assert findings["best_ab"]["min_peak_R"] >= best["min_peak_R"]


def test_bad_input_names_the_parameter():
    with pytest.raises(ValueError, match="lobe must be one of"):
        reflectance("phong", 10.0, 0.0)
    with pytest.raises(ValueError, match="incidence_deg must lie in"):
        reflectance("raw", 10.0, 90.0)
    with pytest.raises(ValueError, match="n must be finite and > 0"):
        reflectance("raw", 0.0, 0.0)
    with pytest.raises(ValueError, match="nodes must be"):
        reflectance("raw", 1.0, 0.0, nodes=2)
    with pytest.raises(ValueError, match="n must hold values of the n format"):
        reflectance_fixed(1.5, 0.0)
    with pytest.raises(ValueError, match="n must be a sorted"):
        energy_findings([5.0, 1.0, 3.0])
    assert set(LOBES) == {"raw", "seed", "blinn", "blinn-exact", "corrected", "fixed"}


@pytest.mark.slow
def test_claims_on_a_one_degree_grid():
    findings = energy_findings(np.arange(1.0, 1001.0), np.arange(0.0, 85.5, 1.0))
    assert findings["peak_incidence_deg"] == [0.0]
    assert findings["corrected"]["max_R"] <= 1.0
    assert findings["seed_claim"]["max_R"] == pytest.approx(1.0016, abs=1e-4)
    by_incidence = {row["incidence_deg"]: row for row in findings["per_incidence"]}
    # The seed factor exceeds R = 1 only within a few degrees of normal incidence.
    assert by_incidence[1.0]["seed_n_above_1"] is not None
    assert by_incidence[5.0]["seed_n_above_1"] is None
