"""G-buffers: per pixel the interpolated (not renormalized) normal and the coverage mask, and
their normals as codes of a lighting configuration.

A G-buffer depends on the geometry and the image size only, never on the unit's widths, so it
is built once per process and scene (:func:`scene_gbuffer` keeps the last few in memory).
:func:`normal_codes` then quantizes it for one configuration, handling explicitly the normals
whose length the unit does not accept.
"""

import functools
import hashlib
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .meshes import sphere_mesh, terrain_mesh, torus_mesh
from .raster import fit_to_screen, rasterize

__all__ = ["GBuffer", "NormalCodes", "BUILTIN_SCENES", "check_size", "mesh_gbuffer",
           "scene_gbuffer", "obj_gbuffer", "geometry_gbuffer", "normal_codes"]

#: The scenes built in, by name.
BUILTIN_SCENES = {"sphere": sphere_mesh, "torus": torus_mesh, "terrain": terrain_mesh}

#: The sizes accepted, in pixels per side.
SIZE_RANGE = (8, 4096)


@dataclass(frozen=True, eq=False)
class GBuffer:
    """The geometry of a frame.

    Attributes
    ----------
    normals : ndarray, shape (size, size, 3)
        The interpolated vertex normals (shorter than 1 between vertices); 0 outside the mask.
    mask : ndarray of bool, shape (size, size)
        Pixels covered by the geometry.
    """
    normals: np.ndarray
    mask: np.ndarray

    @property
    def size(self):
        return self.mask.shape[0]

    @property
    def lengths(self):
        """``|N|`` per pixel (0 outside the mask)."""
        return np.linalg.norm(self.normals, axis=-1)


def check_size(size, name="size"):
    """``size`` if it is an int in :data:`SIZE_RANGE`, else ValueError naming ``name``."""
    low, high = SIZE_RANGE
    if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or \
            not low <= size <= high:
        raise ValueError(f"{name} must be an int in [{low}, {high}], not {size!r}")
    return int(size)


def mesh_gbuffer(mesh, size):
    """The G-buffer of ``mesh`` (:class:`~fxshade.sim.render.meshes.Mesh`) fitted into a
    ``size`` x ``size`` image (:func:`~fxshade.sim.render.raster.fit_to_screen`)."""
    size = check_size(size)
    screen = fit_to_screen(mesh.positions, size)
    normals, mask = rasterize(screen, mesh.triangles, mesh.normals, size)
    normals.setflags(write=False)
    mask.setflags(write=False)
    return GBuffer(normals, mask)


@functools.lru_cache(maxsize=1)
def _geometry_hash():
    """A hash of the source that a G-buffer depends on (this module, the meshes, the OBJ
    reader and the rasterizer), so that a disk-cached G-buffer never outlives its code."""
    digest = hashlib.sha256()
    for name in ("gbuffer.py", "meshes.py", "obj.py", "raster.py"):
        digest.update((Path(__file__).parent / name).read_bytes())
    return digest.hexdigest()[:16]


def _disk_cached(key, build, cache_dir):
    """``build()``'s G-buffer, stored under the build cache's ``render/`` folder by ``key``
    (``cache_dir`` False: not on disk). A cache that cannot be written is skipped."""
    if cache_dir is False:
        return build()
    from fxshade.sim.tools.cache import cache_root
    try:
        folder = cache_root(cache_dir) / "render"
        folder.mkdir(exist_ok=True)
    except (ValueError, OSError):
        return build()
    path = folder / f"{hashlib.sha256((key + _geometry_hash()).encode()).hexdigest()[:24]}.npz"
    try:
        with np.load(path) as data:
            return _frozen(data["normals"], data["mask"])
    except (OSError, KeyError, ValueError):
        pass
    gbuffer = build()
    temporary = None
    try:
        handle, temporary = tempfile.mkstemp(dir=folder, suffix=".tmp")
        with os.fdopen(handle, "wb") as file:
            np.savez(file, normals=gbuffer.normals, mask=gbuffer.mask)
        os.replace(temporary, path)
    except OSError:
        if temporary is not None and os.path.exists(temporary):
            os.unlink(temporary)
    return gbuffer


def _frozen(normals, mask):
    normals, mask = np.array(normals, dtype=np.float64), np.array(mask, dtype=bool)
    normals.setflags(write=False)
    mask.setflags(write=False)
    return GBuffer(normals, mask)


@functools.lru_cache(maxsize=16)
def scene_gbuffer(name, size, cache_dir=False):
    """The G-buffer of the built-in scene ``name`` (:data:`BUILTIN_SCENES`) at ``size``,
    cached in memory (read-only arrays) and, unless ``cache_dir`` is False, on disk in the
    build cache (:func:`fxshade.sim.tools.cache.cache_root` of ``cache_dir``; None for the
    default folder).

    Raises
    ------
    ValueError
        For an unknown scene or a size outside :data:`SIZE_RANGE`.
    """
    if name not in BUILTIN_SCENES:
        raise ValueError(f"scene must be one of {', '.join(BUILTIN_SCENES)}, not {name!r}")
    size = check_size(size)
    return _disk_cached(f"{name}:{size}", lambda: mesh_gbuffer(BUILTIN_SCENES[name](), size),
                        cache_dir)


def obj_gbuffer(path, size, cache_dir=False):
    """The G-buffer of the OBJ file ``path`` (:func:`~fxshade.sim.render.obj.load_obj`),
    cached in memory (and on disk, as :func:`scene_gbuffer`) by the file's content.

    Raises
    ------
    ValueError
        For a malformed file (naming its line) or a bad size.
    OSError
        If the file cannot be read.
    """
    with open(path, "rb") as file:
        data = file.read()
    return _obj_gbuffer(hashlib.sha256(data).hexdigest(), data, os.path.basename(str(path)),
                        check_size(size), cache_dir)


@functools.lru_cache(maxsize=4)
def _obj_gbuffer(digest, data, name, size, cache_dir):
    from .obj import parse_obj
    mesh = parse_obj(data.decode("utf-8", errors="replace"), name)
    return _disk_cached(f"obj:{digest}:{size}", lambda: mesh_gbuffer(mesh, size), cache_dir)


def geometry_gbuffer(geometry, size, cache_dir=None):
    """The G-buffer of ``geometry``: a built-in scene's name or the path of an OBJ file."""
    if geometry in BUILTIN_SCENES:
        return scene_gbuffer(geometry, size, cache_dir)
    if str(geometry).lower().endswith(".obj"):
        return obj_gbuffer(geometry, size, cache_dir)
    raise ValueError(f"the geometry must be one of {', '.join(BUILTIN_SCENES)} or an .obj "
                     f"file, not {geometry!r}")


@dataclass(frozen=True, eq=False)
class NormalCodes:
    """The normals of a G-buffer as codes of a configuration's normal format.

    Attributes
    ----------
    pixels : ndarray of int64
        Flat indices (``row * size + col``) of the pixels shaded: the mask less the pixels
        whose normal is the zero vector.
    codes : ndarray of int64, shape (len(pixels), 3)
        Their normals' codes; every length lies in ``[length_min, length_max]``.
    rescaled_short, rescaled_long : int
        Normals shorter than ``length_min`` (longer than ``length_max``) rescaled to it.
    dropped : int
        Covered pixels left unshaded because their interpolated normal vanishes.
    """
    pixels: np.ndarray
    codes: np.ndarray
    rescaled_short: int
    rescaled_long: int
    dropped: int

    def to_dict(self):
        return {"shaded": int(len(self.pixels)), "rescaled_short": self.rescaled_short,
                "rescaled_long": self.rescaled_long, "dropped": self.dropped}


def normal_codes(gbuffer, config):
    """Quantize the G-buffer's normals to ``config`` (a LightingConfig).

    The interpolated length is kept (the unit normalizes it away) where it lies in
    ``[length_min, length_max]``; a shorter or longer normal is rescaled to the nearer end,
    and counted. Rounding to codes moves a length by up to ``sqrt(3)/2`` LSB, so a normal
    whose codes leave the accepted range (in the exact ``N.N`` the unit computes) is rounded
    again from a length one LSB further inside, until it lies inside: quantization never
    pushes a length above ``length_max`` or below ``length_min``.
    """
    normals = gbuffer.normals.reshape(-1, 3)
    flat_mask = gbuffer.mask.reshape(-1)
    length = np.linalg.norm(normals, axis=1)
    zero = flat_mask & ~(length > 0)
    pixels = np.flatnonzero(flat_mask & (length > 0))
    vectors, length = normals[pixels], length[pixels]
    # Lengths within float rounding of an end are not counted as rescaled.
    short = length < config.length_min * (1 - 1e-9)
    long = length > config.length_max * (1 + 1e-9)
    target = np.clip(length, config.length_min, config.length_max)
    unit = vectors / length[:, None]
    fmt = config.normal_format
    lsb = fmt.lsb
    rsqrt = config.rsqrt
    codes = np.empty((len(pixels), 3), dtype=np.int64)
    todo = np.arange(len(pixels))
    for step in range(64):
        scaled = unit[todo] * target[todo, None]
        trial = fmt.quantize(scaled, name="normal")
        x = (trial * trial).sum(axis=1)
        high, low = x > rsqrt.x_max_code, x < rsqrt.x_min_code
        good = ~(high | low)
        codes[todo[good]] = trial[good]
        target[todo[high]] -= lsb
        target[todo[low]] += lsb
        todo = todo[~good]
        if not len(todo):
            break
    else:
        raise AssertionError(f"{len(todo)} normals could not be quantized into the length range")
    return NormalCodes(pixels, codes, int(short.sum()), int(long.sum()), int(zero.sum()))
