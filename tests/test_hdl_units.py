"""The units of the lobe family through the unit interface: spec, component, latency, ports,
test inputs, and their descriptions' round trips."""

import json

import numpy as np
import pytest

from fxshade.hdl.unit import port_roles
from fxshade.hdl.units import (DESIGNS, Lobe, Pow, Schlick, design_unit, lyon_config,
                               unit_from_dict, unit_from_sidecar)
from fxshade.model import DatapathConfig, evaluate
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
    assert design_unit("pow", ecp5).options() == {"multiplier": "ecp5"}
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
