"""A vectorized triangle rasterizer: orthographic, barycentric interpolation, depth test.

The camera looks down ``-z`` (the viewer at ``+z``, GL's infinite viewer ``V = (0, 0, 1)``);
pixel ``(row, col)`` has its centre at ``x = (col + 0.5)``, ``y = (row + 0.5)`` in screen
units, row 0 at the top. Attributes are interpolated linearly in screen space (exact for an
orthographic camera) and are *not* renormalized: an interpolated unit normal is shorter
than 1 between vertices, as a rasterizer hands it to a fragment shader.
"""

import numpy as np

__all__ = ["rasterize", "fit_to_screen"]

#: Candidate pixels tested at once (bounds the memory of a chunk, ~100 MB).
_CHUNK_CANDIDATES = 1 << 21


def fit_to_screen(positions, size, margin=0.05):
    """Screen coordinates ``(count, 3)`` of ``positions`` (``x`` right, ``y`` up, ``z`` to the
    viewer) for a ``size`` x ``size`` image: the x-y bounding box centred and scaled
    uniformly to fill the image but ``margin`` of it on every side; screen ``y`` points down.
    """
    positions = np.asarray(positions, dtype=np.float64)
    low, high = positions[:, :2].min(axis=0), positions[:, :2].max(axis=0)
    centre = (low + high) / 2
    extent = max(float((high - low).max()), 1e-300)
    scale = size * (1 - 2 * margin) / extent
    screen = np.empty_like(positions)
    screen[:, 0] = size / 2 + (positions[:, 0] - centre[0]) * scale
    screen[:, 1] = size / 2 - (positions[:, 1] - centre[1]) * scale
    screen[:, 2] = positions[:, 2] * scale
    return screen


def rasterize(screen, triangles, attributes, size):
    """Rasterize triangles and interpolate per-vertex attributes at the covered pixels.

    Parameters
    ----------
    screen : ndarray, shape (vertices, 3)
        Screen positions (:func:`fit_to_screen`): column, row (both in pixels) and depth,
        larger nearer the viewer.
    triangles : ndarray of int, shape (count, 3)
        Vertex indices.
    attributes : ndarray, shape (vertices, k)
        Interpolated with the barycentric weights of each pixel centre.
    size : int
        The image is ``size`` x ``size``.

    Returns
    -------
    values : ndarray, shape (size, size, k)
        The nearest triangle's interpolated attributes; 0 where no triangle covers.
    mask : ndarray of bool, shape (size, size)
        Covered pixels.

    Notes
    -----
    A pixel centre on an edge shared by two triangles belongs to both; the depth test keeps
    the nearer, and on equal depth the lower triangle index, so the result is deterministic.
    Degenerate (zero-area) triangles are skipped.
    """
    screen = np.asarray(screen, dtype=np.float64)
    triangles = np.asarray(triangles, dtype=np.int64)
    attributes = np.asarray(attributes, dtype=np.float64)
    corners = screen[triangles]  # (count, 3, 3)
    x0, y0 = corners[:, 0, 0], corners[:, 0, 1]
    x1, y1 = corners[:, 1, 0], corners[:, 1, 1]
    x2, y2 = corners[:, 2, 0], corners[:, 2, 1]
    area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
    col_lo = np.maximum(0, np.ceil(corners[:, :, 0].min(axis=1) - 0.5)).astype(np.int64)
    col_hi = np.minimum(size - 1, np.floor(corners[:, :, 0].max(axis=1) - 0.5)).astype(np.int64)
    row_lo = np.maximum(0, np.ceil(corners[:, :, 1].min(axis=1) - 0.5)).astype(np.int64)
    row_hi = np.minimum(size - 1, np.floor(corners[:, :, 1].max(axis=1) - 0.5)).astype(np.int64)
    width, height = col_hi - col_lo + 1, row_hi - row_lo + 1
    keep = (np.abs(area) > 1e-12) & (width > 0) & (height > 0)
    index = np.flatnonzero(keep)
    counts = (width * height)[index]
    depth = np.full(size * size, -np.inf)
    owner = np.full(size * size, -1, dtype=np.int64)
    weights = np.zeros((size * size, 3))
    ends = np.cumsum(counts)
    start = 0
    while start < len(index):
        base = ends[start - 1] if start else 0
        stop = max(start + 1, int(np.searchsorted(ends, base + _CHUNK_CANDIDATES, "right")))
        _chunk(index[start:stop], counts[start:stop], corners, area, col_lo, row_lo, width,
               size, depth, owner, weights)
        start = stop
    covered = owner >= 0
    values = np.zeros((size * size, attributes.shape[1]))
    vertex = triangles[owner[covered]]
    w = weights[covered]
    values[covered] = sum(w[:, k, None] * attributes[vertex[:, k]] for k in range(3))
    return values.reshape(size, size, -1), covered.reshape(size, size)


def _chunk(tri, counts, corners, area, col_lo, row_lo, width, size, depth, owner, weights):
    """Test the candidate pixels of the triangles ``tri`` and update the buffers in place."""
    which = np.repeat(tri, counts)
    offsets = np.cumsum(counts) - counts
    local = np.arange(len(which)) - np.repeat(offsets, counts)
    col = col_lo[which] + local % width[which]
    row = row_lo[which] + local // width[which]
    px, py = col + 0.5, row + 0.5
    c = corners[which]
    a = area[which]
    # Barycentric weights from the edge functions, relative to the signed area.
    w0 = ((c[:, 1, 0] - px) * (c[:, 2, 1] - py) - (c[:, 2, 0] - px) * (c[:, 1, 1] - py)) / a
    w1 = ((c[:, 2, 0] - px) * (c[:, 0, 1] - py) - (c[:, 0, 0] - px) * (c[:, 2, 1] - py)) / a
    w2 = 1.0 - w0 - w1
    inside = (w0 >= 0) & (w1 >= 0) & (w2 >= 0)
    if not inside.any():
        return
    which, pixel = which[inside], (row * size + col)[inside]
    w = np.stack([w0[inside], w1[inside], w2[inside]], axis=1)
    z = (w * c[inside][:, :, 2]).sum(axis=1)
    # Per pixel the nearest candidate; ties to the lowest triangle index.
    order = np.lexsort((which, -z, pixel))
    pixel, which, z, w = pixel[order], which[order], z[order], w[order]
    first = np.ones(len(pixel), dtype=bool)
    first[1:] = pixel[1:] != pixel[:-1]
    pixel, which, z, w = pixel[first], which[first], z[first], w[first]
    better = (z > depth[pixel]) | ((z == depth[pixel]) & (which < owner[pixel]))
    pixel = pixel[better]
    depth[pixel] = z[better]
    owner[pixel] = which[better]
    weights[pixel] = w[better]
