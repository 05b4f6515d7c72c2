"""The emitted Verilog, compiled by Verilator, against the bit-accurate model.

Builds go to the session's cache (``$FXSHADE_CACHE_DIR``, else the user cache), so that a
second run of the suite compiles nothing; the cache test uses a fresh folder of its own.
"""

import dataclasses
import json
import shutil

import numpy as np
import pytest

from fxshade.hdl.export import verilog
from fxshade.model import DatapathConfig, Pipeline, evaluate
from fxshade.sim.verify import cosim as V
from fxshade.sim.tools.cache import cache_root
from fxshade.sim.cli import main
from fxshade.sim.verify.icarus import cosim_icarus, icarus_available, simulate_icarus

pytestmark = pytest.mark.skipif(shutil.which("make") is None or shutil.which("c++") is None,
                                reason="Verilator builds need make and a C++ compiler")


CONFIGS = {
    "default": DatapathConfig(),
    "truncate": DatapathConfig.from_widths(rounding="truncate"),
    "norm-seed": DatapathConfig.from_widths(normalization="seed"),
    "norm-blinn": DatapathConfig.from_widths(normalization="blinn", recip_frac_bits=24),
    "n-const": DatapathConfig.from_widths(n_const=100),
    "squarings-3": DatapathConfig.from_widths(squarings=3, internal_frac=20),
    "squarings-5": DatapathConfig.from_widths(squarings=5, out_frac=14),
    "narrow-frac-n": DatapathConfig.from_widths(cos_frac=12, n_bits=8, n_frac=3,
                                                internal_frac=14, out_frac=10,
                                                out_rounding="truncate"),
    "single-stage": DatapathConfig.from_widths(pipeline=Pipeline(registers="single")),
    "mul-regs": DatapathConfig.from_widths(pipeline=Pipeline(mul_input_regs=1,
                                                             mul_output_regs=2)),
}


@pytest.fixture(scope="session")
def builds():
    """Builds by configuration name, made on first use."""
    made = {}

    def get(name):
        if name not in made:
            made[name] = V.build_config(CONFIGS[name])
        return made[name]
    return get


@pytest.mark.parametrize("name", list(CONFIGS))
def test_reduced_exhaustive(builds, name):
    """Every cos code (outside [-1, 1] included) times a spread of n codes, bit for bit."""
    config = CONFIGS[name]
    report = V.cosim_exhaustive(config, n_codes=V.n_code_spread(config), build=builds(name))
    assert report.protocol_error is None
    assert report.mismatches == 0, report.summary()
    rows = 1 if config.n_const is not None else len(V.n_code_spread(config))
    assert report.vectors == report.expected_vectors == (config.cos.max_code
                                                         - config.cos.min_code + 1) * rows
    latency = report.build.sidecar["latency_cycles"]
    assert report.latency_min == report.latency_max == latency
    assert report.cycles == report.vectors + latency


def test_backpressure_and_gaps(builds):
    config = CONFIGS["default"]
    report = V.cosim_exhaustive(config, n_codes=[0, 1, 37, 1023], build=builds("default"),
                                backpressure=0.4, gaps=0.3, seed=7)
    assert report.ok, report.summary()
    assert report.latency_max > report.latency_min == report.build.sidecar["latency_cycles"]
    # Stalls and gaps cost cycles: without them the run would take vectors + latency.
    assert report.cycles > 1.5 * report.vectors


def test_chunks_smaller_than_a_row(builds, monkeypatch):
    """Wide cos formats are compared in chunks that split a row of cos codes; forced here
    with a small chunk, the result is the same as with whole rows."""
    config, other = CONFIGS["default"], CONFIGS["truncate"]
    reports = []
    for chunk in (1 << 20, 1 << 15):
        monkeypatch.setattr(V, "CHUNK_VECTORS", chunk)
        reports.append(V.cosim_exhaustive(config, n_codes=[2, 700], build=builds("default"),
                                          model_config=other, max_report=4))
    whole, split = reports
    assert split.vectors == whole.vectors == 2 << 18
    assert split.mismatches == whole.mismatches > 0
    assert split.first_mismatches == whole.first_mismatches


def test_random_vectors_with_backpressure(builds):
    for name in ("norm-seed", "n-const"):
        report = V.cosim_random(CONFIGS[name], 100_000, seed=3, backpressure=0.25, gaps=0.1,
                                build=builds(name))
        assert report.ok, report.summary()


def test_mismatches_are_reported(builds):
    """Compared with another model (truncating instead of rounding), the outputs differ:
    the report counts them and lists the first, each with its inputs, as both models say."""
    config, other = CONFIGS["default"], CONFIGS["truncate"]
    n_codes = np.array([3, 500])
    report = V.cosim_exhaustive(config, n_codes=n_codes, build=builds("default"),
                                model_config=other, max_report=5)
    cos = config.cos.codes()
    differ = sum(int((evaluate(cos, n, config) != evaluate(cos, n, other)).sum())
                 for n in n_codes)
    assert differ > 0
    assert report.mismatches == differ
    assert not report.ok
    assert len(report.first_mismatches) == 5
    for mismatch in report.first_mismatches:
        assert mismatch.expected == {"y": evaluate(mismatch.cos_code, mismatch.n_code, other)}
        assert mismatch.got == {"y": evaluate(mismatch.cos_code, mismatch.n_code, config)}
        assert mismatch.fields == ("y",)
        assert str(mismatch).startswith(f"cos code {mismatch.cos_code}, n code ")
    assert "mismatch: cos code" in report.summary()


def test_wrong_latency_is_a_protocol_error(builds):
    build = builds("default")
    latency = build.sidecar["latency_cycles"]
    wrong = dataclasses.replace(build, sidecar={**build.sidecar, "latency_cycles": latency + 1})
    report = V.cosim_vectors(CONFIGS["default"], np.arange(100), np.full(100, 5), build=wrong)
    assert not report.ok
    assert f"came out after {latency} cycles; the declared latency is {latency + 1}" \
        in report.protocol_error


def test_simulate_returns_outputs(builds):
    config = CONFIGS["squarings-3"]
    cos, n = V.random_vectors(config, 5000, seed=11)
    outputs, report = V.simulate(builds("squarings-3"), cos, n, backpressure=0.3, seed=2)
    assert report.protocol_error is None
    np.testing.assert_array_equal(outputs, evaluate(cos, n, config))


@pytest.mark.skipif(not icarus_available(),
                    reason="iverilog/vvp not on PATH: the Icarus co-simulation is skipped")
@pytest.mark.parametrize("name", ["default", "n-const", "norm-seed"])
def test_icarus_same_vectors(builds, name):
    """The vectors that Verilator runs also run through Icarus: both equal the model."""
    config = CONFIGS[name]
    cos, n = V.random_vectors(config, 3000, seed=5)
    cos = np.concatenate([[config.cos.one, 0, -1, config.cos.min_code, config.cos.max_code],
                          cos])
    if n is not None:
        n = np.concatenate([[0, config.n.max_code, 1, 0, config.n.max_code], n])
    in_verilator, report = V.simulate(builds(name), cos, n, backpressure=0.3, gaps=0.2)
    assert report.protocol_error is None
    text, sidecar = verilog(config)
    in_icarus, report = simulate_icarus(text, sidecar, cos, n, backpressure=0.3, gaps=0.2,
                                        seed=9)
    assert report.protocol_error is None
    expected = evaluate(cos, n, config)
    np.testing.assert_array_equal(in_icarus, expected)
    np.testing.assert_array_equal(in_verilator, expected)


@pytest.mark.skipif(not icarus_available(),
                    reason="iverilog/vvp not on PATH: the Icarus co-simulation is skipped")
def test_icarus_reports_mismatches():
    config, other = CONFIGS["default"], CONFIGS["truncate"]
    cos, n = V.random_vectors(config, 2000, seed=1)
    report = cosim_icarus(config, cos, n, model_config=other, max_report=3)
    assert report.mismatches == int((evaluate(cos, n, config) != evaluate(cos, n, other)).sum())
    assert report.mismatches > 0 and len(report.first_mismatches) == 3 and not report.ok


def test_cache_reuse(builds, tmp_path):
    """The first build compiles; the second, with the same configuration, finds it."""
    config = CONFIGS["squarings-3"]
    # Verilator's runtime objects, the same for every design, come from the session cache
    # (made by its first build), so that only the design is compiled here.
    builds("default")
    for runtime in (cache_root() / "verilator").glob("runtime-*"):
        if not runtime.name.endswith(".tmp"):
            shutil.copytree(runtime, tmp_path / "verilator" / runtime.name)
    first = V.build_config(config, cache_dir=tmp_path)
    assert not first.cached
    stamp = first.executable.stat().st_mtime_ns
    second = V.build_config(config, cache_dir=tmp_path)
    assert second.cached and second.key == first.key
    assert second.executable == first.executable
    assert second.executable.stat().st_mtime_ns == stamp
    assert second.seconds < 1.0
    meta = json.loads((first.executable.parent / "build.json").read_text())
    assert meta["key"] == first.key and meta["runtime_reused"]
    # Another design (here: another module name) is another build.
    text, sidecar = verilog(config, name="other_lobe")
    assert V.build_key(text, sidecar) != first.key


def test_bad_arguments(builds):
    config = CONFIGS["default"]
    build = builds("default")
    with pytest.raises(ValueError, match=r"backpressure must be a probability in \[0, 1\)"):
        V.cosim_exhaustive(config, n_codes=[1], build=build, backpressure=1.0)
    with pytest.raises(ValueError, match=r"gaps must be a probability"):
        V.cosim_random(config, 10, build=build, gaps=-0.1)
    with pytest.raises(ValueError, match=r"n_codes must lie in \[0, 1023\]"):
        V.cosim_exhaustive(config, n_codes=[1024], build=build)
    with pytest.raises(ValueError, match="same length"):
        V.cosim_vectors(config, [1, 2], [3], build=build)
    with pytest.raises(ValueError, match="another unit or configuration"):
        V.cosim_exhaustive(CONFIGS["truncate"], n_codes=[1], build=build)
    with pytest.raises(ValueError, match="sidecar.*lacks the role 'out_y'"):
        ports = {k: v for k, v in build.sidecar["ports"].items() if k != "out_y"}
        V.build("module x; endmodule\n", {**build.sidecar, "ports": ports})


def test_cli(builds, capsys, tmp_path):
    builds("default")
    assert main(["cosim", "--count", "20000", "--backpressure", "0.2", "--gaps", "0.1",
                 "--seed", "4"]) == 0
    out = capsys.readouterr().out
    assert "build: cached" in out
    assert "vectors checked: 20000 of 20000" in out
    assert "mismatches: 0" in out and " vectors/s" in out and "PASS" in out

    other = tmp_path / "truncate.json"
    CONFIGS["truncate"].save(other)
    assert main(["cosim", "--count", "20000", "--model-config", str(other)]) == 1
    out = capsys.readouterr().out
    assert "mismatch: cos code" in out and "FAIL" in out

    assert main(["cosim", "--count", "0"]) == 2
    assert "--count must be at least 1" in capsys.readouterr().err


@pytest.mark.parametrize("design", ["lobe", "schlick"])
def test_cli_takes_a_sidecar_as_config(design, capsys, tmp_path):
    """A sidecar of fxshade verilog is a --config: its unit is co-simulated."""
    small = ["--cos-frac", "8", "--n-bits", "5", "--internal-frac", "10", "--out-frac", "8"]
    assert main(["verilog", "--design", design, *small, "-o", str(tmp_path / "unit.v")]) == 0
    capsys.readouterr()
    assert main(["cosim", "--count", "5000", "--backpressure", "0.2", "--config",
                 str(tmp_path / "unit.json")]) == 0
    out = capsys.readouterr().out
    assert "vectors checked: 5000 of 5000" in out and "PASS" in out
    expected = "Schlick" if design == "schlick" else "lobe unit"
    assert expected in out
    if design == "schlick":
        # A baseline's formats are fixed by its sidecar: width flags do not apply.
        assert main(["cosim", "--count", "10", "--config", str(tmp_path / "unit.json"),
                     "--out-frac", "6"]) == 2
        assert "--out-frac does not apply" in capsys.readouterr().err


@pytest.mark.parametrize("design", ["schlick", "pow", "lyon8", "lyon32"])
def test_cli_cosimulates_every_design(design, capsys):
    small = ["--cos-frac", "8", "--n-bits", "5", "--internal-frac", "10", "--out-frac", "8"]
    mode = ["--exhaustive"] if design.startswith("lyon") else ["--count", "20000"]
    assert main(["cosim", "--design", design, *small, *mode, "--backpressure", "0.25",
                 "--gaps", "0.1"]) == 0
    out = capsys.readouterr().out
    assert "mismatches: 0" in out and "PASS" in out


@pytest.mark.slow
def test_exhaustive_default_benchmark(capsys):
    """The benchmark: every cos code times every n code (2**28 vectors) of the default
    configuration, compared with the model; the target is 60 s on two cores."""
    report = V.cosim_exhaustive(DatapathConfig())
    with capsys.disabled():
        print(f"\nexhaustive default: build {'cached' if report.build.cached else 'compiled'} "
              f"in {report.build.seconds:.1f} s\n{report.summary()}")
    assert report.ok
    assert report.vectors == 1 << 28


@pytest.mark.parametrize("mapping", ["ice40", "xilinx"])
def test_the_plain_square_mappings_cosimulate_exhaustively(mapping):
    """Squares by the iCE40 or Xilinx plan (a 16 x 16 or 17 x 17 product and 5 or 4 rows at
    these widths) are plain Verilog: every input, bit-exact, under backpressure and gaps."""
    config = DatapathConfig.from_widths(cos_frac=10, n_bits=6, internal_frac=20, out_frac=10,
                                        pipeline=Pipeline(multiplier=mapping))
    assert [mul.a_width for mul in config.multiplications() if mul.square] == [15, 21, 21, 21]
    report = V.cosim_exhaustive(config, backpressure=0.2, gaps=0.1)
    assert report.ok and report.vectors == 2 ** 12 * 64
