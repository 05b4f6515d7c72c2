"""The self-checking Verilog test bench: it passes on the unit and fails when it must, in
Verilator (``--binary --timing``) and, where installed, Icarus Verilog.

Verilator's runtime objects go to the session's build cache (``$FXSHADE_CACHE_DIR``, else the
user cache), so only the first build of a session compiles them.
"""

import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from fxshade.hdl.export import verilog
from fxshade.hdl.lighting_units import Combine, Dot, Light, Rsqrt
from fxshade.model import DatapathConfig, Pipeline
from fxshade.model.lighting import LightingConfig
from fxshade.sim.cli import main
from fxshade.sim.tools.benchrun import icarus_available, parse_result, run_testbench
from fxshade.sim.verify.cosim import MODELS_DIR
from fxshade.sim.verify.kit import kit_files, model_files, unit_vectors
from fxshade.sim.verify.testbench import data_ports
from fxshade.sim.verify.testbench import testbench as make_bench

CONFIG = DatapathConfig.from_widths(cos_frac=8, n_bits=5, internal_frac=10, out_frac=8)
COUNT = 300

needs_cxx = pytest.mark.skipif(shutil.which("make") is None or shutil.which("c++") is None,
                               reason="Verilator builds need make and a C++ compiler")
needs_icarus = pytest.mark.skipif(not icarus_available(),
                                  reason="Icarus Verilog (iverilog, vvp) is not installed")


@pytest.fixture(scope="module")
def unit():
    text, sidecar = verilog(CONFIG, name="lobe")
    inputs, expected = unit_vectors(CONFIG, COUNT, 5)
    return text, sidecar, inputs, expected


def write(folder, verilog_text, files, name="lobe.v"):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / name).write_text(verilog_text)
    for filename, text in files.items():
        (folder / filename).write_text(text)
    return folder


def stage_unit(kind):
    return {"rsqrt": Rsqrt, "dot": Dot, "combine": Combine}[kind]()


def twos_complement(word, bits):
    value = int(word, 16)
    return value - (1 << bits) if value >> (bits - 1) else value


def bits(width):
    return f"[{width - 1}:0] " if width > 1 else ""


def stall_breaking(verilog_text, sidecar):
    """The unit behind a wrapper whose output payload is inverted while out_ready is low:
    every transfer carries the right value, but a stalled output does not hold."""
    name = {role: port["name"] for role, port in sidecar["ports"].items()}
    width = sidecar["ports"]["out_y"]["width"]
    inner = verilog_text.replace(f"module {sidecar['top']}(", "module lobe_inner(", 1)
    ports = [port["name"] for port in sidecar["ports"].values()]
    declarations = []
    for role, port in sidecar["ports"].items():
        direction = "output" if role in ("in_ready", "out_valid", "out_y") else "input"
        declarations.append(f"  {direction} {bits(port['width'])}{port['name']};")
    connections = ", ".join(f".{p}({'y_inner' if p == name['out_y'] else p})" for p in ports)
    return inner + f"""
module {sidecar['top']}({', '.join(ports)});
{chr(10).join(declarations)}
  wire [{width - 1}:0] y_inner;
  lobe_inner inner ({connections});
  assign {name['out_y']} = {name['out_ready']} ? y_inner : ~y_inner;
endmodule
"""


def silent(sidecar):
    """A unit that takes inputs and never answers."""
    name = {role: port["name"] for role, port in sidecar["ports"].items()}
    ports = ", ".join(port["name"] for port in sidecar["ports"].values())
    inputs = "\n".join(
        f"  input {bits(port['width'])}{port['name']};"
        for role, port in sidecar["ports"].items()
        if role not in ("in_ready", "out_valid", "out_y"))
    return f"""module {sidecar['top']}({ports});
{inputs}
  output {name['in_ready']};
  output {name['out_valid']};
  output [{sidecar['ports']['out_y']['width'] - 1}:0] {name['out_y']};
  assign {name['in_ready']} = 1'b1;
  assign {name['out_valid']} = 1'b0;
  assign {name['out_y']} = 0;
endmodule
"""


def corrupt(folder, index):
    path = folder / "lobe_y.hex"
    words = path.read_text().split()
    words[index] = f"{int(words[index], 16) ^ 1:0{len(words[index])}x}"
    path.write_text("".join(f"{word}\n" for word in words))


# --- the text ------------------------------------------------------------------------------

def test_files_and_determinism(unit, tmp_path):
    text, sidecar, inputs, expected = unit
    files = make_bench(sidecar, inputs, expected, seed=3)
    assert list(files) == ["lobe_tb.v", "lobe_cos.hex", "lobe_n.hex", "lobe_y.hex"]
    assert files == make_bench(sidecar, {k: v.copy() for k, v in inputs.items()}, expected,
                              seed=3)
    assert files != make_bench(sidecar, inputs, expected, seed=4)
    bench = files["lobe_tb.v"]
    assert "module lobe_tb;" in bench and "lobe dut (" in bench
    assert "`timescale" not in bench
    assert len(files["lobe_y.hex"].split()) == COUNT
    # Two's complement words of the port width: the 10-bit cos is 3 hex digits.
    negative = int(np.flatnonzero(inputs["cos"] < 0)[0])
    word = files["lobe_cos.hex"].split()[negative]
    assert len(word) == 3 and int(word, 16) == inputs["cos"][negative] + (1 << 10)


def test_generic_ports():
    """A unit with two outputs and other names: the bench follows the sidecar."""
    sidecar = {"top": "unit", "latency_cycles": 2, "ports": {
        "clk": {"name": "clock", "width": 1}, "rst": {"name": "reset", "width": 1},
        "in_valid": {"name": "iv", "width": 1}, "in_ready": {"name": "ir", "width": 1},
        "in_a": {"name": "a", "width": 4}, "out_valid": {"name": "ov", "width": 1},
        "out_ready": {"name": "or_", "width": 1}, "out_p": {"name": "p", "width": 3},
        "out_q": {"name": "q", "width": 1}}}
    assert [list(side) for side in data_ports(sidecar)] == [["a"], ["p", "q"]]
    files = make_bench(sidecar, {"a": [1, -8, 15]}, {"p": [0, 7, -4], "q": [0, 1, 1]})
    assert list(files) == ["unit_tb.v", "unit_a.hex", "unit_p.hex", "unit_q.hex"]
    assert files["unit_p.hex"] == "0\n7\n4\n"
    bench = files["unit_tb.v"]
    for fragment in ("always #5 clock = ~clock;", ".or_(or_)", "p !== tb_expect_p",
                     "q !== tb_expect_q", "reg [3:0] a = 0;", "wire q;"):
        assert fragment in bench


@pytest.mark.parametrize("change, message", [
    (dict(inputs={"cos": [0]}), "inputs must have the fields"),
    (dict(expected={"y": [0], "z": [0]}), "expected must have the fields"),
    (dict(inputs={"cos": [0, 1], "n": [0]}), "same number"),
    (dict(inputs={"cos": [], "n": []}, expected={"y": []}), "same number"),
    (dict(inputs={"cos": [1 << 10], "n": [0]}), r"inputs\['cos'\] has codes outside"),
    (dict(expected={"y": [0.5]}), "integer codes"),
    (dict(backpressure=1.0), "backpressure must be a probability"),
    (dict(gaps=-0.1), "gaps must be a probability"),
    (dict(seed=-1), "seed must be"),
])
def test_errors_name_the_argument(unit, change, message):
    _, sidecar, _, _ = unit
    arguments = dict(inputs={"cos": [0], "n": [0]}, expected={"y": [0]})
    arguments.update(change)
    inputs, expected = arguments.pop("inputs"), arguments.pop("expected")
    with pytest.raises(ValueError, match=message):
        make_bench(sidecar, inputs, expected, **arguments)


def test_sidecar_errors(unit):
    _, sidecar, _, _ = unit
    broken = {**sidecar, "ports": {k: v for k, v in sidecar["ports"].items() if k != "rst"}}
    with pytest.raises(ValueError, match="lacks the control roles"):
        data_ports(broken)
    clash = {**sidecar, "ports": {**sidecar["ports"], "out_cos": {"name": "oc", "width": 2}}}
    with pytest.raises(ValueError, match="same names"):
        data_ports(clash)


def test_parse_result():
    assert parse_result("x\nPASS: 3 vectors\n") == (True, 3, 0)
    assert parse_result("FAIL: 2 of 3 mismatched\n") == (False, 3, 2)
    assert parse_result("PASS: 3 vectors\nPASS: 3 vectors\n") == (False, None, None)
    assert parse_result("nothing\n") == (False, None, None)


# --- Verilator -----------------------------------------------------------------------------

@needs_cxx
def test_verilator_passes_then_fails_on_a_corrupted_code(unit, tmp_path):
    text, sidecar, inputs, expected = unit
    folder = write(tmp_path, text, make_bench(sidecar, inputs, expected))
    result = run_testbench(folder, "lobe_tb", ["lobe.v", "lobe_tb.v"])
    assert result.passed, result.output
    assert f"PASS: {COUNT} vectors" in result.output.splitlines()
    # The same build on a golden file with one wrong code.
    corrupt(folder, 123)
    again = run_testbench(folder, "lobe_tb", [], executable=result.executable)
    assert not again.passed and (again.vectors, again.mismatched) == (COUNT, 1), again.output
    assert re.search(r"^mismatch: vector 123 \(cos=[0-9a-f]+ n=[0-9a-f]+\)", again.output,
                     re.M)


@needs_cxx
def test_verilator_fails_a_unit_that_does_not_hold_a_stalled_output(unit, tmp_path):
    text, sidecar, inputs, expected = unit
    folder = write(tmp_path, stall_breaking(text, sidecar),
                   make_bench(sidecar, inputs, expected, backpressure=0.5))
    result = run_testbench(folder, "lobe_tb", ["lobe.v", "lobe_tb.v"])
    assert not result.passed and result.mismatched > 0, result.output
    assert "stall: output" in result.output


# --- Icarus --------------------------------------------------------------------------------

@needs_icarus
def test_icarus_passes_then_fails_on_a_corrupted_code(unit, tmp_path):
    text, sidecar, inputs, expected = unit
    folder = write(tmp_path, text, make_bench(sidecar, inputs, expected))
    result = run_testbench(folder, "lobe_tb", ["lobe.v", "lobe_tb.v"], simulator="icarus")
    assert result.passed and result.vectors == COUNT, result.output
    corrupt(folder, 0)
    corrupt(folder, COUNT - 1)
    again = run_testbench(folder, "lobe_tb", [], simulator="icarus",
                          executable=result.executable)
    assert (again.passed, again.mismatched) == (False, 2), again.output


@needs_icarus
def test_icarus_fails_a_unit_that_does_not_hold_a_stalled_output(unit, tmp_path):
    text, sidecar, inputs, expected = unit
    folder = write(tmp_path, stall_breaking(text, sidecar),
                   make_bench(sidecar, inputs, expected, backpressure=0.5))
    result = run_testbench(folder, "lobe_tb", ["lobe.v", "lobe_tb.v"], simulator="icarus")
    assert not result.passed and "stall: output" in result.output, result.output


@needs_icarus
def test_icarus_times_out_on_a_silent_unit(unit, tmp_path):
    _, sidecar, inputs, expected = unit
    folder = write(tmp_path, silent(sidecar), make_bench(sidecar, inputs, expected))
    result = run_testbench(folder, "lobe_tb", ["lobe.v", "lobe_tb.v"], simulator="icarus")
    assert (result.passed, result.mismatched) == (False, COUNT), result.output
    assert "timeout: no output for" in result.output


@needs_icarus
@pytest.mark.parametrize("changes", [dict(n_const=9), dict(pipeline_every=True)])
def test_icarus_other_configurations(tmp_path, changes):
    """No n port with n_const; a deeper pipeline; no gaps and no backpressure."""
    from fxshade.model import Pipeline
    widths = dict(cos_frac=7, n_bits=4, internal_frac=9, out_frac=7)
    changes = dict(changes)
    if changes.pop("pipeline_every", False):
        widths["pipeline"] = Pipeline(registers="every", mul_input_regs=1, mul_output_regs=1)
    config = DatapathConfig.from_widths(**widths, **changes)
    text, sidecar = verilog(config, name="lobe")
    files = kit_files(config, sidecar, "lobe.v", verilog_text=text, count=200, seed=2)
    assert ("lobe_n.hex" in files) == (config.n_const is None)
    for pressure in (0.0, 0.6):
        files = kit_files(config, sidecar, "lobe.v", verilog_text=text, count=200, seed=2,
                          backpressure=pressure, gaps=pressure)
        folder = write(tmp_path / str(pressure), text, files)
        result = run_testbench(folder, "lobe_tb", ["lobe.v", "lobe_tb.v"], simulator="icarus")
        assert result.passed, result.output


# --- the lighting unit and its stages ------------------------------------------------------

def test_kit_of_the_lighting_unit(tmp_path):
    """Every one of the 25 input fields and 3 output fields has its own golden file, one word
    of the port's width a line, signed fields in two's complement; no model is bundled. Where
    Icarus is installed, the bench runs."""
    unit = Light()
    text, sidecar = verilog(unit, name="light")
    files = kit_files(unit, sidecar, "light.v", verilog_text=text, count=60, seed=2)
    fields = [*unit.input_formats, *unit.output_formats]
    assert len(fields) == 28
    assert list(files) == ["light_tb.v"] + [f"light_{field}.hex" for field in fields]
    inputs, expected = unit_vectors(unit, 60, 2)
    for field, fmt in {**unit.input_formats, **unit.output_formats}.items():
        words = files[f"light_{field}.hex"].split()
        assert len(words) == 60 and {len(word) for word in words} == {-(-fmt.word_bits // 4)}
        codes = {**inputs, **expected}[field]
        decoded = [twos_complement(word, fmt.word_bits) if fmt.signed else int(word, 16)
                   for word in words]
        assert decoded == codes.tolist(), field
    assert any((inputs[field] < 0).any() for field, fmt in unit.input_formats.items()
               if fmt.signed)
    bench = files["light_tb.v"]
    for field in fields:
        assert f"tb_{'in' if field in unit.input_formats else 'expect'}_{field} [0:59]" in bench
    assert "MULT18X18D" not in bench
    if not icarus_available():
        return
    # In Icarus: the bench passes, and counts a wrong code in one colour channel.
    files = kit_files(unit, sidecar, "light.v", verilog_text=text, count=150, seed=3)
    folder = write(tmp_path, text, files, "light.v")
    result = run_testbench(folder, "light_tb", ["light.v", "light_tb.v"], simulator="icarus")
    assert result.passed and result.vectors == 150, result.output
    path = folder / "light_g.hex"
    words = path.read_text().split()
    words[40] = f"{int(words[40], 16) ^ 0x10:02x}"
    path.write_text("".join(f"{word}\n" for word in words))
    again = run_testbench(folder, "light_tb", [], simulator="icarus",
                          executable=result.executable)
    assert (again.passed, again.mismatched) == (False, 1), again.output
    assert re.search(r"^mismatch: vector 40 \(nx=[0-9a-f]+ ", again.output, re.M)


@pytest.mark.parametrize("kind", ["rsqrt", "dot", "combine"])
def test_kits_of_the_stages(kind, tmp_path):
    """Each stage's kit, and in Icarus its bench passes; the signed outputs (rsqrt's e, the
    dot product nv) are written in two's complement of their port width."""
    unit = stage_unit(kind)
    text, sidecar = verilog(unit, name=kind)
    files = kit_files(unit, sidecar, f"{kind}.v", verilog_text=text, count=120, seed=4)
    assert sorted(files) == sorted([f"{kind}_tb.v"] + [
        f"{kind}_{field}.hex" for field in [*unit.input_formats, *unit.output_formats]])
    _, expected = unit_vectors(unit, 120, 4)
    for field, fmt in unit.output_formats.items():
        if fmt.signed:
            words = files[f"{kind}_{field}.hex"].split()
            assert (expected[field] < 0).any()
            assert [twos_complement(word, fmt.word_bits) for word in words] == \
                expected[field].tolist()
    if icarus_available():
        folder = write(tmp_path, text, files, f"{kind}.v")
        result = run_testbench(folder, f"{kind}_tb", [f"{kind}.v", f"{kind}_tb.v"],
                               simulator="icarus")
        assert result.passed and result.vectors == 120, result.output


def test_kit_bundles_the_dsp_model():
    """A unit built with ECP5 primitives (MULT18X18D, and LUT4 for the rsqrt's seed table)
    gets their behavioural models in its kit, the bench names them; a generic unit gets
    none."""
    unit = Rsqrt(multiplier="ecp5")
    text, sidecar = verilog(unit, name="rsqrt")
    files = kit_files(unit, sidecar, "rsqrt.v", verilog_text=text, count=20)
    models = {name: (MODELS_DIR / name).read_text() for name in ("LUT4.v", "MULT18X18D.v")}
    assert model_files(text) == models
    assert list(files) == ["rsqrt_tb.v", "rsqrt_x.hex", "rsqrt_y.hex", "rsqrt_e.hex",
                           "LUT4.v", "MULT18X18D.v"]
    assert all(files[name] == model for name, model in models.items())
    assert "Verilog and LUT4.v, MULT18X18D.v, behavioural models" in files["rsqrt_tb.v"]
    assert model_files(verilog(Rsqrt(), name="rsqrt")[0]) == {}
    # Without the Verilog, the kit exports it again to find the primitives.
    assert kit_files(unit, sidecar, "rsqrt.v", count=20) == files
    assert list(kit_files(unit, sidecar, "rsqrt.v", verilog_text=text, testbench=False,
                          fusesoc=True)) == ["LUT4.v", "MULT18X18D.v", "rsqrt.core"]


@needs_icarus
def test_icarus_runs_the_kit_of_a_unit_with_dsp_primitives(tmp_path):
    """The dot stage with MULT18X18D products (signed output nv) simulates with the bundled
    model."""
    unit = Dot(LightingConfig(pipeline=Pipeline(multiplier="ecp5")))
    text, sidecar = verilog(unit, name="dot")
    files = kit_files(unit, sidecar, "dot.v", verilog_text=text, count=150, seed=5)
    assert "MULT18X18D.v" in files
    folder = write(tmp_path, text, files, "dot.v")
    result = run_testbench(folder, "dot_tb", ["dot.v", "dot_tb.v", "MULT18X18D.v"],
                           simulator="icarus")
    assert result.passed and result.vectors == 150, result.output


def test_kit_refuses_a_verilog_name_of_its_own():
    unit = Rsqrt(multiplier="ecp5")
    text, sidecar = verilog(unit, name="rsqrt")
    with pytest.raises(ValueError, match="verilog_name 'MULT18X18D.v' is the name of a file"):
        kit_files(unit, sidecar, "MULT18X18D.v", verilog_text=text, count=5)
    with pytest.raises(ValueError, match="models must be a sequence of Verilog file names"):
        make_bench(sidecar, {"x": [1 << 26]}, {"y": [0], "e": [0]}, models="MULT18X18D.v")


# --- the CLI -------------------------------------------------------------------------------

def test_cli_writes_the_kit(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    arguments = ["verilog", "--cos-frac", "6", "--n-bits", "4", "--internal-frac", "8",
                 "--out-frac", "6", "-o", "ip/lobe.v", "--testbench", "--tb-count", "40",
                 "--tb-seed", "7", "--fusesoc"]
    assert main(arguments) == 0
    out = capsys.readouterr().out
    assert "ip/lobe_tb.v: self-checking test bench lobe_tb, 40 vectors (seed 7)" in out
    assert "ip/lobe_y.hex" in out and "wrote ip/lobe.core: FuseSoC core" in out
    names = sorted(path.name for path in Path("ip").iterdir())
    assert names == ["lobe.core", "lobe.json", "lobe.v", "lobe_cos.hex", "lobe_n.hex",
                     "lobe_tb.v", "lobe_y.hex"]
    first = {name: (Path("ip") / name).read_text() for name in names}
    assert main(arguments) == 0
    assert first == {name: (Path("ip") / name).read_text() for name in names}
    assert len(first["lobe_y.hex"].split()) == 40
    assert str(tmp_path) not in "".join(first.values())


def test_cli_writes_the_dsp_model_with_the_kit(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["verilog", "--design", "rsqrt", "--multiplier", "ecp5", "-o", "ip/rsqrt.v",
                 "--testbench", "--tb-count", "30", "--fusesoc"]) == 0
    out = capsys.readouterr().out
    assert "wrote ip/LUT4.v, ip/MULT18X18D.v: behavioural simulation models" in out
    names = sorted(path.name for path in Path("ip").iterdir())
    assert names == ["LUT4.v", "MULT18X18D.v", "rsqrt.core", "rsqrt.json", "rsqrt.v",
                     "rsqrt_e.hex", "rsqrt_tb.v", "rsqrt_x.hex", "rsqrt_y.hex"]
    assert '- "MULT18X18D.v"' in Path("ip/rsqrt.core").read_text()


def test_cli_checks_the_count_before_writing(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["verilog", "-o", "ip/lobe.v", "--testbench", "--tb-count", "0"]) != 0
    assert "--tb-count must be >= 1" in capsys.readouterr().err
    assert not Path("ip").exists()
