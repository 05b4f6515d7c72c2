"""The error-vs-bit-width sweep: its points, grids and their independence of the jobs."""


import numpy as np
import pytest

from fxshade.model.energy import reflectance
from fxshade.model.metrics import approximation_error, quantization_error
from fxshade.sim.reports.report import ReportPlan
from fxshade.sim.reports.sweep import (SWEEP_EXPONENTS, SweepPoint, axis_points, grid_points,
                               sweep_point)


def test_sweep_point_agrees_with_the_model():
    point = SweepPoint(10, 14, "truncate")
    row = sweep_point(point)
    config = point.config()
    quant = quantization_error(config, budget=1 << 23)
    assert (row["max_ulp"], row["mean_ulp"], row["quant_exhaustive"]) == (
        quant.max_ulp, quant.mean_ulp, True)
    approx = approximation_error("unit", config, max_cos_codes=1 << 14,
                                 n_codes=config.n.quantize(np.array(SWEEP_EXPONENTS, float)))
    assert row["max_rel_core50"] == approx.max_rel_core50
    fixed = reflectance("fixed", float(row["energy_worst_n"]), 0.0, config=config)
    exact = reflectance("corrected", float(row["energy_worst_n"]), 0.0)
    assert row["energy_max_deviation"] == pytest.approx(abs(fixed - exact), rel=1e-12)


def test_sweep_points():
    points = axis_points()
    assert len(points) == len(set(points)) == 2 * (17 + 23) - 2
    assert {p.cos_frac for p in points} == set(range(8, 25))
    assert {p.internal_frac for p in points} == set(range(10, 33))
    assert len(grid_points()) == 782
    with pytest.raises(ValueError, match="cos_frac must lie in"):
        SweepPoint(7, 20)
    with pytest.raises(ValueError, match="internal_frac must lie in"):
        SweepPoint(16, 33)
    with pytest.raises(ValueError, match="rounding must be one of"):
        SweepPoint(16, 20, "floor")


def test_grid_plan_and_heatmap(tmp_path):
    plan = ReportPlan(quick=True, grid=True)
    points = plan.sweep_points()
    assert len(points) == 5 * 5 * 2
    assert len(ReportPlan(grid=True).sweep_points()) == 782
    from fxshade.sim.reports.figures import save_png, sweep_grid_figure
    rows = [{"cos_frac": p.cos_frac, "internal_frac": p.internal_frac, "rounding": p.rounding,
             "max_ulp": 2.0 ** (20 - p.internal_frac), "faithful": p.internal_frac > 20,
             "energy_max_deviation": 2.0 ** -p.cos_frac} for p in points]
    image = save_png(sweep_grid_figure(rows), str(tmp_path / "sweep_grid.png"))
    assert image.startswith(b"\x89PNG") and (tmp_path / "sweep_grid.png").read_bytes() == image
    assert save_png(sweep_grid_figure(rows), str(tmp_path / "again.png")) == image


def test_sweep_rows_do_not_depend_on_jobs():
    from fxshade.sim.reports.sweep import run_sweep
    points = [SweepPoint(8, 10, "truncate"), SweepPoint(9, 11, "nearest"),
              SweepPoint(8, 12, "nearest")]
    assert run_sweep(points, progress=False, jobs=1) == run_sweep(points, progress=False,
                                                                  jobs=2)
