"""Rendered highlights: a lit sphere and a close-up of its highlight, per lobe.

The scene is fixed so that images are comparable and deterministic: an orthographic camera
looking down ``-z`` (``V = +z``), a unit sphere filling the image, and a directional light
``LIGHT``. Each pixel's normal ``N`` gives ``c = N.H``; the specular term is the lobe of
``c``. The ``unit`` lobe rounds ``c`` to the nearest code of the configuration's cos format
and runs the bit-accurate datapath, exactly as the hardware would see the geometry.
"""

import numpy as np

from fxshade.model import DatapathConfig, blinn, evaluate, schlick

__all__ = ["LIGHT", "RENDER_LOBES", "sphere_normals", "closeup_normals", "specular",
           "shade"]


#: Direction towards the light (normalized).
LIGHT = np.array([-0.45, 0.55, 1.0]) / np.linalg.norm([-0.45, 0.55, 1.0])
_VIEW = np.array([0.0, 0.0, 1.0])
_HALF = (LIGHT + _VIEW) / np.linalg.norm(LIGHT + _VIEW)

RENDER_LOBES = ("blinn", "unit", "schlick")


def sphere_normals(size):
    """Normals of the sphere at the pixel centres of a ``size`` x ``size`` image, and the
    mask of pixels that see it (normals outside the mask are NaN)."""
    if isinstance(size, bool) or not isinstance(size, int) or not 8 <= size <= 4096:
        raise ValueError(f"size must be an int in [8, 4096], not {size!r}")
    axis = (np.arange(size) + 0.5) / size * 2.0 - 1.0
    x, y = np.meshgrid(axis, -axis)
    return _normals(x, y)


def closeup_normals(size, n):
    """Normals of a square window around the highlight's centre (``N = H``), scaled to the
    lobe: its half-width is 1.25 times the sine of the angle at which the seed lobe ends,
    ``acos(1 - 16/n)``, and the whole sphere when that angle reaches 90 degrees."""
    if not n > 0:
        raise ValueError(f"n must be > 0, not {n!r}")
    end = np.arccos(max(-1.0, 1.0 - 16.0 / n))
    half = 1.0 if end >= np.pi / 2 else min(1.0, 1.25 * np.sin(end))
    axis = (np.arange(size) + 0.5) / size * 2.0 - 1.0
    x, y = np.meshgrid(_HALF[0] + half * axis, _HALF[1] - half * axis)
    return _normals(x, y)


def _normals(x, y):
    r2 = x * x + y * y
    mask = r2 < 1.0
    z = np.sqrt(np.where(mask, 1.0 - r2, np.nan))
    normals = np.stack([np.where(mask, x, np.nan), np.where(mask, y, np.nan), z], axis=-1)
    return normals, mask


def specular(normals, n, lobe, config=None):
    """The specular lobe at each normal (0 outside the sphere).

    Parameters
    ----------
    normals : ndarray, shape (..., 3)
    n : float
        The exponent; for ``unit`` a value of ``config.n``.
    lobe : str
        ``blinn`` (float ``cos^n``), ``unit`` (the bit-accurate datapath, raw output) or
        ``schlick`` (float).
    config : DatapathConfig, optional
        For ``unit``.
    """
    c = np.nan_to_num(normals @ _HALF, nan=0.0)
    if lobe == "blinn":
        return blinn(c, n)
    if lobe == "schlick":
        return schlick(c, n)
    if lobe == "unit":
        config = DatapathConfig() if config is None else config
        n_code = config.n.quantize(n)
        if config.n.to_float(n_code) != n:
            raise ValueError(f"n must be a value of the n format {config.n}, not {n!r}")
        codes = config.cos.quantize(c)
        return config.out.fmt.to_float(evaluate(codes, n_code, config))
    raise ValueError(f"lobe must be one of {', '.join(RENDER_LOBES)}, not {lobe!r}")


def shade(normals, mask, spec):
    """A grey image in [0, 1]: ambient, Lambert and the specular term, sRGB-like gamma."""
    lambert = np.clip(np.nan_to_num(normals @ LIGHT, nan=0.0), 0.0, 1.0)
    value = 0.04 + 0.5 * lambert + 0.6 * spec * lambert
    value = np.clip(value, 0.0, 1.0) ** (1 / 2.2)
    return np.where(mask, value, 0.0)
