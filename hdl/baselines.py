"""RTL of the baselines the lobe unit is compared with, bit-exact to :mod:`fxshade.model.baselines`.

* :class:`SchlickUnit`: Schlick's ``c / (n - n c + c)`` with a :class:`PipelinedDivider`,
  a restoring divider with one stage per quotient bit that takes one sample per clock.
* :class:`PowUnit`: the exact ``c**n`` for integer ``n`` by square and multiply, one stage
  per exponent bit.

Lyon's lobe with g = 8 or g = 32 is :class:`~fxshade.hdl.lobe.LobeUnit` built from
``DatapathConfig.from_widths(squarings=3)`` (or 5): no RTL of its own.

Both units have the lobe unit's interface: an ``input`` stream whose payload has the fields
``cos`` and ``n``, an ``output`` stream whose payload is the output code, a global-stall
pipeline (every register updates while the output is not stalled; with ``registered_stall``,
while a flip-flop says so, with a skid buffer at the output) that takes and gives one sample
per clock, and reset valid bits only. Their multipliers are
:class:`~fxshade.hdl.dsp.Multiplier` components, so that the DSP mapping that speeds up the
lobe unit applies to them as well.
"""

from amaranth.hdl import Cat, Module, Mux, Signal, signed, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from fxshade.model.baselines import PowConfig, SchlickConfig

from .dsp import Multiplier, MULTIPLIER_TARGETS, multiplier_latency
from .fixed import clamp_unit, name_unused, narrow, requantize, shape_of
from .stall import registered_enable, skid_output

__all__ = ["PipelinedDivider", "SchlickUnit", "PowUnit", "schlick_latency", "pow_latency"]


def _check_target(target, behavioural):
    if target not in MULTIPLIER_TARGETS:
        raise ValueError(f"target must be one of {', '.join(map(repr, MULTIPLIER_TARGETS))}, "
                         f"not {target!r}")
    if behavioural and target == "generic":
        raise ValueError("behavioural applies to the ecp5 target only")


class _Columns:
    """The register columns of a global-stall pipeline, counted as they are built."""

    def __init__(self, m, en, target, behavioural):
        self.m = m
        self.en = en
        self.target = target
        self.behavioural = behavioural
        self.count = 0

    def register(self, values, name):
        """One column: a register for each value, all updating while ``en``."""
        registered = {}
        for key, value in values.items():
            reg = Signal(value.shape(), name=f"{name}_{key}", reset_less=True)
            with self.m.If(self.en):
                self.m.d.sync += reg.eq(value)
            registered[key] = reg
        self.count += 1
        return registered

    def multiplier(self, a, b, name):
        """A :class:`Multiplier` of ``a`` and ``b``, enabled with the pipeline."""
        kwargs = {"behavioural": True} if self.behavioural else {}
        multiplier = Multiplier(len(a), len(b), target=self.target, **kwargs)
        self.m.submodules[name] = multiplier
        self.m.d.comb += [multiplier.en.eq(self.en), multiplier.a.eq(a), multiplier.b.eq(b)]
        return multiplier

    def multiply(self, values, a, b, name):
        """``a * b`` through a :class:`Multiplier`; ``values`` are delayed by its latency.

        Returns ``(values, product)``, both ``latency`` columns later.
        """
        multiplier = self.multiplier(a, b, name)
        for index in range(multiplier.latency):
            values = self.register(values, f"{name}_d{index}")
        return values, multiplier.p


def schlick_latency(config, target="generic"):
    """Clock edges from acceptance to presentation of :class:`SchlickUnit`, without stalls:
    the clamp, the multiplier ``n d`` (its latency on ``target``), the denominator, one column
    per quotient bit and the output rounding."""
    mul = multiplier_latency(config.cos.frac_bits + 1, config.n.word_bits, target)
    return 3 + mul + config.quotient_bits


def _pow_stage_has_multiplier(config, bit):
    return bit >= 1 or bit < config.stages - 1


def pow_latency(config, target="generic"):
    """Clock edges from acceptance to presentation of :class:`PowUnit`, without stalls: the
    clamp, one column plus the multiplier latency per exponent bit, the output rounding."""
    width = config.internal.fmt.word_bits
    mul = multiplier_latency(width, width, target)
    return 2 + sum(1 + (mul if _pow_stage_has_multiplier(config, bit) else 0)
                   for bit in range(config.stages))


def _stall_logic(m, unit):
    """The pipeline's clock enable ``en``. The global stall: ``en`` is high while the output is
    not holding a refused sample, combinationally; with ``unit.registered_stall``, a register
    that :func:`_output` drives (:mod:`fxshade.hdl.stall`)."""
    if unit.registered_stall:
        return registered_enable()
    en = Signal()
    m.d.comb += [
        en.eq(~(unit.output.valid & ~unit.output.ready)),
        unit.input.ready.eq(en),
    ]
    return en


def _output(m, unit, en, valid, payload):
    """The output stream from the last column's ``valid`` and ``payload``: directly with the
    global stall, through a one-entry skid buffer with a registered one."""
    if unit.registered_stall:
        skid_output(m, en, valid=valid, payload=payload, in_ready=unit.input.ready,
                    out_valid=unit.output.valid, out_ready=unit.output.ready,
                    out_payload=unit.output.payload)
    else:
        m.d.comb += [
            unit.output.valid.eq(valid),
            unit.output.payload.eq(payload),
        ]


def _valid_chain(m, en, valid, latency):
    """``valid`` delayed by ``latency`` enabled clock edges, through reset registers."""
    for index in range(latency):
        reg = Signal(name=f"valid{index}")
        with m.If(en):
            m.d.sync += reg.eq(valid)
        valid = reg
    return valid


class PipelinedDivider(wiring.Component):
    """Restoring division ``q = floor(num * 2**(quotient_bits - 1) / den)`` for ``num <= den``.

    One register column per quotient bit, most significant first: stage 0 compares ``num``
    with ``den`` (the integer bit); every later stage doubles the partial remainder and
    subtracts ``den`` if it fits. The partial remainder stays below ``den``, so it has
    ``width`` bits and each stage one ``width + 1``-bit trial subtraction. There is no
    division operator: the stages are the division.

    Parameters
    ----------
    width : int
        Bits of ``num`` and ``den``.
    quotient_bits : int
        Bits of ``q``; the number of stages and the latency.

    Members
    -------
    en : ``In(1)``
        Clock enable of every stage.
    num, den : ``In(unsigned(width))``
        Dividend and divisor; the caller guarantees ``0 <= num <= den`` and ``den >= 1``.
    q : ``Out(unsigned(quotient_bits))``
        The quotient, ``quotient_bits`` enabled clock edges after ``num`` and ``den``.
    """

    def __init__(self, width, quotient_bits):
        for name, value in (("width", width), ("quotient_bits", quotient_bits)):
            if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 256:
                raise ValueError(f"{name} must be an int in [1, 256], not {value!r}")
        self._width = width
        self._quotient_bits = quotient_bits
        super().__init__({
            "en": In(1),
            "num": In(unsigned(width)),
            "den": In(unsigned(width)),
            "q": Out(unsigned(quotient_bits)),
        })

    @property
    def latency(self):
        return self._quotient_bits

    def elaborate(self, platform):
        m = Module()
        remainder, den, quotient = self.num, self.den, None
        for stage in range(self._quotient_bits):
            doubled = remainder if stage == 0 else Cat(0, remainder)
            trial = Signal(signed(self._width + 2), name=f"trial{stage}")
            m.d.comb += trial.eq(doubled - den)
            fits = ~trial[-1]
            # The remainder stays below den: the bit above its width is never read, and after
            # the last stage only the sign is.
            last = stage == self._quotient_bits - 1
            name_unused(m, trial[:self._width + 1] if last else trial[self._width],
                        f"trial{stage}_top")
            next_remainder = Signal(unsigned(self._width), name=f"remainder{stage}",
                                    reset_less=True)
            next_den = Signal(unsigned(self._width), name=f"den{stage}", reset_less=True)
            next_quotient = Signal(unsigned(stage + 1), name=f"quotient{stage}",
                                   reset_less=True)
            with m.If(self.en):
                m.d.sync += [
                    # Below den either way, so the top bit of `doubled` is dropped exactly.
                    next_remainder.eq(Mux(fits, trial, doubled)[:self._width]),
                    next_den.eq(den),
                    next_quotient.eq(fits if quotient is None else Cat(fits, quotient)),
                ]
            remainder, den, quotient = next_remainder, next_den, next_quotient
        m.d.comb += self.q.eq(quotient)
        return m


class _BaselineUnit(wiring.Component):
    """What the baseline units share: a configuration of type ``config_type``, a multiplier
    target, and the lobe unit's stream interface at the configuration's formats."""

    config_type = None

    def __new__(cls, config=None, *, target="generic", behavioural=False,
                registered_stall=False, **kwargs):
        # Checked before Amaranth registers the object, so that a refused one does not linger
        # as an unused elaboratable.
        if config is not None and not isinstance(config, cls.config_type):
            raise TypeError(f"config must be a {cls.config_type.__name__}, "
                            f"not {type(config).__name__}")
        _check_target(target, behavioural)
        if not isinstance(registered_stall, bool):
            raise ValueError(f"registered_stall must be a bool, not {registered_stall!r}")
        return super().__new__(cls, **kwargs)

    def __init__(self, config=None, *, target="generic", behavioural=False,
                 registered_stall=False):
        if config is None:
            config = self.config_type()
        self._registered_stall = registered_stall
        self._config = config
        self._target = target
        self._behavioural = behavioural
        super().__init__({
            "input": In(stream.Signature(data.StructLayout({"cos": shape_of(config.cos),
                                                            "n": shape_of(config.n)}))),
            "output": Out(stream.Signature(shape_of(config.out.fmt))),
        })

    @property
    def config(self):
        return self._config

    @property
    def target(self):
        """The multiplier mapping, ``"generic"`` or ``"ecp5"``."""
        return self._target

    @property
    def registered_stall(self):
        """Whether the pipeline's clock enable is a register, with a skid buffer at the output
        (:mod:`fxshade.hdl.stall`), rather than the combinational global stall."""
        return self._registered_stall


class SchlickUnit(_BaselineUnit):
    """Schlick's lobe ``c / (n - n c + c)`` as a stream pipeline, bit-exact to
    :func:`fxshade.model.baselines.schlick_evaluate`.

    Register columns: the clamp and ``d = 1 - c``; the multiplier ``n d`` (its own latency,
    0 for the generic target); the denominator ``n d + c`` (raised to 1 if 0) and the
    numerator; the :class:`PipelinedDivider`, one column per quotient bit; the output rounding.

    Parameters
    ----------
    config : SchlickConfig, optional
    target : str
        The :class:`~fxshade.hdl.dsp.Multiplier` target, ``"generic"`` or ``"ecp5"``.
    behavioural : bool
        With ``target="ecp5"``: simulate the DSP structure instead of instantiating it.
    registered_stall : bool
        The clock enables and ``input.ready`` from a flip-flop, with a one-entry skid buffer at
        the output (:mod:`fxshade.hdl.stall`); same latency and throughput.

    Attributes
    ----------
    latency : int
        Clock edges from acceptance to presentation, without stalls.

    Members
    -------
    input : ``In(stream.Signature(StructLayout({"cos": ..., "n": ...})))``
        Codes of ``config.cos`` and ``config.n``.
    output : ``Out(stream.Signature(unsigned(config.out.fmt.word_bits)))``
        Codes of ``config.out.fmt``.
    """

    config_type = SchlickConfig

    @property
    def latency(self):
        return schlick_latency(self._config, self._target)

    def elaborate(self, platform):
        m = Module()
        config = self._config
        den_bits = config.denominator_format.word_bits
        en = _stall_logic(m, self)
        columns = _Columns(m, en, self._target, self._behavioural)

        c = clamp_unit(self.input.payload.cos, config.cos)
        n = self.input.payload.n
        live = columns.register({"c": c, "d": narrow((config.cos.one - c).as_unsigned(),
                                                    config.cos.frac_bits + 1),
                                 "n": n,
                                 # den = 0 only at c = 0, n = 0, where num = 0: den = 1 there
                                 # gives the model's q = 0. Detected here, off the adder's path.
                                 "zero": (c == 0) & (n == 0)}, "clamp")
        live, product = columns.multiply({"c": live["c"], "zero": live["zero"]}, live["d"],
                                         live["n"], "mul_nd")
        den = narrow((product + (live["c"] << config.n.frac_bits)).as_unsigned(), den_bits)
        live = columns.register({
            "num": narrow((live["c"] << config.n.frac_bits).as_unsigned(), den_bits),
            "den": den | live["zero"],
        }, "den")

        m.submodules.divider = divider = PipelinedDivider(den_bits, config.quotient_bits)
        m.d.comb += [divider.en.eq(en), divider.num.eq(live["num"]),
                     divider.den.eq(live["den"])]
        columns.count += divider.latency
        # The quotient has one bit more than the output with NEAREST: round it half up.
        y = requantize(m, divider.q, config.quotient_bits - 1, config.out.fmt,
                       config.out.rounding, name="y")
        live = columns.register({"y": y}, "out")
        assert columns.count == self.latency, (columns.count, self.latency)

        _output(m, self, en, _valid_chain(m, en, self.input.valid, self.latency), live["y"])
        return m


class PowUnit(_BaselineUnit):
    """The exact ``c**n`` by square and multiply as a stream pipeline, bit-exact to
    :func:`fxshade.model.baselines.pow_evaluate`.

    Register columns: the clamp (``b_0``); then one stage per bit ``i`` of n, each a
    :class:`~fxshade.hdl.dsp.Multiplier` latency plus one column, computing
    ``r_i+1 = bit_i ? r_i b_i : r_i`` (a selection of ``b_0`` or 1 at ``i = 0``) and
    ``b_i+1 = b_i**2`` (except at the last bit), both re-quantized; then the output rounding.

    Parameters
    ----------
    config : PowConfig, optional
    target : str
        The :class:`~fxshade.hdl.dsp.Multiplier` target, ``"generic"`` or ``"ecp5"``.
    behavioural : bool
        With ``target="ecp5"``: simulate the DSP structure instead of instantiating it.
    registered_stall : bool
        The clock enables and ``input.ready`` from a flip-flop, with a one-entry skid buffer at
        the output (:mod:`fxshade.hdl.stall`); same latency and throughput.

    Attributes
    ----------
    latency : int
    multipliers : int
        ``2 (n.word_bits - 1)``.

    Members
    -------
    input : ``In(stream.Signature(StructLayout({"cos": ..., "n": ...})))``
    output : ``Out(stream.Signature(unsigned(config.out.fmt.word_bits)))``
    """

    config_type = PowConfig

    @property
    def multipliers(self):
        return self._config.multipliers

    def _stage_has_multiplier(self, bit):
        return _pow_stage_has_multiplier(self._config, bit)

    @property
    def latency(self):
        return pow_latency(self._config, self._target)

    def elaborate(self, platform):
        m = Module()
        config = self._config
        internal = config.internal
        frac = internal.fmt.frac_bits
        en = _stall_logic(m, self)
        columns = _Columns(m, en, self._target, self._behavioural)

        c = clamp_unit(self.input.payload.cos, config.cos)
        live = columns.register({
            "b": requantize(m, c, config.cos.frac_bits, internal.fmt, internal.rounding,
                            name="b0"),
            "n": self.input.payload.n,
        }, "clamp")
        for bit in range(config.stages):
            square = bit < config.stages - 1
            # b_i is used up in this stage; r and n go on.
            carried = {key: value for key, value in live.items() if key != "b"}
            b = live["b"]
            if bit == 0:
                # r_0 = 1, so r_0 * b_0 = b_0 exactly: a selection, no multiplier.
                carried["r"] = Mux(live["n"][0], b, internal.fmt.one)
                if square:
                    carried, b_square = columns.multiply(carried, b, b, f"mul_square{bit}")
            else:
                if square:
                    # Both multipliers take their operands in this column and have the same
                    # latency: the delay of `carried` serves both.
                    b_square = columns.multiplier(b, b, f"mul_square{bit}").p
                carried, product = columns.multiply(carried, live["r"], b, f"mul_r{bit}")
                r_product = requantize(m, product, 2 * frac, internal.fmt, internal.rounding,
                                       name=f"r_product{bit}")
                carried["r"] = Mux(carried["n"][bit], r_product, carried["r"])
            if square:
                carried["b"] = requantize(m, b_square, 2 * frac, internal.fmt,
                                          internal.rounding, name=f"b{bit + 1}")
            if bit == config.stages - 1:
                carried.pop("n")
            live = columns.register(carried, f"bit{bit}")
        y = requantize(m, live["r"], frac, config.out.fmt, config.out.rounding, name="y")
        live = columns.register({"y": y}, "out")
        assert columns.count == self.latency, (columns.count, self.latency)

        _output(m, self, en, _valid_chain(m, en, self.input.valid, self.latency), live["y"])
        return m
