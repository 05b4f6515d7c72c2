"""Bit-accurate models of the baselines the lobe unit is compared with.

* :func:`schlick_evaluate`: Schlick's ``c / (n - n c + c)`` with an exact denominator and a
  restoring division, one quotient bit per pipeline stage (:class:`SchlickConfig`).
* :func:`pow_evaluate`: the exact ``c**n`` for integer ``n`` by right-to-left square and
  multiply, one exponent bit per pipeline stage (:class:`PowConfig`).

Lyon's lobe with g = 8 or g = 32 needs no model here: it is the lobe datapath with 3 or 5
squarings, ``DatapathConfig.from_widths(squarings=3)`` evaluated by
:func:`fxshade.model.evaluate`.

Like :func:`fxshade.model.evaluate`, these functions are the specification of their RTL: they
map input codes to output codes exactly as the hardware does, in vectorized ``int64``
arithmetic; each configuration refuses formats whose intermediates would not fit ``int64``.
"""

from dataclasses import dataclass, replace

import numpy as np

from .config import DatapathConfig, Stage, INT64_BITS
from .fixed import FixedFormat, Rounding, check_codes, requantize

__all__ = ["SchlickConfig", "PowConfig", "schlick_evaluate", "pow_evaluate"]


def _check_cos_n(cos, n):
    for name, fmt in (("cos", cos), ("n", n)):
        if not isinstance(fmt, FixedFormat):
            raise TypeError(f"{name} must be a FixedFormat, not {fmt!r}")
    if cos.int_bits < 1:
        raise ValueError(f"cos must hold 1.0: cos.word_bits must be at least "
                         f"{cos.frac_bits + 1 + int(cos.signed)}, not {cos.word_bits}")
    if n.signed:
        raise ValueError("n.signed must be False: the exponent is never negative")


def _check_out(out, name="out"):
    if not isinstance(out, Stage):
        raise TypeError(f"{name} must be a Stage, not {out!r}")
    if out.fmt.signed:
        raise ValueError(f"{name}.signed must be False: the value is never negative")
    if out.fmt.int_bits < 1:
        raise ValueError(f"{name} must hold 1.0: {name}.word_bits must be at least "
                         f"{out.fmt.frac_bits + 1}, not {out.fmt.word_bits}")


def _check_keys(data, keys, name):
    if not isinstance(data, dict):
        raise ValueError(f"a {name} must be a JSON object, not {type(data).__name__}")
    missing = [key for key in keys if key not in data]
    unknown = sorted(set(data) - set(keys))
    if missing or unknown:
        raise ValueError(f"a {name} has the keys {', '.join(keys)}; "
                         f"missing: {missing or 'none'}, unknown: {unknown or 'none'}")


def _clamped_cos(cos_code, fmt):
    c = check_codes(cos_code, fmt, "cos_code")
    return np.clip(c, 0, fmt.one)


@dataclass(frozen=True)
class SchlickConfig:
    """Formats of Schlick's ``c / (n - n c + c)`` with a restoring divider.

    The datapath::

        c    = clamp(cos, 0, 1)                       cos format
        den  = n (1 - c) + c                          denominator_format, exact
               (raised to one LSB if 0, which happens only at c = 0, n = 0, where num = 0)
        num  = c                                      at den's fraction bits, num <= den
        q    = floor(num / den * 2**(quotient_bits - 1))
                                                      restoring division, quotient_bits stages
        y    = q                       (TRUNCATE)     out format
             = (q + 1) >> 1            (NEAREST: one extra quotient bit, rounded half up)

    Since ``den >= c``, ``y <= 1``: the quotient has one integer bit and ``out.frac_bits``
    fraction bits, and the divider needs no more stages than that (plus the rounding bit).

    Parameters
    ----------
    cos : FixedFormat
        Input cosine, as in :class:`~fxshade.model.config.DatapathConfig`; must hold 1.0.
    n : FixedFormat
        Exponent, unsigned, integer or fractional.
    out : Stage
        Output format (unsigned, holding 1.0) and the rounding of the quotient.

    Raises
    ------
    ValueError
        If a format is impossible or the dividend ``num * 2**(quotient_bits - 1)`` would not
        fit ``int64``.
    """
    cos: FixedFormat = FixedFormat(True, 18, 16)
    n: FixedFormat = FixedFormat(False, 10, 0)
    out: Stage = Stage(FixedFormat(False, 17, 16), Rounding.NEAREST)

    def __post_init__(self):
        _check_cos_n(self.cos, self.n)
        _check_out(self.out)
        need = self.dividend_bits
        if need > INT64_BITS:
            raise ValueError(f"the dividend needs {need} bits, more than the {INT64_BITS} of "
                             f"int64: reduce cos.frac_bits, n.frac_bits or out.frac_bits")

    @classmethod
    def matching(cls, config):
        """The Schlick configuration with the cos, n and output formats of a lobe datapath."""
        if not isinstance(config, DatapathConfig):
            raise TypeError(f"config must be a DatapathConfig, not {type(config).__name__}")
        out = config.out
        if out.fmt.int_bits > 1:
            out = Stage(FixedFormat(False, out.fmt.frac_bits + 1, out.fmt.frac_bits),
                        out.rounding)
        return cls(cos=config.cos, n=config.n, out=out)

    def replace(self, **changes):
        return replace(self, **changes)

    @property
    def frac_bits(self):
        """Fraction bits of the denominator and the numerator: ``cos.frac + n.frac``."""
        return self.cos.frac_bits + self.n.frac_bits

    @property
    def denominator_format(self):
        """``n (1 - c) + c``, exact; as a linear function of c its largest value is at an end."""
        top = max(self.n.max_code << self.cos.frac_bits, self.cos.one << self.n.frac_bits)
        return FixedFormat(False, max(top.bit_length(), 1), self.frac_bits)

    @property
    def quotient_bits(self):
        """Quotient bits the divider produces, one per stage: the integer bit, the output's
        fraction bits and, for NEAREST, one rounding bit."""
        return self.out.fmt.frac_bits + 1 + int(self.out.rounding is Rounding.NEAREST)

    @property
    def remainder_format(self):
        """The partial remainder, doubled before each trial subtraction: below ``2 den``."""
        return FixedFormat(False, self.denominator_format.word_bits + 1, self.frac_bits)

    @property
    def dividend_bits(self):
        """Bits of ``num * 2**(quotient_bits - 1)`` in the model's integer division."""
        return self.denominator_format.word_bits + self.quotient_bits

    def to_dict(self):
        return {"cos": self.cos.to_dict(), "n": self.n.to_dict(), "out": self.out.to_dict()}

    @classmethod
    def from_dict(cls, data):
        """The inverse of :meth:`to_dict`; raises ValueError naming a missing or bad key."""
        _check_keys(data, ("cos", "n", "out"), cls.__name__)
        return cls(cos=FixedFormat.from_dict(data["cos"], "cos"),
                   n=FixedFormat.from_dict(data["n"], "n"), out=Stage.from_dict(data["out"], "out"))


def schlick_evaluate(cos_code, n_code, config=None):
    """Schlick's lobe ``c / (n - n c + c)``, bit-accurately (see :class:`SchlickConfig`).

    Parameters
    ----------
    cos_code, n_code : array_like of int
        Codes of ``config.cos`` and ``config.n``, broadcast together.
    config : SchlickConfig, optional

    Returns
    -------
    ndarray of int64
        Codes of ``config.out.fmt``.

    Raises
    ------
    TypeError, ValueError
        For non-integer inputs, codes outside their format, or shapes that do not broadcast.
    """
    if config is None:
        config = SchlickConfig()
    elif not isinstance(config, SchlickConfig):
        raise TypeError(f"config must be a SchlickConfig, not {type(config).__name__}")
    c = _clamped_cos(cos_code, config.cos)
    n = check_codes(n_code, config.n, "n_code")
    c, n = np.broadcast_arrays(c, n)
    den = n * (config.cos.one - c) + (c << config.n.frac_bits)
    den = np.maximum(den, 1)
    num = c << config.n.frac_bits
    q = (num << (config.quotient_bits - 1)) // den
    if config.out.rounding is Rounding.NEAREST:
        q = (q + 1) >> 1
    return q


@dataclass(frozen=True)
class PowConfig:
    """Formats of the exact ``c**n`` for integer ``n`` by right-to-left square and multiply.

    The datapath, one stage per bit ``i`` of n (``n.word_bits`` stages)::

        c     = clamp(cos, 0, 1)                      cos format
        b_0   = c                                     -> internal.fmt, by internal.rounding
        r_0   = 1
        r_i+1 = r_i * b_i   if bit i of n, else r_i   -> internal.fmt, by internal.rounding
        b_i+1 = b_i * b_i   (not after the last bit)  -> internal.fmt, by internal.rounding
        y     = r_nbits                               -> out.fmt, by out.rounding

    ``r_0 * b_0 = b_0`` exactly, so stage 0 selects without multiplying: the unit has
    ``2 (n.word_bits - 1)`` multipliers. ``0**0 = 1``.

    Parameters
    ----------
    cos : FixedFormat
        Input cosine; must hold 1.0.
    n : FixedFormat
        Exponent: unsigned and integer (``frac_bits == 0``).
    internal : Stage
        Format of every ``b_i`` and ``r_i`` (unsigned, holding 1.0, at most 31 bits so that
        products fit ``int64``) and the rounding of every product.
    out : Stage
        Output format (unsigned, holding 1.0) and its rounding.
    """
    cos: FixedFormat = FixedFormat(True, 18, 16)
    n: FixedFormat = FixedFormat(False, 10, 0)
    internal: Stage = Stage(FixedFormat(False, 23, 22), Rounding.NEAREST)
    out: Stage = Stage(FixedFormat(False, 17, 16), Rounding.NEAREST)

    def __post_init__(self):
        _check_cos_n(self.cos, self.n)
        if self.n.frac_bits != 0:
            raise ValueError(f"n.frac_bits must be 0: square and multiply needs an integer "
                             f"exponent, not {self.n.frac_bits}")
        if self.n.word_bits > 32:
            raise ValueError(f"n.word_bits must lie in [1, 32], not {self.n.word_bits}")
        _check_out(self.internal, "internal")
        _check_out(self.out)
        if self.internal.fmt.frac_bits < 1:
            raise ValueError(f"internal.frac_bits must be at least 1, not "
                             f"{self.internal.fmt.frac_bits}")
        limit = (INT64_BITS - 1) // 2
        if self.internal.fmt.word_bits > limit:
            raise ValueError(f"internal.word_bits must be at most {limit} so that products fit "
                             f"int64, not {self.internal.fmt.word_bits}")
        if self.cos.frac_bits > INT64_BITS - 2:
            raise ValueError(f"cos.frac_bits must be at most {INT64_BITS - 2}")

    @classmethod
    def matching(cls, config, internal_frac=None):
        """The pow configuration with the cos, n and output formats of a lobe datapath.

        ``internal_frac`` defaults to the datapath's squaring fraction bits, with its rounding.
        """
        if not isinstance(config, DatapathConfig):
            raise TypeError(f"config must be a DatapathConfig, not {type(config).__name__}")
        square = config.squares[0]
        frac = square.fmt.frac_bits if internal_frac is None else internal_frac
        out = config.out
        if out.fmt.int_bits > 1:
            out = Stage(FixedFormat(False, out.fmt.frac_bits + 1, out.fmt.frac_bits),
                        out.rounding)
        return cls(cos=config.cos, n=config.n,
                   internal=Stage(FixedFormat(False, frac + 1, frac), square.rounding), out=out)

    def replace(self, **changes):
        return replace(self, **changes)

    @property
    def stages(self):
        """One stage per exponent bit."""
        return self.n.word_bits

    @property
    def multipliers(self):
        return 2 * (self.n.word_bits - 1)

    @property
    def product_format(self):
        """The exact product of two internal codes, in [0, 1]."""
        frac = 2 * self.internal.fmt.frac_bits
        return FixedFormat(False, frac + 1, frac)

    def to_dict(self):
        return {"cos": self.cos.to_dict(), "n": self.n.to_dict(),
                "internal": self.internal.to_dict(), "out": self.out.to_dict()}

    @classmethod
    def from_dict(cls, data):
        """The inverse of :meth:`to_dict`; raises ValueError naming a missing or bad key."""
        _check_keys(data, ("cos", "n", "internal", "out"), cls.__name__)
        return cls(cos=FixedFormat.from_dict(data["cos"], "cos"),
                   n=FixedFormat.from_dict(data["n"], "n"),
                   internal=Stage.from_dict(data["internal"], "internal"),
                   out=Stage.from_dict(data["out"], "out"))


def pow_evaluate(cos_code, n_code, config=None):
    """The exact ``c**n`` by square and multiply, bit-accurately (see :class:`PowConfig`).

    Parameters
    ----------
    cos_code, n_code : array_like of int
        Codes of ``config.cos`` and ``config.n``, broadcast together.
    config : PowConfig, optional

    Returns
    -------
    ndarray of int64
        Codes of ``config.out.fmt``.
    """
    if config is None:
        config = PowConfig()
    elif not isinstance(config, PowConfig):
        raise TypeError(f"config must be a PowConfig, not {type(config).__name__}")
    c = _clamped_cos(cos_code, config.cos)
    n = check_codes(n_code, config.n, "n_code")
    c, n = np.broadcast_arrays(c, n)
    frac = config.internal.fmt.frac_bits
    rounding = config.internal.rounding
    base = requantize(c.copy(), config.cos.frac_bits, frac, rounding)
    result = np.full(base.shape, config.internal.fmt.one, dtype=np.int64)
    for bit in range(config.stages):
        product = requantize(result * base, 2 * frac, frac, rounding)
        result = np.where((n >> bit) & 1 == 1, product, result)
        if bit < config.stages - 1:
            base = requantize(base * base, 2 * frac, frac, rounding)
    return requantize(result, frac, config.out.fmt.frac_bits, config.out.rounding)
