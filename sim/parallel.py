"""Independent points of a design-space sweep, run in parallel in worker processes.

Results come back in the order of the points, so they do not depend on the number of jobs.

Workers never outlive the process that started them: on Linux each asks the kernel for
SIGTERM when its parent dies (``prctl(PR_SET_PDEATHSIG)``), and on every system a watchdog
thread in each worker exits it once the parent is gone (so even a SIGKILL of the parent
stops them within a second). Workers ignore SIGINT: Ctrl-C reaches the parent alone, which
then stops the pool without a traceback from each worker.
"""

import os
import signal
import sys
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

from fxshade.model.datapath import default_threads

__all__ = ["default_jobs", "map_points", "process_pool", "stop_pool", "map_completed"]

#: Seconds between two checks of a worker's watchdog that its parent is alive.
PARENT_POLL_SECONDS = 0.5

_PR_SET_PDEATHSIG = 1


def default_jobs():
    """The machine's cores available to this process."""
    return default_threads()


def _parent_alive(parent_pid, parent_of_worker):
    if os.getppid() != parent_of_worker:  # re-parented: the parent has exited
        return False
    try:
        os.kill(parent_pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass
    return True


def _watch_parent(parent_pid, parent_of_worker):
    while _parent_alive(parent_pid, parent_of_worker):
        time.sleep(PARENT_POLL_SECONDS)
    os._exit(1)


def _die_with_parent():
    """Linux: SIGTERM to this process when its parent dies; elsewhere nothing."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
    except (OSError, AttributeError):
        pass  # the watchdog still stops the worker


def _init_worker(parent_pid):
    # Each worker is one of `jobs` processes: threads inside it would oversubscribe the cores.
    os.environ["FXSHADE_THREADS"] = "1"
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # A SIGTERM handler inherited from the parent (the CLI's) must not turn into a
    # KeyboardInterrupt traceback here: die quietly.
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _die_with_parent()
    parent_of_worker = os.getppid()
    # The parent may have died before prctl took effect; the watchdog also covers that.
    threading.Thread(target=_watch_parent, args=(parent_pid, parent_of_worker),
                     name="fxshade-parent-watchdog", daemon=True).start()


def process_pool(jobs):
    """A ``ProcessPoolExecutor`` of ``jobs`` workers whose lifetime is this module's: each
    runs single-threaded, ignores SIGINT and dies with this process (see the module's
    documentation). Stop it with :func:`stop_pool` on an error, ``shutdown()`` otherwise."""
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs must be an int >= 1, not {jobs!r}")
    return ProcessPoolExecutor(max_workers=jobs, initializer=_init_worker,
                               initargs=(os.getpid(),))


def stop_pool(pool):
    """Stop every worker of the :func:`process_pool` ``pool`` now, running tasks included."""
    _terminate(pool)


def _terminate(pool):
    """Stop every worker of ``pool`` now, running tasks included."""
    terminate = getattr(pool, "terminate_workers", None)  # Python 3.14
    if terminate is not None:
        terminate()
        return
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        if process.is_alive():
            process.terminate()
    for process in processes:
        process.join(timeout=5)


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

    If ``function`` raises, or the caller is interrupted (Ctrl-C), the workers are stopped at
    once, the points still running included, and the exception propagates; on success they
    are joined.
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
    pool = process_pool(jobs)
    try:
        collected = collect(pool.map(function, points))
    except BaseException:
        _terminate(pool)
        raise
    pool.shutdown(wait=True)
    return collected


def map_completed(function, points, executor, on_result=None):
    """``[function(point) for point in points]`` on any ``concurrent.futures.Executor``
    (a :func:`process_pool`, a Dask cluster's), each result handed over as soon as it is done.

    Parameters
    ----------
    function : callable
        A module-level function (it is pickled to the workers).
    points : iterable
    executor : concurrent.futures.Executor
        Owned by the caller, who shuts it down (or stops it, :func:`stop_pool`, on an error).
    on_result : callable, optional
        Called as ``on_result(index, point, result)`` in the order the points finish (to
        keep each result at once, or move a progress bar).

    Returns
    -------
    list
        The results in the order of ``points``, whatever order they finished in.

    If ``function`` or ``on_result`` raises, or the caller is interrupted (Ctrl-C), the points
    not yet started are cancelled and the exception propagates.
    """
    points = list(points)
    futures = {executor.submit(function, point): index for index, point in enumerate(points)}
    results = [None] * len(points)
    pending = set(futures)
    try:
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in sorted(done, key=futures.get):
                index = futures[future]
                results[index] = future.result()
                if on_result is not None:
                    on_result(index, points[index], results[index])
    except BaseException:
        for future in pending:
            future.cancel()
        raise
    return results
