"""The synthesis flow: parsing of Yosys and nextpnr results, devices, one small real Yosys run,
and (slow) place and route of the designs."""

import json

import pytest
from amaranth.back import verilog
from amaranth.hdl import Elaboratable, Module, Signal

from fxshade.sim.synthesis.synth import (Device, SynthError, count_resources, default_device,
                               ice40_pin_wrapper, netlist_cells, parse_nextpnr_report,
                               parse_yosys_stat, synthesize)


STAT = json.dumps({
    "creator": "Yosys 0.70",
    "modules": {
        "\\top": {"num_cells": 9, "num_cells_by_type": {"LUT4": 3, "CCU2C": 2,
                                                         "TRELLIS_FF": 3, "MULT18X18D": 1}},
        "\\top.sub": {"num_cells": 2, "num_cells_by_type": {"$div": 1, "$add": 1}},
    },
    "design": {"num_cells_by_type": {"LUT4": 3, "CCU2C": 2, "TRELLIS_FF": 3,
                                     "MULT18X18D": 1, "PFUMX": 1}},
})

REPORT = json.dumps({
    "fmax": {"clk": {"achieved": 142.775, "constraint": 400}},
    "utilization": {"TRELLIS_COMB": {"used": 12, "available": 24288},
                    "MULT18X18D": {"used": 1, "available": 28}},
})


def test_parse_yosys_stat():
    assert parse_yosys_stat(STAT)["PFUMX"] == 1
    assert parse_yosys_stat(STAT, "top.sub") == {"$div": 1, "$add": 1}
    assert parse_yosys_stat(STAT, "\\top")["LUT4"] == 3
    with pytest.raises(ValueError, match="not in the design"):
        parse_yosys_stat(STAT, "nothing")
    no_design = json.loads(STAT)
    del no_design["design"]
    assert parse_yosys_stat(json.dumps(no_design))["$div"] == 1


def test_parse_nextpnr_report():
    report = parse_nextpnr_report(REPORT)
    assert report["fmax_mhz"] == pytest.approx(142.775)
    assert report["utilization"]["MULT18X18D"] == (1, 28)
    assert parse_nextpnr_report("{}")["fmax_mhz"] is None


def test_count_resources():
    ecp5 = count_resources("ecp5", parse_yosys_stat(STAT))
    assert (ecp5["luts"], ecp5["carry"], ecp5["ffs"], ecp5["dsps"]) == (3, 2, 3, 1)
    assert ecp5["logic"] == 3 + 2 * 2 and ecp5["other"] == {"PFUMX": 1}
    ice40 = count_resources("ice40", {"SB_LUT4": 5, "SB_CARRY": 2, "SB_DFFE": 3, "SB_DFF": 1,
                                      "SB_MAC16": 2})
    assert (ice40["luts"], ice40["carry"], ice40["ffs"], ice40["dsps"], ice40["logic"]) \
        == (5, 2, 4, 2, 5)
    xilinx = count_resources("xilinx", {"LUT2": 2, "LUT6": 1, "SRL16E": 1, "CARRY4": 3,
                                        "FDRE": 7, "DSP48E1": 2, "MUXF7": 1})
    assert (xilinx["luts"], xilinx["carry"], xilinx["ffs"], xilinx["dsps"]) == (4, 3, 7, 2)
    assert xilinx["other"] == {"MUXF7": 1}
    with pytest.raises(ValueError, match="family"):
        count_resources("gowin", {})


def test_devices():
    assert default_device("ecp5") == Device("ecp5", "25k", "CABGA256", "6")
    assert default_device("ecp5", "85k").package == "CABGA381"
    assert default_device("ice40") == Device("ice40", "up5k", "sg48")
    assert default_device("xilinx").device == "xc7"
    assert default_device("ecp5").dsp_capacity == 28
    with pytest.raises(ValueError, match="speed"):
        default_device("ecp5", speed=9)
    with pytest.raises(ValueError, match="device for ecp5"):
        default_device("ecp5", "100k")
    with pytest.raises(ValueError, match="target"):
        default_device("gowin")
    with pytest.raises(ValueError, match="package and speed"):
        default_device("xilinx", package="x")


def test_ice40_pin_wrapper():
    text = ice40_pin_wrapper("unit", {"clk": ("input", 1), "rst": ("input", 1),
                                      "a": ("input", 3), "b": ("input", 2),
                                      "y": ("output", 4)})
    assert "module pin_wrapper(input clk, input rst, input sin, output sout);" in text
    assert ".a(shift_in[2:0])" in text and ".b(shift_in[4:3])" in text
    assert "shift_out <= sin ? {w_y}" in text


class SmallMultiplier(Elaboratable):
    """A registered 8 x 8 multiplier: the smallest design with a DSP and registers."""

    def __init__(self):
        self.a = Signal(8, name="a")
        self.b = Signal(8, name="b")
        self.p = Signal(16, name="p")

    def elaborate(self, platform):
        m = Module()
        a, b = Signal(8), Signal(8)
        m.d.sync += [a.eq(self.a), b.eq(self.b), self.p.eq(a * b)]
        return m


def small_verilog():
    top = SmallMultiplier()
    return verilog.convert(top, name="small", ports=[top.a, top.b, top.p], emit_src=False)


def test_small_yosys_run(tmp_path):
    # One real Yosys run (seconds once YoWASP's WebAssembly is compiled and cached).
    result = synthesize(small_verilog(), "small", default_device("ecp5"), tmp_path,
                        latency_cycles=2, place_and_route=False, progress=lambda _: None)
    assert result.dsps == 1 and result.ffs == 32 and result.latency_cycles == 2
    assert (tmp_path / "yosys.log").exists()
    assert "place and route not requested" in result.notes


def test_yosys_failure_names_the_log(tmp_path):
    with pytest.raises(SynthError, match="yosys.log"):
        synthesize("module broken(;\n", "broken", default_device("ecp5"), tmp_path,
                   place_and_route=False, progress=lambda _: None)


def test_netlist_cells_of_a_division(tmp_path):
    text = ("module top(input [7:0] a, input [7:0] b, output [7:0] q);\n"
            "  sub s(.a(a), .b(b), .q(q));\nendmodule\n"
            "module sub(input [7:0] a, input [7:0] b, output [7:0] q);\n"
            "  assign q = a / b;\nendmodule\n")
    cells = netlist_cells(text, "top", tmp_path, progress=lambda _: None)
    assert cells["sub"] == {"$div": 1}


@pytest.mark.slow
@pytest.mark.parametrize("target", ["ecp5", "ice40", "xilinx"])
def test_small_place_and_route(tmp_path, target):
    result = synthesize(small_verilog(), "small", default_device(target), tmp_path,
                        progress=lambda _: None)
    assert result.dsps >= 1 or target == "ice40"
    if target == "xilinx":
        assert result.fmax_mhz is None
    else:
        assert result.fmax_mhz > 20


@pytest.mark.slow
def test_synth_command_json(capsys):
    from fxshade.sim.cli import main
    assert main(["synth", "--design", "schlick", "--cos-frac", "8", "--n-bits", "4",
                 "--out-frac", "8", "--internal-frac", "10", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["design"] == "schlick" and data["fmax_mhz"] > 50
    assert data["latency_cycles"] > 9


SMALL_FLAGS = ["--cos-frac", "6", "--n-bits", "4", "--internal-frac", "8", "--out-frac", "6"]


def test_synth_command_yosys_only(capsys, tmp_path):
    from fxshade.sim.cli import main
    assert main(["synth", "--design", "pow", *SMALL_FLAGS, "--no-pnr", "--json",
                 "--workdir", str(tmp_path)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["design"] == "pow" and data["fmax_mhz"] is None and data["dsps"] >= 1
    assert (tmp_path / "yosys.log").exists()


def test_synth_and_verilog_take_the_same_flags_and_describe_the_same_unit(capsys, tmp_path):
    """synth's --json carries the sidecar that fxshade verilog writes with the same flags."""
    from fxshade.sim.cli import main
    flags = [*SMALL_FLAGS, "--multiplier", "ecp5", "--split-adders", "--registers", "every"]
    assert main(["synth", "--target", "ecp5", *flags, "--no-pnr", "--json",
                 "--workdir", str(tmp_path / "work")]) == 0
    data = json.loads(capsys.readouterr().out)
    assert main(["verilog", *flags, "--name", "fxshade_lobe", "-o",
                 str(tmp_path / "lobe.v")]) == 0
    sidecar = json.loads((tmp_path / "lobe.json").read_text())
    sidecar.pop("max_error_ulp")
    assert data["unit"] == sidecar
    assert sidecar["config"]["pipeline"]["multiplier"] == "ecp5"
    assert sidecar["config"]["pipeline"]["split_adders"] is True
    assert data["dsps"] >= 1 and data["latency_cycles"] == sidecar["latency_cycles"]


@pytest.mark.slow
def test_ecp5_multiplier_beats_the_inferred_one(tmp_path):
    from fxshade.sim.synthesis.designs import build_design
    results = {}
    for dsp in ("generic", "ecp5"):
        design = build_design("multiplier", dsp=dsp)
        results[dsp] = synthesize(design.verilog, design.top, default_device("ecp5"),
                                  tmp_path / dsp, progress=lambda _: None)
    assert results["ecp5"].dsps == results["generic"].dsps == 1
    assert results["ecp5"].fmax_mhz > 1.5 * results["generic"].fmax_mhz


@pytest.mark.slow
@pytest.mark.parametrize("target", ["ecp5", "ice40"])
def test_seed_sweep_places_the_same_netlist_again(tmp_path, target):
    from fxshade.sim.synthesis.synth import place_and_route_seeds
    device = default_device(target)
    result = synthesize(small_verilog(), "small", device, tmp_path, seed=1,
                        progress=lambda _: None)
    fmax = place_and_route_seeds(result, device, [1, 2, 3], jobs=2, progress=lambda _: None)
    assert list(fmax) == [1, 2, 3]
    # The same seed and netlist give the same placement, so the same figure.
    assert fmax[1] == result.fmax_mhz
    assert all(value > 20 for value in fmax.values())
    assert (tmp_path / "seed3" / "nextpnr.log").exists()


def test_seed_sweep_needs_a_placed_result(tmp_path):
    from fxshade.sim.synthesis.synth import place_and_route_seeds
    device = default_device("ecp5")
    result = synthesize(small_verilog(), "small", device, tmp_path, place_and_route=False,
                        progress=lambda _: None)
    with pytest.raises(ValueError, match="needs a placed result"):
        place_and_route_seeds(result, device, [1, 2])


def test_seeds_are_parsed_and_summarized():
    from fxshade.sim.cli.synth import parse_seeds, seed_summary
    assert parse_seeds("1-4") == [1, 2, 3, 4]
    assert parse_seeds("3, 1,7-8") == [3, 1, 7, 8]
    for text in ("0-2", "1,1", "a", "2-x", ""):
        with pytest.raises(ValueError, match="--seeds must list"):
            parse_seeds(text)
    summary = seed_summary({1: 280.0, 2: 300.0, 3: 290.0, 4: 300.0})
    assert summary == {"fmax_mhz": {"1": 280.0, "2": 300.0, "3": 290.0, "4": 300.0},
                       "min": 280.0, "median": 295.0, "max": 300.0, "best_seed": 2}
    assert seed_summary({5: 250.0})["median"] == 250.0


@pytest.mark.parametrize("argv, message", [
    (["--seeds", "1-3", "--no-pnr"], "--seeds needs place and route; drop --no-pnr"),
    (["--seeds", "1-3", "--target", "xilinx"], "which xilinx does not run (Yosys only)"),
    (["--seeds", "1-3", "--jobs", "0"], "--jobs must be an int >= 1, not 0"),
    (["--seeds", "2,2"], "--seeds must list distinct seeds >= 1, not '2,2'"),
])
def test_synth_refuses_a_sweep_it_cannot_run(argv, message, capsys):
    from fxshade.sim.cli import main
    assert main(["synth", *argv]) == 2
    assert message in capsys.readouterr().err
