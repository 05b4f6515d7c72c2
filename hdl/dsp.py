"""Pipelined multipliers with a declared latency, optionally mapped onto FPGA DSP primitives.

Yosys infers a DSP block for ``a * b`` but not its internal registers: on an ECP5 the product
then runs between fabric registers and closes at about 140 MHz on an LFE5U-25F-6 (nextpnr),
whereas a MULT18X18D with its input, pipeline and output registers enabled is no longer the
slowest path (DESIGN.md reports above 500 MHz for the primitive alone).
:class:`Multiplier` makes that mapping explicit and target-aware while keeping one behaviour:

* ``target="generic"``: ``a * b`` with ``input_regs`` and ``output_regs`` register stages;
  plain Verilog, simulatable anywhere.
* ``target="ecp5"``: the operands are cut into 18-bit limbs; each pair of limbs is one
  MULT18X18D with its A/B input, pipeline and output registers (3 cycles), followed by a
  fabric register (1 cycle): the route from a DSP output into the fabric took 1.1 to 1.4 ns
  in nextpnr on an LFE5U-25F, too long to share a cycle with an adder at 300 MHz. The partial
  products are summed by a binary tree of fabric adders with a register after each level; the
  low bits of a sum that only one term covers pass by its adder, which keeps the carry chains
  short.
  With ``split_adders=True`` the last level, the longest carry chain, is cut in two halves: the
  low half and its carry-out in one registered cycle, the high half with that carry in the next
  (one cycle more).
  With ``behavioural=True`` the same register structure is built from Amaranth arithmetic, for
  simulation (Yosys's ECP5 library has no simulation model of MULT18X18D, only a blackbox).

In every form, a product taken while ``en`` is high at ``latency`` enabled clock edges appears
on ``p``; all registers update only while ``en`` is high, so a global-stall pipeline passes
its stall as ``~en``. The registers have no reset: they carry payload, not valid bits.
"""

from amaranth.hdl import C, Cat, ClockSignal, Instance, Module, Mux, Signal, unsigned
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from fxshade.model.targets import MULTIPLIER_BUILDS, PLAIN_MAPPINGS, target as _target
from fxshade.model.tiling import square_plan

from .constmul import (constant_multiply, constant_multiply_latency,
                       pipelined_constant_multiply)
from .fixed import carry_add, narrow, register

__all__ = ["Multiplier", "Squarer", "square_multiplier", "multiplier_latency", "fabric_product",
           "fabric_latency", "build_product", "product_latency", "square_latency",
           "square_addend_fits", "rows_square", "MULTIPLIER_TARGETS", "ECP5_LIMB_BITS",
           "ECP5_DSP_LATENCY"]


#: The mappings :class:`Multiplier` builds (:data:`fxshade.model.targets.MULTIPLIER_BUILDS`).
MULTIPLIER_TARGETS = MULTIPLIER_BUILDS

_ECP5 = _target("ecp5")

#: The unsigned operand width of one MULT18X18D (``SIGNEDA = SIGNEDB = 0``): the width the
#: sizing search counts DSP blocks by (:attr:`fxshade.model.targets.Target.dsp_widths`).
ECP5_LIMB_BITS = _ECP5.dsp_widths[0]

#: Register stages of one ECP5 limb product: the MULT18X18D's A/B input, pipeline and output
#: registers (all of :attr:`~fxshade.model.targets.Target.dsp_registers`), and the fabric
#: register the product lands in.
ECP5_DSP_LATENCY = len(_ECP5.dsp_registers) + 1


def _check_width(name, value):
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 256:
        raise ValueError(f"{name} must be an int in [1, 256], not {value!r}")


def _limbs(width):
    """``(low bit, width)`` of each 18-bit limb of a ``width``-bit operand, low limb first."""
    return [(low, min(ECP5_LIMB_BITS, width - low)) for low in range(0, width, ECP5_LIMB_BITS)]


def _ecp5_tiles(a_width, b_width):
    return len(_limbs(a_width)) * len(_limbs(b_width))


def multiplier_latency(a_width, b_width, target="generic", input_regs=0, output_regs=0,
                       split_adders=False):
    """The latency of ``Multiplier(a_width, b_width, target=target, ...)``, without building it.

    Generic: ``input_regs + output_regs``; ECP5: :data:`ECP5_DSP_LATENCY` plus one cycle per
    level of the adder tree that sums the limb products, plus one with ``split_adders`` if
    there is a tree.
    """
    _check_width("a_width", a_width)
    _check_width("b_width", b_width)
    if target == "generic":
        return input_regs + output_regs
    if target == "ecp5":
        levels = (_ecp5_tiles(a_width, b_width) - 1).bit_length()
        return ECP5_DSP_LATENCY + levels + int(bool(split_adders) and levels > 0)
    raise ValueError(f"target must be one of {', '.join(map(repr, MULTIPLIER_TARGETS))}, "
                     f"not {target!r}")


def _square_row_levels(rows, sliced=False):
    """Registered levels of the squarer's fabric part: the gated rows, then their adder tree
    (one level at least, where ``aL ** 2`` is looked up), then with ``sliced`` the sum of the
    two slices' trees."""
    return 1 + max(1, (rows - 1).bit_length()) + bool(sliced) if rows else 0


def _gated_rows(value, bits):
    """``value`` where each bit of ``bits`` is set, else 0: one row per bit, low bit first.

    An AND with the bit, not a multiplexer to 0: Yosys would make the latter a row register's
    synchronous reset, which on ECP5 shares a LUT with the stall's clock enable and lengthens
    the stall's path."""
    return [value & bit.replicate(len(value)) for bit in bits]


def _square_rows(a, rows):
    """The rows of ``aH aL`` for ``a = aH 2**k + aL``, ``k = rows``: row ``i`` (to be shifted
    by ``i``) is ``aH`` where bit ``i`` of ``aL`` is set, else 0."""
    return _gated_rows(a[rows:], a[:rows])


def _low_square(low):
    """``aL ** 2``, ``2 len(aL)`` bits, as a table in LUTs, where ``aL * aL`` would be given a
    DSP block. Each bit is an OR of the codes that set it, not a multiplexer of constants,
    which Yosys would make a register's synchronous reset (see :func:`_gated_rows`)."""
    codes = range(1 << len(low))
    return Cat(*(Cat(*(low == code for code in codes if (code * code) >> bit & 1)).any()
                 for bit in range(2 * len(low))))


def _slice_cut(width, rows):
    """The bit of ``aH`` (``width - rows`` bits) where the sliced squarer cuts it."""
    return (width - rows + 1) // 2


def square_addend_fits(width, target, split_adders, addend):
    """Whether :func:`square_multiplier` ``(width, ...)`` takes ``addend``, a constant that it
    adds to the square at no cost: the one-block squarer with sliced rows (``split_adders``),
    where ``addend`` has no set bit below those of the high slice's rows (it then joins the low
    slice's carry into the high slice as wires), and the sum stays below ``2**(2 width)``. A
    rounding's half LSB usually fits."""
    if isinstance(addend, bool) or not isinstance(addend, int) or addend < 0:
        raise ValueError(f"addend must be a non-negative int, not {addend!r}")
    if addend == 0:
        return True
    if target not in MULTIPLIER_TARGETS or target == "generic" or not split_adders:
        return False
    plan = square_plan(width, target)
    if not plan.squarer or not plan.rows:
        return False
    low_bits = plan.rows + 1 + _slice_cut(width, plan.rows) + plan.rows
    return addend % (1 << low_bits) == 0 and ((1 << width) - 1) ** 2 + addend < 1 << (2 * width)


def square_latency(width, target="ecp5", split_adders=False):
    """The latency of :func:`square_multiplier` ``(width, target, ...)``, without building it.

    A square that the target's plan (:func:`fxshade.model.tiling.square_plan`) tiles as a
    product takes :func:`multiplier_latency`. The one-block squarer takes the DSP block's
    :data:`ECP5_DSP_LATENCY` (its fabric rows, registered and summed by a registered tree, run
    alongside and wait for it when shorter), plus one cycle for the sum of the two parts when
    there are rows, plus one with ``split_adders`` (that sum in two halves).
    """
    _check_width("width", width)
    plan = square_plan(width, target)
    if not plan.squarer or target == "generic":
        return multiplier_latency(width, width, target, split_adders=split_adders)
    if not plan.rows:
        return ECP5_DSP_LATENCY
    return (max(ECP5_DSP_LATENCY, _square_row_levels(plan.rows, split_adders)) + 1
            + int(bool(split_adders)))


def _check_multiplier(a_width, b_width, target, input_regs, output_regs, behavioural,
                      split_adders):
    _check_width("a_width", a_width)
    _check_width("b_width", b_width)
    if target not in MULTIPLIER_TARGETS:
        raise ValueError(f"target must be one of {', '.join(map(repr, MULTIPLIER_TARGETS))}"
                         f", not {target!r}")
    for name, value in (("input_regs", input_regs), ("output_regs", output_regs)):
        if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 4:
            raise ValueError(f"{name} must be an int in [0, 4], not {value!r}")
    if target != "generic" and (input_regs or output_regs):
        raise ValueError(f"input_regs and output_regs apply to the generic target only; the "
                         f"{target} target has the DSP's own registers")
    if target == "generic" and behavioural:
        raise ValueError("behavioural applies to the ecp5 target only (the generic target "
                         "is behavioural already)")
    if target == "generic" and split_adders:
        raise ValueError("split_adders applies to the ecp5 target only (the generic target "
                         "has no adder tree)")
    if not isinstance(split_adders, bool):
        raise ValueError(f"split_adders must be a bool, not {split_adders!r}")


class Multiplier(wiring.Component):
    """An unsigned ``a_width`` x ``b_width`` multiplier with a fixed latency.

    Parameters
    ----------
    a_width, b_width : int
        Operand widths, 1 to 256.
    target : str
        ``"generic"`` or ``"ecp5"`` (see the module documentation).
    input_regs, output_regs : int
        Generic target only: register stages before and after the product, 0 to 4 each.
    behavioural : bool
        ECP5 target only: build the DSP's register structure from Amaranth arithmetic instead
        of instantiating MULT18X18D, for simulation.
    split_adders : bool
        ECP5 target only: cut the last adder of the tree in two registered halves, with the
        carry between them registered; one cycle more when there is a tree.

    Attributes
    ----------
    latency : int
        Enabled clock edges from operands to product; 0 means combinational.
    dsp_blocks : int
        MULT18X18D instances (0 for the generic target).

    Members
    -------
    en : ``In(1)``
        Clock enable of every register.
    a : ``In(unsigned(a_width))``
    b : ``In(unsigned(b_width))``
    p : ``Out(unsigned(a_width + b_width))``
        ``a * b``, exact, ``latency`` enabled clock edges after ``a`` and ``b``.
    """

    def __new__(cls, a_width, b_width, *, target="generic", input_regs=0, output_regs=0,
                behavioural=False, split_adders=False, **kwargs):
        # Checked before Amaranth registers the object, so that a refused one does not linger
        # as an unused elaboratable.
        _check_multiplier(a_width, b_width, target, input_regs, output_regs, behavioural,
                          split_adders)
        return super().__new__(cls, **kwargs)

    def __init__(self, a_width, b_width, *, target="generic", input_regs=0, output_regs=0,
                 behavioural=False, split_adders=False):
        self._a_width = a_width
        self._b_width = b_width
        self._target = target
        self._input_regs = input_regs
        self._output_regs = output_regs
        self._behavioural = behavioural
        self._split_adders = split_adders
        super().__init__({
            "en": In(1),
            "a": In(unsigned(a_width)),
            "b": In(unsigned(b_width)),
            "p": Out(unsigned(a_width + b_width)),
        })

    @property
    def target(self):
        return self._target

    @property
    def tiles(self):
        """How many limb products the ECP5 mapping has (1 for the generic target)."""
        if self._target == "generic":
            return 1
        return _ecp5_tiles(self._a_width, self._b_width)

    @property
    def adder_levels(self):
        """Registered adder-tree levels after the DSPs (ECP5 target)."""
        return (self.tiles - 1).bit_length() if self._target != "generic" else 0

    @property
    def latency(self):
        return multiplier_latency(self._a_width, self._b_width, self._target, self._input_regs,
                                  self._output_regs, self._split_adders)

    @property
    def dsp_blocks(self):
        return 0 if self._target == "generic" else self.tiles

    def _register(self, m, value, name):
        return register(m, value, self.en, name)

    def elaborate(self, platform):
        m = Module()
        if self._target == "generic":
            a, b = self.a, self.b
            for index in range(self._input_regs):
                a = self._register(m, a, f"a_reg{index}")
                b = self._register(m, b, f"b_reg{index}")
            product = a * b
            for index in range(self._output_regs):
                product = self._register(m, product, f"p_reg{index}")
            m.d.comb += self.p.eq(product)
            return m

        terms = []  # (value, shift): the term is value << shift.
        for a_low, a_bits in _limbs(self._a_width):
            for b_low, b_bits in _limbs(self._b_width):
                a_limb = self.a[a_low:a_low + a_bits]
                b_limb = self.b[b_low:b_low + b_bits]
                name = f"tile_a{a_low}_b{b_low}"
                terms.append((self._tile(m, a_limb, b_limb, name), a_low + b_low))
        terms.sort(key=lambda term: term[1])
        level = 0
        while len(terms) > 1:
            summed = []
            for index in range(0, len(terms), 2):
                name = f"sum{level}_{index // 2}"
                if index + 1 == len(terms):
                    value, shift = terms[index]
                else:
                    (low, low_shift), (high, high_shift) = terms[index:index + 2]
                    gap = high_shift - low_shift
                    if gap >= len(low):
                        value = Cat(low, C(0, gap - len(low)), high)
                        if self._split_adders and len(terms) == 2:
                            # No adder to split: the cycle it would take is a plain register.
                            value = self._register(m, value, f"{name}_low")
                    elif self._split_adders and len(terms) == 2:
                        value = self._split_add(m, low[:gap], low[gap:], high,
                                                low_shift + gap, name)
                    else:
                        value = Cat(low[:gap], low[gap:] + high)
                    shift = low_shift
                summed.append((self._register(m, value, name), shift))
            terms = summed
            level += 1
        assert level == self.adder_levels
        value, shift = terms[0]
        # The sum of the partial products is the exact product, below 2**(a_width + b_width).
        m.d.comb += self.p.eq(Cat(C(0, shift), value)[:self._a_width + self._b_width])
        return m

    def _split_add(self, m, below, x, y, shift, name):
        """``Cat(below, x + y)``, ``x + y`` at bit ``shift`` of the product, one cycle later.

        The low half of the sum and its carry-out are registered with ``below`` and the
        operands' high halves; the high half adds that carry as its carry-in. The sum is
        truncated to the bits of the product above ``shift``, which hold all of it.
        """
        width = min(max(len(x), len(y)) + 1, self._a_width + self._b_width - shift)
        x, y = x[:width], y[:width]
        half = width // 2
        low = x[:half] + y[:half]
        # Only the operands' own bits are staged: their zero extension stays a constant.
        staged = self._register(m, Cat(low, x[half:], y[half:], below), f"{name}_low")
        x_bits, y_bits = max(0, len(x) - half), max(0, len(y) - half)
        low, carry = staged[:half], staged[half]
        x_high = staged[half + 1:half + 1 + x_bits]
        y_high = staged[half + 1 + x_bits:half + 1 + x_bits + y_bits]
        below = staged[half + 1 + x_bits + y_bits:]
        high = carry_add(m, Cat(y_high, C(0, width - half - y_bits)),
                         Cat(x_high, C(0, width - half - x_bits)), carry, f"{name}_high")
        return Cat(below, low, high[:width - half])

    def _select_add(self, m, below, x, y, shift, name):
        """``Cat(below, x + y)``, ``x + y`` at bit ``shift`` of the product, one cycle later,
        by carry chains a third of the sum long.

        The low third's sum, the middle third's for either carry into it and the high third's
        for either carry into it are registered with ``below``; the next column picks the
        middle third by the low third's carry (a LUT a bit) and the high third by the carry
        the picked middle third passes on (a LUT of the three carries, then a LUT a bit).
        """
        width = min(max(len(x), len(y)) + 1, self._a_width + self._b_width - shift)
        x, y = narrow(x, width), narrow(y, width)
        low_bits, mid_bits = width // 3, 2 * width // 3 - width // 3
        high_bits = width - low_bits - mid_bits
        cuts = [(0, low_bits), (low_bits, low_bits + mid_bits), (low_bits + mid_bits, width)]
        (x_low, y_low), (x_mid, y_mid), (x_high, y_high) = [(x[i:j], y[i:j]) for i, j in cuts]
        low = x_low + y_low
        mid = [x_mid + y_mid, carry_add(m, x_mid, y_mid, C(1, 1), f"{name}_mid1")]
        high = [x_high + y_high, carry_add(m, x_high, y_high, C(1, 1), f"{name}_high1")]
        staged = self._register(m, Cat(low[:low_bits + 1], mid[0][:mid_bits + 1],
                                       mid[1][:mid_bits + 1], high[0][:high_bits],
                                       high[1][:high_bits], below), f"{name}_select")
        fields = []
        at = 0
        for bits in (low_bits + 1, mid_bits + 1, mid_bits + 1, high_bits, high_bits,
                     len(below)):
            fields.append(staged[at:at + bits])
            at += bits
        low, mid0, mid1, high0, high1, below = fields
        carry_mid = low[low_bits]
        carry_high = Mux(carry_mid, mid1[mid_bits], mid0[mid_bits])
        return Cat(below, low[:low_bits], Mux(carry_mid, mid1[:mid_bits], mid0[:mid_bits]),
                   Mux(carry_high, high1, high0))

    def _tile(self, m, a_limb, b_limb, name):
        """One limb product through the MULT18X18D's three register stages and a landing one."""
        width = len(a_limb) + len(b_limb)
        if self._behavioural:
            a_reg = self._register(m, a_limb, f"{name}_a")
            b_reg = self._register(m, b_limb, f"{name}_b")
            pipe = self._register(m, a_reg * b_reg, f"{name}_pipe")
            out = self._register(m, pipe, f"{name}_out")
            return self._register(m, out, f"{name}_land")
        a_in = Signal(ECP5_LIMB_BITS, name=f"{name}_a_in")
        b_in = Signal(ECP5_LIMB_BITS, name=f"{name}_b_in")
        p_out = Signal(2 * ECP5_LIMB_BITS, name=f"{name}_p_out")
        product = Signal(unsigned(width), name=f"{name}_p")
        m.d.comb += [a_in.eq(a_limb), b_in.eq(b_limb), product.eq(p_out[:width])]
        landed = self._register(m, product, f"{name}_land")
        ports = {}
        for bit in range(ECP5_LIMB_BITS):
            ports[f"i_A{bit}"] = a_in[bit]
            ports[f"i_B{bit}"] = b_in[bit]
            ports[f"i_C{bit}"] = 0
        for bit in range(2 * ECP5_LIMB_BITS):
            ports[f"o_P{bit}"] = p_out[bit]
        for index in range(4):
            ports[f"i_CLK{index}"] = ClockSignal("sync") if index == 0 else 0
            ports[f"i_CE{index}"] = self.en if index == 0 else 0
            ports[f"i_RST{index}"] = 0
        m.submodules[name] = Instance(
            "MULT18X18D",
            p_REG_INPUTA_CLK="CLK0", p_REG_INPUTB_CLK="CLK0", p_REG_PIPELINE_CLK="CLK0",
            p_REG_OUTPUT_CLK="CLK0", p_REG_INPUTA_CE="CE0", p_REG_INPUTB_CE="CE0",
            p_REG_PIPELINE_CE="CE0", p_REG_OUTPUT_CE="CE0", p_GSR="DISABLED",
            p_RESETMODE="SYNC",
            i_SIGNEDA=0, i_SIGNEDB=0, i_SOURCEA=0, i_SOURCEB=0,
            **ports)
        return landed


class Squarer(Multiplier):
    """An unsigned ``width``-bit square on one DSP block plus fabric rows, with a fixed latency.

    With ``a = aH 2**k + aL``, ``aH`` the top bits that the block squares and ``aL`` the ``k``
    low bits (:func:`fxshade.model.tiling.square_plan`)::

        a**2 = (aH**2 2**(2k) + aL**2) + aH aL 2**(k + 1)

    ``aL**2 < 2**(2k)``, so the first term is the block's square beside ``aL**2`` (a table
    in LUTs): wires. ``aH aL`` is ``k`` rows, row ``i`` ``aH`` shifted by ``i`` where bit
    ``i`` of ``aL`` is set, so that each carry chain of their sum spans ``aH``'s bits, not
    the whole operand's; the rows are registered before the first adder, then summed by a
    registered adder tree alongside the block's registers (``aL**2`` looked up in its first
    column), and the two terms are added in one last registered column. The result is
    ``a * a + addend`` exactly.

    With ``split_adders`` every chain spans about a third of the square or less: ``aH`` is
    cut in two slices whose rows are summed apart, joined in one more column (where
    ``addend`` comes in as wires); and the last sum is three chains of a third, the upper two
    for either carry into them, chosen in a column of their own.

    Parameters
    ----------
    width : int
        Bits of ``a``; the target's plan must be the one-block squarer
        (:attr:`~fxshade.model.tiling.SquarePlan.squarer`): use :func:`square_multiplier`,
        which falls back to a tiled :class:`Multiplier` otherwise.
    target : str
        ``"ecp5"``.
    behavioural : bool
        Build the block's register structure from Amaranth arithmetic, for simulation.
    split_adders : bool
        The sliced rows and the carry-selected last sum (two cycles more, one where the block
        is slower than the rows).
    addend : int
        A constant added to the square (a rounding's half LSB), where
        :func:`square_addend_fits`; 0 otherwise.

    Members
    -------
    en : ``In(1)``
        Clock enable of every register.
    a : ``In(unsigned(width))``
    p : ``Out(unsigned(2 * width))``
        ``a * a + addend``, ``latency`` enabled clock edges after ``a``.
    """

    def __new__(cls, width, *, target="ecp5", behavioural=False, split_adders=False,
                addend=0, **kwargs):
        _check_multiplier(width, width, target, 0, 0, behavioural, split_adders)
        if target == "generic":
            raise ValueError("target must name DSP blocks for a Squarer, not 'generic' (the "
                             "generic target leaves a * a to synthesis)")
        if not square_plan(width, target).squarer:
            raise ValueError(f"a {width}-bit square does not fit one {target} DSP block and "
                             f"its fabric rows; use square_multiplier()")
        if not square_addend_fits(width, target, split_adders, addend):
            raise ValueError(f"addend {addend} does not fit the {width}-bit squarer's rows "
                             f"(split_adders={split_adders}): see square_addend_fits()")
        return wiring.Component.__new__(cls, **kwargs)

    def __init__(self, width, *, target="ecp5", behavioural=False, split_adders=False,
                 addend=0):
        self._a_width = self._b_width = width
        self._target = target
        self._input_regs = self._output_regs = 0
        self._behavioural = behavioural
        self._split_adders = split_adders
        self._addend = addend
        self._plan = square_plan(width, target)
        wiring.Component.__init__(self, {
            "en": In(1),
            "a": In(unsigned(width)),
            "p": Out(unsigned(2 * width)),
        })

    @property
    def plan(self):
        """The :class:`~fxshade.model.tiling.SquarePlan`."""
        return self._plan

    @property
    def tiles(self):
        return 1

    @property
    def adder_levels(self):
        return _square_row_levels(self._plan.rows, self._split_adders)

    @property
    def latency(self):
        return square_latency(self._a_width, self._target, self._split_adders)

    @property
    def dsp_blocks(self):
        return 1

    def elaborate(self, platform):
        m = Module()
        width, rows = self._a_width, self._plan.rows
        high = self.a[rows:]
        square = self._tile(m, high, high, "tile_high")
        if not rows:
            m.d.comb += self.p.eq(square)
            return m
        # With split_adders, aH is cut in two slices whose rows are summed apart, so that each
        # chain spans half of aH; one more column adds the low slice's bits above the cut into
        # the high slice's sum.
        cut = _slice_cut(width, rows) if self._split_adders else width - rows
        slices = [(0, cut)] + ([(cut, width - rows)] if self._split_adders else [])
        sums = []
        for low_bit, high_bit in slices:
            terms = []
            for index, row in enumerate(_square_rows(self.a, rows)):
                name = f"row{index}" if len(slices) == 1 else f"row{index}_b{low_bit}"
                gated = Signal(high_bit - low_bit, name=name)
                m.d.comb += gated.eq(row[low_bit:high_bit])
                terms.append((self._register(m, gated, f"{name}_reg"), index))
            sums.append(self._sum_rows(m, terms, "rows" if len(slices) == 1 else
                                       f"rows_b{low_bit}"))
        # aL ** 2 is looked up from a registered aL, so that no path has both the table and
        # the carry chain of the rounding before the squarer; it waits with the rows.
        low_square = _low_square(self._register(m, self.a[:rows], "low_reg"))
        for level in range(1, self.adder_levels):
            low_square = self._register(m, low_square, f"rows{level}_low_square")
        # The addend, at the rows' bit 0 (the product's bit k + 1), joins the low slice's bits
        # above the cut (aL's k bits wide at most) as wires: square_addend_fits.
        addend = self._addend >> (rows + 1)
        if len(slices) == 1:
            value = sums[0]
        else:
            carried = Cat(narrow(sums[0][cut:], rows), C(addend >> (cut + rows)))
            value = self._register(m, Cat(sums[0][:cut], sums[1] + carried), "rows_merge")
        # The rows are ready after `adder_levels` columns, the block's square after
        # ECP5_DSP_LATENCY: the earlier waits for the later.
        for index in range(self.adder_levels, ECP5_DSP_LATENCY):
            value = self._register(m, value, f"rows_wait{index}")
            low_square = self._register(m, low_square, f"low_square_wait{index}")
        for index in range(ECP5_DSP_LATENCY, self.adder_levels):
            square = self._register(m, square, f"square_wait{index}")
        # a**2 = aH**2 2**(2k) + aL**2 + aH aL 2**(k + 1), and aL**2 < 2**(2k): the first two
        # are wires side by side; aH aL < 2**(width), its sum with them below 2**(2 width).
        base = Cat(low_square, square)
        rows_bound = ((1 << (width - rows)) - 1) * ((1 << rows) - 1) + addend
        product_rows = narrow(value, rows_bound.bit_length())
        if self._split_adders:
            total = self._select_add(m, base[:rows + 1], base[rows + 1:], product_rows,
                                     rows + 1, "sum")
        else:
            total = Cat(base[:rows + 1], base[rows + 1:] + product_rows)
        product = self._register(m, narrow(total, len(self.p)), "sum")
        m.d.comb += self.p.eq(product)
        return m

    def _sum_rows(self, m, terms, name):
        """The sum of ``terms`` (``(row, shift)``, the first at shift 0) by a binary tree with
        a register after each level, one level at least (the table's column)."""
        level = 1
        while len(terms) > 1 or level == 1:
            summed = []
            for index in range(0, len(terms), 2):
                if index + 1 == len(terms):
                    value, shift = terms[index]
                else:
                    (lower, low_shift), (upper, high_shift) = terms[index:index + 2]
                    gap = high_shift - low_shift
                    value = Cat(lower[:gap], lower[gap:] + upper)
                    shift = low_shift
                summed.append((self._register(m, value, f"{name}{level}_{index // 2}"), shift))
            terms = summed
            level += 1
        value, shift = terms[0]
        assert shift == 0 and level == _square_row_levels(self._plan.rows), (shift, level)
        return value


def square_multiplier(width, *, target, behavioural=False, split_adders=False, addend=0):
    """The squarer of ``width`` bits that ``target``'s plan calls for: a :class:`Squarer`, or
    a tiled :class:`Multiplier` (whose ``b`` the caller ties to ``a``) when the square does not
    fit one block and its rows. Its ``latency`` is :func:`square_latency`. A non-zero
    ``addend`` needs the :class:`Squarer` (:func:`square_addend_fits`)."""
    if target != "generic" and square_plan(width, target).squarer:
        return Squarer(width, target=target, behavioural=behavioural, split_adders=split_adders,
                       addend=addend)
    if addend:
        raise ValueError(f"a {width}-bit square on {target!r} is a tiled product, which takes "
                         f"no addend")
    return Multiplier(width, width, target=target, behavioural=behavioural,
                      split_adders=split_adders)


def rows_square(a, target):
    """``a * a`` as an Amaranth value, by ``target``'s squarer plan, in one column: the top
    bits' product left to synthesis (one inferred DSP block) plus the fabric rows
    ``aL (aH 2**(k + 1) + aL)``, row ``i`` the wires ``aH``, a zero bit, ``aL`` where bit ``i``
    of ``aL`` is set; a plain ``a * a`` when the plan has no rows. Exact.

    Unlike :class:`Squarer`, no table of ``aL**2``: in one column it would be a LUT before the
    first carry chain.
    """
    width = len(a)
    plan = square_plan(width, target)
    if not plan.squarer or not plan.rows:
        return a * a
    low, high = a[:plan.rows], a[plan.rows:]
    total = (high * high) << (2 * plan.rows)
    for index, row in enumerate(_gated_rows(Cat(low, C(0, 1), high), low)):
        total = total + (row << index)
    return total[:2 * width]


def fabric_latency(b_width, registered_rows=False):
    """Enabled clock edges of :func:`fabric_product` with a ``b_width``-bit narrow operand:
    one per level of its adder tree (the gated rows and the first level in the first), and
    one more with ``registered_rows``."""
    return max(1, (b_width - 1).bit_length()) + bool(registered_rows)


def fabric_product(m, a, b, *, enable, name, registered_rows=False):
    """``a * b`` as gated rows of ``a``, one per bit of ``b`` (the narrow operand, such as a
    colour code), summed by a binary tree with a register after each level, under the clock
    enable ``enable``: no DSP block on any target, one carry chain a column. Exact,
    ``len(a) + len(b)`` bits, :func:`fabric_latency` edges after the operands.

    With ``registered_rows`` the gated rows are registered before the first adder, so that
    no path has both the gates (and the operands' fan-out to them) and a carry chain."""
    width = len(a) + len(b)
    gated = _gated_rows(a, b)
    if registered_rows:
        gated = [register(m, row, enable, f"{name}_row{index}") for index, row in enumerate(gated)]
    rows = [row << index for index, row in enumerate(gated)]
    level = 0
    while len(rows) > 1 or level == 0:
        sums = [rows[i] + rows[i + 1] if i + 1 < len(rows) else rows[i]
                for i in range(0, len(rows), 2)]
        rows = [register(m, narrow(value, min(len(value), width)), enable,
                         f"{name}_l{level}_{index}") for index, value in enumerate(sums)]
        level += 1
    assert level + registered_rows == fabric_latency(len(b), registered_rows), (level, len(b))
    return narrow(rows[0], width)


def product_latency(spec, pipeline):
    """The latency :func:`build_product` gives the multiplication ``spec`` under the
    :class:`~fxshade.model.config.Pipeline` ``pipeline``, without building it."""
    mapping = pipeline.multiplier
    if spec.variable and spec.fabric:
        return fabric_latency(spec.b_width, pipeline.split_adders)
    if not spec.variable and pipeline.split_adders:
        return constant_multiply_latency(spec.constant, spec.a_width)
    if not spec.variable or mapping == "generic" or mapping in PLAIN_MAPPINGS:
        return 0
    if spec.square:
        return square_latency(spec.a_width, mapping, pipeline.split_adders)
    return multiplier_latency(spec.a_width, spec.b_width, mapping,
                              split_adders=pipeline.split_adders)


def build_product(m, spec, a, b=None, *, mapping, enable, behavioural=False, split_adders=False,
                  addend=0, name):
    """The multiplication ``spec`` (a :class:`~fxshade.model.config.Multiplication`) of ``a``
    and ``b`` (None for a product by the record's constant), built as the multiplier mapping
    ``mapping`` calls for, plus the constant ``addend`` of a square where
    :func:`square_addend_fits` (else ``addend`` must be 0).

    Returns
    -------
    value : Value
        The exact unsigned product (plus ``addend``).
    latency : int
        Enabled clock edges from the operands to ``value``: 0 for a combinational product (a
        constant's shifts and adds, fabric rows, an inferred product), else that of the DSP
        multiplier, added to ``m`` as the submodule ``name`` under the clock enable ``enable``.
    """
    assert len(a) == spec.a_width, (name, len(a), spec)
    if addend and not (spec.square and spec.variable and mapping not in PLAIN_MAPPINGS
                       and square_addend_fits(len(a), mapping, split_adders, addend)):
        raise ValueError(f"{name}: the addend {addend} does not fit this product's build")
    if not spec.variable:
        assert b is None, name
        if split_adders:
            return (pipelined_constant_multiply(m, a, spec.constant, enable=enable, name=name),
                    constant_multiply_latency(spec.constant, len(a)))
        return constant_multiply(a, spec.constant), 0
    assert len(b) == spec.b_width, (name, len(b), spec)
    if spec.fabric:
        return (fabric_product(m, a, b, enable=enable, name=name, registered_rows=split_adders),
                fabric_latency(len(b), split_adders))
    if mapping == "generic":
        return a * b, 0
    if mapping in PLAIN_MAPPINGS:
        # ice40, xilinx: inferred products, squares by the target's plan.
        return (rows_square(a, mapping) if spec.square else a * b), 0
    if spec.square:
        # One DSP block and fabric rows where the target's plan allows it.
        multiplier = square_multiplier(len(a), target=mapping, behavioural=behavioural,
                                       split_adders=split_adders, addend=addend)
    else:
        multiplier = Multiplier(len(a), len(b), target=mapping, behavioural=behavioural,
                                split_adders=split_adders)
    m.submodules[name] = multiplier
    m.d.comb += [multiplier.en.eq(enable), multiplier.a.eq(a)]
    if not isinstance(multiplier, Squarer):
        m.d.comb += multiplier.b.eq(b)
    return multiplier.p, multiplier.latency

