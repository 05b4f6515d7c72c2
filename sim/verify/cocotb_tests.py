"""cocotb tests of the stream protocol of the emitted Verilog, checked against the model.

This module runs inside the simulator; :func:`fxshade.sim.verify.cocotb_bench.run_bench` starts it.
It reads its parameters from the environment:

``FXSHADE_COCOTB_SIDECAR``
    Path of the Verilog sidecar (JSON): port names, latency and configuration.
``FXSHADE_COCOTB_MODEL_CONFIG``
    Optional path of the configuration (JSON) of the model to compare with; default the
    sidecar's.
``FXSHADE_COCOTB_VECTORS``, ``FXSHADE_COCOTB_SEED``
    Random vectors per test (corner vectors are added) and the seed.
``FXSHADE_COCOTB_BACKPRESSURE``, ``FXSHADE_COCOTB_GAPS``
    Per-cycle probabilities that ``out_ready`` is low and that no input is offered.

Every test drives the inputs after the falling clock edge and samples the settled outputs
(``ReadOnly``) before the rising edge, so a transfer is ``valid & ready`` as seen there.
Throughout, it checks the stream protocol: ``out_valid`` and ``out_y`` hold while
``out_ready`` is low; ``out_valid`` is never high without a sample in flight (after a reset,
in particular, no stale sample comes out); outputs come out in input order, each equal to
:func:`fxshade.model.evaluate` for its input; each latency is at least the declared one, and
exactly it without backpressure.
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


def _parameters():
    with open(os.environ["FXSHADE_COCOTB_SIDECAR"], encoding="utf-8") as file:
        sidecar = json.load(file)
    return (sidecar, int(os.environ.get("FXSHADE_COCOTB_VECTORS", "2000")),
            int(os.environ.get("FXSHADE_COCOTB_SEED", "0")),
            float(os.environ.get("FXSHADE_COCOTB_BACKPRESSURE", "0.3")),
            float(os.environ.get("FXSHADE_COCOTB_GAPS", "0.2")))


def _vectors(unit, count, seed):
    """The unit's corner vectors, then ``count`` of its random ones (most where the output is
    not zero), as ``(cos, n)``; ``n`` repeats ``n_const`` when n is not an input."""
    corner, rand = unit.corner_inputs(), unit.random_inputs(count, seed)
    cos = np.concatenate([corner["cos"], rand["cos"]])
    if "n" in corner:
        n = np.concatenate([corner["n"], rand["n"]])
    else:
        n = np.full(len(cos), unit.n_const, dtype=np.int64)
    return cos, n


class StreamBench:
    """Drives the unit one clock cycle at a time and checks what comes out.

    ``step()`` runs one cycle: it offers the next vector (unless a random gap is drawn),
    draws ``out_ready``, and records the transfers on both sides.
    """

    def __init__(self, dut, sidecar, cos, n, rng, backpressure, gaps):
        self.ports = {role: getattr(dut, port["name"]) for role, port in sidecar["ports"].items()}
        self.latency = sidecar["latency_cycles"]
        self.unit = unit_from_sidecar(sidecar)
        model_path = os.environ.get("FXSHADE_COCOTB_MODEL_CONFIG")
        model_unit = self.unit
        if model_path:
            with open(model_path, encoding="utf-8") as file:
                model_unit = unit_from_dict(json.load(file))
        self.cos, self.n = cos, n
        inputs = {"cos": cos} if "n" not in self.unit.input_formats else {"cos": cos, "n": n}
        self.expected = model_unit.evaluate(inputs)["y"]
        self.rng, self.backpressure, self.gaps = rng, backpressure, gaps
        self.next = 0              # index of the next vector to offer
        self.pending = False       # a vector is offered and not yet taken
        self.in_flight = deque()   # (vector index, input cycle) taken and not yet out
        self.checked = 0           # outputs compared with the model
        self.dropped = 0           # samples in flight at a reset
        self.latencies = []
        self.cycle = 0
        self.held = None           # out_y while out_valid was high and out_ready low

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
        return self.next == len(self.cos) and not self.pending and not self.in_flight

    async def step(self, offer=True):
        """One clock cycle; ``offer=False`` keeps ``in_valid`` low."""
        ports = self.ports
        await FallingEdge(ports["clk"])
        ports["rst"].value = 0
        if (offer and not self.pending and self.next < len(self.cos)
                and self.rng.random() >= self.gaps):
            ports["in_cos"].value = int(self.cos[self.next])
            if "in_n" in ports:
                ports["in_n"].value = int(self.n[self.next])
            self.pending = True
        ready = self.rng.random() >= self.backpressure
        offered = self.pending and offer
        ports["in_valid"].value = int(offered)
        ports["out_ready"].value = int(ready)
        await ReadOnly()
        out_valid = bool(ports["out_valid"].value)
        out_y = ports["out_y"].value.to_unsigned() if out_valid else None
        if self.held is not None:
            assert out_valid and out_y == self.held, (
                f"cycle {self.cycle}: out_valid/out_y changed while out_ready was low "
                f"(held {self.held}, now valid={out_valid}, y={out_y})")
        assert not out_valid or self.in_flight, (
            f"cycle {self.cycle}: out_valid is high with no sample in flight")
        if out_valid and ready:
            index, in_cycle = self.in_flight.popleft()
            assert out_y == self.expected[index], (
                f"cos code {self.cos[index]}, n code {self.n[index]}: "
                f"expected {self.expected[index]}, got {out_y}")
            latency = self.cycle - in_cycle
            assert latency >= self.latency, (
                f"cos code {self.cos[index]}: latency {latency} < declared {self.latency}")
            if self.backpressure == 0:
                assert latency == self.latency, (
                    f"cos code {self.cos[index]}: latency {latency} without backpressure, "
                    f"declared {self.latency}")
            self.latencies.append(latency)
            self.checked += 1
        self.held = out_y if out_valid and not ready else None
        if offered and bool(ports["in_ready"].value):
            self.in_flight.append((self.next, self.cycle))
            self.next += 1
            self.pending = False
        self.cycle += 1

    async def run(self, limit=None):
        """Step until every vector is out; ``limit`` bounds the cycles."""
        limit = limit if limit is not None else 20 * (len(self.cos) + self.latency) + 1000
        start = self.cycle
        while not self.done:
            assert self.cycle - start < limit, (
                f"{len(self.cos) - self.checked - self.dropped} samples did not come out "
                f"within {limit} cycles")
            await self.step()


def _bench(dut, *, backpressure=None, gaps=None):
    sidecar, count, seed, default_backpressure, default_gaps = _parameters()
    rng = random.Random(seed)
    cos, n = _vectors(unit_from_sidecar(sidecar), count, seed)
    return StreamBench(dut, sidecar, cos, n, rng,
                       default_backpressure if backpressure is None else backpressure,
                       default_gaps if gaps is None else gaps)


@cocotb.test()
async def full_rate(dut):
    """Without backpressure or gaps: one sample per clock at exactly the declared latency."""
    bench = _bench(dut, backpressure=0.0, gaps=0.0)
    await bench.start()
    first = bench.cycle
    await bench.run()
    assert bench.checked == len(bench.cos)
    cycles = bench.cycle - first
    assert cycles == len(bench.cos) + bench.latency, (
        f"{len(bench.cos)} samples took {cycles} cycles, not {len(bench.cos)} + latency "
        f"{bench.latency}")


@cocotb.test()
async def backpressure_and_gaps(dut):
    """Random output backpressure and input gaps: nothing lost, duplicated or reordered."""
    bench = _bench(dut)
    await bench.start()
    await bench.run()
    assert bench.checked == len(bench.cos)
    dut._log.info("%d samples, latency %d..%d", bench.checked, min(bench.latencies),
                  max(bench.latencies))


@cocotb.test()
async def reset_mid_stream(dut):
    """Resets while samples are in flight: no stale valid, and the stream restarts cleanly."""
    bench = _bench(dut)
    await bench.start()
    total = len(bench.cos)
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
