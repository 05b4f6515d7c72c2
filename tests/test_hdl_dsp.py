"""The multipliers and squarers with a declared latency: generic, ECP5 and iCE40 mappings."""

import gc
import random
import warnings

import pytest
from amaranth.hdl import Module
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


@pytest.mark.parametrize("width", [5, 18, 19, 21, 23, 26])
@pytest.mark.parametrize("split_adders", [False, True])
def test_squarer_is_exact_on_one_block(width, split_adders):
    """One DSP block for the top bits, fabric rows for the rest: a * a, bit for bit, at the
    declared latency, and holding still while en is low."""
    from fxshade.hdl.dsp import Squarer
    _check_squarer(Squarer(width, behavioural=True, split_adders=split_adders), width,
                   split_adders, 0)


@pytest.mark.parametrize("width, addend", [(21, 1 << 20), (23, 1 << 22), (23, 3 << 20),
                                           (26, 1 << 26)])
def test_squarer_adds_a_fitting_addend(width, addend):
    """A rounding's half LSB, added where the sliced rows have room: a * a + addend."""
    from fxshade.hdl.dsp import Squarer, square_addend_fits
    assert square_addend_fits(width, "ecp5", True, addend)
    _check_squarer(Squarer(width, behavioural=True, split_adders=True, addend=addend), width,
                   True, addend)


def test_square_addend_fits_only_where_the_rows_have_room():
    from fxshade.hdl.dsp import Squarer, build_product, square_addend_fits, square_multiplier
    assert square_addend_fits(23, "ecp5", False, 0)
    assert not square_addend_fits(23, "ecp5", False, 1 << 22)  # unsliced rows
    assert not square_addend_fits(23, "ecp5", True, 1 << 19)   # below the high slice's rows
    assert not square_addend_fits(18, "ecp5", True, 1 << 22)   # no rows
    assert not square_addend_fits(20, "ecp5", True, 1 << 39)   # the sum passes 2**40
    for target in ("generic", "ice40", "xilinx"):
        assert not square_addend_fits(23, target, True, 1 << 22)
    with pytest.raises(ValueError, match="addend must be a non-negative int"):
        square_addend_fits(23, "ecp5", True, -1)
    with pytest.raises(ValueError, match="addend 524288 does not fit the 23-bit squarer"):
        Squarer(23, split_adders=True, addend=1 << 19)
    with pytest.raises(ValueError, match="takes no addend"):
        square_multiplier(27, target="ecp5", split_adders=True, addend=1 << 30)
    from amaranth.hdl import Signal
    from fxshade.model.config import Multiplication
    spec = Multiplication("mul", 23, 23, None, square=True)
    with warnings.catch_warnings():
        # The module is refused before anything is added to it, and dropped unused.
        warnings.simplefilter("ignore")
        with pytest.raises(ValueError, match="mul: the addend 4194304 does not fit"):
            build_product(Module(), spec, Signal(23), Signal(23), mapping="generic", enable=1,
                          addend=1 << 22, name="mul")
        gc.collect()


def _check_squarer(squarer, width, split_adders, addend):
    from fxshade.hdl.dsp import square_latency
    assert squarer.dsp_blocks == 1 and squarer.latency == square_latency(width, "ecp5",
                                                                         split_adders)
    rng = random.Random(width)
    values = [(1 << width) - 1, 0, 1, 1 << (width - 1)] + \
        [rng.getrandbits(width) for _ in range(60)]
    enables = [rng.random() < 0.7 for _ in range(400)]
    sim = Simulator(squarer)
    sim.add_clock(1e-6)
    fed, observed = [], []

    async def testbench(ctx):
        # Track the values fed on enabled edges; the output follows `latency` enabled edges on.
        for enabled in enables:
            value = values[len(fed) % len(values)]
            ctx.set(squarer.en, int(enabled))
            ctx.set(squarer.a, value)
            await ctx.tick()
            if enabled:
                fed.append(value)
                observed.append(ctx.get(squarer.p))
    sim.add_testbench(testbench)
    sim.run()
    latency = squarer.latency
    assert observed[latency - 1:] == [v * v + addend
                                      for v in fed[:len(observed) - latency + 1]]


def test_square_multiplier_falls_back_to_a_tiled_product():
    from fxshade.hdl.dsp import Squarer, square_latency, square_multiplier
    from fxshade.model.tiling import FABRIC_ROWS
    wide = square_multiplier(18 + FABRIC_ROWS + 1, target="ecp5")
    assert isinstance(wide, Multiplier) and not isinstance(wide, Squarer)
    assert wide.dsp_blocks == 4 == wide.tiles
    assert wide.latency == square_latency(18 + FABRIC_ROWS + 1, "ecp5")
    _elaborate(wide)
    with pytest.raises(ValueError, match="does not fit one ecp5 DSP block"):
        Squarer(18 + FABRIC_ROWS + 1)
    with pytest.raises(ValueError, match="not 'generic'"):
        Squarer(20, target="generic")


def _elaborate(elaboratable):
    from amaranth.hdl import Fragment
    return Fragment.get(elaboratable, None)


@pytest.mark.parametrize("width", [12, 16, 17, 21, 23, 24])
def test_rows_square_is_exact(width):
    """The iCE40 plan's square in one column: a 16 x 16 product and fabric rows."""
    from amaranth.hdl import Signal
    from fxshade.hdl.dsp import rows_square
    from fxshade.model.tiling import square_plan
    a = Signal(width)
    square = Signal(2 * width)
    m = Module()
    m.d.comb += square.eq(rows_square(a, "ice40"))
    rng = random.Random(width)
    values = [(1 << width) - 1, 0, 1] + [rng.getrandbits(width) for _ in range(200)]
    sim = Simulator(m)
    got = []

    async def testbench(ctx):
        for value in values:
            ctx.set(a, value)
            got.append(ctx.get(square))
    sim.add_testbench(testbench)
    sim.run()
    assert got == [value * value for value in values]
    assert square_plan(width, "ice40").rows == max(0, width - 16)
