import numpy as np
import pytest

from fxshade.model.fragments import corner_fragments, random_fragments, stress_fragments
from fxshade.model.lighting import (CHANNELS, LightingConfig, check_fragments,
                                    lighting_accumulators, lighting_error_lsb,
                                    lighting_reference)
from fxshade.model.lighting_sizing import (CONFIRM_CHUNK, LightingCost, cheapest_lighting,
                                           lighting_cost, lighting_table)
from fxshade.model.tiling import dsp_blocks, square_plan

#: A small, fast goal: 4-bit colours, n up to 16, one step.
SMALL = dict(colour_bits=4, n_max=16, fragments=20_000, confirm_fragments=60_000, steps=(1,))


def search_set(config, fragments, seed):
    """The search set as LightingSizing documents it (no extra fragments)."""
    half = fragments // 2
    parts = [random_fragments(config, half, seed),
             stress_fragments(config, fragments - half, seed), corner_fragments(config)]
    return check_fragments({k: np.concatenate([p[k] for p in parts]) for k in parts[0]},
                           config)


def narrowest(config):
    """``config`` with the fewest normal bits its dot_frac allows."""
    for normal_frac in range(6, 21):
        try:
            return config.replace(normal_frac=normal_frac)
        except ValueError:
            continue


def worst_phase(inputs, config):
    """0.5 + |min(C, A / (C 2**F)) - reference|, the largest over fragments and channels."""
    accumulators = lighting_accumulators(inputs, config)
    reference = lighting_reference(inputs, config)
    c_max = config.colour_max
    scale = 1.0 / (c_max * 2.0 ** config.combine_frac)
    return 0.5 + max(float(np.abs(np.minimum(c_max, accumulators[c] * scale)
                                  - reference[c]).max()) for c in CHANNELS)


def test_cost_of_the_default():
    config = LightingConfig()
    cost = lighting_cost(config, "ecp5")
    assert isinstance(cost, LightingCost)
    records = config.multiplications()
    assert cost.dsp_blocks == 27 == sum(
        dsp_blocks(m.a_width, m.b_width, "ecp5", square=m.square)
        for m in records if m.variable and not m.fabric)
    fabric = sum(m.a_width * m.b_width for m in records if m.fabric)
    rows = sum(square_plan(m.a_width, "ecp5").rows * (m.a_width + 1)
               for m in records if m.square)
    # The lobe's four 23-bit squares take one block and 5 fabric rows each.
    assert rows == 4 * 5 * 24
    assert cost.fabric_bits == fabric + rows
    assert cost.rom_bits == 2 ** 10 * 13
    assert cost.multiplier_bits == sum(m.a_width + m.b_width for m in records
                                       if m.variable and not m.fabric)
    assert cost.key == (27, cost.fabric_bits + cost.rom_bits, cost.multiplier_bits)
    assert cost.to_dict()["dsp_blocks"] == 27


def test_cost_counts_no_dsp_for_fabric_and_constant_records():
    # The colour depth changes only fabric products and the division by a constant.
    wide = LightingConfig(colour_bits=12)
    assert lighting_cost(wide).dsp_blocks == lighting_cost(LightingConfig()).dsp_blocks
    assert lighting_cost(wide).fabric_bits > lighting_cost(LightingConfig()).fabric_bits
    # iCE40's 16 x 16 blocks: the 19 x 8 d n product and the 18 x 23 scalings take more.
    assert lighting_cost(LightingConfig(), "ice40").dsp_blocks > 27
    with pytest.raises(ValueError, match="target must be one of ecp5, ice40, xilinx"):
        lighting_cost(LightingConfig(), "virtex")


@pytest.fixture(scope="module")
def small():
    return cheapest_lighting(**SMALL)


def test_small_search_meets_its_bound_as_documented(small):
    config = small.config
    assert small.max_error_lsb == 1.0 and small.target == "ecp5"
    assert small.fragments == 20_000 and small.seed == 0 and small.confirm_seed == 1
    assert small.search_error_lsb < 1.0 - small.margin <= 1.0 - 0.15
    assert small.rounded_error_lsb <= small.confirmed_error_lsb < 1.0
    assert small.cost == lighting_cost(config, "ecp5")
    assert small.measured >= 1 and small.seconds > 0
    # The search error, re-measured from the documented recipe (the normal at its widest),
    # when no confirmation added fragments.
    if small.extra_fragments == 0:
        measured = config.replace(normal_frac=20)
        inputs = search_set(measured, small.fragments, small.seed)
        assert worst_phase(inputs, measured) == pytest.approx(small.search_error_lsb,
                                                              abs=1e-12)
        assert lighting_error_lsb(inputs, measured).max() < small.search_error_lsb
    # The confirmation set: chunks of CONFIRM_CHUNK, random then stress, and the corners.
    chunks = [random_fragments(config, CONFIRM_CHUNK, 1),
              stress_fragments(config, 60_000 - CONFIRM_CHUNK, 2)] \
        if 60_000 > CONFIRM_CHUNK else [random_fragments(config, 60_000, 1)]
    confirmed = max(worst_phase(check_fragments(c, config), config)
                    for c in chunks + [corner_fragments(config)])
    assert confirmed == pytest.approx(small.confirmed_error_lsb, abs=1e-12)
    row = small.row()
    assert row["cos_frac"] == config.cos_frac and row["dsp_blocks"] == small.cost.dsp_blocks
    assert row["table_bits"] == config.table_bits and row["rom_bits"] == small.cost.rom_bits
    assert row["n_max"] == 16 and row["colour_bits"] == 4
    assert small.to_dict()["config"] == config.to_dict()


def test_small_search_is_a_local_minimum(small):
    # With the normal at the search's width, lowering any one width by a bit is refused by the
    # configuration, costs no less, or misses the bound on the search set.
    config = small.config.replace(normal_frac=20)
    inputs = search_set(config, small.fragments, small.seed)
    bound = small.max_error_lsb - small.margin
    changes = [{name: getattr(config, name) - 1}
               for name in ("dot_frac", "cos_frac", "table_bits", "table_frac",
                            "lobe_internal_frac", "lobe_out_frac")]
    changes += [{"rsqrt_steps": tuple(f - (i == k) for i, f in enumerate(config.rsqrt_steps))}
                for k in range(len(config.rsqrt_steps))]
    for change in changes:
        try:
            lower = config.replace(**change)
        except ValueError:
            continue
        if lighting_cost(narrowest(lower)).key >= lighting_cost(small.config).key:
            continue
        assert worst_phase(inputs, lower) >= bound, change
    # The normal has the fewest bits its dot products allow.
    assert narrowest(small.config) == small.config


def test_fixed_fields_are_held():
    result = cheapest_lighting(fixed={"normal_frac": 12, "rsqrt_steps": (20,),
                                      "direction_frac": 12, "length_min": 0.75},
                               **{**SMALL, "confirm_fragments": 0})
    config = result.config
    assert config.normal_frac == 12 and config.rsqrt_steps == (20,)
    assert config.direction_frac == 12 and config.length_min == 0.75
    # Without confirmation, the confirmed error is the search set's.
    assert result.confirmed_error_lsb == result.search_error_lsb
    assert result.confirm_fragments == 0


@pytest.mark.parametrize("kwargs, message", [
    ({"max_error_lsb": 0.5}, "max_error_lsb must be a number > 0.5"),
    ({"max_error_lsb": float("nan")}, "max_error_lsb must be a number > 0.5"),
    ({"margin": 0.6}, "margin must be a number in \\[0, 0.5\\]"),
    ({"target": "virtex"}, "target must be one of"),
    ({"fragments": 999}, "fragments must be an int >= 1000, not 999"),
    ({"seed": -1}, "seed must be an int >= 0"),
    ({"confirm_fragments": -1}, "confirm_fragments must be an int >= 0"),
    ({"rounds": 0}, "rounds must be an int in \\[1, 10\\]"),
    ({"steps": (4,)}, "steps must be a non-empty tuple of step counts in \\[0, 3\\]"),
    ({"steps": ()}, "steps must be a non-empty tuple"),
    ({"fixed": {"n_max": 3}}, "fixed must name fields of LightingConfig other than"),
    ({"fixed": {"cosfrac": 3}}, "not cosfrac"),
    ({"colour_bits": 13}, "colour_bits must be an int in \\[4, 12\\]"),
    ({"n_max": 1001}, "n_max must be an int in \\[1, 1000\\]"),
    ({"normalization": "custom"}, "normalization must be one of"),
])
def test_bad_parameters(kwargs, message):
    with pytest.raises(ValueError, match=message):
        cheapest_lighting(**{**SMALL, **kwargs})


def test_infeasible_goal():
    # 12-bit colours at n = 1000 within 0.52 LSB: even the widest widths miss it.
    with pytest.raises(ValueError, match="no configuration meets max_error_lsb < 0.52"):
        cheapest_lighting(max_error_lsb=0.52, colour_bits=12, n_max=1000, fragments=2000,
                          confirm_fragments=0, steps=(1,), margin=0.0)


def test_table_rows_and_workers():
    kwargs = dict(fragments=4000, confirm_fragments=8000, steps=(1,))
    rows = lighting_table(n_ranges=(4, 16), colour_bits=(4,), **kwargs)
    assert [(r["colour_bits"], r["n_max"]) for r in rows] == [(4, 4), (4, 16)]
    assert all(r["confirmed_error_lsb"] < 1.0 for r in rows)
    # The same rows from two processes (but for the time taken).
    again = lighting_table(n_ranges=(4, 16), colour_bits=(4,), workers=2, **kwargs)
    strip = [{k: v for k, v in r.items() if k != "seconds"} for r in rows]
    assert strip == [{k: v for k, v in r.items() if k != "seconds"} for r in again]
    # An infeasible case is a row with its reason.
    rows = lighting_table(n_ranges=(1000,), colour_bits=(12,), max_error_lsb=0.52,
                          fragments=2000, confirm_fragments=0, steps=(1,), margin=0.0)
    assert "no configuration meets" in rows[0]["error"] and rows[0]["n_max"] == 1000
    with pytest.raises(ValueError, match="n_ranges must be an int in \\[1, 1000\\]"):
        lighting_table(n_ranges=(0,))
    with pytest.raises(ValueError, match="colour_bits must be a non-empty tuple"):
        lighting_table(colour_bits=8)
    with pytest.raises(ValueError, match="workers must be an int in \\[1, 64\\]"):
        lighting_table(workers=0)


@pytest.mark.slow
def test_default_goal():
    # 8-bit colours, n up to 128, faithful on ECP5: fewer blocks than the default
    # configuration's 27, confirmed over 1e6 fragments.
    result = cheapest_lighting()
    assert result.cost.dsp_blocks <= 27
    assert result.confirmed_error_lsb < 1.0 and result.confirm_fragments == 1_000_000
    sample = random_fragments(result.config, 1_000_000, seed=77)
    assert lighting_error_lsb(sample, result.config).max() < 1.0
