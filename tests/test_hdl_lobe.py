"""The lobe unit in Amaranth's simulator, bit for bit against ``fxshade.model.evaluate``."""

import gc
import warnings

import numpy as np
import pytest
from amaranth.hdl import ClockDomain, Fragment, Module
from amaranth.sim import Simulator
from hypothesis import assume, given, strategies as st

from fxshade.hdl.constmul import (constant_multiply_latency, csd_digits,
                                  pipelined_constant_multiply)
from fxshade.hdl.lobe import LobeUnit, latency
from fxshade.hdl.units import Lobe
from fxshade.sim.verify.stream import run_stream as drive
from fxshade.model import (DatapathConfig, FixedFormat, Normalization, Pipeline, Stage,
                           evaluate)


def random_config(rng):
    """A random narrow configuration: any rounding, normalization, n_const and pipelining."""
    while True:
        n_bits = int(rng.integers(1, 7))
        n_frac = int(rng.integers(0, min(n_bits, 2) + 1))
        squarings = int(rng.integers(1, 7))
        cos_frac = int(rng.integers(2, 9))
        norm = str(rng.choice(["none", "none", "seed", "blinn", "custom"]))
        widths = dict(
            cos_frac=cos_frac, n_bits=n_bits, n_frac=n_frac,
            t_frac=None if rng.random() < 0.3 else int(rng.integers(1, cos_frac + n_frac
                                                                   + squarings + 3)),
            internal_frac=int(rng.integers(1, 12)),
            rounding=str(rng.choice(["nearest", "truncate"])),
            out_rounding=str(rng.choice(["nearest", "truncate"])),
            out_frac=int(rng.integers(0, 9)), squarings=squarings, normalization=norm,
            recip_frac_bits=int(rng.integers(1, 20)),
            n_const=None if rng.random() < 0.6 else int(rng.integers(0, 1 << n_bits)),
            pipeline=Pipeline(registers=str(rng.choice(["single", "every"])),
                              mul_input_regs=int(rng.choice([0, 0, 1, 2])),
                              mul_output_regs=int(rng.choice([0, 0, 1, 2]))))
        if norm == "custom":
            widths.update(norm_a=float(rng.integers(0, 12)) / (1 << n_frac),
                          norm_b=float(rng.uniform(0.5, 40)))
        try:
            return DatapathConfig.from_widths(**widths)
        except ValueError:
            continue


def random_direct_config(rng):
    """A random narrow configuration built stage by stage: an unsigned or signed cos with extra
    integer bits, and t, squarings and output with their own fraction and word bits."""
    def stage(frac):
        return Stage(FixedFormat(False, frac + 1 + int(rng.integers(0, 3)), frac),
                     str(rng.choice(["nearest", "truncate"])))
    while True:
        cos_frac = int(rng.integers(1, 8))
        signed = bool(rng.random() < 0.7)
        n_bits = int(rng.integers(1, 7))
        try:
            base = DatapathConfig(
                cos=FixedFormat(signed, cos_frac + 1 + int(signed) + int(rng.integers(0, 3)),
                                cos_frac),
                n=FixedFormat(False, n_bits, int(rng.integers(0, min(n_bits, 2) + 1))),
                t=stage(int(rng.integers(1, 12))),
                squares=[stage(int(rng.integers(1, 12))) for _ in range(rng.integers(1, 7))],
                out=Stage(FixedFormat(False, 40, int(rng.integers(0, 9))),
                          str(rng.choice(["nearest", "truncate"]))),
                normalization=Normalization(str(rng.choice(["none", "seed"])),
                                            recip_frac_bits=int(rng.integers(4, 16))),
                n_const=None if rng.random() < 0.7 else int(rng.integers(0, 1 << n_bits)),
                pipeline=Pipeline(str(rng.choice(["single", "every"])),
                                  int(rng.integers(0, 2)), int(rng.integers(0, 2))))
            # The narrowest output that holds every value, plus up to two spare bits.
            width = max(base.max_out_code.bit_length(), base.out.fmt.frac_bits, 1)
            out = Stage(FixedFormat(False, width + int(rng.integers(0, 3)),
                                    base.out.fmt.frac_bits), base.out.rounding)
            return base.replace(out=out)
        except ValueError:
            continue


def small_config(**changes):
    """A narrow configuration, quick in pysim, with ``changes`` to :meth:`from_widths`."""
    widths = dict(cos_frac=6, n_bits=4, internal_frac=8, out_frac=6)
    widths.update(changes)
    return DatapathConfig.from_widths(**widths)


def corner_inputs(config):
    """Every corner: c = 1, c = 0, c < 0, c = -1, the cos extremes, n = 0, n = max, and t
    reaching 0 exactly (m = g n.one at d = g / n), plus their neighbours."""
    one = config.cos.one
    cos = {one, one - 1, 0, 1, -1, -one, config.cos.min_code, config.cos.max_code, one // 2}
    if config.n_const is None:
        n_codes = {code for code in (0, 1, config.n.max_code, config.n.one,
                                     config.n.max_code - 1) if config.n.holds(code)}
    else:
        n_codes = {config.n_const}
    pairs = {(c, n) for c in cos for n in n_codes}
    # t = 0 exactly where d n = g n.one with d in cos LSBs: d = g n.one one / n.
    target = config.exponent * config.n.one * one
    for n in n_codes:
        if n and target % n == 0 and target // n <= one:
            d = target // n
            for c in (one - d - 1, one - d, one - d + 1):
                pairs.add((c, n))
    return sorted((c, n) for c, n in pairs if config.cos.holds(c))


def random_inputs(config, count, rng):
    cos = rng.integers(config.cos.min_code, config.cos.max_code + 1, count)
    if config.n_const is None:
        n = rng.integers(0, config.n.max_code + 1, count)
    else:
        n = np.full(count, config.n_const)
    return list(zip(cos.tolist(), n.tolist()))


def run_stream(config, samples, *, rng, gap_probability=0.0, stall_probability=0.0,
               extra_cycles=None, behavioural_dsp=False):
    """Push ``samples`` through a :class:`LobeUnit` with random input gaps and output stalls,
    by the one stream driver (:func:`fxshade.sim.verify.stream.run_stream`).

    Returns
    -------
    dict
        ``"outputs"``: the output codes in order; ``"accepted"`` / ``"delivered"``: the clock
        cycles of each input and output transfer; ``"stalls"``: the cycles with a stalled
        output; ``"unit"``: the unit.
    """
    unit = Lobe(config)
    inputs = {"cos": [c for c, _ in samples]}
    if config.n_const is None:
        inputs["n"] = [n for _, n in samples]
    record = drive(unit, inputs, seed=int(rng.integers(1 << 31)), gaps=gap_probability,
                   backpressure=stall_probability, behavioural_dsp=behavioural_dsp,
                   max_cycles=extra_cycles)
    assert record.protocol_errors == []
    return {"outputs": record.outputs.tolist(), "accepted": record.accepted,
            "delivered": record.delivered, "stalls": record.stalls, "unit": unit}


def check_stream(config, samples, record):
    """Every sample once, in order, bit-exact; each delayed by the latency plus the stalls."""
    accepted = len(record["accepted"])
    assert accepted == len(samples)
    cos = np.array([c for c, _ in samples], dtype=np.int64)
    n = np.array([n for _, n in samples], dtype=np.int64)
    expected = evaluate(cos, n if config.n_const is None else None, config).tolist()
    assert record["outputs"] == expected
    latency = record["unit"].latency
    stalls = np.array(record["stalls"])
    for accept, deliver in zip(record["accepted"], record["delivered"]):
        stalled = int(((stalls > accept) & (stalls < deliver)).sum())
        assert deliver - accept == latency + stalled


@pytest.mark.parametrize("registers", ["single", "every"])
def test_corners_back_to_back(registers):
    config = small_config(pipeline=Pipeline(registers=registers))
    samples = corner_inputs(config)
    record = run_stream(config, samples, rng=np.random.default_rng(1))
    check_stream(config, samples, record)
    # Back to back: one sample per clock, the first after exactly the latency.
    assert record["accepted"] == list(range(len(samples)))
    assert record["delivered"][0] == record["unit"].latency


SPREAD = {
    "default-narrow": {},
    "single": dict(pipeline=Pipeline(registers="single")),
    "mul-regs": dict(pipeline=Pipeline(registers="every", mul_input_regs=1, mul_output_regs=2)),
    "single-mul-regs": dict(pipeline=Pipeline(registers="single", mul_input_regs=2)),
    "truncate": dict(rounding="truncate"),
    "mixed-rounding": dict(rounding="truncate", out_rounding="nearest"),
    "exact-t": dict(t_frac=None),
    "narrow-t": dict(t_frac=4),
    "fractional-n": dict(n_bits=6, n_frac=2),
    "n-const": dict(n_const=11),
    "n-const-zero": dict(n_const=0),
    "n-const-max": dict(n_const=15),
    "seed-norm": dict(normalization="seed", recip_frac_bits=12),
    "blinn-norm-n-const": dict(normalization="blinn", n_const=9),
    "custom-norm-fractional-n": dict(normalization="custom", norm_a=1.5, norm_b=7.0, n_bits=5,
                                     n_frac=1),
    "norm-mul-regs": dict(normalization="seed", pipeline=Pipeline("every", 1, 1)),
    "split-adders": dict(pipeline=Pipeline(split_adders=True)),
    "single-split-adders": dict(pipeline=Pipeline("single", split_adders=True)),
    "norm-split-adders": dict(normalization="seed", pipeline=Pipeline(split_adders=True)),
    "k1": dict(squarings=1),
    "k2": dict(squarings=2),
    "k3": dict(squarings=3),
    "k5": dict(squarings=5),
    "k6": dict(squarings=6, n_bits=7),
    "wide-internal": dict(internal_frac=14, out_frac=10),
}


@pytest.mark.parametrize("name", sorted(SPREAD))
def test_spread_with_backpressure(name):
    config = small_config(**SPREAD[name])
    rng = np.random.default_rng(sum(map(ord, name)))
    samples = corner_inputs(config) + random_inputs(config, 60, rng)
    record = run_stream(config, samples, rng=rng, gap_probability=0.3, stall_probability=0.3)
    check_stream(config, samples, record)


@pytest.mark.parametrize("name", ["default-narrow", "single-mul-regs", "n-const",
                                  "seed-norm", "k6", "split-adders", "norm-split-adders"])
def test_ecp5_multipliers_with_backpressure(name):
    """MULT18X18D multipliers (their behavioural model) keep the unit bit-exact; their
    latency adds to the unit's."""
    changes = dict(SPREAD[name])
    pipeline = changes.pop("pipeline", Pipeline())
    config = small_config(pipeline=Pipeline(pipeline.registers, pipeline.mul_input_regs,
                                            pipeline.mul_output_regs, "ecp5",
                                            pipeline.split_adders), **changes)
    rng = np.random.default_rng(sum(map(ord, name)) + 1)
    samples = corner_inputs(config) + random_inputs(config, 60, rng)
    record = run_stream(config, samples, rng=rng, gap_probability=0.3, stall_probability=0.3,
                        behavioural_dsp=True)
    check_stream(config, samples, record)


@pytest.mark.parametrize("seed", range(16))
def test_random_configs_with_backpressure(seed):
    rng = np.random.default_rng(1000 + seed)
    config = random_config(rng)
    samples = corner_inputs(config) + random_inputs(config, 100, rng)
    record = run_stream(config, samples, rng=rng, gap_probability=float(rng.uniform(0, 0.6)),
                        stall_probability=float(rng.uniform(0, 0.6)))
    check_stream(config, samples, record)


@pytest.mark.parametrize("seed", range(8))
def test_random_stagewise_configs_with_backpressure(seed):
    rng = np.random.default_rng(2000 + seed)
    config = random_direct_config(rng)
    samples = corner_inputs(config) + random_inputs(config, 80, rng)
    record = run_stream(config, samples, rng=rng, gap_probability=0.3, stall_probability=0.3)
    check_stream(config, samples, record)


@pytest.mark.parametrize("stalled", [False, True])
def test_reset_mid_stream_leaves_no_stale_valid(stalled):
    config = small_config(pipeline=Pipeline("every", mul_output_regs=1))
    unit = LobeUnit(config)
    m = Module()
    m.domains.sync = domain = ClockDomain("sync")
    m.submodules.unit = unit
    sim = Simulator(m)
    sim.add_clock(1e-6, domain="sync")
    rng = np.random.default_rng(5)
    before = random_inputs(config, 2 * unit.latency, rng)
    after = random_inputs(config, 20, rng)
    seen = []

    async def testbench(ctx):
        # Fill the pipeline; then, with samples in flight (held by a stalled output or not),
        # reset for one clock.
        for cos, n in before:
            ctx.set(unit.input.valid, 1)
            ctx.set(unit.input.payload, {"cos": cos, "n": n})
            ctx.set(unit.output.ready, 0 if stalled else 1)
            await ctx.tick()
        ctx.set(unit.input.valid, 0)
        assert ctx.get(unit.output.valid)
        ctx.set(domain.rst, 1)
        await ctx.tick()
        ctx.set(domain.rst, 0)
        ctx.set(unit.output.ready, 1)
        for _ in range(unit.latency + 3):
            assert not ctx.get(unit.output.valid)
            await ctx.tick()
        # The unit works normally after the reset: every new sample, and no old one.
        for index in range(len(after) + unit.latency + 2):
            if index < len(after):
                cos, n = after[index]
                ctx.set(unit.input.valid, 1)
                ctx.set(unit.input.payload, {"cos": cos, "n": n})
            else:
                ctx.set(unit.input.valid, 0)
            if ctx.get(unit.output.valid):
                seen.append(ctx.get(unit.output.payload))
            await ctx.tick()

    sim.add_testbench(testbench)
    sim.run()
    cos, n = np.array(after).T
    assert seen == evaluate(cos, n, config).tolist()


@pytest.mark.parametrize("pipeline, squarings, norm, expected", [
    (Pipeline("single"), 4, "none", 1),
    (Pipeline("every"), 4, "none", 6),
    (Pipeline("every"), 4, "seed", 8),
    (Pipeline("every", 1, 1), 4, "none", 16),
    (Pipeline("single", 1, 0), 4, "seed", 8),
    (Pipeline("every"), 1, "none", 3),
    (Pipeline("every", 0, 2), 6, "blinn", 28),
    # ECP5: 4 cycles per MULT18X18D product plus a registered adder level per doubling of
    # the 18-bit tiles: d * n is 17 x 10 bits (1 tile); each square of k = 4 is 21 or 23 bits,
    # one block and 3 or 5 fabric rows, plus one column that adds the two (5 cycles); with
    # k = 1, t is 18 bits (1 tile).
    (Pipeline("every", multiplier="ecp5"), 4, "none", 6 + 4 + 4 * 5),
    (Pipeline("single", multiplier="ecp5"), 1, "none", 1 + 4 + 4),
])
def test_declared_latency(pipeline, squarings, norm, expected):
    config = DatapathConfig.from_widths(squarings=squarings, normalization=norm,
                                        pipeline=pipeline)
    assert latency(config) == expected
    unit = LobeUnit(config)
    assert unit.latency == expected
    Fragment.get(unit, None)  # elaboration checks its register count against the latency


def test_default_config_back_to_back():
    """The full-width default configuration, briefly: the widths of the real unit."""
    config = DatapathConfig()
    samples = corner_inputs(config) + random_inputs(config, 40, np.random.default_rng(3))
    record = run_stream(config, samples, rng=np.random.default_rng(4), stall_probability=0.2)
    check_stream(config, samples, record)


@st.composite
def configs(draw):
    """Any configuration the model accepts, wide ones included (elaboration only)."""
    n_bits = draw(st.integers(1, 16))
    squarings = draw(st.integers(1, 6))
    norm = draw(st.sampled_from(["none", "seed", "blinn", "custom"]))
    n_frac = draw(st.integers(0, min(n_bits, 4)))
    widths = dict(
        cos_frac=draw(st.integers(1, 24)), n_bits=n_bits, n_frac=n_frac,
        t_frac=draw(st.one_of(st.none(), st.integers(1, 40))),
        internal_frac=draw(st.integers(1, 40)),
        rounding=draw(st.sampled_from(["nearest", "truncate"])),
        out_rounding=draw(st.sampled_from(["nearest", "truncate"])),
        out_frac=draw(st.integers(0, 24)), squarings=squarings, normalization=norm,
        recip_frac_bits=draw(st.integers(1, 40)),
        n_const=draw(st.one_of(st.none(), st.integers(0, (1 << n_bits) - 1))),
        pipeline=Pipeline(draw(st.sampled_from(["single", "every"])),
                          draw(st.integers(0, 4)), draw(st.integers(0, 4)),
                          draw(st.sampled_from(["generic", "ecp5"]))))
    if norm == "custom":
        widths.update(norm_a=draw(st.integers(0, 64)) / (1 << n_frac),
                      norm_b=draw(st.floats(0.01, 1000)))
    try:
        return DatapathConfig.from_widths(**widths)
    except ValueError:
        assume(False)


@given(configs())
def test_every_accepted_config_elaborates(config):
    unit = LobeUnit(config)
    Fragment.get(unit, None)
    assert len(unit.output.payload) == config.out.fmt.word_bits
    assert len(unit.input.payload.cos) == config.cos.word_bits
    assert hasattr(unit.input.payload, "n") == (config.n_const is None)


def test_csd_digits():
    for constant in list(range(300)) + [2 ** 32 - 1, 0x1_4D2F_0E3B, 175_000_000]:
        digits = csd_digits(constant)
        assert sum(sign << shift for shift, sign in digits) == constant
        shifts = [shift for shift, _ in digits]
        assert all(b - a >= 2 for a, b in zip(shifts, shifts[1:]))
    with pytest.raises(ValueError, match="constant"):
        csd_digits(-1)


@pytest.mark.parametrize("constant", [0, 1, 3, 7, 0b1011011101, 12345, 32897, 65535, 99991,
                                      174947751])
@pytest.mark.parametrize("width", [1, 5, 23, 32])
def test_pipelined_constant_multiply_is_exact(constant, width):
    """Every product exact, at the declared latency, for operands with the top bit set too (a
    term sign-extended from it would be negative), constants of one to 18 set bits, widths
    narrower than the shifts, and levels whose chains are cut in halves."""
    from amaranth.hdl import C, Signal

    m = Module()
    value = Signal(width)
    toggle = Signal()
    m.d.sync += toggle.eq(~toggle)  # a clock domain even for a constant of one digit
    product = pipelined_constant_multiply(m, value, constant, enable=C(1, 1), name="k")
    latency = constant_multiply_latency(constant, width)
    rng = np.random.default_rng(constant + width)
    values = [0, (1 << width) - 1, 1 << (width - 1)] + list(rng.integers(0, 1 << width, 40))
    got = []

    async def testbench(ctx):
        for code in values + [0] * latency:
            ctx.set(value, int(code))
            got.append(ctx.get(product))
            await ctx.tick()

    sim = Simulator(m)
    sim.add_clock(1e-6)
    sim.add_testbench(testbench)
    sim.run()
    assert got[latency:] == [int(code) * constant for code in values]


def test_rejects_other_configs():
    with warnings.catch_warnings():
        # The half-built unit is collected unused; that is expected here.
        warnings.simplefilter("ignore")
        with pytest.raises(TypeError, match="config must be a DatapathConfig"):
            LobeUnit({"cos": 1})
        gc.collect()


@pytest.mark.parametrize("name", ["split-adders", "single-split-adders", "norm-split-adders"])
def test_split_adders_adds_two_columns(name):
    """``split_adders`` costs exactly two cycles, which the declared latency counts."""
    config = small_config(**SPREAD[name])
    plain = config.replace(pipeline=Pipeline(**{**config.pipeline.to_dict(),
                                                "split_adders": False}))
    # Two columns, and with a constant product (1/B) a column per level of its adder tree.
    constants = sum(constant_multiply_latency(mul.constant, mul.a_width)
                    for mul in config.multiplications() if not mul.variable)
    assert latency(config) == latency(plain) + 2 + constants
    samples = corner_inputs(config)
    record = run_stream(config, samples, rng=np.random.default_rng(7))
    check_stream(config, samples, record)
    assert record["delivered"][0] == latency(config)


@pytest.mark.parametrize("name", ["split-adders", "single-split-adders", "norm-split-adders"])
def test_split_adders_verilator_lint_wall_is_clean(name):
    from fxshade.hdl.export import verilog_text
    from fxshade.sim.tools.verilator import lint
    returncode, messages = lint(verilog_text(small_config(**SPREAD[name])))
    assert returncode == 0, messages
    assert "%Warning" not in messages, messages


def test_split_adders_must_be_a_bool():
    with pytest.raises(ValueError, match="pipeline.split_adders must be a bool"):
        Pipeline(split_adders=1)
    assert Pipeline.from_dict(Pipeline(split_adders=True).to_dict()).split_adders is True


def rtlil_multipliers(unit):
    """``(A_WIDTH, B_WIDTH)`` of every ``$mul`` cell of ``unit``'s RTLIL, sorted."""
    from amaranth.back import rtlil
    widths = []
    cell = None
    for line in rtlil.convert(unit, emit_src=False).splitlines():
        words = line.split()
        if words[:2] == ["cell", "$mul"]:
            cell = {}
        elif cell is not None and words[:1] == ["parameter"]:
            cell[words[1]] = int(words[2])
        elif cell is not None and words[:1] == ["end"]:
            widths.append((cell["\\A_WIDTH"], cell["\\B_WIDTH"]))
            cell = None
    return sorted(widths)


@pytest.mark.parametrize("kwargs", [
    {}, {"normalization": "seed"}, {"normalization": "seed", "n_const": 64},
    {"n_const": 77, "squarings": 3}, {"normalization": "blinn", "n_bits": 8, "n_frac": 2},
], ids=["default", "seed-runtime-n", "seed-n_const", "n_const", "blinn-frac-n"])
def test_multiplications_are_the_rtl_multipliers(kwargs):
    from fxshade.model.sizing import cost, multipliers
    config = DatapathConfig.from_widths(**kwargs)
    inventory = config.multiplications()
    variable = [(m.a_width, m.b_width) for m in inventory if m.variable]
    unit = LobeUnit(config)
    # Constant multiplications are shifts and adds: only the variable ones are $mul cells,
    # at the inventory's widths (the elaboration also asserts every operand width).
    assert rtlil_multipliers(unit) == sorted(variable)
    assert unit.multiplications == len(inventory)
    # The sizing search prices exactly these.
    assert multipliers(config) == variable
    assert cost(config)[0] == sum(a + b for a, b in variable)


def registered(changes):
    """``changes`` to :func:`small_config` with the pipeline's ``registered_stall`` on."""
    changes = dict(changes)
    pipeline = changes.pop("pipeline", Pipeline())
    return dict(changes, pipeline=Pipeline(**{**pipeline.to_dict(), "registered_stall": True}))


#: Gaps and backpressure: full rate, balanced, and an output that is mostly refused.
STALL_PATTERNS = [(0.0, 0.0), (0.5, 0.5), (0.1, 0.9)]


def check_registered_stall(unit, inputs, gaps, backpressure, *, seed=0, behavioural_dsp=False,
                           component=None):
    """Stream ``inputs`` through ``unit`` (a registered stall) and check the contract: every
    sample once, in order, bit-exact; every latency the declared one; a refused output holds;
    at full rate one sample per clock."""
    record = drive(unit, inputs, seed=seed, gaps=gaps, backpressure=backpressure,
                   behavioural_dsp=behavioural_dsp, component=component)
    count = len(inputs["cos"])
    assert record.protocol_errors == []
    np.testing.assert_array_equal(record.outputs, unit.evaluate(inputs)["y"])
    assert record.latencies == [unit.latency] * count
    if gaps == backpressure == 0:
        assert record.accepted == list(range(count))
        assert record.delivered == list(range(unit.latency, unit.latency + count))
    else:
        assert record.stalls, "the backpressure must have stalled the output"
        # The output was refused on edges where the pipeline took a sample: the case that
        # only a registered stall has, and the one the skid buffer is for.
        assert set(record.stalls) & set(record.accepted)
    return record


REGISTERED_SPREAD = ["default-narrow", "single", "mul-regs", "single-mul-regs", "n-const",
                     "seed-norm", "blinn-norm-n-const", "split-adders", "k1", "k6"]


@pytest.mark.parametrize("gaps, backpressure", STALL_PATTERNS)
@pytest.mark.parametrize("name", REGISTERED_SPREAD)
def test_registered_stall_keeps_the_stream_contract(name, gaps, backpressure):
    config = small_config(**registered(SPREAD[name]))
    unit = Lobe(config)
    assert unit.latency == latency(small_config(**SPREAD[name]))
    rng = np.random.default_rng(sum(map(ord, name)) + 3)
    samples = corner_inputs(config) + random_inputs(config, 150, rng)
    inputs = {"cos": [c for c, _ in samples]}
    if config.n_const is None:
        inputs["n"] = [n for _, n in samples]
    check_registered_stall(unit, inputs, gaps, backpressure, seed=int(rng.integers(1 << 31)))


@pytest.mark.parametrize("gaps, backpressure", STALL_PATTERNS)
@pytest.mark.parametrize("name", ["default-narrow", "single-mul-regs", "seed-norm",
                                  "norm-split-adders"])
def test_registered_stall_with_ecp5_multipliers(name, gaps, backpressure):
    """The DSP multipliers' clock enables are the registered one too (behavioural MULT18X18D)."""
    changes = registered(SPREAD[name])
    changes["pipeline"] = Pipeline(**{**changes["pipeline"].to_dict(), "multiplier": "ecp5"})
    unit = Lobe(small_config(**changes))
    check_registered_stall(unit, unit.random_inputs(150, seed=4), gaps, backpressure, seed=9,
                           behavioural_dsp=True)


def test_registered_stall_catches_the_broken_skid_buffers(monkeypatch):
    """The checks fail for a registered enable without the buffer, and for a buffer that is
    never loaded: the contract is the buffer's doing, and these tests see it."""
    # The lobe's stream shell is hdl/pipe.py's, which calls the buffer.
    import fxshade.hdl.pipe as pipe_module
    from amaranth.hdl import Mux, Signal

    def no_buffer(m, en, *, valid, payload, in_ready, out_valid, out_ready, out_payload):
        m.d.sync += en.eq(~(valid & ~out_ready))
        m.d.comb += [in_ready.eq(en), out_valid.eq(valid), out_payload.eq(payload)]

    def stale_buffer(m, en, *, valid, payload, in_ready, out_valid, out_ready, out_payload):
        skid = Signal(payload.shape(), reset_less=True)
        with m.If(~en):
            m.d.sync += skid.eq(payload)
        m.d.sync += en.eq(out_ready | (en & ~valid))
        m.d.comb += [in_ready.eq(en), out_valid.eq(valid | ~en),
                     out_payload.eq(Mux(en, payload, skid))]

    unit = Lobe(small_config(**registered({})))
    inputs = unit.random_inputs(120, seed=2)
    for broken in (no_buffer, stale_buffer):
        monkeypatch.setattr(pipe_module, "skid_output", broken)
        with pytest.raises(AssertionError):
            check_registered_stall(unit, inputs, 0.3, 0.5, seed=1)
    monkeypatch.undo()
    check_registered_stall(unit, inputs, 0.3, 0.5, seed=1)


@pytest.mark.parametrize("stalled", [False, True])
def test_registered_stall_reset_mid_stream_leaves_no_stale_valid(stalled):
    """A reset while the skid buffer is full (or not) presents nothing stale afterwards."""
    config = small_config(**registered({"pipeline": Pipeline("every", mul_output_regs=1)}))
    unit = LobeUnit(config)
    rng = np.random.default_rng(6)
    before = random_inputs(config, 2 * unit.latency, rng)
    after = random_inputs(config, 20, rng)
    seen = []
    m = Module()
    m.domains.sync = domain = ClockDomain("sync")
    m.submodules.unit = unit
    sim = Simulator(m)
    sim.add_clock(1e-6, domain="sync")

    async def testbench(ctx):
        ctx.set(unit.output.ready, int(not stalled))
        for c, n in before:
            ctx.set(unit.input.valid, 1)
            ctx.set(unit.input.payload, {"cos": c, "n": n})
            await ctx.tick()
        if stalled:
            # The buffer holds a sample and the pipeline is full behind it.
            assert ctx.get(unit.output.valid) and not ctx.get(unit.input.ready)
        ctx.set(unit.input.valid, 0)
        ctx.set(domain.rst, 1)
        await ctx.tick()
        ctx.set(domain.rst, 0)
        ctx.set(unit.output.ready, 1)
        assert ctx.get(unit.input.ready) and not ctx.get(unit.output.valid)
        for c, n in after:
            ctx.set(unit.input.valid, 1)
            ctx.set(unit.input.payload, {"cos": c, "n": n})
            if ctx.get(unit.output.valid):
                seen.append(ctx.get(unit.output.payload))
            await ctx.tick()
        ctx.set(unit.input.valid, 0)
        for _ in range(unit.latency + 2):
            if ctx.get(unit.output.valid):
                seen.append(ctx.get(unit.output.payload))
            await ctx.tick()

    sim.add_testbench(testbench)
    sim.run()
    cos = np.array([c for c, _ in after])
    n = np.array([n for _, n in after])
    assert seen == evaluate(cos, n, config).tolist()


def test_long_carry_chains_take_two_columns():
    """A level whose chain is longer than CHAIN_BITS takes a column more: 174947751 has 18 set
    bits (five levels), and the sums of a 32-bit value's halves are cut in two; its products
    stay exact (test_pipelined_constant_multiply_is_exact, width 32)."""
    from fxshade.hdl.constmul import CHAIN_BITS

    assert bin(174947751).count("1") == 18
    assert constant_multiply_latency(174947751, 32) == 5 + 1
    assert constant_multiply_latency(32897, 16) == 2  # chains of 17 bits: none is cut
    assert 32 + 28 - 14 > CHAIN_BITS


def test_squarers_add_the_rounding_half_with_split_adders():
    """With the ECP5 squarers' sliced rows (``split_adders``), each squaring's half LSB is
    added by the squarer, so no rounding adder sits between two squarers; without, the
    re-quantization rounds."""
    from amaranth.back import rtlil
    split = rtlil.convert(LobeUnit(DatapathConfig(
        pipeline=Pipeline(multiplier="ecp5", split_adders=True))))
    plain = rtlil.convert(LobeUnit(DatapathConfig(pipeline=Pipeline(multiplier="ecp5"))))
    for index in range(4):
        assert f"square{index}_rounded" not in split
        assert f"square{index}_rounded" in plain
