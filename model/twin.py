"""An independent implementation of the datapath from fxpmath operations.

It exists to cross-check :func:`~fxshade.model.evaluate`: it shares no arithmetic with it,
only the configuration. fxpmath requantizes through ``float64``, so it is exact only while
every value fits 53 bits; :func:`evaluate_fxp` refuses wider configurations. It computes with
``overflow='wrap'`` (saturation is ~500x slower) and clamps explicitly where the datapath
clamps; the configuration guarantees that nothing else can overflow.
"""

import numpy as np
from fxpmath import Fxp

from .config import DatapathConfig
from .fixed import FixedFormat, Rounding

__all__ = ["evaluate_fxp", "FXP_EXACT_BITS"]


#: fxpmath is exact for values of up to this many bits.
FXP_EXACT_BITS = 53


def _fxp(value, fmt):
    return Fxp(value, signed=fmt.signed, n_word=fmt.word_bits, n_frac=fmt.frac_bits,
               overflow="wrap", rounding="trunc")


def _requantize(x, fmt, rounding):
    """Bring the Fxp ``x`` to ``fmt``: truncation, or half an LSB added and then truncation."""
    if rounding is Rounding.NEAREST and x.n_frac > fmt.frac_bits:
        half = _fxp(2.0 ** -(fmt.frac_bits + 1), FixedFormat(False, fmt.frac_bits + 2,
                                                           fmt.frac_bits + 1))
        x = x + half
    return _fxp(x, fmt)


def _clamp_low(x, low_code):
    x.set_val(np.maximum(x.val, low_code), raw=True)
    return x


def evaluate_fxp(cos_code, n_code, config=None):
    """Evaluate the datapath with fxpmath; same contract as :func:`~fxshade.model.evaluate`.

    Raises
    ------
    ValueError
        If an intermediate of the configuration needs more than 53 bits.
    """
    from .datapath import broadcast_inputs, flat_view
    config = DatapathConfig() if config is None else config
    if config.max_intermediate_bits > FXP_EXACT_BITS:
        raise ValueError(f"the fxpmath twin is exact only for intermediates of at most "
                         f"{FXP_EXACT_BITS} bits; this configuration needs "
                         f"{config.max_intermediate_bits}")
    cos, n, shape = broadcast_inputs(cos_code, n_code, config)
    cos_flat = flat_view(cos, shape).copy()
    n_flat = flat_view(n, shape).copy()

    c = _fxp(None, config.cos)
    c.set_val(np.clip(cos_flat, 0, config.cos.one), raw=True)
    one = _fxp(1.0, config.d_format)
    d = _fxp(one - c, config.d_format)
    n_fxp = _fxp(None, config.n)
    n_fxp.set_val(n_flat, raw=True)
    m = _fxp(d * n_fxp, config.m_format)
    k = config.squarings
    inv_g = _fxp(2.0 ** -k, FixedFormat(False, k + 1, k))
    signed_full = FixedFormat(True, config.t_full_format.word_bits + config.m_format.word_bits,
                              config.t_full_format.frac_bits)
    t_full = _fxp(_fxp(1.0, signed_full) - _fxp(m * inv_g, signed_full), signed_full)
    t_full = _fxp(_clamp_low(t_full, 0), config.t_full_format)
    x = _requantize(t_full, config.t.fmt, config.t.rounding)
    for i, stage in enumerate(config.squares):
        x = _requantize(_fxp(x * x, config.square_product_format(i)), stage.fmt,
                        stage.rounding)
    if config.normalization.enabled:
        factor = _fxp(n_fxp + _fxp(config.a_code * config.n.lsb, config.factor_format),
                      config.factor_format)
        recip = _fxp(None, config.recip_format)
        recip.set_val(np.array([config.normalization.recip_code]), raw=True)
        x = _fxp(x * factor, FixedFormat(False, x.n_word + factor.n_word,
                                         x.n_frac + factor.n_frac))
        x = _fxp(x * recip, config.y_full_format)
    y = _requantize(x, config.out.fmt, config.out.rounding)
    return np.asarray(y.val, dtype=np.int64).reshape(shape)
