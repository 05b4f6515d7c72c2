import json
from pathlib import Path

import pytest

from fxshade.sim.cli import main

DATA = Path(__file__).parent / "data"


def test_render_writes_the_outputs_deterministically(tmp_path, capsys):
    runs = []
    for name in ("a", "b"):
        out = tmp_path / name
        assert main(["render", "--scene", "sphere", "--size", "24", "--out", str(out),
                     "--colour-bits", "6", "--n", "32"]) == 0
        runs.append({p.name: p.read_bytes() for p in sorted(out.iterdir())})
    assert runs[0] == runs[1]
    assert {"unit.png", "seed.png", "blinn_phong.png", "metrics.json"} <= set(runs[0])
    metrics = json.loads(runs[0]["metrics.json"])
    assert metrics["size"] == 24 and metrics["config"]["colour_bits"] == 6
    assert metrics["lighting"]["material"]["n"] == 32
    assert set(metrics["unit_vs_seed"]) == {"flip_mean", "flip_p50", "flip_p95", "flip_p99",
                                            "psnr", "max_lsb", "mean_lsb"}
    out = capsys.readouterr().out
    assert "(c) unit vs (b) seed" in out and "banding in the highlight" in out


def test_render_scene_file_with_an_obj_and_two_lights(tmp_path, capsys):
    scene = tmp_path / "scene.json"
    obj = (DATA / "render_octahedron.obj").read_text()
    (tmp_path / "mesh.obj").write_text(obj)
    scene.write_text(json.dumps({"geometry": "mesh.obj",
                                 "lights": [{"direction": [0, 0, 1]},
                                            {"direction": [1, 1, 1], "colour": [1, 0, 0]}]}))
    assert main(["render", "--scene", str(scene), "--size", "16", "--out",
                 str(tmp_path / "o")]) == 0
    metrics = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert metrics["config"]["lights"] == 2 and metrics["scene"] == "mesh"


@pytest.mark.parametrize("flags, message", [
    (["--size", "4"], r"--size must be an int in \[8, 4096\], not 4"),
    (["--scene", "cube"], "--scene must be one of sphere, torus, terrain"),
    (["--light", "1,2"], "--light '1,2': direction must be a list of 3 numbers"),
    (["--kd", "0.5,2,0"], r"kd must lie in \[0, 1\] per channel"),
    (["--rtl", "--size", "128"], "--rtl simulates images of at most 64 x 64 pixels"),
    (["--n", "500"], r"n \(500\) exceeds the configuration's n_max \(128\)"),
    (["--lights", "1", "--light", "0,0,1", "--light", "1,0,1"],
     "the scene has 2 lights and the configuration 1"),
    (["--scene", str(DATA / "render_bad.obj")], None),
])
def test_render_bad_flags_exit_2_with_one_line(tmp_path, capsys, flags, message):
    if message is None:
        bad = tmp_path / "bad.obj"
        bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n")
        flags, message = ["--scene", str(bad)], "bad.obj line 4: the vertex index 7"
    assert main(["render", "--out", str(tmp_path / "o"), *flags]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("fxshade render: error: ")
    assert __import__("re").search(message, err)
    assert not (tmp_path / "o").exists()


def test_render_out_must_be_a_folder(tmp_path, capsys):
    path = tmp_path / "file"
    path.write_text("x")
    assert main(["render", "--size", "8", "--out", str(path)]) == 2
    assert "--out must name a folder" in capsys.readouterr().err
