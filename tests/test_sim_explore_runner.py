import json
import os
import signal
import subprocess
import sys
import time

import pytest

from fxshade.sim.explore.cache import PointCache, point_key
from fxshade.sim.explore.metrics import Cost, LightingError, evaluate_point, metric_settings
from fxshade.sim.explore.runner import run_points
from fxshade.sim.explore.space import space_for
from fxshade.sim.parallel import map_completed, process_pool

SPACE = space_for("light")
POINTS = SPACE.random(6, seed=11).points
METRICS = (LightingError(fragments=512), Cost(("ecp5",)))


def _direct():
    return [evaluate_point((SPACE, point, METRICS)) for point in POINTS]


def square(x):
    time.sleep(0.05 * (3 - x % 3))  # later points finish first
    return x * x


def test_map_completed_orders_the_results_and_reports_each_as_done():
    seen = []
    pool = process_pool(2)
    try:
        results = map_completed(square, range(6), pool,
                                lambda i, p, r: seen.append((i, p, r)))
    finally:
        pool.shutdown()
    assert results == [x * x for x in range(6)]
    assert sorted(seen) == [(x, x, x * x) for x in range(6)]


def test_results_do_not_depend_on_the_jobs():
    direct = _direct()
    assert run_points(SPACE, POINTS, METRICS, jobs=1, progress=False).results == direct
    assert run_points(SPACE, POINTS, METRICS, jobs=2, progress=False).results == direct


def test_cache_hit_and_miss(tmp_path):
    cache = PointCache(tmp_path)
    first = run_points(SPACE, POINTS, METRICS, jobs=2, cache=cache, progress=False)
    assert (first.evaluated, first.cached) == (6, 0)
    assert len(cache) == 6
    again = run_points(SPACE, POINTS, METRICS, jobs=2, cache=cache, progress=False)
    assert (again.evaluated, again.cached) == (0, 6)
    assert again.results == first.results == _direct()
    columns = [*METRICS[0].columns, *METRICS[1].columns]
    assert all(list(result) == columns for result in again.results)
    # Other metric settings are other keys: measured again.
    other = (LightingError(fragments=256), Cost(("ecp5",)))
    changed = run_points(SPACE, POINTS[:2], other, jobs=1, cache=cache, progress=False)
    assert (changed.evaluated, changed.cached) == (2, 0)
    assert changed.results != first.results[:2]


def test_cache_keys_cover_the_point_and_the_settings():
    settings = metric_settings(METRICS)
    key = point_key("light", POINTS[0], settings)
    assert key == point_key("light", dict(reversed(list(POINTS[0].items()))), settings)
    assert key != point_key("light", POINTS[1], settings)
    assert key != point_key("lobe", POINTS[0], settings)
    assert key != point_key("light", POINTS[0], metric_settings((LightingError(511),)))


def test_a_damaged_entry_is_measured_again(tmp_path):
    cache = PointCache(tmp_path)
    first = run_points(SPACE, POINTS[:3], METRICS, jobs=1, cache=cache, progress=False)
    path = tmp_path / f"{first.keys[1]}.json"
    path.write_text(path.read_text()[:20])
    again = run_points(SPACE, POINTS[:3], METRICS, jobs=1, cache=cache, progress=False)
    assert (again.evaluated, again.cached) == (1, 2)
    assert again.results == first.results
    assert not list(tmp_path.glob("*.tmp")) and not list(tmp_path.glob(".point-*"))


@pytest.mark.parametrize("jobs", [1, 2])
def test_a_stopped_sweep_resumes(tmp_path, jobs):
    cache = PointCache(tmp_path)
    done = []

    def stop_after_two(index, result):
        done.append(index)
        if len(done) == 2:
            raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        run_points(SPACE, POINTS, METRICS, jobs=jobs, cache=cache, progress=False,
                   on_result=stop_after_two)
    kept = len(cache)
    assert kept == 2
    resumed = run_points(SPACE, POINTS, METRICS, jobs=jobs, cache=cache, progress=False)
    assert (resumed.evaluated, resumed.cached) == (6 - kept, kept)
    assert resumed.results == _direct()


def test_a_killed_command_resumes(tmp_path):
    """SIGKILL of ``fxshade explore`` part way; the re-run measures only the rest."""
    cache, out = tmp_path / "cache", tmp_path / "out"
    command = [sys.executable, "-c", "import sys; from fxshade.sim.cli import main; "
               "sys.exit(main())", "explore", "--points", "12",
               "--seed", "4", "--fragments", "30000", "--jobs", "1", "--cache-dir", str(cache),
               "-o", str(out), "--no-progress"]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and len(list(cache.glob("*.json"))) < 2:
            assert process.poll() is None, process.stderr.read().decode()
            time.sleep(0.05)
        os.kill(process.pid, signal.SIGKILL)
        process.wait(timeout=10)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
        process.stdout.close()
        process.stderr.close()
    kept = len(list(cache.glob("*.json")))
    assert 2 <= kept < 12, "the command was killed too late to test a resume"
    assert not (out / "points.json").exists()
    rerun = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert rerun.returncode == 0, rerun.stderr
    assert f"{12 - kept} measured, {kept} from the cache" in rerun.stdout
    document = json.loads((out / "points.json").read_text())
    assert len(document["points"]) == 12


def test_an_entry_lacking_a_column_is_measured_again(tmp_path):
    cache = PointCache(tmp_path)
    first = run_points(SPACE, POINTS[:2], METRICS, jobs=1, cache=cache, progress=False)
    partial = dict(first.results[0])
    del partial["mean_lsb"]
    cache.put(first.keys[0], partial)
    again = run_points(SPACE, POINTS[:2], METRICS, jobs=1, cache=cache, progress=False)
    assert (again.evaluated, again.cached) == (1, 1)
    assert again.results == first.results
