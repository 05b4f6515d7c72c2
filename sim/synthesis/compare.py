"""The comparison of every design side by side at matched output formats: the engine of
``fxshade compare``.

For each design of :data:`~fxshade.sim.synthesis.designs.DESIGNS` at the formats of one lobe
configuration: the error of its bit-accurate model against float Blinn ``c**n``, its FPGA
cost and Fmax (:func:`fxshade.sim.synthesis.synth.synthesize`), and a division check on its netlist.
Writes ``compare.csv``, ``compare.json``, ``compare.md`` and ``compare.png`` to a folder.

Error sampling: every cos code from 0 to 1.0 in steps of ``max(1, one // 4096)`` (1.0
included) times every n code of the format, except the one point c = 0, n = 0, where Blinn's
``0**0 = 1`` and Schlick's ``0 / 0 := 0`` are conventions, not approximations. The error is
that of the output value against ``blinn(c, n)`` on the same quantized inputs, as a maximum
and an RMS, in absolute terms and in output LSBs; ``max_impl_err_lsb`` is the error against
the design's own real function (Lyon's lobe, Schlick's quotient, ``c**n``), which shows the
precision of the fixed-point implementation apart from the approximation.

Division check, from the netlist after Yosys ``proc; opt`` with the hierarchy kept: a design
"has a division" if it holds a ``$div``, ``$mod``, ``$divfloor``, ``$modfloor`` or ``$pow``
cell, or a :class:`~fxshade.hdl.baselines.PipelinedDivider` module (a module named
``*.divider``). The Schlick unit's divider is built from trial subtractions, so it has no
``$div`` cell: the check there is that exactly one divider module is present and that it
holds one trial subtraction (``$sub`` cell) per quotient bit. The lobe units must have
neither.

A design with more DSP blocks than the device has is placed on a larger one by the command;
its row says so (``larger_device``, ``device``), the table marks its device and names it below,
and the chart draws its cost and Fmax hatched and labelled with its part.
"""

import csv
import io
import json
from pathlib import Path

import numpy as np

from fxshade.model import blinn
from fxshade.sim.files import atomic_files, make_folders
from fxshade.sim.synthesis.synth import netlist_cells

__all__ = ["DIVISION_CELLS", "COLUMNS", "OUTPUT_FILES", "PLOT_PANELS", "error_sampling",
           "error_metrics", "division_check", "division_verdict", "compute_ratios",
           "logic_note", "larger_device_note", "write_outputs", "plot_figure"]


#: Yosys cells that are a division (or a power) in themselves.
DIVISION_CELLS = ("$div", "$mod", "$divfloor", "$modfloor", "$pow")

#: Columns of the table, in order.
COLUMNS = ("design", "description", "multipliers", "device", "larger_device", "max_abs_err",
           "rms_err",
           "max_err_lsb", "max_impl_err_lsb",
           "luts", "carry", "logic", "ffs", "logic_plus_ffs", "dsps", "latency_cycles",
           "fmax_mhz", "division_cells", "divider_modules", "divider_stages", "notes")


def error_sampling(cos_fmt, n_fmt):
    """The cos and n codes of the error measurement (see the module documentation)."""
    one = cos_fmt.one
    step = max(1, one // 4096)
    cos = np.unique(np.append(np.arange(0, one + 1, step, dtype=np.int64), one))
    n = n_fmt.codes()
    return cos, n


def error_metrics(design):
    """Errors of the design's model against float Blinn, or None without a model."""
    if design.evaluate is None:
        return None
    config = design.config
    cos, n = error_sampling(config.cos, config.n)
    got = design.output_format.to_float(design.evaluate(cos[None, :], n[:, None]))
    c_value = config.cos.to_float(cos)[None, :]
    n_value = config.n.to_float(n)[:, None]
    lit = ~((c_value == 0) & (n_value == 0))
    error = np.abs(got - blinn(c_value, n_value))[lit]
    implementation = np.abs(got - design.reference(c_value, n_value))[lit]
    lsb = design.output_format.lsb
    return {"max_abs_err": float(error.max()), "rms_err": float(np.sqrt(np.mean(error ** 2))),
            "max_err_lsb": float(error.max() / lsb),
            "max_impl_err_lsb": float(implementation.max() / lsb), "samples": int(error.size)}


def division_check(design, workdir, progress):
    """Division cells and divider modules of the design's netlist (module documentation)."""
    if design.rtlil is not None:
        cells = netlist_cells(design.rtlil, design.top, workdir, progress=progress, rtlil=True)
    else:
        cells = netlist_cells(design.verilog, design.top, workdir, progress=progress)
    division = sum(count for module in cells.values() for cell, count in module.items()
                   if cell in DIVISION_CELLS)
    dividers = [name for name in cells if name.split(".")[-1] == "divider"]
    stages = sum(cells[name].get("$sub", 0) for name in dividers)
    return {"division_cells": division, "divider_modules": len(dividers),
            "divider_stages": stages}


def division_verdict(row):
    """Whether a row passes its division check: None for designs that have no claim."""
    if row["design"] in ("lobe", "lyon8", "lyon32"):
        return row["division_cells"] == 0 and row["divider_modules"] == 0
    if row["design"] == "schlick":
        return (row["division_cells"] == 0 and row["divider_modules"] == 1
                and row["divider_stages"] == row["quotient_bits"])
    return None


#: Output files of :func:`write_outputs`.
OUTPUT_FILES = ("compare.csv", "compare.json", "compare.md", "compare.png")


def compute_ratios(rows):
    """The lobe unit against the other designs, from rows of one run, each with what it
    compares (``label``), its measured ``value`` (None if a design or a measurement is
    missing) and the ``target`` the lobe unit was designed for."""
    by_name = {row["design"]: row for row in rows}

    def ratio(top, bottom):
        if top is None or bottom in (None, 0):
            return None
        return top / bottom
    lobe = by_name.get("lobe", {})
    lone = by_name.get("multiplier", {})
    schlick = by_name.get("schlick", {})
    power = by_name.get("pow", {})
    return {
        "lobe_fmax_over_lone_multiplier": {
            "label": "lobe unit Fmax / lone 18x18 multiplier Fmax",
            "value": ratio(lobe.get("fmax_mhz"), lone.get("fmax_mhz")), "target": 2.0},
        "schlick_logic_ffs_over_lobe": {
            "label": "Schlick LUT sites + FFs / lobe unit LUT sites + FFs",
            "value": ratio(schlick.get("logic_plus_ffs"), lobe.get("logic_plus_ffs")),
            "target": 3.0},
        "pow_dsps_over_lobe": {"label": "exact pow DSP blocks / lobe unit DSP blocks",
                               "value": ratio(power.get("dsps"), lobe.get("dsps")),
                               "target": 2.0},
        "lobe_dsps": {"label": "lobe unit DSP blocks", "value": lobe.get("dsps"), "target": 5,
                      "at_most": True},
    }


def logic_note(target):
    """What the ``logic`` column counts on ``target`` (a Target), in one sentence."""
    sites = target.carry_lut_sites
    carry = (f"plus the {sites} LUT sites each {'/'.join(target.carry_cells)} carry cell "
             f"occupies" if sites else "(carry cells take no LUT site of their own)")
    return (f"logic: LUT sites used, the LUTs {carry}; logic_plus_ffs: logic plus "
            f"flip-flops; dsps: {target.dsp_block} blocks.")


def _format(value):
    if value is None:
        return ""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list):
        return "; ".join(value)
    return str(value)


def _markdown_cell(row, column):
    text = _format(row.get(column))
    if column == "device" and row.get("larger_device"):
        return f"**{text}** (larger device)"
    return text


def larger_device_note(rows, meta):
    """A sentence naming the designs placed on a larger device than ``meta['device']``, or
    None."""
    moved = [row for row in rows if row.get("larger_device")]
    if not moved:
        return None
    names = ", ".join(f"{row['design']} (on {row.get('device')})" for row in moved)
    return (f"Placed on a larger device, because they do not fit {meta['device']}: {names}. "
            f"Their cost and Fmax are those of the larger part.")


def write_outputs(rows, ratios, meta, output):
    """Write compare.csv, compare.json, compare.md and compare.png to ``output``."""
    output = Path(output)
    table = io.StringIO()
    writer = csv.writer(table, lineterminator="\n")
    writer.writerow(COLUMNS)
    for row in rows:
        writer.writerow([_format(row.get(column)) for column in COLUMNS])
    data = json.dumps({"meta": meta, "rows": rows, "ratios": ratios}, indent=2,
                      sort_keys=True) + "\n"
    lines = [f"# fxshade compare: {meta['device']}", "",
             f"Configuration: {meta['config_summary']}. Error against float Blinn "
             f"over {meta['error_sampling']}.", "",
             "| " + " | ".join(COLUMNS[:-1]) + " |",
             "|" + "---|" * (len(COLUMNS) - 1)]
    for row in rows:
        lines.append("| " + " | ".join(_markdown_cell(row, c) for c in COLUMNS[:-1]) + " |")
    if larger_device_note(rows, meta):
        lines += ["", larger_device_note(rows, meta)]
    if meta.get("logic_note"):
        lines += ["", meta["logic_note"]]
    measured = [info for info in ratios.values() if info["value"] is not None]
    if measured:
        lines += ["", "The lobe unit against the other designs (measured here):", ""]
    for info in measured:
        value = info["value"]
        relation = "<=" if info.get("at_most") else ">="
        met = value <= info["target"] if info.get("at_most") else value >= info["target"]
        lines.append(f"- {info.get('label', '')}: {_format(value)} (goal {relation} "
                     f"{info['target']}: {'met' if met else 'missed'})")
    lines += ["", "Division checks: " + ", ".join(
        f"{row['design']} {'pass' if row['division_ok'] else 'FAIL'}"
        for row in rows if row.get("division_ok") is not None)]
    notes = [f"- {row['design']}: {note}" for row in rows for note in row.get("notes", [])]
    if notes:
        lines += ["", "Notes:", ""] + notes
    contents = [table.getvalue().encode(), data.encode(), ("\n".join(lines) + "\n").encode(),
                _plot(rows, meta)]
    # All four or none: a folder never holds a table of one run and a plot of another.
    with make_folders(output), atomic_files([output / name for name in OUTPUT_FILES],
                                            binary=True) as files:
        for file, content in zip(files, contents):
            file.write(content)


#: The panels of compare.png: title, column, axis label, log scale, whether the value
#: depends on the device (and so is marked for a design placed on a larger one).
PLOT_PANELS = (
    ("max |error| against Blinn", "max_err_lsb", "max |error| (output LSB)", True, False),
    ("LUT sites + flip-flops", "logic_plus_ffs", "LUT sites + FFs (count)", False, True),
    ("DSP blocks", "dsps", "DSP blocks (count)", False, True),
    ("Fmax after place and route", "fmax_mhz", "Fmax (MHz)", False, True))


def _plot(rows, meta):
    """compare.png, as bytes (:func:`plot_figure`)."""
    from fxshade.sim.reports.figures import png_bytes
    return png_bytes(plot_figure(rows, meta))


def plot_figure(rows, meta):
    """The figure of compare.png: one panel per :data:`PLOT_PANELS`; in the panels whose
    value depends on the device, a design placed on a larger device (``larger_device``) is
    drawn hatched in another colour and labelled with its part; a value not measured is
    written as such."""
    from fxshade.sim.reports.figures import pyplot
    plt = pyplot()
    names = [row["design"] for row in rows]
    figure, axes = plt.subplots(1, len(PLOT_PANELS), figsize=(4.2 * len(PLOT_PANELS), 4.2),
                                dpi=100)
    moved = [bool(row.get("larger_device")) for row in rows]
    for axis, (title, key, label, log, on_device) in zip(axes, PLOT_PANELS):
        values = [row.get(key) for row in rows]
        measured = [value for value in values if value is not None and value > 0]
        floor = min(measured) / 10 if log and measured else 0
        heights = [floor if value is None else value for value in values]
        marked = [m and on_device for m in moved]
        bars = axis.bar(names, heights, color=["tab:orange" if m else "tab:blue"
                                               for m in marked])
        for bar, value, larger, row in zip(bars, values, marked, rows):
            if value is None:
                bar.set_height(0)
                axis.annotate("not measured", (bar.get_x() + bar.get_width() / 2, 0),
                              xycoords=("data", "axes fraction"), xytext=(0, 3),
                              textcoords="offset points", ha="center",
                              va="bottom", rotation=90, fontsize=7, color="grey")
            elif larger:
                bar.set_hatch("xx")
                axis.annotate(f"on {row.get('device', '?').split()[0]}",
                              (bar.get_x() + bar.get_width() / 2, value), xytext=(0, 2),
                              textcoords="offset points", ha="center", va="bottom",
                              fontsize=7)
        if log and measured:
            axis.set_yscale("log")
            axis.set_ylim(floor, max(measured) * 4)
        elif measured:
            axis.set_ylim(0, max(measured) * 1.12)
        axis.set_title(title)
        axis.set_ylabel(label)
        axis.grid(True, axis="y", lw=0.3)
        axis.tick_params(axis="x", rotation=45)
    title = f"fxshade designs at matched formats on {meta['device']}"
    if any(moved):
        from matplotlib.patches import Patch
        larger = sorted({row.get("device", "?") for row, m in zip(rows, moved) if m})
        title += f"; hatched orange: did not fit, placed on {', '.join(larger)}"
        figure.legend(handles=[Patch(facecolor="tab:blue", label=meta["device"]),
                               Patch(facecolor="tab:orange", hatch="xx",
                                     label=f"larger device: {', '.join(larger)}")],
                      fontsize=8, loc="lower center", ncol=2)
    figure.suptitle(title, fontsize=10)
    figure.subplots_adjust(left=0.05, right=0.99, bottom=0.3, top=0.85, wspace=0.3)
    return figure
