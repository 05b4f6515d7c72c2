"""The units of the lobe family through the unit interface: spec, component, latency, ports,
test inputs, and their descriptions' round trips."""

import json

import numpy as np
import pytest
from amaranth.hdl import Fragment

from fxshade.hdl.unit import port_roles
from fxshade.hdl.units import (DESIGNS, Lobe, Pow, Schlick, design_unit, lyon_config,
                               unit_from_dict, unit_from_sidecar)
from fxshade.model import DatapathConfig, Pipeline, evaluate
from fxshade.model.baselines import PowConfig, SchlickConfig, pow_evaluate, schlick_evaluate
from fxshade.sim.verify.stream import run_stream

SMALL = DatapathConfig.from_widths(cos_frac=6, n_bits=4, internal_frac=8, out_frac=6)


def _inputs(unit, count, seed):
    corner = unit.corner_inputs()
    rand = unit.random_inputs(count, seed)
    return {name: np.concatenate([corner[name], rand[name]]) for name in corner}


@pytest.mark.parametrize("design", DESIGNS)
def test_component_is_bit_exact_to_evaluate_under_gaps_and_backpressure(design):
    unit = design_unit(design, SMALL)
    inputs = _inputs(unit, 300, seed=7)
    record = run_stream(unit, inputs, seed=3, gaps=0.3, backpressure=0.3)
    assert record.protocol_errors == []
    assert len(record.outputs) == len(inputs["cos"])
    np.testing.assert_array_equal(record.outputs, unit.evaluate(inputs)["y"])
    # Latency counts unstalled clock edges: the same for every sample.
    assert set(record.latencies) == {unit.latency}
    assert record.stalls, "the backpressure must have stalled the output at least once"


def test_evaluate_is_the_model():
    cos, n = np.arange(-70, 70), np.arange(140) % 16
    assert (Lobe(SMALL).evaluate({"cos": cos, "n": n})["y"] == evaluate(cos, n, SMALL)).all()
    schlick = SchlickConfig.matching(SMALL)
    assert (Schlick(schlick).evaluate({"cos": cos, "n": n})["y"] ==
            schlick_evaluate(cos, n, schlick)).all()
    power = PowConfig.matching(SMALL)
    assert (Pow(power).evaluate({"cos": cos, "n": n})["y"] == pow_evaluate(cos, n, power)).all()


def test_design_units():
    assert design_unit("lobe", SMALL) == Lobe(SMALL)
    assert design_unit("lyon8", SMALL).config == lyon_config(SMALL, 3)
    assert design_unit("lyon32", SMALL).config.exponent == 32
    assert design_unit("lyon8", SMALL).name == "lyon_g8"
    assert design_unit("schlick", SMALL).config == SchlickConfig.matching(SMALL)
    ecp5 = SMALL.replace(pipeline=SMALL.pipeline.__class__(multiplier="ecp5"))
    assert design_unit("pow", ecp5).options() == {"multiplier": "ecp5",
                                                  "registered_stall": False}
    assert design_unit("pow", ecp5).simulatable and design_unit("pow", SMALL).simulatable
    with pytest.raises(ValueError, match="design must be one of lobe, lyon8"):
        design_unit("phong", SMALL)


@pytest.mark.parametrize("design", DESIGNS)
def test_descriptions_round_trip(design):
    unit = design_unit(design, SMALL)
    data = json.loads(json.dumps(unit.to_dict()))
    assert unit_from_dict(data) == unit
    sidecar = {"kind": unit.kind, "top": unit.name, **data}
    assert unit_from_sidecar(sidecar) == unit


def test_bad_descriptions():
    with pytest.raises(ValueError, match="unit kind must be one of lobe, schlick, pow"):
        unit_from_dict({"kind": "phong", "config": {}})
    with pytest.raises(ValueError, match="missing: \\['out'\\]"):
        unit_from_dict({"kind": "schlick", "config": {"cos": SMALL.cos.to_dict(),
                                                      "n": SMALL.n.to_dict()}})
    with pytest.raises(ValueError, match="multiplier must be one of generic, ecp5"):
        Schlick(multiplier="xilinx")
    with pytest.raises(TypeError, match="config must be a SchlickConfig"):
        Schlick(SMALL)


def test_ports_and_formats():
    unit = Lobe(SMALL)
    assert list(port_roles(unit)) == ["clk", "rst", "in_valid", "in_ready", "in_cos", "in_n",
                                      "out_valid", "out_ready", "out_y"]
    fixed = Lobe(SMALL.replace(n_const=5))
    assert "in_n" not in port_roles(fixed) and list(fixed.input_formats) == ["cos"]
    assert unit.format_dict()["y"] == SMALL.out.fmt.to_dict()
    assert unit.exhaustive_count == 2 ** SMALL.cos.word_bits * 16


def test_check_inputs():
    unit = Lobe(SMALL)
    with pytest.raises(ValueError, match="must have the fields cos, n"):
        unit.evaluate({"cos": [0]})
    with pytest.raises(ValueError, match="equal length"):
        unit.evaluate({"cos": [0, 1], "n": [1]})
    with pytest.raises(ValueError, match=r"inputs\['n'\]"):
        unit.evaluate({"cos": [0], "n": [16]})


def test_corner_inputs():
    unit = Lobe(SMALL)
    corners = unit.corner_inputs()
    one = SMALL.cos.one
    assert set(corners["cos"].tolist()) == {SMALL.cos.min_code, -1, 0, 1, one - 1, one, one + 1,
                                            SMALL.cos.max_code}
    assert set(corners["n"].tolist()) == {0, 1, 2, 7, 14, 15}
    assert len(corners["cos"]) == 8 * 6
    assert set(Lobe(SMALL.replace(n_const=9)).corner_inputs()) == {"cos"}


@pytest.mark.parametrize("design", DESIGNS)
def test_random_inputs_are_mostly_where_the_output_is_not_zero(design):
    unit = design_unit(design, DatapathConfig())
    lit = np.count_nonzero(unit.evaluate(unit.random_inputs(20000, seed=1))["y"])
    uniform = np.count_nonzero(unit.evaluate(unit.uniform_inputs(20000, seed=1))["y"])
    assert lit > 0.5 * 20000 and lit > 1.8 * uniform, (lit, uniform)


def test_exhaustive_blocks_cover_the_space_once():
    unit = Lobe(SMALL)
    blocks = list(unit.exhaustive_blocks(rows=300))
    assert max(len(block["cos"]) for block in blocks) <= 300
    pairs = {(c, n) for block in blocks for c, n in zip(block["cos"].tolist(),
                                                        block["n"].tolist())}
    assert len(pairs) == unit.exhaustive_count == sum(len(block["cos"]) for block in blocks)


REGISTERED = SMALL.replace(pipeline=Pipeline(registered_stall=True))
#: A configuration whose multiplications are (behavioural) MULT18X18D blocks, for the DSPs'
#: clock enables.
REGISTERED_ECP5 = SMALL.replace(pipeline=Pipeline(multiplier="ecp5", split_adders=True,
                                                  registered_stall=True))


def test_design_unit_takes_the_stall_from_the_lobe_pipeline():
    for design in DESIGNS:
        unit = design_unit(design, REGISTERED_ECP5)
        options = unit.options() if unit.kind != "lobe" else \
            unit.config.pipeline.to_dict()
        assert options["registered_stall"] is True and options["multiplier"] == "ecp5"
        assert unit.latency == design_unit(design, REGISTERED_ECP5.replace(
            pipeline=Pipeline(multiplier="ecp5", split_adders=True))).latency
        assert unit_from_dict(json.loads(json.dumps(unit.to_dict()))) == unit
    component = design_unit("pow", REGISTERED).component()
    assert component.registered_stall is True
    Fragment.get(component, None)  # used: no UnusedElaboratable warning


_FLIP_FLOP_PREFIXES = ("$_DFF", "$_SDFF", "$_DFFSR", "$_ALDFF", "$_DLATCH")
_FLIP_FLOPS = {"$dff", "$dffe", "$sdff", "$sdffe", "$sdffce", "$adff", "$adffe", "$aldff",
               "$aldffe", "$dffsr", "$dffsre", "$dlatch", "$adlatch"}


def ready_cone_violations(netlist, top):
    """The places where the input ``out_ready`` of ``top`` reaches, through combinational
    cells only (every cell that is not a flip-flop counts as combinational, from every input
    to every output), anything but a flip-flop's D input or an output port: a flip-flop's
    enable, reset or clock, or an instance (a DSP block) of any pin. Returns sorted
    ``"cell.PORT"`` strings; empty when ``out_ready`` reaches only D inputs."""
    module = netlist["modules"][top]
    cone = set(module["ports"]["out_ready"]["bits"])
    readers = {}
    for name, cell in module["cells"].items():
        for port, bits in cell["connections"].items():
            if cell["port_directions"].get(port) == "input":
                for bit in bits:
                    readers.setdefault(bit, []).append((name, port))
    violations = set()
    frontier = list(cone)
    while frontier:
        bit = frontier.pop()
        for name, port in readers.get(bit, ()):
            cell = module["cells"][name]
            kind = cell["type"]
            if kind in _FLIP_FLOPS or kind.startswith(_FLIP_FLOP_PREFIXES):
                if port != "D":
                    violations.add(f"{name}.{port}")
            elif not kind.startswith("$"):
                violations.add(f"{name}.{port}")
            else:
                for out, bits in cell["connections"].items():
                    if cell["port_directions"][out] == "output":
                        new = [b for b in bits if isinstance(b, int) and b not in cone]
                        cone.update(new)
                        frontier.extend(new)
    return sorted(violations)


_CONE_SCRIPT = """\
read_rtlil design.il
read_verilog -lib +/ecp5/cells_bb.v
hierarchy -top {top}
proc
flatten
opt
write_json coarse.json
synth -flatten -top {top}
write_json fine.json
"""


def ready_cone(unit, behavioural_dsp):
    """:func:`ready_cone_violations` of ``unit`` after Yosys's ``proc; flatten; opt`` (coarse
    cells, ``$dffe`` and the like) and after a generic ``synth`` (fine cells, ``$_DFFE_*``),
    as ``{"coarse": [...], "fine": [...]}``, and the number of flip-flops of the coarse one
    with an enable."""
    from fxshade.hdl.export import rtlil_text, run_yosys
    outputs = run_yosys(_CONE_SCRIPT.format(top=unit.name),
                        {"design.il": rtlil_text(unit, behavioural_dsp=behavioural_dsp)})
    result = {stage: ready_cone_violations(json.loads(outputs[f"{stage}.json"]), unit.name)
              for stage in ("coarse", "fine")}
    cells = json.loads(outputs["coarse.json"])["modules"][unit.name]["cells"].values()
    enabled = sum(1 for cell in cells if "EN" in cell["connections"])
    return result, enabled


@pytest.mark.parametrize("config, behavioural_dsp", [
    (REGISTERED, False), (REGISTERED_ECP5, True), (REGISTERED_ECP5, False)],
    ids=["generic", "ecp5-behavioural", "ecp5-mult18x18d"])
@pytest.mark.parametrize("design", ["lobe", "schlick", "pow"])
def test_registered_stall_keeps_out_ready_off_every_clock_enable(design, config,
                                                                behavioural_dsp):
    """In the netlist, ``out_ready`` reaches flip-flops' D inputs only (the skid buffer's
    state): no clock enable, no DSP pin. The global stall's netlist fails the same check, so
    the check can fail."""
    unit = design_unit(design, config)
    violations, enabled = ready_cone(unit, behavioural_dsp)
    assert violations == {"coarse": [], "fine": []}
    assert enabled > 0, "the registers must have clock enables (the pipeline's)"
    plain = design_unit(design, config.replace(pipeline=Pipeline(
        **{**config.pipeline.to_dict(), "registered_stall": False})))
    violations, _ = ready_cone(plain, behavioural_dsp)
    assert violations["coarse"] and violations["fine"]
    if config.pipeline.multiplier == "ecp5" and not behavioural_dsp:
        assert any(".CE" in place for place in violations["coarse"]), violations


@pytest.mark.parametrize("design", ["lobe", "schlick", "pow"])
@pytest.mark.parametrize("config", [
    REGISTERED, SMALL.replace(pipeline=Pipeline("single", split_adders=True,
                                                registered_stall=True))],
    ids=["every", "single-split-adders"])
def test_registered_stall_verilog_lints_clean(design, config):
    # (Verilog with MULT18X18D instances needs the vendor's models to lint: generic only.)
    from fxshade.hdl.export import verilog
    from fxshade.sim.tools.verilator import lint
    unit = design_unit(design, config)
    text, sidecar = verilog(unit)
    assert sidecar["latency_cycles"] == unit.latency
    returncode, messages = lint(text, unit.name)
    assert returncode == 0, messages
    assert "%Warning" not in messages, messages


@pytest.mark.parametrize("design", ["lobe", "schlick", "pow"])
def test_registered_stall_cosimulates_exhaustively(design):
    """Verilator: every input of a small configuration, bit-exact, under backpressure and
    gaps (the harness checks the stream rules as well)."""
    from fxshade.sim.verify.cosim import cosim_exhaustive
    report = cosim_exhaustive(design_unit(design, REGISTERED), backpressure=0.3, gaps=0.2)
    assert report.ok, report
