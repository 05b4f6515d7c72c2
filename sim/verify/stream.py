"""Driving a unit's streams in Amaranth's Python simulator: the one pysim driver of fxshade.

:func:`run_stream` pushes input vectors into a :class:`~fxshade.hdl.unit.Unit`'s component and
collects its outputs, with random input gaps and output backpressure, following the stream
rules as Amaranth's ``stream_put``/``stream_get`` do: once the driver raises ``valid``, it
holds ``valid`` and the payload until the transfer (a gap only ever delays the next offer), and
it takes an output only on a cycle where it holds ``ready``. It also checks what the unit owes
the stream: an output that is valid and not taken must stay valid and hold its payload.

The Python simulator runs some thousands of cycles a second: it is for protocol tests and small
sweeps. Exhaustive checks run in Verilator (:mod:`fxshade.sim.verify.cosim`).
"""

import random
from dataclasses import dataclass, field

import numpy as np

__all__ = ["StreamRecord", "run_stream"]


@dataclass
class StreamRecord:
    """What :func:`run_stream` saw.

    Attributes
    ----------
    outputs : ndarray of int64
        The output codes, in order (one output field; a dict of arrays for several).
    accepted, delivered : list of int
        The clock cycles of each input and output transfer.
    stalls : list of int
        The cycles on which a valid output was refused.
    latencies : list of int
        For each output, the clock edges without a stall between the acceptance of its
        sample and its presentation.
    protocol_errors : list of str
        Violations of the stream rules by the unit (a refused output that changed or dropped
        its valid bit).
    cycles : int
        Clock cycles simulated.
    """
    outputs: object = None
    accepted: list = field(default_factory=list)
    delivered: list = field(default_factory=list)
    stalls: list = field(default_factory=list)
    latencies: list = field(default_factory=list)
    protocol_errors: list = field(default_factory=list)
    cycles: int = 0


def _probability(value, name):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value < 1:
        raise ValueError(f"{name} must be a probability in [0, 1), not {value!r}")
    return float(value)


def run_stream(unit, inputs, *, seed=0, gaps=0.0, backpressure=0.0, behavioural_dsp=False,
               max_cycles=None, component=None):
    """Stream ``inputs`` through ``unit``'s component in the Python simulator.

    Parameters
    ----------
    unit : Unit
        The unit (:mod:`fxshade.hdl.units`); its :meth:`~fxshade.hdl.unit.Unit.check_inputs`
        validates ``inputs``.
    inputs : dict
        ``{field: codes}``, equal lengths.
    seed : int
        Seed of the gaps and the backpressure.
    gaps : float
        Probability in [0, 1) that no new sample is offered in a cycle (a sample already
        offered stays offered).
    backpressure : float
        Probability in [0, 1) that ``output.ready`` is low in a cycle.
    behavioural_dsp : bool
        Build vendor DSP primitives from Amaranth arithmetic, so that they simulate.
    max_cycles : int, optional
        Give up after this many cycles; default: ample for the stalls asked for.
    component : wiring.Component, optional
        The component to drive instead of a new ``unit.component()`` (for example a broken
        one, in a test that the checks fail).

    Returns
    -------
    StreamRecord
    """
    from amaranth.sim import Simulator

    inputs = unit.check_inputs(inputs)
    gaps = _probability(gaps, "gaps")
    backpressure = _probability(backpressure, "backpressure")
    fields = list(unit.input_formats)
    outputs = list(unit.output_formats)
    count = len(inputs[fields[0]])
    rows = [{name: int(inputs[name][i]) for name in fields} for i in range(count)]
    dut = component if component is not None else unit.component(behavioural_dsp=behavioural_dsp)
    latency = unit.latency
    if max_cycles is None:
        max_cycles = int(count * 4 / (unit.samples_per_clock * (1 - gaps) * (1 - backpressure))
                         ) + 4 * latency + 50
    rng = random.Random(seed)
    record = StreamRecord()
    got = []

    async def testbench(ctx):
        sent, cycle, edges = 0, 0, 0
        acceptance_edges = []
        offered = False
        held = None
        while (len(got) < count) and cycle < max_cycles:
            if not offered and sent < count and rng.random() >= gaps:
                offered = True
                ctx.set(dut.input.payload, rows[sent])
            ctx.set(dut.input.valid, int(offered))
            ready = rng.random() >= backpressure
            ctx.set(dut.output.ready, int(ready))
            fire_in = offered and ctx.get(dut.input.ready)
            valid_out = ctx.get(dut.output.valid)
            if valid_out:
                payload = ctx.get(dut.output.payload)
                value = payload if isinstance(payload, int) else \
                    {name: getattr(payload, name) for name in outputs}
                if held is not None and value != held:
                    record.protocol_errors.append(
                        f"cycle {cycle}: a refused output changed from {held} to {value}")
                if ready:
                    got.append(value)
                    record.delivered.append(cycle)
                    record.latencies.append(edges - acceptance_edges[len(got) - 1])
                    held = None
                else:
                    record.stalls.append(cycle)
                    held = value
            elif held is not None:
                record.protocol_errors.append(
                    f"cycle {cycle}: a refused output dropped valid (it held {held})")
                held = None
            await ctx.tick()
            if fire_in:
                # The unstalled edges before this one: a unit may accept on an edge where its
                # output is refused (a registered stall moves its pipeline on that edge).
                acceptance_edges.append(edges)
            stalled = valid_out and not ready
            if not stalled:
                edges += 1
            if fire_in:
                record.accepted.append(cycle)
                sent += 1
                offered = False
            cycle += 1
        record.cycles = cycle

    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(testbench)
    sim.run()
    if len(outputs) == 1:
        record.outputs = np.array(got, dtype=np.int64)
    else:
        record.outputs = {name: np.array([value[name] for value in got], dtype=np.int64)
                          for name in outputs}
    return record
