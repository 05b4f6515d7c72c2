"""The cost-quality frontier of a sweep, and the cheapest point within a stated budget.

Both cost and error are to be minimized. A point is on the Pareto frontier when no other point
is at least as good in both and better in one; points with equal cost and equal error are all
on it or all off it.
"""

import math

__all__ = ["pareto_front", "cost_key", "cheapest_within"]


def _usable(value):
    return value is not None and not (isinstance(value, float) and math.isnan(value))


def pareto_front(costs, errors):
    """Which points are on the Pareto frontier of ``(cost, error)``, both minimized.

    Parameters
    ----------
    costs, errors : sequence of numbers (None for a point without that figure)

    Returns
    -------
    list of bool
        Per point; a point lacking either figure is never on the frontier.

    Raises
    ------
    ValueError
        If the sequences differ in length.
    """
    if len(costs) != len(errors):
        raise ValueError(f"costs and errors must have the same length, not {len(costs)} and "
                         f"{len(errors)}")
    on = [False] * len(costs)
    order = sorted((i for i in range(len(costs)) if _usable(costs[i]) and _usable(errors[i])),
                   key=lambda i: (costs[i], errors[i]))
    best = math.inf
    last = None
    for i in order:
        pair = (costs[i], errors[i])
        if errors[i] < best or pair == last:
            on[i] = True
            last = pair
        best = min(best, errors[i])
    return on


def cost_key(results, target):
    """``(DSP blocks, fabric bits, multiplier bits)`` of a point on ``target``: the order of
    cheapness (lexicographic)."""
    return (results[f"dsps_{target}"], results[f"fabric_bits_{target}"],
            results[f"multiplier_bits_{target}"])


def cheapest_within(results, target, *, max_lsb=None, max_flip=None):
    """The index of the cheapest point (:func:`cost_key`) whose ``max_lsb`` is at most
    ``max_lsb`` and whose ``flip_mean`` is at most ``max_flip`` (each bound applied when
    given); ties go to the smaller ``max_lsb``, then the earlier point. None if no point is
    within the budget.

    Raises
    ------
    ValueError
        If neither bound is given, or a bound is negative or not finite, or ``max_flip`` is
        given and the points have no ``flip_mean``.
    """
    if max_lsb is None and max_flip is None:
        raise ValueError("give a budget: --max-lsb or --max-flip")
    for name, value in (("--max-lsb", max_lsb), ("--max-flip", max_flip)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))
                                  or not math.isfinite(value) or value < 0):
            raise ValueError(f"{name} must be a finite number >= 0, not {value!r}")
    if max_flip is not None and results and not any("flip_mean" in r for r in results):
        raise ValueError("--max-flip needs the FLIP metric, which this sweep did not measure")
    within = []
    for index, result in enumerate(results):
        if max_lsb is not None and not result["max_lsb"] <= max_lsb:
            continue
        if max_flip is not None and not (_usable(result.get("flip_mean"))
                                         and result["flip_mean"] <= max_flip):
            continue
        within.append(index)
    if not within:
        return None
    return min(within, key=lambda i: (cost_key(results[i], target), results[i]["max_lsb"], i))
