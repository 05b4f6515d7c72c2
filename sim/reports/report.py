"""The report: error, energy and error-vs-bit-width of a configuration, as one offline HTML
page with its data (CSV, JSON) and plots (PNG).

:func:`build_report` computes every table (:func:`compute_tables`), writes the data files and
plots, and embeds the plots in ``report.html`` as base64, so that the page opens without
network or sibling files. Outputs are deterministic: no timestamps, no absolute paths, PNGs
saved without a ``Software`` tag, JSON with sorted keys, floats written by ``repr``.
"""

import base64
import csv
import html
import io
import json
import math
import os
from dataclasses import dataclass

import numpy as np

from fxshade.model import OPERATION_COUNTS, DatapathConfig, blinn, evaluate, schlick, seed
from fxshade.model.energy import LOBES, energy_findings, quadrature_error, reflectance
from fxshade.model.metrics import APPROXIMATIONS, approximation_error, quantization_error
from fxshade.model.errors import ToolError
from fxshade.sim.files import atomic_write, check_output_folder, make_folders
from fxshade.sim.progress import progress_bar
from fxshade.sim.reports import render
from fxshade.sim.reports.sweep import (COS_FRAC_RANGE, ENERGY_EXPONENTS, ENERGY_INCIDENCES,
                    INTERNAL_FRAC_RANGE, SWEEP_EXPONENTS, axis_points, grid_points,
                    run_sweep)

__all__ = ["ReportPlan", "compute_tables", "build_report", "RENDER_EXPONENTS"]


RENDER_EXPONENTS = (8, 64, 512)
_LOBE_EXPONENTS = (8, 64, 512)
_ENERGY_INCIDENCES = (0.0, 30.0, 60.0, 85.0)
_PNG_METADATA = {"Software": None}


@dataclass(frozen=True)
class ReportPlan:
    """How much work the report does.

    ``quick`` runs a reduced sweep (a few widths per axis), fewer exponents and smaller
    images; the default runs the two full sweep axes (cos bits 8 to 24 at 24 internal bits,
    internal bits 10 to 32 at 16 cos bits, both roundings). ``grid`` sweeps every
    combination of the axes' widths instead (782 points for the full axes: many minutes).
    """
    quick: bool = False
    grid: bool = False

    def axes(self):
        """The widths of each axis and where the other axis is held: ``(cos, internal,
        cos held, internal held)``."""
        if self.quick:
            return (8, 10, 12, 14, 16), (10, 13, 16, 19, 22), 12, 22
        return COS_FRAC_RANGE, INTERNAL_FRAC_RANGE, 16, 24

    def sweep_points(self):
        cos_fracs, internal_fracs, cos_held, internal_held = self.axes()
        if self.grid:
            return grid_points(cos_fracs, internal_fracs)
        return axis_points(cos_fracs, internal_fracs, fixed_cos_frac=cos_held,
                           fixed_internal=internal_held)

    def metric_exponents(self):
        """Exponents of the approximation tables: 1 to 100, then every fifth to 1000."""
        if self.quick:
            return np.array(SWEEP_EXPONENTS, dtype=np.float64)
        return np.concatenate([np.arange(1.0, 101.0), np.arange(105.0, 1001.0, 5.0)])

    def metric_cos_codes(self):
        return 1 << 12 if self.quick else 1 << 14

    def energy_exponents(self):
        if self.quick:
            return np.array(sorted(set(range(1, 33)) | {48, 64, 96, 128, 256, 512, 1000}),
                            dtype=np.float64)
        return np.arange(1.0, 1001.0)

    def energy_table_exponents(self):
        """Exponents of the R(n) table and curves: 1 to 40, then log-spaced to 1000."""
        if self.quick:
            return self.energy_exponents()
        spaced = np.round(np.geomspace(40.0, 1000.0, 41))
        return np.unique(np.concatenate([np.arange(1.0, 41.0), spaced]))

    def energy_incidences(self):
        return np.arange(0.0, 85.1, 15.0 if self.quick else 5.0)

    def image_size(self):
        return 96 if self.quick else 192


def _approximation_rows(config, n_values, cos_codes):
    rows = []
    for low in (1.0, 16.0):
        n_codes = config.n.quantize(n_values[n_values >= low])
        for lobe in APPROXIMATIONS:
            result = approximation_error(lobe, config, n_codes=n_codes, max_cos_codes=cos_codes)
            rows.append({"n_range": f"{low:g}-{n_values.max():g}", **result.to_dict()})
    return rows


def _energy_rows(n, incidence, config):
    rows = []
    for lobe in LOBES:
        r = reflectance(lobe, n, incidence, config=config, norm="corrected")
        rows += [{"lobe": lobe, "n": float(nv), "incidence_deg": float(tv), "R": float(r[i, j])}
                 for i, nv in enumerate(n) for j, tv in enumerate(incidence)]
    return rows


def _convergence_rows():
    n = np.array([1.0, 4.0, 18.0, 100.0, 1000.0])
    incidence = np.array([0.0, 45.0, 85.0])
    rows = []
    for lobe in ("raw", "blinn-exact"):
        for nodes in (8, 16, 32, 64):
            err = quadrature_error(lobe, n, incidence, nodes=nodes)
            rows.append({"lobe": lobe, "nodes": nodes, "max_change_on_doubling": float(err.max())})
    return rows


def _lobe_rows(config):
    rows = []
    for n in _LOBE_EXPONENTS:
        end = min(90.0, 1.3 * np.degrees(np.arccos(max(-1.0, 1.0 - 16.0 / n))))
        angle = np.linspace(0.0, end, 241)
        c = np.cos(np.radians(angle))
        unit = config.out.fmt.to_float(evaluate(config.cos.quantize(c), config.n.quantize(n),
                                                config))
        values = {"blinn": blinn(c, n), "seed": seed(c, n), "schlick": schlick(c, n),
                  "unit": unit}
        rows += [{"n": n, "angle_deg": float(a), **{k: float(v[i]) for k, v in values.items()}}
                 for i, a in enumerate(angle)]
    return rows


def compute_tables(plan=ReportPlan(), config=None, progress=True, jobs=None, *, bar=None):
    """Every number of the report, as JSON-ready tables; the sweep's points run on ``jobs``
    worker processes (default: the machine's cores; the tables do not depend on it).

    ``progress`` shows the stages and the sweep's points on stderr
    (:func:`~fxshade.sim.progress.progress_bar`); ``bar``, a bar of the caller's with four
    steps left, takes the stages instead of a bar of their own.

    Returns
    -------
    dict
        ``config``, ``quantization``, ``approximation``, ``energy_findings``, ``energy``,
        ``quadrature``, ``lobes``, ``sweep`` and ``opcounts``.
    """
    config = DatapathConfig() if config is None else config
    if config.n_const is not None or config.n.max_value < 1000:
        raise ValueError(f"the report needs a run-time n holding the integers 1 to 1000; the "
                         f"configuration has n format {config.n} (up to {config.n.max_value:g})"
                         + (f" and n_const = {config.n_const}" if config.n_const is not None
                            else ""))
    own = bar is None
    if own:
        bar = progress_bar(4, "fxshade report", unit="stage", enabled=progress)
    try:
        bar.set_postfix_str("error")
        tables = {"config": config.to_dict(), "quick": plan.quick, "grid": plan.grid}
        tables["quantization"] = quantization_error(config).to_dict()
        tables["approximation"] = _approximation_rows(config, plan.metric_exponents(),
                                                      plan.metric_cos_codes())
        bar.update()
        bar.set_postfix_str("energy")
        tables["energy_findings"] = energy_findings(plan.energy_exponents(),
                                                    plan.energy_incidences())
        tables["energy"] = _energy_rows(plan.energy_table_exponents(), _ENERGY_INCIDENCES,
                                        config)
        tables["quadrature"] = _convergence_rows()
        bar.update()
        bar.set_postfix_str("lobes")
        tables["lobes"] = _lobe_rows(config)
        tables["opcounts"] = [{"formula": name, **count.to_dict()}
                              for name, count in OPERATION_COUNTS.items()]
        bar.update()
        bar.set_postfix_str("sweep")
        tables["sweep"] = run_sweep(plan.sweep_points(), progress=progress, jobs=jobs)
        bar.update()
    finally:
        if own:
            bar.close()
    return tables


# Writing.

def _write_csv(path, rows):
    if not rows:
        return

    def write(file):
        writer = csv.DictWriter(file, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: repr(v) if isinstance(v, float) else v for k, v in row.items()})
    atomic_write(path, write, encoding="utf-8")


def _write_json(path, data):
    atomic_write(path, lambda file: file.write(json.dumps(data, indent=1, sort_keys=True)
                                               + "\n"), encoding="utf-8")


def pyplot():
    """``matplotlib.pyplot`` with the Agg backend, or a ToolError naming the package."""
    try:
        import matplotlib
    except ImportError:
        raise ToolError("matplotlib", "is not installed; the plots need it "
                        "(pip install matplotlib)") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _figure(width=7.5, height=4.2):
    # Margins are set by hand: tight_layout on log axes costs seconds per figure.
    plt = pyplot()
    plt.rcParams.update({"font.size": 9, "svg.hashsalt": "fxshade"})
    return plt.figure(figsize=(width, height), dpi=90)


def _save(fig, path):
    import matplotlib.pyplot as plt
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", metadata=_PNG_METADATA)
    plt.close(fig)
    data = buffer.getvalue()
    atomic_write(path, lambda file: file.write(data), binary=True)
    return data


def _plot_sweep(rows, plots, cos_fixed, int_fixed):
    images = {}
    fig = _figure(10, 7.5)
    axes = fig.subplots(2, 2)
    for rounding, color in (("truncate", "C0"), ("nearest", "C2")):
        along_cos = sorted((r for r in rows if r["internal_frac"] == int_fixed
                            and r["rounding"] == rounding), key=lambda r: r["cos_frac"])
        along_int = sorted((r for r in rows if r["cos_frac"] == cos_fixed
                            and r["rounding"] == rounding), key=lambda r: r["internal_frac"])
        for column, (series, key) in enumerate(((along_cos, "cos_frac"),
                                                (along_int, "internal_frac"))):
            x = [r[key] for r in series]
            top, bottom = axes[0, column], axes[1, column]
            top.semilogy(x, [r["max_ulp"] for r in series], "o-", color=color, ms=3,
                         label=f"max ulp, {rounding}")
            top.semilogy(x, [max(r["mean_ulp"], 1e-6) for r in series], "s--", color=color,
                         ms=3, label=f"mean ulp, {rounding}")
            bottom.semilogy(x, [max(r["energy_max_deviation"], 1e-12) for r in series], "o-",
                            color=color, ms=3, label=f"max |R_fixed - R|, {rounding}")
            bottom.semilogy(x, [r["max_rel_core50"] for r in series], "^:", color=color,
                            ms=3, label=f"max rel. error vs cos^n (core 0.5), {rounding}")
    axes[0, 0].set_title(f"quantization vs cos fraction bits (internal {int_fixed})")
    axes[0, 1].set_title(f"quantization vs internal fraction bits (cos {cos_fixed})")
    axes[1, 0].set_title("energy deviation and approximation vs cos bits")
    axes[1, 1].set_title("energy deviation and approximation vs internal bits")
    for ax in axes.flat:
        ax.axhline(1.0, color="grey", lw=0.6, ls=":")
        ax.grid(True, which="both", lw=0.3)
        ax.legend(fontsize=7)
    axes[1, 0].set_xlabel("cos fraction bits")
    axes[1, 1].set_xlabel("internal (squaring) fraction bits")
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.07, top=0.95, hspace=0.3, wspace=0.2)
    images["sweep.png"] = _save(fig, os.path.join(plots, "sweep.png"))
    return images


def _plot_sweep_grid(rows, plots):
    """Heatmaps over the whole grid of the largest quantization error and of the largest
    energy deviation, one column per rounding."""
    cos_fracs = sorted({r["cos_frac"] for r in rows})
    internal_fracs = sorted({r["internal_frac"] for r in rows})

    def edges(values):
        step = (values[-1] - values[0]) / (len(values) - 1) if len(values) > 1 else 1
        return values[0] - step / 2, values[-1] + step / 2

    fig = _figure(10, 8)
    axes = fig.subplots(2, 2)
    for column, rounding in enumerate(("truncate", "nearest")):
        for row, (key, label) in enumerate((("max_ulp", "log10 max ulp"),
                                            ("energy_max_deviation",
                                             "log10 max |R_fixed - R|"))):
            ax = axes[row, column]
            grid = np.full((len(cos_fracs), len(internal_fracs)), np.nan)
            for r in rows:
                if r["rounding"] == rounding:
                    grid[cos_fracs.index(r["cos_frac"]),
                         internal_fracs.index(r["internal_frac"])] = np.log10(
                             max(r[key], 1e-12))
            im = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis",
                           extent=(*edges(internal_fracs), *edges(cos_fracs)))
            faithful = [(r["internal_frac"], r["cos_frac"]) for r in rows
                        if r["rounding"] == rounding and r["faithful"]]
            if row == 0 and faithful:
                ax.plot(*zip(*faithful), "w.", ms=3, label="faithful (< 1 ulp)")
                ax.legend(fontsize=7, loc="upper left")
            fig.colorbar(im, ax=ax, label=label)
            ax.set_title(f"{label}, {rounding}")
            ax.set_xlabel("internal (squaring) fraction bits")
            ax.set_ylabel("cos fraction bits")
    fig.subplots_adjust(left=0.07, right=0.97, bottom=0.07, top=0.95, hspace=0.3,
                        wspace=0.25)
    return {"sweep_grid.png": _save(fig, os.path.join(plots, "sweep_grid.png"))}


def _plot_lobes(rows, plots):
    fig = _figure(10, 8.5)
    axes = fig.subplots(3, len(_LOBE_EXPONENTS))
    for j, n in enumerate(_LOBE_EXPONENTS):
        sel = [r for r in rows if r["n"] == n]
        angle = [r["angle_deg"] for r in sel]
        for lobe, style in (("blinn", "k-"), ("seed", "b--"), ("schlick", "r-."),
                            ("unit", "g:")):
            axes[0, j].plot(angle, [r[lobe] for r in sel], style, lw=1.2, label=lobe)
        for lobe, style in (("seed", "b--"), ("schlick", "r-."), ("unit", "g:")):
            axes[1, j].plot(angle, [r[lobe] - r["blinn"] for r in sel], style, lw=1.0,
                            label=f"{lobe} - blinn")
        axes[2, j].plot(angle, [r["unit"] - r["seed"] for r in sel], "g-", lw=0.8,
                        label="unit - seed (quantization)")
        axes[0, j].set_title(f"lobe, n = {n}")
        axes[1, j].set_title(f"error against cos^n, n = {n}")
        axes[2, j].set_title(f"unit against the float seed, n = {n}")
        axes[2, j].set_xlabel("angle between N and H (degrees)")
        for ax in axes[:, j]:
            ax.grid(True, lw=0.3)
            ax.legend(fontsize=7)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.06, top=0.96, hspace=0.35, wspace=0.25)
    return {"lobes.png": _save(fig, os.path.join(plots, "lobes.png"))}


def _plot_energy(rows, findings, plots):
    fig = _figure(10, 4.2)
    axes = fig.subplots(1, 2)
    for lobe, style in (("raw", "k:"), ("seed", "b-"), ("blinn", "r--"),
                        ("blinn-exact", "m-."), ("corrected", "g-"), ("fixed", "c:")):
        sel = [r for r in rows if r["lobe"] == lobe and r["incidence_deg"] == 0.0]
        axes[0].semilogx([r["n"] for r in sel], [r["R"] for r in sel], style, lw=1.2,
                         label=lobe)
    axes[0].axhline(1.0, color="grey", lw=0.8)
    axes[0].set_ylim(0.8, 1.1)
    axes[0].set_title("R(n) at normal incidence (raw: mostly off scale)")
    axes[0].set_xlabel("n")
    n_pick = sorted({r["n"] for r in rows})
    for n, style in ((n_pick[0], "-"), (min(n_pick, key=lambda v: abs(v - 18)), "--"),
                     (n_pick[-1], ":")):
        for lobe, color in (("seed", "b"), ("corrected", "g"), ("blinn-exact", "m")):
            sel = [r for r in rows if r["lobe"] == lobe and r["n"] == n]
            axes[1].plot([r["incidence_deg"] for r in sel], [r["R"] for r in sel],
                         color + style, lw=1.0, label=f"{lobe}, n = {n:g}")
    axes[1].axhline(1.0, color="grey", lw=0.8)
    axes[1].set_title("R against incidence")
    axes[1].set_xlabel("theta_L (degrees)")
    for ax in axes:
        ax.grid(True, which="both", lw=0.3)
        ax.legend(fontsize=6)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.12, top=0.92, wspace=0.2)
    return {"energy.png": _save(fig, os.path.join(plots, "energy.png"))}


def _plot_opcounts(rows, plots):
    fig = _figure(8, 3.6)
    ax = fig.subplots()
    kinds = ("multiplications", "squarings", "additions", "shifts", "comparisons",
             "divisions", "transcendental")
    x = np.arange(len(rows))
    bottom = np.zeros(len(rows))
    for kind in kinds:
        values = np.array([r[kind] for r in rows], dtype=float)
        ax.bar(x, values, bottom=bottom, label=kind)
        bottom += values
    ax.set_xticks(x, [r["formula"] for r in rows], rotation=20, fontsize=7)
    ax.set_ylabel("operations per evaluation")
    ax.set_title("operation counts (divisions and transcendentals are the expensive ones)")
    ax.legend(fontsize=7)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.22, top=0.9)
    return {"opcounts.png": _save(fig, os.path.join(plots, "opcounts.png"))}


def _plot_renders(config, size, plots):
    images = {}
    stats = []
    for n in RENDER_EXPONENTS:
        fig = _figure(12, 5.2)
        axes = fig.subplots(2, 5)
        for row, (name, (normals, mask)) in enumerate(
                (("sphere", render.sphere_normals(size)),
                 ("close-up", render.closeup_normals(size, n)))):
            spec = {lobe: render.specular(normals, float(n), lobe, config)
                    for lobe in render.RENDER_LOBES}
            for col, lobe in enumerate(render.RENDER_LOBES):
                axes[row, col].imshow(render.shade(normals, mask, spec[lobe]), cmap="gray",
                                      vmin=0, vmax=1, interpolation="nearest")
                axes[row, col].set_title(f"{lobe}, {name}", fontsize=8)
            for col, lobe in ((3, "unit"), (4, "schlick")):
                err = np.where(mask, np.abs(spec[lobe] - spec["blinn"]), 0.0)
                im = axes[row, col].imshow(err, cmap="magma", interpolation="nearest")
                fig.colorbar(im, ax=axes[row, col], fraction=0.046)
                axes[row, col].set_title(f"|{lobe} - blinn|, {name}", fontsize=8)
                stats.append({"n": n, "view": name, "lobe": lobe,
                              "max_abs": float(err.max()),
                              "mean_abs": float(err[mask].mean())})
        for ax in axes.flat:
            ax.set_xticks([])
            ax.set_yticks([])
        fig.suptitle(f"specular exponent n = {n}")
        fig.subplots_adjust(left=0.01, right=0.95, bottom=0.02, top=0.88, hspace=0.2, wspace=0.35)
        name = f"render_n{n}.png"
        images[name] = _save(fig, os.path.join(plots, name))
    return images, stats


def _table(rows, columns, formats=None):
    formats = formats or {}
    head = "".join(f"<th>{html.escape(c)}</th>" for c in columns)
    body = []
    for row in rows:
        cells = []
        for c in columns:
            value = row.get(c)
            text = formats.get(c, "{:.6g}").format(value) if isinstance(value, float) else \
                str(value)
            cells.append(f"<td>{html.escape(text)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><tr>{head}</tr>{''.join(body)}</table>"


def _img(images, name):
    data = base64.b64encode(images[name]).decode("ascii")
    return f'<p><img alt="{name}" src="data:image/png;base64,{data}"></p>'


def _claims_html(f):
    raw, sd = f["raw_claim"], f["seed_claim"]
    ranges = lambda items: ", ".join(f"[{a:.3f}, {b:.3f}]" for a, b in items) or "none"
    c = f["corrected"]
    return f"""
<ul>
<li><b>Claim 1</b> ({html.escape(raw['claim'])}): <b>{'holds' if raw['holds'] else 'fails'}</b>.
R &gt; 1 for real n in {ranges(raw['n_above_1'])} at its peak incidence, so the range is wider
than [1, 17]; the largest R is {raw['max_R']:.4f} at n = {raw['n_max_R']:g}.</li>
<li><b>Claim 2</b> ({html.escape(sd['claim'])}): <b>{'holds' if sd['holds'] else 'fails'}</b>.
R &gt; 1 for n in {ranges(sd['n_above_1'])}; the largest R is {sd['max_R']:.6f}
(excess {sd['max_R'] - 1:.2e}) at n = {sd['n_max_R']:.3f}, incidence
{sd['incidence_max_R_deg']:g} degrees; at that n, R &gt; 1 only for incidence below
{sd['incidence_above_1_deg'] or 0:.2f} degrees. The lowest peak R is {sd['min_peak_R']:.4f}
(at n = {sd['n_min_peak_R']:g}).</li>
<li>The raw lobe's R peaks at incidence(s) {f['peak_incidence_deg']} degrees on the grid.</li>
<li>(a) Smallest B with A = 6: <b>{f['smallest_b_a6']['b']:.5f}</b> (binding at
n = {f['smallest_b_a6']['n_max_R']:.3f};
{math.ceil(f['smallest_b_a6']['b'] * 100) / 100:.2f} rounded up to the paper's two decimals).
</li>
<li>(b) Best (A, B), minimax fit (largest lowest-peak R subject to R &lt;= 1): A =
{f['best_ab']['a']:.4f}, B = {f['best_ab']['b']:.4f}, lowest peak R
{f['best_ab']['min_peak_R']:.4f}; with integer A (as an integer-n datapath needs): A =
{f['best_ab_integer']['a']:g}, B = {f['best_ab_integer']['b']:.5f}.</li>
<li>Offered as normalization <code>corrected</code>: (n + {c['a']:g}) / {c['b']:g}, largest R
{c['max_R']:.6f} (n = {c['n_max_R']:.3f}), lowest peak R {c['min_peak_R']:.4f}
(n = {c['n_min_peak_R']:g}).</li>
</ul>"""


_STYLE = """body{font-family:sans-serif;max-width:1200px;margin:auto;padding:1em;color:#222}
table{border-collapse:collapse;font-size:12px;margin:0.5em 0}
td,th{border:1px solid #bbb;padding:2px 6px;text-align:right}th{background:#eee}
img{max-width:100%}code{background:#f4f4f4}"""


def _html(tables, images, render_stats):
    q = tables["quantization"]
    f = tables["energy_findings"]
    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>fxshade report"
             f"</title><style>{_STYLE}</style></head><body>",
             "<h1>fxshade report</h1>",
             "<p>Configuration (JSON):</p><pre>"
             f"{html.escape(json.dumps(tables['config'], sort_keys=True))}</pre>",
             f"<p>Plan: {'quick' if tables['quick'] else 'full'}"
             f"{', whole grid' if tables['grid'] else ''}.</p>",
             "<h2>Error of the configuration</h2>",
             "<h3>Quantization against the exact seed function</h3>",
             _table([q], ["max_ulp", "mean_ulp", "faithful", "worst_cos_code", "worst_n_code",
                          "inputs", "evaluated", "exhaustive"]),
             "<p>Every input when <code>exhaustive</code> is true (the lit inputs evaluated, "
             "the rest equal to one of them or exactly 0).</p>",
             "<h3>Approximation against float Blinn cos^n</h3>",
             "<p>Exponents: the integers 1 to 100 and every fifth one to 1000 within the range "
             "shown (the quick plan: the sweep's exponents); cos: every code "
             "in [0, 1] or a jittered regular stride (<code>all_cos_codes</code>). RMS is "
             "uniform in c over [0, 1]. Relative errors inside the highlight core where "
             "cos^n &gt;= 0.5 and &gt;= 0.1. <code>unit</code> is the bit-accurate datapath; "
             "the others are float.</p>",
             _table(tables["approximation"], ["n_range", "lobe", "max_abs", "rms",
                                              "max_rel_core50", "max_rel_core10", "worst_n",
                                              "worst_cos", "inputs", "all_cos_codes"]),
             "<h3>Lobe shapes and their errors</h3>", _img(images, "lobes.png"),
             "<h2>Energy</h2>",
             "<p>R(n, theta_L) = integral of f(n, N.H) (N.V) over the hemisphere of V, by a "
             "quadrature over H exact in azimuth and Gauss-Legendre in N.H on pieces cut at "
             "the horizon and lobe scales. The fixed-point lobe (<code>fixed</code>: geometry "
             "cos rounded to the input format, bit-accurate unit, corrected factor) is "
             "integrated exactly as a staircase. Convergence (largest change when the nodes "
             "per piece double):</p>",
             _table(tables["quadrature"], ["lobe", "nodes", "max_change_on_doubling"],
                    {"max_change_on_doubling": "{:.2e}"}),
             "<p>For these H-based lobes (no Fresnel, masking or 1/(N.L)) the reflected lobe "
             "has N.V about cos(theta_L) and a Jacobian of about cos(theta_L), so R falls "
             "roughly as cos^2(theta_L) for narrow lobes and part of a broad lobe drops "
             "below the horizon: R &lt;= 1 binds near normal incidence, and the checks take "
             "the maximum over every incidence of the grid "
             f"({f['incidence_grid_deg'][0]:g} to {f['incidence_grid_deg'][-1]:g} degrees) "
             f"and n = {f['n_grid'][0]:g} to {f['n_grid'][1]:g} ({f['n_grid'][2]} values), "
             "refined over real n.</p>",
             _claims_html(f), _img(images, "energy.png"),
             "<h3>Claims at each incidence</h3>",
             _table(f["per_incidence"], ["incidence_deg", "raw_max_R", "raw_n_above_1",
                                         "seed_max_R", "seed_n_above_1"]),
             "<h2>Error against bit width</h2>",
             "<p>Each point: the configuration with those cos and internal (squaring) "
             "fraction bits, exact t, a 16-fraction-bit output and no hardware normalization. "
             "Quantization: every input when at most 2^23 are lit (<code>quant_exhaustive"
             "</code>), else a sample of 2^21 lit inputs (2^18 for configurations too wide "
             "for int64) stratified by n. Approximation: the unit against cos^n over the "
             f"sweep's {len(SWEEP_EXPONENTS)} exponents (1 to 16, then log-spaced to 1000) "
             "and at most 2^14 + 1 cos codes (2^12 + 1 beyond int64). Energy: largest "
             "|R_fixed - R_corrected| (the raw unit times the corrected factor against the "
             "float corrected lobe) over n in "
             f"{html.escape(str(ENERGY_EXPONENTS))} at theta_L = "
             f"{', '.join(f'{t:g}' for t in ENERGY_INCIDENCES)} degrees.</p>",
             _img(images, "sweep.png"),
             _img(images, "sweep_grid.png") if "sweep_grid.png" in images else "",
             _table(tables["sweep"], ["cos_frac", "internal_frac", "rounding", "max_ulp",
                                      "mean_ulp", "faithful", "quant_exhaustive", "max_abs",
                                      "rms", "max_rel_core50", "max_rel_core10",
                                      "energy_max_deviation", "energy_max_R"],
                    {"max_ulp": "{:.4g}", "mean_ulp": "{:.3g}", "max_abs": "{:.4g}",
                     "rms": "{:.3g}", "max_rel_core50": "{:.3g}", "max_rel_core10": "{:.3g}",
                     "energy_max_deviation": "{:.2e}", "energy_max_R": "{:.6f}"}),
             "<h2>Operation counts: seed against Schlick</h2>",
             _table(tables["opcounts"], ["formula", "multiplications", "squarings",
                                         "additions", "shifts", "comparisons", "divisions",
                                         "transcendental", "note"]),
             _img(images, "opcounts.png"),
             "<h2>Rendered highlights</h2>",
             "<p>Orthographic view, directional light; specular term of float Blinn, the "
             "bit-accurate unit (raw output, geometry cos rounded to the input format) and "
             "Schlick, with |lobe - Blinn| heatmaps.</p>",
             _table(render_stats, ["n", "view", "lobe", "max_abs", "mean_abs"])]
    parts += [_img(images, f"render_n{n}.png") for n in RENDER_EXPONENTS]
    parts.append("</body></html>\n")
    return "\n".join(parts)


def output_files(out_dir, plan=ReportPlan()):
    """The paths of every file :func:`build_report` writes into ``out_dir``."""
    plots = ["sweep.png", "lobes.png", "energy.png", "opcounts.png",
             *(f"render_n{n}.png" for n in RENDER_EXPONENTS)]
    if plan.grid:
        plots.append("sweep_grid.png")
    names = ["report.html", "tables.json",
             *(f"{name}.csv" for name in ("sweep", "energy", "approximation", "lobes",
                                          "opcounts", "renders"))]
    return ([os.path.join(out_dir, name) for name in names]
            + [os.path.join(out_dir, "plots", name) for name in plots])


def build_report(out_dir, *, plan=ReportPlan(), config=None, progress=True, jobs=None):
    """Compute and write the report into ``out_dir`` (created if needed); ``jobs`` as for
    :func:`compute_tables`.

    Writes ``report.html`` (self-contained), ``tables.json`` (every table), CSVs
    ``sweep.csv``, ``energy.csv``, ``approximation.csv``, ``lobes.csv``, ``opcounts.csv``,
    ``renders.csv`` and ``plots/*.png``.

    Returns
    -------
    dict
        The tables (see :func:`compute_tables`).
    """
    config = DatapathConfig() if config is None else config
    check_output_folder(out_dir, "--output")  # before minutes of computation
    pyplot()
    with progress_bar(5, "fxshade report", unit="stage", enabled=progress) as bar:
        tables = compute_tables(plan, config, progress, jobs, bar=bar)
        bar.set_postfix_str("plots, renders and files")
        with make_folders(out_dir), make_folders(os.path.join(out_dir, "plots")) as plots:
            _write_report(out_dir, plots, tables, plan, config)
        bar.update()
    return tables


def _write_report(out_dir, plots, tables, plan, config):
    images = {}
    _, _, cos_held, internal_held = plan.axes()
    images.update(_plot_sweep(tables["sweep"], plots, cos_held, internal_held))
    if plan.grid:
        images.update(_plot_sweep_grid(tables["sweep"], plots))
    images.update(_plot_lobes(tables["lobes"], plots))
    images.update(_plot_energy(tables["energy"], tables["energy_findings"], plots))
    images.update(_plot_opcounts(tables["opcounts"], plots))
    render_images, render_stats = _plot_renders(config, plan.image_size(), plots)
    images.update(render_images)
    tables["renders"] = render_stats
    for name in ("sweep", "energy", "approximation", "lobes", "opcounts", "renders"):
        _write_csv(os.path.join(out_dir, f"{name}.csv"), tables[name])
    _write_json(os.path.join(out_dir, "tables.json"), tables)
    page = _html(tables, images, render_stats)
    atomic_write(os.path.join(out_dir, "report.html"), lambda file: file.write(page),
                 encoding="utf-8")
