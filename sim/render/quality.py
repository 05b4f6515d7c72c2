"""The rendered-image quality of a lighting configuration, cheap enough for a sweep.

:func:`scene_quality` renders the built-in scenes with the default lights and material
through the bit-accurate unit and the float seed formula and scores them with FLIP. It is
deterministic, takes and returns plain picklable values, and keeps the G-buffers (which do not
depend on the widths) in memory per process and on disk in the build cache, so that a worker
pays for them once and later runs not at all.
"""

import math

from fxshade.model.lighting import LightingConfig

from .gbuffer import BUILTIN_SCENES, check_size, scene_gbuffer
from .metrics import flip_map, flip_stats, lsb_errors, psnr
from .scene import DEFAULT_SCENE
from .shading import prepare, render_seed, render_unit

__all__ = ["scene_quality", "compare_images"]


def compare_images(frame, test, reference, error_map=None):
    """``{flip_mean, flip_p50, flip_p95, flip_p99, psnr, max_lsb, mean_lsb}`` of the image
    ``test`` against ``reference`` (output LSBs) over the frame's shaded pixels; FLIP computed
    unless its map ``error_map`` is given."""
    mask = frame.shaded
    c_max = frame.config.colour_max
    if error_map is None:
        error_map = flip_map(reference, test, c_max, mask)
    return {**flip_stats(error_map, mask), "psnr": psnr(reference, test, c_max, mask),
            **lsb_errors(reference, test, mask)}


def scene_quality(config, *, scenes=("sphere", "torus", "terrain"), size=256):
    """-> {"flip_mean": float, "scenes": {name: {"flip_mean", "flip_p50", "flip_p95",
    "flip_p99", "psnr", "max_lsb", "mean_lsb"}}}: the bit-accurate unit of
    `config` (a LightingConfig) against the float seed formula, per scene with the
    default lights and material, and the mean over the scenes of the mean FLIP.

    FLIP statistics are over each scene's shaded pixels; ``psnr`` is in dB against the peak
    ``C`` (``inf`` for identical images), ``max_lsb`` and ``mean_lsb`` the absolute error in
    output LSBs over every channel.

    Raises
    ------
    TypeError
        If ``config`` is not a LightingConfig.
    ValueError
        For an unknown scene, no scenes, a size outside [8, 4096], or a configuration whose
        ``n_max`` is below the default material's ``n``.
    """
    if not isinstance(config, LightingConfig):
        raise TypeError(f"config must be a LightingConfig, not {type(config).__name__}")
    if isinstance(scenes, str):
        scenes = (scenes,)
    scenes = tuple(scenes)
    if not scenes:
        raise ValueError("scenes must name at least one of " + ", ".join(BUILTIN_SCENES))
    for name in scenes:
        if name not in BUILTIN_SCENES:
            raise ValueError(f"scenes must be among {', '.join(BUILTIN_SCENES)}, not {name!r}")
    size = check_size(size)
    results = {}
    for name in scenes:
        frame = prepare(scene_gbuffer(name, size, None), DEFAULT_SCENE, config)
        results[name] = compare_images(frame, render_unit(frame, threads=1),
                                       render_seed(frame))
    mean = math.fsum(r["flip_mean"] for r in results.values()) / len(results)
    return {"flip_mean": mean, "scenes": results}
