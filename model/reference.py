"""Float references: the lobes the datapath approximates or competes with.

All functions take the cosine ``c`` and the exponent ``n`` as floats (or arrays of them) and
clamp ``c`` to [0, 1] first, as the hardware does.
"""

import math

import numpy as np

from .config import DatapathConfig

__all__ = ["blinn", "phong", "schlick", "lyon", "seed", "seed_exact",
           "seed_norm", "blinn_norm", "blinn_exact_norm"]


def _clamped(c):
    return np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)


def blinn(c, n):
    """Blinn's ``cos^n`` with ``c = N.H``."""
    return np.power(_clamped(c), np.asarray(n, dtype=np.float64))


def phong(c, n):
    """Phong's ``cos^n`` with ``c = R.V``: the same function of its cosine as :func:`blinn`."""
    return blinn(c, n)


def schlick(c, n):
    """Schlick's rational approximation ``c / (n - n c + c)`` (0 at c = 0)."""
    c = _clamped(c)
    n = np.asarray(n, dtype=np.float64)
    denominator = n - n * c + c
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(c > 0, c / np.where(denominator > 0, denominator, 1.0), 0.0)


def lyon(c, n, g):
    """Lyon's ``max(0, 1 - (n/g)(1 - c))^g``; ``g`` a power of two, evaluated by squarings."""
    if not isinstance(g, int) or g < 2 or g & (g - 1):
        raise ValueError(f"g must be a power of two >= 2, not {g!r}")
    t = np.maximum(0.0, 1.0 - (np.asarray(n, dtype=np.float64) / g) * (1.0 - _clamped(c)))
    for _ in range(g.bit_length() - 1):
        t = t * t
    return t


def seed(c, n):
    """The seed paper's ``((n/16)(c - 1) + 1)^16``, clamped at 0: Lyon with g = 16."""
    return lyon(c, n, 16)


def seed_norm(n):
    """The seed paper's normalization ``(n + 6) / 24.55``."""
    return (np.asarray(n, dtype=np.float64) + 6.0) / 24.55


def blinn_norm(n):
    """Blinn-Phong's usual normalization ``(n + 8) / (8 pi)``."""
    return (np.asarray(n, dtype=np.float64) + 8.0) / (8.0 * math.pi)


def blinn_exact_norm(n):
    """The exact Blinn-Phong normalization ``(n + 2)(n + 4) / (8 pi (2^(-n/2) + n))``."""
    n = np.asarray(n, dtype=np.float64)
    return (n + 2.0) * (n + 4.0) / (8.0 * math.pi * (np.exp2(-n / 2.0) + n))


def seed_exact(cos_code, n_code=None, config=None):
    """The exact real value of the configured lobe on quantized inputs.

    This is what :func:`~fxshade.model.evaluate` approximates: the same clamps, the real
    ``t**g`` and the real factor ``(n + A) / B``, with no intermediate rounding, in
    ``float64``. ``t`` is exact while ``cos.frac_bits + n.frac_bits + k <= 52``; the squarings
    add at most ``k`` relative roundings of ``2**-53``. :func:`~fxshade.model.error.error_ulp`
    refuses configurations where that is not far below an output LSB.

    Returns
    -------
    ndarray of float64
        Real values (not codes).
    """
    from .datapath import CHUNK, broadcast_inputs, flat_view
    config = DatapathConfig() if config is None else config
    cos, n, shape = broadcast_inputs(cos_code, n_code, config)
    cos_flat = flat_view(cos, shape)
    n_flat = flat_view(n, shape)
    result = np.empty(cos_flat.size, dtype=np.float64)
    scale_c = 2.0 ** -config.cos.frac_bits
    scale_n = 2.0 ** -config.n.frac_bits
    norm = config.normalization
    for start in range(0, cos_flat.size, CHUNK):
        t = result[start:start + CHUNK]
        n_chunk = n_flat[start:start + CHUNK]
        # 1 - c, with c clamped to [0, 1]; exact in float64.
        np.clip(cos_flat[start:start + CHUNK], 0, config.cos.one, out=t, casting="unsafe")
        np.multiply(t, -scale_c, out=t)
        np.add(t, 1.0, out=t)
        np.multiply(t, n_chunk, out=t)
        np.multiply(t, -scale_n / config.exponent, out=t)
        np.add(t, 1.0, out=t)
        np.maximum(t, 0.0, out=t)
        for _ in range(config.squarings):
            np.multiply(t, t, out=t)
        if norm.enabled:
            np.multiply(t, (n_chunk * scale_n + norm.a) / norm.b, out=t)
    return result.reshape(shape)
