"""Independent points of a design-space sweep, run in parallel in worker processes.

Results come back in the order of the points, so they do not depend on the number of jobs.
"""

import os
from concurrent.futures import ProcessPoolExecutor

from fxshade.model.datapath import default_threads

__all__ = ["default_jobs", "map_points"]


def default_jobs():
    """The machine's cores available to this process."""
    return default_threads()


def _single_threaded():
    # Each worker is one of `jobs` processes: threads inside it would oversubscribe the cores.
    os.environ["FXSHADE_THREADS"] = "1"


def map_points(function, points, jobs=None, on_result=None):
    """``[function(point) for point in points]``, over ``jobs`` processes.

    Parameters
    ----------
    function : callable
        A module-level function (it is pickled to the workers).
    points : iterable
    jobs : int, optional
        Worker processes; defaults to :func:`default_jobs`. With 1, or a single point, the
        points run in this process.
    on_result : callable, optional
        Called as ``on_result(point, result)`` as each result arrives, in order (for a
        progress bar).
    """
    points = list(points)
    if jobs is None:
        jobs = default_jobs()
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs must be an int >= 1, not {jobs!r}")
    jobs = min(jobs, len(points))
    results = []

    def collect(iterator):
        for point, result in zip(points, iterator):
            results.append(result)
            if on_result is not None:
                on_result(point, result)
        return results
    if jobs <= 1:
        return collect(function(point) for point in points)
    with ProcessPoolExecutor(max_workers=jobs, initializer=_single_threaded) as pool:
        return collect(pool.map(function, points))
