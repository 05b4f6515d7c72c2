"""The report's figures: every axis says what it measures and in what unit, absolute and
relative quantities sit on separate axes, heatmaps side by side share one colour scale."""

import numpy as np
import pytest

from fxshade.model import DatapathConfig
from fxshade.sim.reports import figures
from fxshade.sim.reports.opcost import cost_model_words, operation_costs
from fxshade.sim.reports.report import _lobe_rows
from fxshade.model import OPERATION_COUNTS

UNITS = ("(output ulp)", "(absolute", "(%)", "(1 at the peak)", "(output LSB",
         "fraction of the incident energy", "(count)")


def _sweep_rows():
    rows = []
    for rounding in ("truncate", "nearest"):
        for cos in (8, 12, 16):
            for internal in (10, 16, 22):
                scale = 2.0 ** (-min(cos, internal)) * (2 if rounding == "truncate" else 1)
                rows.append({"cos_frac": cos, "internal_frac": internal, "rounding": rounding,
                             "max_ulp": 1e4 * scale, "mean_ulp": 1e2 * scale,
                             "faithful": 1e4 * scale < 1, "energy_max_deviation": scale,
                             "max_rel_core50": 0.2, "max_rel_core10": 3.0})
    return rows


def _labelled(ax):
    return any(unit in ax.get_ylabel() for unit in UNITS)


def test_sweep_figure_splits_absolute_and_relative():
    fig = figures.sweep_figure(_sweep_rows(), 12, 16)
    axes = np.array(fig.axes).reshape(3, 2)
    for ax in axes.flat:
        assert _labelled(ax), ax.get_ylabel()
    for column in range(2):
        ulp, energy, relative = axes[:, column]
        assert "ulp" in ulp.get_ylabel() and "absolute" in energy.get_ylabel()
        assert relative.get_ylabel().endswith("(%)")
        # Each axis holds one kind of quantity: the relative curves are in percent.
        assert all(max(line.get_ydata()) == pytest.approx(300.0)
                   or max(line.get_ydata()) == pytest.approx(20.0)
                   for line in relative.get_lines())
        assert all("rel" not in line.get_label() for line in energy.get_lines())


def test_sweep_grid_heatmaps_share_one_scale_per_row():
    fig = figures.sweep_grid_figure(_sweep_rows())
    heatmaps = [ax for ax in fig.axes if ax.images]
    assert len(heatmaps) == 4
    for row in (heatmaps[:2], heatmaps[2:]):
        norms = [ax.images[0].norm for ax in row]
        assert norms[0] is norms[1]
        values = np.concatenate([ax.images[0].get_array().compressed() for ax in row])
        assert norms[0].vmin == pytest.approx(values.min())
        assert norms[0].vmax == pytest.approx(values.max())
    assert "shared" in fig._suptitle.get_text()
    colourbars = [ax for ax in fig.axes if not ax.images and ax.get_ylabel()]
    assert len(colourbars) == 2 and all(_labelled(ax) for ax in colourbars)


def test_lobes_figure_rounding_row_is_the_datapath_alone():
    config = DatapathConfig()
    fig = figures.lobes_figure(_lobe_rows(config), config.out.fmt.lsb)
    assert all(_labelled(ax) for ax in fig.axes)
    rounding_axes = fig.axes[6:]
    assert all("LSB, 2^-16" in ax.get_ylabel() for ax in rounding_axes)
    # Against the float seed at the same cos code the unit is within its 0.59 ulp bound
    # (the quantization table), while against the seed at the unrounded cos the error of the
    # input's rounding, amplified by the lobe, reaches hundreds of LSBs at n = 512.
    for ax in rounding_axes:
        assert np.abs(ax.get_lines()[0].get_ydata()).max() < 0.6


def test_energy_and_opcount_figures_label_every_axis():
    rows = [{"lobe": lobe, "n": n, "incidence_deg": t, "R": 0.9}
            for lobe in ("raw", "seed", "blinn", "blinn-exact", "corrected", "fixed")
            for n in (1.0, 18.0, 1000.0) for t in (0.0, 45.0)]
    assert all(_labelled(ax) for ax in figures.energy_figure(rows).axes)
    costs = operation_costs("ecp5", 18)
    words = cost_model_words(costs, "ecp5", 18)
    table = [{"formula": name, **count.to_dict()} for name, count in OPERATION_COUNTS.items()]
    fig = figures.opcount_figure(table, costs, words)
    luts, dsps = fig.axes
    assert _labelled(luts) and _labelled(dsps)
    order = [label.get_text() for label in luts.get_xticklabels()]
    assert order == [label.get_text() for label in dsps.get_xticklabels()]
    # Ordered by LUT sites: the division and the transcendentals come last, not first.
    assert order[-2:] == ["blinn-pow", "schlick"] and order.index("seed") < order.index("schlick")
    assert words in [text.get_text() for text in fig.texts]


def test_render_heatmaps_share_one_scale_across_figures():
    config = DatapathConfig()
    views = figures.render_errors(config, 16, (8, 512))
    error_max = max(float(errors[lobe].max()) for entries in views.values()
                    for *_, errors in entries for lobe in errors)
    norms = []
    for n in (8, 512):
        fig = figures.render_figure(n, views[n], error_max)
        heatmaps = [ax.images[0] for ax in fig.axes if ax.images
                    and ax.images[0].get_cmap().name.startswith("magma")]
        assert len(heatmaps) == 4
        norms += [(image.norm.vmin, image.norm.vmax) for image in heatmaps]
        assert "share one log colour scale" in fig._suptitle.get_text()
    assert set(norms) == {(figures.RENDER_ERROR_FLOOR, error_max)}
