import pytest

from fxshade.model.targets import (LONE_MULTIPLIER_BITS, MULTIPLIER_MAPPINGS, TARGETS, Target,
                                   target)


def test_families_and_their_dsp_blocks():
    assert list(TARGETS) == ["ecp5", "ice40", "xilinx"]
    assert all(isinstance(t, Target) and t.name == name for name, t in TARGETS.items())
    assert {name: (t.dsp_block, t.dsp_widths) for name, t in TARGETS.items()} == {
        "ecp5": ("MULT18X18D", (18, 18)), "ice40": ("SB_MAC16", (16, 16)),
        "xilinx": ("DSP48E1", (24, 17))}
    assert target("ecp5").dsp_registers == ("input", "pipeline", "output")
    assert LONE_MULTIPLIER_BITS == 18
    assert MULTIPLIER_MAPPINGS == ("generic", "ecp5", "ice40", "xilinx")


def test_devices_capacities_and_defaults():
    ecp5, ice40, xilinx = (target(name) for name in ("ecp5", "ice40", "xilinx"))
    assert [ecp5.dsp_capacity(d) for d in ecp5.devices] == [28, 28, 72, 156]
    assert ice40.dsp_capacity("up5k") == ice40.dsp_capacity("u4k") == 8
    assert ice40.dsp_capacity("hx8k") is None and xilinx.dsp_capacity("xc7") is None
    assert (ecp5.default_device, ecp5.default_package("25k"), ecp5.default_speed) == \
        ("25k", "CABGA256", "6")
    assert ecp5.default_package("85k") == "CABGA381"
    assert (ice40.default_device, ice40.default_package("up5k")) == ("up5k", "sg48")
    assert xilinx.default_device == "xc7"
    assert (ecp5.freq_mhz, ice40.freq_mhz, xilinx.freq_mhz) == (400.0, 100.0, None)
    assert ecp5.place_and_route and ice40.place_and_route and not xilinx.place_and_route
    for t in TARGETS.values():
        assert t.default_device in t.devices
        assert {d for d, _ in t.dsp_capacities} <= set(t.devices)


@pytest.mark.parametrize("name, cells", [
    ("ecp5", {"LUT4": "luts", "TRELLIS_DPR16X4": "luts", "CCU2C": "carry",
              "TRELLIS_FF": "ffs", "MULT18X18D": "dsps", "ALU54B": None, "SB_LUT4": None}),
    ("ice40", {"SB_LUT4": "luts", "SB_CARRY": "carry", "SB_DFFE": "ffs",
               "SB_MAC16": "dsps", "LUT4": None}),
    ("xilinx", {"LUT6": "luts", "LUT": None, "SRL16E": "luts", "RAM32M": "luts",
                "CARRY4": "carry", "FDRE": "ffs", "DSP48E1": "dsps", "BUFG": None}),
])
def test_cell_classes(name, cells):
    assert {cell: target(name).cell_class(cell) for cell in cells} == cells


def test_unknown_target_names_the_allowed_ones():
    with pytest.raises(ValueError, match="target must be one of ecp5, ice40, xilinx, "
                                         "not 'gowin'"):
        target("gowin")
