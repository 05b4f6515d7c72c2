import csv
import json
import os
import re

import numpy as np
import pytest

from fxshade.model import DatapathConfig
from fxshade.model.energy import LOBES, reflectance
from fxshade.model.metrics import approximation_error, quantization_error
from fxshade.sim.cli import main
from fxshade.sim.reports.report import ReportPlan, build_report, output_files
from fxshade.sim.reports.scenes import SCENE_FIGURES
from fxshade.sim.reports.sweep import (SWEEP_EXPONENTS, SweepPoint, sweep_point)


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    tables = build_report(str(out), plan=ReportPlan(quick=True), progress=False)
    return out, tables


def test_quick_report_files(quick_report):
    out, tables = quick_report
    for name in ("report.html", "tables.json", "config.json", "sweep.csv", "energy.csv",
                 "approximation.csv", "lobes.csv", "opcounts.csv", "renders.csv",
                 "scenes.csv"):
        assert (out / name).stat().st_size > 0
    assert DatapathConfig.load(out / "config.json") == DatapathConfig()
    pngs = sorted(os.listdir(out / "plots"))
    scenes = [f"scenes_{scene}_{figure}" for scene in ("sphere", "torus", "terrain")
              for figure in SCENE_FIGURES]
    assert pngs == sorted(["sweep.png", "lobes.png", "energy.png", "opcounts.png",
                           "render_n8.png", "render_n64.png", "render_n512.png", *scenes])
    assert sorted(os.path.basename(path) for path in output_files(str(out), ReportPlan(
        quick=True)) if "/plots/" in path.replace(os.sep, "/")) == pngs
    assert {row["scene"] for row in tables["scenes"]} == {"sphere", "torus", "terrain"}
    page = (out / "report.html").read_text(encoding="utf-8")
    # Self-contained: every image is embedded, nothing is fetched; no absolute paths.
    sources = re.findall(r'src="([^"]*)"', page)
    assert len(sources) == len(pngs) and all(s.startswith("data:image/png;base64,")
                                             for s in sources)
    assert "http" not in page and str(out) not in page
    for png in pngs:
        assert b"Software" not in (out / "plots" / png).read_bytes()[:4096]


def test_quick_report_tables_agree_with_the_model(quick_report):
    out, tables = quick_report
    data = json.loads((out / "tables.json").read_text(encoding="utf-8"))
    assert data["quantization"] == quantization_error(DatapathConfig()).to_dict()
    rows = [r for r in data["energy"] if r["incidence_deg"] in (0.0, 60.0)
            and r["n"] in (1.0, 18.0, 1000.0)]
    assert {r["lobe"] for r in rows} == set(LOBES)
    for r in rows:
        assert r["R"] == pytest.approx(float(reflectance(r["lobe"], r["n"], r["incidence_deg"])),
                                       abs=1e-12)
    findings = data["energy_findings"]
    assert not findings["seed_claim"]["holds"] and findings["raw_claim"]["holds"]
    assert findings["corrected"]["max_R"] <= 1.0
    with open(out / "sweep.csv", newline="", encoding="utf-8") as file:
        sweep = list(csv.DictReader(file))
    assert len(sweep) == len(data["sweep"]) == len(ReportPlan(quick=True).sweep_points())
    first = data["sweep"][0]
    point = SweepPoint(first["cos_frac"], first["internal_frac"], first["rounding"])
    assert sweep_point(point) == first
    assert float(sweep[0]["max_ulp"]) == first["max_ulp"]
    seed_row = next(r for r in data["approximation"] if r["lobe"] == "seed"
                    and r["n_range"].startswith("16"))
    config = DatapathConfig()
    n_codes = config.n.quantize(np.array([n for n in SWEEP_EXPONENTS if n >= 16], float))
    assert seed_row["max_abs"] == approximation_error(
        "seed", config, n_codes=n_codes, max_cos_codes=1 << 12).max_abs


def test_report_plots_are_deterministic(tmp_path, quick_report):
    out, tables = quick_report
    from fxshade.sim.reports.figures import energy_figure, opcount_figure, png_bytes
    from fxshade.sim.reports.opcost import operation_costs
    model = tables["opcost_model"]
    first = png_bytes(opcount_figure(tables["opcounts"], operation_costs(model["target"],
                                                                         model["width"]),
                                     model["words"]))
    assert first == (out / "plots" / "opcounts.png").read_bytes()
    again = png_bytes(energy_figure(tables["energy"]))
    assert again == (out / "plots" / "energy.png").read_bytes()


def test_quick_report_page_states_the_configuration_in_words(quick_report):
    out, tables = quick_report
    page = (out / "report.html").read_text(encoding="utf-8")
    summary = DatapathConfig().summary()
    assert f"<b>Configuration:</b> {summary}.</p>" in page
    # The full JSON is folded away, not a line of its own.
    details = page[page.index("<details>"):page.index("</details>")]
    assert '"frac_bits": 16' in details and len(summary) < 120
    assert tables["config_summary"] == summary
    assert "Configuration (JSON)" not in page
    # The operation counts carry their cost; Schlick's division makes it the costliest in
    # LUT sites of the division-free lobes and Schlick.
    costs = {row["formula"]: row for row in tables["opcounts"]}
    assert costs["seed"]["luts"] == 54 and costs["seed"]["dsps"] == 5
    assert costs["schlick"]["luts"] > 10 * costs["seed"]["luts"]
    assert tables["opcost_model"]["words"] in page.replace("&#x27;", "'")



def test_energy_command_json(capsys):
    assert main(["energy", "--n", "1,18", "--incidence", "0,45", "--json"]) == 0
    records = json.loads(capsys.readouterr().out)
    assert len(records) == 2 * 2 * len(LOBES)
    assert set(records[0]) == {"n", "incidence_deg", "lobe", "R"}
    for r in records:
        assert r["R"] == pytest.approx(float(reflectance(r["lobe"], r["n"],
                                                         r["incidence_deg"])), abs=1e-12)


def test_energy_command_table_and_errors(capsys):
    assert main(["energy", "--n", "18", "--incidence", "0"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["n", "incidence", *LOBES]
    assert float(lines[1].split()[3]) == pytest.approx(1.0016, abs=1e-4)  # seed, n = 18
    assert main(["energy", "--n", "0.5"]) == 2
    assert "--n values must lie in [1, 1000]" in capsys.readouterr().err
    assert main(["energy", "--incidence", "90"]) == 2
    assert main(["energy", "--n", "1.5"]) == 2


def test_report_refuses_a_configuration_without_the_exponents(tmp_path):
    with pytest.raises(ValueError, match="run-time n holding the integers 1 to 1000"):
        build_report(str(tmp_path), plan=ReportPlan(quick=True),
                     config=DatapathConfig.from_widths(n_bits=8), progress=False)
    assert main(["report", "--quick", "-o", str(tmp_path), "--n-const", "5"]) == 2


