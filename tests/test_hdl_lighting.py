"""The lighting unit and its stages in RTL: bit-exact to the model in pysim under gaps and
backpressure, their latencies, their multipliers against the inventory, lint-clean Verilog."""

import re

import numpy as np
import pytest
from amaranth.hdl import Fragment

from fxshade.hdl.export import rtlil_text, verilog
from fxshade.hdl.lighting import LightingUnit
from fxshade.hdl.lighting_units import LIGHTING_DESIGNS, Combine, Dot, Light, Rsqrt
from fxshade.hdl.units import unit_from_dict, unit_from_sidecar
from fxshade.model.config import Pipeline
from fxshade.model.lighting import LightingConfig
from fxshade.model.rsqrt import RsqrtConfig
from fxshade.model.tiling import dsp_blocks
from fxshade.sim.tools.verilator import lint
from fxshade.sim.verify.stream import run_stream

CONFIGS = {
    "default": LightingConfig(),
    "three_lights": LightingConfig(lights=3),
    "wide": LightingConfig(colour_bits=10, n_max=1000, normalization="none"),
    "two_steps": LightingConfig(table_bits=6, table_frac=8, rsqrt_steps=(14, 22),
                                pipeline=Pipeline(registered_stall=True)),
    "ecp5": LightingConfig(pipeline=Pipeline(multiplier="ecp5", split_adders=True,
                                             registered_stall=True)),
    "multiplexed": LightingConfig(lights=3, light_mode="multiplexed"),
    "multiplexed_ecp5": LightingConfig(lights=2, light_mode="multiplexed",
                                       pipeline=Pipeline(multiplier="ecp5", split_adders=True,
                                                         registered_stall=True)),
}


def _check_stream(unit, inputs, seed=3):
    record = run_stream(unit, inputs, seed=seed, gaps=0.3, backpressure=0.3,
                        behavioural_dsp=True)
    assert record.protocol_errors == []
    expected = unit.evaluate(inputs)
    for field, codes in expected.items():
        got = record.outputs if len(expected) == 1 else record.outputs[field]
        np.testing.assert_array_equal(got, codes, err_msg=field)
    assert set(record.latencies) == {unit.latency}
    assert record.stalls


@pytest.mark.parametrize("name", CONFIGS)
def test_light_is_bit_exact_with_gaps_and_backpressure(name):
    unit = Light(CONFIGS[name])
    corners = unit.corner_inputs()
    # Every fifth corner and some random fragments: pysim runs a few hundred cycles a second.
    inputs = {field: np.concatenate([corners[field][::5], codes]) for field, codes in
              unit.random_inputs(40, seed=11).items()}
    _check_stream(unit, inputs)


@pytest.mark.parametrize("unit", [Rsqrt(), Rsqrt(RsqrtConfig(table_bits=5, table_frac=7,
                                                             steps=(12, 20)),
                                                 registered_stall=True),
                                  Rsqrt(RsqrtConfig(table_bits=9, table_frac=9, steps=(16,)),
                                        multiplier="ecp5"),
                                  Dot(), Combine(), Combine(LightingConfig(lights=2))],
                         ids=["rsqrt", "rsqrt2", "rsqrt-ecp5-lut-table", "dot", "combine",
                              "combine2"])
def test_stages_are_bit_exact(unit):
    corners = unit.corner_inputs()
    inputs = {field: np.concatenate([corners[field][:60], codes]) for field, codes in
              unit.random_inputs(60, seed=5).items()}
    _check_stream(unit, inputs)


@pytest.mark.parametrize("table_bits, table_frac, steps", [(4, 6, (10,)), (2, 4, (4,))])
def test_rsqrt_stage_over_every_code_of_a_small_format(table_bits, table_frac, steps):
    """Both forms of ``h``: with the step's ``1`` zero modulo ``2**h_bits`` (h is the negated
    low bits of the product) and not (a coarse table, h near 1)."""
    config = RsqrtConfig(x=RsqrtConfig().x.__class__(False, 12, 10), x_min=0.25, x_max=1.0,
                         table_bits=table_bits, table_frac=table_frac, steps=steps)
    ones = [(1 << frac) % (1 << bits) for frac, bits in zip(config.steps, config.h_bits)]
    assert (ones[0] == 0) == (table_bits == 4)
    unit = Rsqrt(config)
    inputs = next(unit.exhaustive_blocks())
    assert len(inputs["x"]) == unit.exhaustive_count == config.x_max_code - config.x_min_code + 1
    _check_stream(unit, inputs)


@pytest.mark.parametrize("name", ["default", "three_lights", "ecp5", "multiplexed",
                                  "multiplexed_ecp5"])
def test_latency_is_the_columns_built(name):
    # The component asserts that its columns equal the latency while it elaborates.
    component = LightingUnit(CONFIGS[name], behavioural_dsp=True)
    Fragment.get(component, None)
    assert component.latency == Light(CONFIGS[name]).latency


@pytest.mark.parametrize("registered_stall", [False, True])
def test_multiplexed_lights_take_one_fragment_per_light_clocks(registered_stall):
    config = LightingConfig(lights=4, light_mode="multiplexed",
                            pipeline=Pipeline(registered_stall=registered_stall))
    unit = Light(config)
    assert unit.samples_per_clock == 1 / 4 and config.clocks_per_fragment == 4
    inputs = unit.random_inputs(12, seed=2)
    record = run_stream(unit, inputs)
    assert record.protocol_errors == [] and record.stalls == []
    # Offered every clock, taken every fourth; delivered at the same rate after the latency.
    assert np.diff(record.accepted).tolist() == [4] * 11
    assert np.diff(record.delivered).tolist() == [4] * 11
    assert set(record.latencies) == {unit.latency}
    for c, codes in unit.evaluate(inputs).items():
        np.testing.assert_array_equal(record.outputs[c], codes)


def test_multiplexed_lights_share_one_lane_of_multipliers():
    parallel = LightingConfig(lights=3)
    multiplexed = parallel.replace(light_mode="multiplexed")
    assert (parallel.lanes, multiplexed.lanes) == (3, 1)
    names = {mul.name for mul in multiplexed.multiplications()}
    assert "dot_l0x" in names and "lobe0_mul_square1" in names
    assert not any(name.startswith(("dot_l1", "lobe1_", "lc1", "scale_h2")) for name in names)
    single = {mul.name for mul in LightingConfig().multiplications()}
    assert names == single
    text = rtlil_text(Light(multiplexed))
    assert not re.search(r"lobe1_", text)
    with pytest.raises(ValueError, match="light_mode must be one of parallel, multiplexed"):
        LightingConfig(light_mode="serial")
    assert LightingConfig.from_dict(multiplexed.to_dict()) == multiplexed


def test_dsp_blocks_are_those_of_the_inventory():
    config = CONFIGS["ecp5"]
    text = rtlil_text(Light(config))
    dsp = [mul for mul in config.multiplications() if mul.variable and not mul.fabric]
    blocks = len(re.findall(r"cell \\MULT18X18D ", text))
    assert blocks == sum(dsp_blocks(m.a_width, m.b_width, "ecp5", square=m.square) for m in dsp)
    assert blocks <= 28, "the default lighting unit must fit an LFE5U-25F"
    # The fabric products and the constant division take no block.
    assert all(mul.fabric for mul in config.multiplications() if mul.name.startswith("k"))


@pytest.mark.parametrize("design", LIGHTING_DESIGNS)
def test_verilog_lints_clean_and_round_trips(design):
    unit = {"light": Light(), "rsqrt": Rsqrt(), "dot": Dot(), "combine": Combine()}[design]
    text, sidecar = verilog(unit)
    returncode, messages = lint(text, top=unit.name)
    assert returncode == 0, messages
    assert sidecar["kind"] == design
    assert unit_from_sidecar(sidecar) == unit
    assert unit_from_dict(unit.to_dict()) == unit
    assert set(sidecar["formats"]) == set(unit.input_formats) | set(unit.output_formats)


def test_lighting_config_refuses_what_the_rtl_cannot_build():
    with pytest.raises(ValueError, match="registers='every'"):
        LightingConfig(pipeline=Pipeline(registers="single"))
    with pytest.raises(ValueError, match="lights must be an int in \\[1, 8\\]"):
        LightingConfig(lights=9)


def test_light_refuses_inputs_outside_the_contract():
    unit = Light()
    inputs = unit.random_inputs(4)
    short = dict(inputs, nx=np.zeros(4, dtype=np.int64), ny=np.zeros(4, dtype=np.int64),
                 nz=np.full(4, 100, dtype=np.int64))
    with pytest.raises(ValueError, match="length in \\[0.5, 1.0\\]"):
        unit.evaluate(short)
    with pytest.raises(ValueError, match="n_max"):
        unit.evaluate(dict(inputs, n=np.full(4, 200, dtype=np.int64)))
    with pytest.raises(ValueError, match="too many to enumerate"):
        next(unit.exhaustive_blocks())
