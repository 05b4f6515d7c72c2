"""Test inputs of the units whose inputs are a cosine and an exponent: corners, uniform and
biased random vectors, and the exhaustive space.

Every unit of the lobe family (the lobe, Lyon's lobe, Schlick's, the exact pow) takes a signed
cosine code and an unsigned exponent code, optionally with n fixed. Their outputs are non-zero
only where ``(1 - c) n`` is small, so uniform vectors over the whole space mostly test the
clamp and the zeros; :func:`random_cos_n` puts half of its vectors where the lobe is lit.
"""

import numpy as np

from .fixed import FixedFormat

__all__ = ["corner_cos_n", "uniform_cos_n", "random_cos_n", "exhaustive_cos_n_blocks",
           "LIT_FRACTIONS"]


def _check_count(count):
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 0:
        raise ValueError(f"count must be an int >= 0, not {count!r}")
    return int(count)


def _check_seed(seed):
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an int >= 0, not {seed!r}")
    return int(seed)


def _check_formats(cos, n, n_const):
    for name, fmt in (("cos", cos), ("n", n)):
        if not isinstance(fmt, FixedFormat):
            raise TypeError(f"{name} must be a FixedFormat, not {type(fmt).__name__}")
    if n_const is not None and not n.min_code <= n_const <= n.max_code:
        raise ValueError(f"n_const must lie in [{n.min_code}, {n.max_code}], not {n_const!r}")


def corner_cos_n(cos, n, *, n_const=None):
    """Every pair of the corner cos codes and the corner n codes, cos varying fastest.

    cos corners: the most negative and the largest code, -1 LSB, 0, 1 LSB, 1.0 - 1 LSB, 1.0,
    1.0 + 1 LSB (where the format holds them). n corners: 0, 1, 2, the middle code and the two
    largest (or ``n_const``).

    Returns
    -------
    (ndarray, ndarray)
        int64 cos and n codes of equal length.
    """
    _check_formats(cos, n, n_const)
    one = cos.one
    cos_codes = np.unique([code for code in (cos.min_code, -1, 0, 1, one - 1, one, one + 1,
                                             cos.max_code)
                           if cos.min_code <= code <= cos.max_code]).astype(np.int64)
    if n_const is not None:
        n_codes = np.array([n_const], dtype=np.int64)
    else:
        top = n.max_code
        n_codes = np.unique([code for code in (0, 1, 2, top // 2, top - 1, top)
                             if 0 <= code <= top]).astype(np.int64)
    return np.tile(cos_codes, len(n_codes)), np.repeat(n_codes, len(cos_codes))


def uniform_cos_n(cos, n, count, seed=0, *, n_const=None):
    """``count`` vectors uniform over the whole input space (most clamp or give 0)."""
    _check_formats(cos, n, n_const)
    count, seed = _check_count(count), _check_seed(seed)
    rng = np.random.default_rng(seed)
    cos_codes = rng.integers(cos.min_code, cos.max_code, count, dtype=np.int64, endpoint=True)
    if n_const is not None:
        n_codes = np.full(count, n_const, dtype=np.int64)
    else:
        n_codes = rng.integers(n.min_code, n.max_code, count, dtype=np.int64, endpoint=True)
    return cos_codes, n_codes


#: The shares of :func:`random_cos_n`'s vectors in the lit region it accepts.
LIT_FRACTIONS = (0.5, 0.75, 0.875)


def random_cos_n(cos, n, count, seed=0, *, exponent=16, lit_fraction=0.5, n_const=None):
    """``count`` random vectors, most of them where the lobe is lit; reproducible from ``seed``.

    A share ``lit_fraction`` of the cos codes fall where ``(1 - c) n < exponent`` (the lit
    region of a lobe with ``g = exponent``; any positive bound of ``(1 - c) n`` can be
    given), and of the others a quarter are uniform over the whole format (most of them clamp)
    and three quarters uniform over [0, 1.0]. With the default one half: an eighth, three
    eighths and a half. n codes are uniform over the format, or ``n_const``.

    Parameters
    ----------
    lit_fraction : float
        One of :data:`LIT_FRACTIONS`.

    Returns
    -------
    (ndarray, ndarray)
        int64 cos and n codes.
    """
    _check_formats(cos, n, n_const)
    count, seed = _check_count(count), _check_seed(seed)
    if lit_fraction not in LIT_FRACTIONS:
        raise ValueError(f"lit_fraction must be one of {LIT_FRACTIONS}, not {lit_fraction!r}")
    if not exponent > 0:
        raise ValueError(f"exponent must be > 0, not {exponent!r}")
    kinds = round(4 / (1 - lit_fraction))
    rng = np.random.default_rng(seed)
    if n_const is not None:
        n_codes = np.full(count, n_const, dtype=np.int64)
    else:
        n_codes = rng.integers(0, n.max_code, size=count, endpoint=True)
    one = cos.one
    kind = rng.integers(0, kinds, size=count)
    anywhere = rng.integers(cos.min_code, cos.max_code, size=count, endpoint=True)
    unit = rng.integers(0, one, size=count, endpoint=True)
    # (1 - c) n < g  <=>  d < g / n: d uniform in [0, g 2**cos_frac / n].
    n_value = np.maximum(n.to_float(n_codes), n.lsb)
    d_max = np.minimum(one, np.floor(np.minimum(exponent / n_value, 1.0) * one)).astype(np.int64)
    lit = one - (rng.random(count) * (d_max + 1)).astype(np.int64).clip(0, one)
    cos_codes = np.where(kind == 0, anywhere, np.where(kind < 4, unit, lit))
    return cos_codes.astype(np.int64), n_codes.astype(np.int64)


def exhaustive_cos_n_blocks(cos, n, rows=1 << 20, *, n_codes=None, n_const=None):
    """Every cos code times every n code (or ``n_codes``, or ``n_const``), cos varying
    fastest, as ``(cos, n)`` blocks of at most ``rows`` pairs, so that memory stays bounded
    whatever the widths: a block holds whole rows of cos codes when they fit, else part of
    one row."""
    _check_formats(cos, n, n_const)
    if isinstance(rows, bool) or not isinstance(rows, (int, np.integer)) or rows < 1:
        raise ValueError(f"rows must be an int >= 1, not {rows!r}")
    if n_const is not None:
        n_all = np.array([n_const], dtype=np.int64)
    elif n_codes is not None:
        n_all = np.asarray(n_codes, dtype=np.int64)
    else:
        n_all = n.codes()
    low, high = cos.min_code, cos.max_code
    cos_count = high - low + 1
    if cos_count <= rows:
        cos_codes = np.arange(low, high + 1, dtype=np.int64)
        per_block = rows // cos_count
        for start in range(0, len(n_all), per_block):
            block = n_all[start:start + per_block]
            yield np.tile(cos_codes, len(block)), np.repeat(block, cos_count)
        return
    for n_code in n_all.tolist():
        for start in range(low, high + 1, rows):
            codes = np.arange(start, min(start + rows, high + 1), dtype=np.int64)
            yield codes, np.full(len(codes), n_code, dtype=np.int64)
