import os

import pytest

from fxshade.sim.parallel import map_points


def square(x):
    return x * x


def worker_threads(_):
    return os.environ.get("FXSHADE_THREADS")


def test_results_in_order_whatever_the_jobs():
    seen = []
    assert map_points(square, range(7), jobs=3, on_result=lambda p, r: seen.append((p, r))) \
        == [x * x for x in range(7)]
    assert seen == [(x, x * x) for x in range(7)]
    assert map_points(square, range(7), jobs=1) == map_points(square, range(7), jobs=2)


def test_workers_run_single_threaded():
    assert map_points(worker_threads, range(2), jobs=2) == ["1", "1"]


def test_bad_jobs():
    with pytest.raises(ValueError, match="jobs must be an int >= 1"):
        map_points(square, [1], jobs=0)
