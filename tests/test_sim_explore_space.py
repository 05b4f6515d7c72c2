import itertools

import pytest

from fxshade.model.config import DatapathConfig
from fxshade.model.lighting import LightingConfig
from fxshade.sim.explore.space import GRID_MAX, LIGHT_AXES, LOBE_AXES, parse_values, space_for


def _axis(name, axes=LIGHT_AXES):
    return next(axis for axis in axes if axis.name == name)


# A small lighting space where some combinations are refused: with 6 normal fraction bits the
# dot products keep too few fraction bits for dot_frac = 22.
SMALL = {"normal_frac": (6, 16), "dot_frac": (12, 22), "cos_frac": (12, 16),
         "table_bits": (8,), "table_frac": (12,), "rsqrt_steps": ((22,),),
         "lobe_internal_frac": (20,), "lobe_out_frac": (14,), "normalization": ("seed",)}


def _valid_by_hand(space):
    """The valid combinations, by building each LightingConfig directly."""
    valid, invalid = [], 0
    names = [axis.name for axis in space.axes]
    for values in itertools.product(*(axis.values for axis in space.axes)):
        fields = dict(zip(names, values))
        try:
            LightingConfig(**fields)
        except ValueError:
            invalid += 1
            continue
        valid.append(fields)
    return valid, invalid


def test_grid_skips_and_counts_the_refused_combinations():
    space = space_for("light", SMALL)
    assert space.size == 8
    sample = space.grid()
    valid, invalid = _valid_by_hand(space)
    assert invalid > 0  # the space was chosen to hold refused combinations
    assert sample.invalid == invalid and sample.tried == 8
    assert len(sample.points) == len(valid) == 8 - invalid
    assert sum(sample.reasons.values()) == invalid
    assert all(reason.startswith("dot_frac must be at most") for reason in sample.reasons)
    for point, fields in zip(sample.points, valid):
        assert {k: tuple(v) if k == "rsqrt_steps" else v for k, v in point.items()} == fields


def test_every_point_builds_the_configuration_it_names():
    space = space_for("light")
    for point in space.random(20, seed=3).points:
        config = space.config(point)
        for name, value in point.items():
            got = getattr(config, name)
            assert (list(got) if name == "rsqrt_steps" else got) == value


def test_random_sample_is_distinct_valid_and_seeded():
    space = space_for("light")
    first = space.random(30, seed=5)
    assert len(first.points) == 30
    keys = {repr(sorted(p.items())) for p in first.points}
    assert len(keys) == 30
    for point in first.points:
        space.config(point)  # does not raise
    assert first.points == space.random(30, seed=5).points
    assert first.points != space.random(30, seed=6).points
    assert first.tried == 30 + first.invalid


def test_random_sample_of_a_small_space_gives_its_valid_points():
    space = space_for("light", SMALL)
    sample = space.random(100, seed=0)
    valid, invalid = _valid_by_hand(space)
    assert len(sample.points) == len(valid)
    assert sample.invalid == invalid and sample.tried == space.size
    assert sorted(map(repr, sample.points)) == sorted(map(repr, space.grid().points))


def test_lobe_space():
    space = space_for("lobe", {"cos_frac": "10,12", "internal_frac": "14",
                               "out_frac": "12", "normalization": "none,seed"})
    sample = space.grid()
    assert len(sample.points) == 2 * 2 * 2 and sample.invalid == 0
    point = sample.points[-1]
    config = space.config(point)
    assert config == DatapathConfig.from_widths(**point)
    assert config.cos.frac_bits == point["cos_frac"]
    assert space.summary(point) == "cf12 nearest seed"


def test_lobe_refuses_an_unmeasurable_point():
    # A 45-bit output cannot be measured in float64: refused, counted.
    space = space_for("lobe", {"cos_frac": "12", "internal_frac": "14", "out_frac": "12,44",
                               "rounding": "nearest", "normalization": "none"})
    sample = space.grid()
    assert len(sample.points) == 1 and sample.invalid == 1
    assert "float64" in next(iter(sample.reasons))


def test_summary_names_the_varying_axes():
    space = space_for("light", {"cos_frac": "12,14", "rsqrt_steps": "22,16+22"})
    point = space.random(1, seed=0).points[0]
    summary = space.summary(point)
    assert summary.startswith("nf") and "rs" in summary and "cb" not in summary


@pytest.mark.parametrize("text, values", [
    ("10:14", (10, 11, 12, 13, 14)), ("10:14:2", (10, 12, 14)), ("7", (7,)),
    ("8,12,9", (8, 12, 9))])
def test_parse_int_values(text, values):
    assert parse_values(_axis("cos_frac"), text) == values


def test_parse_steps_and_choices():
    assert parse_values(_axis("rsqrt_steps"), "22,16+22,none") == ((22,), (16, 22), ())
    assert parse_values(_axis("normalization"), "seed,none") == ("seed", "none")
    assert parse_values(_axis("rounding", LOBE_AXES), "truncate") == ("truncate",)


@pytest.mark.parametrize("name, text, match", [
    ("cos_frac", "14:10", "not of the form"), ("cos_frac", "a,b", "not of the form"),
    ("cos_frac", "1:5:0", "not of the form"), ("cos_frac", "", "at least one value"),
    ("cos_frac", "8,8", "repeats"), ("normalization", "phong", "not one of"),
    ("rsqrt_steps", "22,x", "not of the form")])
def test_parse_errors_name_the_axis(name, text, match):
    with pytest.raises(ValueError, match=match) as error:
        parse_values(_axis(name), text)
    assert name in str(error.value)


def test_unknown_axis_and_design():
    with pytest.raises(ValueError, match="not an axis of the light design.*cos_frac"):
        space_for("light", {"squarings": "4"})
    with pytest.raises(ValueError, match="--design must be one of light, lobe"):
        space_for("pow")


@pytest.mark.parametrize("count, seed", [(0, 0), (3, -1), (2.5, 0), (True, 0)])
def test_random_refuses_bad_counts(count, seed):
    with pytest.raises(ValueError, match="must be an int"):
        space_for("light").random(count, seed)


def test_grid_refuses_a_huge_space():
    space = space_for("light")
    assert space.size > GRID_MAX
    with pytest.raises(ValueError, match="--grid: the space has .* combinations"):
        space.grid()


def test_random_draw_of_a_large_space_gives_up_when_nothing_is_valid():
    # With 6 normal fraction bits no dot_frac of 24 is possible: every draw is refused.
    space = space_for("light", {"normal_frac": "6", "dot_frac": "24"})
    assert space.size > GRID_MAX
    sample = space.random(2, seed=0)
    assert sample.points == [] and sample.invalid == sample.tried <= 1000 + 200
