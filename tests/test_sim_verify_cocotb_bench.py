"""The cocotb protocol bench of the emitted Verilog (cocotb's runner with Verilator)."""

import shutil

import pytest

from fxshade.model import DatapathConfig, Pipeline
from fxshade.sim.verify.cocotb_bench import parse_results, run_bench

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


def test_bench_one_testcase():
    result = run_bench(DatapathConfig(), vectors=200, testcase="reset_mid_stream")
    assert result.ok and result.tests == ["reset_mid_stream"]
    assert result.build_cached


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
