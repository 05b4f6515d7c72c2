"""The FuseSoC core of an emitted unit: FuseSoC parses it, lints the RTL with Verilator and
runs the self-checking bench (Icarus where installed; Verilator in the slow set)."""

import importlib.util
import os
import shutil
import subprocess
import sys

import pytest

from fxshade.hdl.export import verilog
from fxshade.hdl.lighting_units import Light, Rsqrt
from fxshade.model import DatapathConfig
from fxshade.sim.tools.benchrun import icarus_available
from fxshade.sim.tools.verilator import verilator_environ
from fxshade.sim.verify.fusesoc import core_file, default_version
from fxshade.sim.verify.kit import kit_files

CONFIG = DatapathConfig.from_widths(cos_frac=8, n_bits=5, internal_frac=10, out_frac=8)
VLNV = f"fxshade:fxshade:lobe:{default_version()}"

needs_fusesoc = pytest.mark.skipif(importlib.util.find_spec("fusesoc") is None,
                                   reason="fusesoc is not installed (pip install fusesoc)")


@pytest.fixture(scope="module")
def unit():
    return verilog(CONFIG, name="lobe")


@pytest.fixture
def ip(unit, tmp_path):
    """A folder with the unit, its bench, golden files and core, as the CLI writes them."""
    text, sidecar = unit
    folder = tmp_path / "ip"
    folder.mkdir()
    (folder / "lobe.v").write_text(text)
    for name, content in kit_files(CONFIG, sidecar, "lobe.v", verilog_text=text, fusesoc=True,
                                   count=200, seed=4).items():
        (folder / name).write_text(content)
    return folder


def kit_folder(folder, unit, name, count):
    """``folder`` with the unit's Verilog as ``name.v`` and its kit with a core."""
    text, sidecar = verilog(unit, name=name)
    folder.mkdir()
    (folder / f"{name}.v").write_text(text)
    files = kit_files(unit, sidecar, f"{name}.v", verilog_text=text, fusesoc=True,
                      count=count, seed=6)
    for filename, content in files.items():
        (folder / filename).write_text(content)
    return folder, files


def fusesoc(folder, *arguments, env=None):
    """Run FuseSoC in ``folder`` with its configuration and caches under it."""
    env = dict(os.environ if env is None else env)
    for variable in ("XDG_CONFIG_HOME", "XDG_CACHE_HOME", "XDG_DATA_HOME"):
        env[variable] = str(folder / ".fusesoc-home" / variable.lower())
    return subprocess.run([sys.executable, "-m", "fusesoc.main", "--cores-root", ".",
                           *arguments], cwd=folder, env=env, capture_output=True, text=True,
                          timeout=300, check=False)


def test_text(unit):
    _, sidecar = unit
    text = core_file(sidecar, "lobe.v", ["lobe_tb.v", "lobe_cos.hex", "lobe_n.hex",
                                         "lobe_y.hex"], version="1.2.0")
    assert text.startswith("CAPI=2:\n")
    assert 'name: "fxshade:fxshade:lobe:1.2.0"' in text
    assert text == core_file(sidecar, "lobe.v", ["lobe_tb.v", "lobe_cos.hex", "lobe_n.hex",
                                                 "lobe_y.hex"], version="1.2.0")
    assert '- "lobe_y.hex": {copyto: "lobe_y.hex"}' in text
    for target in ("  default:", "  lint:", "  sim:", "toplevel: lobe_tb", "mode: lint-only",
                   "mode: binary"):
        assert target in text
    rtl_only = core_file(sidecar, "lobe.v", vendor="acme", library="ip")
    assert 'name: "acme:ip:lobe:' in rtl_only and "  sim:" not in rtl_only


def test_text_with_models(unit):
    """The models fileset goes to lint and sim, not to the default target (synthesis flows
    take the primitives from their vendor library); Verilator waives the open pins."""
    _, sidecar = unit
    text = core_file(sidecar, "lobe.v", ["lobe_tb.v", "lobe_y.hex"],
                     model_files=["MULT18X18D.v"], version="1.0")
    assert '  models:\n    files:\n      - "MULT18X18D.v"\n    file_type: verilogSource' in text
    targets = text.split("targets:")[1]
    assert "  default:\n    filesets: [rtl]\n" in targets
    assert "filesets: [rtl, models]\n" in targets
    assert "filesets: [rtl, models, tb, vectors]\n" in targets
    assert "verilator_options: [-Wall, -Wno-PINMISSING]" in targets
    assert '"-std=c++20", "-Wno-PINMISSING"]' in targets
    rtl_only = core_file(sidecar, "lobe.v", model_files=["MULT18X18D.v"], version="1.0")
    assert "filesets: [rtl, models]" in rtl_only and "  sim:" not in rtl_only
    plain = core_file(sidecar, "lobe.v", ["lobe_tb.v", "lobe_y.hex"], version="1.0")
    assert "models" not in plain and "PINMISSING" not in plain


@pytest.mark.parametrize("arguments, message", [
    (dict(verilog_name="/abs/lobe.v"), "verilog_name must hold file names relative"),
    (dict(verilog_name="lobe.txt"), "verilog_name must name a Verilog file"),
    (dict(testbench_files=["../lobe_tb.v"]), "testbench_files must hold file names"),
    (dict(testbench_files=["other.v", "x.hex"]), "must hold the bench lobe_tb.v"),
    (dict(vendor="a:b"), "vendor must match"),
    (dict(version="one"), "version must match"),
    (dict(model_files=["/m/MULT18X18D.v"]), "model_files must hold file names relative"),
    (dict(model_files=["MULT18X18D.txt"]), "model_files must name Verilog files"),
])
def test_errors_name_the_argument(unit, arguments, message):
    _, sidecar = unit
    arguments = {"verilog_name": "lobe.v", **arguments}
    with pytest.raises(ValueError, match=message):
        core_file(sidecar, **arguments)


@needs_fusesoc
def test_fusesoc_lists_and_shows_the_core(ip):
    listed = fusesoc(ip, "core", "list")
    assert listed.returncode == 0, listed.stdout + listed.stderr
    assert VLNV in listed.stdout
    shown = fusesoc(ip, "core", "show", VLNV)
    assert shown.returncode == 0, shown.stdout + shown.stderr
    for target in ("default", "lint", "sim"):
        assert f"\n{target} " in shown.stdout


@needs_fusesoc
@pytest.mark.skipif(shutil.which("make") is None, reason="FuseSoC's Verilator flow needs make")
def test_fusesoc_lint_target(ip):
    result = fusesoc(ip, "run", "--target", "lint", VLNV, env=verilator_environ())
    assert result.returncode == 0, result.stdout + result.stderr
    assert "%Warning" not in result.stdout + result.stderr


@needs_fusesoc
@pytest.mark.skipif(not icarus_available(), reason="Icarus Verilog is not installed")
def test_fusesoc_sim_target_in_icarus(ip):
    result = fusesoc(ip, "run", "--target", "sim", VLNV)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "PASS: 200 vectors" in result.stdout.splitlines()


@pytest.mark.slow
@needs_fusesoc
@pytest.mark.skipif(shutil.which("make") is None or shutil.which("c++") is None,
                    reason="Verilator builds need make and a C++ compiler")
def test_fusesoc_sim_target_in_verilator(ip):
    """Slow (about 30 s): FuseSoC's Verilator build compiles Verilator's runtime each time."""
    result = fusesoc(ip, "run", "--target", "sim", "--tool", "verilator", VLNV,
                     env=verilator_environ())
    assert result.returncode == 0, result.stdout + result.stderr
    assert "PASS: 200 vectors" in result.stdout.splitlines()


def test_core_of_the_lighting_unit_lists_every_golden_file(tmp_path):
    """The lighting unit's core: 25 input and 3 output golden files, each copied to the work
    folder; FuseSoC parses it and, with Icarus, its sim target passes."""
    unit = Light()
    folder, files = kit_folder(tmp_path / "light", unit, "light", 120)
    core = files["light.core"]
    fields = [*unit.input_formats, *unit.output_formats]
    for field in fields:
        assert f'- "light_{field}.hex": {{copyto: "light_{field}.hex"}}' in core
    assert core.count("copyto") == len(fields) == 28
    assert "models" not in core and "toplevel: light_tb" in core
    if importlib.util.find_spec("fusesoc") is None:
        return
    vlnv = f"fxshade:fxshade:light:{default_version()}"
    shown = fusesoc(folder, "core", "show", vlnv)
    assert shown.returncode == 0, shown.stdout + shown.stderr
    if icarus_available():
        result = fusesoc(folder, "run", "--target", "sim", vlnv)
        assert result.returncode == 0, result.stdout + result.stderr
        assert "PASS: 120 vectors" in result.stdout.splitlines()


@needs_fusesoc
@pytest.mark.skipif(not icarus_available(), reason="Icarus Verilog is not installed")
def test_fusesoc_simulates_a_unit_with_dsp_primitives_in_icarus(tmp_path):
    """The rsqrt stage built with MULT18X18D: the core brings the model to the simulator."""
    folder, files = kit_folder(tmp_path / "rsqrt", Rsqrt(multiplier="ecp5"), "rsqrt", 150)
    assert "MULT18X18D.v" in files and '- "MULT18X18D.v"' in files["rsqrt.core"]
    result = fusesoc(folder, "run", "--target", "sim", f"fxshade:fxshade:rsqrt:{default_version()}")
    assert result.returncode == 0, result.stdout + result.stderr
    assert "PASS: 150 vectors" in result.stdout.splitlines()


@pytest.mark.slow
@needs_fusesoc
@pytest.mark.skipif(shutil.which("make") is None or shutil.which("c++") is None,
                    reason="Verilator builds need make and a C++ compiler")
def test_fusesoc_simulates_a_unit_with_dsp_primitives_in_verilator(tmp_path):
    """Slow (about a minute): the same in Verilator, whose open-pin warnings the core waives."""
    folder, _ = kit_folder(tmp_path / "rsqrt", Rsqrt(multiplier="ecp5"), "rsqrt", 150)
    result = fusesoc(folder, "run", "--target", "sim", "--tool", "verilator",
                     f"fxshade:fxshade:rsqrt:{default_version()}", env=verilator_environ())
    assert result.returncode == 0, result.stdout + result.stderr
    assert "PASS: 150 vectors" in result.stdout.splitlines()
