"""The built-in scenes' triangle meshes, with exact (or height-field) vertex normals.

Each function returns a :class:`Mesh` in view space: ``x`` right, ``y`` up, ``z`` towards the
viewer (the camera of :mod:`.raster` looks down ``-z``).
"""

from dataclasses import dataclass

import numpy as np

__all__ = ["Mesh", "sphere_mesh", "torus_mesh", "terrain_mesh", "rotation_x",
           "vertex_normals"]


@dataclass(frozen=True)
class Mesh:
    """A triangle mesh.

    Attributes
    ----------
    positions : ndarray, shape (vertices, 3)
    normals : ndarray, shape (vertices, 3)
        Unit vertex normals.
    triangles : ndarray of int64, shape (count, 3)
        Vertex indices, counter-clockwise seen from outside.
    """
    positions: np.ndarray
    normals: np.ndarray
    triangles: np.ndarray

    def rotated(self, matrix):
        """The mesh with positions and normals multiplied by the rotation ``matrix``."""
        return Mesh(self.positions @ matrix.T, self.normals @ matrix.T, self.triangles)


def rotation_x(degrees):
    """The rotation about ``x`` by ``degrees`` (positive turns ``+y`` towards ``+z``)."""
    a = np.radians(degrees)
    return np.array([[1.0, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])


def _rotation_y(degrees):
    a = np.radians(degrees)
    return np.array([[np.cos(a), 0, np.sin(a)], [0, 1.0, 0], [-np.sin(a), 0, np.cos(a)]])


def _grid_triangles(rows, cols, wrap_cols):
    """Two triangles per cell of a ``rows`` x ``cols`` vertex grid (row-major), the columns
    closed into a ring when ``wrap_cols``."""
    r, c = np.meshgrid(np.arange(rows - 1), np.arange(cols if wrap_cols else cols - 1),
                       indexing="ij")
    r, c = r.ravel(), c.ravel()
    right = (c + 1) % cols
    a, b = r * cols + c, r * cols + right
    d, e = (r + 1) * cols + c, (r + 1) * cols + right
    return np.concatenate([np.stack([a, d, b], 1), np.stack([b, d, e], 1)]).astype(np.int64)


def _check_segments(value, name, low):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or \
            not low <= value <= 4096:
        raise ValueError(f"{name} must be an int in [{low}, 4096], not {value!r}")


def sphere_mesh(stacks=16, slices=32):
    """A unit UV sphere, its pole tilted 20 degrees towards the viewer, vertex normals equal to
    the positions (exact).

    Raises
    ------
    ValueError
        For ``stacks`` below 2 or ``slices`` below 3.
    """
    _check_segments(stacks, "stacks", 2)
    _check_segments(slices, "slices", 3)
    theta = np.linspace(0, np.pi, stacks + 1)  # from the north pole (+y)
    phi = np.linspace(0, 2 * np.pi, slices, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    positions = np.stack([np.sin(t) * np.sin(p), np.cos(t), np.sin(t) * np.cos(p)], -1)
    positions = positions.reshape(-1, 3)
    mesh = Mesh(positions, positions.copy(), _grid_triangles(stacks + 1, slices, True))
    return mesh.rotated(rotation_x(20.0))


def torus_mesh(major=1.0, minor=0.4, rings=48, sides=24, tilt=55.0):
    """A torus about ``y`` (radii ``major`` and ``minor``), tilted ``tilt`` degrees about
    ``x`` so that its hole shows, with exact vertex normals.

    Raises
    ------
    ValueError
        For ``0 < minor < major`` violated, ``rings`` or ``sides`` below 3.
    """
    if not 0 < minor < major:
        raise ValueError(f"minor and major must satisfy 0 < minor < major, not {minor} and "
                         f"{major}")
    _check_segments(rings, "rings", 3)
    _check_segments(sides, "sides", 3)
    u = np.linspace(0, 2 * np.pi, rings, endpoint=False)   # around the axis
    v = np.linspace(0, 2 * np.pi, sides, endpoint=False)   # around the tube
    uu, vv = np.meshgrid(u, v, indexing="ij")
    normals = np.stack([np.cos(vv) * np.cos(uu), np.sin(vv), np.cos(vv) * np.sin(uu)], -1)
    centres = np.stack([major * np.cos(uu), np.zeros_like(uu), major * np.sin(uu)], -1)
    positions = (centres + minor * normals).reshape(-1, 3)
    normals = normals.reshape(-1, 3)
    # Rows are rings (closed), columns sides (closed): wrap both.
    triangles = _grid_triangles(rings + 1, sides, True)
    triangles = np.where(triangles >= rings * sides, triangles - rings * sides, triangles)
    mesh = Mesh(positions, normals, triangles)
    return mesh.rotated(_rotation_y(20.0)).rotated(rotation_x(tilt))


def vertex_normals(positions, triangles):
    """Area-weighted vertex normals: the normalized sum of the (unnormalized, so area-weighted)
    face normals ``(b - a) x (c - a)`` of the triangles around each vertex; a vertex whose
    sum vanishes gets ``(0, 0, 1)``."""
    positions = np.asarray(positions, dtype=np.float64)
    a, b, c = (positions[triangles[:, k]] for k in range(3))
    face = np.cross(b - a, c - a)
    total = np.zeros_like(positions)
    for k in range(3):
        np.add.at(total, triangles[:, k], face)
    length = np.linalg.norm(total, axis=1, keepdims=True)
    return np.where(length > 0, total / np.where(length > 0, length, 1), [0.0, 0.0, 1.0])


def terrain_mesh(vertical_exaggeration=3.0, tilt=-50.0, step=1):
    """The height field of matplotlib's sample ``jacksboro_fault_dem.npz`` (a digital
    elevation model, metres on a grid of 1/1200 degree), tilted ``tilt`` degrees about ``x``
    so that its relief shows, with vertex normals from the heights (central differences).

    Parameters
    ----------
    vertical_exaggeration : float
        Heights are multiplied by this (relief at true scale is faint from afar).
    tilt : float
    step : int
        Keep every ``step``-th sample in each direction.
    """
    from matplotlib import cbook
    data = cbook.get_sample_data("jacksboro_fault_dem.npz")
    elevation = np.asarray(data["elevation"], dtype=np.float64)[::step, ::step]
    latitude = np.radians((float(data["ymin"]) + float(data["ymax"])) / 2)
    # Metres per sample: a degree of latitude is ~111.32 km, of longitude cos(latitude) less.
    dy = float(data["dy"]) * step * 111_320.0
    dx = float(data["dx"]) * step * 111_320.0 * np.cos(latitude)
    rows, cols = elevation.shape
    height = (elevation - elevation.mean()) * vertical_exaggeration
    x = (np.arange(cols) - (cols - 1) / 2) * dx
    y = ((rows - 1) / 2 - np.arange(rows)) * dy  # row 0 is north
    xx, yy = np.meshgrid(x, y)
    dz_dy, dz_dx = np.gradient(height, -dy, dx)
    normals = np.stack([-dz_dx, -dz_dy, np.ones_like(height)], -1).reshape(-1, 3)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    positions = np.stack([xx, yy, height], -1).reshape(-1, 3)
    mesh = Mesh(positions, normals, _grid_triangles(rows, cols, False))
    return mesh.rotated(rotation_x(tilt))
