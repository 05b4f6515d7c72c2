"""The tiling plans that the RTL builds and sizing prices."""

import pytest

from fxshade.model.tiling import FABRIC_ROWS, dsp_blocks, product_dsp_blocks, square_plan


def test_square_plans_on_ecp5():
    assert square_plan(18, "ecp5") == square_plan(18, "ecp5").__class__(18, 18, 0, 1)
    plan = square_plan(23, "ecp5")
    assert (plan.high_bits, plan.rows, plan.dsp_blocks, plan.squarer) == (18, 5, 1, True)
    wide = square_plan(18 + FABRIC_ROWS + 1, "ecp5")
    assert not wide.squarer and wide.dsp_blocks == product_dsp_blocks(wide.width, wide.width,
                                                                      "ecp5") == 4


@pytest.mark.parametrize("target,high", [("ecp5", 18), ("ice40", 16), ("xilinx", 17)])
def test_a_square_takes_one_block_up_to_its_rows(target, high):
    for width in range(1, high + FABRIC_ROWS + 1):
        assert dsp_blocks(width, width, target, square=True) == 1
        assert square_plan(width, target).rows == max(0, width - high)
    assert dsp_blocks(high + 1, high + 1, target) > 1  # as a product: more blocks


def test_bad_arguments():
    with pytest.raises(ValueError, match="width must be an int in \\[1, 256\\]"):
        square_plan(0, "ecp5")
    with pytest.raises(ValueError, match="target must be one of"):
        square_plan(20, "gowin")
    with pytest.raises(ValueError, match="equal operand widths"):
        dsp_blocks(20, 21, "ecp5", square=True)
