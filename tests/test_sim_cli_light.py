"""``fxshade eval``, ``error``, ``vectors`` and ``verilog`` for the lighting unit."""

import csv
import json
import re

import numpy as np
import pytest

from fxshade.hdl.lighting_units import Light
from fxshade.model.lighting import LightingConfig, lighting_reference
from fxshade.sim.cli import main


def _run(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_eval_one_fragment(capsys):
    status, out, _ = _run(capsys, "eval", "--design", "light", "--normal", "0.1,0.2,0.7",
                          "--light", "0.3,0.3,1", "--view", "0,0.2,1", "--n", "64")
    assert status == 0
    assert "colour" in out and "reference" in out and "LSB" in out
    errors = [float(part.split("=")[1]) for part in
              next(line for line in out.splitlines() if line.startswith("error")).split()[1:4]]
    assert all(abs(error) < 1 for error in errors)


@pytest.mark.parametrize("argv, message", [
    (["--normal", "0,0,0.2"], "length in \\[0.5, 1.0\\]"),
    (["--n", "129"], "--n must be an integer in \\[0, 128\\]"),
    (["--light", "0,0,1", "--light", "0,1,0"], "--light is given 2 times"),
    (["--kd", "2,0,0"], "--kd must lie in \\[0, 1\\]"),
    (["--view", "0,0"], "--view must be three"),
])
def test_eval_refuses_bad_fragments(capsys, argv, message):
    args = ["eval", "--design", "light"] + argv + ([] if "--n" in argv else ["--n", "8"])
    status, _, err = _run(capsys, *args)
    assert status == 2
    assert re.search(message, err), err


def test_error_reports_a_faithful_bound(capsys):
    status, out, _ = _run(capsys, "error", "--design", "light", "--count", "20000", "--json")
    assert status == 0
    data = json.loads(out)
    assert data["error"]["faithful"] and data["error"]["max"] < 1
    assert data["error"]["fragments"] == 20000 + data["error"]["corners"]
    gap = {row["n"]: row["max_lsb"] for row in data["blinn_phong_gap"]}
    # The seed lobe is exact at n = 16 and departs from cos^n away from it.
    assert gap[16] < 0.01 < gap[1] and gap[128] > 1


def test_vectors_csv_names_every_port_and_matches_the_model(capsys, tmp_path):
    path = tmp_path / "light.csv"
    status, out, _ = _run(capsys, "vectors", "--design", "light", "--lights", "2", "--count",
                          "50", "-o", str(path))
    assert status == 0 and "vectors" in out
    unit = Light(LightingConfig(lights=2))
    with open(path, newline="") as file:
        rows = list(csv.DictReader(file))
    assert list(rows[0]) == [f"in_{f}" for f in unit.input_formats] + \
        [f"out_{f}" for f in unit.output_formats]
    inputs = {f: np.array([int(row[f"in_{f}"]) for row in rows]) for f in unit.input_formats}
    expected = unit.evaluate(inputs)
    for field in unit.output_formats:
        assert [int(row[f"out_{field}"]) for row in rows] == expected[field].tolist()
    reference = lighting_reference(inputs, unit.config)
    assert max(np.abs(expected[c] - reference[c]).max() for c in "rgb") < 1


def test_vectors_refuses_exhaustive(capsys, tmp_path):
    status, _, err = _run(capsys, "vectors", "--design", "light", "--exhaustive", "-o",
                          str(tmp_path / "x.csv"))
    assert status == 2 and "too large to enumerate" in err


def test_verilog_and_config_round_trip(capsys, tmp_path):
    status, out, _ = _run(capsys, "verilog", "--design", "light", "--colour-bits", "10", "-o",
                          str(tmp_path / "light.v"))
    assert status == 0 and "light unit" in out
    sidecar = json.loads((tmp_path / "light.json").read_text())
    assert sidecar["kind"] == "light" and sidecar["config"]["colour_bits"] == 10
    assert sidecar["ports"]["out_r"]["width"] == 10
    # The sidecar as --config gives the same unit; a flag changes it.
    status, _, _ = _run(capsys, "verilog", "--config", str(tmp_path / "light.json"), "--name",
                        "light", "-o", str(tmp_path / "again.v"))
    again = json.loads((tmp_path / "again.json").read_text())
    assert status == 0 and again["config"] == sidecar["config"]
    assert (tmp_path / "again.v").read_text() == (tmp_path / "light.v").read_text()
    status, _, err = _run(capsys, "verilog", "--config", str(tmp_path / "light.json"),
                          "--design", "lobe", "-o", str(tmp_path / "lobe.v"))
    assert status == 2 and "contradicts --config" in err


def test_lighting_flags_are_checked(capsys, tmp_path):
    status, _, err = _run(capsys, "verilog", "--design", "light", "--lights", "9", "-o",
                          str(tmp_path / "x.v"))
    assert status == 2 and "lights must be an int in [1, 8]" in err
    status, _, err = _run(capsys, "verilog", "--design", "light", "--rsqrt-steps", "a", "-o",
                          str(tmp_path / "x.v"))
    assert status == 2 and "--rsqrt-steps must be comma-separated integers" in err
    status, _, err = _run(capsys, "verilog", "--design", "rsqrt", "--table-bits", "8",
                          "--rsqrt-steps", "12,22", "-o", str(tmp_path / "r.v"))
    assert status == 0
    assert json.loads((tmp_path / "r.json").read_text())["config"]["steps"] == [12, 22]


def test_design_writes_a_configuration_that_meets_its_bound(capsys, tmp_path):
    path = tmp_path / "light16.json"
    status, out, _ = _run(capsys, "design", "--design", "light", "--n-max", "16",
                          "--fragments", "20000", "-o", str(path))
    assert status == 0 and "DSP" in out
    config = LightingConfig.from_dict(json.loads(path.read_text()))
    assert config.n_max == 16
    # The written configuration is accepted by the other commands and stays faithful.
    status, out, _ = _run(capsys, "error", "--design", "light", "--config", str(path),
                          "--count", "20000", "--json")
    assert status == 0 and json.loads(out)["error"]["faithful"]


def test_cosim_of_multiplexed_lights_passes_in_verilator(capsys, tmp_path):
    """Three lights on one lane under a registered stall, gaps and backpressure: the Verilated
    unit equals the model, with the declared latency, and its sidecar says a third of a
    fragment per clock."""
    flags = ["--design", "light", "--lights", "3", "--light-mode", "multiplexed",
             "--registered-stall"]
    status, out, err = _run(capsys, "cosim", *flags, "--count", "30000", "--backpressure",
                            "0.2", "--gaps", "0.2")
    assert status == 0, err
    assert "mismatches: 0" in out and "PASS" in out
    status, _, err = _run(capsys, "verilog", *flags, "-o", str(tmp_path / "light.v"))
    assert status == 0, err
    sidecar = json.loads((tmp_path / "light.json").read_text())
    assert sidecar["samples_per_clock"] == 1 / 3
    assert sidecar["config"]["light_mode"] == "multiplexed"


def test_stage_flags_reach_the_rsqrt_stage(capsys, tmp_path):
    """The pipeline flags build the stage they name: its sidecar records them all."""
    out = tmp_path / "rsqrt.v"
    status, _, err = _run(capsys, "verilog", "--design", "rsqrt", "--multiplier", "ecp5",
                          "--split-adders", "--free-running", "-o", str(out))
    assert status == 0, err
    options = json.loads(out.with_suffix(".json").read_text())["options"]
    assert options == {"multiplier": "ecp5", "registered_stall": False, "split_adders": True,
                       "free_running": True}


def test_cosim_of_the_ecp5_rsqrt_stage_passes_in_verilator(capsys):
    """The ECP5 stage instantiates LUT4s (the seed table's first column) and MULT18X18Ds; both
    simulate through their behavioural models, bit-exact under gaps and backpressure."""
    status, out, err = _run(capsys, "cosim", "--design", "rsqrt", "--multiplier", "ecp5",
                            "--split-adders", "--free-running", "--count", "20000",
                            "--backpressure", "0.2", "--gaps", "0.1")
    assert status == 0, err
    assert "0 mismatches" in out and "PASS" in out
