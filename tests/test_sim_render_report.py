import os

from fxshade.model.lighting import LightingConfig
from fxshade.sim.reports.scenes import SCENE_COLUMNS, SCENE_FIGURES, scenes_section


def test_scenes_section_writes_figures_and_rows(tmp_path):
    config = LightingConfig(colour_bits=6)
    fragment, rows = scenes_section(tmp_path, config, scenes=("torus",), size=24)
    assert sorted(os.listdir(tmp_path)) == sorted(f"scenes_torus_{name}"
                                                  for name in SCENE_FIGURES)
    assert [row["against"] for row in rows] == ["seed formula", "Blinn-Phong"]
    assert all(set(row) == set(SCENE_COLUMNS) for row in rows)
    assert rows[0]["max_lsb"] < rows[1]["max_lsb"]
    assert fragment.startswith("<h2>Rendered scenes</h2>") and \
        fragment.count("data:image/png;base64,") == len(SCENE_FIGURES)
    assert "6-bit colour" in fragment
