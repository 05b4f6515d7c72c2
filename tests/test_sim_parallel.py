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


# Workers die with their parent: a parent in a subprocess, killed while its workers run.

import signal
import subprocess
import sys
import textwrap
import time

PARENT = textwrap.dedent("""
    import os, sys, time
    from fxshade.sim.parallel import map_points

    def slow(folder):
        open(os.path.join(folder, str(os.getpid())), "w").close()
        end = time.monotonic() + 120
        while time.monotonic() < end:  # busy, as a real sweep point is
            pass

    if __name__ == "__main__":
        map_points(slow, [sys.argv[1]] * 2, jobs=2)
""")


def _running(pid):
    """Whether ``pid`` exists and is not a zombie (an exited process not yet reaped)."""
    try:
        with open(f"/proc/{pid}/stat") as file:
            return file.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False
    except OSError:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        return True


def _default_signals():
    # A child inherits its parent's ignored signals and signal mask: the parent under test
    # must start as a command started from a shell does, whatever the test process before it
    # left (in a full run, SIGINT once never reached it).
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_SETMASK, [])


def _start_parent(tmp_path):
    script = tmp_path / "parent.py"
    script.write_text(PARENT)
    pids = tmp_path / "pids"
    pids.mkdir()
    parent = subprocess.Popen([sys.executable, str(script), str(pids)],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                              preexec_fn=_default_signals)
    deadline = time.monotonic() + 60
    while len(os.listdir(pids)) < 2:
        assert parent.poll() is None, parent.communicate()
        assert time.monotonic() < deadline, "the workers did not start"
        time.sleep(0.05)
    return parent, [int(name) for name in os.listdir(pids)]


def _wait_gone(workers, seconds):
    deadline = time.monotonic() + seconds
    while any(_running(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    return [pid for pid in workers if _running(pid)]


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="reads /proc")
@pytest.mark.parametrize("signum", [signal.SIGKILL, signal.SIGTERM])
def test_workers_die_with_their_parent(tmp_path, signum):
    parent, workers = _start_parent(tmp_path)
    try:
        parent.send_signal(signum)
        parent.wait(timeout=120)
        left = _wait_gone(workers, 5)
    finally:
        for pid in workers:
            if _running(pid):
                os.kill(pid, signal.SIGKILL)
    assert left == []


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="reads /proc")
def test_ctrl_c_stops_the_pool_without_worker_tracebacks(tmp_path):
    parent, workers = _start_parent(tmp_path)
    try:
        parent.send_signal(signal.SIGINT)
        # Generous: on a loaded machine the busy workers and the pool's shutdown take their time.
        _, err = parent.communicate(timeout=120)
        left = _wait_gone(workers, 5)
    finally:
        for pid in workers:
            if _running(pid):
                os.kill(pid, signal.SIGKILL)
    assert left == []
    # One traceback, the parent's KeyboardInterrupt; none from the workers.
    assert err.count("Traceback") == 1 and "KeyboardInterrupt" in err, err
