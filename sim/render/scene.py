"""Scene descriptions: directional lights, a material and the ambient light, from flags or a
JSON file, and the unit's input codes for a frame.

A JSON scene file is an object with these keys (every key but ``geometry`` optional, with the
defaults of :data:`DEFAULT_SCENE`)::

    {
      "geometry": "sphere" | "torus" | "terrain" | "PATH.obj",
      "lights": [{"direction": [x, y, z], "colour": [r, g, b]}, ...],
      "material": {"ka": [r, g, b], "kd": [r, g, b], "ks": [r, g, b], "n": 64},
      "ambient": [r, g, b]
    }

Directions point from the surface towards the light in view space (``x`` right, ``y`` up,
``z`` towards the viewer) and are normalized here; 1 to 8 lights; colours and reflectances
are linear values in [0, 1] (rounded to the unit's colour codes ``k / (2**bits - 1)``); ``n``
is an integer shininess in [0, n_max]. A relative OBJ path is read from the JSON file's folder.
"""

import json
import math
import os
from dataclasses import dataclass

import numpy as np

from fxshade.model.fragments import quantize_directions
from fxshade.model.lighting import CHANNELS, lighting_fields

__all__ = ["Light", "Material", "Scene", "DEFAULT_SCENE", "VIEW", "load_scene",
           "scene_from_dict", "parse_light", "scene_fragments", "half_vector"]

#: The direction to the viewer (GL's infinite viewer, the camera looking down -z).
VIEW = np.array([0.0, 0.0, 1.0])

_MAX_LIGHTS = 8


def _triple(value, name, *, unit_range=False):
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 3:
        raise ValueError(f"{name} must be a list of 3 numbers, not {value!r}")
    out = []
    for item in value:
        if isinstance(item, bool) or not isinstance(item, (int, float)) or \
                not math.isfinite(item):
            raise ValueError(f"{name} must be a list of 3 finite numbers, not {value!r}")
        if unit_range and not 0 <= item <= 1:
            raise ValueError(f"{name} must lie in [0, 1] per channel, not {value!r}")
        out.append(float(item))
    return tuple(out)


@dataclass(frozen=True)
class Light:
    """A directional light: ``direction`` (unit, towards the light) and linear ``colour``."""
    direction: tuple
    colour: tuple = (1.0, 1.0, 1.0)

    def __post_init__(self):
        direction = np.array(_triple(self.direction, "direction"))
        length = float(np.linalg.norm(direction))
        if length == 0:
            raise ValueError("direction must not be the zero vector")
        direction = direction / length
        if np.linalg.norm(direction + VIEW) < 1e-6:
            raise ValueError("direction must not point away from the viewer, (0, 0, -1): its "
                             "half vector with the viewer is undefined")
        object.__setattr__(self, "direction", tuple(float(v) for v in direction))
        object.__setattr__(self, "colour", _triple(self.colour, "colour", unit_range=True))


@dataclass(frozen=True)
class Material:
    """Reflectances ``ka``, ``kd``, ``ks`` (linear, per channel, in [0, 1]) and shininess."""
    ka: tuple = (0.45, 0.25, 0.12)
    kd: tuple = (0.45, 0.25, 0.12)
    ks: tuple = (0.2, 0.2, 0.2)
    n: int = 64

    def __post_init__(self):
        for name in ("ka", "kd", "ks"):
            object.__setattr__(self, name, _triple(getattr(self, name), name, unit_range=True))
        if isinstance(self.n, bool) or not isinstance(self.n, (int, np.integer)) or self.n < 0:
            raise ValueError(f"n must be an integer >= 0, not {self.n!r}")


@dataclass(frozen=True)
class Scene:
    """Lights (1 to 8), a material and the ambient light ``ambient``."""
    lights: tuple = (Light((-0.45, 0.55, 0.7)),)
    material: Material = Material()
    ambient: tuple = (0.2, 0.2, 0.2)

    def __post_init__(self):
        lights = tuple(self.lights)
        if not 1 <= len(lights) <= _MAX_LIGHTS:
            raise ValueError(f"lights must hold 1 to {_MAX_LIGHTS} lights, not {len(lights)}")
        if not all(isinstance(light, Light) for light in lights):
            raise TypeError("lights must be Light objects")
        object.__setattr__(self, "lights", lights)
        if not isinstance(self.material, Material):
            raise TypeError(f"material must be a Material, not {type(self.material).__name__}")
        object.__setattr__(self, "ambient", _triple(self.ambient, "ambient", unit_range=True))

    def to_dict(self):
        return {"lights": [{"direction": list(light.direction), "colour": list(light.colour)}
                           for light in self.lights],
                "material": {"ka": list(self.material.ka), "kd": list(self.material.kd),
                             "ks": list(self.material.ks), "n": int(self.material.n)},
                "ambient": list(self.ambient)}


#: The default scene: one white light from the upper left, a clear highlight at n = 64.
DEFAULT_SCENE = Scene()


def _keyed(error, key):
    """``error`` (a ValueError or TypeError) with the JSON key path ``key`` in front."""
    return ValueError(f"{key}: {error}")


def scene_from_dict(data, where="scene"):
    """``(geometry or None, Scene)`` from a scene-file object; errors name the key.

    Raises
    ------
    ValueError
        For an unknown key or a value outside its range, naming the key (``lights[1].colour``).
    """
    if not isinstance(data, dict):
        raise ValueError(f"{where} must be a JSON object, not {type(data).__name__}")
    known = {"geometry", "lights", "material", "ambient"}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ValueError(f"{where}: unknown keys {', '.join(unknown)} (the keys are "
                         f"{', '.join(sorted(known))})")
    geometry = data.get("geometry")
    if geometry is not None and not isinstance(geometry, str):
        raise ValueError(f"{where}: geometry must be a scene name or an OBJ path, not "
                         f"{geometry!r}")
    lights = DEFAULT_SCENE.lights
    if "lights" in data:
        if not isinstance(data["lights"], list) or not 1 <= len(data["lights"]) <= _MAX_LIGHTS:
            raise ValueError(f"{where}: lights must be a list of 1 to {_MAX_LIGHTS} lights")
        lights = []
        for index, item in enumerate(data["lights"]):
            key = f"{where}: lights[{index}]"
            if not isinstance(item, dict) or set(item) - {"direction", "colour"} or \
                    "direction" not in item:
                raise ValueError(f"{key} must be an object with the keys direction and "
                                 f"(optionally) colour, not {item!r}")
            try:
                lights.append(Light(item["direction"], item.get("colour", (1.0, 1.0, 1.0))))
            except (ValueError, TypeError) as error:
                raise _keyed(error, key) from None
    material = DEFAULT_SCENE.material
    if "material" in data:
        values = data["material"]
        if not isinstance(values, dict) or set(values) - {"ka", "kd", "ks", "n"}:
            raise ValueError(f"{where}: material must be an object with the keys ka, kd, ks "
                             f"and n, not {values!r}")
        try:
            material = Material(**{**material.__dict__, **values})
        except (ValueError, TypeError) as error:
            raise _keyed(error, f"{where}: material") from None
    try:
        scene = Scene(tuple(lights), material, data.get("ambient", DEFAULT_SCENE.ambient))
    except (ValueError, TypeError) as error:
        raise _keyed(error, where) from None
    return geometry, scene


def load_scene(path):
    """``(geometry, Scene)`` of the JSON scene file ``path``; a relative OBJ geometry is
    resolved against the file's folder.

    Raises
    ------
    ValueError
        For invalid JSON (naming the line) or a bad key (naming it), or no ``geometry``.
    """
    name = os.path.basename(os.fspath(path))
    with open(path, encoding="utf-8") as file:
        try:
            data = json.load(file)
        except json.JSONDecodeError as error:
            raise ValueError(f"{name}: invalid JSON at line {error.lineno}: {error.msg}") \
                from None
    geometry, scene = scene_from_dict(data, name)
    if geometry is None:
        raise ValueError(f"{name}: geometry is required (sphere, torus, terrain or an OBJ path)")
    if geometry.lower().endswith(".obj") and not os.path.isabs(geometry):
        geometry = os.path.join(os.path.dirname(os.fspath(path)), geometry)
    return geometry, scene


def parse_light(text, flag="--light"):
    """A :class:`Light` from ``X,Y,Z`` or ``X,Y,Z:R,G,B`` (direction, optional colour)."""
    direction, _, colour = text.partition(":")

    def numbers(part):
        try:
            return [float(v) for v in part.split(",")]
        except ValueError:
            raise ValueError(f"{flag} must be X,Y,Z or X,Y,Z:R,G,B, not {text!r}") from None
    try:
        return Light(numbers(direction), numbers(colour) if colour else (1.0, 1.0, 1.0))
    except ValueError as error:
        raise ValueError(f"{flag} {text!r}: {error}") from None


def half_vector(direction):
    """``normalize(L + V)`` for the unit light direction ``direction``."""
    half = np.asarray(direction, dtype=np.float64) + VIEW
    return half / np.linalg.norm(half)


def scene_fragments(normal_codes, scene, config):
    """The unit's inputs ``{field: int64 codes}`` of the frame: the normals ``normal_codes``
    (``(count, 3)``) and the scene's lights and material, constant over the fragments.

    ``L`` and ``H = normalize(L + V)`` are rounded to the direction format. A configuration
    with more light lanes than the scene has lights gets black lights in the rest (``lc = 0``,
    which adds exactly nothing).

    Raises
    ------
    ValueError
        If the scene has more lights than ``config.lights`` or ``n`` exceeds ``n_max``.
    """
    count = len(normal_codes)
    if len(scene.lights) > config.lights:
        raise ValueError(f"the scene has {len(scene.lights)} lights and the configuration "
                         f"{config.lights} (lights): give the unit at least as many")
    if scene.material.n > config.n_max:
        raise ValueError(f"the material's n ({scene.material.n}) exceeds the configuration's "
                         f"n_max ({config.n_max})")
    fields, _ = lighting_fields(config)
    fmt = config.direction_format
    values = {f"n{axis}": normal_codes[:, i] for i, axis in enumerate("xyz")}
    for index in range(config.lights):
        if index < len(scene.lights):
            light = scene.lights[index]
            direction, colour = np.array(light.direction), light.colour
        else:
            direction, colour = VIEW, (0.0, 0.0, 0.0)
        l_codes = quantize_directions(direction[None], fmt)[0]
        h_codes = quantize_directions(half_vector(direction)[None], fmt)[0]
        lc = config.colour_codes(colour)
        for i, axis in enumerate("xyz"):
            values[f"l{index}{axis}"] = l_codes[i]
            values[f"h{index}{axis}"] = h_codes[i]
        for i, c in enumerate(CHANNELS):
            values[f"lc{index}{c}"] = lc[i]
    material = scene.material
    for name in ("ka", "kd", "ks"):
        codes = config.colour_codes(getattr(material, name))
        values.update({f"{name}{c}": codes[i] for i, c in enumerate(CHANNELS)})
    ambient = config.colour_codes(scene.ambient)
    values.update({f"la{c}": ambient[i] for i, c in enumerate(CHANNELS)})
    values["n"] = material.n
    return {name: np.ascontiguousarray(np.broadcast_to(np.int64(values[name]), (count,)))
            if np.ndim(values[name]) == 0 else np.ascontiguousarray(values[name], np.int64)
            for name in fields}
