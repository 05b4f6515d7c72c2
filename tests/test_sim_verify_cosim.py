"""The emitted Verilog, compiled by Verilator, against the bit-accurate model.

Builds go to the session's cache (``$FXSHADE_CACHE_DIR``, else the user cache), so that a
second run of the suite compiles nothing; the cache test uses a fresh folder of its own.
"""

import dataclasses
import json
import operator
import re
import shutil
from functools import reduce

import numpy as np
import pytest
from amaranth.hdl import Module, Signal
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from fxshade.hdl.export import sidecar as make_sidecar, verilog
from fxshade.hdl.fixed import shape_of
from fxshade.hdl.unit import Unit
from fxshade.model import FixedFormat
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


# A unit of several fields of each kind, to co-simulate something other than the lobe family.

@dataclasses.dataclass(frozen=True)
class FieldsConfig:
    """The configuration of :class:`FieldsUnit`.

    Attributes
    ----------
    inputs : tuple of (str, bool, int)
        The input fields as ``(name, signed, bits)``, in port order; integers (no fraction
        bits). At least two of them unsigned.
    product_bits : int
        Width of the output ``p``.
    xor_bits : int
        Width of the output ``x``; 0 for no such output.
    latency : int
        Register columns, at least 1.
    wrong : str
        For a deliberately wrong model: the output field whose bit 0 :meth:`FieldsUnit.evaluate`
        flips where the first input's code is even; empty for the right model.
    """
    inputs: tuple = (("a", True, 10), ("b", False, 7), ("c", False, 40))
    product_bits: int = 20
    xor_bits: int = 0
    latency: int = 2
    wrong: str = ""

    def to_dict(self):
        return {"inputs": [list(entry) for entry in self.inputs],
                "product_bits": self.product_bits, "xor_bits": self.xor_bits,
                "latency": self.latency, "wrong": self.wrong}


class FieldsUnit(Unit):
    """``s = (sum of the signed inputs) - (sum of the unsigned inputs)``, signed and exact;
    ``p``: the low ``product_bits`` bits of the product of the first two unsigned inputs;
    optionally ``x``: the XOR of every input's low ``xor_bits`` bits. A global-stall pipeline
    of ``latency`` register columns."""

    kind = "fields"
    config_type = FieldsConfig

    name = "fxshade_fields"
    description = "a test unit of several input and output fields"

    @property
    def input_formats(self):
        return {name: FixedFormat(is_signed, bits, 0)
                for name, is_signed, bits in self.config.inputs}

    def _unsigned(self):
        return [name for name, fmt in self.input_formats.items() if not fmt.signed][:2]

    @property
    def output_formats(self):
        formats = self.input_formats.values()
        hi = sum(fmt.max_code for fmt in formats if fmt.signed)
        lo = sum(fmt.min_code for fmt in formats if fmt.signed) - \
            sum(fmt.max_code for fmt in formats if not fmt.signed)
        outputs = {"s": FixedFormat(True, max((-lo - 1).bit_length(), hi.bit_length()) + 1, 0),
                   "p": FixedFormat(False, self.config.product_bits, 0)}
        if self.config.xor_bits:
            outputs["x"] = FixedFormat(False, self.config.xor_bits, 0)
        return outputs

    @property
    def latency(self):
        return self.config.latency

    def _evaluate(self, inputs, threads=None):
        formats = self.input_formats
        s = np.zeros(len(next(iter(inputs.values()))), dtype=np.int64)
        for name, fmt in formats.items():
            if fmt.signed:
                s += inputs[name]
            else:
                s -= inputs[name]
        first, second = self._unsigned()
        product = inputs[first].astype(np.uint64) * inputs[second].astype(np.uint64)
        outputs = {"s": s, "p": (product & np.uint64((1 << self.config.product_bits) - 1))
                   .astype(np.int64)}
        if self.config.xor_bits:
            outputs["x"] = reduce(np.bitwise_xor, [
                inputs[name] & ((1 << min(fmt.word_bits, self.config.xor_bits)) - 1)
                for name, fmt in formats.items()])
        if self.config.wrong:
            even = (inputs[next(iter(formats))] & 1) == 0
            outputs[self.config.wrong] = np.where(even, outputs[self.config.wrong] ^ 1,
                                                  outputs[self.config.wrong])
        return outputs

    def component(self, *, behavioural_dsp=False):
        return FieldsComponent(self)

    def uniform_inputs(self, count, seed=0):
        rng = np.random.default_rng(seed)
        return {name: rng.integers(fmt.min_code, fmt.max_code, count, dtype=np.int64,
                                   endpoint=True) for name, fmt in self.input_formats.items()}

    random_inputs = uniform_inputs

    def corner_inputs(self):
        return {name: np.array([fmt.min_code, fmt.max_code, 0, fmt.max_code, fmt.min_code],
                               dtype=np.int64) for name, fmt in self.input_formats.items()}


class FieldsComponent(wiring.Component):
    """The stream pipeline of a :class:`FieldsUnit`.

    Members
    -------
    input : ``In(stream.Signature(StructLayout({field: shape, ...})))``
    output : ``Out(stream.Signature(StructLayout({"s": ..., "p": ...[, "x": ...]})))``
    """

    def __init__(self, unit):
        self._unit = unit
        layout = {direction: data.StructLayout({name: shape_of(fmt)
                                                for name, fmt in formats.items()})
                  for direction, formats in (("input", unit.input_formats),
                                             ("output", unit.output_formats))}
        super().__init__({"input": In(stream.Signature(layout["input"])),
                          "output": Out(stream.Signature(layout["output"]))})

    def elaborate(self, platform):
        m = Module()
        unit, config = self._unit, self._unit.config
        payload = self.input.payload
        fields = {name: getattr(payload, name) for name in unit.input_formats}
        formats = unit.input_formats
        first, second = unit._unsigned()
        values = {
            "s": sum(value for name, value in fields.items() if formats[name].signed)
            - sum(value for name, value in fields.items() if not formats[name].signed),
            "p": (fields[first] * fields[second])[:config.product_bits]}
        if config.xor_bits:
            values["x"] = reduce(operator.xor, [
                value.as_unsigned()[:min(formats[name].word_bits, config.xor_bits)]
                for name, value in fields.items()])
        stall = Signal()
        m.d.comb += [stall.eq(self.output.valid & ~self.output.ready),
                     self.input.ready.eq(~stall)]
        valid, columns = self.input.valid, values
        for stage in range(config.latency):
            next_valid = Signal(name=f"valid_{stage}")
            registers = {name: Signal(shape_of(fmt), name=f"{name}_{stage}")
                         for name, fmt in unit.output_formats.items()}
            with m.If(~stall):
                m.d.sync += next_valid.eq(valid)
                m.d.sync += [registers[name].eq(columns[name]) for name in registers]
            valid, columns = next_valid, registers
        m.d.comb += self.output.valid.eq(valid)
        m.d.comb += [getattr(self.output.payload, name).eq(value)
                     for name, value in columns.items()]
        return m


FIELDS = FieldsUnit()


@pytest.fixture(scope="session")
def fields_build():
    return V.build_unit(FIELDS)


def test_fields_unit_matches_with_gaps_and_backpressure(fields_build):
    """Every output field of a unit with signed, unsigned and 40-bit fields, bit for bit,
    under random gaps and backpressure."""
    assert fields_build.out_dtype == np.uint64  # s is 42 bits wide
    report = V.cosim_random(FIELDS, 200_000, seed=5, backpressure=0.3, gaps=0.2,
                            build=fields_build)
    assert report.ok, report.summary()
    assert report.field_mismatches == {"s": 0, "p": 0}
    assert report.latency_min == FIELDS.latency < report.latency_max
    corners = V.cosim_vectors(FIELDS, FIELDS.corner_inputs(), build=fields_build)
    assert corners.ok and corners.vectors == 5


def test_fields_unit_mismatches_name_the_fields(fields_build):
    """A model that is wrong in p (bit 0 flipped where a is even) gives mismatches in p alone,
    each with its inputs and both outputs."""
    wrong = FieldsUnit(dataclasses.replace(FIELDS.config, wrong="p"))
    inputs = FIELDS.uniform_inputs(30_000, seed=2)
    report = V.cosim_vectors(FIELDS, inputs, build=fields_build, model_config=wrong,
                             backpressure=0.2, gaps=0.1, max_report=4)
    even = int(((inputs["a"] & 1) == 0).sum())
    assert report.mismatches == even > 0 and not report.ok
    assert report.field_mismatches == {"s": 0, "p": even}
    assert f"mismatches: {even} (s 0, p {even})" in report.summary()
    assert len(report.first_mismatches) == 4
    for mismatch in report.first_mismatches:
        assert mismatch.fields == ("p",)
        index = int(np.flatnonzero((inputs["a"] == mismatch.inputs["a"])
                                   & (inputs["c"] == mismatch.inputs["c"]))[0])
        assert mismatch.inputs == {name: int(codes[index]) for name, codes in inputs.items()}
        right = FIELDS.evaluate({name: codes[index:index + 1] for name, codes in inputs.items()})
        assert mismatch.got == {name: int(codes[0]) for name, codes in right.items()}
        assert mismatch.expected == {"s": mismatch.got["s"], "p": mismatch.got["p"] ^ 1}
        assert re.fullmatch(r"a code -?\d+, b code \d+, c code \d+: expected s -?\d+, p \d+; "
                            r"got s -?\d+, p \d+ \(p differs\)", str(mismatch)), str(mismatch)
    # A model without the unit's output fields is refused before anything runs.
    extra = FieldsUnit(dataclasses.replace(FIELDS.config, xor_bits=4))
    with pytest.raises(ValueError, match=r"model_config must have the output fields .*\(s, p\)"):
        V.cosim_vectors(FIELDS, inputs, build=fields_build, model_config=extra)


def test_fields_unit_wrong_latency_is_a_protocol_error(fields_build):
    wrong = dataclasses.replace(fields_build, sidecar={**fields_build.sidecar,
                                                       "latency_cycles": FIELDS.latency + 1})
    report = V.cosim_vectors(FIELDS, FIELDS.uniform_inputs(1000), build=wrong)
    assert not report.ok and report.mismatches == 0
    assert f"came out after {FIELDS.latency} cycles; the declared latency is " \
        f"{FIELDS.latency + 1}" in report.protocol_error


def test_fields_unit_signed_outputs(fields_build):
    """s comes back from the harness as an unsigned 42-bit word; sign-extended, it equals the
    model, negative codes included; the signed input a is masked to its 10 bits."""
    inputs = FIELDS.uniform_inputs(5000, seed=9)
    inputs["c"][:2500] = inputs["c"][:2500] % 1000  # small c: s of either sign
    outputs, report = V.simulate(fields_build, inputs, backpressure=0.3, gaps=0.2, seed=3)
    assert report.protocol_error is None and report.vectors == 5000
    expected = FIELDS.evaluate(inputs)
    assert set(outputs) == {"s", "p"}
    for name in outputs:
        assert outputs[name].dtype == np.int64
        np.testing.assert_array_equal(outputs[name], expected[name])
    assert (outputs["s"] < 0).any() and (outputs["s"] > 0).any() and (inputs["a"] < 0).any()
    assert outputs["s"].min() >= FIELDS.output_formats["s"].min_code


def test_fields_unit_exhaustive_grid(fields_build):
    """The grid mode for any unit: every code of the first field (a) for every combination of
    the given codes of the others, b varying faster than c."""
    codes = {"b": [0, 1, 127], "c": [0, 5, (1 << 40) - 1]}
    report = V.cosim_exhaustive(FIELDS, codes=codes, build=fields_build, backpressure=0.2,
                                gaps=0.1)
    assert report.ok, report.summary()
    assert report.vectors == 1024 * 9
    wrong = FieldsUnit(dataclasses.replace(FIELDS.config, wrong="s"))
    report = V.cosim_exhaustive(FIELDS, codes=codes, build=fields_build, model_config=wrong,
                                max_report=3)
    assert report.mismatches == 512 * 9 and report.field_mismatches == {"s": 512 * 9, "p": 0}
    # Vectors in order: a fastest (from -512, the even codes mismatch), then b, then c.
    assert [m.inputs for m in report.first_mismatches] == [
        {"a": -512, "b": 0, "c": 0}, {"a": -510, "b": 0, "c": 0}, {"a": -508, "b": 0, "c": 0}]
    with pytest.raises(ValueError, match="codes cannot restrict a, the first input field"):
        V.cosim_exhaustive(FIELDS, codes={"a": [1]}, build=fields_build)
    with pytest.raises(ValueError, match=r"codes\['c'\] must lie in \[0, 1099511627775\]"):
        V.cosim_exhaustive(FIELDS, codes={"c": [1 << 40]}, build=fields_build)
    with pytest.raises(ValueError, match="has 5497558138880 rows of the fields b, c"):
        V.cosim_exhaustive(FIELDS, codes={"b": list(range(5))}, build=fields_build)
    with pytest.raises(ValueError, match="n_codes needs a unit with an n input"):
        V.cosim_exhaustive(FIELDS, n_codes=[1], build=fields_build)


def test_fields_unit_in_many_blocks_and_chunks(fields_build, monkeypatch):
    """Inputs cross several blocks of the harness's file mode (the last one short) and outputs
    several comparison chunks: the same outputs, in order, as in one block."""
    inputs = FIELDS.uniform_inputs(10_007, seed=4)
    whole, _ = V.simulate(fields_build, inputs, backpressure=0.2, gaps=0.1)
    monkeypatch.setattr(V, "INPUT_BLOCK_CODES", 3 * 1000)
    monkeypatch.setattr(V, "CHUNK_VECTORS", 4096)
    split, report = V.simulate(fields_build, inputs, backpressure=0.2, gaps=0.1)
    assert report.protocol_error is None
    expected = FIELDS.evaluate(inputs)
    for name in expected:
        np.testing.assert_array_equal(split[name], expected[name])
        np.testing.assert_array_equal(whole[name], expected[name])
    calls = []
    report = V.cosim_vectors(FIELDS, inputs, build=fields_build, backpressure=0.2, gaps=0.1,
                             progress=lambda done, total: calls.append(done))
    assert report.ok, report.summary()
    assert calls == [4096, 8192, 10_007]
    wrong = FieldsUnit(dataclasses.replace(FIELDS.config, wrong="s"))
    report = V.cosim_vectors(FIELDS, inputs, build=fields_build, model_config=wrong,
                             max_report=10_007)
    even = np.flatnonzero((inputs["a"] & 1) == 0)
    assert report.mismatches == len(even)
    assert [m.inputs["c"] for m in report.first_mismatches] == inputs["c"][even].tolist()


def test_ports_header():
    header = V.ports_header(make_sidecar(FIELDS))
    assert "#define INPUT_FIELDS(X) X(0, in_a, 10) X(1, in_b, 7) X(2, in_c, 40)\n" in header
    assert "#define OUTPUT_FIELDS(X) X(0, out_s, 42) X(1, out_p, 20)\n" in header
    assert "#define INPUT_COUNT 3\n" in header and "#define OUTPUT_COUNT 2\n" in header
    assert "#define OUT_BYTES 8\n" in header and "#define PORT_OUT_READY out_ready\n" in header
    lobe = V.ports_header(make_sidecar(DatapathConfig()))
    assert "#define INPUT_FIELDS(X) X(0, in_cos, 18) X(1, in_n, 10)\n" in lobe
    assert "#define OUT_BYTES 4\n" in lobe


def _port(sidecar, role, **changes):
    ports = {**sidecar["ports"], role: {**sidecar["ports"][role], **changes}}
    return {**sidecar, "ports": ports}


def _without(sidecar, role):
    return {**sidecar, "ports": {k: v for k, v in sidecar["ports"].items() if k != role}}


def _format(sidecar, name, **changes):
    formats = {**sidecar["formats"], name: {**sidecar["formats"][name], **changes}}
    return {**sidecar, "formats": formats}


def _reordered(sidecar):
    ports = dict(sidecar["ports"])
    ports = {**{k: v for k, v in ports.items() if k != "in_a"}, "in_a": ports["in_a"]}
    return {**sidecar, "ports": ports}


BAD_SIDECARS = {
    "65 bits": (lambda s: _port(s, "in_c", width=65),
                r"sidecar port 'in_c' must be 1 to 64 bits wide for the harness, not 65"),
    "0 bits": (lambda s: _port(s, "out_p", width=0),
               r"sidecar port 'out_p' must be 1 to 64 bits wide for the harness, not 0"),
    "width off the format": (lambda s: _port(s, "in_c", width=39),
                             r"sidecar port 'in_c' is 39 bits wide; the fields unit's format of "
                             r"c \(u40\.0\) has 40"),
    "formats off the unit": (lambda s: _format(s, "s", signed=False),
                             r"sidecar\['formats'\]\['s'\] is .*'signed': False.*; the fields "
                             r"unit's format of s is"),
    "missing field": (lambda s: _without(s, "out_p"),
                      r"sidecar\['ports'\] lacks the role 'out_p', the port of the fields unit's "
                      r"output p"),
    "extra field": (lambda s: {**s, "ports": {**s["ports"],
                                              "in_z": {**s["ports"]["in_a"], "name": "in_z"}}},
                    r"has the role 'in_z', which is no port of the fields unit \(its inputs: "
                    r"a, b, c\)"),
    "order": (_reordered, r"must list the input fields in the unit's order \(a, b, c\), not "
                          r"\(b, c, a\)"),
    "missing handshake": (lambda s: _without(s, "out_ready"),
                          r"lacks the role 'out_ready'; the harness needs clk, rst"),
    "wide handshake": (lambda s: _port(s, "in_valid", width=2),
                       r"sidecar port 'in_valid' must be a 1-bit input, not 2 bits, input"),
    "direction": (lambda s: _port(s, "out_s", direction="input"),
                  r"sidecar port 'out_s' must be an output, not an input"),
    "name": (lambda s: _port(s, "in_b", name="in__b"), r"sidecar port 'in_b' has no plain "
                                                       r"Verilog name for the harness"),
    "same name": (lambda s: _port(s, "in_b", name="in_a"),
                  r"sidecar ports 'in_a' and 'in_b' have the same name 'in_a'"),
    "latency": (lambda s: {**s, "latency_cycles": -1},
                r"sidecar\['latency_cycles'\] must be an int >= 0, not -1"),
    "not a dict": (lambda s: [s], r"sidecar must be a dict, not list"),
}


@pytest.mark.parametrize("case", list(BAD_SIDECARS))
def test_bad_sidecars_are_refused(case, tmp_path):
    """Refused with a message naming the port, the key or the range, before any compilation."""
    mutate, message = BAD_SIDECARS[case]
    with pytest.raises(ValueError, match=message):
        V.build("module x; endmodule\n", mutate(make_sidecar(FIELDS)), unit=FIELDS,
                cache_dir=tmp_path)
    assert not (tmp_path / "verilator").exists() or \
        not any((tmp_path / "verilator").iterdir())


def test_sidecar_of_an_unknown_unit_needs_the_unit(tmp_path):
    with pytest.raises(ValueError, match=r"unit kind must be one of .*, not 'fields'\); pass the "
                                         r"unit itself as unit="):
        V.build("module x; endmodule\n", make_sidecar(FIELDS), cache_dir=tmp_path)
    with pytest.raises(ValueError, match="unit is a lobe unit, but the sidecar describes a "
                                         "fields unit"):
        V.build("module x; endmodule\n", make_sidecar(FIELDS), unit=DatapathConfig(),
                cache_dir=tmp_path)
    wide = FieldsUnit(FieldsConfig(inputs=(("a", True, 10), ("b", False, 7),
                                           ("c", False, 65))))
    with pytest.raises(ValueError, match="sidecar port 'in_c' must be 1 to 64 bits wide"):
        V.build("module x; endmodule\n", make_sidecar(wide), unit=wide, cache_dir=tmp_path)


def test_fields_unit_inputs_are_checked(fields_build):
    inputs = FIELDS.uniform_inputs(10)
    with pytest.raises(ValueError, match=r"inputs\['b'\] must lie in \[0, 127\]"):
        V.cosim_vectors(FIELDS, {**inputs, "b": inputs["b"] + 128}, build=fields_build)
    with pytest.raises(ValueError, match="inputs must have the fields a, b, c"):
        V.cosim_vectors(FIELDS, {"a": inputs["a"]}, build=fields_build)
    with pytest.raises(ValueError, match=r"inputs must be a dict \{field: codes\} for the "
                                         r"fields unit"):
        V.simulate(fields_build, inputs["a"])
    with pytest.raises(ValueError, match="n_codes must be omitted"):
        V.cosim_vectors(FIELDS, inputs, inputs["b"], build=fields_build)


def test_mismatch_wording():
    lobe = V.Mismatch({"cos": 5}, {"y": 7}, {"y": 8}, {"n": 100})
    assert str(lobe) == "cos code 5, n code 100: expected 7, got 8"
    assert (lobe.cos_code, lobe.n_code, lobe.fields) == (5, 100, ("y",))
    several = V.Mismatch({"a": -1, "b": 2}, {"s": -3, "p": 4, "x": 0}, {"s": 3, "p": 4, "x": 1})
    assert str(several) == "a code -1, b code 2: expected s -3, p 4, x 0; got s 3, p 4, x 1 " \
        "(s, x differ)"


#: Widths of the inputs of :data:`MANY_FIELDS`, about those of the fragment-lighting unit.
MANY_WIDTHS = (16, 16, 2, 32, 5, 12, 1, 24, 9, 3, 20, 8, 31, 16, 4, 18, 10, 1, 27, 6, 14, 32, 7,
               11, 2)

#: A unit of 25 inputs (signed and unsigned, 1 to 32 bits) and 3 outputs.
MANY_FIELDS = FieldsUnit(FieldsConfig(
    inputs=tuple((f"f{k}", k % 3 == 2 and bits >= 2, bits) for k, bits in enumerate(MANY_WIDTHS)),
    product_bits=24, xor_bits=8, latency=4))


@pytest.mark.slow
def test_many_fields_benchmark(capsys):
    """The benchmark of the file mode: 10**7 vectors of 25 input fields and 3 output fields,
    with random gaps and backpressure; the target is 60 s on two cores."""
    build = V.build_unit(MANY_FIELDS)
    report = V.cosim_random(MANY_FIELDS, 10_000_000, seed=1, backpressure=0.2, gaps=0.1,
                            build=build)
    with capsys.disabled():
        print(f"\nmany fields: build {'cached' if build.cached else 'compiled'} in "
              f"{build.seconds:.1f} s\n{report.summary()}")
    assert report.ok, report.summary()


def test_random_vectors_drawn_block_by_block(monkeypatch):
    """Above one block, cosim_random draws while it simulates: every vector checked, in
    order, and a model that differs is caught in every block."""
    from fxshade.hdl.lighting_units import Light
    from fxshade.model.lighting import LightingConfig
    from fxshade.sim.verify import cosim
    monkeypatch.setattr(cosim, "CHUNK_VECTORS", 4096)
    monkeypatch.setattr(cosim, "INPUT_BLOCK_CODES", 4096)
    unit = Light()
    block = cosim.random_block_vectors(unit)
    assert block % cosim._block_vectors(len(unit.input_formats)) == 0
    count = 2 * block + 123
    report = cosim.cosim_random(unit, count, seed=4, backpressure=0.2, gaps=0.2)
    assert report.ok and report.vectors == count, report.summary()
    # A model with a coarser lobe output differs somewhere in the highlights.
    other = Light(LightingConfig(lobe_out_frac=10))
    report = cosim.cosim_random(unit, count, seed=4, model_config=other, max_report=3)
    assert report.mismatches > 0 and len(report.first_mismatches) == 3
