"""One exploration from start to end: draw the points, measure them, write the files.

:func:`explore` is what ``fxshade explore`` runs; the pieces (:mod:`.space`, :mod:`.metrics`,
:mod:`.runner`, :mod:`.frontier`, :mod:`.outputs`) are usable alone.
"""

import os
from dataclasses import dataclass

from fxshade.sim.files import check_output_folder

from .cache import PointCache
from .frontier import cheapest_within
from .metrics import FLIP_SCENES, FLIP_SIZE, FRAGMENTS, default_metrics, metric_settings
from .outputs import choice_summary, output_paths, plot_frontier, table, write_csv, write_json
from .runner import run_points

__all__ = ["ExploreReport", "explore"]


@dataclass
class ExploreReport:
    """What :func:`explore` did.

    Attributes
    ----------
    document : dict
        The contents of ``points.json``.
    rows : list of dict
        The points' rows (:func:`~fxshade.sim.explore.outputs.table`).
    choice : int or None
        The row of the cheapest point within the budget (None without a budget or with no
        point within it).
    evaluated, cached : int
        Points measured by this run, and found in the cache.
    files : dict
        ``{name: path}`` of the files written (the paths as given).
    """
    document: dict
    rows: list
    choice: int
    evaluated: int
    cached: int
    files: dict

    def lines(self):
        """The human summary that the command prints."""
        doc = self.document
        sample = doc["sample"]
        target = doc["target"]
        lines = [f"{doc['design']}: {sample['points']} point(s); {sample['invalid']} invalid "
                 f"combination(s) skipped of {sample['tried']} tried; {self.evaluated} "
                 f"measured, {self.cached} from the cache"]
        for name, path in self.files.items():
            lines.append(f"  wrote {path}")
        front = [row for row in self.rows if row["pareto"].get("max_lsb_vs_dsps")]
        lines.append(f"Pareto frontier of max LSB against {target} DSPs: {len(front)} point(s)")
        for row in sorted(front, key=lambda row: row["results"][f"dsps_{target}"]):
            lines.append("  " + _describe(row, target))
        if any(row["results"].get("flip_mean") is not None for row in self.rows):
            count = sum(bool(row["pareto"].get("flip_mean_vs_dsps")) for row in self.rows)
            lines.append(f"Pareto frontier of mean FLIP against {target} DSPs: {count} "
                         f"point(s) (see points.csv)")
        budget = doc["budget"]
        if budget is not None:
            bounds = ", ".join(f"{name} <= {value:g}" for name, value in
                               budget["bounds"].items())
            if self.choice is None:
                lines.append(f"cheapest within {bounds}: none")
            else:
                lines.append(f"cheapest within {bounds}: "
                             f"{_describe(self.rows[self.choice], target)}")
        return lines


def _describe(row, target):
    r = row["results"]
    text = (f"{row['summary']}: {r[f'dsps_{target}']} DSPs, {r[f'fabric_bits_{target}']} "
            f"fabric bits, max {r['max_lsb']:.4g} LSB, mean {r['mean_lsb']:.4g} LSB")
    if r.get("flip_mean") is not None:
        text += f", FLIP {r['flip_mean']:.4g}"
    return text


def explore(space, *, points=200, seed=0, fragments=FRAGMENTS, fragment_seed=0, stress=True,
            flip=None, scenes=FLIP_SCENES, scene_size=FLIP_SIZE, target="ecp5", synth=None,
            max_lsb=None, max_flip=None, jobs=None, scheduler=None, cache=True,
            output="fxshade-explore", progress=True, metrics=None):
    """Sweep ``space``, write ``points.csv``, ``points.json`` and ``frontier.png`` into
    ``output``, and pick the cheapest point within ``max_lsb``.

    Parameters
    ----------
    space : Space
    points : int or None
        Draw this many distinct valid points with ``seed``; None walks the whole grid.
    seed : int
    fragments, fragment_seed, stress
        The error's fragment set (see :class:`~fxshade.sim.explore.metrics.LightingError`);
        ``fragment_seed`` seeds the lobe's samples when it cannot be enumerated.
    flip : bool, optional
        Whether to measure FLIP on the rendered ``scenes`` at ``scene_size`` pixels
        (:class:`~fxshade.sim.explore.metrics.Flip`); default: for the lighting unit.
    scenes, scene_size
    target : str
        The family whose modelled cost the frontier and the budget use.
    synth : str, optional
        A family to synthesize every point for.
    max_lsb, max_flip : float, optional
        The budget: the cheapest point whose ``max_lsb`` and ``flip_mean`` are at most these
        (each where given).
    jobs, scheduler
        As :func:`~fxshade.sim.explore.runner.run_points`.
    cache : bool or path-like
        True for the default cache folder, a path for another, False for none.
    output : path-like or None
        The folder of the files (created if missing); None writes nothing.
    progress : bool
    metrics : sequence, optional
        Replaces :func:`~fxshade.sim.explore.metrics.default_metrics`.

    Returns
    -------
    ExploreReport

    Raises
    ------
    ValueError
        For bad parameters, an output folder that cannot be written, or a space without a
        valid point.
    """
    if output is not None:
        check_output_folder(output, "--output")
    if flip is None:
        flip = space.design == "light"
    if metrics is None:
        metrics = default_metrics(space.design, fragments=fragments,
                                  fragment_seed=fragment_seed, stress=stress, flip=flip,
                                  scenes=scenes, scene_size=scene_size, synth=synth)
    metrics = tuple(metrics)
    store = None
    if cache is not False and cache is not None:
        store = PointCache(None if cache is True else cache)
    sample = space.grid() if points is None else space.random(points, seed)
    if not sample.points:
        raise ValueError(f"no valid point in the space: the {sample.tried} combination(s) "
                         f"tried were all refused (first reason: "
                         f"{next(iter(sorted(sample.reasons)), 'none')}); widen the axes")
    budgeted = max_lsb is not None or max_flip is not None
    if max_flip is not None and not any(metric.name == "flip" for metric in metrics):
        raise ValueError("--max-flip needs the FLIP metric, which this sweep does not measure")
    if budgeted:  # the bounds are checked before the work
        cheapest_within([], target, max_lsb=max_lsb, max_flip=max_flip)
    run = run_points(space, sample.points, metrics, jobs=jobs, scheduler=scheduler,
                     cache=store, progress=progress)
    rows = table(space, sample.points, run.results, target)
    choice = cheapest_within(run.results, target, max_lsb=max_lsb, max_flip=max_flip) \
        if budgeted else None
    bounds = {name: value for name, value in (("max_lsb", max_lsb), ("flip_mean", max_flip))
              if value is not None}
    budget = None if not budgeted else {
        "bounds": bounds, "target": target,
        "order": "DSP blocks, then fabric bits, then multiplier bits, then max_lsb",
        "choice": choice_summary(rows, choice, target)}
    document = {"design": space.design, "space": space.to_dict(),
                "walk": {"grid": True} if points is None else
                {"grid": False, "points": points, "seed": seed},
                "sample": sample.to_dict(), "metrics": metric_settings(metrics),
                "target": target, "budget": budget, "points": rows}
    files = {}
    if output is not None:
        files = output_paths(output)
        write_csv(files["points.csv"], space, rows)
        write_json(files["points.json"], document)
        plot_frontier(files["frontier.png"], rows, target, choice,
                      title=f"fxshade explore --design {space.design}: {len(rows)} points")
        files = {name: os.path.normpath(path) for name, path in files.items()}
    return ExploreReport(document, rows, choice, run.evaluated, run.cached, files)
