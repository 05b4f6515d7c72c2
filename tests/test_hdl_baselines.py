"""The baseline units and the DSP multiplier in Amaranth's simulator, bit for bit against the
models, under random input gaps and output backpressure."""

import random

import numpy as np
import pytest
from amaranth.hdl import ClockDomain, Elaboratable, Module
from amaranth.sim import Simulator

from fxshade.hdl.baselines import PipelinedDivider, PowUnit, SchlickUnit, schlick_latency
from fxshade.hdl.export import verilog
from fxshade.hdl.units import Lobe, Pow, Schlick
from fxshade.sim.verify.stream import run_stream
from fxshade.hdl.lobe import LobeUnit
from fxshade.model import DatapathConfig, FixedFormat, Rounding, Stage, evaluate
from fxshade.model.baselines import PowConfig, SchlickConfig, pow_evaluate, schlick_evaluate


def schlick_small(rounding="nearest", n_frac=1):
    return SchlickConfig(cos=FixedFormat(True, 8, 6), n=FixedFormat(False, 4, n_frac),
                         out=Stage(FixedFormat(False, 7, 6), Rounding.parse(rounding)))


def pow_small(rounding="nearest", n_bits=4):
    return PowConfig(cos=FixedFormat(True, 8, 6), n=FixedFormat(False, n_bits, 0),
                     internal=Stage(FixedFormat(False, 10, 9), Rounding.parse(rounding)),
                     out=Stage(FixedFormat(False, 7, 6), Rounding.parse(rounding)))


def corners(cos_fmt, n_fmt):
    cos = {cos_fmt.one, cos_fmt.one - 1, 0, 1, -1, -cos_fmt.one, cos_fmt.min_code,
           cos_fmt.max_code}
    n = {0, 1, n_fmt.max_code, n_fmt.one}
    return sorted((c, k) for c in cos for k in n if cos_fmt.holds(c) and n_fmt.holds(k))


def stream_run(component, samples, seed=0, gaps=0.3, stalls=0.3):
    """Drive ``samples`` through the component with random gaps and backpressure (the one
    stream driver, :func:`fxshade.sim.verify.stream.run_stream`).

    Returns the outputs in order and, per output, the unstalled edges between the acceptance
    and the presentation of its sample.
    """
    if isinstance(component, SchlickUnit):
        unit = Schlick(component.config, multiplier=component.target,
                       registered_stall=component.registered_stall)
    elif isinstance(component, PowUnit):
        unit = Pow(component.config, multiplier=component.target,
                   registered_stall=component.registered_stall)
    else:
        unit = Lobe(component.config)
    inputs = {"cos": [c for c, _ in samples], "n": [k for _, k in samples]}
    record = run_stream(unit, inputs, seed=seed, gaps=gaps, backpressure=stalls,
                        component=component)
    assert record.protocol_errors == []
    return record.outputs.tolist(), record.latencies


def check_unit(unit, evaluate_fn, config, samples, seed=0):
    outputs, latencies = stream_run(unit, samples, seed=seed)
    cos = np.array([c for c, _ in samples])
    n = np.array([k for _, k in samples])
    assert outputs == evaluate_fn(cos, n, config).tolist()
    assert set(latencies) == {unit.latency}


@pytest.mark.parametrize("rounding", ["nearest", "truncate"])
@pytest.mark.parametrize("n_frac", [0, 2])
def test_schlick_unit_bit_exact(rounding, n_frac):
    config = schlick_small(rounding, n_frac)
    rng = random.Random(1)
    samples = corners(config.cos, config.n) + [
        (rng.randint(config.cos.min_code, config.cos.max_code),
         rng.randint(0, config.n.max_code)) for _ in range(120)]
    check_unit(SchlickUnit(config), schlick_evaluate, config, samples)


@pytest.mark.parametrize("rounding", ["nearest", "truncate"])
@pytest.mark.parametrize("n_bits", [1, 2, 5])
def test_pow_unit_bit_exact(rounding, n_bits):
    config = pow_small(rounding, n_bits)
    rng = random.Random(2)
    samples = corners(config.cos, config.n) + [
        (rng.randint(config.cos.min_code, config.cos.max_code),
         rng.randint(0, config.n.max_code)) for _ in range(120)]
    check_unit(PowUnit(config), pow_evaluate, config, samples)


@pytest.mark.parametrize("unit_class,evaluate_fn,config", [
    (SchlickUnit, schlick_evaluate,
     SchlickConfig(cos=FixedFormat(True, 20, 18), n=FixedFormat(False, 3, 0),
                   out=Stage(FixedFormat(False, 5, 4)))),
    (PowUnit, pow_evaluate,
     PowConfig(cos=FixedFormat(True, 8, 6), n=FixedFormat(False, 3, 0),
               internal=Stage(FixedFormat(False, 20, 19)), out=Stage(FixedFormat(False, 7, 6)))),
])
def test_units_with_ecp5_multiplier_structure(unit_class, evaluate_fn, config):
    # Operands wider than 18 bits: several limb products and an adder tree.
    unit = unit_class(config, target="ecp5", behavioural=True)
    rng = random.Random(3)
    samples = corners(config.cos, config.n) + [
        (rng.randint(config.cos.min_code, config.cos.max_code),
         rng.randint(0, config.n.max_code)) for _ in range(60)]
    check_unit(unit, evaluate_fn, config, samples)


@pytest.mark.parametrize("squarings", [3, 5])
def test_lyon_is_the_lobe_unit_with_other_squarings(squarings):
    config = DatapathConfig.from_widths(cos_frac=6, n_bits=4, internal_frac=8, out_frac=6,
                                        squarings=squarings)
    unit = LobeUnit(config)
    rng = random.Random(squarings)
    samples = corners(config.cos, config.n) + [
        (rng.randint(config.cos.min_code, config.cos.max_code), rng.randint(0, 15))
        for _ in range(60)]
    outputs, latencies = stream_run(unit, samples)
    cos = np.array([c for c, _ in samples])
    n = np.array([k for _, k in samples])
    assert outputs == evaluate(cos, n, config).tolist()
    assert set(latencies) == {unit.latency}


class _Resettable(Elaboratable):
    """A unit in an explicit sync domain, whose reset the testbench drives."""

    def __init__(self, unit):
        self.unit = unit
        self.domain = ClockDomain("sync")

    def elaborate(self, platform):
        m = Module()
        m.domains.sync = self.domain
        m.submodules.unit = self.unit
        return m


@pytest.mark.parametrize("make", [lambda: SchlickUnit(schlick_small()),
                                  lambda: PowUnit(pow_small())])
def test_reset_mid_stream(make):
    unit = make()
    top = _Resettable(unit)
    sim = Simulator(top)
    sim.add_clock(1e-6)
    valid_after_reset = []

    async def testbench(ctx):
        ctx.set(unit.output.ready, 1)
        for code in range(unit.latency // 2 + 2):
            ctx.set(unit.input.valid, 1)
            ctx.set(unit.input.payload.cos, code)
            await ctx.tick()
        ctx.set(unit.input.valid, 0)
        ctx.set(top.domain.rst, 1)
        await ctx.tick()
        ctx.set(top.domain.rst, 0)
        for _ in range(unit.latency + 3):
            valid_after_reset.append(ctx.get(unit.output.valid))
            await ctx.tick()

    sim.add_testbench(testbench)
    sim.run()
    assert not any(valid_after_reset)


def test_divider_stages():
    divider = PipelinedDivider(6, 5)
    sim = Simulator(divider)
    sim.add_clock(1e-6)
    pairs = [(num, den) for den in range(1, 64, 5) for num in range(0, den + 1, 3)]
    got = []

    async def testbench(ctx):
        ctx.set(divider.en, 1)
        for index in range(len(pairs) + divider.latency):
            if index < len(pairs):
                ctx.set(divider.num, pairs[index][0])
                ctx.set(divider.den, pairs[index][1])
            if index >= divider.latency:
                got.append(ctx.get(divider.q))
            await ctx.tick()

    sim.add_testbench(testbench)
    sim.run()
    assert got == [(num << 4) // den for num, den in pairs]


def test_baseline_verilog_export():
    text, sidecar = verilog(Schlick(schlick_small()), "schlick")
    assert "module schlick(" in text and "divider" in text
    assert sidecar["kind"] == "schlick" and sidecar["options"] == {"multiplier": "generic",
                                                                   "registered_stall": False}
    assert sidecar["latency_cycles"] == Schlick(schlick_small()).latency == \
        schlick_latency(schlick_small())
    assert sidecar["ports"]["out_y"]["width"] == 7
    assert SchlickConfig.from_dict(sidecar["config"]) == schlick_small()
    assert "/work" not in text and "src" not in text
    with pytest.raises(ValueError, match="name"):
        verilog(Pow(pow_small()), "1bad")


def _pipeline_has_multiplier_option():
    from dataclasses import fields
    from fxshade.model import Pipeline
    return any(f.name == "multiplier" for f in fields(Pipeline))


@pytest.mark.skipif(not _pipeline_has_multiplier_option(),
                    reason="the lobe unit has no DSP multiplier option")
@pytest.mark.parametrize("widths", [
    dict(cos_frac=6, n_bits=4, internal_frac=8, out_frac=6),
    dict(cos_frac=6, n_bits=4, internal_frac=20, out_frac=6, normalization="seed"),
    dict(cos_frac=16, n_bits=10, internal_frac=22, out_frac=16),
])
@pytest.mark.parametrize("registers", ["every", "single"])
def test_lobe_unit_with_ecp5_multipliers(widths, registers):
    from fxshade.hdl.lobe import latency
    from fxshade.model import Pipeline
    config = DatapathConfig.from_widths(**widths, pipeline=Pipeline(registers=registers,
                                                                   multiplier="ecp5"))
    generic = config.replace(pipeline=Pipeline(registers=registers))
    unit = LobeUnit(config, behavioural_dsp=True)
    assert unit.latency == latency(config) > latency(generic)
    rng = random.Random(7)
    samples = corners(config.cos, config.n) + [
        (rng.randint(config.cos.min_code, config.cos.max_code),
         rng.randint(0, config.n.max_code)) for _ in range(60)]
    outputs, latencies = stream_run(unit, samples)
    cos = np.array([c for c, _ in samples])
    n = np.array([k for _, k in samples])
    assert outputs == evaluate(cos, n, config).tolist()
    assert set(latencies) == {unit.latency}


@pytest.mark.skipif(not _pipeline_has_multiplier_option(),
                    reason="the lobe unit has no DSP multiplier option")
def test_lobe_verilog_instantiates_mult18x18d_with_registers():
    from fxshade.hdl.export import verilog as lobe_verilog
    from fxshade.model import Pipeline
    config = DatapathConfig.from_widths(t_frac=17, internal_frac=17,
                                        pipeline=Pipeline(multiplier="ecp5"))
    text, sidecar = lobe_verilog(config, "lobe_dsp")
    assert text.count("MULT18X18D ") == 5
    for register in ("REG_INPUTA_CLK", "REG_INPUTB_CLK", "REG_PIPELINE_CLK", "REG_OUTPUT_CLK"):
        assert f'.{register}("CLK0")' in text
    assert sidecar["latency_cycles"] == Lobe(config).latency
    generic, _ = lobe_verilog(config.replace(pipeline=Pipeline()), "lobe")
    assert "MULT18X18D" not in generic


WIDE_SCHLICK = SchlickConfig(cos=FixedFormat(True, 20, 18), n=FixedFormat(False, 3, 0),
                             out=Stage(FixedFormat(False, 5, 4)))
WIDE_POW = PowConfig(cos=FixedFormat(True, 8, 6), n=FixedFormat(False, 3, 0),
                     internal=Stage(FixedFormat(False, 20, 19)),
                     out=Stage(FixedFormat(False, 7, 6)))


@pytest.mark.parametrize("gaps, backpressure", [(0.0, 0.0), (0.5, 0.5), (0.1, 0.9)])
@pytest.mark.parametrize("kind, config, target", [
    ("schlick", schlick_small(), "generic"), ("schlick", schlick_small("truncate", 0), "generic"),
    ("pow", pow_small(), "generic"), ("pow", pow_small(n_bits=1), "generic"),
    ("schlick", WIDE_SCHLICK, "ecp5"), ("pow", WIDE_POW, "ecp5"),
], ids=["schlick", "schlick-truncate", "pow", "pow-1bit", "schlick-ecp5", "pow-ecp5"])
def test_registered_stall_keeps_the_stream_contract(kind, config, target, gaps, backpressure):
    """With ``registered_stall``: bit-exact, every latency the declared one (the plain
    pipeline's), at full rate one sample per clock, and a refused output holds."""
    cls, component_cls = (Schlick, SchlickUnit) if kind == "schlick" else (Pow, PowUnit)
    unit = cls(config, multiplier=target, registered_stall=True)
    assert unit.latency == cls(config, multiplier=target).latency
    component = component_cls(config, target=target, behavioural=target == "ecp5",
                              registered_stall=True)
    rng = random.Random(11)
    samples = corners(config.cos, config.n) + [
        (rng.randint(config.cos.min_code, config.cos.max_code),
         rng.randint(0, config.n.max_code)) for _ in range(150)]
    inputs = {"cos": [c for c, _ in samples], "n": [k for _, k in samples]}
    record = run_stream(unit, inputs, seed=5, gaps=gaps, backpressure=backpressure,
                        component=component)
    assert record.protocol_errors == []
    np.testing.assert_array_equal(record.outputs, unit.evaluate(inputs)["y"])
    assert record.latencies == [unit.latency] * len(samples)
    if gaps == backpressure == 0:
        assert record.accepted == list(range(len(samples)))
        assert record.delivered == list(range(unit.latency, unit.latency + len(samples)))
    else:
        # Samples were taken on edges where the output was refused: the skid buffer's case.
        assert set(record.stalls) & set(record.accepted)


@pytest.mark.parametrize("make", [
    lambda: SchlickUnit(schlick_small(), registered_stall=True),
    lambda: PowUnit(pow_small(), registered_stall=True)])
def test_registered_stall_reset_mid_stream(make):
    test_reset_mid_stream(make)


def test_registered_stall_must_be_a_bool():
    with pytest.raises(ValueError, match="registered_stall must be a bool, not 1"):
        SchlickUnit(schlick_small(), registered_stall=1)
    with pytest.raises(ValueError, match="registered_stall must be a bool, not 'yes'"):
        Pow(pow_small(), registered_stall="yes")
