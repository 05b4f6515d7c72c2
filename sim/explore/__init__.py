"""Design-space exploration: sweep a unit's widths and options, measure error and cost at each
point, find the Pareto frontier and the cheapest configuration within a budget.

The layers, each its own module: :mod:`.space` (the axes and the points drawn),
:mod:`.metrics` (what a point measures), :mod:`.cache` (finished points on disk),
:mod:`.runner` (the executors: this process, a local pool, a Dask cluster), :mod:`.frontier`
(Pareto and budget), :mod:`.outputs` (the CSV, JSON and plot) and :mod:`.sweep`, which joins
them as ``fxshade explore`` does.
"""

from .sweep import ExploreReport, explore

__all__ = ["ExploreReport", "explore"]
