"""The cost model of the operation counts, against counts priced by hand."""

import pytest

from fxshade.model import OPERATION_COUNTS
from fxshade.sim.reports.opcost import (OPERATION_KINDS, cost_model_words, formula_cost,
                                        operation_costs)


def _total(name, costs):
    cost = formula_cost(OPERATION_COUNTS[name].to_dict(), costs)
    return sum(cost["luts"].values()), sum(cost["dsps"].values())


def test_ecp5_prices_at_18_bits():
    costs = operation_costs("ecp5", 18)
    # 9 CCU2C of 2 LUT sites per 18-bit adder; one MULT18X18D per 18 x 18 product.
    assert costs["additions"].luts == 18 and costs["multiplications"].dsps == 1
    assert costs["divisions"].luts == 18 * (18 + 18) and costs["shifts"].luts == 0
    # seed: 2 additions, 1 comparison, 1 multiplication, 4 squarings, 1 shift.
    assert _total("seed", costs) == (3 * 18, 5)
    # schlick: 2 additions and a division; 1 multiplication.
    assert _total("schlick", costs) == (2 * 18 + 648, 1)
    assert _total("schlick", costs)[0] > 10 * _total("seed", costs)[0]
    words = cost_model_words(costs, "ecp5", 18)
    assert "1 MULT18X18D" in words and "divide 648 LUT sites" in words


def test_other_targets_and_widths():
    # An SB_MAC16 takes 16 x 16: an 18-bit product needs 2 x 2 of them; no carry LUT sites.
    ice40 = operation_costs("ice40", 18)
    assert ice40["squarings"].dsps == 4 and ice40["additions"].luts == 18
    # DSP48E1 unsigned 24 x 17: 24 x 24 is 1 x 2 blocks.
    assert operation_costs("xilinx", 24)["multiplications"].dsps == 2
    assert operation_costs("ecp5", 9)["additions"].luts == 10  # 5 CCU2C
    assert set(operation_costs()) == set(OPERATION_KINDS)
    for bad in (1, 65, 18.0, True):
        with pytest.raises(ValueError, match="width must be an int in \\[2, 64\\]"):
            operation_costs("ecp5", bad)
    with pytest.raises(ValueError, match="target must be one of"):
        operation_costs("stratix", 18)
