import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from fxshade.model import DatapathConfig, error_ulp
from fxshade.model.sizing import (SizingGoal, analytic_bound, brute_force, candidates, cost,
                                  design, multipliers)
from fxshade.sim.cli import main
from fxshade.sim.parallel import map_points

SMALL = dict(n_bits=4, max_guard=3)


def every_input_max_ulp(config):
    cos, n = np.meshgrid(config.cos.codes(), config.n.codes(), indexing="ij")
    return float(error_ulp(cos, n, config).max())


@pytest.mark.parametrize("goal", [
    SizingGoal(out_frac=5, **SMALL),
    SizingGoal(out_frac=5, max_error_ulp=2.0, target="ice40", **SMALL),
    SizingGoal(out_frac=4, roundings=("truncate",), max_error_ulp=1.5, squarings=3, **SMALL),
], ids=["faithful", "2ulp-ice40", "truncate-g8"])
def test_search_equals_brute_force(goal):
    result = design(goal)
    best = brute_force(goal)
    assert best is not None
    candidate, config, bound = best
    assert result.cost == candidate.cost and result.config == config
    assert result.bound.max_ulp == bound.max_ulp < goal.max_error_ulp
    # The emitted configuration meets its bound over every input, enumerated literally.
    assert every_input_max_ulp(result.config) == result.bound.max_ulp
    assert result.pruned_by_bound + result.rejected_by_witness + result.enumerated <= \
        result.searched


def test_emitted_configurations_meet_their_bound():
    for goal in [SizingGoal(out_frac=7, n_bits=6, max_guard=5),
                 SizingGoal(out_frac=6, n_bits=5, normalization="seed", max_guard=6)]:
        result = design(goal)
        assert result.bound.exhaustive
        assert every_input_max_ulp(result.config) == result.bound.max_ulp < 1.0
        assert analytic_bound(result.config) >= result.bound.max_ulp


@settings(max_examples=40)
@given(st.integers(3, 9), st.integers(3, 7), st.integers(1, 5), st.integers(0, 6),
       st.sampled_from(["nearest", "truncate"]), st.sampled_from(["none", "seed"]))
def test_analytic_bound_is_an_upper_bound(cos_frac, n_bits, squarings, guard, rounding,
                                          normalization):
    config = DatapathConfig.from_widths(cos_frac=cos_frac, n_bits=n_bits, squarings=squarings,
                                        internal_frac=cos_frac + guard, rounding=rounding,
                                        out_frac=cos_frac, t_frac=cos_frac + guard // 2,
                                        normalization=normalization, recip_frac_bits=12)
    assert every_input_max_ulp(config) <= analytic_bound(config)


def test_cost_counts_multiplier_inputs_and_dsps():
    config = DatapathConfig()
    assert multipliers(config) == [(17, 10), (21, 21), (23, 23), (23, 23), (23, 23)]
    assert cost(config)[0] == 27 + 42 + 3 * 46
    # A 23x23 product takes four 18x18 blocks on ECP5, but a 21- or 23-bit square one block
    # and 3 or 5 fabric rows (fxshade.model.tiling); 17x10 takes one.
    assert cost(config, "ecp5")[0] == 1 + 4 * 1
    # iCE40 SB_MAC16 is 16x16: 17x10 takes two, each square one block and 5 or 7 rows.
    assert cost(config, "ice40")[0] == 2 + 4 * 1
    # DSP48E1 is 24x17 unsigned: one block each, the squares with 4 or 6 rows.
    assert cost(config, "xilinx")[0] == 1 + 4 * 1


def test_space_is_ordered_and_non_increasing():
    space = candidates(SizingGoal(out_frac=5, **SMALL))
    assert all(list(c.square_fracs) == sorted(c.square_fracs, reverse=True) for c in space)
    assert len({(c.t_frac, c.square_fracs, c.t_rounding, c.square_rounding, c.out_rounding)
                for c in space}) == len(space)


@pytest.mark.parametrize("kwargs, message", [
    ({"out_frac": 0}, "out_frac must be an int in \\[1, 40\\]"),
    ({"out_frac": 8, "max_error_ulp": 0.5}, "max_error_ulp must be a number > 0.5"),
    ({"out_frac": 8, "roundings": ("up",)}, "roundings must be one of"),
    ({"out_frac": 8, "target": "gowin"}, "target must be one of ecp5, ice40, xilinx"),
    ({"out_frac": 8, "max_guard": 30}, "max_guard must be an int in \\[0, 24\\]"),
    ({"out_frac": 8, "squarings": 9}, "squarings must lie in \\[1, 6\\]"),
])
def test_bad_goals(kwargs, message):
    with pytest.raises(ValueError, match=message):
        SizingGoal(**kwargs)


def test_unreachable_goal():
    with pytest.raises(ValueError, match="raise max_guard"):
        design(SizingGoal(out_frac=6, n_bits=5, max_guard=0, roundings=("truncate",)))


def test_cli_writes_a_usable_config(tmp_path, capsys):
    path = tmp_path / "c.json"
    assert main(["design", "--out-frac", "6", "--n-bits", "5", "--max-guard", "4",
                 "-o", str(path)]) == 0
    assert "proven max error" in capsys.readouterr().out
    config = DatapathConfig.load(path)
    assert config.out.fmt.frac_bits == 6 and config.n.word_bits == 5
    assert main(["error", "--json", "--config", str(path)]) == 0
    assert json.loads(capsys.readouterr().out)["max_ulp"] < 1.0
    # The config's formats are the fixed part of a new search; flags override them.
    again = tmp_path / "again.json"
    assert main(["design", "--config", str(path), "--max-guard", "4", "-o", str(again)]) == 0
    assert DatapathConfig.load(again) == config
    assert main(["design", "--config", str(path), "--n-bits", "4", "--max-guard", "4",
                 "-o", str(again)]) == 0
    assert DatapathConfig.load(again).n.word_bits == 4
    assert main(["design"]) == 2
    assert "--out-frac is required" in capsys.readouterr().err


def test_table_does_not_depend_on_jobs(capsys):
    goals = [(SizingGoal(out_frac=f, **SMALL), 0, None, None) for f in (4, 5)]

    from fxshade.sim.cli.design import _row
    assert map_points(_row, goals, jobs=1) == map_points(_row, goals, jobs=2)
    assert main(["design", "--table", "--from", "4", "--to", "5", "--n-bits", "4",
                 "--max-guard", "3", "--jobs", "2"]) == 0
    lines = capsys.readouterr().out.splitlines()
    # The header, a row per width, then a blank line and the legend.
    assert lines[0].startswith("out_frac") and lines[3] == ""
    assert [line.split()[0] for line in lines[1:3]] == ["4", "5"]


def test_alternatives_are_proven_and_in_cost_order():
    goal = SizingGoal(out_frac=5, **SMALL)
    result = design(goal, alternatives=3)
    chain = (result,) + result.alternatives
    assert len(chain) == 3 and [r.cost for r in chain] == sorted(r.cost for r in chain)
    assert all(r.bound.exhaustive and r.bound.max_ulp < 1.0 for r in chain)
    assert result.config == design(goal).config


def test_synthesized_choice_takes_the_fewest_dsps_then_luts_and_ffs(monkeypatch, tmp_path):
    import fxshade.sim.synthesis.choose as design_synth

    class Fake:
        def __init__(self, luts, ffs, dsps):
            self.luts, self.carry, self.ffs, self.dsps = luts, 0, ffs, dsps
    fakes = iter([Fake(10, 10, 5), Fake(50, 40, 4), Fake(30, 40, 4)])
    monkeypatch.setattr(design_synth, "synthesize", lambda *args, **kwargs: next(fakes))
    result = design(SizingGoal(out_frac=5, target="ecp5", **SMALL), alternatives=3)
    choice = design_synth.choose_by_synthesis(result, "ecp5", str(tmp_path))
    assert choice.resources == {"luts": 30, "carry": 0, "ffs": 40, "dsps": 4}
    assert choice.result.config == result.alternatives[1].config
    assert len(choice.tried) == 3


@pytest.mark.slow
def test_cli_synthesized_choice(tmp_path, capsys):
    path = tmp_path / "c.json"
    assert main(["design", "--out-frac", "6", "--n-bits", "5", "--max-guard", "4",
                 "--target", "ecp5", "--synth", "2", "--workdir", str(tmp_path / "w"),
                 "-o", str(path), "--json"]) == 0
    row = json.loads(capsys.readouterr().out)
    assert len(row["synthesized_candidates"]) == 2 and row["resources"]["dsps"] >= 1
    assert DatapathConfig.load(path).out.fmt.frac_bits == 6


def test_constant_multiplications_cost_nothing():
    runtime = DatapathConfig.from_widths(normalization="seed")
    fixed = runtime.replace(n_const=64)
    # With a run-time n, d * n and y * (n + A) are multipliers; with n_const they are shifts
    # and adds (as is * 1/B always), so only the four squarings remain.
    assert multipliers(runtime) == [(17, 10), (21, 21), (23, 23), (23, 23), (23, 23),
                                    (23, 11)]
    assert multipliers(fixed) == [(21, 21), (23, 23), (23, 23), (23, 23)]
    assert cost(fixed)[0] == 42 + 3 * 46
    assert cost(fixed, "ecp5")[0] == 4
    assert cost(runtime, "ecp5")[0] == 1 + 4 + 2


@pytest.mark.parametrize("name", ["ecp5", "ice40", "xilinx"])
def test_dsp_blocks_use_the_target_widths(name, monkeypatch):
    from dataclasses import replace

    from fxshade.model import targets
    from fxshade.model.sizing import dsp_blocks
    da, db = targets.target(name).dsp_widths
    assert dsp_blocks(da, db, name) == dsp_blocks(db, da, name) == 1
    assert dsp_blocks(da + 1, db, name) == 2 and dsp_blocks(2 * da, 2 * db, name) == 4
    # The count follows the Target's widths, not a copy of them.
    monkeypatch.setitem(targets.TARGETS, name,
                        replace(targets.TARGETS[name], dsp_widths=(da + 1, db)))
    assert dsp_blocks(da + 1, db, name) == 1
    config = DatapathConfig()
    expected = sum(dsp_blocks(mul.a_width, mul.b_width, name, square=mul.square)
                   for mul in config.multiplications() if mul.variable)
    assert cost(config, name)[0] == expected


def _recorded_table_cases():
    path = Path(__file__).parent / "data" / "design_table_rows.json"
    cases = json.loads(path.read_text())["cases"]
    return [pytest.param(case["args"], case["rows"], id=" ".join(case["args"]),
                         marks=[pytest.mark.slow] if case["slow"] else [])
            for case in cases]


@pytest.mark.parametrize("args, expected", _recorded_table_cases())
def test_table_rows_equal_the_recorded_ones(args, expected, capsys):
    # Recorded from the search before its speed-up: the same configuration, the same proven
    # error and the same search counts for every width.
    assert main(["design", "--table", "--jobs", "1", "--json"] + args) == 0
    assert json.loads(capsys.readouterr().out) == expected


@pytest.mark.parametrize("goal", [SizingGoal(out_frac=6, n_bits=5, max_guard=4),
                                  SizingGoal(out_frac=5, n_bits=4, n_frac=1, squarings=3,
                                             max_guard=3)])
def test_shared_stage_witnesses_equal_evaluate(goal):
    from fxshade.model.sizing import _Witnesses
    witnesses = _Witnesses(goal.base_config(), count=600, first=100)
    witnesses.add(goal.base_config().cos.one, 3, goal.base_config())
    space = candidates(goal)
    rng = np.random.default_rng(1)
    for index in rng.choice(len(space), 300, replace=False):
        witnesses.check(space[index].config(goal))  # raises if they differ


def test_error_bound_stops_at_a_block_over_the_target():
    from fxshade.model import error_bound
    config = DatapathConfig.from_widths(cos_frac=16, n_bits=10, internal_frac=16, out_frac=16,
                                        rounding="truncate")
    full = error_bound(config)
    assert full.exhaustive and full.max_ulp > 1
    stopped = error_bound(config, stop_at=1.0)
    assert not stopped.exhaustive and 1.0 <= stopped.max_ulp <= full.max_ulp
    assert stopped.evaluated < full.evaluated
    assert error_bound(config, stop_at=full.max_ulp + 1) == full
