"""Image metrics of a rendering against a reference, over the shaded pixels.

Errors are in the unit's output LSBs (linear codes). FLIP (NVIDIA's perceptual difference,
``flip_evaluator``, LDR mode at its default 67 pixels per degree) compares the sRGB-encoded
images (:func:`fxshade.sim.render.encode.to_srgb`, not rounded to 8 bits, so that the PNG
encoding adds nothing); its statistics are over the shaded pixels only (the background is
identical in both and would dilute the mean).
"""

import numpy as np

from .encode import to_srgb

__all__ = ["flip_map", "flip_stats", "psnr", "lsb_errors", "distinct_levels", "largest_step",
           "banding", "highlight_centre", "highlight_mask", "FLIP_MARGIN"]

#: Pixels kept around the shaded region when FLIP is computed on a crop: more than the radius
#: of FLIP's largest filter at 67 pixels per degree (the feature detectors', 9 pixels), so the
#: map inside the region is that of the whole image.
FLIP_MARGIN = 24


def flip_map(reference, test, colour_max, mask=None):
    """The FLIP error map (float32 ``(height, width)``, 0 to 1) of ``test`` against
    ``reference``, both in output LSBs. With ``mask``, FLIP runs on the mask's bounding box
    widened by :data:`FLIP_MARGIN` and the map is 0 elsewhere."""
    import flip_evaluator
    height, width = reference.shape[:2]
    rows, cols = slice(0, height), slice(0, width)
    if mask is not None and mask.any():
        r = np.flatnonzero(mask.any(axis=1))
        c = np.flatnonzero(mask.any(axis=0))
        rows = slice(max(0, r[0] - FLIP_MARGIN), min(height, r[-1] + 1 + FLIP_MARGIN))
        cols = slice(max(0, c[0] - FLIP_MARGIN), min(width, c[-1] + 1 + FLIP_MARGIN))
    ref = np.ascontiguousarray(to_srgb(reference[rows, cols], colour_max))
    got = np.ascontiguousarray(to_srgb(test[rows, cols], colour_max))
    error, _, _ = flip_evaluator.evaluate(ref, got, "LDR", applyMagma=False,
                                          computeMeanError=False)
    full = np.zeros((height, width), dtype=np.float32)
    full[rows, cols] = np.asarray(error, dtype=np.float32).reshape(ref.shape[:2])
    return full


def flip_stats(error_map, mask):
    """``{flip_mean, flip_p50, flip_p95, flip_p99}`` of the FLIP map over ``mask``."""
    values = error_map[mask].astype(np.float64)
    if not values.size:
        return {"flip_mean": 0.0, "flip_p50": 0.0, "flip_p95": 0.0, "flip_p99": 0.0}
    p50, p95, p99 = np.percentile(values, [50, 95, 99])
    return {"flip_mean": float(values.mean()), "flip_p50": float(p50), "flip_p95": float(p95),
            "flip_p99": float(p99)}


def psnr(reference, test, colour_max, mask):
    """PSNR in dB of ``test`` against ``reference`` (output LSBs) over the channels of the
    pixels of ``mask``: ``10 log10(C**2 / MSE)``; ``inf`` when they are equal."""
    diff = (np.asarray(test, dtype=np.float64) - reference)[mask]
    mse = float(np.mean(diff * diff)) if diff.size else 0.0
    return float("inf") if mse == 0 else float(10 * np.log10(colour_max ** 2 / mse))


def lsb_errors(reference, test, mask):
    """``{max_lsb, mean_lsb}``: the largest and the mean ``|test - reference|`` in LSBs over
    every channel of the pixels of ``mask``."""
    diff = np.abs(np.asarray(test, dtype=np.float64) - reference)[mask]
    if not diff.size:
        return {"max_lsb": 0.0, "mean_lsb": 0.0}
    return {"max_lsb": float(diff.max()), "mean_lsb": float(diff.mean())}


def distinct_levels(values):
    """The number of distinct values."""
    return int(np.unique(np.asarray(values)).size)


def largest_step(profile):
    """The largest ``|difference|`` between neighbours of a 1-D profile (0 for fewer than 2)."""
    profile = np.asarray(profile, dtype=np.float64)
    return float(np.abs(np.diff(profile)).max()) if profile.size > 1 else 0.0


def highlight_centre(frame):
    """``(row, col)`` of the shaded pixel whose normal is nearest the first light's half vector
    (the peak of its lobe), or None if nothing is shaded."""
    from .scene import half_vector
    pixels = frame.normals.pixels
    if not len(pixels):
        return None
    codes = frame.normals.codes.astype(np.float64)
    cos = codes @ half_vector(frame.scene.lights[0].direction) / np.linalg.norm(codes, axis=1)
    index = int(pixels[int(np.argmax(cos))])
    return divmod(index, frame.size)


def highlight_mask(frame, spread=4.0):
    """Bool ``(size, size)``: the shaded pixels of the first light's highlight,
    ``(1 - N^.H) n < spread``; at the default 4 the seed lobe ``(1 - (1 - N^.H) n/16)**16``
    is above ``0.75**16``, 1 % of its peak (it ends at 16)."""
    from .scene import half_vector
    codes = frame.normals.codes.astype(np.float64)
    cos = codes @ half_vector(frame.scene.lights[0].direction) / np.linalg.norm(codes, axis=1)
    lit = (1 - cos) * max(frame.scene.material.n, 1) < spread
    mask = np.zeros(frame.size * frame.size, dtype=bool)
    mask[frame.normals.pixels[lit]] = True
    return mask.reshape(frame.size, frame.size)


def banding(frame, image, reference):
    """Banding of the highlight of the first light in ``image`` (codes), beside the rounded
    ``reference`` (LSBs) for scale.

    The highlight is :func:`highlight_mask` (the lobe above 1 % of its peak); the profile is the row
    through :func:`highlight_centre`, over the contiguous run of highlight pixels around it.

    Returns
    -------
    dict
        ``levels`` and ``levels_reference`` (``{r, g, b}``: distinct output codes in the
        highlight, of ``image`` and of the reference rounded to codes), ``max_step_lsb`` and
        ``max_step_reference_lsb`` (``{r, g, b}``: the largest step between neighbours along
        the profile), ``centre`` ``[row, col]``, ``profile_cols`` ``[first, last]`` and
        ``highlight_pixels``.
    """
    from fxshade.model.lighting import CHANNELS
    centre = highlight_centre(frame)
    region = highlight_mask(frame)
    result = {"highlight_pixels": int(region.sum()), "centre": None, "profile_cols": None,
              "levels": {}, "levels_reference": {}, "max_step_lsb": {},
              "max_step_reference_lsb": {}}
    if centre is None or not region.any():
        return result
    row, col = centre
    line = region[row]
    first = col
    while first > 0 and line[first - 1]:
        first -= 1
    last = col
    while last + 1 < len(line) and line[last + 1]:
        last += 1
    rounded = np.floor(np.asarray(reference) + 0.5)
    result.update(centre=[int(row), int(col)], profile_cols=[int(first), int(last)])
    for k, c in enumerate(CHANNELS):
        result["levels"][c] = distinct_levels(image[..., k][region])
        result["levels_reference"][c] = distinct_levels(rounded[..., k][region])
        result["max_step_lsb"][c] = largest_step(image[row, first:last + 1, k])
        result["max_step_reference_lsb"][c] = largest_step(rounded[row, first:last + 1, k])
    return result
