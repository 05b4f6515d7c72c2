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
import json
import math
import os
from dataclasses import dataclass

import numpy as np

from fxshade.model import OPERATION_COUNTS, DatapathConfig, blinn, evaluate, schlick, seed
from fxshade.model.energy import LOBES, energy_findings, quadrature_error, reflectance
from fxshade.model.metrics import APPROXIMATIONS, approximation_error, quantization_error
from fxshade.sim.files import atomic_write, check_output_folder, make_folders
from fxshade.sim.progress import progress_bar
from fxshade.sim.reports.figures import (LOBE_EXPONENTS, RENDER_ERROR_FLOOR, energy_figure,
                                         lobes_figure, new_figure, opcount_figure, pyplot,
                                         render_errors, render_figure, save_png, sweep_figure,
                                         sweep_grid_figure)
from fxshade.sim.reports.opcost import cost_model_words, formula_cost, operation_costs
from fxshade.sim.reports.sweep import (COS_FRAC_RANGE, ENERGY_EXPONENTS, ENERGY_INCIDENCES,
                    INTERNAL_FRAC_RANGE, SWEEP_EXPONENTS, axis_points, grid_points,
                    run_sweep)

__all__ = ["ReportPlan", "ReportPage", "compute_tables", "build_report", "output_files",
           "pyplot", "SECTIONS", "CSV_TABLES", "PLOTS", "RENDER_EXPONENTS",
           "OPCOST_TARGET"]


RENDER_EXPONENTS = (8, 64, 512)
_ENERGY_INCIDENCES = (0.0, 30.0, 60.0, 85.0)
#: The FPGA family whose target description prices the operation counts.
OPCOST_TARGET = "ecp5"

# The figure helpers under the names sections of this module have used.
_figure, _save = new_figure, save_png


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

    def scene_size(self):
        """Pixels per side of the rendered scenes."""
        return 256 if self.quick else 512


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
    for n in LOBE_EXPONENTS:
        end = min(90.0, 1.3 * np.degrees(np.arccos(max(-1.0, 1.0 - 16.0 / n))))
        angle = np.linspace(0.0, end, 241)
        c = np.cos(np.radians(angle))
        codes = config.cos.quantize(c)
        unit = config.out.fmt.to_float(evaluate(codes, config.n.quantize(n), config))
        # The float seed at the cos the unit sees: their difference is the datapath's own
        # rounding, apart from the rounding of the input (which a steep lobe amplifies).
        values = {"blinn": blinn(c, n), "seed": seed(c, n), "schlick": schlick(c, n),
                  "unit": unit, "seed_at_code": seed(config.cos.to_float(codes), n)}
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
        ``config``, ``config_summary`` (:meth:`DatapathConfig.summary`), ``quick``, ``grid``,
        ``quantization``, ``approximation``, ``energy_findings``, ``energy``, ``quadrature``,
        ``lobes``, ``sweep``, ``opcounts`` (with their cost, ``luts`` and ``dsps``, by the
        model ``opcost_model``: :mod:`fxshade.sim.reports.opcost`) and ``opcost_model``.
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
        tables = {"config": config.to_dict(), "config_summary": config.summary(),
                  "quick": plan.quick, "grid": plan.grid}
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
        width = config.cos.word_bits
        costs = operation_costs(OPCOST_TARGET, width)
        tables["opcost_model"] = {"target": OPCOST_TARGET, "width": width,
                                  "words": cost_model_words(costs, OPCOST_TARGET, width)}
        tables["opcounts"] = []
        for name, count in OPERATION_COUNTS.items():
            cost = formula_cost(count.to_dict(), costs)
            tables["opcounts"].append({"formula": name, **count.to_dict(),
                                       "luts": sum(cost["luts"].values()),
                                       "dsps": sum(cost["dsps"].values())})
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


def _img(name, data):
    """An ``<img>`` with the PNG ``data`` embedded."""
    encoded = base64.b64encode(data).decode("ascii")
    return f'<p><img alt="{name}" src="data:image/png;base64,{encoded}"></p>'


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
img{max-width:100%}code{background:#f4f4f4}summary{cursor:pointer}"""


class ReportPage:
    """The page being written: its plots folder, where each figure is saved once and from
    which it is embedded.

    Parameters
    ----------
    plots : str
        The folder of the PNGs.
    """

    def __init__(self, plots):
        self.plots = plots
        self.images = {}

    def figure(self, name, fig):
        """Save the matplotlib figure ``fig`` as ``plots/NAME`` (closing it) and return the
        ``<img>`` that embeds it."""
        data = save_png(fig, os.path.join(self.plots, name))
        self.images[name] = data
        return _img(name, data)


def _config_section(page, tables, plan, config):
    cos_fracs, internal_fracs, cos_held, internal_held = plan.axes()
    sweep = (f"every combination of cos bits {min(cos_fracs)}-{max(cos_fracs)} and internal "
             f"bits {min(internal_fracs)}-{max(internal_fracs)}" if plan.grid else
             f"cos bits {min(cos_fracs)}-{max(cos_fracs)} at {internal_held} internal bits and "
             f"internal bits {min(internal_fracs)}-{max(internal_fracs)} at {cos_held} cos "
             f"bits")
    return (f"<p><b>Configuration:</b> {html.escape(config.summary())}.</p>"
            "<details><summary>Every field (JSON, also in <code>config.json</code>)</summary>"
            f"<pre>{html.escape(config.to_json(), quote=False)}</pre></details>"
            f"<p>Plan: {'quick' if plan.quick else 'full'}; sweep over {sweep}, both "
            f"roundings; renders of {plan.image_size()} pixels.</p>")


def _error_section(page, tables, plan, config):
    q = tables["quantization"]
    return "\n".join([
        "<h2>Error of the configuration</h2>",
        "<h3>Quantization against the exact seed function</h3>",
        _table([q], ["max_ulp", "mean_ulp", "faithful", "worst_cos_code", "worst_n_code",
                     "inputs", "evaluated", "exhaustive"]),
        "<p>Errors in ulp, the output's LSB. Every input when <code>exhaustive</code> is true "
        "(the lit inputs evaluated, the rest equal to one of them or exactly 0).</p>",
        "<h3>Approximation against float Blinn cos^n</h3>",
        "<p>Exponents: the integers 1 to 100 and every fifth one to 1000 within the range "
        "shown (the quick plan: the sweep's exponents); cos: every code "
        "in [0, 1] or a jittered regular stride (<code>all_cos_codes</code>). Absolute errors "
        "(<code>max_abs</code>, <code>rms</code>) are in the lobe's value (1 at the peak); RMS "
        "is uniform in c over [0, 1]. Relative errors (fractions, not %) inside the highlight "
        "core where cos^n &gt;= 0.5 and &gt;= 0.1. <code>unit</code> is the bit-accurate "
        "datapath; the others are float.</p>",
        _table(tables["approximation"], ["n_range", "lobe", "max_abs", "rms",
                                         "max_rel_core50", "max_rel_core10", "worst_n",
                                         "worst_cos", "inputs", "all_cos_codes"]),
        "<h3>Lobe shapes and their errors</h3>",
        page.figure("lobes.png", lobes_figure(tables["lobes"], config.out.fmt.lsb))])


def _energy_section(page, tables, plan, config):
    f = tables["energy_findings"]
    return "\n".join([
        "<h2>Energy</h2>",
        "<p>R(n, theta_L), the fraction of the incident energy reflected, = integral of "
        "f(n, N.H) (N.V) over the hemisphere of V, by a quadrature over H exact in azimuth "
        "and Gauss-Legendre in N.H on pieces cut at the horizon and lobe scales. The "
        "fixed-point lobe (<code>fixed</code>: geometry cos rounded to the input format, "
        "bit-accurate unit, corrected factor) is integrated exactly as a staircase. "
        "Convergence (largest change when the nodes per piece double):</p>",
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
        _claims_html(f), page.figure("energy.png", energy_figure(tables["energy"])),
        "<h3>Claims at each incidence</h3>",
        _table(f["per_incidence"], ["incidence_deg", "raw_max_R", "raw_n_above_1",
                                    "seed_max_R", "seed_n_above_1"])])


def _sweep_section(page, tables, plan, config):
    _, _, cos_held, internal_held = plan.axes()
    parts = [
        "<h2>Error against bit width</h2>",
        "<p>Each point: the configuration with those cos and internal (squaring) "
        "fraction bits, exact t, a 16-fraction-bit output and no hardware normalization. "
        "Quantization, in output ulp: every input when at most 2^23 are lit "
        "(<code>quant_exhaustive</code>), else a sample of 2^21 lit inputs (2^18 for "
        "configurations too wide for int64) stratified by n. Approximation, relative: the "
        f"unit against cos^n over the sweep's {len(SWEEP_EXPONENTS)} exponents (1 to 16, "
        "then log-spaced to 1000) and at most 2^14 + 1 cos codes (2^12 + 1 beyond int64). "
        "Energy, absolute: largest |R_fixed - R_corrected| (the raw unit times the corrected "
        "factor against the float corrected lobe) over n in "
        f"{html.escape(str(ENERGY_EXPONENTS))} at theta_L = "
        f"{', '.join(f'{t:g}' for t in ENERGY_INCIDENCES)} degrees.</p>",
        page.figure("sweep.png", sweep_figure(tables["sweep"], cos_held, internal_held))]
    if plan.grid:
        parts.append(page.figure("sweep_grid.png", sweep_grid_figure(tables["sweep"])))
    parts.append(_table(tables["sweep"], [
        "cos_frac", "internal_frac", "rounding", "max_ulp", "mean_ulp", "faithful",
        "quant_exhaustive", "max_abs", "rms", "max_rel_core50", "max_rel_core10",
        "energy_max_deviation", "energy_max_R"],
        {"max_ulp": "{:.4g}", "mean_ulp": "{:.3g}", "max_abs": "{:.4g}", "rms": "{:.3g}",
         "max_rel_core50": "{:.3g}", "max_rel_core10": "{:.3g}",
         "energy_max_deviation": "{:.2e}", "energy_max_R": "{:.6f}"}))
    return "\n".join(parts)


def _opcount_section(page, tables, plan, config):
    model = tables["opcost_model"]
    costs = operation_costs(model["target"], model["width"])
    return "\n".join([
        "<h2>Operations and their hardware cost: seed against Schlick</h2>",
        "<p>Operations per evaluation, and what they cost by a stated model "
        f"(<code>luts</code>, <code>dsps</code>): {html.escape(model['words'])}. A division "
        "costs as many LUT sites as dozens of additions, and a multiplication a DSP block: "
        "counting operations alone would rank Schlick's quotient cheapest. Registers are "
        "not counted; <code>fxshade compare</code> measures synthesized designs.</p>",
        _table(tables["opcounts"], ["formula", "multiplications", "squarings", "additions",
                                    "shifts", "comparisons", "divisions", "transcendental",
                                    "luts", "dsps", "note"]),
        page.figure("opcounts.png", opcount_figure(tables["opcounts"], costs,
                                                   model["words"]))])


def _render_section(page, tables, plan, config):
    views = render_errors(config, plan.image_size(), RENDER_EXPONENTS)
    stats = [{"n": n, "view": view, "lobe": lobe, "max_abs": float(errors[lobe].max()),
              "mean_abs": float(errors[lobe][mask].mean())}
             for n, entries in views.items() for view, _, mask, _, errors in entries
             for lobe in ("unit", "schlick")]
    tables["renders"] = stats
    error_max = max(row["max_abs"] for row in stats)
    return "\n".join([
        "<h2>Rendered highlights</h2>",
        "<p>Orthographic view, directional light; specular term of float Blinn, the "
        "bit-accurate unit (raw output, geometry cos rounded to the input format) and "
        "Schlick, with |lobe - Blinn| heatmaps (absolute, in the specular term whose peak is "
        f"1). Every heatmap of every n shares one log colour scale from "
        f"{RENDER_ERROR_FLOOR:g} (and below) to {error_max:.3g}.</p>",
        _table(stats, ["n", "view", "lobe", "max_abs", "mean_abs"]),
        *(page.figure(f"render_n{n}.png", render_figure(n, views[n], error_max))
          for n in RENDER_EXPONENTS)])


def _scenes_section(page, tables, plan, config):
    # The lighting unit's default configuration: the page's lobe configuration is a lobe's.
    from fxshade.sim.reports.scenes import scenes_section
    fragment, tables["scenes"] = scenes_section(page.plots, size=plan.scene_size())
    return fragment


#: The sections of the page, in order. Each is called as ``section(page, tables, plan,
#: config)`` with the :class:`ReportPage`, the tables of :func:`compute_tables`, the
#: :class:`ReportPlan` and the configuration, and returns its HTML; a section that computes a
#: table of its own adds it to ``tables`` (it is then written to ``tables.json``, and as CSV
#: if its name is in :data:`CSV_TABLES`). One more section is one more entry here.
SECTIONS = (_config_section, _error_section, _energy_section, _sweep_section,
            _opcount_section, _render_section, _scenes_section)

#: The tables also written as ``NAME.csv``.
CSV_TABLES = ("sweep", "energy", "approximation", "lobes", "opcounts", "renders", "scenes")

#: The plots of the page (``sweep_grid.png`` only with ``plan.grid``).
PLOTS = ("sweep.png", "lobes.png", "energy.png", "opcounts.png",
         *(f"render_n{n}.png" for n in RENDER_EXPONENTS))


def _html(body):
    return "\n".join(["<!DOCTYPE html><html><head><meta charset='utf-8'><title>fxshade "
                      f"report</title><style>{_STYLE}</style></head><body>",
                      "<h1>fxshade report</h1>", *body, "</body></html>\n"])


def output_files(out_dir, plan=ReportPlan()):
    """The paths of every file :func:`build_report` writes into ``out_dir``."""
    from fxshade.sim.render.gbuffer import BUILTIN_SCENES
    from fxshade.sim.reports.scenes import SCENE_FIGURES
    plots = list(PLOTS) + (["sweep_grid.png"] if plan.grid else []) + \
        [f"scenes_{scene}_{figure}" for scene in BUILTIN_SCENES for figure in SCENE_FIGURES]
    names = ["report.html", "tables.json", "config.json",
             *(f"{name}.csv" for name in CSV_TABLES)]
    return ([os.path.join(out_dir, name) for name in names]
            + [os.path.join(out_dir, "plots", name) for name in plots])


def build_report(out_dir, *, plan=ReportPlan(), config=None, progress=True, jobs=None):
    """Compute and write the report into ``out_dir`` (created if needed); ``jobs`` as for
    :func:`compute_tables`.

    Writes ``report.html`` (self-contained), ``tables.json`` (every table),
    ``config.json`` (the configuration, as ``--config`` reads it), CSVs ``sweep.csv``,
    ``energy.csv``, ``approximation.csv``, ``lobes.csv``, ``opcounts.csv``, ``renders.csv``,
    ``scenes.csv`` (the rendered scenes of :mod:`fxshade.sim.reports.scenes`)
    and ``plots/*.png``.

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
    page = ReportPage(plots)
    body = [section(page, tables, plan, config) for section in SECTIONS]
    for name in CSV_TABLES:
        _write_csv(os.path.join(out_dir, f"{name}.csv"), tables[name])
    _write_json(os.path.join(out_dir, "tables.json"), tables)
    text = config.to_json()
    atomic_write(os.path.join(out_dir, "config.json"), lambda file: file.write(text),
                 encoding="utf-8")
    document = _html(body)
    atomic_write(os.path.join(out_dir, "report.html"), lambda file: file.write(document),
                 encoding="utf-8")
