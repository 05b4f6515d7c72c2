"""The cocotb protocol bench of the emitted Verilog (cocotb's runner with Verilator), on the
lobe family and on the lighting units (many input fields, several outputs, signed outputs)."""

import json
import shutil

import numpy as np
import pytest

from fxshade.hdl.export import sidecar as make_sidecar
from fxshade.hdl.lighting_units import Light, Rsqrt
from fxshade.model import DatapathConfig, Pipeline
from fxshade.sim.verify.cocotb_bench import (bench_vectors, load_vectors, parse_results,
                                             run_bench, save_vectors)

pytest.importorskip("cocotb_tools.runner")
pytestmark = pytest.mark.skipif(shutil.which("make") is None or shutil.which("c++") is None,
                                reason="Verilator builds need make and a C++ compiler")

BENCH_TESTS = ["full_rate", "backpressure_and_gaps", "reset_mid_stream"]


def test_bench_default():
    result = run_bench(DatapathConfig(), vectors=1500, seed=1, backpressure=0.35, gaps=0.25)
    assert result.ok, result.summary()
    assert result.tests == BENCH_TESTS


def test_bench_constant_n_single_stage():
    """No n port and another latency: the bench takes both from the sidecar."""
    config = DatapathConfig.from_widths(n_const=37, normalization="seed",
                                        pipeline=Pipeline(registers="single"))
    result = run_bench(config, vectors=800, seed=2, backpressure=0.5, gaps=0.1)
    assert result.ok, result.summary()
    assert result.tests == BENCH_TESTS


@pytest.mark.parametrize("design", ["schlick", "pow"])
def test_bench_runs_the_baselines(design):
    """The bench takes any unit of the cos-and-n family: its ports, latency and model."""
    from fxshade.hdl.units import design_unit
    unit = design_unit(design, DatapathConfig.from_widths(cos_frac=8, n_bits=5,
                                                          internal_frac=10, out_frac=8))
    result = run_bench(unit, vectors=400, seed=4, backpressure=0.3, gaps=0.2)
    assert result.ok, result.summary()
    assert result.tests == BENCH_TESTS


@pytest.mark.parametrize("split_adders", [False, True])
def test_bench_runs_the_ecp5_variant(split_adders):
    """MULT18X18D instances simulate with the model of ``sim/verify/models``; 21-bit squares
    take four of them and an adder tree."""
    config = DatapathConfig.from_widths(cos_frac=8, n_bits=4, internal_frac=20, out_frac=8,
                                        pipeline=Pipeline(multiplier="ecp5",
                                                          split_adders=split_adders))
    result = run_bench(config, vectors=400, seed=5, backpressure=0.3, gaps=0.2)
    assert result.ok, result.summary()
    assert result.tests == BENCH_TESTS


def test_bench_detects_mismatches():
    """Against a different model every test fails, naming the input and both outputs: the
    results file is read, although cocotb's runner returns normally."""
    result = run_bench(DatapathConfig(), vectors=300, seed=3,
                       model_config=DatapathConfig.from_widths(rounding="truncate"))
    assert not result.ok
    assert set(result.failures) == set(BENCH_TESTS)
    for message in result.failures.values():
        assert "cos code" in message and "expected" in message and "got" in message


def test_bench_runs_a_unit_with_a_signed_output():
    """The rsqrt stage: outputs y and a signed 2-bit e (-1 or 0), read sign-extended."""
    unit = Rsqrt()
    assert unit.output_formats["e"].signed
    expected = unit.evaluate(bench_vectors(unit, 200, 6))
    assert (expected["e"] < 0).any() and (expected["e"] == 0).any()
    result = run_bench(unit, vectors=200, seed=6, backpressure=0.4, gaps=0.3)
    assert result.ok, result.summary()
    assert result.tests == BENCH_TESTS


def test_bench_detects_a_broken_model(monkeypatch):
    """A model that is wrong in one field of one vector fails every test, and the message
    names the vector's input codes and the wrong field."""
    unit = Rsqrt()
    inputs = bench_vectors(unit, 200, 6)
    real = unit.evaluate

    def broken(codes, *, threads=None):
        outputs = real(codes, threads=threads)
        outputs["e"] = outputs["e"].copy()
        outputs["e"][5] = -1 - outputs["e"][5]
        return outputs

    monkeypatch.setattr(unit, "evaluate", broken)
    result = run_bench(unit, vectors=200, seed=6, backpressure=0.4, gaps=0.3)
    assert not result.ok
    assert set(result.failures) == set(BENCH_TESTS)
    for message in result.failures.values():
        assert f"vector 5 (x code {inputs['x'][5]}): expected y " in message, message
        assert "wrong: e" in message and "got y" in message, message


def test_bench_runs_the_lighting_unit():
    """The default lighting unit: 25 input fields (signed normal and vectors, unsigned colours
    and n), outputs r, g and b; its corners and a few hundred random fragments."""
    unit = Light()
    result = run_bench(unit, vectors=300, seed=7)
    assert result.ok, result.summary()
    assert result.tests == BENCH_TESTS


def test_bench_vectors_are_corners_then_random():
    unit = Light()
    vectors = bench_vectors(unit, 50, 3)
    assert list(vectors) == list(unit.input_formats)
    corners, rand = unit.corner_inputs(), unit.random_inputs(50, 3)
    for field, codes in vectors.items():
        assert codes.dtype == np.int64
        np.testing.assert_array_equal(codes, np.concatenate([corners[field], rand[field]]))
    assert any(unit.input_formats[field].signed and (codes < 0).any()
               for field, codes in vectors.items())


def test_vectors_file_round_trip(tmp_path):
    unit = Rsqrt()
    inputs = bench_vectors(unit, 20, 1)
    expected = unit.evaluate(inputs)
    save_vectors(tmp_path / "v.npz", inputs, expected)
    again_inputs, again_expected = load_vectors(tmp_path / "v.npz")
    assert list(again_inputs) == ["x"] and list(again_expected) == ["y", "e"]
    np.testing.assert_array_equal(again_expected["e"], expected["e"])
    np.savez(tmp_path / "bad.npz", x=np.zeros(2))
    with pytest.raises(ValueError, match="holds 'x', not in_<field> or out_<field>"):
        load_vectors(tmp_path / "bad.npz")


def test_tests_module_makes_its_vectors_without_a_file(tmp_path, monkeypatch):
    """Started without a vectors file, the tests take the sidecar's unit's vectors and the
    model of FXSHADE_COCOTB_MODEL_CONFIG."""
    from fxshade.sim.verify import cocotb_tests
    unit = Rsqrt()
    sidecar = make_sidecar(unit)
    model = Rsqrt(multiplier="ecp5")
    (tmp_path / "model.json").write_text(json.dumps(model.to_dict()))
    monkeypatch.delenv("FXSHADE_COCOTB_VECTORS_FILE", raising=False)
    monkeypatch.setenv("FXSHADE_COCOTB_MODEL_CONFIG", str(tmp_path / "model.json"))
    inputs, expected = cocotb_tests._vectors(sidecar, 30, 2)
    np.testing.assert_array_equal(inputs["x"], bench_vectors(unit, 30, 2)["x"])
    assert set(expected) == {"y", "e"} and len(expected["y"]) == len(inputs["x"])


def test_bench_one_testcase():
    """One test of the module; a second run takes the build from the cache (whichever test
    built it first: the first run's own build when the cache was cold)."""
    result = run_bench(DatapathConfig(), vectors=200, testcase="reset_mid_stream")
    assert result.ok and result.tests == ["reset_mid_stream"]
    again = run_bench(DatapathConfig(), vectors=100, testcase="full_rate")
    assert again.ok and again.tests == ["full_rate"]
    assert again.build_cached


@pytest.mark.slow
def test_builds_share_the_runtime_objects(tmp_path):
    """Slow (two builds from an empty cache, about 90 s): the first build compiles Verilator's
    runtime and keeps it; the second, of another design, compiles only the design and runs."""
    from fxshade.hdl.units import design_unit
    from fxshade.sim.verify.cocotb_bench import RUNTIME_OBJECTS
    config = DatapathConfig.from_widths(cos_frac=6, n_bits=3, internal_frac=8, out_frac=6)
    first = run_bench(config, vectors=50, cache_dir=tmp_path)
    assert first.ok and not first.build_cached, first.summary()
    (runtime,) = (tmp_path / "cocotb").glob("runtime-*")
    assert sorted(path.name for path in runtime.iterdir()) == sorted(RUNTIME_OBJECTS)
    second = run_bench(design_unit("schlick", config), vectors=50, cache_dir=tmp_path)
    assert second.ok and not second.build_cached, second.summary()
    logs = {path.parent.name: path.read_text() for path in
            (tmp_path / "cocotb").glob("*/build.log")}
    assert len(logs) == 2
    compiled = [sum(f"-o {name} " in log for name in RUNTIME_OBJECTS) for log in logs.values()]
    assert sorted(compiled) == [0, len(RUNTIME_OBJECTS)], compiled


def test_parse_results_refuses_missing_or_empty(tmp_path):
    with pytest.raises(RuntimeError, match="no results file"):
        parse_results(tmp_path / "none.xml")
    empty = tmp_path / "empty.xml"
    empty.write_text("<testsuites><testsuite name='x' tests='0'/></testsuites>")
    with pytest.raises(RuntimeError, match="lists no test"):
        parse_results(empty)


def test_bad_arguments():
    with pytest.raises(ValueError, match=r"backpressure must be a probability in \[0, 1\)"):
        run_bench(backpressure=1.5)
    with pytest.raises(ValueError, match="vectors must be an int >= 1"):
        run_bench(vectors=0)
    with pytest.raises(ValueError, match="model_config must have the cos and n formats"):
        run_bench(model_config=DatapathConfig.from_widths(cos_frac=12))
    with pytest.raises(ValueError, match="model_config must have the output y formats"):
        run_bench(model_config=DatapathConfig.from_widths(out_frac=12))
    with pytest.raises(ValueError, match="model_config must have the x formats"):
        run_bench(Rsqrt(), model_config=Light())
