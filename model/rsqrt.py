"""The reciprocal square root without a division: a seed table and Newton-Raphson steps.

For an unsigned fixed-point ``x`` in a configured range, the unit computes ``rsqrt(x) = y 2**-e``
as a mantissa ``y`` in (2**-1/2, 2**1/2] and a shift ``e``:

1. **Range reduction** by the position of the leading one: ``e = floor(log4 2x)`` and
   ``m = x 4**-e`` in [1/2, 2), exact (a shift by ``2 e`` bits). ``e`` takes the few values that
   the range of ``x`` allows (two for normals of length 1/2 to 1).
2. **Seed**: the top :attr:`RsqrtConfig.table_bits` bits of ``m`` (from its ``2**0`` bit down)
   index a table of ``y0``, for each interval the constant of least relative error to
   ``m**-1/2`` on it, rounded to :attr:`RsqrtConfig.table_frac` bits.
3. **Newton-Raphson**, each step ``y <- y + y h / 2`` with ``h = 1 - m y**2``: multiplies and a
   shift, no division. Step ``k`` works at ``steps[k]`` fraction bits: ``y**2`` is exact, ``m``
   and ``m y**2`` are truncated to the step's bits, ``y h / 2`` is exact and the new ``y`` is
   rounded to nearest at the step's bits. ``h`` is small (about twice the relative error of
   ``y``), so the hardware keeps only the bits that its proven bound (:attr:`RsqrtConfig.h_bits`,
   from every table entry at both ends of its interval) allows.

The same analysis bounds the relative error of ``y`` after the table and after every step
(:attr:`RsqrtConfig.error_bounds`), exactly, in rationals; a configuration whose steps could
leave ``y`` outside its format or outside the range where that analysis holds is refused.

Every intermediate is an integer code here, as in the hardware, so the model is the
specification of :class:`fxshade.hdl.rsqrt.RsqrtCore` bit for bit.
"""

import math
from dataclasses import dataclass
from fractions import Fraction
from functools import cached_property

import numpy as np

from .fixed import FixedFormat, check_codes, check_int

__all__ = ["RsqrtConfig", "rsqrt_evaluate", "rsqrt_reference"]


@dataclass(frozen=True)
class RsqrtConfig:
    """The reciprocal square root of an unsigned fixed-point ``x`` in ``[x_min, x_max]``.

    Parameters
    ----------
    x : FixedFormat
        The unsigned input format.
    x_min, x_max : float
        The accepted range, ``0 < x_min <= x_max``, inside the format; inputs outside it are
        refused by the model (and clamped into it by the hardware).
    table_bits : int
        Index bits of the seed table, 2 to 12 (``3 * 2**(table_bits - 2)`` entries are used).
    table_frac : int
        Fraction bits of a table entry, 2 to 30.
    steps : tuple of int
        Fraction bits of each Newton-Raphson step, 0 to 3 steps, each 2 to 30 bits; the last
        (or ``table_frac`` without steps) is that of the mantissa ``y``.

    Raises
    ------
    ValueError
        Naming the parameter: for a value outside its range, ``table_bits`` above the bits of
        ``m`` (:attr:`m_frac` + 1), and a table or step whose proven relative error
        (:attr:`error_bounds`) is too large for the next step (above 1/2) or for ``y``'s format
        (``y`` could reach 2). Every configuration accepted computes in ``int64`` without
        overflow.
    """
    x: FixedFormat = FixedFormat(False, 29, 28)
    x_min: float = 0.25
    x_max: float = 1.0
    table_bits: int = 7
    table_frac: int = 9
    steps: tuple = (19,)

    def __post_init__(self):
        if not isinstance(self.x, FixedFormat) or self.x.signed:
            raise ValueError(f"x must be an unsigned FixedFormat, not {self.x!r}")
        if self.x.word_bits > 48:
            raise ValueError(f"x must have at most 48 bits, not {self.x.word_bits}")
        for name in ("x_min", "x_max"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                    not math.isfinite(value):
                raise ValueError(f"{name} must be a finite number, not {value!r}")
        if not 0 < self.x_min <= self.x_max <= self.x.max_value:
            raise ValueError(f"x_min and x_max must satisfy 0 < x_min <= x_max <= "
                             f"{self.x.max_value} (the x format), not {self.x_min} and "
                             f"{self.x_max}")
        if self.x_min_code > self.x_max_code:
            raise ValueError(f"[x_min, x_max] = [{self.x_min}, {self.x_max}] holds no code of "
                             f"the x format {self.x}")
        check_int(self.table_bits, "table_bits", 2, 12)
        check_int(self.table_frac, "table_frac", 2, 30)
        if not isinstance(self.steps, tuple) or len(self.steps) > 3:
            raise ValueError(f"steps must be a tuple of at most 3 fraction-bit counts, not "
                             f"{self.steps!r}")
        for index, frac in enumerate(self.steps):
            check_int(frac, f"steps[{index}]", 2, 30)
        if self.table_bits > self.m_frac + 1:
            raise ValueError(f"table_bits must be at most {self.m_frac + 1} (the bits of m for "
                             f"the x format {self.x}), not {self.table_bits}")
        self._analysis  # refuses tables and steps that leave y unbounded, naming them

    # Range reduction.

    @property
    def x_min_code(self):
        return math.ceil(self.x_min * 2 ** self.x.frac_bits)

    @property
    def x_max_code(self):
        return math.floor(self.x_max * 2 ** self.x.frac_bits)

    @staticmethod
    def _log4(code, frac):
        # floor(log4(2 code 2**-frac)) for an integer code > 0.
        return (code.bit_length() - frac) // 2

    @property
    def shift_min(self):
        """The smallest ``e`` of the range."""
        return self._log4(self.x_min_code, self.x.frac_bits)

    @property
    def shift_max(self):
        """The largest ``e`` of the range."""
        return self._log4(self.x_max_code, self.x.frac_bits)

    @property
    def shifts(self):
        return tuple(range(self.shift_min, self.shift_max + 1))

    @property
    def m_frac(self):
        """Fraction bits of ``m = x 4**-e``: enough for the shift of the largest ``e`` to be
        exact."""
        return self.x.frac_bits + 2 * max(0, self.shift_max)

    @property
    def m_format(self):
        """``m`` in [1/2, 2): one integer bit."""
        return FixedFormat(False, 1 + self.m_frac, self.m_frac)

    # The seed table.

    @cached_property
    def table(self):
        """The seed table: ``2**table_bits`` codes with ``table_frac`` fraction bits, zero for
        the indices below ``2**(table_bits - 2)`` that ``m >= 1/2`` never reaches."""
        entries = []
        width = 2.0 ** (1 - self.table_bits)  # the interval ends are exact in float64
        for index in range(2 ** self.table_bits):
            if index < 2 ** (self.table_bits - 2):
                entries.append(0)
                continue
            low, high = index * width, (index + 1) * width
            # The constant of least relative error to m**-1/2 on [low, high]:
            # c sqrt(low) - 1 = 1 - c sqrt(high).
            c = 2 / (math.sqrt(low) + math.sqrt(high))
            entries.append(round(c * 2 ** self.table_frac))
        return tuple(entries)

    @property
    def table_format(self):
        return FixedFormat(False, 1 + self.table_frac, self.table_frac)

    @property
    def y_fracs(self):
        """Fraction bits of ``y`` after the table and after each step."""
        return (self.table_frac,) + self.steps

    @property
    def y_format(self):
        """The output mantissa, in (2**-1/2, 2**1/2]."""
        return FixedFormat(False, 1 + self.y_fracs[-1], self.y_fracs[-1])

    @property
    def shift_format(self):
        """The output shift ``e``, as a signed integer code."""
        bits = max(abs(self.shift_min), abs(self.shift_max) + 1).bit_length() + 1
        return FixedFormat(True, bits, 0)

    @cached_property
    def _analysis(self):
        """``(h_bounds, error_bounds)``, exact (Fraction); raises ValueError for a table or
        step that leaves ``y`` where the analysis does not hold."""
        # q = m y0**2 at both ends of every interval, as integers over one denominator:
        # 1 - m y0**2 is linear in m and sqrt(m) y0 - 1 monotonic, so the ends are the worst.
        den = 1 << (self.table_bits - 1 + 2 * self.table_frac)
        ends = [self.table[index] ** 2 * m
                for index in range(2 ** (self.table_bits - 2), 2 ** self.table_bits)
                for m in (index, index + 1)]
        h0 = Fraction(max(abs(den - num) for num in ends), den)
        # |sqrt(q) - 1| = |q - 1| / (sqrt(q) + 1), and sqrt(q) >= min(1, q): the largest found
        # in floats, then taken exactly among those within float64's reach of it.
        estimates = [abs(den - num) / (den + min(den, num)) for num in ends]
        top = max(estimates)
        eps = max(Fraction(abs(den - num), den + min(den, num))
                  for num, estimate in zip(ends, estimates) if estimate >= top * (1 - 1e-9))
        errors = [eps]
        bounds = []
        exact_h = h0
        for index, frac in enumerate(self.steps):
            if eps > Fraction(1, 2):
                name = "table_frac" if index == 0 else f"steps[{index - 1}]"
                raise ValueError(f"{name}: the {'seed table' if index == 0 else 'step'} leaves "
                                 f"y a relative error of up to {float(eps):.3g}, and a "
                                 f"Newton-Raphson step needs at most 1/2 (more table_bits or "
                                 f"fraction bits)")
            # m, y**2 and m y**2 truncated: m y**2 - p < 2**-frac (y**2 + m + 1) < 6 2**-frac,
            # since y**2 + m = (1 + eps)**2 / m + m <= 9/2 for m in [1/2, 2] and eps <= 1/2.
            delta = Fraction(6, 2 ** frac)
            bounds.append(exact_h + delta)
            # y (1 + h/2) with y = m**-1/2 (1 + eps) and h = -2 eps - eps**2 + [0, delta): the
            # relative error 3/2 eps**2 + eps**3 / 2 + (1 + eps) delta / 2, and the rounding of
            # y, half an LSB of y > 1/2.
            eps = Fraction(3, 2) * eps ** 2 + eps ** 3 / 2 + (1 + eps) * delta / 2 + \
                Fraction(1, 2 ** frac)
            # y <= 2**1/2 (1 + eps) must stay below 2 (its format, and int64's room).
            top = Fraction(2 ** (frac + 1) - 1, 2 ** frac)
            if 2 * (1 + eps) ** 2 > top ** 2:
                raise ValueError(f"steps[{index}] = {frac} fraction bits leave y a relative "
                                 f"error of up to {float(eps):.3g}: y could leave its format "
                                 f"u{frac + 1}.{frac} (more fraction bits, or a finer table)")
            errors.append(eps)
            exact_h = 2 * eps + eps ** 2
        return tuple(bounds), tuple(errors)

    @property
    def h_bounds(self):
        """``max |h|`` of each step, an exact bound (Fraction).

        The first from every table entry at both ends of its interval (``1 - m y0**2`` is
        linear in ``m``) plus the truncations; each next one from the relative error ``eps``
        of ``y`` that the previous step leaves (:attr:`error_bounds`): ``|h| <= 2 eps +
        eps**2`` plus the truncations of ``m``, ``y**2`` and ``m y**2``, below ``6 2**-frac``.
        """
        return self._analysis[0]

    @property
    def error_bounds(self):
        """The relative error of ``y`` to ``m**-1/2`` after the table and after each step: an
        exact bound (Fraction) for every ``m`` in [1/2, 2).

        The table's from each entry at both ends of its interval; each step's, with
        ``y = m**-1/2 (1 + eps)``: ``y (1 + h/2)`` has the relative error ``3/2 eps**2 +
        eps**3 / 2`` plus half the truncation error of ``h`` (:attr:`h_bounds`) and the rounding
        of ``y`` (half an LSB, ``y > 1/2``).
        """
        return self._analysis[1]

    @property
    def error_bound(self):
        """The relative error of the output: ``|y 2**-e sqrt(x) - 1| <= error_bound`` for
        every accepted ``x`` (the last of :attr:`error_bounds`)."""
        return self.error_bounds[-1]

    @property
    def h_bits(self):
        """The signed width of each step's ``h`` code (at the step's fraction bits): what
        its bound needs, sign included."""
        return tuple(math.ceil(bound * 2 ** frac).bit_length() + 1
                     for frac, bound in zip(self.steps, self.h_bounds))

    def multiplications(self, prefix="rsqrt"):
        """The products of the Newton-Raphson steps, as
        :class:`~fxshade.model.config.Multiplication` records: for step ``k``,
        ``{prefix}{k}_square`` (``y**2``), ``{prefix}{k}_m`` (``m y**2``, both truncated to the
        step's bits) and ``{prefix}{k}_h`` (``y |h|``)."""
        from .config import Multiplication
        result = []
        for index, frac in enumerate(self.steps):
            y_width = 1 + self.y_fracs[index]
            result += [Multiplication(f"{prefix}{index}_square", y_width, y_width, square=True),
                       Multiplication(f"{prefix}{index}_m", 1 + frac, 2 + frac),
                       Multiplication(f"{prefix}{index}_h", y_width, self.h_bits[index] - 1)]
        return tuple(result)

    def to_dict(self):
        return {"x": self.x.to_dict(), "x_min": self.x_min, "x_max": self.x_max,
                "table_bits": self.table_bits, "table_frac": self.table_frac,
                "steps": list(self.steps)}

    @classmethod
    def from_dict(cls, data):
        if not isinstance(data, dict):
            raise ValueError(f"an rsqrt configuration must be an object, not {data!r}")
        known = {"x", "x_min", "x_max", "table_bits", "table_frac", "steps"}
        if set(data) - known:
            raise ValueError(f"unknown rsqrt configuration keys: {sorted(set(data) - known)}")
        values = dict(data)
        if "x" in values:
            values["x"] = FixedFormat.from_dict(values["x"], "rsqrt.x")
        if "steps" in values:
            if not isinstance(values["steps"], list):
                raise ValueError(f"rsqrt.steps must be a list, not {values['steps']!r}")
            values["steps"] = tuple(values["steps"])
        return cls(**values)


def _check_x(x_code, config, name):
    try:
        x = check_codes(np.asarray(x_code), config.x, name)
    except TypeError as error:  # floats, NaN, booleans: not codes
        raise ValueError(str(error)) from None
    if x.size and (x.min() < config.x_min_code or x.max() > config.x_max_code):
        bad = x[(x < config.x_min_code) | (x > config.x_max_code)][0]
        raise ValueError(f"{name} must lie in [{config.x_min}, {config.x_max}] (codes "
                         f"{config.x_min_code} to {config.x_max_code}), not code {bad}")
    return x


def reduce(x, config):
    """``(e, m)``: the shift and the reduced ``m`` codes of checked ``x`` codes."""
    frac = config.x.frac_bits
    e = np.full(x.shape, config.shift_min, dtype=np.int64)
    for shift in config.shifts[1:]:
        # 2 x >= 4**shift
        e[2 * x >= (1 << (frac + 2 * shift))] = shift
    m = np.empty_like(x)
    for shift in config.shifts:
        where = e == shift
        left = config.m_frac - frac - 2 * shift
        m[where] = x[where] << left
    return e, m


def rsqrt_steps(m, config):
    """The mantissa codes ``y`` (``config.y_format``) of reduced ``m`` codes."""
    table = np.asarray(config.table, dtype=np.int64)
    index = m >> (config.m_frac + 1 - config.table_bits)
    y = table[index]
    y_frac = config.table_frac
    for frac in config.steps:
        # m y**2, both truncated to the step's bits; y**2 exact first.
        y2 = y * y
        m_t = m >> (config.m_frac - frac) if config.m_frac >= frac else m << (frac - config.m_frac)
        y2_t = y2 >> (2 * y_frac - frac) if 2 * y_frac >= frac else y2 << (frac - 2 * y_frac)
        p = (m_t * y2_t) >> frac
        h = (1 << frac) - p
        # y' = y + y h / 2, rounded to nearest at frac bits: y h has y_frac + frac bits.
        shift = y_frac + 1
        y = ((y << (frac + 1)) + y * h + (1 << (shift - 1))) >> shift
        y_frac = frac
    return y


def rsqrt_evaluate(x_code, config=None):
    """The bit-accurate reciprocal square root: ``(y, e)`` codes with ``rsqrt(x) ~ y 2**-e``.

    Parameters
    ----------
    x_code : array_like of int
        Codes of ``config.x`` within ``[config.x_min, config.x_max]``.
    config : RsqrtConfig, optional

    Returns
    -------
    y : ndarray of int64
        Codes of ``config.y_format``.
    e : ndarray of int64
        The shifts, in ``config.shifts``.

    Raises
    ------
    ValueError
        For a code outside the format or outside the range, or an input not of an integer
        dtype (floats, NaN, booleans), naming ``x_code``.
    """
    config = RsqrtConfig() if config is None else config
    x = _check_x(x_code, config, "x_code").astype(np.int64)
    e, m = reduce(x, config)
    return rsqrt_steps(m, config), e


def rsqrt_reference(x_code, config=None):
    """``x**-1/2`` in float64 for ``x`` codes, for error measurement."""
    config = RsqrtConfig() if config is None else config
    return 1.0 / np.sqrt(np.asarray(x_code, dtype=np.float64) * 2.0 ** -config.x.frac_bits)
