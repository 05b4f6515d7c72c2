"""Wavefront OBJ meshes: ``v``, ``vn`` and ``f`` records, polygons fan-triangulated.

Other records (``vt``, ``o``, ``g``, ``s``, ``usemtl``, ``mtllib``, comments) are ignored.
Face corners are ``v``, ``v/vt``, ``v//vn`` or ``v/vt/vn`` with 1-based or negative
(relative) indices. When the file gives every corner a normal, the mesh's vertices are the
distinct (position, normal) pairs; otherwise the normals are area-weighted vertex normals
computed from the faces (:func:`fxshade.sim.render.meshes.vertex_normals`).
"""

import os

import numpy as np

from .meshes import Mesh, vertex_normals

__all__ = ["load_obj", "parse_obj"]


def load_obj(path):
    """The :class:`~fxshade.sim.render.meshes.Mesh` of the OBJ file ``path``.

    Raises
    ------
    ValueError
        For a malformed record, naming the file and the line; for a file without faces.
    OSError
        If the file cannot be read.
    """
    with open(path, encoding="utf-8", errors="replace") as file:
        return parse_obj(file.read(), os.path.basename(os.fspath(path)))


def _numbers(parts, count, where, record):
    if len(parts) < count:
        raise ValueError(f"{where}: '{record}' needs {count} numbers, got {len(parts)}")
    try:
        values = [float(p) for p in parts[:count]]
    except ValueError:
        raise ValueError(f"{where}: '{record}' has a non-numeric value in "
                         f"{' '.join(parts[:count])!r}") from None
    if not all(np.isfinite(values)):
        raise ValueError(f"{where}: '{record}' has a non-finite value")
    return values


def _index(text, count, where, what):
    try:
        value = int(text)
    except ValueError:
        raise ValueError(f"{where}: the {what} index {text!r} is not an integer") from None
    if value == 0 or not -count <= value <= count:
        raise ValueError(f"{where}: the {what} index {value} is out of range (there are "
                         f"{count} so far; indices are 1-based, or negative from the end)")
    return value - 1 if value > 0 else count + value


def parse_obj(text, name="<obj>"):
    """The mesh of OBJ source ``text``; errors name ``name`` and the line (see
    :func:`load_obj`)."""
    positions, normals, faces = [], [], []
    for number, line in enumerate(text.splitlines(), start=1):
        parts = line.split("#", 1)[0].split()
        if not parts:
            continue
        record, rest = parts[0], parts[1:]
        where = f"{name} line {number}"
        if record == "v":
            positions.append(_numbers(rest, 3, where, "v"))
        elif record == "vn":
            normals.append(_numbers(rest, 3, where, "vn"))
        elif record == "f":
            if len(rest) < 3:
                raise ValueError(f"{where}: 'f' needs at least 3 vertices, got {len(rest)}")
            corners = []
            for corner in rest:
                fields = corner.split("/")
                if len(fields) > 3 or fields[0] == "":
                    raise ValueError(f"{where}: the face corner {corner!r} is not v, v/vt, "
                                     f"v//vn or v/vt/vn")
                vertex = _index(fields[0], len(positions), where, "vertex")
                normal = None
                if len(fields) == 3 and fields[2] != "":
                    normal = _index(fields[2], len(normals), where, "normal")
                corners.append((vertex, normal))
            faces.append((number, corners))
        elif record in ("vt", "vp", "o", "g", "s", "usemtl", "mtllib", "l", "p"):
            continue
        else:
            raise ValueError(f"{where}: unknown record {record!r} (expected v, vn, f or one "
                             f"of vt, o, g, s, usemtl, mtllib)")
    if not faces:
        raise ValueError(f"{name}: the file has no faces ('f' records)")
    positions = np.array(positions, dtype=np.float64)
    with_normals = all(n is not None for _, corners in faces for _, n in corners)
    triangles, pairs = [], {}
    for _, corners in faces:
        if with_normals:
            keys = [pairs.setdefault(corner, len(pairs)) for corner in corners]
        else:
            keys = [vertex for vertex, _ in corners]
        triangles += [(keys[0], keys[k], keys[k + 1]) for k in range(1, len(keys) - 1)]
    triangles = np.array(triangles, dtype=np.int64)
    if with_normals:
        order = sorted(pairs, key=pairs.get)
        vertex_positions = positions[[v for v, _ in order]]
        vertex_normal = np.array(normals, dtype=np.float64)[[n for _, n in order]]
        length = np.linalg.norm(vertex_normal, axis=1)
        if (length == 0).any():
            index = int(np.flatnonzero(length == 0)[0])
            line = _normal_line(text, order[index][1])
            raise ValueError(f"{name} line {line}: the normal 'vn' is the zero vector")
        return Mesh(vertex_positions, vertex_normal / length[:, None], triangles)
    return Mesh(positions, vertex_normals(positions, triangles), triangles)


def _normal_line(text, normal_index):
    """The line number of the ``normal_index``-th (0-based) ``vn`` record."""
    seen = -1
    for number, line in enumerate(text.splitlines(), start=1):
        parts = line.split("#", 1)[0].split()
        if parts and parts[0] == "vn":
            seen += 1
            if seen == normal_index:
                return number
    return 0
