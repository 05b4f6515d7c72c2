"""The pysim stream driver: it keeps valid and the payload until the transfer, and it catches
a unit whose refused output changes."""

import numpy as np
import pytest
from amaranth.hdl import Module, Signal
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from fxshade.hdl.unit import Unit
from fxshade.model import FixedFormat
from fxshade.sim.verify.stream import run_stream

WORD = FixedFormat(False, 8, 0)


class _Register(wiring.Component):
    """A one-entry register stage that refuses every other cycle. Its output flags (bit 8) a
    sample whose input was withdrawn or changed while it was refused; with ``fickle`` it also
    changes a refused output."""

    def __init__(self, fickle=False):
        self.fickle = fickle
        super().__init__({"input": In(stream.Signature(data.StructLayout({"x": 8}))),
                          "output": Out(stream.Signature(9))})

    def elaborate(self, platform):
        m = Module()
        toggle = Signal()
        m.d.sync += toggle.eq(~toggle)
        full = Signal()
        value = Signal(9)
        offered = Signal()
        offered_x = Signal(8)
        broken = Signal()
        m.d.comb += [
            self.input.ready.eq(toggle & (~full | self.output.ready)),
            self.output.valid.eq(full),
            self.output.payload.eq(value),
        ]
        # A refused offer must come back on the next cycle, with the same payload.
        m.d.sync += [offered.eq(self.input.valid & ~self.input.ready),
                     offered_x.eq(self.input.payload.x)]
        m.d.comb += broken.eq(offered & (~self.input.valid |
                                         (self.input.payload.x != offered_x)))
        # Sticky until the next accepted sample carries it out.
        violated = Signal()
        with m.If(broken):
            m.d.sync += violated.eq(1)
        with m.If(self.output.ready & full):
            m.d.sync += full.eq(0)
        with m.If(self.input.valid & self.input.ready):
            m.d.sync += [full.eq(1), violated.eq(0),
                         value.eq(self.input.payload.x | ((broken | violated) << 8))]
        if self.fickle:
            with m.Elif(full & ~self.output.ready):
                m.d.sync += value.eq(value + 1)
        return m


class _Spec(Unit):
    kind = "register"
    config_type = dict
    name = "register"
    input_formats = {"x": WORD}
    output_formats = {"y": FixedFormat(False, 9, 0)}
    latency = 1

    def __init__(self, fickle=False):
        super().__init__({})
        self.fickle = fickle

    def component(self, *, behavioural_dsp=False):
        return _Register(self.fickle)

    def _evaluate(self, inputs, threads=None):
        return {"y": inputs["x"]}


@pytest.mark.parametrize("seed", range(3))
def test_valid_and_payload_held_until_the_transfer(seed):
    unit = _Spec()
    x = np.arange(200) % 256
    record = run_stream(unit, {"x": x}, seed=seed, gaps=0.4, backpressure=0.4)
    # Bit 8 would flag a withdrawn or changed offer.
    np.testing.assert_array_equal(record.outputs, x)
    assert record.protocol_errors == [] and record.stalls


def test_a_refused_output_that_changes_is_reported():
    record = run_stream(_Spec(fickle=True), {"x": np.arange(100)}, seed=1, backpressure=0.5)
    assert record.protocol_errors and "a refused output changed" in record.protocol_errors[0]


def test_bad_arguments():
    with pytest.raises(ValueError, match="gaps must be a probability"):
        run_stream(_Spec(), {"x": [1]}, gaps=1.0)
    with pytest.raises(ValueError, match="must have the fields x"):
        run_stream(_Spec(), {"y": [1]})
