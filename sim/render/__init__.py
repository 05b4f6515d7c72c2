"""Rendered scenes through the fragment-lighting unit.

Geometry becomes G-buffers (:mod:`.raster`, :mod:`.meshes`, :mod:`.obj`, :mod:`.gbuffer`),
a scene description gives the lights and the material (:mod:`.scene`), and :mod:`.shading`
renders a frame three ways (float Blinn-Phong, the float seed formula, the bit-accurate unit)
and a fourth through the Verilator-simulated RTL. :mod:`.encode` turns linear outputs into
sRGB PNGs, :mod:`.metrics` measures (FLIP, PSNR, LSB errors, banding), :mod:`.figures` draws
the comparison figures and :mod:`.quality` is the cheap per-configuration score.
"""
