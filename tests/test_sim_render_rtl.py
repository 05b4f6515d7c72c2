import numpy as np
import pytest

from fxshade.model.lighting import LightingConfig
from fxshade.sim.render.gbuffer import scene_gbuffer
from fxshade.sim.render.scene import DEFAULT_SCENE, scene_from_dict
from fxshade.sim.render.shading import prepare, render_rtl, render_unit


def test_rtl_render_is_bit_identical_to_the_model():
    # Two lights, so that the second lane and the colour sum are exercised too.
    _, scene = scene_from_dict({"lights": [{"direction": [-0.45, 0.55, 0.7]},
                                           {"direction": [0.6, -0.2, 0.5],
                                            "colour": [0.3, 0.4, 1.0]}]})
    frame = prepare(scene_gbuffer("torus", 16), scene, LightingConfig(lights=2))
    unit = render_unit(frame)
    rtl = render_rtl(frame, unit)
    assert np.array_equal(rtl, unit) and unit.max() > 0


def test_rtl_refuses_large_images():
    frame = prepare(scene_gbuffer("sphere", 72), DEFAULT_SCENE, LightingConfig())
    with pytest.raises(ValueError, match="at most 64 x 64 pixels"):
        render_rtl(frame)
