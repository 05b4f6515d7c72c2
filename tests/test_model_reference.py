import math

import numpy as np
import pytest

from fxshade.model import (DatapathConfig, OPERATION_COUNTS, blinn, blinn_exact_norm,
                           blinn_norm, lyon, operation_count, phong, schlick, seed, seed_exact,
                           seed_norm)


def test_lobes():
    c = np.array([-0.5, 0.0, 0.5, 0.9, 1.0, 1.5])
    assert np.allclose(blinn(c, 8), np.clip(c, 0, 1) ** 8)
    assert np.array_equal(phong(c, 8), blinn(c, 8))
    assert np.allclose(schlick(0.9, 10), 0.9 / (10 - 9 + 0.9))
    assert schlick(0.0, 10) == 0.0 and schlick(1.0, 1000) == 1.0
    assert np.allclose(seed(c, 64), np.maximum(0, 1 + (np.clip(c, 0, 1) - 1) * 4) ** 16)
    assert np.array_equal(seed(c, 64), lyon(c, 64, 16))
    assert lyon(0.5, 100, 8) == 0.0
    with pytest.raises(ValueError, match="g must be a power of two"):
        lyon(0.5, 3, 12)


def test_normalization_factors():
    assert seed_norm(1) == pytest.approx(7 / 24.55)
    assert blinn_norm(8) == pytest.approx(16 / (8 * math.pi))
    # Exact Blinn-Phong at n = 0: (2 * 4) / (8 pi (1 + 0)) = 1/pi, the Lambert factor.
    assert blinn_exact_norm(0) == pytest.approx(1 / math.pi)
    assert blinn_exact_norm(1000) == pytest.approx(1002 * 1004 / (8 * math.pi * 1000))


def test_seed_exact_matches_float_formula():
    config = DatapathConfig.from_widths(normalization="seed")
    cos = np.arange(-131072, 131072, 37)
    n = np.arange(cos.size) % 1024
    c = np.clip(cos / 65536, 0, 1)
    expected = np.maximum(0, 1 - (1 - c) * n / 16) ** 16 * (n + 6) / 24.55
    assert np.allclose(seed_exact(cos, n, config), expected, rtol=1e-14, atol=0)


def test_operation_counts():
    assert operation_count("seed").divisions == 0
    assert operation_count("seed").squarings == 4
    assert operation_count("seed").multiplications == 1
    assert operation_count("schlick").divisions == 1
    assert operation_count("lyon-32").squarings == 5
    assert all(count.divisions == 0 for name, count in OPERATION_COUNTS.items()
               if name != "schlick")
    with pytest.raises(ValueError, match="formula must be one of"):
        operation_count("phong")
