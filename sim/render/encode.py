"""Display encoding: the unit's outputs are *linear* unorm codes (``k / C`` of linear light,
``C = 2**colour_bits - 1``); for a screen they are encoded with the sRGB transfer function
(IEC 61966-2-1) and rounded to 8 bits.

PNGs are written by Pillow with no metadata (no time stamp), so the same image gives the same
bytes.
"""

import io

import numpy as np

__all__ = ["srgb_encode", "to_srgb", "srgb8", "png_bytes"]


def srgb_encode(linear):
    """The sRGB transfer function of linear values in [0, 1] (clipped), float64."""
    x = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def to_srgb(lsb, colour_max):
    """sRGB float32 in [0, 1] (FLIP's LDR input) of an image in output LSBs."""
    return srgb_encode(np.asarray(lsb, dtype=np.float64) / colour_max).astype(np.float32)


def srgb8(lsb, colour_max):
    """uint8 sRGB of an image in output LSBs: the display encoding of the PNGs."""
    return np.rint(srgb_encode(np.asarray(lsb, dtype=np.float64) / colour_max) * 255).astype(
        np.uint8)


def png_bytes(image):
    """PNG bytes of a uint8 ``(height, width, 3)`` image (or ``(height, width)``), no metadata."""
    from PIL import Image
    buffer = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(image)).save(buffer, format="PNG", optimize=False)
    return buffer.getvalue()
