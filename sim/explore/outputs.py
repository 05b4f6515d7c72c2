"""The files of ``fxshade explore``: ``points.csv``, ``points.json`` and ``frontier.png``.

Every file is a function of the sweep's inputs alone (no times, no absolute paths, JSON with
sorted keys, a PNG without a software or date stamp), so the same sweep writes the same bytes.
"""

import csv
import io
import json
import os

from fxshade.sim.files import atomic_write

from .frontier import cost_key, pareto_front

__all__ = ["QUALITIES", "COSTS", "table", "write_csv", "write_json", "plot_frontier",
           "OUTPUT_FILES"]

#: The files written into the output folder.
OUTPUT_FILES = ("points.csv", "points.json", "frontier.png")

#: The quality figures plotted and framed by a frontier: column -> axis label.
QUALITIES = {"max_lsb": "largest error (output LSB)",
             "flip_mean": "mean FLIP over the scenes (0 = identical)"}

#: The cost figures, by target: column prefix -> axis label.
COSTS = {"dsps": "DSP blocks ({target}, modelled)",
         "fabric_bits": "fabric bits ({target}, modelled: adders + ROM)"}


def table(space, points, results, target):
    """The rows of the sweep, one per point, with its Pareto memberships on ``target``.

    Returns
    -------
    list of dict
        ``index``, ``summary``, ``point`` (the axis values), ``config`` (the configuration's
        ``to_dict()``), ``results`` and ``pareto`` (``{"<quality>_vs_<cost>": bool}`` for each
        quality measured and each cost of :data:`COSTS`).
    """
    rows = [{"index": index, "summary": space.summary(point), "point": point,
             "config": space.config(point).to_dict(), "results": result, "pareto": {}}
            for index, (point, result) in enumerate(zip(points, results))]
    for quality in QUALITIES:
        if not any(quality in result for result in results):
            continue
        errors = [result.get(quality) for result in results]
        for cost in COSTS:
            costs = [result[f"{cost}_{target}"] for result in results]
            for row, on in zip(rows, pareto_front(costs, errors)):
                row["pareto"][f"{quality}_vs_{cost}"] = on
    return rows


def _csv_value(value):
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, list):
        return "+".join(str(v) for v in value) if value else "none"
    if value is None:
        return ""
    return value


def write_csv(path, space, rows):
    """One line per point: index, summary, every axis, every result column, the Pareto
    memberships (``1``/``0``)."""
    result_columns = []
    for row in rows:
        result_columns += [c for c in row["results"] if c not in result_columns]
    pareto_columns = sorted({name for row in rows for name in row["pareto"]})
    header = ["index", "summary", *(axis.name for axis in space.axes), *result_columns,
              *(f"pareto_{name}" for name in pareto_columns)]

    def write(file):
        writer = csv.writer(file, lineterminator="\n")
        writer.writerow(header)
        for row in rows:
            writer.writerow([row["index"], row["summary"],
                             *(_csv_value(row["point"][axis.name]) for axis in space.axes),
                             *(_csv_value(row["results"].get(c)) for c in result_columns),
                             *(int(row["pareto"].get(name, False)) for name in pareto_columns)])
    atomic_write(path, write, flag="--output", encoding="utf-8")


def write_json(path, document):
    """``document`` as JSON, sorted keys, one-space indent, a final newline."""
    text = json.dumps(document, indent=1, sort_keys=True) + "\n"
    atomic_write(path, lambda file: file.write(text), flag="--output", encoding="utf-8")


def _pyplot():
    from fxshade.sim.reports.report import pyplot
    return pyplot()


def plot_frontier(path, rows, target, choice=None, title=""):
    """Quality against cost on ``target``: one panel per quality measured (rows) and cost
    (columns), every point in grey, the Pareto frontier in red joined by a step line, the
    budget's ``choice`` (a row index) starred."""
    plt = _pyplot()
    qualities = [q for q in QUALITIES if any(q in row["results"] for row in rows)]
    plt.rcParams.update({"font.size": 8})
    figure, axes = plt.subplots(len(qualities), len(COSTS), squeeze=False,
                                figsize=(4.2 * len(COSTS), 3.3 * len(qualities)), dpi=90)
    for r, quality in enumerate(qualities):
        for c, cost in enumerate(COSTS):
            ax = axes[r][c]
            column = f"{cost}_{target}"
            usable = [row for row in rows if row["results"].get(quality) is not None]
            ax.scatter([row["results"][column] for row in usable],
                       [row["results"][quality] for row in usable], s=9, c="0.65",
                       label="points", linewidths=0)
            front = sorted((row for row in usable if row["pareto"][f"{quality}_vs_{cost}"]),
                           key=lambda row: (row["results"][column], row["results"][quality]))
            xs = [row["results"][column] for row in front]
            ys = [row["results"][quality] for row in front]
            ax.step(xs, ys, where="post", color="tab:red", linewidth=1)
            ax.scatter(xs, ys, s=16, c="tab:red", label="Pareto frontier", zorder=3)
            if choice is not None and rows[choice]["results"].get(quality) is not None:
                ax.scatter([rows[choice]["results"][column]],
                           [rows[choice]["results"][quality]], marker="*", s=110,
                           c="tab:blue", label="cheapest within budget", zorder=4)
            if quality == "max_lsb" and usable and \
                    min(row["results"][quality] for row in usable) > 0:
                ax.set_yscale("log")
                from matplotlib.ticker import FormatStrFormatter, LogLocator, NullFormatter
                ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
                ax.yaxis.set_major_formatter(FormatStrFormatter("%g"))
                ax.yaxis.set_minor_formatter(NullFormatter())
            ax.set_xlabel(COSTS[cost].format(target=target))
            ax.set_ylabel(QUALITIES[quality])
            ax.grid(True, linewidth=0.3, alpha=0.5)
            if r == 0 and c == 0:
                ax.legend(loc="upper right", fontsize=7)
    if title:
        figure.suptitle(title, fontsize=9)
    figure.tight_layout()
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", metadata={"Software": None})
    plt.close(figure)
    data = buffer.getvalue()
    atomic_write(path, lambda file: file.write(data), flag="--output", binary=True)


def output_paths(folder):
    """``{name: path}`` of :data:`OUTPUT_FILES` in ``folder``."""
    return {name: os.path.join(folder, name) for name in OUTPUT_FILES}


def choice_summary(rows, index, target):
    """The budget's choice as a dict for ``points.json`` (None if no point is within)."""
    if index is None:
        return None
    row = rows[index]
    return {"index": index, "summary": row["summary"], "point": row["point"],
            "results": row["results"], "cost_key": list(cost_key(row["results"], target))}
