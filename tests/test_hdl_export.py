"""The Verilog export: sidecar, port names, Verilator's lint, the netlist's cells, determinism."""

import functools
import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest

from fxshade.hdl import export
from fxshade.hdl.export import SIDECAR_KEYS, rtlil_text, run_yosys, verilog, verilog_text
from fxshade.hdl.unit import port_roles
from fxshade.hdl.units import Lobe

PORT_ROLES = ("clk", "rst", "in_valid", "in_ready", "in_cos", "in_n", "out_valid", "out_ready",
              "out_y")
from fxshade.hdl.lobe import latency
from fxshade.model import DatapathConfig, Pipeline, error_bound
from fxshade.sim import cli
from fxshade.sim.tools.verilator import lint


def small_config(**changes):
    widths = dict(cos_frac=6, n_bits=4, internal_frac=8, out_frac=6)
    widths.update(changes)
    return DatapathConfig.from_widths(**widths)


#: Configurations for the Verilog checks: narrow ones of every kind, and full-width ones.
CONFIGS = {
    "narrow": small_config(),
    "narrow-single": small_config(pipeline=Pipeline("single")),
    "narrow-mul-regs": small_config(pipeline=Pipeline("every", 2, 1)),
    "narrow-truncate": small_config(rounding="truncate"),
    "narrow-fractional-n": small_config(n_bits=6, n_frac=2),
    "narrow-n-const": small_config(n_const=11),
    "narrow-seed-norm": small_config(normalization="seed", recip_frac_bits=12),
    "narrow-custom-norm-n-const": small_config(normalization="custom", norm_a=2.0, norm_b=9.5,
                                               n_const=5),
    "narrow-k1": small_config(squarings=1),
    "narrow-k6": small_config(squarings=6, n_bits=7),
    "default": DatapathConfig(),
    "default-seed-norm": DatapathConfig.from_widths(normalization="seed"),
    "default-blinn-n-const": DatapathConfig.from_widths(normalization="blinn", n_const=100),
    "default-single-truncate": DatapathConfig.from_widths(rounding="truncate",
                                                          pipeline=Pipeline("single")),
}


@functools.lru_cache(maxsize=None)
def cached_text(name):
    return verilog_text(CONFIGS[name])


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_verilator_lint_wall_is_clean(name):
    returncode, messages = lint(cached_text(name))
    assert returncode == 0, messages
    assert "%Warning" not in messages, messages


@pytest.mark.parametrize("seed", range(6))
def test_verilator_lint_wall_is_clean_for_random_configs(seed, tmp_path):
    from test_hdl_lobe import random_config
    rng = np.random.default_rng(3000 + seed)
    config = random_config(rng)
    # A unit whose output ignores an input has that input unused (see verilog()).
    while config.n_const == 0 or (config.normalization.enabled
                                  and config.normalization.recip_code == 0):
        config = random_config(rng)
    returncode, messages = lint(verilog_text(config))
    assert returncode == 0 and "%Warning" not in messages, (config.to_json(), messages)


def netlist_cells(config):
    """``{cell type: count}`` of the design after Yosys's ``proc; opt``."""
    outputs = run_yosys("read_rtlil design.il\nproc\nopt\nwrite_json netlist.json\n",
                        {"design.il": rtlil_text(config)})
    cells = {}
    for module in json.loads(outputs["netlist.json"])["modules"].values():
        for cell in module["cells"].values():
            cells[cell["type"]] = cells.get(cell["type"], 0) + 1
    return cells


@pytest.mark.parametrize("name", ["narrow", "narrow-n-const", "narrow-seed-norm",
                                  "narrow-custom-norm-n-const", "default-seed-norm"])
def test_netlist_has_no_division(name):
    config = CONFIGS[name]
    cells = netlist_cells(config)
    assert not {"$div", "$mod", "$divfloor", "$modfloor", "$pow"} & set(cells), cells
    # One multiplier per squaring, one for a run-time n and one for a run-time n + A; the
    # constant multiplications (n_const, 1/B) are shifts and adds.
    runtime_n = config.n_const is None
    expected = config.squarings + int(runtime_n) \
        + int(runtime_n and config.normalization.enabled)
    assert cells.get("$mul", 0) == expected, cells


def test_ecp5_multipliers_are_dsp_instances_in_one_flat_module():
    config = small_config(normalization="seed", recip_frac_bits=12,
                          pipeline=Pipeline(multiplier="ecp5"))
    text, sidecar = verilog(config)
    assert re.findall(r"^module (\S+?)\(", text, re.M) == ["fxshade_lobe"]
    # d * n, the 4 squarings and y * (n + A): one 18 x 18 tile each at these widths.
    assert len(re.findall(r"^\s*MULT18X18D #\(", text, re.M)) == 6
    assert sidecar["latency_cycles"] == latency(config) == 8 + 6 * 4
    assert sidecar["config"]["pipeline"]["multiplier"] == "ecp5"
    cells = netlist_cells(config)
    assert "$mul" not in cells and cells["MULT18X18D"] == 6, cells


def test_sidecar():
    config = CONFIGS["narrow-seed-norm"]
    text, sidecar = verilog(config, name="my_lobe")
    assert tuple(sidecar) == SIDECAR_KEYS
    assert sidecar["kind"] == "lobe" and sidecar["options"] == {}
    # The error bound is a separate step (fxshade verilog adds it), not the emitter's.
    assert "max_error_ulp" not in sidecar
    assert sidecar["top"] == "my_lobe"
    assert sidecar["latency_cycles"] == latency(config) == 8
    assert list(sidecar["ports"]) == list(PORT_ROLES) == list(port_roles(Lobe(config)))
    assert {role: port["name"] for role, port in sidecar["ports"].items()} == \
        {role: role for role in PORT_ROLES}
    inputs = {"clk", "rst", "in_valid", "in_cos", "in_n", "out_ready"}
    assert {role: port["direction"] for role, port in sidecar["ports"].items()} == \
        {role: "input" if role in inputs else "output" for role in PORT_ROLES}
    widths = {role: port["width"] for role, port in sidecar["ports"].items()}
    assert widths == {"clk": 1, "rst": 1, "in_valid": 1, "in_ready": 1,
                      "in_cos": config.cos.word_bits, "in_n": config.n.word_bits,
                      "out_valid": 1, "out_ready": 1, "out_y": config.out.fmt.word_bits}
    assert sidecar["formats"] == {"cos": config.cos.to_dict(), "n": config.n.to_dict(),
                                  "y": config.out.fmt.to_dict()}
    assert DatapathConfig.from_dict(sidecar["config"]) == config
    json.dumps(sidecar)
    # The Verilog's module has exactly these ports, with these widths and directions.
    assert re.search(r"^module my_lobe\(", text, re.M)
    declared = {}
    for direction, signed, high, port in re.findall(
            r"^\s*(input|output)\s+(signed\s+)?(?:\[(\d+):0\]\s+)?(\w+);", text, re.M):
        declared[port] = (direction, int(high or 0) + 1)
    assert declared == {role: ("input" if role in {"clk", "rst", "in_valid", "in_cos", "in_n",
                                                    "out_ready"} else "output", widths[role])
                        for role in PORT_ROLES}
    assert "input signed [7:0] in_cos;" in text


def test_sidecar_without_in_n_for_n_const():
    config = CONFIGS["narrow-n-const"]
    text, sidecar = verilog(config)
    assert "in_n" not in sidecar["ports"]
    assert list(sidecar["ports"]) == [role for role in PORT_ROLES if role != "in_n"]
    assert not re.search(r"\bin_n\b", text)
    assert sidecar["config"]["n_const"] == 11


def test_no_source_locations_paths_or_tool_versions():
    text = cached_text("narrow-seed-norm")
    assert "src" not in text
    assert "Yosys" not in text
    for fragment in ("/", "\\\\", os.path.dirname(os.path.dirname(__file__))):
        assert fragment not in text.replace("/*", "").replace("*/", "")
    assert text.startswith("/* Generated by fxshade")
    assert text.endswith("endmodule\n")


def test_deterministic_across_working_directories(tmp_path):
    config = CONFIGS["narrow-custom-norm-n-const"]
    program = ("import sys; from fxshade.hdl.export import verilog_text; "
               "from fxshade.model import DatapathConfig; "
               "sys.stdout.write(verilog_text(DatapathConfig.from_json(sys.stdin.read())))")
    texts = []
    for folder in ("one", "two/deeper"):
        cwd = tmp_path / folder
        cwd.mkdir(parents=True)
        result = subprocess.run([sys.executable, "-c", program], input=config.to_json(),
                                cwd=cwd, capture_output=True, text=True, check=True)
        texts.append(result.stdout)
    assert texts[0] == texts[1] == verilog_text(config)


def test_rejects_bad_names():
    for name in ("1lobe", "my-lobe", "a b", "", "\\escaped", "lobé"):
        with pytest.raises(ValueError, match="name must be a plain Verilog identifier"):
            verilog_text(CONFIGS["narrow"], name=name)
    with pytest.raises(TypeError, match="unit must be a Unit or a DatapathConfig"):
        verilog_text({"cos": None})


def test_cli_writes_verilog_and_sidecar(tmp_path, capsys):
    out = tmp_path / "out" / "unit.v"
    out.parent.mkdir()
    code = cli.main(["verilog", "--cos-frac", "6", "--n-bits", "4", "--internal-frac", "8",
                     "--out-frac", "6", "--n-const", "11", "--registers", "single",
                     "--mul-output-regs", "1", "--multiplier", "generic", "-o", str(out)])
    assert code == 0
    assert "latency 6 cycles" in capsys.readouterr().out
    sidecar_text = (tmp_path / "out" / "unit.json").read_text()
    sidecar = json.loads(sidecar_text)
    assert sidecar_text == json.dumps(sidecar, indent=2, sort_keys=True) + "\n"
    assert sidecar["top"] == "unit"
    # single: the output register; plus one after each of the 5 multiplications.
    assert sidecar["latency_cycles"] == 6
    config = DatapathConfig.from_dict(sidecar["config"])
    assert config.pipeline == Pipeline("single", 0, 1)
    assert config == CONFIGS["narrow-n-const"].replace(pipeline=Pipeline("single", 0, 1))
    text, expected = verilog(config, name="unit")
    assert out.read_text() == text
    # The command adds the model's error bound to the emitter's sidecar.
    assert sidecar.pop("max_error_ulp") == error_bound(config).max_ulp
    assert sidecar == expected
    # --name renames the module, not the files.
    assert cli.main(["verilog", "--cos-frac", "6", "--n-bits", "4", "--internal-frac", "8",
                     "--out-frac", "6", "--name", "other", "-o", str(out)]) == 0
    assert "module other(" in out.read_text()


def test_cli_rejects_a_non_verilog_output(tmp_path, capsys):
    assert cli.main(["verilog", "--cos-frac", "6", "-o", str(tmp_path / "unit.txt")]) == 2
    assert "must name a .v file" in capsys.readouterr().err


_EQUIVALENCE_SCRIPT = """\
read_rtlil design.il
hierarchy -top {name}
proc
flatten
attrmap -remove init
rename {name} gold
design -stash gold
read_verilog design.v
proc
rename {name} gate
design -stash gate
design -copy-from gold -as gold gold
design -copy-from gate -as gate gate
equiv_make gold gate equiv
hierarchy -top equiv
async2sync
equiv_simple -seq 4
equiv_induct -seq 4
equiv_status -assert
"""


@pytest.mark.parametrize("name", ["narrow", "narrow-seed-norm"])
def test_exported_verilog_is_equivalent_to_the_design(name):
    """Yosys proves the clean-up (opt, wreduce, the equal-width techmap, ...) kept the logic:
    the Verilog read back equals Amaranth's RTLIL, output for output and register for
    register. (Deeper pipelines need more induction than this quick check gives; there the
    Verilator co-simulation is the check.)"""
    config = CONFIGS[name]
    rtlil = rtlil_text(config)
    # The clean-up's Verilog, before the export frees the flattened names of their `unit.`
    # prefix (a renaming, which the co-simulations check), so that registers match by name.
    gate = run_yosys(export._YOSYS_SCRIPT, {"design.il": rtlil,
                                            "equal_width.v": export._equal_width_techmap()})
    outputs = run_yosys(_EQUIVALENCE_SCRIPT.format(name="fxshade_lobe"),
                        {"design.il": rtlil, "design.v": gate["design.v"]})
    assert "Equivalence successfully proven!" in outputs["yosys.log"]
