"""The report's rendered-scenes section: the built-in scenes through the lighting unit, beside
float Blinn-Phong and the float seed formula, with FLIP maps, highlight insets and a table.

:func:`scenes_section` writes the figures into a folder and returns the HTML fragment (the
figures embedded, so that the page is self-contained) and the table's rows (for the report's
tables and CSVs). It is one call for the report builder::

    fragment, rows = scenes_section(plots_folder, size=512)
"""

import base64
import html
import os

from fxshade.model.lighting import CHANNELS, LightingConfig
from fxshade.sim.files import atomic_write
from fxshade.sim.render.comparison import compare_renderings, comparison_files
from fxshade.sim.render.gbuffer import BUILTIN_SCENES, check_size, scene_gbuffer
from fxshade.sim.render.scene import DEFAULT_SCENE

__all__ = ["scenes_section", "SCENE_FIGURES", "SCENE_COLUMNS"]

#: The figures of each scene that the section shows, in order, with their captions.
SCENE_FIGURES = {
    "comparison.png": "(a) float Blinn-Phong, (b) float seed formula, (c) bit-accurate unit; "
                      "the square is the inset below",
    "highlight.png": "the highlight, enlarged (nearest neighbour)",
    "difference.png": "signed differences in output LSBs on one scale: (c) - (b) is the "
                      "unit's rounding, (c) - (a) adds the seed lobe's approximation",
    "difference_unit_seed.png": "(c) - (b) on its own scale",
    "flip.png": "FLIP error maps (0 to 1) of (c) against (b) and against (a)",
}

#: The columns of the section's table.
SCENE_COLUMNS = ("scene", "against", "flip_mean", "flip_p50", "flip_p95", "flip_p99", "psnr",
                 "max_lsb", "mean_lsb", "levels_g", "levels_reference_g", "max_step_g",
                 "rescaled_normals")


def _rows(name, metrics):
    band = metrics["banding"]
    normals = metrics["normals"]
    rows = []
    for key, against in (("unit_vs_seed", "seed formula"),
                         ("unit_vs_blinn_phong", "Blinn-Phong")):
        rows.append({"scene": name, "against": against, **metrics[key],
                     "levels_g": band["levels"].get("g"),
                     "levels_reference_g": band["levels_reference"].get("g"),
                     "max_step_g": band["max_step_lsb"].get("g"),
                     "rescaled_normals": normals["rescaled_short"] + normals["rescaled_long"]})
    return rows


def _table(rows):
    head = "".join(f"<th>{html.escape(c)}</th>" for c in SCENE_COLUMNS)
    body = []
    for row in rows:
        cells = []
        for column in SCENE_COLUMNS:
            value = row[column]
            text = f"{value:.4g}" if isinstance(value, float) else str(value)
            cells.append(f"<td>{html.escape(text)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><tr>{head}</tr>{''.join(body)}</table>"


def scenes_section(folder, config=None, *, scenes=tuple(BUILTIN_SCENES), size=512):
    """Render ``scenes`` at ``size`` with the default lights and material through ``config``
    (a LightingConfig, default the default unit) and write ``scenes_{scene}_{figure}`` PNGs
    (:data:`SCENE_FIGURES`) into ``folder``.

    Returns
    -------
    fragment : str
        HTML: a heading, how to read the figures, the table and the figures (embedded).
    rows : list of dict
        Per scene and reference (``against``: the seed formula, Blinn-Phong), the columns
        :data:`SCENE_COLUMNS`: FLIP statistics over the shaded pixels, PSNR (dB; inf for
        identical images), max and mean LSB error, and in the green channel the distinct
        levels of the highlight (the unit's and the rounded seed formula's) and the largest
        step along the profile through its centre.

    Raises
    ------
    ValueError
        For an unknown scene or a size outside [8, 4096].
    """
    config = LightingConfig() if config is None else config
    size = check_size(size)
    os.makedirs(folder, exist_ok=True)
    rows, figures = [], []
    for name in scenes:
        comparison = compare_renderings(name, scene_gbuffer(name, size, None), DEFAULT_SCENE,
                                        config)
        files = comparison_files(comparison)
        rows += _rows(name, comparison.metrics)
        for figure, caption in SCENE_FIGURES.items():
            path = os.path.join(folder, f"scenes_{name}_{figure}")
            data = files[figure]
            atomic_write(path, lambda file, data=data: file.write(data), binary=True)
            encoded = base64.b64encode(data).decode("ascii")
            figures.append(f'<p><img alt="{html.escape(name)}: {html.escape(figure)}" '
                           f'src="data:image/png;base64,{encoded}"><br>'
                           f"<small>{html.escape(name)}: {html.escape(caption)}</small></p>")
    light = DEFAULT_SCENE.lights[0].direction
    material = DEFAULT_SCENE.material
    intro = (
        f"<h2>Rendered scenes</h2><p>The sphere, the torus and the terrain "
        f"(matplotlib's <code>jacksboro_fault_dem</code>) rasterized at {size} x {size} with "
        f"interpolated, not renormalized, vertex normals; one white directional light from "
        f"({', '.join(f'{v:.2f}' for v in light)}), kd = {material.kd}, ks = {material.ks}, "
        f"n = {material.n}, an infinite viewer. (a) is float Blinn-Phong with the unit's "
        f"normalization and gating, (b) the float seed formula, (c) the bit-accurate unit "
        f"({config.colour_bits}-bit colour, {config.normalization} normalization). The unit's "
        f"outputs are linear colour codes; the images show them sRGB-encoded at 8 bits. FLIP "
        f"(LDR, 67 pixels per degree) and the LSB errors are over the shaded pixels; the "
        f"highlight is where the seed lobe exceeds 1 % of its peak; channels "
        f"{'/'.join(CHANNELS)}, the banding columns the green one.</p>")
    return intro + _table(rows) + "".join(figures), rows
