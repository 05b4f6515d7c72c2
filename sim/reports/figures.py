"""The report's figures, each built from its tables as a matplotlib figure.

Every figure states what each axis measures and in what unit; an absolute and a relative
quantity never share an axis; heatmaps side by side share one colour scale, and their titles
say so. :func:`save_png` writes a figure deterministically (no ``Software`` tag, no
timestamp). The functions return figures so that tests can read their axes.
"""

import io

import numpy as np

from fxshade.model.errors import ToolError
from fxshade.sim.files import atomic_write
from fxshade.sim.reports import render
from fxshade.sim.reports.opcost import OPERATION_KINDS, formula_cost

__all__ = ["pyplot", "new_figure", "save_png", "sweep_figure", "sweep_grid_figure",
           "lobes_figure", "energy_figure", "opcount_figure", "render_errors",
           "render_figure", "LOBE_EXPONENTS", "RENDER_ERROR_FLOOR"]


LOBE_EXPONENTS = (8, 64, 512)
#: The smallest |lobe - Blinn| the render heatmaps resolve (their log colour scale's floor).
RENDER_ERROR_FLOOR = 1e-4
_PNG_METADATA = {"Software": None}
_ROUNDING_COLOURS = (("truncate", "C0"), ("nearest", "C2"))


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


def new_figure(width=7.5, height=4.2):
    """A figure of the report's style (``width`` x ``height`` inches at 90 dpi)."""
    # Margins are set by hand: tight_layout on log axes costs seconds per figure; and so is
    # the titles' height (matplotlib would measure every tick label to place them).
    plt = pyplot()
    plt.rcParams.update({"font.size": 9, "svg.hashsalt": "fxshade", "axes.titley": 1.0})
    return plt.figure(figsize=(width, height), dpi=90)


def png_bytes(fig):
    """The figure as PNG bytes without metadata; the figure is closed."""
    plt = pyplot()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", metadata=_PNG_METADATA)
    plt.close(fig)
    return buffer.getvalue()


def save_png(fig, path):
    """Write the figure to ``path`` (atomically) and return its PNG bytes."""
    data = png_bytes(fig)
    atomic_write(path, lambda file: file.write(data), binary=True)
    return data


def sweep_figure(rows, cos_held, internal_held):
    """Error against bit width along the two sweep axes: one column per axis; rows for the
    quantization error (ulp), the energy deviation (absolute R) and the approximation error
    (relative, %)."""
    from matplotlib.ticker import FuncFormatter
    fig = new_figure(10, 10)
    axes = fig.subplots(3, 2, sharex="col")
    for rounding, color in _ROUNDING_COLOURS:
        along_cos = sorted((r for r in rows if r["internal_frac"] == internal_held
                            and r["rounding"] == rounding), key=lambda r: r["cos_frac"])
        along_int = sorted((r for r in rows if r["cos_frac"] == cos_held
                            and r["rounding"] == rounding), key=lambda r: r["internal_frac"])
        for column, (series, key) in enumerate(((along_cos, "cos_frac"),
                                                (along_int, "internal_frac"))):
            x = [r[key] for r in series]
            ulp, energy, relative = axes[:, column]
            ulp.semilogy(x, [r["max_ulp"] for r in series], "o-", color=color, ms=3,
                         label=f"max, {rounding}")
            ulp.semilogy(x, [max(r["mean_ulp"], 1e-6) for r in series], "s--", color=color,
                         ms=3, label=f"mean, {rounding}")
            energy.semilogy(x, [max(r["energy_max_deviation"], 1e-12) for r in series], "o-",
                            color=color, ms=3, label=f"max |R_fixed - R|, {rounding}")
            relative.semilogy(x, [100.0 * r["max_rel_core50"] for r in series], "^-",
                              color=color, ms=3, label=f"where cos^n >= 0.5, {rounding}")
            relative.semilogy(x, [100.0 * r["max_rel_core10"] for r in series], "v:",
                              color=color, ms=3, label=f"where cos^n >= 0.1, {rounding}")
    for column, (what, held) in enumerate((("cos", f"internal {internal_held}"),
                                           ("internal", f"cos {cos_held}"))):
        ulp, energy, relative = axes[:, column]
        ulp.axhline(1.0, color="grey", lw=0.8, ls=":", label="1 ulp (faithful below)")
        ulp.set_title(f"quantization vs the exact seed ({held} bits)")
        energy.set_title(f"energy deviation of the fixed-point lobe ({held} bits)")
        relative.set_title(f"approximation vs Blinn cos^n ({held} bits)")
        ulp.set_ylabel("quantization error (output ulp)")
        energy.set_ylabel("max |R_fixed - R_corrected|\n(absolute, R in [0, 1])")
        relative.set_ylabel("max relative error vs cos^n (%)")
        percent = FuncFormatter(lambda value, _: f"{value:g}")
        relative.yaxis.set_major_formatter(percent)
        relative.yaxis.set_minor_formatter(percent)
    axes[2, 0].set_xlabel("cos fraction bits")
    axes[2, 1].set_xlabel("internal (squaring) fraction bits")
    for ax in axes.flat:
        ax.grid(True, which="both", lw=0.3)
        ax.legend(fontsize=7)
    fig.subplots_adjust(left=0.09, right=0.98, bottom=0.06, top=0.96, hspace=0.3, wspace=0.3)
    return fig


def sweep_grid_figure(rows):
    """Heatmaps over the whole grid of the largest quantization error (ulp) and of the
    largest energy deviation, one column per rounding; each row shares one log colour
    scale."""
    from matplotlib.colors import LogNorm
    cos_fracs = sorted({r["cos_frac"] for r in rows})
    internal_fracs = sorted({r["internal_frac"] for r in rows})

    def edges(values):
        step = (values[-1] - values[0]) / (len(values) - 1) if len(values) > 1 else 1
        return values[0] - step / 2, values[-1] + step / 2

    fig = new_figure(10, 8)
    axes = fig.subplots(2, 2)
    fig.subplots_adjust(left=0.07, right=0.84, bottom=0.07, top=0.92, hspace=0.35,
                        wspace=0.25)
    for row, (key, label, floor) in enumerate(
            (("max_ulp", "max quantization error (output ulp)", 1e-3),
             ("energy_max_deviation", "max |R_fixed - R_corrected| (absolute)", 1e-12))):
        grids = {}
        for rounding, _ in _ROUNDING_COLOURS:
            grid = np.full((len(cos_fracs), len(internal_fracs)), np.nan)
            for r in rows:
                if r["rounding"] == rounding:
                    grid[cos_fracs.index(r["cos_frac"]),
                         internal_fracs.index(r["internal_frac"])] = max(r[key], floor)
            grids[rounding] = grid
        values = np.concatenate([g[np.isfinite(g)] for g in grids.values()])
        norm = LogNorm(vmin=float(values.min()), vmax=float(max(values.max(),
                                                                 values.min() * 10)))
        for column, (rounding, grid) in enumerate(grids.items()):
            ax = axes[row, column]
            image = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis", norm=norm,
                              extent=(*edges(internal_fracs), *edges(cos_fracs)))
            faithful = [(r["internal_frac"], r["cos_frac"]) for r in rows
                        if r["rounding"] == rounding and r["faithful"]]
            if row == 0 and faithful:
                ax.plot(*zip(*faithful), "w.", ms=3, label="faithful (< 1 ulp)")
                ax.legend(fontsize=7, loc="upper left")
            ax.set_title(f"{rounding}: {label}", fontsize=8)
            ax.set_xlabel("internal (squaring) fraction bits")
            ax.set_ylabel("cos fraction bits")
        box = axes[row, 1].get_position()
        fig.colorbar(image, cax=fig.add_axes((0.87, box.y0, 0.018, box.height)),
                     label=f"{label}\n(one scale for the row)")
    fig.suptitle("each row: both roundings on one shared log colour scale")
    return fig


def lobes_figure(rows, out_lsb):
    """The lobes, their error against Blinn (absolute, in the lobe's value) and the unit's
    rounding against the float seed at the same cos code (in output LSBs of ``out_lsb``)."""
    fig = new_figure(10, 8.5)
    axes = fig.subplots(3, len(LOBE_EXPONENTS))
    lsb_bits = -int(round(np.log2(out_lsb)))
    for j, n in enumerate(LOBE_EXPONENTS):
        sel = [r for r in rows if r["n"] == n]
        angle = [r["angle_deg"] for r in sel]
        for lobe, style in (("blinn", "k-"), ("seed", "b--"), ("schlick", "r-."),
                            ("unit", "g:")):
            axes[0, j].plot(angle, [r[lobe] for r in sel], style, lw=1.2, label=lobe)
        for lobe, style in (("seed", "b--"), ("schlick", "r-."), ("unit", "g:")):
            axes[1, j].plot(angle, [r[lobe] - r["blinn"] for r in sel], style, lw=1.0,
                            label=f"{lobe} - blinn" + (" (under seed's)" if lobe == "unit"
                                                       else ""))
        rounding = [(r["unit"] - r["seed_at_code"]) / out_lsb for r in sel]
        axes[2, j].plot(angle, rounding, "g-", lw=0.8,
                        label="unit - float seed at the same cos code")
        limit = max(1.0, 1.8 * max(abs(v) for v in rounding))
        axes[2, j].set_ylim(-limit, limit)
        axes[0, j].set_title(f"lobe, n = {n}")
        axes[1, j].set_title(f"error against Blinn cos^n, n = {n}")
        axes[2, j].set_title(f"datapath rounding, n = {n}")
        axes[2, j].set_xlabel("angle between N and H (degrees)")
        low, high = axes[1, j].get_ylim()
        axes[1, j].set_ylim(low, high + 0.45 * (high - low))  # room for the legend
        for ax in axes[:, j]:
            ax.grid(True, lw=0.3)
            ax.legend(fontsize=7, loc="upper right")
    for j in range(len(LOBE_EXPONENTS)):
        axes[0, j].set_ylabel("lobe value (1 at the peak)")
        axes[1, j].set_ylabel("lobe - cos^n (absolute)")
        axes[2, j].set_ylabel(f"unit - seed (output LSB, 2^-{lsb_bits})")
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.06, top=0.96, hspace=0.35, wspace=0.4)
    return fig


def energy_figure(rows):
    """R(n) at normal incidence and R against incidence for three exponents."""
    fig = new_figure(10, 4.4)
    axes = fig.subplots(1, 2)
    for lobe, style, width in (("raw", "k:", 1.2), ("seed", "b-", 1.2), ("blinn", "r--", 1.2),
                               ("blinn-exact", "m-.", 1.2), ("corrected", "g-", 2.4),
                               ("fixed", "c:", 1.4)):
        sel = [r for r in rows if r["lobe"] == lobe and r["incidence_deg"] == 0.0]
        axes[0].semilogx([r["n"] for r in sel], [r["R"] for r in sel], style, lw=width,
                         label=lobe + (" (on corrected)" if lobe == "fixed" else ""))
    axes[0].axhline(1.0, color="grey", lw=0.8)
    axes[0].set_ylim(0.8, 1.1)
    axes[0].set_title("R(n) at normal incidence (raw: mostly above the scale)")
    axes[0].set_xlabel("n (specular exponent)")
    n_pick = sorted({r["n"] for r in rows})
    for n, style in ((n_pick[0], "-"), (min(n_pick, key=lambda v: abs(v - 18)), "--"),
                     (n_pick[-1], ":")):
        for lobe, color in (("seed", "b"), ("corrected", "g"), ("blinn-exact", "m")):
            sel = [r for r in rows if r["lobe"] == lobe and r["n"] == n]
            axes[1].plot([r["incidence_deg"] for r in sel], [r["R"] for r in sel],
                         color + style, lw=1.0, label=f"{lobe}, n = {n:g}")
    axes[1].axhline(1.0, color="grey", lw=0.8)
    axes[1].set_title("R against incidence")
    axes[1].set_xlabel("theta_L, angle of incidence (degrees)")
    for ax in axes:
        ax.set_ylabel("R, reflected fraction of the incident energy")
        ax.grid(True, which="both", lw=0.3)
        ax.legend(fontsize=6)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.12, top=0.92, wspace=0.22)
    return fig


def opcount_figure(rows, costs, words):
    """Each formula's cost in LUT sites and in DSP blocks (two panels), stacked by operation
    kind and ordered by LUT sites, then DSP blocks; ``costs`` from
    :func:`~fxshade.sim.reports.opcost.operation_costs`, ``words`` the weights in words."""
    priced = [(row, formula_cost(row, costs)) for row in rows]
    priced.sort(key=lambda item: (sum(item[1]["luts"].values()), sum(item[1]["dsps"].values())))
    fig = new_figure(10, 4.6)
    axes = fig.subplots(1, 2)
    x = np.arange(len(priced))
    names = [row["formula"] for row, _ in priced]
    for ax, resource, label in ((axes[0], "luts", "LUT sites per evaluation (count)"),
                                (axes[1], "dsps", "DSP blocks per evaluation (count)")):
        bottom = np.zeros(len(priced))
        for index, kind in enumerate(OPERATION_KINDS):
            values = np.array([cost[resource][kind] for _, cost in priced], dtype=float)
            if values.any():
                ax.bar(x, values, bottom=bottom, label=kind, color=f"C{index}")
            bottom += values
        for position, total in zip(x, bottom):
            ax.annotate(f"{total:g}", (position, total), ha="center", va="bottom", fontsize=7)
        ax.set_xticks(x, names, rotation=25, fontsize=7, ha="right")
        ax.set_ylabel(label)
        ax.set_ylim(0, max(bottom.max(), 1) * 1.15)
        ax.legend(fontsize=7)
        ax.grid(True, axis="y", lw=0.3)
    axes[0].set_title("fabric cost, by operation (ordered by LUT sites)")
    axes[1].set_title("DSP blocks, by operation (same order)")
    fig.text(0.5, 0.015, words, ha="center", fontsize=7)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.26, top=0.92, wspace=0.22)
    return fig


def render_errors(config, size, exponents):
    """The rendered specular terms and their ``|lobe - Blinn|`` per exponent and view.

    Returns
    -------
    dict
        ``{n: [(view, normals, mask, {lobe: specular}, {lobe: error}), ...]}`` with the
        errors of ``unit`` and ``schlick`` (0 outside the sphere).
    """
    result = {}
    for n in exponents:
        views = []
        for view, (normals, mask) in (("sphere", render.sphere_normals(size)),
                                      ("close-up", render.closeup_normals(size, n))):
            spec = {lobe: render.specular(normals, float(n), lobe, config)
                    for lobe in render.RENDER_LOBES}
            errors = {lobe: np.where(mask, np.abs(spec[lobe] - spec["blinn"]), 0.0)
                      for lobe in ("unit", "schlick")}
            views.append((view, normals, mask, spec, errors))
        result[n] = views
    return result


def render_figure(n, views, error_max):
    """The renders of one exponent: the shaded sphere and close-up per lobe and the
    ``|lobe - Blinn|`` heatmaps, all on one log colour scale from :data:`RENDER_ERROR_FLOOR`
    to ``error_max`` (shared by every figure that is given the same ``error_max``)."""
    import matplotlib
    from matplotlib.colors import LogNorm
    cmap = matplotlib.colormaps["magma"].with_extremes(bad="black")
    fig = new_figure(12, 5.4)
    axes = fig.subplots(2, 5)
    norm = LogNorm(vmin=RENDER_ERROR_FLOOR, vmax=max(error_max, 10 * RENDER_ERROR_FLOOR))
    for row, (view, normals, mask, spec, errors) in enumerate(views):
        for col, lobe in enumerate(render.RENDER_LOBES):
            axes[row, col].imshow(render.shade(normals, mask, spec[lobe]), cmap="gray",
                                  vmin=0, vmax=1, interpolation="nearest")
            axes[row, col].set_title(f"{lobe}, {view}", fontsize=8)
        for col, lobe in ((3, "unit"), (4, "schlick")):
            error = np.maximum(errors[lobe], RENDER_ERROR_FLOOR)
            image = axes[row, col].imshow(np.where(mask, error, np.nan), cmap=cmap,
                                          norm=norm, interpolation="nearest")
            axes[row, col].set_title(f"|{lobe} - blinn|, {view}\nmax {errors[lobe].max():.2g}",
                                     fontsize=8)
    for ax in axes.flat:
        ax.set_xticks([])
        ax.set_yticks([])
    fig.colorbar(image, ax=list(axes[:, 3:].flat), fraction=0.05,
                 label="|specular - Blinn's| (absolute, peak = 1)")
    fig.suptitle(f"specular exponent n = {n}; the four heatmaps share one log colour scale "
                 f"({RENDER_ERROR_FLOOR:g} to {norm.vmax:.2g}), the same for every n")
    fig.subplots_adjust(left=0.01, right=0.9, bottom=0.02, top=0.86, hspace=0.25, wspace=0.3)
    return fig
