"""Test inputs of the cos-and-n units: corners, uniform and lit-biased vectors, the
exhaustive space in bounded blocks."""

import numpy as np
import pytest

from fxshade.model import FixedFormat
from fxshade.model.inputs import (corner_cos_n, exhaustive_cos_n_blocks, random_cos_n,
                                  uniform_cos_n)

COS = FixedFormat(True, 10, 8)
N = FixedFormat(False, 6, 0)


def test_corners():
    cos, n = corner_cos_n(COS, N)
    assert set(cos.tolist()) == {-512, -1, 0, 1, 255, 256, 257, 511}
    assert set(n.tolist()) == {0, 1, 2, 31, 62, 63}
    assert len(cos) == len(n) == 48 and len(set(zip(cos.tolist(), n.tolist()))) == 48
    cos, n = corner_cos_n(COS, N, n_const=5)
    assert set(n.tolist()) == {5} and len(cos) == 8


def test_uniform_covers_the_formats():
    cos, n = uniform_cos_n(COS, N, 50000, seed=2)
    assert cos.min() == COS.min_code and cos.max() == COS.max_code
    assert n.min() == 0 and n.max() == N.max_code
    again = uniform_cos_n(COS, N, 50000, seed=2)
    assert (again[0] == cos).all() and (again[1] == n).all()


@pytest.mark.parametrize("fraction", [0.5, 0.75, 0.875])
def test_lit_fraction(fraction):
    wide_n = FixedFormat(False, 10, 0)
    cos, n = random_cos_n(COS, wide_n, 40000, seed=3, exponent=16, lit_fraction=fraction)
    lit = (cos >= 0) & (cos <= COS.one) & ((COS.one - cos) * n < 16 * COS.one)
    # The lit share, plus the few that the [0, 1] and anywhere draws happen to put there.
    assert fraction - 0.01 <= lit.mean() <= fraction + 0.1
    assert COS.min_code <= cos.min() and cos.max() <= COS.max_code


def test_the_default_draw_is_that_of_the_golden_vectors():
    """lit_fraction 0.5 keeps the draw that `fxshade vectors` always made (an eighth
    anywhere, three eighths in [0, 1], a half lit): golden files do not change."""
    rng = np.random.default_rng(4)
    n = rng.integers(0, N.max_code, size=1000, endpoint=True)
    kind = rng.integers(0, 8, size=1000)
    cos, n_drawn = random_cos_n(COS, N, 1000, seed=4)
    assert (n_drawn == n).all()
    assert ((cos < 0) | (cos > COS.one))[kind != 0].sum() == 0


def test_exhaustive_blocks_are_bounded_and_complete():
    blocks = list(exhaustive_cos_n_blocks(COS, N, rows=700))
    assert max(len(cos) for cos, _ in blocks) <= 700
    pairs = {(c, k) for cos, n in blocks for c, k in zip(cos.tolist(), n.tolist())}
    assert len(pairs) == 1024 * 64 == sum(len(cos) for cos, _ in blocks)
    small = list(exhaustive_cos_n_blocks(COS, N, rows=100, n_codes=[3]))
    assert sum(len(cos) for cos, _ in small) == 1024 and max(map(len, (c for c, _ in small))) == 100


def test_bad_arguments():
    with pytest.raises(ValueError, match="lit_fraction must be one of"):
        random_cos_n(COS, N, 10, lit_fraction=0.6)
    with pytest.raises(ValueError, match="count must be an int >= 0"):
        uniform_cos_n(COS, N, -1)
    with pytest.raises(ValueError, match="n_const must lie in"):
        corner_cos_n(COS, N, n_const=64)
    with pytest.raises(ValueError, match="rows must be an int >= 1"):
        list(exhaustive_cos_n_blocks(COS, N, rows=0))
