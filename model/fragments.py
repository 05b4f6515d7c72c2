"""Test inputs of the fragment-lighting unit: corner fragments and random ones, biased to where
the output is hard.

Uniform codes would mostly test the refusal of normals outside the length range and unlit
fragments; :func:`random_fragments` draws normals of accepted lengths in every direction, light
vectors mostly above the surface, half of the half vectors near the normal (where the highlight
is, within the lobe's lit range ``(1 - cos) n < 16``) and a share of saturated colours.
:func:`stress_fragments` draws where the error is largest (the steepest part of the lobe, just
below saturation), which random colours rarely reach.
"""

import itertools
import math
from fractions import Fraction

import numpy as np

from .lighting import CHANNELS, check_fragments, lighting_fields

__all__ = ["corner_fragments", "random_fragments", "stress_fragments", "quantize_directions"]

_AXES = ("x", "y", "z")


def _unit(vectors):
    return vectors / np.linalg.norm(vectors, axis=-1, keepdims=True)


def quantize_directions(vectors, fmt):
    """Codes of ``fmt`` nearest to the float vectors (``(count, 3)``), saturated."""
    return np.clip(np.rint(vectors * 2.0 ** fmt.frac_bits), fmt.min_code,
                   fmt.max_code).astype(np.int64)


def _random_directions(rng, count):
    return _unit(rng.normal(size=(count, 3)))


def _tilted(rng, axis, one_minus_cos):
    """Unit vectors at ``acos(1 - one_minus_cos)`` from the unit vectors ``axis``, in a random
    azimuth."""
    other = _unit(np.cross(axis, _random_directions(rng, len(axis))))
    cos = 1.0 - one_minus_cos
    sin = np.sqrt(np.maximum(0.0, 1.0 - cos * cos))
    return axis * cos[:, None] + other * sin[:, None]


def _normals(rng, count, config):
    fmt = config.normal_format
    # Lengths kept inside the range by the quantization's reach (sqrt(3)/2 LSB).
    margin = 1.0 * 2.0 ** -fmt.frac_bits
    low = config.length_min + margin
    high = max(low, config.length_max - margin)
    lengths = rng.uniform(low, high, size=count)
    lengths[: count // 8] = low
    lengths[count // 8: count // 4] = high
    rng.shuffle(lengths)
    return _random_directions(rng, count) * lengths[:, None]


def _assemble(normal_codes, lights, material, config):
    """The input dict from ``(count, 3)`` normal codes, per-light ``(L, H, colour)`` code arrays
    and ``{name: codes}`` of the material and ambient fields."""
    inputs = {f"n{axis}": normal_codes[:, i] for i, axis in enumerate(_AXES)}
    for light, (l_codes, h_codes, colour) in enumerate(lights):
        inputs.update({f"l{light}{axis}": l_codes[:, i] for i, axis in enumerate(_AXES)})
        inputs.update({f"h{light}{axis}": h_codes[:, i] for i, axis in enumerate(_AXES)})
        inputs.update({f"lc{light}{c}": colour[:, i] for i, c in enumerate(CHANNELS)})
    inputs.update(material)
    formats, _ = lighting_fields(config)
    return {name: np.ascontiguousarray(inputs[name], dtype=np.int64) for name in formats}


def _check_count_seed(count, seed):
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 0:
        raise ValueError(f"count must be an int >= 0, not {count!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an int >= 0, not {seed!r}")
    return int(count), int(seed)


def random_fragments(config, count, seed=0, *, highlight_fraction=0.5):
    """``count`` random fragments of ``config``, as ``{field: int64 codes}``.

    Normals in every direction with lengths across the accepted range (an eighth each at its
    ends, within an LSB); each light's ``L`` above the surface (``N.L > 0``) for seven eighths
    of the fragments; ``H`` near the normal for ``highlight_fraction`` of them (``(1 - N^.H) n``
    uniform in [0, 20], beyond the lobe's lit range ``(1 - cos) n < 16``), else the half vector
    of ``L`` and a random viewer; colour codes uniform, a sixteenth of each saturated at the
    largest code; ``n`` uniform in [0, n_max], an eighth each at 0 and n_max. The same
    ``seed`` and ``count`` give the same fragments; configurations that differ only in their
    widths get the same geometry, quantized to their formats.

    Raises
    ------
    ValueError
        For a negative or non-integer ``count`` or ``seed``, or ``highlight_fraction`` outside
        [0, 1].
    """
    count, seed = _check_count_seed(count, seed)
    if not 0 <= highlight_fraction <= 1:
        raise ValueError(f"highlight_fraction must lie in [0, 1], not {highlight_fraction!r}")
    return _draw(config, count, seed, highlight_fraction, stress=False)


def stress_fragments(config, count, seed=0):
    """``count`` fragments of ``config`` where the unit's error is largest, as
    ``{field: int64 codes}``.

    The output saturates at 1.0, so the largest error is just below it, where the specular
    term dominates and the lobe is steepest: there an error ``dc`` of the cos moves the output
    by about ``C n dc`` LSBs (``d(lobe)/d(cos) = n lobe / t``, and ``ks lc s(n) lobe`` is
    at most 1), whatever the normalization. So every light's ``L`` is above the surface (but
    where its quantization moves a grazing one onto it), ``H`` lies within ``(1 - N^.H) n``
    uniform in [0, 1] of the normal, ``n`` is ``n_max`` for half of the fragments and
    uniform in [n_max / 2, n_max] for the rest, ``ks`` is full and each light's colour
    ``lc = C / (lights s(n) u)`` with ``u`` uniform in [1, 5/4] (full where that is above
    ``C``), so that the specular sum at the peak lies within the top fifth of the output
    range; ``kd``, ``ka`` and ``la`` are uniform in [0, C / 8], which moves where the output
    rounds.
    The geometry of the normals is that of :func:`random_fragments`; the same ``seed`` and
    ``count`` give the same fragments.

    Raises
    ------
    ValueError
        For a negative or non-integer ``count`` or ``seed``.
    """
    count, seed = _check_count_seed(count, seed)
    return _draw(config, count, seed, 1.0, stress=True)


def _draw(config, count, seed, highlight_fraction, stress):
    """The fragments of :func:`random_fragments` or, with ``stress``, of
    :func:`stress_fragments`: the same random draws, in the same order."""
    rng = np.random.default_rng(seed)
    normal = _normals(rng, count, config)
    normal_codes = quantize_directions(normal, config.normal_format)
    axis = _unit(normal_codes.astype(np.float64))
    n = rng.integers(0, config.n_max, size=count, endpoint=True)
    n[: count // 8] = 0
    n[count // 8: count // 4] = config.n_max
    rng.shuffle(n)
    if stress:
        n = np.where(np.arange(count) % 2 == 0, config.n_max,
                     config.n_max - n * (config.n_max - config.n_max // 2) // config.n_max)
    c_max = config.colour_max

    def colours(size):
        codes = rng.integers(0, c_max, size=(size, 3), endpoint=True)
        codes[rng.random(size) < 1 / 16] = c_max
        return codes

    lights = []
    for _ in range(config.lights):
        direction = _random_directions(rng, count)
        # Half start below the surface; three quarters of those flipped: 7/8 above.
        below = np.sum(direction * axis, axis=1) < 0
        flip = below & (rng.random(count) < (1.0 if stress else 3 / 4))
        direction[flip] = -direction[flip]
        viewer = _random_directions(rng, count)
        half = _unit(direction + viewer + 1e-9 * axis)
        near = rng.random(count) < highlight_fraction
        spread = rng.uniform(0.0, 1.0 if stress else 20.0, size=count) / np.maximum(n, 1)
        half[near] = _tilted(rng, axis[near], np.minimum(spread[near], 2.0))
        fmt = config.direction_format
        lights.append((quantize_directions(direction, fmt), quantize_directions(half, fmt),
                       colours(count)))
    material = {}
    for name in ("ka", "kd", "ks", "la"):
        codes = colours(count)
        material.update({f"{name}{c}": codes[:, i] for i, c in enumerate(CHANNELS)})
    material["n"] = n
    if stress:
        _stress_colours(rng, lights, material, n, config)
    inputs = _assemble(normal_codes, lights, material, config)
    check_fragments(inputs, config)
    return inputs


def _stress_colours(rng, lights, material, n, config):
    """The colours of :func:`stress_fragments`, in place: ``ks`` full, ``lc`` that brings the
    specular sum just below saturation, ``kd``, ``ka`` and ``la`` small."""
    c_max = config.colour_max
    count = len(n)
    lobe = config.lobe
    factor = lobe.normalization.factor(n.astype(np.float64)) if lobe.normalization.enabled \
        else np.ones(count)
    for _, _, colour in lights:
        u = rng.uniform(1.0, 1.25, size=(count, 3))
        colour[...] = np.clip(np.rint(c_max / (config.lights * factor[:, None] * u)), 1, c_max)
    for name in ("ka", "kd", "la"):
        for c in CHANNELS:
            material[f"{name}{c}"] = rng.integers(0, c_max // 8, size=count, endpoint=True)
    for c in CHANNELS:
        material[f"ks{c}"] = np.full(count, c_max, dtype=np.int64)


def _perpendicular(codes, fmt):
    """Integer codes of ``fmt`` exactly perpendicular to the integer vector ``codes``
    (``N.L == 0``), of the length nearest to 1 that a few lattice points around the real unit
    perpendicular offer; None if none is within 1/16 of unit length.

    The integer vectors perpendicular to ``N = (a, b, c)`` form a lattice with the basis
    ``(b, -a, 0) / d`` and ``(s c, t c, -d)`` (``N`` divided by its gcd, ``d = gcd(a, b) = s a +
    t b``); its Lagrange-reduced basis gives the points nearest to any target in the plane.
    """
    a, b, c = (int(v) for v in codes)
    g = math.gcd(a, b, c)
    a, b, c = a // g, b // g, c // g
    if a == 0 and b == 0:
        v1, v2 = (1, 0, 0), (0, 1, 0)
    else:
        d, s, t = _egcd(a, b)
        v1, v2 = (b // d, -a // d, 0), (s * c, t * c, -d)
    v1, v2 = _lagrange(v1, v2)
    one = 1 << fmt.frac_bits
    axis = _unit(np.array([a, b, c], dtype=np.float64))
    helper = np.array([1.0, 0, 0]) if abs(axis[0]) < 0.9 else np.array([0, 1.0, 0])
    target = _unit(np.cross(axis, helper)) * one
    gram = np.array([[_dot(v1, v1), _dot(v1, v2)], [_dot(v1, v2), _dot(v2, v2)]], dtype=float)
    alpha = np.linalg.solve(gram, [float(np.dot(v1, target)), float(np.dot(v2, target))])
    best = None
    for i, j in itertools.product(range(-2, 3), repeat=2):
        k1, k2 = int(round(alpha[0])) + i, int(round(alpha[1])) + j
        vector = tuple(k1 * p + k2 * q for p, q in zip(v1, v2))
        if not all(fmt.holds(v) for v in vector) or not any(vector):
            continue
        error = abs(math.sqrt(_dot(vector, vector)) / one - 1)
        if best is None or error < best[0]:
            best = (error, vector)
    if best is None or best[0] > 1 / 16:
        return None
    return np.array(best[1], dtype=np.int64)


def _dot(u, v):
    return sum(p * q for p, q in zip(u, v))


def _egcd(a, b):
    """``(d, s, t)`` with ``d = gcd(a, b) = s a + t b > 0``."""
    s0, s1, t0, t1 = 1, 0, 0, 1
    while b:
        q = a // b
        a, b = b, a - q * b
        s0, s1 = s1, s0 - q * s1
        t0, t1 = t1, t0 - q * t1
    return (a, s0, t0) if a > 0 else (-a, -s0, -t0)


def _lagrange(u, v):
    """The Lagrange (Gauss) reduction of the basis ``u, v`` of a two-dimensional lattice."""
    while True:
        if _dot(u, u) > _dot(v, v):
            u, v = v, u
        mu = round(Fraction(_dot(u, v), _dot(u, u)))
        if mu == 0:
            return u, v
        v = tuple(q - mu * p for p, q in zip(u, v))


def _normal_at(direction, length, config):
    """The codes of the normal ``direction * length``, nudged by LSBs of length into the
    accepted range where the rounding of the components leaves it."""
    fmt, rsqrt = config.normal_format, config.rsqrt
    lsb = 2.0 ** -fmt.frac_bits
    for step in range(64):
        for target in (length + step * lsb, length - step * lsb):
            codes = quantize_directions(direction[None] * target, fmt)[0]
            if rsqrt.x_min_code <= int(np.sum(codes * codes)) <= rsqrt.x_max_code:
                return codes
    raise ValueError(f"no normal of length {length} in the format {fmt}")


def corner_fragments(config):
    """The corner fragments of ``config``, as ``{field: int64 codes}``.

    Normals along an axis, the diagonal and a skew direction, each at the shortest and the
    longest accepted length; ``L`` grazing (``N.L`` exactly zero wherever the formats hold a
    perpendicular within 1/16 of unit length, which the axis and the diagonal always do;
    and the grazing ``L`` one LSB either way along ``N``'s largest component), along ``N``
    and opposite; ``H`` along ``N``, at the edge of the lit range of ``n_max`` and grazing;
    ``n`` at 0, 1 and ``n_max``; the colours (every material and light colour alike) all
    zero, all full and mixed. Every light gets the same ``L`` and ``H``.
    """
    dfmt = config.direction_format
    normals, l_vectors, h_vectors = [], [], []
    directions = [np.array([0, 0, 1.0]), _unit(np.array([1.0, 1.0, 1.0])),
                  _unit(np.array([1.0, -2.0, 0.5]))]
    lengths = [_normal_at(direction, length, config)
               for length in (config.length_min, config.length_max) for direction in directions]
    for codes in lengths:
        axis = _unit(codes.astype(np.float64))
        perpendicular = _perpendicular(codes, dfmt)
        if perpendicular is None:
            # No exact one near unit length: the nearest codes to the real perpendicular.
            helper = np.array([1.0, 0, 0]) if abs(axis[0]) < 0.9 else np.array([0, 1.0, 0])
            perpendicular = quantize_directions(_unit(np.cross(axis, helper))[None], dfmt)[0]
        along = quantize_directions(axis[None], dfmt)[0]
        # (1 - cos) n_max = 16, or H opposite N where n_max < 8 lights every direction.
        edge = quantize_directions(_tilted(np.random.default_rng(0), axis[None],
                                           np.array([min(2.0, 16.0 / config.n_max)]))[:1],
                                   dfmt)[0]
        candidates_l = [perpendicular, along, -along]
        # One LSB either side of grazing.
        for sign in (1, -1):
            nudged = perpendicular.copy()
            k = int(np.argmax(np.abs(codes)))
            nudged[k] += sign * (1 if codes[k] > 0 else -1)
            candidates_l.append(nudged)
        for l_codes, h_codes in itertools.product(candidates_l, (along, edge, perpendicular)):
            normals.append(codes)
            l_vectors.append(l_codes)
            h_vectors.append(h_codes)
    base = len(normals)
    c_max = config.colour_max
    colour_sets = [(0, 0, 0), (c_max, c_max, c_max), (c_max, c_max // 2, 1)]
    rows = []
    for index, n_code, colour in itertools.product(range(base), (0, 1, config.n_max),
                                                   colour_sets):
        rows.append((index, n_code, colour))
    count = len(rows)
    normal_codes = np.array([normals[i] for i, _, _ in rows], dtype=np.int64)
    l_codes = np.array([l_vectors[i] for i, _, _ in rows], dtype=np.int64)
    h_codes = np.array([h_vectors[i] for i, _, _ in rows], dtype=np.int64)
    colour = np.array([c for _, _, c in rows], dtype=np.int64)
    lights = [(l_codes, h_codes, colour) for _ in range(config.lights)]
    material = {}
    for name in ("ka", "kd", "ks", "la"):
        material.update({f"{name}{c}": colour[:, i] for i, c in enumerate(CHANNELS)})
    material["n"] = np.array([n for _, n, _ in rows], dtype=np.int64)
    inputs = _assemble(normal_codes, lights, material, config)
    assert len(inputs["n"]) == count
    check_fragments(inputs, config)
    return inputs
