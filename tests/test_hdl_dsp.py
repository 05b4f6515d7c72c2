"""The multiplier with a declared latency: generic and ECP5 DSP mappings."""

import random

import pytest
from amaranth.sim import Simulator

from fxshade.hdl.dsp import Multiplier, multiplier_latency


@pytest.mark.parametrize("kwargs,widths", [
    ({"target": "generic"}, (7, 5)),
    ({"target": "generic", "input_regs": 1, "output_regs": 2}, (7, 5)),
    ({"target": "ecp5", "behavioural": True}, (18, 18)),
    ({"target": "ecp5", "behavioural": True}, (23, 21)),
    ({"target": "ecp5", "behavioural": True}, (40, 9)),
    ({"target": "ecp5", "behavioural": True, "split_adders": True}, (18, 18)),
    ({"target": "ecp5", "behavioural": True, "split_adders": True}, (23, 21)),
    ({"target": "ecp5", "behavioural": True, "split_adders": True}, (23, 23)),
    ({"target": "ecp5", "behavioural": True, "split_adders": True}, (40, 9)),
    ({"target": "ecp5", "behavioural": True, "split_adders": True}, (37, 37)),
])
def test_multiplier_latency_and_product(kwargs, widths):
    a_width, b_width = widths
    multiplier = Multiplier(a_width, b_width, **kwargs)
    assert multiplier.latency == multiplier_latency(a_width, b_width, kwargs["target"],
                                                    kwargs.get("input_regs", 0),
                                                    kwargs.get("output_regs", 0),
                                                    kwargs.get("split_adders", False))
    rng = random.Random(4)
    pairs = [((1 << a_width) - 1, (1 << b_width) - 1), (0, 0)] + [
        (rng.getrandbits(a_width), rng.getrandbits(b_width)) for _ in range(40)]
    sim = Simulator(multiplier)
    if multiplier.latency:
        sim.add_clock(1e-6)
    # en low at some steps: nothing moves then, so the pipeline counts enabled edges only.
    enables = [rng.random() < 0.8 for _ in pairs]
    fed, observed = [], []

    async def testbench(ctx):
        for (a, b), en in zip(pairs + [(0, 0)] * (multiplier.latency + 1),
                              enables + [True] * (multiplier.latency + 1)):
            ctx.set(multiplier.a, a)
            ctx.set(multiplier.b, b)
            ctx.set(multiplier.en, int(en))
            if en:
                fed.append(a * b)
                observed.append(ctx.get(multiplier.p))
            if multiplier.latency:
                await ctx.tick()
            else:
                await ctx.delay(1e-6)

    sim.add_testbench(testbench)
    sim.run()
    latency = multiplier.latency
    # The product of the operands held at an enabled edge appears `latency` enabled edges on.
    assert observed[latency:] == fed[:len(observed) - latency]


def test_multiplier_rejects_bad_arguments():
    with pytest.raises(ValueError, match="a_width"):
        Multiplier(0, 4)
    with pytest.raises(ValueError, match="target"):
        Multiplier(4, 4, target="xilinx")
    with pytest.raises(ValueError, match="input_regs"):
        Multiplier(4, 4, target="ecp5", input_regs=1)
    with pytest.raises(ValueError, match="behavioural"):
        Multiplier(4, 4, behavioural=True)
    with pytest.raises(ValueError, match="split_adders"):
        Multiplier(4, 4, split_adders=True)
    with pytest.raises(ValueError, match="split_adders"):
        Multiplier(4, 4, target="ecp5", split_adders=1)


def test_multiplier_split_adders_adds_one_cycle_with_a_tree():
    assert multiplier_latency(18, 18, "ecp5", split_adders=True) == \
        multiplier_latency(18, 18, "ecp5")
    assert multiplier_latency(23, 23, "ecp5", split_adders=True) == \
        multiplier_latency(23, 23, "ecp5") + 1
