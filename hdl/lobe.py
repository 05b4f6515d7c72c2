"""The lobe unit: ``max(0, 1 - (1 - c) n / g)**g`` as a stream pipeline, bit-exact to the model.

The datapath is the one :class:`~fxshade.model.config.DatapathConfig` documents and
:func:`fxshade.model.evaluate` specifies; every width is read from the configuration.
"""

from amaranth.hdl import Module
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from fxshade.model.config import DatapathConfig
from fxshade.model.fixed import Rounding
from fxshade.model.targets import memory_attributes

from .dsp import build_product, product_latency, square_addend_fits
from .fixed import clamp_unit, narrow, requantize, requantize_difference, shape_of
from .pipe import build_stream
from .stall import stall_latency

__all__ = ["LobeUnit", "latency", "columns", "lobe_datapath"]


def latency(config):
    """Clock edges from the acceptance of a sample to its output, without stalls: the
    :func:`columns`, and with ``pipeline.free_running`` the output FIFO's
    :data:`~fxshade.hdl.stall.CREDIT_LATENCY`."""
    return columns(config) + stall_latency(config.pipeline)


def columns(config):
    """Register columns of :func:`lobe_datapath`.

    One register column after the clamp and after every multiplication with
    ``registers="every"``, or the output register alone with ``"single"``; plus
    ``mul_input_regs + mul_output_regs`` columns around every multiplication, plus the latency
    of the DSP multipliers with ``multiplier="ecp5"``, plus with ``split_adders`` one column
    between the two halves of the subtraction of ``t`` and one before the output rounding
    (and, with ``"ecp5"``, the column each DSP multiplier with an adder tree adds to split its
    last adder: :func:`~fxshade.hdl.dsp.multiplier_latency` with ``split_adders``; a square
    takes :func:`~fxshade.hdl.dsp.square_latency`, one DSP block and fabric rows; and with
    ``split_adders`` a product by a constant takes a column per level of its adder tree, two
    for a level whose chains are cut in halves,
    :func:`~fxshade.hdl.constmul.constant_multiply_latency`).
    The multiplications are those of ``config.multiplications()``.
    """
    pipeline = config.pipeline
    inventory = config.multiplications()
    count = len(inventory)
    columns = 1 + count if pipeline.registers == "every" else 1
    columns += (pipeline.mul_input_regs + pipeline.mul_output_regs) * count
    columns += sum(product_latency(mul, pipeline) for mul in inventory)
    return columns + 2 * int(pipeline.split_adders)


class LobeUnit(wiring.Component):
    """The specular-lobe unit, a global-stall pipeline with valid/ready streams.

    Stages, each a column of registers that all update when the pipeline is not stalled:

    * the clamp of ``cos`` to [0, 1] and ``d = 1 - c``;
    * the multiplication ``m = d * n``, then ``t = max(0, 1 - m / g)`` re-quantized (with
      ``split_adders``, the subtraction's low half and both candidates of its high half in
      one column, the choice between them by the low half's carry and the clamp in the next);
    * ``k`` squarings, each re-quantized;
    * if normalization is enabled, the multiplications by ``n + A`` and by the constant
      ``1/B``;
    * the output re-quantization, in a column of its own with ``split_adders``.

    With ``config.pipeline.registers == "every"``, a register column follows the clamp and every
    multiplication with its re-quantization (the last one is the output register); with
    ``"single"``, the output register is the only one. ``mul_input_regs`` and
    ``mul_output_regs`` add columns before and after each multiplication, including the
    constant ones (``d * n_const``, ``* 1/B``, ``* (n_const + A)``), which are built from
    shifts and adds. With ``config.pipeline.multiplier == "ecp5"`` the multiplications of two
    variables are :class:`~fxshade.hdl.dsp.Multiplier` blocks of MULT18X18D with their own
    registers, the squares one block and fabric rows (:class:`~fxshade.hdl.dsp.Squarer`; with
    ``split_adders``, the last adder of each cut in two registered halves), and the
    rest of the column waits alongside. There is no division.

    The pipeline stalls as a whole while the output holds a sample that is not accepted; it
    takes and gives one sample per clock otherwise. A sample accepted on a clock edge leaves
    ``latency`` unstalled clock edges later. Only the valid bits are reset: after a reset, no
    stale sample is presented. With ``config.pipeline.registered_stall`` the stall is a
    register: every clock enable and ``input.ready`` come from one flip-flop, and a one-entry
    skid buffer at the output (:mod:`fxshade.hdl.stall`) takes the sample the pipeline moves
    on the edge where the output is refused; the latency (the output straight from the last
    column while the buffer is empty) and the throughput are the same.

    Parameters
    ----------
    config : DatapathConfig, optional
        Defaults to ``DatapathConfig()``.
    behavioural_dsp : bool
        With ``config.pipeline.multiplier == "ecp5"``: build the DSP multipliers' register
        structure from Amaranth arithmetic instead of MULT18X18D instances, for simulation.

    Attributes
    ----------
    config : DatapathConfig
    latency : int
        Clock edges from the acceptance of a sample to its presentation on ``output``, without
        stalls.

    Members
    -------
    input : ``In(stream.Signature(StructLayout({"cos": ..., "n": ...})))``
        The cosine (codes of ``config.cos``) and the exponent (codes of ``config.n``). Without
        ``"n"`` when the configuration fixes ``n_const``.
    output : ``Out(stream.Signature(unsigned(config.out.fmt.word_bits)))``
        The lobe value, codes of ``config.out.fmt``; equal to
        ``fxshade.model.evaluate(cos, n, config)``.
    """

    def __init__(self, config=None, *, behavioural_dsp=False):
        if config is None:
            config = DatapathConfig()
        elif not isinstance(config, DatapathConfig):
            raise TypeError(f"config must be a DatapathConfig, not {type(config).__name__}")
        self._config = config
        self._behavioural_dsp = bool(behavioural_dsp)
        fields = {"cos": shape_of(config.cos)}
        if config.n_const is None:
            fields["n"] = shape_of(config.n)
        super().__init__({
            "input": In(stream.Signature(data.StructLayout(fields))),
            "output": Out(stream.Signature(shape_of(config.out.fmt))),
        })

    @property
    def config(self):
        return self._config

    @property
    def multiplications(self):
        """How many multiplications the datapath has (constant ones included): those of
        ``config.multiplications()``."""
        return len(self._config.multiplications())

    @property
    def latency(self):
        return latency(self._config)

    def elaborate(self, platform):
        m = Module()
        config = self._config

        def datapath(pipe):
            return lobe_datapath(m, pipe, config, cos=self.input.payload.cos,
                                 n=self.input.payload.n if config.n_const is None else None,
                                 behavioural_dsp=self._behavioural_dsp)
        pipe = build_stream(m, datapath, registered_stall=config.pipeline.registered_stall,
                            free_running=config.pipeline.free_running,
                            memory_attrs=memory_attributes(config.pipeline.multiplier, "ram"),
                            in_valid=self.input.valid, in_ready=self.input.ready,
                            out_valid=self.output.valid, out_ready=self.output.ready,
                            out_payload=self.output.payload)
        assert pipe.columns == columns(config), (pipe.columns, columns(config))
        return m


def lobe_datapath(m, pipe, config, *, cos, n, behavioural_dsp=False, prefix=""):
    """Build the lobe's datapath on ``pipe`` (:class:`~fxshade.hdl.pipe.Pipe`) and return its
    output register (codes of ``config.out.fmt``).

    ``cos`` and ``n`` are the input values (``n`` None with ``n_const``); the columns are those
    :class:`LobeUnit` documents, :func:`latency` of them. ``prefix`` starts the names of the
    multipliers (submodules of ``m``) and of the registers, for several lobes in one module.
    """
    pipeline = config.pipeline
    every = pipeline.registers == "every"

    def enable():
        return pipe.enable

    def register(values, name):
        return pipe.register(values, f"{prefix}{name}")

    # The multiplications, in datapath order, as the configuration lists them: each one is
    # built as its record says (two variables, or a variable by the record's constant).
    inventory = list(config.multiplications())

    def multiply(values, name, product, key, addend=0):
        # `product(values, times)` -> the live values after the multiplication `name`,
        # whose result is `key`; `times(a, b)` multiplies two variables, `times(a)` a
        # variable by the constant of the record.
        spec = inventory.pop(0)
        assert spec.name == name, (spec.name, name)
        for index in range(pipeline.mul_input_regs):
            values = register(values, f"{name}_in{index}")
        dsp_latency = 0

        def times(a, b=None):
            nonlocal dsp_latency
            value, dsp_latency = build_product(m, spec, a, b, mapping=pipeline.multiplier,
                                               enable=enable(), behavioural=behavioural_dsp,
                                               split_adders=pipeline.split_adders,
                                               addend=addend, name=f"{prefix}{name}")
            return value
        values = product(dict(values), times)
        if dsp_latency:
            # The other live values and the valid bit wait alongside the DSP's registers.
            result = values.pop(key)
            for index in range(dsp_latency):
                values = register(values, f"{name}_dsp{index}")
            values[key] = result
        for index in range(pipeline.mul_output_regs):
            values = register(values, f"{name}_out{index}")
        return values

    n_const = config.n_const
    live = {} if n_const is not None else {"n": n}

    # c = clamp(cos, 0, 1); d = 1 - c, exact.
    live["d"] = narrow(config.cos.one - clamp_unit(cos, config.cos),
                       config.d_format.word_bits)
    if every:
        live = register(live, "clamp")

    # m = d * n, exact.
    def multiply_n(values, times):
        d = values.pop("d")
        product = times(d, values["n"]) if n_const is None else times(d)
        values["m"] = narrow(product, config.m_format.word_bits)
        return values
    live = multiply(live, "mul_n", multiply_n, "m")

    # t = max(0, 1 - m / g) re-quantized, reading m's code at t_full's fraction bits (that
    # is m / g): one subtraction from 1.0 (plus t's rounding increment) and a sign clamp.
    def register_difference(difference):
        # With split_adders, the subtraction's carry chain is cut in two columns (a carry
        # select), the second with the sign clamp, whose fan-out is the width of t.
        nonlocal live
        live = register({**live, "difference": difference}, "t_sub")
        return live.pop("difference")
    live["s"] = requantize_difference(m, config.t_full_format.one, live.pop("m"),
                                      config.t_full_format.frac_bits, config.t.fmt,
                                      config.t.rounding, name="t",
                                      stage=register_difference if pipeline.split_adders
                                      else None)
    if not config.normalization.enabled:
        live.pop("n", None)
    elif n_const is None:
        # n + A, exact, carried alongside the squarings to the normalization.
        n = live.pop("n")
        live["factor"] = narrow(n + config.a_code, config.factor_format.word_bits)

    # k squarings, each re-quantized.
    for index, stage in enumerate(config.squares):
        if every:
            live = register(live, "t" if index == 0 else f"square{index - 1}")

        # A rounding's half LSB is added by the squarer where its rows take it, which leaves
        # the re-quantization a truncation: no carry chain between two squarers.
        full = config.square_product_format(index)
        shift = full.frac_bits - stage.fmt.frac_bits
        half = 1 << (shift - 1) if shift > 0 and \
            Rounding.parse(stage.rounding) is Rounding.NEAREST else 0
        spec = inventory[0]
        if not (spec.square and square_addend_fits(spec.a_width, pipeline.multiplier,
                                                   pipeline.split_adders, half)):
            half = 0

        def square(values, times, index=index):
            x = values.pop("s")
            values["square_full"] = narrow(times(x, x), full.word_bits)
            return values
        live = multiply(live, f"mul_square{index}", square, "square_full", addend=half)
        live["s"] = requantize(m, live.pop("square_full"), full.frac_bits, stage.fmt,
                               Rounding.TRUNCATE if half else stage.rounding,
                               name=f"square{index}")
    frac = config.squares[-1].fmt.frac_bits

    # Optional normalization y (n + A) (1/B), exact until the output rounding.
    norm = config.normalization
    if norm.enabled:
        if every:
            live = register(live, f"square{config.squarings - 1}")

        def multiply_factor(values, times):
            y = values.pop("s")
            values["y_factor"] = times(y, values.pop("factor")) if n_const is None \
                else times(y)
            return values
        live = multiply(live, "mul_factor", multiply_factor, "y_factor")
        if every:
            live = register(live, "factor")

        def multiply_recip(values, times):
            y_recip = times(values.pop("y_factor"))
            values["s"] = narrow(y_recip, config.y_full_format.word_bits)
            return values
        live = multiply(live, "mul_recip", multiply_recip, "s")
        frac = config.y_full_format.frac_bits

    if pipeline.split_adders:
        # The output rounding's carry chain gets a column of its own.
        live = register(live, "y_full")
    y = requantize(m, live.pop("s"), frac, config.out.fmt, config.out.rounding, name="y")
    assert not live, f"values left over in the datapath: {sorted(live)}"
    assert not inventory, f"multiplications not built: {inventory}"
    live = register({"y": y}, "out")
    return live["y"]

