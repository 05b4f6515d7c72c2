"""The behavioural models of vendor primitives (``sim/verify/models``), co-simulated: the ECP5
variant's MULT18X18D against the Amaranth behavioural DSP structure and the bit-accurate model.

Each check must be able to fail: mutants of the model (one register stage too few, the clock
enable ignored) are built from a copy in a folder of their own and must be caught.
"""

import shutil
import subprocess

import numpy as np
import pytest

from fxshade.hdl.export import verilog
from fxshade.hdl.units import Lobe, design_unit
from fxshade.model import DatapathConfig, Pipeline, evaluate
from fxshade.sim.tools.verilator import verilator_environ, verilator_root
from fxshade.sim.verify import cosim as V
from fxshade.sim.verify.icarus import cosim_icarus, icarus_available, simulate_icarus
from fxshade.sim.verify.stream import run_stream

pytestmark = pytest.mark.skipif(shutil.which("make") is None or shutil.which("c++") is None,
                                reason="Verilator builds need make and a C++ compiler")

#: 21-bit t and squares: each squaring is 2 x 2 limbs, four MULT18X18D and an adder tree of
#: two levels, which ``split_adders`` cuts; 2**10 cos codes times 16 n codes.
ECP5 = DatapathConfig.from_widths(cos_frac=8, n_bits=4, internal_frac=20, out_frac=8,
                                  pipeline=Pipeline(multiplier="ecp5"))
ECP5_SPLIT = ECP5.replace(pipeline=Pipeline(multiplier="ecp5", split_adders=True))
CONFIGS = {"ecp5": ECP5, "ecp5-split": ECP5_SPLIT}

MODEL = V.MODELS_DIR / "MULT18X18D.v"


@pytest.fixture(scope="module")
def builds():
    made = {}

    def get(name):
        if name not in made:
            made[name] = V.build_unit(CONFIGS[name])
        return made[name]
    return get


def _verilator(*args, cwd):
    command = [str(verilator_root() / "bin" / "verilator"), *args]
    return subprocess.run(command, cwd=cwd, env=verilator_environ(), capture_output=True,
                          text=True, check=False)


def test_model_is_lint_clean(tmp_path):
    result = _verilator("--lint-only", "-Wall", "--top-module", "MULT18X18D", str(MODEL),
                        cwd=tmp_path)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "%Warning" not in result.stderr


def test_model_refuses_unmodelled_modes(tmp_path):
    """A mode the model lacks fails the elaboration instead of simulating something else."""
    (tmp_path / "top.v").write_text(
        'module top(input wire clk, output wire p);\n'
        '  MULT18X18D #(.MULT_BYPASS("ENABLED"), .REG_OUTPUT_CLK("CLK0")) dsp '
        '(.CLK0(clk), .P0(p));\n'
        'endmodule\n')
    result = _verilator("--lint-only", "-Wno-fatal", "--top-module", "top", "top.v", str(MODEL),
                        cwd=tmp_path)
    assert result.returncode != 0
    assert "MULT18X18D_model_does_not_support_MULT_BYPASS" in result.stdout + result.stderr


def test_simulation_models_are_found_in_the_verilog():
    text, _ = verilog(ECP5)
    assert V.simulation_models(text) == [MODEL]
    generic, _ = verilog(ECP5.replace(pipeline=Pipeline()))
    assert V.simulation_models(generic) == []
    assert Lobe(ECP5).simulatable and design_unit("pow", ECP5).simulatable
    V.check_simulatable(ECP5)


def test_unmodelled_primitives_are_refused():
    class Unmodelled(Lobe):
        simulatable = False

    with pytest.raises(ValueError, match="instantiates vendor DSP primitives that have no "
                                         "simulation model here.*MULT18X18D"):
        V.check_simulatable(Unmodelled(ECP5))


def test_the_model_is_in_the_build_key(tmp_path, monkeypatch):
    text, sidecar = verilog(ECP5)
    generic_text, generic_sidecar = verilog(ECP5.replace(pipeline=Pipeline()))
    key, generic_key = V.build_key(text, sidecar), V.build_key(generic_text, generic_sidecar)
    (tmp_path / MODEL.name).write_text(MODEL.read_text() + "// changed\n")
    monkeypatch.setattr(V, "MODELS_DIR", tmp_path)
    assert V.build_key(text, sidecar) != key
    assert V.build_key(generic_text, generic_sidecar) == generic_key


@pytest.mark.parametrize("name", list(CONFIGS))
def test_exhaustive_under_backpressure_and_gaps(builds, name):
    """Every input of the small ECP5 configuration, bit for bit, at the declared latency."""
    config = CONFIGS[name]
    build = builds(name)
    assert V.simulation_models(verilog(config)[0]) == [MODEL]
    latency = build.sidecar["latency_cycles"]
    assert latency == Lobe(config).latency
    report = V.cosim_exhaustive(config, build=build)
    assert report.ok, report.summary()
    assert report.vectors == report.expected_vectors == 2 ** 10 * 16
    assert report.latency_min == report.latency_max == latency
    report = V.cosim_exhaustive(config, build=build, backpressure=0.35, gaps=0.25, seed=5)
    assert report.ok, report.summary()
    assert report.vectors == 2 ** 10 * 16 and report.cycles > 1.5 * report.vectors
    assert report.latency_max > report.latency_min >= latency


@pytest.mark.parametrize("name", list(CONFIGS))
def test_same_outputs_as_the_behavioural_dsp_in_pysim(builds, name):
    """The Verilog with the model and the Amaranth behavioural DSP structure, on the same
    inputs and stall probabilities: the same outputs (the model's) and the same latency."""
    config = CONFIGS[name]
    unit = Lobe(config)
    corner, rand = unit.corner_inputs(), unit.random_inputs(400, seed=8)
    inputs = {key: np.concatenate([corner[key], rand[key]]) for key in corner}
    record = run_stream(unit, inputs, seed=2, gaps=0.25, backpressure=0.3, behavioural_dsp=True)
    assert record.protocol_errors == []
    assert set(record.latencies) == {unit.latency}
    in_verilator, report = V.simulate(builds(name), inputs["cos"], inputs["n"],
                                      backpressure=0.3, gaps=0.25, seed=2)
    assert report.protocol_error is None
    expected = evaluate(inputs["cos"], inputs["n"], config)
    np.testing.assert_array_equal(record.outputs, expected)
    np.testing.assert_array_equal(in_verilator, expected)


@pytest.mark.parametrize("design", ["schlick", "pow"])
def test_baselines_with_ecp5_multipliers(design):
    unit = design_unit(design, ECP5)
    assert unit.options() == {"multiplier": "ecp5", "registered_stall": False}
    assert V.simulation_models(verilog(unit)[0]) == [MODEL]
    report = V.cosim_exhaustive(unit, backpressure=0.3, gaps=0.2, seed=3)
    assert report.ok, report.summary()
    assert report.vectors == unit.exhaustive_count


@pytest.mark.skipif(not icarus_available(),
                    reason="iverilog/vvp not on PATH: the Icarus co-simulation is skipped")
def test_icarus_with_the_model():
    config = ECP5_SPLIT
    cos, n = V.random_vectors(config, 1500, seed=4)
    report = cosim_icarus(config, cos, n, backpressure=0.3, gaps=0.2)
    assert report.ok, report.summary()
    unit = design_unit("schlick", ECP5)
    cos, n = V.random_vectors(unit, 1000, seed=5)
    text, sidecar = verilog(unit)
    outputs, report = simulate_icarus(text, sidecar, cos, n, backpressure=0.2)
    assert report.protocol_error is None
    np.testing.assert_array_equal(outputs, unit.evaluate({"cos": cos, "n": n})["y"])


# Mutants: the checks above must fail with a wrong model.

MUTANTS = {
    # The output register bypassed: one register stage too few.
    "stage-too-few": ('.CLK(REG_OUTPUT_CLK)', '.CLK("NONE")'),
    # The registers load on every clock edge, stalled or not.
    "enable-ignored": ("else if (enable) value <= d;", "else value <= d;"),
}


@pytest.fixture(scope="module")
def mutant_cache(tmp_path_factory):
    return tmp_path_factory.mktemp("mutant-cache")


@pytest.mark.parametrize("mutant", list(MUTANTS))
def test_a_wrong_model_fails_the_cosimulation(mutant, mutant_cache, tmp_path, monkeypatch):
    """The DSP registers carry payload only (the valid bits have a chain of their own): a
    wrong model shows as wrong values at the declared latency."""
    old, new = MUTANTS[mutant]
    text = MODEL.read_text()
    assert text.count(old) >= 1
    (tmp_path / MODEL.name).write_text(text.replace(old, new))
    monkeypatch.setattr(V, "MODELS_DIR", tmp_path)
    build = V.build_unit(ECP5, cache_dir=mutant_cache)
    assert not build.cached
    report = V.cosim_exhaustive(ECP5, build=build, backpressure=0.3, gaps=0.2, seed=1)
    assert not report.ok
    assert report.protocol_error is None and report.mismatches > 0, report.summary()
    # Without stalls, an ignored enable is harmless: backpressure is what finds it.
    report = V.cosim_exhaustive(ECP5, build=build)
    assert report.ok == (mutant == "enable-ignored"), report.summary()


def test_cli_cosimulates_the_ecp5_variant(capsys):
    """``fxshade cosim --multiplier ecp5`` on the default configuration: 17 MULT18X18D."""
    from fxshade.sim.cli import main
    assert main(["cosim", "--multiplier", "ecp5", "--count", "100000", "--backpressure", "0.2",
                 "--gaps", "0.1", "--seed", "6"]) == 0
    out = capsys.readouterr().out
    assert "vectors checked: 100000 of 100000" in out
    assert "mismatches: 0" in out and "PASS" in out
