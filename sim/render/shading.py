"""A frame rendered four ways, all in the unit's output LSBs (linear colour codes, ``C`` =
``2**colour_bits - 1`` is 1.0):

(a) :func:`render_blinn_phong`: float64 Blinn-Phong, the exact normalization of ``N``, the
    lobe ``max(0, N^.H)**n`` and the same normalization factor ``s(n)`` and gating
    (``N^.L > 0``) as the unit, so that (a) against (b) shows the lobe approximation only;
(b) :func:`render_seed`: the float seed formula,
    :func:`fxshade.model.lighting.lighting_reference`;
(c) :func:`render_unit`: the bit-accurate unit,
    :func:`fxshade.model.lighting.lighting_evaluate`, on the quantized G-buffer;
(d) :func:`render_rtl`: the Verilator-simulated RTL on the same codes, which must equal (c).

Every rendering shades the same fragments (:func:`prepare`); pixels outside the mask are 0.
"""

from dataclasses import dataclass

import numpy as np

from fxshade.model.errors import FxshadeError
from fxshade.model.lighting import CHANNELS, check_fragments, lighting_evaluate, \
    lighting_reference

from .gbuffer import normal_codes
from .scene import scene_fragments

__all__ = ["Frame", "prepare", "render_unit", "render_seed", "render_blinn_phong",
           "render_rtl", "float_lighting", "RTL_SIZE_MAX"]

#: The largest image side simulated through Verilator (its fragments stream one per clock).
RTL_SIZE_MAX = 64


@dataclass(frozen=True, eq=False)
class Frame:
    """The fragments of one frame.

    Attributes
    ----------
    size : int
    config : LightingConfig
    scene : Scene
    normals : NormalCodes
        The shaded pixels and how many normals were rescaled or dropped.
    inputs : dict
        ``{field: int64 codes}`` of the unit, one per shaded pixel, checked.
    """
    size: int
    config: object
    scene: object
    normals: object
    inputs: dict

    def image(self, channels):
        """``(size, size, 3)`` float64 (or int64) image of per-fragment ``{r, g, b}`` values,
        0 outside the shaded pixels."""
        values = np.stack([channels[c] for c in CHANNELS], axis=1)
        image = np.zeros((self.size * self.size, 3), dtype=values.dtype)
        image[self.normals.pixels] = values
        return image.reshape(self.size, self.size, 3)

    @property
    def shaded(self):
        """Bool ``(size, size)``: the pixels shaded."""
        mask = np.zeros(self.size * self.size, dtype=bool)
        mask[self.normals.pixels] = True
        return mask.reshape(self.size, self.size)


def prepare(gbuffer, scene, config):
    """The :class:`Frame` of ``gbuffer`` lit by ``scene`` for ``config`` (a LightingConfig)."""
    normals = normal_codes(gbuffer, config)
    inputs = check_fragments(scene_fragments(normals.codes, scene, config), config)
    return Frame(gbuffer.size, config, scene, normals, inputs)


def render_unit(frame, threads=None):
    """(c): int64 ``(size, size, 3)`` colour codes of the bit-accurate unit."""
    return frame.image(lighting_evaluate(frame.inputs, frame.config, threads=threads,
                                         checked=True))


def render_seed(frame):
    """(b): float64 ``(size, size, 3)`` in LSBs, the float seed formula (saturated)."""
    return frame.image(lighting_reference(frame.inputs, frame.config))


def render_blinn_phong(frame):
    """(a): float64 ``(size, size, 3)`` in LSBs, float Blinn-Phong (saturated)."""
    return frame.image(float_lighting(frame.inputs, frame.config,
                                      lambda c, n: np.maximum(c, 0.0) ** n))


def float_lighting(inputs, config, lobe):
    """The unit's formula in float64 on input codes with the lobe ``lobe(c, n)`` (``c = N^.H``
    clamped to at most 1, ``n`` float), times the configuration's normalization ``s(n)``:
    ``{r, g, b}`` in output LSBs, saturated to ``[0, C]``
    (:func:`~fxshade.model.lighting.lighting_reference` with that lobe)."""
    return lighting_reference(inputs, config, lobe=lambda c, n: lobe(np.minimum(c, 1.0), n))


def render_rtl(frame, unit_image=None, *, cache_dir=None):
    """(d): int64 ``(size, size, 3)`` colour codes of the RTL, simulated by Verilator (the
    harness is built on first use and cached), checked bit for bit against (c).

    Parameters
    ----------
    frame : Frame
        At most :data:`RTL_SIZE_MAX` pixels a side.
    unit_image : ndarray, optional
        (c), if already rendered.

    Raises
    ------
    ValueError
        For a frame larger than :data:`RTL_SIZE_MAX` a side.
    FxshadeError
        If the RTL's output differs from the bit-accurate model anywhere (naming the first
        pixel and both colours), or the simulation fails.
    """
    if frame.size > RTL_SIZE_MAX:
        raise ValueError(f"the RTL is simulated for images of at most {RTL_SIZE_MAX} x "
                         f"{RTL_SIZE_MAX} pixels (--size), not {frame.size}")
    from fxshade.hdl.lighting_units import Light
    from fxshade.sim.verify.cosim import build_unit, simulate
    build = build_unit(Light(frame.config), cache_dir=cache_dir)
    outputs, report = simulate(build, frame.inputs)
    if report.vectors != len(frame.normals.pixels):
        raise FxshadeError(f"the RTL returned {report.vectors} colours for "
                           f"{len(frame.normals.pixels)} fragments")
    rtl = frame.image(outputs)
    unit = render_unit(frame) if unit_image is None else unit_image
    differ = np.any(rtl != unit, axis=-1)
    if differ.any():
        row, col = (int(v) for v in np.argwhere(differ)[0])
        raise FxshadeError(f"the RTL differs from the bit-accurate model at {int(differ.sum())} "
                           f"pixels; first at row {row}, column {col}: RTL "
                           f"{rtl[row, col].tolist()}, model {unit[row, col].tolist()}")
    return rtl
