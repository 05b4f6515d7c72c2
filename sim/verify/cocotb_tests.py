"""cocotb tests of the stream protocol of the emitted Verilog of any unit, checked against its
model.

This module runs inside the simulator; :func:`fxshade.sim.verify.cocotb_bench.run_bench` starts it.
It reads its parameters from the environment:

``FXSHADE_COCOTB_SIDECAR``
    Path of the Verilog sidecar (JSON): port names and widths, field formats, latency and
    configuration.
``FXSHADE_COCOTB_VECTORS_FILE``
    Optional path of the vectors (``.npz``, as :func:`~fxshade.sim.verify.cocotb_bench.
    save_vectors` writes): the input codes ``in_<field>`` of every input field and the
    expected output codes ``out_<field>`` of every output field. Without it, the vectors are
    the sidecar's unit's (:func:`~fxshade.sim.verify.cocotb_bench.bench_vectors`) and the
    expected outputs its model's, or those of the unit in ``FXSHADE_COCOTB_MODEL_CONFIG``
    (a path of a :meth:`~fxshade.hdl.unit.Unit.to_dict` JSON) if that is set.
``FXSHADE_COCOTB_VECTORS``, ``FXSHADE_COCOTB_SEED``
    Random vectors per test when there is no vectors file (corner vectors are added), and the
    seed of the vectors, the stall pattern and the reset points.
``FXSHADE_COCOTB_BACKPRESSURE``, ``FXSHADE_COCOTB_GAPS``
    Per-cycle probabilities that ``out_ready`` is low and that no input is offered.

Every test drives the inputs after the falling clock edge and samples the settled outputs
(``ReadOnly``) before the rising edge, so a transfer is ``valid & ready`` as seen there. Input
codes are written in two's complement of their port's width; output words are read as 0/1
values and sign-extended from the port width where the field's format is signed. Throughout,
it checks the stream protocol: ``out_valid`` and every ``out_<field>`` hold while ``out_ready``
is low; ``out_valid`` is never high without a sample in flight (after a reset, in particular,
no stale sample comes out); outputs come out in input order, every field equal to the expected
code for its input; each latency is at least the declared one, and exactly it without
backpressure. A failure names the vector, its input codes by field and the output fields that
differ.
"""

import json
import os
import random
from collections import deque

import numpy as np

import cocotb
from cocotb.clock import Clock
from cocotb.triggers import FallingEdge, ReadOnly

from fxshade.hdl.units import unit_from_dict, unit_from_sidecar
from fxshade.sim.verify.testbench import data_ports


def _parameters():
    with open(os.environ["FXSHADE_COCOTB_SIDECAR"], encoding="utf-8") as file:
        sidecar = json.load(file)
    return (sidecar, int(os.environ.get("FXSHADE_COCOTB_VECTORS", "2000")),
            int(os.environ.get("FXSHADE_COCOTB_SEED", "0")),
            float(os.environ.get("FXSHADE_COCOTB_BACKPRESSURE", "0.3")),
            float(os.environ.get("FXSHADE_COCOTB_GAPS", "0.2")))


def _vectors(sidecar, count, seed):
    """``(inputs, expected)``, ``{field: codes}`` each: from the vectors file, else made from
    the sidecar's unit and the model (see the module's notes)."""
    from fxshade.sim.verify.cocotb_bench import bench_vectors, load_vectors
    path = os.environ.get("FXSHADE_COCOTB_VECTORS_FILE")
    if path:
        return load_vectors(path)
    unit = unit_from_sidecar(sidecar)
    model_unit = unit
    model_path = os.environ.get("FXSHADE_COCOTB_MODEL_CONFIG")
    if model_path:
        with open(model_path, encoding="utf-8") as file:
            model_unit = unit_from_dict(json.load(file))
    inputs = bench_vectors(unit, count, seed)
    return inputs, model_unit.evaluate(inputs)


def _signed_fields(sidecar):
    return {field for field, fmt in sidecar.get("formats", {}).items() if fmt.get("signed")}


class StreamBench:
    """Drives the unit one clock cycle at a time and checks what comes out.

    ``step()`` runs one cycle: it offers the next vector (unless a random gap is drawn),
    draws ``out_ready``, and records the transfers on both sides.

    Parameters
    ----------
    dut : cocotb handle
        The unit's top level.
    sidecar : dict
        Its sidecar (ports, formats, latency).
    inputs, expected : dict of str to array_like of int
        The input codes of every input field and the expected codes of every output field,
        all of one length; messages name the fields in these dicts' order.
    rng : random.Random
        Draws the gaps, the stalls and the reset lengths.
    backpressure, gaps : float
        Per-cycle probabilities that ``out_ready`` is low and that no input is offered.
    """

    def __init__(self, dut, sidecar, inputs, expected, rng, backpressure, gaps):
        in_ports, out_ports = data_ports(sidecar)
        if set(inputs) != set(in_ports) or set(expected) != set(out_ports):
            raise ValueError(f"the vectors have the fields {sorted(inputs)} -> "
                             f"{sorted(expected)}, the unit {list(in_ports)} -> "
                             f"{list(out_ports)}")
        self.ports = {role: getattr(dut, port["name"]) for role, port in sidecar["ports"].items()}
        self.latency = sidecar["latency_cycles"]
        signed = _signed_fields(sidecar)
        # Python ints: the per-cycle work stays in plain Python. The fields keep the order of
        # ``inputs`` and ``expected`` (the unit's port order; a sidecar file may be sorted).
        self.inputs = {field: [int(code) for code in np.asarray(codes).reshape(-1)]
                       for field, codes in inputs.items()}
        self.expected = {field: [int(code) for code in np.asarray(codes).reshape(-1)]
                         for field, codes in expected.items()}
        lengths = {len(codes) for codes in (*self.inputs.values(), *self.expected.values())}
        if len(lengths) != 1:
            raise ValueError(f"the vectors' fields differ in length: {sorted(lengths)}")
        self.count = lengths.pop()
        # (handle, mask) of each input, (handle, width, signed) of each output.
        self.in_handles = {field: (self.ports[f"in_{field}"], (1 << in_ports[field]["width"]) - 1)
                           for field in self.inputs}
        self.out_handles = {field: (self.ports[f"out_{field}"], out_ports[field]["width"],
                                    field in signed) for field in self.expected}
        self.rng, self.backpressure, self.gaps = rng, backpressure, gaps
        self.next = 0              # index of the next vector to offer
        self.pending = False       # a vector is offered and not yet taken
        self.in_flight = deque()   # (vector index, input cycle) taken and not yet out
        self.checked = 0           # outputs compared with the model
        self.dropped = 0           # samples in flight at a reset
        self.latencies = []
        self.cycle = 0
        self.held = None           # the outputs while out_valid was high and out_ready low

    def describe(self, index):
        """The input codes of vector ``index``, by field: ``"cos code 12, n code 3"``."""
        return ", ".join(f"{field} code {codes[index]}" for field, codes in self.inputs.items())

    @staticmethod
    def _codes(values):
        return ", ".join(f"{field} {code}" for field, code in values.items())

    async def start(self):
        Clock(self.ports["clk"], 10, unit="ns").start()
        await self.reset(2)

    async def reset(self, cycles=1):
        """Hold ``rst`` for ``cycles`` clocks; samples in flight are dropped. The next
        :meth:`step` releases it."""
        for _ in range(cycles):
            await FallingEdge(self.ports["clk"])
            self.ports["rst"].value = 1
            self.ports["in_valid"].value = 0
            self.ports["out_ready"].value = 0
            await ReadOnly()
            self.cycle += 1
        self.dropped += len(self.in_flight)
        self.in_flight.clear()
        self.held = None
        # A vector offered before the reset is offered again: the protocol restarts.

    @property
    def done(self):
        return self.next == self.count and not self.pending and not self.in_flight

    def _read_outputs(self):
        """``{field: code}`` of the output ports, sign-extended where signed."""
        values = {}
        for field, (handle, width, signed) in self.out_handles.items():
            value = handle.value
            assert value.is_resolvable, (
                f"cycle {self.cycle}: out_{field} is {value} (not 0/1) while out_valid is high")
            code = int(value)
            if signed and code >> (width - 1):
                code -= 1 << width
            values[field] = code
        return values

    async def step(self, offer=True):
        """One clock cycle; ``offer=False`` keeps ``in_valid`` low."""
        ports = self.ports
        await FallingEdge(ports["clk"])
        ports["rst"].value = 0
        if (offer and not self.pending and self.next < self.count
                and self.rng.random() >= self.gaps):
            for field, (handle, mask) in self.in_handles.items():
                handle.value = self.inputs[field][self.next] & mask
            self.pending = True
        ready = self.rng.random() >= self.backpressure
        offered = self.pending and offer
        ports["in_valid"].value = int(offered)
        ports["out_ready"].value = int(ready)
        await ReadOnly()
        valid = ports["out_valid"].value
        assert valid.is_resolvable, f"cycle {self.cycle}: out_valid is {valid} (not 0/1)"
        out_valid = bool(int(valid))
        outputs = self._read_outputs() if out_valid else None
        if self.held is not None:
            assert out_valid and outputs == self.held, (
                f"cycle {self.cycle}: out_valid or an output changed while out_ready was low "
                f"(held {self._codes(self.held)}; now valid={int(out_valid)}"
                + (f", {self._codes(outputs)})" if outputs is not None else ")"))
        assert not out_valid or self.in_flight, (
            f"cycle {self.cycle}: out_valid is high with no sample in flight")
        if out_valid and ready:
            index, in_cycle = self.in_flight.popleft()
            expected = {field: codes[index] for field, codes in self.expected.items()}
            wrong = [field for field in expected if outputs[field] != expected[field]]
            assert not wrong, (
                f"vector {index} ({self.describe(index)}): expected {self._codes(expected)}, "
                f"got {self._codes(outputs)}; wrong: {', '.join(wrong)}")
            latency = self.cycle - in_cycle
            assert latency >= self.latency, (
                f"vector {index} ({self.describe(index)}): latency {latency} < declared "
                f"{self.latency}")
            if self.backpressure == 0:
                assert latency == self.latency, (
                    f"vector {index} ({self.describe(index)}): latency {latency} without "
                    f"backpressure, declared {self.latency}")
            self.latencies.append(latency)
            self.checked += 1
        self.held = outputs if out_valid and not ready else None
        if offered and bool(int(ports["in_ready"].value)):
            self.in_flight.append((self.next, self.cycle))
            self.next += 1
            self.pending = False
        self.cycle += 1

    async def run(self, limit=None):
        """Step until every vector is out; ``limit`` bounds the cycles."""
        limit = limit if limit is not None else 20 * (self.count + self.latency) + 1000
        start = self.cycle
        while not self.done:
            assert self.cycle - start < limit, (
                f"{self.count - self.checked - self.dropped} samples did not come out "
                f"within {limit} cycles")
            await self.step()


def _bench(dut, *, backpressure=None, gaps=None):
    sidecar, count, seed, default_backpressure, default_gaps = _parameters()
    rng = random.Random(seed)
    inputs, expected = _vectors(sidecar, count, seed)
    return StreamBench(dut, sidecar, inputs, expected, rng,
                       default_backpressure if backpressure is None else backpressure,
                       default_gaps if gaps is None else gaps)


@cocotb.test()
async def full_rate(dut):
    """Without backpressure or gaps: one sample per clock at exactly the declared latency."""
    bench = _bench(dut, backpressure=0.0, gaps=0.0)
    await bench.start()
    first = bench.cycle
    await bench.run()
    assert bench.checked == bench.count
    cycles = bench.cycle - first
    assert cycles == bench.count + bench.latency, (
        f"{bench.count} samples took {cycles} cycles, not {bench.count} + latency "
        f"{bench.latency}")


@cocotb.test()
async def backpressure_and_gaps(dut):
    """Random output backpressure and input gaps: nothing lost, duplicated or reordered."""
    bench = _bench(dut)
    await bench.start()
    await bench.run()
    assert bench.checked == bench.count
    dut._log.info("%d samples, latency %d..%d", bench.checked, min(bench.latencies),
                  max(bench.latencies))


@cocotb.test()
async def reset_mid_stream(dut):
    """Resets while samples are in flight: no stale valid, and the stream restarts cleanly."""
    bench = _bench(dut)
    await bench.start()
    total = bench.count
    for fraction in (0.3, 0.6):
        while bench.next < int(fraction * total) or not bench.in_flight:
            await bench.step()
        in_flight = len(bench.in_flight)
        await bench.reset(bench.rng.choice([1, 2]))
        # With nothing offered, nothing may come out: the samples in flight are gone.
        for _ in range(bench.latency + 3):
            await bench.step(offer=False)
        assert bench.dropped >= in_flight
    await bench.run()
    assert bench.checked + bench.dropped == total, (bench.checked, bench.dropped, total)
    assert bench.checked > total // 2
