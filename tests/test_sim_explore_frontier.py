import random

import pytest

from fxshade.sim.explore.frontier import cheapest_within, cost_key, pareto_front


def _dominated_brute_force(costs, errors):
    """Per point: whether some other point is no worse in both and better in one."""
    usable = [i for i in range(len(costs)) if costs[i] is not None and errors[i] is not None]
    on = [False] * len(costs)
    for i in usable:
        on[i] = not any(costs[j] <= costs[i] and errors[j] <= errors[i] and
                        (costs[j] < costs[i] or errors[j] < errors[i]) for j in usable)
    return on


@pytest.mark.parametrize("seed", range(25))
def test_pareto_front_equals_brute_force(seed):
    rng = random.Random(seed)
    count = rng.randint(1, 60)
    # Few distinct values: many ties in cost, in error and in both.
    costs = [rng.randint(0, 8) for _ in range(count)]
    errors = [rng.choice([0.5, 0.75, 1.0, 2.0, 3.5, rng.random() * 4]) for _ in range(count)]
    for i in rng.sample(range(count), count // 10):
        errors[i] = None
    assert pareto_front(costs, errors) == _dominated_brute_force(costs, errors)


def test_pareto_front_known_case():
    costs = [1, 2, 2, 3, 4, 1]
    errors = [5.0, 3.0, 4.0, 3.0, 1.0, 5.0]
    # (1, 5) twice (a tie: both on), (2, 3) on, (2, 4) and (3, 3) dominated, (4, 1) on.
    assert pareto_front(costs, errors) == [True, True, False, False, True, True]
    assert pareto_front([], []) == []
    with pytest.raises(ValueError, match="same length"):
        pareto_front([1], [])


def _results(rng, count):
    return [{"dsps_ecp5": rng.randint(10, 14), "fabric_bits_ecp5": rng.randint(0, 3),
             "multiplier_bits_ecp5": rng.randint(0, 2), "max_lsb": rng.choice([0.5, 1.0, 1.5]),
             "flip_mean": rng.choice([0.01, 0.02, 0.05])} for _ in range(count)]


@pytest.mark.parametrize("seed", range(10))
def test_cheapest_within_equals_brute_force(seed):
    rng = random.Random(seed)
    results = _results(rng, 40)
    for max_lsb, max_flip in [(1.0, None), (0.5, None), (None, 0.02), (1.5, 0.01)]:
        within = [i for i, r in enumerate(results)
                  if (max_lsb is None or r["max_lsb"] <= max_lsb)
                  and (max_flip is None or r["flip_mean"] <= max_flip)]
        got = cheapest_within(results, "ecp5", max_lsb=max_lsb, max_flip=max_flip)
        if not within:
            assert got is None
            continue
        assert got in within
        best = min(cost_key(results[i], "ecp5") for i in within)
        assert cost_key(results[got], "ecp5") == best
        same = [i for i in within if cost_key(results[i], "ecp5") == best]
        assert results[got]["max_lsb"] == min(results[i]["max_lsb"] for i in same)


def test_cheapest_within_none_and_errors():
    results = _results(random.Random(1), 5)
    assert cheapest_within(results, "ecp5", max_lsb=0.1) is None
    with pytest.raises(ValueError, match="--max-lsb or --max-flip"):
        cheapest_within(results, "ecp5")
    with pytest.raises(ValueError, match="--max-lsb must be a finite number >= 0"):
        cheapest_within(results, "ecp5", max_lsb=-1)
    without_flip = [{k: v for k, v in r.items() if k != "flip_mean"} for r in results]
    with pytest.raises(ValueError, match="FLIP metric"):
        cheapest_within(without_flip, "ecp5", max_flip=0.1)
