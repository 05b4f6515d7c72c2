"""The datapath configuration: one object that drives the model, the RTL and the reports.

Every width of the datapath is either a field of :class:`DatapathConfig` or a property derived
from its fields here, once. The RTL, the Verilog sidecar and the reports read them from here.
"""

import enum
import json
import math
from dataclasses import dataclass, field, fields, replace
from fractions import Fraction

from .fixed import FixedFormat, Rounding, MAX_CODE_BITS
from .targets import MULTIPLIER_MAPPINGS

__all__ = ["Stage", "NormKind", "Normalization", "Pipeline", "Multiplication", "DatapathConfig",
           "INT64_BITS"]


#: Intermediates up to this many bits (sign excluded, rounding increment included) are
#: computed in ``int64``; wider ones by exact Python integers.
INT64_BITS = 63


@dataclass(frozen=True)
class Stage:
    """The format of a re-quantized intermediate and the rounding that produces it."""
    fmt: FixedFormat
    rounding: Rounding = Rounding.NEAREST

    def __post_init__(self):
        if not isinstance(self.fmt, FixedFormat):
            raise TypeError(f"Stage.fmt must be a FixedFormat, not {self.fmt!r}")
        object.__setattr__(self, "rounding", Rounding.parse(self.rounding, "Stage.rounding"))

    def to_dict(self):
        return {**self.fmt.to_dict(), "rounding": self.rounding.value}

    @classmethod
    def from_dict(cls, data, name):
        if not isinstance(data, dict) or "rounding" not in data:
            raise ValueError(f"{name} must be an object with the keys signed, word_bits, "
                             f"frac_bits and rounding, not {data!r}")
        fmt = {key: value for key, value in data.items() if key != "rounding"}
        return cls(FixedFormat.from_dict(fmt, name), Rounding.parse(data["rounding"],
                                                                    f"{name}.rounding"))


class NormKind(enum.Enum):
    """Which energy normalization factor ``(n + A) / B`` multiplies the lobe."""
    NONE = "none"
    SEED = "seed"      #: (n + 6) / 24.55, the seed paper's factor
    BLINN = "blinn"    #: (n + 8) / (8 pi), Blinn-Phong's usual factor
    #: (n + 7) / 25.82: R <= 1 at every n in [1, 1000] and incidence, by the minimax fit of
    #: :func:`fxshade.model.energy.fit_normalization` (integer A)
    CORRECTED = "corrected"
    CUSTOM = "custom"  #: (n + A) / B with user-given A and B


_PRESETS = {NormKind.NONE: (0.0, 1.0), NormKind.SEED: (6.0, 24.55),
            NormKind.BLINN: (8.0, 8 * math.pi), NormKind.CORRECTED: (7.0, 25.82)}


@dataclass(frozen=True)
class Normalization:
    """An energy normalization factor ``K(n) = (n + A) / B``, evaluated without a division.

    The hardware multiplies by ``n + A`` and then by the constant ``1/B``, rounded to nearest
    with ``recip_frac_bits`` fraction bits; the product is exact until the output rounding.

    Parameters
    ----------
    kind : NormKind or str
        ``none``, ``seed``, ``blinn``, ``corrected`` or ``custom``. For the presets, ``a`` and
        ``b`` are filled in and must not be given otherwise.
    a : float
        A; must be a multiple of the LSB of the n format (checked by the configuration).
    b : float
        B > 0.
    recip_frac_bits : int
        Fraction bits of the constant ``1/B``; 1 to 64.
    """
    kind: NormKind = NormKind.NONE
    a: float = None
    b: float = None
    recip_frac_bits: int = 32

    def __post_init__(self):
        try:
            kind = NormKind(self.kind.value if isinstance(self.kind, NormKind) else self.kind)
        except ValueError:
            allowed = ", ".join(repr(k.value) for k in NormKind)
            raise ValueError(f"normalization.kind must be one of {allowed}, "
                             f"not {self.kind!r}") from None
        object.__setattr__(self, "kind", kind)
        if kind is NormKind.CUSTOM:
            if self.a is None or self.b is None:
                raise ValueError("normalization 'custom' needs both a and b")
        else:
            preset_a, preset_b = _PRESETS[kind]
            for name, value, preset in (("a", self.a, preset_a), ("b", self.b, preset_b)):
                if value is not None and float(value) != preset:
                    raise ValueError(f"normalization.{name} is fixed at {preset} for kind "
                                     f"{kind.value!r}; use kind 'custom' for another value")
            object.__setattr__(self, "a", preset_a)
            object.__setattr__(self, "b", preset_b)
        for name in ("a", "b"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value):
                raise ValueError(f"normalization.{name} must be a finite number, not {value!r}")
            object.__setattr__(self, name, float(value))
        if self.a < 0:
            raise ValueError(f"normalization.a must be >= 0, not {self.a}")
        if self.b <= 0:
            raise ValueError(f"normalization.b must be > 0, not {self.b}")
        if isinstance(self.recip_frac_bits, bool) or not isinstance(self.recip_frac_bits, int) \
                or not 1 <= self.recip_frac_bits <= 64:
            raise ValueError(f"normalization.recip_frac_bits must be an int in [1, 64], "
                             f"not {self.recip_frac_bits!r}")
        if self.enabled and self.recip_code == 0:
            least = math.ceil(math.log2(self.b)) - 1
            raise ValueError(f"normalization.recip_frac_bits must be at least {least} for "
                             f"B = {self.b:g}: with {self.recip_frac_bits}, 1/B rounds to 0")

    @property
    def enabled(self):
        return self.kind is not NormKind.NONE

    @property
    def recip_code(self):
        """The constant ``1/B`` as a code with ``recip_frac_bits`` fraction bits (nearest)."""
        return math.floor(Fraction(2 ** self.recip_frac_bits) / Fraction(self.b)
                          + Fraction(1, 2))

    def factor(self, n):
        """The exact real factor ``(n + A) / B`` (float), for references."""
        return (n + self.a) / self.b

    def to_dict(self):
        return {"kind": self.kind.value, "a": self.a, "b": self.b,
                "recip_frac_bits": self.recip_frac_bits}

    @classmethod
    def from_dict(cls, data):
        if not isinstance(data, dict) or not set(data) <= {"kind", "a", "b", "recip_frac_bits"}:
            raise ValueError(f"normalization must be an object with keys among kind, a, b and "
                             f"recip_frac_bits, not {data!r}")
        kind = data.get("kind", "none")
        custom = kind == "custom"
        return cls(kind=kind, a=data.get("a") if custom else None,
                   b=data.get("b") if custom else None,
                   recip_frac_bits=data.get("recip_frac_bits", 32))


@dataclass(frozen=True)
class Pipeline:
    """Register placement of the RTL. The model's outputs do not depend on it.

    Parameters
    ----------
    registers : str
        ``"single"``: one register stage at the output; ``"every"``: a register after every
        multiplier (and after the input clamp).
    mul_input_regs, mul_output_regs : int
        Extra register stages before and after each multiplier, for Fmax; 0 to 4 each.
    multiplier : str
        How the multiplications of two variables (``d * n``, the squarings, ``y * (n + A)``)
        are built: ``"generic"``, ``a * b`` that synthesis maps as it likes; ``"ecp5"``,
        MULT18X18D blocks with their internal registers (:class:`fxshade.hdl.dsp.Multiplier`),
        whose latency adds to the unit's; ``"ice40"`` or ``"xilinx"``, as generic but every
        square as one product of the target's block width and fabric rows
        (:func:`fxshade.hdl.dsp.rows_square`), so that synthesis infers one SB_MAC16 or
        DSP48E1 per square.
    split_adders : bool
        A register column before the output rounding, so that its carry chain does not share a
        column with the one before it (the rounding of the last squaring, or the products of
        the normalization), and one between the subtraction ``1 - m / g`` and its clamp to
        0: two cycles more. With ``"ecp5"``, each DSP multiplier with an adder tree also
        splits the tree's last adder into two registered halves: one cycle more for each.
    registered_stall : bool
        The clock enable of every register column (and of the DSP multipliers) is a flip-flop,
        and so is the input's ``ready``: nothing downstream of the output's ``ready`` reaches a
        clock enable in the same cycle. A one-entry skid buffer at the output catches the
        sample the pipeline moves on the clock edge where the output is refused. The latency
        and the throughput (one sample per clock) are unchanged; the buffer costs one output
        word of registers and a multiplexer. Off (the default), the pipeline stalls as a whole
        by ``output.valid & ~output.ready``, combinationally.
    free_running : bool
        No clock enable at all: the pipeline moves on every clock, its outputs go into a FIFO
        at the output, and the input's ``ready`` is high while fewer samples are in flight
        and in the FIFO than it holds (credits), so none is ever lost. The stall then reaches
        no register of the datapath: the choice for a deep pipeline, whose clock enable would
        fan out to every flip-flop. The latency is three clocks more (the FIFO's write, the
        read of its banks and its output register); the throughput stays one sample per clock;
        the FIFO costs a power of two above the latency of output words (in LUT RAM, or
        flip-flops on iCE40), a register per bank of 16 of them, and three counters.
        Exclusive with ``registered_stall``.

    The multipliers are ``d * n``, the ``k`` squarings and, with normalization, ``* (n + A)``
    and ``* 1/B`` (:meth:`DatapathConfig.multiplications`); those by constants (``n_const``,
    ``1/B``) are shifts and adds but count alike here. With ``M`` multipliers the latency is
    ``(1 + M if "every" else 1) + (mul_input_regs + mul_output_regs) * M + 2 split_adders``
    cycles, plus the DSP latency of each multiplication of two variables with ``"ecp5"``
    (:func:`fxshade.hdl.lobe.latency`).
    """
    registers: str = "every"
    mul_input_regs: int = 0
    mul_output_regs: int = 0
    multiplier: str = "generic"
    split_adders: bool = False
    registered_stall: bool = False
    free_running: bool = False

    def __post_init__(self):
        if self.registers not in ("single", "every"):
            raise ValueError(f"pipeline.registers must be 'single' or 'every', "
                             f"not {self.registers!r}")
        if self.multiplier not in MULTIPLIER_MAPPINGS:
            allowed = ", ".join(map(repr, MULTIPLIER_MAPPINGS))
            raise ValueError(f"pipeline.multiplier must be one of {allowed}, "
                             f"not {self.multiplier!r}")
        for name in ("mul_input_regs", "mul_output_regs"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or not 0 <= value <= 4:
                raise ValueError(f"pipeline.{name} must be an int in [0, 4], not {value!r}")
        if not isinstance(self.split_adders, bool):
            raise ValueError(f"pipeline.split_adders must be a bool, not {self.split_adders!r}")
        if not isinstance(self.registered_stall, bool):
            raise ValueError(f"pipeline.registered_stall must be a bool, "
                             f"not {self.registered_stall!r}")
        if not isinstance(self.free_running, bool):
            raise ValueError(f"pipeline.free_running must be a bool, not {self.free_running!r}")
        if self.free_running and self.registered_stall:
            raise ValueError("pipeline.free_running and pipeline.registered_stall exclude each "
                             "other: a free-running pipeline has no stall to register")

    def to_dict(self):
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_dict(cls, data):
        if not isinstance(data, dict) or not set(data) <= {f.name for f in fields(cls)}:
            raise ValueError(f"pipeline must be an object with keys among "
                             f"{', '.join(f.name for f in fields(cls))}, not {data!r}")
        return cls(**data)


@dataclass(frozen=True)
class Multiplication:
    """One multiplication of the datapath, as :meth:`DatapathConfig.multiplications` lists them.

    Parameters
    ----------
    name : str
        ``mul_n``, ``mul_square0`` to ``mul_square{k-1}``, ``mul_factor`` or ``mul_recip``: the
        name the RTL gives it.
    a_width : int
        Bits of the variable operand.
    b_width : int
        Bits of the other operand: a variable's width, or the bit length of the constant.
        Either way the exact product has ``a_width + b_width`` bits.
    constant : int or None
        None for a product of two variables (a multiplier, a DSP block on an FPGA); otherwise
        the constant code, which the RTL multiplies by with shifts and adds.
    square : bool
        Whether it multiplies a variable by itself (a squarer: :mod:`fxshade.model.tiling`).
    fabric : bool
        Whether the RTL builds it as gated rows summed in the fabric on every target (a
        product with a narrow operand, such as a colour code): it takes no DSP block.
    """
    name: str
    a_width: int
    b_width: int
    constant: int = None
    square: bool = False
    fabric: bool = False

    @property
    def variable(self):
        """Whether both operands are variables."""
        return self.constant is None

    @property
    def product_width(self):
        """Bits of the exact product."""
        return self.a_width + self.b_width


def _unsigned_holding(max_code, frac_bits):
    """The narrowest unsigned format with ``frac_bits`` that holds codes up to ``max_code``."""
    return FixedFormat(False, max(int(max_code).bit_length(), frac_bits, 1), frac_bits)


def _stage_default(frac):
    return Stage(FixedFormat(False, frac + 1, frac), Rounding.NEAREST)


@dataclass(frozen=True)
class DatapathConfig:
    """Formats, widths and rounding of the lobe datapath ``max(0, 1 - (1 - c) n / g)^g``.

    With ``k = len(squares)`` squarings, ``g = 2**k``; the seed function has ``k = 4``.
    The stages, and the properties here that give the width of each intermediate::

        c    = clamp(cos, 0, 1)                  cos format
        d    = 1 - c                             d_format      exact
        m    = d * n                             m_format      exact (one multiplier)
        t    = max(0, 1 - m / g)                 t_full_format exact (g is a shift)
               -> t.fmt, by t.rounding
        s_i  = s_{i-1}**2   (s_0 = t)            square_product_format(i) exact,
               -> squares[i].fmt, by squares[i].rounding
        y    = s_k [* (n + A) * (1/B)]           y_full_format exact
               -> out.fmt, by out.rounding

    Parameters
    ----------
    cos : FixedFormat
        Input cosine; must hold 1.0. Codes below 0 clamp to 0 and above 1.0 clamp to 1.0.
    n : FixedFormat
        Specular exponent; unsigned, integer or fractional.
    t : Stage
        The base ``t``; unsigned and able to hold 1.0.
    squares : tuple of Stage
        One per squaring, 1 to 6 of them; each unsigned and able to hold 1.0.
    out : Stage
        The output; unsigned and able to hold the largest output.
    normalization : Normalization
    n_const : int or None
        If set, n is this code, fixed at elaboration, and not an input of the RTL.
    pipeline : Pipeline
        Register placement of the RTL.

    Raises
    ------
    ValueError
        For any impossible combination, naming the parameter and its allowed range.
    """
    cos: FixedFormat = FixedFormat(True, 18, 16)
    n: FixedFormat = FixedFormat(False, 10, 0)
    t: Stage = _stage_default(20)
    squares: tuple = (_stage_default(22),) * 4
    out: Stage = _stage_default(16)
    normalization: Normalization = field(default_factory=Normalization)
    n_const: int = None
    pipeline: Pipeline = field(default_factory=Pipeline)

    def __post_init__(self):
        object.__setattr__(self, "squares", tuple(self.squares))
        for name in ("cos", "n"):
            if not isinstance(getattr(self, name), FixedFormat):
                raise TypeError(f"{name} must be a FixedFormat, not {getattr(self, name)!r}")
        for name in ("cos", "n"):
            if getattr(self, name).word_bits > MAX_CODE_BITS - 1:
                raise ValueError(f"{name}.word_bits must lie in [1, {MAX_CODE_BITS - 1}], not "
                                 f"{getattr(self, name).word_bits}")
        if self.cos.int_bits < 1:
            raise ValueError(f"cos must hold 1.0: cos.word_bits must be at least "
                             f"cos.frac_bits + {1 + int(self.cos.signed)} = "
                             f"{self.cos.frac_bits + 1 + int(self.cos.signed)}, "
                             f"not {self.cos.word_bits}")
        if self.n.signed:
            raise ValueError("n.signed must be False: the exponent is never negative")
        if not 1 <= len(self.squares) <= 6:
            raise ValueError(f"squares must have 1 to 6 stages (g = 2 to 64), "
                             f"not {len(self.squares)}")
        stages = [("t", self.t)] + [(f"squares[{i}]", s) for i, s in enumerate(self.squares)]
        for name, stage in stages + [("out", self.out)]:
            if not isinstance(stage, Stage):
                raise TypeError(f"{name} must be a Stage, not {stage!r}")
            if stage.fmt.signed:
                raise ValueError(f"{name}.signed must be False: the value is never negative")
        for name, stage in stages:
            if stage.fmt.frac_bits < 1:
                raise ValueError(f"{name}.frac_bits must be at least 1, not "
                                 f"{stage.fmt.frac_bits}")
            if stage.fmt.int_bits < 1:
                raise ValueError(f"{name} must hold 1.0: {name}.word_bits must be at least "
                                 f"{name}.frac_bits + 1 = {stage.fmt.frac_bits + 1}, "
                                 f"not {stage.fmt.word_bits}")
        if self.out.fmt.word_bits > MAX_CODE_BITS - 1:
            raise ValueError(f"out.word_bits must lie in [1, {MAX_CODE_BITS - 1}], "
                             f"not {self.out.fmt.word_bits}")
        if not isinstance(self.normalization, Normalization):
            raise TypeError(f"normalization must be a Normalization, "
                            f"not {self.normalization!r}")
        if not isinstance(self.pipeline, Pipeline):
            raise TypeError(f"pipeline must be a Pipeline, not {self.pipeline!r}")
        if self.n_const is not None:
            if isinstance(self.n_const, bool) or not isinstance(self.n_const, int) \
                    or not self.n.holds(self.n_const):
                raise ValueError(f"n_const must be an int code in [{self.n.min_code}, "
                                 f"{self.n.max_code}] or None, not {self.n_const!r}")
        if self.normalization.enabled:
            a_scaled = Fraction(self.normalization.a) * (1 << self.n.frac_bits)
            if a_scaled.denominator != 1:
                raise ValueError(f"normalization.a = {self.normalization.a} must be a multiple "
                                 f"of the n LSB 2**-{self.n.frac_bits}")
        max_out = self.max_out_code
        if max_out > self.out.fmt.max_code:
            need = max_out.bit_length()
            raise ValueError(f"out.word_bits must be at least {need} to hold the largest output "
                             f"{max_out * self.out.fmt.lsb:.6g} (code {max_out}), "
                             f"not {self.out.fmt.word_bits}")

    # Derived widths: the only place where they are computed.

    @property
    def squarings(self):
        """k, the number of squarings."""
        return len(self.squares)

    @property
    def exponent(self):
        """g = 2**k, the fixed exponent of the lobe."""
        return 1 << self.squarings

    @property
    def n_max_code(self):
        return self.n.max_code if self.n_const is None else self.n_const

    @property
    def d_format(self):
        """``d = 1 - clamp(c)``, exact: ``cos.frac_bits``, holding 1.0."""
        return FixedFormat(False, self.cos.frac_bits + 1, self.cos.frac_bits)

    @property
    def m_format(self):
        """``m = d * n``, exact."""
        return _unsigned_holding(self.d_format.one * self.n_max_code,
                                 self.cos.frac_bits + self.n.frac_bits)

    @property
    def t_full_format(self):
        """``t = 1 - m / g`` before rounding, exact: the shift by k adds k fraction bits."""
        frac = self.cos.frac_bits + self.n.frac_bits + self.squarings
        return FixedFormat(False, frac + 1, frac)

    def square_input_format(self, i):
        """The format squared by squaring ``i``: t for ``i = 0``, else ``squares[i - 1]``."""
        return self.t.fmt if i == 0 else self.squares[i - 1].fmt

    def square_product_format(self, i):
        """The exact square of stage ``i``'s input; its value lies in [0, 1]."""
        frac = 2 * self.square_input_format(i).frac_bits
        return FixedFormat(False, frac + 1, frac)

    @property
    def factor_format(self):
        """``n + A``, exact, in the n format's fraction bits."""
        return _unsigned_holding(self.n_max_code + self.a_code, self.n.frac_bits)

    @property
    def a_code(self):
        """A as a code of the n format (0 without normalization)."""
        if not self.normalization.enabled:
            return 0
        return int(Fraction(self.normalization.a) * (1 << self.n.frac_bits))

    @property
    def recip_format(self):
        """The constant ``1/B``."""
        norm = self.normalization
        return _unsigned_holding(norm.recip_code, norm.recip_frac_bits)

    @property
    def factor_product_format(self):
        """``s_k * (n + A)``, exact: the first of the two normalization products."""
        last = self.squares[-1].fmt
        return _unsigned_holding(last.one * (self.n_max_code + self.a_code),
                                 last.frac_bits + self.n.frac_bits)

    @property
    def y_full_format(self):
        """The output before its rounding, exact."""
        last = self.squares[-1].fmt
        if not self.normalization.enabled:
            return last
        frac = last.frac_bits + self.n.frac_bits + self.normalization.recip_frac_bits
        max_code = last.one * (self.n_max_code + self.a_code) * self.normalization.recip_code
        return _unsigned_holding(max_code, frac)

    @property
    def max_out_code(self):
        """The largest output code the datapath produces (at c = 1 and the largest n)."""
        full = self.y_full_format
        shift = full.frac_bits - self.out.fmt.frac_bits
        if self.normalization.enabled:
            top = (self.squares[-1].fmt.one * (self.n_max_code + self.a_code)
                   * self.normalization.recip_code)
        else:
            top = self.squares[-1].fmt.one
        if shift <= 0:
            return top << -shift
        if self.out.rounding is Rounding.NEAREST:
            top += 1 << (shift - 1)
        return top >> shift

    def multiplications(self):
        """Every multiplication of the datapath, in order, as :class:`Multiplication` records.

        ``mul_n`` (``d * n``, by the constant ``n_const`` if set), ``mul_square{i}`` for each
        squaring and, with normalization, ``mul_factor`` (``s_k * (n + A)``, by the constant
        ``n_const + A`` if ``n_const`` is set) and ``mul_recip`` (by the constant ``1/B``, whose
        operand is ``mul_factor``'s exact product). This is the one inventory the RTL builds
        from and the sizing search prices.
        """
        d = self.d_format.word_bits
        result = [Multiplication("mul_n", d, self.n.word_bits) if self.n_const is None
                  else Multiplication("mul_n", d, self.n_const.bit_length(), self.n_const)]
        for i in range(self.squarings):
            width = self.square_input_format(i).word_bits
            result.append(Multiplication(f"mul_square{i}", width, width, square=True))
        if self.normalization.enabled:
            last = self.squares[-1].fmt.word_bits
            if self.n_const is None:
                factor = Multiplication("mul_factor", last, self.factor_format.word_bits)
            else:
                code = self.n_const + self.a_code
                factor = Multiplication("mul_factor", last, code.bit_length(), code)
            recip = self.normalization.recip_code
            result += [factor, Multiplication("mul_recip", factor.product_width,
                                              recip.bit_length(), recip)]
        return tuple(result)

    def intermediate_formats(self):
        """Every exact intermediate, in datapath order, as ``{name: FixedFormat}``."""
        formats = {"cos": self.cos, "n": self.n, "d": self.d_format, "m": self.m_format,
                   "t_full": self.t_full_format, "t": self.t.fmt}
        for i, stage in enumerate(self.squares):
            formats[f"square{i}_full"] = self.square_product_format(i)
            formats[f"square{i}"] = stage.fmt
        if self.normalization.enabled:
            formats["factor"] = self.factor_format
            formats["recip"] = self.recip_format
            formats["factor_product"] = self.factor_product_format
            formats["y_full"] = self.y_full_format
        formats["y"] = self.out.fmt
        return formats

    @property
    def max_intermediate_bits(self):
        """Bits of the widest intermediate, with one bit for a rounding increment."""
        return max(fmt.word_bits for fmt in self.intermediate_formats().values()) + 1

    @property
    def fits_int64(self):
        """Whether the model can compute every intermediate in ``int64``."""
        return self.max_intermediate_bits <= INT64_BITS

    # Construction and serialization.

    @classmethod
    def from_widths(cls, *, cos_frac=16, n_bits=10, n_frac=0, t_frac=None, internal_frac=22,
                    rounding="nearest", out_frac=16, out_rounding=None, squarings=4,
                    normalization="none", norm_a=None, norm_b=None, recip_frac_bits=32,
                    n_const=None, pipeline=None):
        """Build a configuration from a few numbers, as the command line does.

        ``t_frac=None`` keeps t exact; the output gets as many integer bits as the
        normalization needs; ``out_rounding`` defaults to ``rounding``.
        """
        for name, value in (("cos_frac", cos_frac), ("n_bits", n_bits), ("n_frac", n_frac),
                            ("internal_frac", internal_frac), ("out_frac", out_frac),
                            ("squarings", squarings)):
            if isinstance(value, bool) or not isinstance(value, int):
                raise TypeError(f"{name} must be an int, not {value!r}")
        if not 1 <= cos_frac <= MAX_CODE_BITS - 3:
            raise ValueError(f"cos_frac must lie in [1, {MAX_CODE_BITS - 3}], not {cos_frac}")
        rounding = Rounding.parse(rounding)
        out_rounding = rounding if out_rounding is None else Rounding.parse(out_rounding)
        if not 1 <= squarings <= 6:
            raise ValueError(f"squarings must lie in [1, 6], not {squarings}")
        if t_frac is None:
            t_frac = cos_frac + n_frac + squarings
        norm = Normalization(normalization, a=norm_a, b=norm_b, recip_frac_bits=recip_frac_bits)
        if not 0 <= out_frac <= MAX_CODE_BITS - 2:
            raise ValueError(f"out_frac must lie in [0, {MAX_CODE_BITS - 2}], not {out_frac}")
        if not 1 <= n_bits <= MAX_CODE_BITS - 1:
            raise ValueError(f"n_bits must lie in [1, {MAX_CODE_BITS - 1}], not {n_bits}")
        if not 0 <= n_frac <= n_bits:
            raise ValueError(f"n_frac must lie in [0, n_bits={n_bits}], not {n_frac}")
        if not 1 <= internal_frac <= 512:
            raise ValueError(f"internal_frac must lie in [1, 512], not {internal_frac}")
        if not 1 <= t_frac <= 512:
            raise ValueError(f"t_frac must lie in [1, 512], not {t_frac}")
        base = cls(
            cos=FixedFormat(True, cos_frac + 2, cos_frac),
            n=FixedFormat(False, n_bits, n_frac),
            t=Stage(FixedFormat(False, t_frac + 1, t_frac), rounding),
            squares=tuple(Stage(FixedFormat(False, internal_frac + 1, internal_frac), rounding)
                          for _ in range(squarings)),
            out=Stage(FixedFormat(False, MAX_CODE_BITS - 1, out_frac), out_rounding),
            normalization=norm, n_const=n_const, pipeline=pipeline or Pipeline())
        needed = max(base.max_out_code.bit_length(), out_frac + 1)
        return replace(base, out=Stage(FixedFormat(False, needed, out_frac), out_rounding))

    def replace(self, **changes):
        """A copy with some fields changed, validated again."""
        return replace(self, **changes)

    def summary(self):
        """The configuration in one line of words, for reports and logs.

        For example ``cos s18.16 / n u10.0 / out u17.16, internal 22 bits nearest, exact t,
        no normalization`` for the default. The formats print as ``s``/``u``, word bits,
        ``.``, fraction bits. Squarings are named when there are not 4, per-squaring widths
        and roundings when they differ, the output's rounding when it differs from the
        squarings', and the RTL's register placement and multiplier mapping when they are
        not the defaults (they do not change the outputs). :meth:`to_dict` has every field.
        """
        n = f"n {self.n}" if self.n_const is None else \
            f"n {self.n} fixed at {self.n_const * self.n.lsb:g}"
        widths = [stage.fmt.frac_bits for stage in self.squares]
        roundings = [stage.rounding.value for stage in self.squares]
        width = (f"{widths[0]}" if len(set(widths)) == 1 else "/".join(map(str, widths)))
        rounding = (roundings[0] if len(set(roundings)) == 1 else "/".join(roundings))
        out = f"out {self.out.fmt}"
        if len(set(roundings)) > 1 or self.out.rounding.value != roundings[0]:
            out += f" {self.out.rounding.value}"
        parts = [f"cos {self.cos} / {n} / {out}"]
        if self.squarings != 4:
            parts.append(f"{self.squarings} squarings (g = {self.exponent})")
        parts.append(f"internal {width} bits {rounding}")
        parts.append("exact t" if self.t.fmt == self.t_full_format else
                     f"t {self.t.fmt.frac_bits} bits {self.t.rounding.value}")
        norm = self.normalization
        if norm.kind is NormKind.NONE:
            parts.append("no normalization")
        elif norm.kind is NormKind.CUSTOM:
            parts.append(f"normalization (n + {norm.a:g})/{norm.b:g}")
        else:
            parts.append(f"{norm.kind.value} normalization (n + {norm.a:g})/{norm.b:.4g}")
        pipe, default = self.pipeline, Pipeline()
        rtl = []
        if pipe.multiplier != default.multiplier:
            rtl.append(f"{pipe.multiplier} multipliers")
        if pipe.registers != default.registers:
            rtl.append("one output register" if pipe.registers == "single" else
                       "a register after every multiplier")
        for name, where in (("mul_input_regs", "before"), ("mul_output_regs", "after")):
            if getattr(pipe, name):
                rtl.append(f"+{getattr(pipe, name)} registers {where} each multiplier")
        if pipe.split_adders:
            rtl.append("split adders")
        if pipe.registered_stall:
            rtl.append("registered stall")
        return ", ".join(parts) + (f"; RTL: {', '.join(rtl)}" if rtl else "")

    def to_dict(self):
        return {
            "cos": self.cos.to_dict(),
            "n": self.n.to_dict(),
            "t": self.t.to_dict(),
            "squares": [stage.to_dict() for stage in self.squares],
            "out": self.out.to_dict(),
            "normalization": self.normalization.to_dict(),
            "n_const": self.n_const,
            "pipeline": self.pipeline.to_dict(),
        }

    @classmethod
    def from_dict(cls, data):
        """Inverse of :meth:`to_dict`. Missing keys take their defaults; unknown keys raise."""
        known = {f.name for f in fields(cls)}
        if not isinstance(data, dict):
            raise ValueError(f"a configuration must be a JSON object, not {type(data).__name__}")
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"unknown configuration keys {sorted(unknown)}; "
                             f"allowed: {sorted(known)}")
        kwargs = {}
        if "cos" in data:
            kwargs["cos"] = FixedFormat.from_dict(data["cos"], "cos")
        if "n" in data:
            kwargs["n"] = FixedFormat.from_dict(data["n"], "n")
        if "t" in data:
            kwargs["t"] = Stage.from_dict(data["t"], "t")
        if "squares" in data:
            if not isinstance(data["squares"], list):
                raise ValueError("squares must be a list of stage objects")
            kwargs["squares"] = tuple(Stage.from_dict(s, f"squares[{i}]")
                                      for i, s in enumerate(data["squares"]))
        if "out" in data:
            kwargs["out"] = Stage.from_dict(data["out"], "out")
        if "normalization" in data:
            kwargs["normalization"] = Normalization.from_dict(data["normalization"])
        if "n_const" in data:
            kwargs["n_const"] = data["n_const"]
        if "pipeline" in data:
            kwargs["pipeline"] = Pipeline.from_dict(data["pipeline"])
        return cls(**kwargs)

    def to_json(self):
        """Deterministic JSON text (sorted keys, two-space indent, trailing newline)."""
        return json.dumps(self.to_dict(), indent=2, sort_keys=True) + "\n"

    @classmethod
    def from_json(cls, text):
        try:
            data = json.loads(text)
        except json.JSONDecodeError as error:
            raise ValueError(f"configuration is not valid JSON: {error}") from None
        return cls.from_dict(data)

    @classmethod
    def load(cls, path):
        with open(path, encoding="utf-8") as file:
            return cls.from_json(file.read())

    def save(self, path):
        with open(path, "w", encoding="utf-8") as file:
            file.write(self.to_json())
