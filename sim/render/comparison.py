"""One frame rendered every way, measured, and turned into files.

:func:`compare_renderings` renders a G-buffer lit by a scene as (a) float Blinn-Phong, (b) the
float seed formula, (c) the bit-accurate unit and optionally (d) the simulated RTL (checked
equal to (c)), and measures (c) against (b) and against (a). :func:`comparison_files` gives
the images, figures and ``metrics.json`` as ``{file name: bytes}``.
"""

import json
import time
from dataclasses import dataclass, field

import numpy as np

from .encode import png_bytes, srgb8
from .figures import (comparison_figure, difference_figure, flip_figure, inset_box,
                      inset_figure, signed_difference)
from .metrics import banding, flip_map, highlight_centre
from .quality import compare_images
from .shading import prepare, render_blinn_phong, render_rtl, render_seed, render_unit

__all__ = ["Comparison", "compare_renderings", "comparison_files", "metrics_document",
           "RENDERING_TITLES"]

#: What each rendering is, for titles and tables.
RENDERING_TITLES = {"blinn_phong": "(a) float Blinn-Phong", "seed": "(b) float seed formula",
                    "unit": "(c) bit-accurate unit", "rtl": "(d) RTL (Verilator)"}


@dataclass(frozen=True, eq=False)
class Comparison:
    """The renderings of one frame and their measurements.

    Attributes
    ----------
    name : str
        The scene's name (for titles).
    frame : Frame
    blinn_phong, seed : ndarray
        (a) and (b), float64 LSBs.
    unit : ndarray
        (c), int64 codes.
    rtl : ndarray or None
        (d), equal to (c), when simulated.
    flip_seed, flip_blinn_phong : ndarray
        FLIP maps of (c) against (b) and against (a).
    metrics : dict
        ``unit_vs_seed``, ``unit_vs_blinn_phong`` (:func:`~.quality.compare_images`),
        ``seed_vs_blinn_phong``, ``banding`` (:func:`~.metrics.banding`), ``normals``,
        ``rtl``.
    seconds : dict
        Wall-clock time of each step (not part of the metrics: it varies between runs).
    """
    name: str
    frame: object
    blinn_phong: np.ndarray
    seed: np.ndarray
    unit: np.ndarray
    rtl: object
    flip_seed: np.ndarray
    flip_blinn_phong: np.ndarray
    metrics: dict
    seconds: dict = field(default_factory=dict)


def compare_renderings(name, gbuffer, scene, config, *, rtl=False, cache_dir=None):
    """Render and measure one frame (see the module documentation).

    Raises
    ------
    ValueError
        For a scene the configuration cannot shade (more lights than ``config.lights``, ``n``
        above ``n_max``) or ``rtl`` with an image above
        :data:`~fxshade.sim.render.shading.RTL_SIZE_MAX` a side.
    FxshadeError
        If the RTL differs from the bit-accurate model.
    """
    seconds = {}
    start = time.perf_counter()
    frame = prepare(gbuffer, scene, config)
    seconds["prepare"] = time.perf_counter() - start
    start = time.perf_counter()
    unit = render_unit(frame)
    seconds["unit"] = time.perf_counter() - start
    seed = render_seed(frame)
    blinn_phong = render_blinn_phong(frame)
    rtl_image = None
    if rtl:
        start = time.perf_counter()
        rtl_image = render_rtl(frame, unit, cache_dir=cache_dir)
        seconds["rtl"] = time.perf_counter() - start
    start = time.perf_counter()
    mask = frame.shaded
    c_max = config.colour_max
    flip_seed = flip_map(seed, unit, c_max, mask)
    flip_blinn_phong = flip_map(blinn_phong, unit, c_max, mask)
    seconds["flip"] = time.perf_counter() - start
    metrics = {
        "unit_vs_seed": compare_images(frame, unit, seed, flip_seed),
        "unit_vs_blinn_phong": compare_images(frame, unit, blinn_phong, flip_blinn_phong),
        "banding": banding(frame, unit, seed),
        "normals": frame.normals.to_dict(),
        "rtl": {"simulated": bool(rtl), "identical_to_unit": True if rtl else None},
    }
    return Comparison(name, frame, blinn_phong, seed, unit, rtl_image, flip_seed,
                      flip_blinn_phong, metrics, seconds)


def _json_safe(value):
    """``value`` with infinities as None (JSON has no infinity) and floats rounded to 9
    significant digits (stable across platforms' last bits)."""
    if isinstance(value, dict):
        return {key: _json_safe(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(item) for item in value]
    if isinstance(value, float):
        return None if not np.isfinite(value) else float(f"{value:.9g}")
    return value


def metrics_document(comparison):
    """The ``metrics.json`` object: the scene, size, configuration and metrics. ``psnr`` is
    null for identical images (infinite)."""
    frame = comparison.frame
    return _json_safe({"scene": comparison.name, "size": frame.size,
                       "config": frame.config.to_dict(), "lighting": frame.scene.to_dict(),
                       "outputs": "linear unorm codes of colour_bits; PNGs are sRGB-encoded "
                                  "8-bit", **comparison.metrics})


def comparison_files(comparison):
    """``{file name: bytes}``: ``blinn_phong.png``, ``seed.png``, ``unit.png`` (and
    ``rtl.png``), the full-size sRGB images; ``comparison.png`` (a, b, c side by side, the
    inset's square outlined), ``highlight.png`` (the inset, enlarged), ``difference.png``
    (c - b and c - a on one scale), ``difference_unit_seed.png`` (c - b on its own scale),
    ``flip.png`` (FLIP of c against b and against a) and ``metrics.json``."""
    frame = comparison.frame
    c_max = frame.config.colour_max
    mask = frame.shaded
    keys = ["blinn_phong", "seed", "unit"] + (["rtl"] if comparison.rtl is not None else [])
    srgb = {key: srgb8(getattr(comparison, key), c_max) for key in keys}
    files = {f"{key}.png": png_bytes(srgb[key]) for key in keys}
    centre = highlight_centre(frame) or (frame.size // 2, frame.size // 2)
    box = inset_box(centre, frame.size)
    shown = ["blinn_phong", "seed", "unit"]
    titles = [RENDERING_TITLES[key] for key in shown]
    files["comparison.png"] = comparison_figure([srgb[k] for k in shown], titles, box)
    files["highlight.png"] = inset_figure([srgb[k] for k in shown],
                                          [t + ", highlight" for t in titles], box)
    unit_seed = signed_difference(comparison.unit, comparison.seed, mask)
    unit_blinn = signed_difference(comparison.unit, comparison.blinn_phong, mask)
    files["difference.png"] = difference_figure(
        [unit_seed, unit_blinn], ["(c) - (b): the unit's rounding", "(c) - (a): and the seed "
                                  "lobe's approximation"], "output LSBs (signed, channel of "
                                                            "largest magnitude)")
    files["difference_unit_seed.png"] = difference_figure(
        [unit_seed], ["(c) - (b): the unit against the float seed formula"],
        "output LSBs (signed, channel of largest magnitude)")
    files["flip.png"] = flip_figure([comparison.flip_seed, comparison.flip_blinn_phong],
                                    ["FLIP, (c) against (b)", "FLIP, (c) against (a)"], mask)
    files["metrics.json"] = (json.dumps(metrics_document(comparison), indent=2,
                                        sort_keys=True) + "\n").encode("ascii")
    return files
