"""How a product is tiled onto a target's DSP blocks: the plan that the RTL builds and that
sizing prices, so that the search sees the real cost of a width.

A product of two variables is cut into limbs of the DSP block's unsigned operand widths
(:attr:`fxshade.model.targets.Target.dsp_widths`), one block per pair of limbs. A square is
cheaper: with ``a = aH 2**k + aL`` and ``aL < 2**k``,

    a**2 = (aH**2 2**(2k) + aL**2) + aH aL 2**(k + 1)

and ``aL**2 < 2**(2k)``, so the first term is the block's square beside a small table: wires.
The second term is ``k`` gated copies of ``aH``, rows summed in the fabric. A square of up to
``dsp_width + fabric_rows`` bits then takes one block for ``aH**2`` (``aH`` the top
``dsp_width`` bits) and ``k`` fabric rows; a wider one is tiled as a product. The identity is
exact: the squarer's output equals ``a * a`` bit for bit. (Squarer symmetry and tilings onto
DSP blocks plus fabric: de Dinechin and Pasca, FPL 2009; Kumm et al., ARITH 2017.)
"""

import math
from dataclasses import dataclass

from .targets import target as _target

__all__ = ["FABRIC_ROWS", "SquarePlan", "square_plan", "product_dsp_blocks", "dsp_blocks"]


#: The most low bits a square leaves to fabric rows (each row is a gated copy of ``aH``, and
#: ``aL**2`` a table of ``2**k`` entries): more rows cost more LUTs than a block saves.
FABRIC_ROWS = 8


@dataclass(frozen=True)
class SquarePlan:
    """A square of ``width`` bits on a target.

    Attributes
    ----------
    width : int
    high_bits : int
        Bits of ``aH``, the part squared in one DSP block (``width`` when no rows are needed).
    rows : int
        ``k``: the low bits ``aL``, each a fabric row; 0 when the square fits one block.
    dsp_blocks : int
        DSP blocks: 1 with rows, else those of the product ``a * a``.
    """
    width: int
    high_bits: int
    rows: int
    dsp_blocks: int

    @property
    def squarer(self):
        """Whether the plan is the one-block squarer (else a tiled product)."""
        return self.dsp_blocks == 1


def product_dsp_blocks(a_width, b_width, target):
    """DSP blocks of ``target`` that an unsigned ``a_width`` x ``b_width`` product takes: the
    operands cut into limbs of the block's widths, in whichever orientation needs fewer."""
    da, db = _target(target).dsp_widths
    a, b = a_width, b_width
    return min(math.ceil(a / da) * math.ceil(b / db), math.ceil(a / db) * math.ceil(b / da))


def square_plan(width, target):
    """The :class:`SquarePlan` of a ``width``-bit unsigned square on ``target``.

    Raises
    ------
    ValueError
        For a width outside [1, 256] or an unknown target.
    """
    if isinstance(width, bool) or not isinstance(width, int) or not 1 <= width <= 256:
        raise ValueError(f"width must be an int in [1, 256], not {width!r}")
    high = min(_target(target).dsp_widths)
    if width <= high:
        return SquarePlan(width, width, 0, 1)
    rows = width - high
    if rows <= FABRIC_ROWS:
        return SquarePlan(width, high, rows, 1)
    return SquarePlan(width, width, 0, product_dsp_blocks(width, width, target))


def dsp_blocks(a_width, b_width, target, *, square=False):
    """DSP blocks of ``target`` that a product (or, with ``square``, a square, ``a_width ==
    b_width``) takes, by the tiling the RTL builds."""
    if square:
        if a_width != b_width:
            raise ValueError(f"a square has equal operand widths, not {a_width} and {b_width}")
        return square_plan(a_width, target).dsp_blocks
    return product_dsp_blocks(a_width, b_width, target)
