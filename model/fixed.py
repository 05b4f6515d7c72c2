"""Fixed-point formats: integer codes with an implied binary point.

A value ``v`` of a :class:`FixedFormat` is stored as the integer code ``v * 2**frac_bits``.
Every quantity in the datapath is such a code; floats appear only at the edges (user input,
references and reports).
"""

import enum
from dataclasses import dataclass

import numpy as np

__all__ = ["Rounding", "FixedFormat", "requantize", "check_codes", "check_range", "check_int",
           "MAX_WORD_BITS", "MAX_CODE_BITS"]


#: Widest word a format may have. Formats of user-facing codes (cos, n, output) are further
#: limited to :data:`MAX_CODE_BITS` by the configuration, since they travel in ``int64`` arrays.
MAX_WORD_BITS = 1024

#: Widest code that an ``int64`` array holds.
MAX_CODE_BITS = 63


class Rounding(enum.Enum):
    """How a value is brought to fewer fraction bits.

    ``TRUNCATE`` drops the low bits (rounds towards minus infinity, which is towards zero for
    the non-negative values of the datapath). ``NEAREST`` rounds to the nearest code, ties
    upwards; in hardware it is one addition of half an LSB before the truncation.
    """
    TRUNCATE = "truncate"
    NEAREST = "nearest"

    @classmethod
    def parse(cls, value, name="rounding"):
        if isinstance(value, cls):
            return value
        try:
            return cls(value)
        except ValueError:
            allowed = ", ".join(repr(m.value) for m in cls)
            raise ValueError(f"{name} must be one of {allowed}, not {value!r}") from None


def check_int(value, name, low, high=None, *, numpy_ints=False):
    """``value`` as an int, checked to lie in ``[low, high]`` (``high`` None: no upper
    bound); ``numpy_ints`` also accepts NumPy integer scalars. Raises ValueError naming
    ``name`` and the range."""
    kinds = (int, np.integer) if numpy_ints else int
    if isinstance(value, bool) or not isinstance(value, kinds) or value < low or \
            (high is not None and value > high):
        bound = f"in [{low}, {high}]" if high is not None else f">= {low}"
        raise ValueError(f"{name} must be an int {bound}, not {value!r}")
    return int(value)


def requantize(codes, from_frac, to_frac, rounding, *, out=None):
    """Change the number of fraction bits of integer codes.

    Parameters
    ----------
    codes : ndarray of int64 or object
        Codes with ``from_frac`` fraction bits.
    from_frac, to_frac : int
        Fraction bits before and after.
    rounding : Rounding
        Applied when ``to_frac < from_frac``; widening is exact.
    out : ndarray, optional
        Where to write the result (may be ``codes`` itself, for an in-place update).

    Returns
    -------
    ndarray
        Codes with ``to_frac`` fraction bits. The caller guarantees that the result fits its
        dtype; the datapath checks this once, from the configuration.
    """
    if out is None:
        out = np.empty_like(codes)
    shift = from_frac - to_frac
    if shift > 0:
        if rounding is Rounding.NEAREST:
            np.add(codes, 1 << (shift - 1), out=out)
            np.right_shift(out, shift, out=out)
        else:
            np.right_shift(codes, shift, out=out)
    elif shift < 0:
        np.left_shift(codes, -shift, out=out)
    elif out is not codes:
        np.copyto(out, codes)
    return out


def check_codes(codes, fmt, name, *, whole=True):
    """Validate an array of codes of ``fmt`` and return it as an ``int64`` array.

    With ``whole=False`` only the dtype is checked here; the caller then calls
    :func:`check_range` on every part of the array it uses (while that part is in cache).

    Raises
    ------
    TypeError
        If ``codes`` is not of an integer dtype (floats, booleans and objects are refused, so
        that a value is never mistaken for a code).
    ValueError
        If a code lies outside ``[fmt.min_code, fmt.max_code]``.
    """
    array = np.asarray(codes)
    if array.dtype == np.bool_ or not np.issubdtype(array.dtype, np.integer):
        raise TypeError(f"{name} must be an array of integer codes, not of dtype {array.dtype}"
                        f" (use FixedFormat.quantize to turn values into codes)")
    if array.dtype == np.uint64 and array.size and int(array.max()) > np.iinfo(np.int64).max:
        check_range(array, fmt, name)
    array = array.astype(np.int64, copy=False)
    if whole:
        check_range(array, fmt, name)
    return array


def check_range(codes, fmt, name):
    """Raise a ValueError naming ``name`` if a code lies outside ``fmt``.

    Returns
    -------
    (int, int) or None
        The smallest and largest code, or None for an empty array.
    """
    if not codes.size:
        return None
    lo, hi = int(codes.min()), int(codes.max())
    if lo < fmt.min_code or hi > fmt.max_code:
        bad = lo if lo < fmt.min_code else hi
        raise ValueError(f"{name} must lie in [{fmt.min_code}, {fmt.max_code}] for {fmt}, "
                         f"but holds {bad}")
    return lo, hi


@dataclass(frozen=True)
class FixedFormat:
    """A two's complement (``signed``) or unsigned fixed-point format.

    Parameters
    ----------
    signed : bool
        Whether codes may be negative.
    word_bits : int
        Total bits of a code, sign included; 1 (2 if signed) to :data:`MAX_WORD_BITS`.
    frac_bits : int
        Bits after the binary point; 0 to ``word_bits``.
    """
    signed: bool
    word_bits: int
    frac_bits: int

    def __post_init__(self):
        if not isinstance(self.signed, bool):
            raise TypeError(f"signed must be a bool, not {self.signed!r}")
        for field in ("word_bits", "frac_bits"):
            value = getattr(self, field)
            if not isinstance(value, int) or isinstance(value, bool):
                raise TypeError(f"{field} must be an int, not {value!r}")
        low = 2 if self.signed else 1
        if not low <= self.word_bits <= MAX_WORD_BITS:
            raise ValueError(f"word_bits must lie in [{low}, {MAX_WORD_BITS}] for a "
                             f"{'signed' if self.signed else 'unsigned'} format, "
                             f"not {self.word_bits}")
        if not 0 <= self.frac_bits <= self.word_bits:
            raise ValueError(f"frac_bits must lie in [0, word_bits={self.word_bits}], "
                             f"not {self.frac_bits}")

    def __str__(self):
        return f"{'s' if self.signed else 'u'}{self.word_bits}.{self.frac_bits}"

    @property
    def int_bits(self):
        """Bits before the binary point, sign excluded."""
        return self.word_bits - self.frac_bits - int(self.signed)

    @property
    def min_code(self):
        return -(1 << (self.word_bits - 1)) if self.signed else 0

    @property
    def max_code(self):
        return (1 << (self.word_bits - int(self.signed))) - 1

    @property
    def lsb(self):
        """The value of one code step, ``2**-frac_bits``."""
        return 2.0 ** -self.frac_bits

    @property
    def one(self):
        """The code of 1.0 (whether or not the format can hold it)."""
        return 1 << self.frac_bits

    @property
    def min_value(self):
        return self.min_code * self.lsb

    @property
    def max_value(self):
        return self.max_code * self.lsb

    def holds(self, code):
        """Whether the integer ``code`` is a code of this format."""
        return self.min_code <= code <= self.max_code

    def codes(self):
        """Every code of the format, in increasing order, as ``int64``."""
        return np.arange(self.min_code, self.max_code + 1, dtype=np.int64)

    def quantize(self, values, rounding=Rounding.NEAREST, saturate=True, name="value"):
        """Turn real values into codes.

        Parameters
        ----------
        values : array_like of float
        rounding : Rounding or str
        saturate : bool
            If true, values beyond the range become the nearest end code; if false, they raise.
        name : str
            How error messages call ``values``.

        Returns
        -------
        ndarray of int64

        Raises
        ------
        ValueError
            For NaN, and for out-of-range values when ``saturate`` is false.
        """
        rounding = Rounding.parse(rounding)
        array = np.asarray(values, dtype=np.float64)
        if np.isnan(array).any():
            raise ValueError(f"{name} must not be NaN")
        scaled = np.ldexp(array, self.frac_bits)
        scaled = np.floor(scaled + 0.5) if rounding is Rounding.NEAREST else np.floor(scaled)
        if not saturate:
            outside = (scaled < self.min_code) | (scaled > self.max_code)
            if outside.any():
                bad = array[outside].flat[0]
                raise ValueError(f"{name} must lie in [{self.min_value}, {self.max_value}] for "
                                 f"{self}, but holds {bad}")
        # Clip in float before the cast: a cast of an out-of-range float is undefined.
        scaled = np.clip(scaled, float(self.min_code), float(self.max_code))
        # float(max_code) may round up past max_code for words wider than 53 bits.
        return np.minimum(scaled.astype(np.int64), self.max_code)

    def to_float(self, codes):
        """The real values of codes, as ``float64`` (exact for words up to 53 bits)."""
        return np.ldexp(np.asarray(codes, dtype=np.float64), -self.frac_bits)

    def to_fxp(self, codes):
        """An :class:`fxpmath.Fxp` holding these codes as its raw values."""
        from fxpmath import Fxp
        fxp = Fxp(None, signed=self.signed, n_word=self.word_bits, n_frac=self.frac_bits,
                  overflow="wrap", rounding="trunc")
        fxp.set_val(check_codes(codes, self, "codes"), raw=True)
        return fxp

    @classmethod
    def from_fxp(cls, fxp):
        """The format of an :class:`fxpmath.Fxp` and its raw codes, as ``(format, codes)``."""
        fmt = cls(bool(fxp.signed), int(fxp.n_word), int(fxp.n_frac))
        return fmt, check_codes(np.asarray(fxp.val), fmt, "fxp.val")

    def to_dict(self):
        return {"signed": self.signed, "word_bits": self.word_bits, "frac_bits": self.frac_bits}

    @classmethod
    def from_dict(cls, data, name="format"):
        if not isinstance(data, dict) or set(data) != {"signed", "word_bits", "frac_bits"}:
            raise ValueError(f"{name} must be an object with exactly the keys signed, "
                             f"word_bits and frac_bits, not {data!r}")
        try:
            return cls(data["signed"], data["word_bits"], data["frac_bits"])
        except (TypeError, ValueError) as error:
            raise type(error)(f"{name}.{error}") from None
