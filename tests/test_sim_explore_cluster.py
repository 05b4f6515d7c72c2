"""A Dask cluster gives the local pool's results, point for point."""

import json

import distributed
import pytest

from fxshade.sim.cli import main
from fxshade.sim.explore.metrics import Cost, LightingError, LobeError
from fxshade.sim.explore.runner import run_points
from fxshade.sim.explore.space import space_for




@pytest.fixture(scope="module")
def scheduler():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None)
    try:
        yield cluster.scheduler_address
    finally:
        cluster.close()


def test_light_points_on_the_cluster_equal_the_local_pool(scheduler, tmp_path):
    space = space_for("light")
    points = space.random(6, seed=9).points
    metrics = (LightingError(fragments=1024, seed=3), Cost())
    local = run_points(space, points, metrics, jobs=2, progress=False)
    remote = run_points(space, points, metrics, scheduler=scheduler, progress=False)
    assert remote.evaluated == len(points)
    assert remote.results == local.results


def test_lobe_points_on_the_cluster_equal_the_local_pool(scheduler):
    space = space_for("lobe", {"cos_frac": "10,12", "internal_frac": "12,16",
                               "out_frac": "10", "normalization": "none,seed"})
    points = space.grid().points
    metrics = (LobeError(), Cost(("ecp5",)))
    local = run_points(space, points, metrics, jobs=2, progress=False)
    remote = run_points(space, points, metrics, scheduler=scheduler, progress=False)
    assert remote.results == local.results


def test_the_command_on_the_cluster_writes_the_local_files(scheduler, tmp_path, capsys):
    common = ["explore", "--points", "4", "--seed", "1", "--fragments", "512", "--no-cache",
              "--scene-size", "48",
              "--no-progress", "--max-lsb", "4"]
    assert main([*common, "--jobs", "2", "-o", str(tmp_path / "local")]) == 0
    assert main([*common, "--scheduler", scheduler, "-o", str(tmp_path / "dask")]) == 0
    for name in ("points.csv", "points.json", "frontier.png"):
        assert (tmp_path / "local" / name).read_bytes() == \
            (tmp_path / "dask" / name).read_bytes(), name
    assert len(json.loads((tmp_path / "dask" / "points.json").read_text())["points"]) == 4
