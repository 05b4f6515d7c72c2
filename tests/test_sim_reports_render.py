"""The lit-sphere renders of the report: the unit's picture is the bit-accurate model's."""


import numpy as np
import pytest

from fxshade.sim.reports import render


def test_render_unit_is_the_bit_accurate_model():
    normals, mask = render.closeup_normals(32, 64)
    unit = render.specular(normals, 64.0, "unit")
    blinn = render.specular(normals, 64.0, "blinn")
    assert mask.any() and unit.max() > 0.9
    assert np.abs(unit - blinn)[mask].max() < 0.05
    assert render.shade(normals, mask, unit).max() <= 1.0
    for n in (1, 8, 16, 1000):
        normals_n, mask_n = render.closeup_normals(32, n)
        unit_n = render.specular(normals_n, float(n), "unit")
        # The window holds the highlight's centre and reaches into its tail.
        assert unit_n.max() > 0.9 and unit_n[mask_n].min() < 0.5 * unit_n.max()
    with pytest.raises(ValueError, match="lobe must be one of"):
        render.specular(normals, 64.0, "phong")
    with pytest.raises(ValueError, match="size must be"):
        render.sphere_normals(4)
