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


# fxshade compare: the parts that need no place and route.

from fxshade.model import DatapathConfig
from fxshade.sim.cli.compare import (compute_ratios, division_check, division_verdict,
                                     error_metrics, error_sampling, write_outputs)
from fxshade.sim.synthesis.designs import DESIGNS, build_design, lyon_config

SMALL = dict(cos_frac=6, n_bits=4, internal_frac=8, out_frac=6)


def test_lyon_config():
    config = DatapathConfig()
    for squarings in (3, 5):
        lyon = lyon_config(config, squarings)
        assert lyon.squarings == squarings and lyon.t.fmt == lyon.t_full_format
        assert lyon.cos == config.cos and lyon.out == config.out


def test_error_sampling_and_metrics():
    config = DatapathConfig.from_widths(**SMALL)
    cos, n = error_sampling(config.cos, config.n)
    assert cos[0] == 0 and cos[-1] == config.cos.one and len(n) == 16
    big_cos, _ = error_sampling(DatapathConfig().cos, DatapathConfig().n)
    assert len(big_cos) == 4097
    metrics = {name: error_metrics(build_design(name, config)) for name in DESIGNS}
    assert metrics["multiplier"] is None
    # The exact pow is far closer to Blinn than the lobe approximations.
    assert metrics["pow"]["max_abs_err"] < metrics["lobe"]["max_abs_err"]
    assert metrics["schlick"]["max_impl_err_lsb"] <= 0.5 + 1e-9


def test_division_checks(tmp_path):
    config = DatapathConfig.from_widths(**SMALL)
    rows = {}
    for name in ("lobe", "schlick", "pow"):
        design = build_design(name, config)
        row = {"design": name, **division_check(design, tmp_path / name, lambda _: None)}
        if name == "schlick":
            row["quotient_bits"] = design.config.quotient_bits
        rows[name] = row
    assert rows["lobe"]["division_cells"] == 0 and rows["lobe"]["divider_modules"] == 0
    assert rows["schlick"]["divider_modules"] == 1
    assert rows["schlick"]["divider_stages"] == rows["schlick"]["quotient_bits"]
    assert division_verdict(rows["lobe"]) and division_verdict(rows["schlick"])
    assert division_verdict(rows["pow"]) is None
    assert not division_verdict({**rows["lobe"], "division_cells": 1})


def test_ratios_and_outputs(tmp_path):
    rows = [
        {"design": "lobe", "description": "x", "fmax_mhz": 300.0, "logic_plus_ffs": 100,
         "dsps": 5, "division_cells": 0, "divider_modules": 0, "division_ok": True,
         "notes": []},
        {"design": "schlick", "description": "y", "fmax_mhz": 200.0, "logic_plus_ffs": 350,
         "dsps": 1, "division_ok": True, "notes": ["a note"]},
        {"design": "pow", "description": "z", "dsps": 18, "max_abs_err": 1e-5,
         "notes": []},
        {"design": "multiplier", "description": "w", "fmax_mhz": 142.0, "notes": []},
    ]
    ratios = compute_ratios(rows)
    assert ratios["lobe_fmax_over_lone_multiplier"]["value"] == pytest.approx(300 / 142)
    assert ratios["schlick_logic_ffs_over_lobe"]["value"] == pytest.approx(3.5)
    assert ratios["pow_dsps_over_lobe"]["value"] == pytest.approx(3.6)
    meta = {"device": "dev", "config_summary": "cfg", "error_sampling": "grid"}
    write_outputs(rows, ratios, meta, tmp_path)
    for suffix in ("csv", "json", "md", "png"):
        assert (tmp_path / f"compare.{suffix}").stat().st_size > 0
    markdown = (tmp_path / "compare.md").read_text()
    assert "met" in markdown and "a note" in markdown
    assert json.loads((tmp_path / "compare.json").read_text())["rows"][0]["design"] == "lobe"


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


def test_compare_command_without_synthesis(capsys, tmp_path):
    from fxshade.sim.cli import main
    assert main(["compare", *SMALL_FLAGS, "--no-synth", "--designs", "lobe", "schlick",
                 "-o", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "compare.json").read_text())
    rows = {row["design"]: row for row in data["rows"]}
    assert rows["lobe"]["division_ok"] and rows["schlick"]["division_ok"]
    assert "Division checks: lobe pass, schlick pass" in capsys.readouterr().out
    assert main(["compare", *SMALL_FLAGS, "--norm", "seed", "--no-synth", "-o",
                 str(tmp_path)]) == 2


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
