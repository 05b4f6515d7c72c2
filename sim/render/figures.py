"""The comparison figures of a rendered frame (matplotlib, Agg), as deterministic PNG bytes.

Images side by side share one colour scale, stated by a colour bar with its unit. Differences
are signed, in the unit's output LSBs, per pixel the channel of the largest magnitude; pixels
not shaded are grey.
"""

import io

import numpy as np

__all__ = ["figure_png", "signed_difference", "inset_box", "comparison_figure",
           "difference_figure", "inset_figure", "flip_figure"]

_BACKGROUND = "#bbbbbb"


def figure_png(figure):
    """PNG bytes of a matplotlib figure, without metadata (no version, no time), then closed."""
    import matplotlib.pyplot as plt
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=100, metadata={"Software": None})
    plt.close(figure)
    return buffer.getvalue()


def _figure(panels, height=4.2):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    figure, axes = plt.subplots(1, panels, figsize=(4.2 * panels + 0.8, height), squeeze=False,
                                layout="constrained")
    for ax in axes[0]:
        ax.set_xticks([])
        ax.set_yticks([])
    return figure, list(axes[0])


def signed_difference(test, reference, mask):
    """Float ``(h, w)``: per pixel the signed ``test - reference`` of the channel with the
    largest magnitude; NaN outside ``mask``."""
    diff = np.asarray(test, dtype=np.float64) - reference
    pick = np.take_along_axis(diff, np.abs(diff).argmax(axis=-1)[..., None], axis=-1)[..., 0]
    return np.where(mask, pick, np.nan)


def inset_box(centre, size, half=None):
    """``(row0, row1, col0, col1)``: a square of side ``2 half`` (default ``size // 10``, at
    least 8) around ``centre``, moved inside the image."""
    half = max(8, size // 10) if half is None else half
    half = min(half, size // 2)
    row, col = centre
    row0 = min(max(0, row - half), size - 2 * half)
    col0 = min(max(0, col - half), size - 2 * half)
    return row0, row0 + 2 * half, col0, col0 + 2 * half


def _box(ax, box, colour="#00e5ff"):
    from matplotlib.patches import Rectangle
    row0, row1, col0, col1 = box
    ax.add_patch(Rectangle((col0 - 0.5, row0 - 0.5), col1 - col0, row1 - row0, fill=False,
                           edgecolor=colour, linewidth=1.2))


def comparison_figure(images, titles, box=None):
    """PNG: sRGB uint8 images side by side, the inset's square ``box`` outlined."""
    figure, axes = _figure(len(images))
    for ax, image, title in zip(axes, images, titles):
        ax.imshow(image, interpolation="nearest")
        ax.set_title(title, fontsize=10)
        if box is not None:
            _box(ax, box)
    return figure_png(figure)


def difference_figure(differences, titles, label="output LSBs"):
    """PNG: signed difference maps side by side on one symmetric colour scale."""
    import matplotlib
    figure, axes = _figure(len(differences))
    finite = [np.abs(d[np.isfinite(d)]) for d in differences]
    limit = max([float(f.max()) for f in finite if f.size] + [1e-9])
    cmap = matplotlib.colormaps["RdBu_r"].with_extremes(bad=_BACKGROUND)
    for ax, diff, title in zip(axes, differences, titles):
        shown = ax.imshow(np.ma.masked_invalid(diff), cmap=cmap, vmin=-limit, vmax=limit,
                          interpolation="nearest")
        ax.set_title(title, fontsize=10)
    bar = figure.colorbar(shown, ax=axes, shrink=0.85)
    bar.set_label(label)
    return figure_png(figure)


def inset_figure(images, titles, box):
    """PNG: the square ``box`` of each sRGB uint8 image, enlarged (nearest neighbour)."""
    row0, row1, col0, col1 = box
    figure, axes = _figure(len(images))
    for ax, image, title in zip(axes, images, titles):
        ax.imshow(image[row0:row1, col0:col1], interpolation="nearest")
        ax.set_title(title, fontsize=10)
    return figure_png(figure)


def flip_figure(maps, titles, mask):
    """PNG: FLIP error maps side by side on their full scale [0, 1] (magma)."""
    import matplotlib
    figure, axes = _figure(len(maps))
    cmap = matplotlib.colormaps["magma"].with_extremes(bad=_BACKGROUND)
    for ax, error, title in zip(axes, maps, titles):
        shown = ax.imshow(np.ma.masked_where(~mask, error), cmap=cmap, vmin=0.0, vmax=1.0,
                          interpolation="nearest")
        ax.set_title(title, fontsize=10)
    bar = figure.colorbar(shown, ax=axes, shrink=0.85)
    bar.set_label("FLIP error (0 = indistinguishable, 1 = most different)")
    return figure_png(figure)
