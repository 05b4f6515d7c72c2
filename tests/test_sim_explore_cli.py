import csv
import json
import sys

import pytest

from fxshade.sim.cli import main
from fxshade.sim.explore.frontier import cost_key, pareto_front

# A tiny sweep: 5 points of the lighting unit, 256 random fragments and two small scenes each.
TINY = ["explore", "--points", "5", "--seed", "2", "--fragments", "256", "--scenes",
        "sphere,torus", "--scene-size", "32", "--jobs", "1", "--no-progress"]


def _run(tmp_path, *extra, output="out"):
    cache = [] if "--no-cache" in extra else ["--cache-dir", str(tmp_path / "cache")]
    return main([*TINY, *cache, "-o", str(tmp_path / output), *extra])


def test_outputs(tmp_path, capsys):
    assert _run(tmp_path, "--max-lsb", "3") == 0
    printed = capsys.readouterr().out
    out = tmp_path / "out"
    document = json.loads((out / "points.json").read_text())
    rows = document["points"]
    assert len(rows) == 5 and document["sample"]["points"] == 5
    assert document["walk"] == {"grid": False, "points": 5, "seed": 2}
    assert document["metrics"]["error"] == {"kind": "LightingError", "fragments": 256,
                                            "seed": 0, "stress": True}
    with open(out / "points.csv", newline="") as file:
        table = list(csv.DictReader(file))
    assert [line["summary"] for line in table] == [row["summary"] for row in rows]
    for line, row in zip(table, rows):
        assert float(line["max_lsb"]) == row["results"]["max_lsb"]
        assert int(line["dsps_ice40"]) == row["results"]["dsps_ice40"]
        assert line["rsqrt_steps"] == "+".join(map(str, row["point"]["rsqrt_steps"]))
        assert line["pareto_max_lsb_vs_dsps"] == str(int(row["pareto"]["max_lsb_vs_dsps"]))
    results = [row["results"] for row in rows]
    front = pareto_front([r["dsps_ecp5"] for r in results], [r["max_lsb"] for r in results])
    assert [row["pareto"]["max_lsb_vs_dsps"] for row in rows] == front
    # The budget's choice: the cheapest of the points within 3 LSB, printed and in the JSON.
    within = [i for i, r in enumerate(results) if r["max_lsb"] <= 3]
    best = min(within, key=lambda i: (cost_key(results[i], "ecp5"), results[i]["max_lsb"], i))
    choice = document["budget"]["choice"]
    assert choice["index"] == best and choice["summary"] == rows[best]["summary"]
    assert f"cheapest within max_lsb <= 3: {rows[best]['summary']}" in printed
    assert (out / "frontier.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_outputs_are_deterministic_and_hold_no_absolute_path(tmp_path, capsys):
    assert _run(tmp_path, output="a") == 0
    assert _run(tmp_path, "--no-cache", output="b") == 0  # measured again, not read back
    assert _run(tmp_path, output="c") == 0  # read back from the cache
    assert "0 measured, 5 from the cache" in capsys.readouterr().out
    for name in ("points.csv", "points.json", "frontier.png"):
        first = (tmp_path / "a" / name).read_bytes()
        assert first == (tmp_path / "b" / name).read_bytes(), name
        assert first == (tmp_path / "c" / name).read_bytes(), name
        assert str(tmp_path).encode() not in first


def test_grid_and_lobe(tmp_path, capsys):
    assert main(["explore", "--design", "lobe", "--grid", "--axis", "cos_frac=10",
                 "--axis", "internal_frac=12,16", "--axis", "out_frac=10",
                 "--axis", "normalization=none", "--jobs", "2", "--no-progress",
                 "--no-cache", "-o", str(tmp_path / "lobe")]) == 0
    document = json.loads((tmp_path / "lobe" / "points.json").read_text())
    assert document["walk"] == {"grid": True}
    assert [row["summary"] for row in document["points"]] == [
        "if12 truncate", "if12 nearest", "if16 truncate", "if16 nearest"]
    assert all(row["results"]["exhaustive"] for row in document["points"])
    assert "lobe: 4 point(s); 0 invalid" in capsys.readouterr().out


def test_list_axes(capsys):
    assert main(["explore", "--list-axes", "--axis", "cos_frac=12:16:2"]) == 0
    printed = capsys.readouterr().out
    assert "cos_frac: 12, 14, 16" in printed and "rsqrt_steps: 14, 18, 22, 12+22" in printed


@pytest.mark.parametrize("extra, message", [
    (["--axis", "cos_frac"], "--axis must be NAME=VALUES"),
    (["--axis", "squarings=4"], "not an axis of the light design"),
    (["--axis", "cos_frac=9:1"], "--axis cos_frac: '9:1' is not of the form"),
    (["--axis", "cos_frac=12", "--axis", "cos_frac=14"], "given twice"),
    (["--jobs", "0"], "--jobs must be an int >= 1"),
    (["--points", "0"], "--points must be an int >= 1"),
    (["--max-lsb", "-1"], "--max-lsb must be a finite number >= 0"),
    (["--scheduler", "localhost"], "--scheduler must be an address"),
    (["--no-cache", "--cache-dir", "x"], "contradict"),
    (["--axis", "normal_frac=6", "--axis", "dot_frac=24", "--axis", "table_bits=8",
      "--axis", "lobe_out_frac=12"], "no valid point in the space"),
])
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, extra, message):
    assert main([*TINY, "-o", str(tmp_path / "out"), *extra]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and error[0].startswith("fxshade explore: error: ")
    assert message in error[0]
    assert not (tmp_path / "out").exists()


def test_output_that_is_a_file_exits_2(tmp_path, capsys):
    (tmp_path / "file").write_text("")
    assert main([*TINY, "--no-cache", "-o", str(tmp_path / "file")]) == 2
    assert "--output must name a folder" in capsys.readouterr().err


def test_budget_with_no_point_within_exits_1(tmp_path, capsys):
    assert _run(tmp_path, "--max-lsb", "0.1") == 1
    captured = capsys.readouterr()
    assert "cheapest within max_lsb <= 0.1: none" in captured.out
    assert captured.err.strip() == ("fxshade explore: error: no point of the sweep is within "
                                    "--max-lsb 0.1")
    document = json.loads((tmp_path / "out" / "points.json").read_text())
    assert document["budget"]["choice"] is None


def test_scheduler_without_dask_exits_1(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed fails
    assert _run(tmp_path, "--no-cache", "--scheduler", "tcp://127.0.0.1:1") == 1
    error = capsys.readouterr().err
    assert "--scheduler needs dask.distributed" in error and "fxshade[cluster]" in error


def test_flip_column_frontier_and_budget(tmp_path, capsys):
    assert _run(tmp_path, "--max-flip", "0.02", "--max-lsb", "8") == 0
    document = json.loads((tmp_path / "out" / "points.json").read_text())
    assert document["metrics"]["flip"]["scenes"] == ["sphere", "torus"]
    assert document["metrics"]["flip"]["size"] == 32
    rows = document["points"]
    results = [row["results"] for row in rows]
    for result in results:
        assert result["flip_mean"] == pytest.approx(
            (result["flip_sphere"] + result["flip_torus"]) / 2, rel=1e-12)
    front = pareto_front([r["fabric_bits_ecp5"] for r in results],
                         [r["flip_mean"] for r in results])
    assert [row["pareto"]["flip_mean_vs_fabric_bits"] for row in rows] == front
    within = [i for i, r in enumerate(results) if r["flip_mean"] <= 0.02 and r["max_lsb"] <= 8]
    best = min(within, key=lambda i: (cost_key(results[i], "ecp5"), results[i]["max_lsb"], i))
    assert document["budget"]["choice"]["index"] == best
    assert document["budget"]["bounds"] == {"flip_mean": 0.02, "max_lsb": 8.0}
    printed = capsys.readouterr().out
    assert "cheapest within max_lsb <= 8, flip_mean <= 0.02: " + rows[best]["summary"] in printed
    with open(tmp_path / "out" / "points.csv", newline="") as file:
        table = list(csv.DictReader(file))
    assert [float(line["flip_mean"]) for line in table] == [r["flip_mean"] for r in results]


def test_the_cache_keys_include_the_scenes(tmp_path, capsys):
    assert _run(tmp_path) == 0
    capsys.readouterr()
    assert _run(tmp_path, "--scene-size", "40") == 0
    assert "5 measured, 0 from the cache" in capsys.readouterr().out
    assert _run(tmp_path, "--scene-size", "40") == 0
    assert "0 measured, 5 from the cache" in capsys.readouterr().out


@pytest.mark.parametrize("extra, message", [
    (["--design", "lobe", "--max-flip", "0.1"], "--max-flip needs the FLIP metric"),
    (["--no-flip", "--max-flip", "0.1"], "--max-flip needs the FLIP metric"),
    (["--scenes", "sphere,teapot"], "--scenes must name some of"),
    (["--scene-size", "4"], "--scene-size must be an int in [8, 4096]"),
    (["--max-flip", "nan"], "--max-flip must be a finite number >= 0"),
])
def test_bad_flip_input_exits_2(tmp_path, capsys, extra, message):
    assert main([*TINY, "--no-cache", "-o", str(tmp_path / "out"), *extra]) == 2
    assert message in capsys.readouterr().err
