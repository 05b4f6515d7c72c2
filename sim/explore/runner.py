"""Running a sweep's points: in this process, on a local process pool, or on a Dask cluster.

Every point is :func:`~fxshade.sim.explore.metrics.evaluate_point` of ``(space, point,
metrics)``, a pure function of its arguments, so the results do not depend on the executor or
the number of jobs. Points found in the :class:`~fxshade.sim.explore.cache.PointCache` are not
run again; each point that finishes is cached at once (in this process, whichever executor ran
it), so that an interrupted sweep loses only the points that were running.
"""

import contextlib
from dataclasses import dataclass

from fxshade.model.errors import FxshadeError
from fxshade.sim.parallel import default_jobs, map_completed, process_pool, stop_pool
from fxshade.sim.progress import progress_bar

from .cache import point_key
from .metrics import evaluate_point, metric_settings

__all__ = ["SweepRun", "run_points", "executor_for", "dask_executor"]


@dataclass
class SweepRun:
    """The results of a sweep's points.

    Attributes
    ----------
    results : list of dict
        ``{column: value}`` per point, in the order of the points.
    keys : list of str
        Each point's cache key.
    evaluated : int
        Points measured by this run.
    cached : int
        Points whose results came from the cache.
    """
    results: list
    keys: list
    evaluated: int
    cached: int


@contextlib.contextmanager
def dask_executor(address):
    """A ``concurrent.futures.Executor`` on the Dask cluster whose scheduler is at
    ``address`` (``tcp://HOST:PORT``), closed on leaving the block.

    Raises
    ------
    FxshadeError
        If ``dask.distributed`` is not installed, or the scheduler cannot be reached.
    """
    try:
        import distributed
    except ImportError:
        raise FxshadeError("--scheduler needs dask.distributed, which is not installed: "
                           "pip install 'fxshade[cluster]' (or dask[distributed])") from None
    try:
        client = distributed.Client(address, timeout="20s")
    except (OSError, TimeoutError) as error:
        raise FxshadeError(f"--scheduler: cannot reach the Dask scheduler at {address!r} "
                           f"({error})") from None
    try:
        yield client.get_executor()
    finally:
        client.close()


@contextlib.contextmanager
def executor_for(jobs=None, scheduler=None):
    """The executor of a sweep: the Dask cluster at ``scheduler`` if given, else a
    :func:`~fxshade.sim.parallel.process_pool` of ``jobs`` workers, or None for one job (the
    points then run in this process). A pool is stopped at once on an error or Ctrl-C and
    joined otherwise."""
    if scheduler is not None:
        with dask_executor(scheduler) as executor:
            yield executor
        return
    if jobs == 1:
        yield None
        return
    pool = process_pool(jobs)
    try:
        yield pool
    except BaseException:
        stop_pool(pool)
        raise
    pool.shutdown(wait=True)


def _in_order(result, columns):
    if result is None or any(column not in result for column in columns):
        return None
    return {column: result[column] for column in columns}


def _check_jobs(jobs):
    if jobs is None:
        return default_jobs()
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"--jobs must be an int >= 1, not {jobs!r}")
    return jobs


def run_points(space, points, metrics, *, jobs=None, scheduler=None, cache=None,
               progress=True, on_result=None):
    """Measure ``metrics`` at every point of ``space``.

    Parameters
    ----------
    space : Space
    points : list of dict
    metrics : sequence of metric objects (:mod:`fxshade.sim.explore.metrics`)
    jobs : int, optional
        Local worker processes (default: the machine's cores); ignored with ``scheduler``.
    scheduler : str, optional
        The address of a Dask scheduler to run the points on.
    cache : PointCache, optional
        Where finished points are kept and looked up; None to measure every point.
    progress : bool
        Whether to show a progress bar (:func:`~fxshade.sim.progress.progress_bar`, with the
        time left on a terminal).
    on_result : callable, optional
        ``on_result(index, result)`` after each point measured by this run is cached.

    Returns
    -------
    SweepRun
    """
    jobs = _check_jobs(jobs)
    settings = metric_settings(metrics)
    columns = [column for metric in metrics for column in metric.columns]
    keys = [point_key(space.design, point, settings) for point in points]
    # Cached results come back in the metrics' column order, as fresh ones do; an entry
    # lacking a column is measured again.
    results = [None if cache is None else _in_order(cache.get(key), columns) for key in keys]
    todo = [index for index, result in enumerate(results) if result is None]
    tasks = [(space, points[index], tuple(metrics)) for index in todo]
    where = f"the Dask cluster at {scheduler}" if scheduler else \
        f"{min(jobs, max(1, len(todo)))} process(es)"
    desc = f"fxshade explore: {len(todo)} point(s) on {where}, {len(points) - len(todo)} cached"
    with progress_bar(len(todo), desc, unit="point", enabled=progress) as bar:
        def done(position, task, result):
            index = todo[position]
            results[index] = result
            if cache is not None:
                cache.put(keys[index], result, point=points[index])
            bar.update(1)
            if on_result is not None:
                on_result(index, result)
        if tasks:
            with executor_for(min(jobs, len(tasks)), scheduler) as executor:
                if executor is None:
                    for position, task in enumerate(tasks):
                        done(position, task, evaluate_point(task))
                else:
                    map_completed(evaluate_point, tasks, executor, done)
    return SweepRun(results, keys, len(todo), len(points) - len(todo))
