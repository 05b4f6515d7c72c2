"""A hardware cost model of the operation counts: what each formula's operations cost in LUT
sites and DSP blocks of one FPGA family, so that a chart can rank formulas by cost rather
than by how many operations they have (a divider costs far more than an adder).

The model prices one ``w``-bit operation (``w`` the operand width) on a
:class:`~fxshade.model.targets.Target`, from its DSP operand widths and its carry cells:

* multiplication, squaring: ``ceil(w / a) * ceil(w / b)`` DSP blocks (``a``, ``b`` the
  block's unsigned operand widths), no LUT site;
* addition, comparison: one carry chain of ``w`` bits, ``w`` LUT sites (an ECP5 CCU2C adds
  two bits and occupies two LUT sites; where carry cells take no site of their own, one LUT
  per bit);
* shift by a constant: wiring, free;
* division: a restoring divider with ``w`` quotient bits, each a ``w``-bit trial subtraction
  and a ``w``-bit select: ``2 w**2`` LUT sites (the structure of
  :class:`~fxshade.hdl.baselines.PipelinedDivider`);
* transcendental (``exp2``, ``log2``): assumed a digit recurrence of ``w`` shift-and-add
  steps of ``w`` bits (as CORDIC or BKM): ``w**2`` LUT sites. The library builds no such
  unit: this weight is an assumption, not a measurement.

Registers (pipelining) are not counted. The numbers are a ranking aid; ``fxshade compare``
measures synthesized designs.
"""

import math
from dataclasses import dataclass

from fxshade.model.targets import target as find_target

__all__ = ["OPERATION_KINDS", "OperationCost", "operation_costs", "formula_cost",
           "cost_model_words"]


#: The operation kinds of :class:`~fxshade.model.opcount.OpCount`, cheapest first.
OPERATION_KINDS = ("shifts", "comparisons", "additions", "multiplications", "squarings",
                   "divisions", "transcendental")


@dataclass(frozen=True)
class OperationCost:
    """The cost of one operation: LUT sites and DSP blocks."""
    luts: int
    dsps: int


def operation_costs(target="ecp5", width=18):
    """The :class:`OperationCost` of one ``width``-bit operation of each kind on ``target``.

    Parameters
    ----------
    target : str
        A name of :data:`~fxshade.model.targets.TARGETS`.
    width : int
        Operand width in bits, 2 to 64.

    Returns
    -------
    dict
        Operation kind (:data:`OPERATION_KINDS`) -> :class:`OperationCost`.
    """
    family = find_target(target)
    if isinstance(width, bool) or not isinstance(width, int) or not 2 <= width <= 64:
        raise ValueError(f"width must be an int in [2, 64], not {width!r}")
    a, b = family.dsp_widths
    dsps = math.ceil(width / a) * math.ceil(width / b)
    if family.carry_lut_sites:
        # One carry cell adds two bits and occupies carry_lut_sites LUT sites.
        carry = math.ceil(width / 2) * family.carry_lut_sites
    else:
        carry = width
    return {"shifts": OperationCost(0, 0), "comparisons": OperationCost(carry, 0),
            "additions": OperationCost(carry, 0), "multiplications": OperationCost(0, dsps),
            "squarings": OperationCost(0, dsps),
            "divisions": OperationCost(width * (carry + width), 0),
            "transcendental": OperationCost(width * carry, 0)}


def formula_cost(count, costs):
    """LUT sites and DSP blocks of one evaluation, by kind.

    Parameters
    ----------
    count : mapping
        Operation kind -> how many (an :meth:`OpCount.to_dict
        <fxshade.model.opcount.OpCount.to_dict>` or a table row of it).
    costs : dict
        From :func:`operation_costs`.

    Returns
    -------
    dict
        ``{"luts": {kind: sites}, "dsps": {kind: blocks}}`` over :data:`OPERATION_KINDS`.
    """
    return {"luts": {kind: count[kind] * costs[kind].luts for kind in OPERATION_KINDS},
            "dsps": {kind: count[kind] * costs[kind].dsps for kind in OPERATION_KINDS}}


def cost_model_words(costs, target="ecp5", width=18):
    """The weights of :func:`operation_costs`, in one line, for a chart or a table caption."""
    family = find_target(target)
    mul = costs["multiplications"]
    return (f"cost model, {target} at {width} bits: multiply or square {mul.dsps} "
            f"{family.dsp_block}; add or compare {costs['additions'].luts} LUT sites; "
            f"shift 0; divide {costs['divisions'].luts} LUT sites (restoring, {width} "
            f"stages); exp2/log2 {costs['transcendental'].luts} LUT sites (assumed)")
