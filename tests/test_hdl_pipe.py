"""The carried values of a :class:`fxshade.hdl.pipe.Pipe`: register chains and delay lines in
LUT RAM, each delayed exactly by the columns between its entry and its exit, under every stall
(a combinational one, a registered one and none), and delay lines only where they are asked
for and long enough."""

import numpy as np
import pytest
from amaranth.hdl import Cat, Module
from amaranth.lib import stream, wiring
from amaranth.lib.wiring import In, Out
from amaranth.back import rtlil
from amaranth.sim import Simulator

from fxshade.hdl.export import rtlil_text
from fxshade.hdl.lighting_units import Light
from fxshade.hdl.pipe import DELAY_REGISTERS, build_stream
from fxshade.hdl.stall import BANK_DEPTH
from fxshade.model import Pipeline
from fxshade.model.lighting import LightingConfig

WIDTH = 8

#: Delays of the carried values: none, register chains, one segment, a segment and a register,
#: several segments.
DELAYS = (0, 1, DELAY_REGISTERS, DELAY_REGISTERS + 1, BANK_DEPTH, BANK_DEPTH + 1,
          BANK_DEPTH + 2, 2 * BANK_DEPTH + 5)

DISTRIBUTED = {"ram_style": "distributed"}


class Carrier(wiring.Component):
    """A pipe of ``max(DELAYS) + 2`` columns that carries its input past them: value ``k``
    enters on column 1 (``k + 1`` mod 256, signed for odd ``k``) and leaves after
    ``DELAYS[k]`` columns, then rides in the columns' registers to the output."""

    def __init__(self, *, stall, delay_attrs):
        self._stall = stall
        self._delay_attrs = delay_attrs
        super().__init__({"input": In(stream.Signature(WIDTH)),
                          "output": Out(stream.Signature(WIDTH * len(DELAYS)))})

    def elaborate(self, platform):
        m = Module()

        def datapath(pipe):
            live = pipe.register({"x": self.input.payload}, "in")
            values = {}
            for index in range(len(DELAYS)):
                value = (live["x"] + index + 1)[:WIDTH]
                values[f"v{index}"] = value.as_signed() if index % 2 else value
            pipe.carry_in(values)
            live = {}
            for column in range(max(DELAYS) + 1):
                for index, delay in enumerate(DELAYS):
                    if delay == column:
                        live.update(pipe.carry_out(f"v{index}"))
                live = pipe.register(live, f"c{column}")
            assert not pipe.carried
            return Cat(*(live[f"v{index}"] for index in range(len(DELAYS))))

        build_stream(m, datapath, registered_stall=self._stall == "registered",
                     free_running=self._stall == "free", in_valid=self.input.valid,
                     in_ready=self.input.ready, out_valid=self.output.valid,
                     out_ready=self.output.ready, out_payload=self.output.payload,
                     memory_attrs=DISTRIBUTED, delay_attrs=self._delay_attrs)
        return m


def stream_through(dut, values, *, gaps, backpressure, seed=0):
    """Stream ``values`` through ``dut`` with random gaps and backpressure; the payloads
    delivered, in order."""
    rng = np.random.default_rng(seed)
    delivered = []

    async def testbench(ctx):
        sent = 0
        for _ in range(40 * len(values) + 400):
            if sent < len(values) and rng.random() >= gaps:
                ctx.set(dut.input.valid, 1)
                ctx.set(dut.input.payload, int(values[sent]))
            else:
                ctx.set(dut.input.valid, 0)
            ctx.set(dut.output.ready, int(rng.random() >= backpressure))
            _, _, taken, out_valid, out_ready, payload = await ctx.tick().sample(
                dut.input.valid & dut.input.ready, dut.output.valid, dut.output.ready,
                dut.output.payload)
            if out_valid and out_ready:
                delivered.append(payload)
            if taken:
                sent += 1
            if len(delivered) == len(values):
                return

    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(testbench)
    sim.run()
    return delivered


def expected_payload(x):
    return sum((((x + index + 1) % (1 << WIDTH)) << (WIDTH * index))
               for index in range(len(DELAYS)))


@pytest.mark.parametrize("delay_attrs", [None, DISTRIBUTED], ids=["registers", "lut_ram"])
@pytest.mark.parametrize("stall", ["combinational", "registered", "free"])
@pytest.mark.parametrize("gaps, backpressure", [(0.0, 0.0), (0.4, 0.5)])
def test_carried_values_leave_delayed_by_their_columns(stall, delay_attrs, gaps, backpressure):
    values = np.random.default_rng(1).integers(0, 1 << WIDTH, 300)
    delivered = stream_through(Carrier(stall=stall, delay_attrs=delay_attrs), values,
                               gaps=gaps, backpressure=backpressure)
    assert len(delivered) == len(values)
    for position, (x, got) in enumerate(zip(values, delivered)):
        assert got == expected_payload(int(x)), (position, hex(got))


def _memories(rtlil, prefix="delay"):
    """The names of the memories of ``rtlil`` whose names start with ``prefix``."""
    return sorted({line.split('"')[1].lstrip("\\") for line in rtlil.splitlines()
                   if "MEMID" in line and f'"\\\\{prefix}' in line})


def test_delay_lines_only_where_asked_and_long():
    with_lines = rtlil.convert(Carrier(stall="registered", delay_attrs=DISTRIBUTED))
    without = rtlil.convert(Carrier(stall="registered", delay_attrs=None))
    # The output FIFO of the free-running pipe is the only other memory; not built here.
    assert _memories(without) == []
    long_delays = [delay for delay in DELAYS if delay > DELAY_REGISTERS]
    segments = sum(-(-delay // BANK_DEPTH) - (delay % BANK_DEPTH == 1) for delay in long_delays)
    assert len(_memories(with_lines)) == segments


def test_lighting_unit_delays_the_material_in_lut_ram_on_ecp5_only():
    ecp5 = LightingConfig(pipeline=Pipeline(multiplier="ecp5", split_adders=True))
    generic = LightingConfig()
    assert _memories(rtlil_text(Light(ecp5), behavioural_dsp=True)) != []
    assert _memories(rtlil_text(Light(generic))) == []
