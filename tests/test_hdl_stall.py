"""The free-running pipeline (``Pipeline.free_running``, :func:`fxshade.hdl.stall.credit_output`):
the stream contract under every pattern of gaps and backpressure, bit-exact in pysim and in
Verilator, no clock enable in the datapath, and checks that fail for a FIFO without credits."""

import json

import numpy as np
import pytest

from fxshade.hdl.export import rtlil_text, run_yosys
from fxshade.hdl.lighting_units import Light
from fxshade.hdl.stall import CREDIT_LATENCY, credit_capacity
from fxshade.hdl.units import Lobe
from fxshade.model import DatapathConfig, Pipeline
from fxshade.model.lighting import LightingConfig
from fxshade.sim.verify.stream import run_stream

FREE = Pipeline(free_running=True)

#: Lobes: small (latency 8, a FIFO of 16) and with DSP blocks, split adders and normalization.
LOBES = {
    "small": DatapathConfig.from_widths(cos_frac=10, n_bits=6, internal_frac=14, out_frac=10,
                                        pipeline=FREE),
    "ecp5": DatapathConfig.from_widths(normalization="seed", pipeline=Pipeline(
        multiplier="ecp5", split_adders=True, free_running=True)),
}

#: Gaps and backpressure: full rate, balanced, and an output that is mostly refused (the FIFO
#: fills and the credits hold the input).
STALL_PATTERNS = [(0.0, 0.0), (0.5, 0.5), (0.1, 0.9)]


def check_free_running(unit, inputs, gaps, backpressure, *, seed=0, behavioural_dsp=True):
    """Stream ``inputs`` through ``unit`` and check the contract: every sample once, in
    order, bit-exact; no sample faster than the declared latency, and exactly it at full
    rate, one sample per clock (or per ``1 / samples_per_clock`` clocks)."""
    record = run_stream(unit, inputs, seed=seed, gaps=gaps, backpressure=backpressure,
                        behavioural_dsp=behavioural_dsp)
    assert record.protocol_errors == []
    expected = unit.evaluate(inputs)
    for field, codes in expected.items():
        got = record.outputs if len(expected) == 1 else record.outputs[field]
        np.testing.assert_array_equal(got, codes, err_msg=field)
    count = len(next(iter(expected.values())))
    assert len(record.accepted) == len(record.delivered) == count
    taken = [d - a for a, d in zip(record.accepted, record.delivered)]
    assert min(taken) >= unit.latency
    if gaps == backpressure == 0:
        step = round(1 / unit.samples_per_clock)
        assert record.accepted == list(range(0, step * count, step))
        assert taken == [unit.latency] * count
    else:
        assert record.stalls, "the backpressure must have refused the output"
    return record


@pytest.mark.parametrize("gaps, backpressure", STALL_PATTERNS)
@pytest.mark.parametrize("name", LOBES)
def test_free_running_lobe_keeps_the_stream_contract(name, gaps, backpressure):
    unit = Lobe(LOBES[name])
    assert unit.latency == Lobe(LOBES[name].replace(pipeline=Pipeline(
        **{**LOBES[name].pipeline.to_dict(), "free_running": False}))).latency + CREDIT_LATENCY
    inputs = unit.random_inputs(200, seed=7)
    check_free_running(unit, inputs, gaps, backpressure, seed=3)


@pytest.mark.parametrize("gaps, backpressure", [(0.0, 0.0), (0.3, 0.6)])
@pytest.mark.parametrize("config", [
    LightingConfig(pipeline=FREE),
    LightingConfig(lights=3, light_mode="multiplexed", pipeline=FREE)],
    ids=["one-light", "multiplexed"])
def test_free_running_lighting_unit_keeps_the_stream_contract(config, gaps, backpressure):
    """The multiplexed unit counts its credits in fragments, not in the lights' samples."""
    unit = Light(config)
    inputs = unit.random_inputs(50, seed=5)
    check_free_running(unit, inputs, gaps, backpressure, seed=1)


def test_credit_capacity_is_a_power_of_two_above_the_samples_in_flight():
    for latency in range(1, 300):
        capacity = credit_capacity(latency)
        assert capacity & (capacity - 1) == 0
        assert latency + CREDIT_LATENCY + 2 <= capacity <= 2 * (latency + CREDIT_LATENCY + 1)


def test_a_fifo_without_credits_fails_the_checks(monkeypatch):
    """With the input always ready, a refused output overflows the FIFO: samples are lost and
    the check sees it; so the credits are what keeps them."""
    import fxshade.hdl.pipe as pipe_module
    from fxshade.hdl import stall

    def no_credits(m, *, room, **kwargs):
        stall.credit_output(m, room=type(room)(name="unused_room"), **kwargs)
        m.d.comb += room.eq(1)

    unit = Lobe(LOBES["small"])
    inputs = unit.random_inputs(120, seed=2)
    monkeypatch.setattr(pipe_module, "credit_output", no_credits)
    with pytest.raises(AssertionError):
        check_free_running(unit, inputs, 0.0, 0.9, seed=1)
    monkeypatch.undo()
    check_free_running(unit, inputs, 0.0, 0.9, seed=1)


def _enabled_registers(unit):
    """Names of the signals held by flip-flops with a clock enable, after Yosys's ``proc;
    flatten; opt``, and the count of all flip-flop cells (multi-bit)."""
    script = f"read_rtlil design.il\nhierarchy -top {unit.name}\nproc\nflatten\nopt\n" \
             "write_json coarse.json\n"
    netlist = json.loads(run_yosys(script, {"design.il": rtlil_text(unit)})["coarse.json"])
    module = netlist["modules"][unit.name]
    names = {}
    for name, net in module["netnames"].items():
        for bit in net["bits"]:
            names.setdefault(bit, name)
    enabled, flops = set(), 0
    for cell in module["cells"].values():
        if "dff" not in cell["type"]:
            continue
        flops += 1
        if "EN" in cell["connections"]:
            enabled.update(names.get(bit, "?") for bit in cell["connections"]["Q"])
    return enabled, flops


@pytest.mark.parametrize("unit", [Lobe(LOBES["small"]), Light(LightingConfig(pipeline=FREE))],
                         ids=["lobe", "light"])
def test_free_running_datapath_has_no_clock_enable(unit):
    """Only the FIFO's own registers (its head, pointers) have an enable; the stalled
    pipeline's datapath registers all do, so the check can fail."""
    enabled, flops = _enabled_registers(unit)
    assert enabled and all(_in_fifo(name) for name in enabled), sorted(enabled)[:10]
    assert len(enabled) < 20 and flops > 2 * len(enabled)
    stalled = type(unit)(unit.config.replace(pipeline=Pipeline()))
    enabled, _ = _enabled_registers(stalled)
    assert not all(_in_fifo(name) for name in enabled)


def _in_fifo(name):
    # The FIFO's head drives the output ports, which name it after flattening.
    return name.split(".")[-1].startswith(("credit_", "out_"))


def test_free_running_cosimulates_in_verilator():
    """Verilator: every input of a small lobe and random fragments of a multiplexed lighting
    unit, bit-exact under gaps and backpressure (the harness checks the stream rules and
    that no sample comes out before the declared latency)."""
    from fxshade.sim.verify.cosim import cosim_exhaustive, cosim_random
    report = cosim_exhaustive(Lobe(LOBES["small"]), backpressure=0.3, gaps=0.2)
    assert report.ok and report.vectors == Lobe(LOBES["small"]).exhaustive_count, report
    unit = Light(LightingConfig(lights=2, light_mode="multiplexed", pipeline=FREE))
    report = cosim_random(unit, 20000, seed=3, backpressure=0.5, gaps=0.1)
    assert report.ok and report.vectors == 20000, report.summary()


def _cells(unit, family):
    import re
    out = run_yosys(f"read_rtlil design.il\nsynth_{family} -top {unit.name}\n"
                    "tee -o stat.txt stat\n", {"design.il": rtlil_text(unit)})
    return {name: int(count) for count, name in
            re.findall(r"^\s+(\d+)\s+(\S+)$", out["stat.txt"], re.MULTILINE)}


@pytest.mark.parametrize("family, mapping, wanted, unwanted", [
    ("ecp5", "ecp5", "TRELLIS_DPR16X4", "DP16KD"),
    ("xilinx", "xilinx", "RAM32M", "RAMB18E1"),
    ("ice40", "ice40", "SB_DFFE", None)])
def test_the_fifo_is_never_a_slow_block_ram(family, mapping, wanted, unwanted):
    """On ECP5 and xc7 the storage is LUT RAM (ECP5's block RAM output takes 5.8 ns from the
    clock); iCE40, which has none, still synthesizes (flip-flops or its block RAM)."""
    config = LOBES["small"].replace(pipeline=Pipeline(multiplier=mapping, free_running=True))
    cells = _cells(Lobe(config), family)
    assert cells.get(wanted, 0) > 0, cells
    if unwanted:
        assert unwanted not in cells, cells


def test_the_rsqrt_table_is_lut_logic_on_ecp5():
    from fxshade.hdl.lighting_units import Rsqrt
    cells = _cells(Rsqrt(LightingConfig().rsqrt, multiplier="ecp5"), "ecp5")
    assert "DP16KD" not in cells and cells["LUT4"] > 500, cells
    cells = _cells(Rsqrt(LightingConfig().rsqrt), "ecp5")
    assert cells.get("DP16KD") == 1, cells


def test_the_verilog_keeps_the_memory_styles_and_no_other_attribute():
    """Synthesis reads the Verilog, not the RTLIL: the styles must survive the export."""
    import re

    from fxshade.hdl.export import verilog
    from fxshade.hdl.lighting_units import Rsqrt
    free = Lobe(LOBES["small"].replace(pipeline=Pipeline(multiplier="ecp5",
                                                          free_running=True)))
    text, _ = verilog(free)
    styles = set(re.findall(r"\(\*[^*]*\*\)", text))
    assert styles == {'(* ram_style = "distributed" *)'}  # one per bank
    # On ECP5 the seed table is pipelined LUT logic, not a memory at all.
    text, _ = verilog(Rsqrt(LightingConfig().rsqrt, multiplier="ecp5"))
    assert "(*" not in text and "rsqrt_seed1_" in text
    assert not re.search(r"reg\s*\[[^\]]*\]\s*\S+\s+\[\d+:\d+\]\s*;", text)  # no memory
    for unit in (Lobe(), Light(), Lobe(LOBES["small"])):
        assert "(*" not in verilog(unit)[0]


@pytest.mark.parametrize("gaps, backpressure", [(0.0, 0.0), (0.3, 0.6)])
def test_free_running_rsqrt_stage_keeps_the_stream_contract(gaps, backpressure):
    """A stage takes the pipeline options as the units do: free-running, split adders and
    DSP blocks, and its latency counts the FIFO and the split adders' columns."""
    from fxshade.hdl.lighting_units import Rsqrt
    unit = Rsqrt(multiplier="ecp5", split_adders=True, free_running=True)
    stalled = Rsqrt(multiplier="ecp5")
    assert unit.latency > stalled.latency + CREDIT_LATENCY
    inputs = unit.random_inputs(60, seed=4)
    check_free_running(unit, inputs, gaps, backpressure, seed=2)
