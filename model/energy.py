"""Energy of H-based lobes: the directional-hemispherical reflectance ``R(n, theta_L)``.

For a BRDF ``f(n, N.H)`` that depends on the half vector only, lit from ``L`` at the angle
``theta_L`` to the normal,

    R(n, theta_L) = integral over the upper hemisphere of V of f(n, N.H) (N.V) dw_V,

the fraction of the incident irradiance that leaves the surface. Energy conservation asks
``R <= 1`` for every ``L``. This module evaluates ``R`` by a quadrature over the half vector
that is exact in azimuth and converges quickly in elevation:

* With ``H`` at the polar angle ``theta_H`` and azimuth ``phi`` about ``N`` (``phi = 0`` towards
  ``L``), ``V = 2 (L.H) H - L`` and ``dw_V = 4 (L.H) dw_H``. ``N.V = 2 (L.H) cos(theta_H) -
  cos(theta_L)`` is positive exactly for ``cos(phi) > x = -cot(theta_L) cot(2 theta_H)``, and
  the integrand ``4 (L.H) (N.V)`` is a quadratic in ``cos(phi)``: its integral over the visible
  arc ``|phi| < arccos(x)`` is the closed form :func:`ring_weight`, ``G(c)``, with
  ``c = cos(theta_H)``.
* What is left is ``R = integral_0^1 f(n, c) G(c) dc``. ``G`` is smooth except at the two
  cosines where the ring of half vectors starts and stops crossing the horizon
  (``theta_H = (90 deg -+ theta_L) / 2``), where it behaves like ``s**1.5``; the lobe is
  smooth except where the seed function's base clamps at 0 (``1 - c = 16/n``). The interval
  is cut at those points and at ``1 - c = 2**j / n`` (so that every piece sees the lobe at one
  scale), and each piece is integrated by Gauss-Legendre with ``nodes`` points.
  :func:`quadrature_error` measures the convergence by doubling ``nodes``.
* The fixed-point lobe is a staircase in ``c``: the geometry's cosine is rounded to the
  nearest code of the input format, so code ``k`` covers the cell ``|c - k h| <= h/2``. Its
  ``R`` is ``sum_k y_k W_k`` with ``W_k`` the integral of ``G`` over cell ``k``: exact at
  normal incidence (``G`` is a polynomial there), otherwise two-point Gauss-Legendre per cell
  (error ``O(h**5)`` per cell; the midpoint, ``O(h**3)``, for cells of ``h <= 2**-17``), the
  cells next to the kinks of ``G`` cut at the kink and integrated with 16 points per side.
  There is no sampling error.

What ``R`` means at grazing incidence: for these lobes (no Fresnel, masking or ``1 / (N.L)``
term) the reflected lobe sits around the mirror direction, whose ``N.V`` is ``cos(theta_L)``,
and the Jacobian adds another ``L.H ~ cos(theta_L)``: ``R`` falls roughly like
``cos(theta_L)**2`` for narrow lobes, and part of a broad lobe falls below the horizon and is
lost. ``R <= 1`` at grazing incidence is therefore easy, and a lobe that conserves energy
there may still be far from preserving it. The binding incidence is the one that maximizes
``R`` for each ``n``; :func:`energy_findings` takes the maximum over every incidence of its
grid rather than assuming it (for the seed lobe it is normal incidence at every n in
[1, 1000]).
"""

import functools
import math

import numpy as np

from .config import DatapathConfig, Normalization, NormKind
from .datapath import evaluate
from .metrics import support_sizes
from .reference import blinn, blinn_exact_norm, blinn_norm, seed, seed_norm

__all__ = ["LOBES", "FLOAT_LOBES", "ring_weight", "reflectance", "reflectance_fixed",
           "quadrature_error", "peak_reflectance", "smallest_b", "fit_normalization",
           "N_RANGE", "INCIDENCE_RANGE"]


#: Exponents and incidence angles (degrees) that the energy checks cover.
N_RANGE = (1.0, 1000.0)
INCIDENCE_RANGE = (0.0, 85.0)

_CORRECTED = Normalization(NormKind.CORRECTED)

#: Lobes evaluated in floating point, as ``name -> f(c, n)`` (BRDF values, per steradian).
FLOAT_LOBES = {
    "raw": lambda c, n: seed(c, n),
    "seed": lambda c, n: seed_norm(n) * seed(c, n),
    "blinn": lambda c, n: blinn_norm(n) * blinn(c, n),
    "blinn-exact": lambda c, n: blinn_exact_norm(n) * blinn(c, n),
    "corrected": lambda c, n: _CORRECTED.factor(np.asarray(n, dtype=np.float64)) * seed(c, n),
}

#: Every lobe name :func:`reflectance` accepts; ``fixed`` is the bit-accurate unit.
LOBES = tuple(FLOAT_LOBES) + ("fixed",)

# Where cos^n has fallen below exp(-_BLINN_TAIL_U) (1 - c = U/n); the rest is below 1e-19
# of the peak and is dropped.
_BLINN_TAIL_U = 44.0
_SCALE_POINTS = tuple(2.0 ** j for j in range(-2, 11))
_FIXED_CHUNK = 1 << 22
_KINK_CELLS = 4


def _as_incidence(incidence_deg):
    theta = np.asarray(incidence_deg, dtype=np.float64)
    if theta.size and (np.isnan(theta).any() or theta.min() < 0 or theta.max() >= 90):
        raise ValueError(f"incidence_deg must lie in [0, 90), not {incidence_deg!r}")
    return theta


def _as_exponent(n):
    n = np.asarray(n, dtype=np.float64)
    if n.size and (np.isnan(n).any() or n.min() <= 0 or not np.isfinite(n).all()):
        raise ValueError(f"n must be finite and > 0, not {n!r}")
    return n


def ring_weight(c, incidence_deg):
    """``G(c)``: the integrand of ``R`` over ``c = N.H`` once the azimuth is integrated.

    ``R(n, theta_L) = integral_0^1 f(n, c) G(c) dc``. At normal incidence
    ``G = 8 pi c (2 c**2 - 1)`` for ``c > 1/sqrt(2)`` and 0 below.

    Parameters
    ----------
    c : array_like of float
        Cosines ``N.H`` in [0, 1].
    incidence_deg : array_like of float
        ``theta_L`` in degrees, in [0, 90); broadcast against ``c``.
    """
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    theta = np.radians(_as_incidence(incidence_deg))
    cos_l, sin_l = np.cos(theta), np.sin(theta)
    s = np.sqrt(np.maximum(0.0, 1.0 - c * c))
    cos2h = 2.0 * c * c - 1.0
    sin2h = 2.0 * c * s
    # x = -cot(theta_L) cot(2 theta_H), written without dividing by zero: the ring is wholly
    # visible for x <= -1 and wholly hidden for x >= 1.
    num = -cos_l * cos2h
    den = sin_l * sin2h
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.where(den > 0, num / np.where(den > 0, den, 1.0), np.where(num < 0, -2.0, 2.0))
    x = np.where((den == 0) & (num == 0), 2.0, x)
    phi = np.arccos(np.clip(x, -1.0, 1.0))
    a = cos_l * c
    b = sin_l * s
    sin_phi = np.sin(phi)
    int_p = a * phi + b * sin_phi
    int_p2 = a * a * phi + 2.0 * a * b * sin_phi + b * b * (phi / 2.0 + np.sin(2.0 * phi) / 4.0)
    return 2.0 * (8.0 * c * int_p2 - 4.0 * cos_l * int_p)


@functools.lru_cache(maxsize=8)
def _gauss(nodes):
    x, w = np.polynomial.legendre.leggauss(nodes)
    return (x + 1.0) / 2.0, w / 2.0


def _breakpoints(n, theta_rad):
    """Cut points in c for 1-D ``n`` and ``theta_rad``: shape ``(N, T, P)``, sorted, in [0, 1]."""
    horizon = np.stack([np.cos((math.pi / 2 - theta_rad) / 2),
                        np.cos((math.pi / 2 + theta_rad) / 2)], axis=-1)           # (T, 2)
    scales = 1.0 - np.array(_SCALE_POINTS + (16.0, _BLINN_TAIL_U))[None, :] / n[:, None]
    shape = (len(n), len(theta_rad))
    points = np.concatenate([np.zeros(shape + (1,)), np.ones(shape + (1,)),
                             np.broadcast_to(horizon[None], shape + (2,)),
                             np.broadcast_to(scales[:, None], shape + scales.shape[-1:])],
                            axis=-1)
    return np.sort(np.clip(points, 0.0, 1.0), axis=-1)


def _float_reflectance(lobe, n, theta_deg, nodes):
    # Blocks of exponents keep the (n, theta, piece, node) arrays to a few megabytes.
    block = max(1, (1 << 17) // (len(theta_deg) * nodes))
    return np.concatenate([_float_reflectance_block(lobe, n[i:i + block], theta_deg, nodes)
                           for i in range(0, len(n), block)])


def _float_reflectance_block(lobe, n, theta_deg, nodes):
    f = FLOAT_LOBES[lobe]
    theta_rad = np.radians(theta_deg)
    cuts = _breakpoints(n, theta_rad)                       # (N, T, P)
    lo, hi = cuts[..., :-1, None], cuts[..., 1:, None]      # (N, T, P-1, 1)
    x, w = _gauss(nodes)
    c = lo + (hi - lo) * x                                  # (N, T, P-1, nodes)
    weights = (hi - lo) * w
    n_b = n[:, None, None, None]
    theta_b = theta_deg[None, :, None, None]
    values = f(c, n_b) * ring_weight(c, theta_b) * weights
    return values.sum(axis=(-1, -2))


def reflectance(lobe, n, incidence_deg, *, config=None, norm="corrected", nodes=32):
    """``R(n, theta_L)`` of a lobe, on the grid ``n x incidence_deg``.

    Parameters
    ----------
    lobe : str
        One of :data:`LOBES`: ``raw`` (the seed function, unnormalized), ``seed`` (times
        ``(n + 6)/24.55``), ``blinn`` (``cos^n`` times ``(n + 8)/(8 pi)``), ``blinn-exact``
        (``cos^n`` times ``(n + 2)(n + 4)/(8 pi (2**(-n/2) + n))``), ``corrected`` (the seed
        function times the ``corrected`` normalization) or ``fixed`` (see
        :func:`reflectance_fixed`).
    n : array_like of float
        Exponents, > 0 (1-D or scalar).
    incidence_deg : array_like of float
        ``theta_L`` in degrees, in [0, 90) (1-D or scalar).
    config : DatapathConfig, optional
        For ``fixed`` only.
    norm : Normalization or str
        For ``fixed`` only: see :func:`reflectance_fixed`.
    nodes : int
        Gauss-Legendre points per piece of the float quadrature, 4 to 256.

    Returns
    -------
    ndarray of float64
        Shape ``(len(n), len(incidence_deg))``, scalars dropping their axis.
    """
    if lobe not in LOBES:
        raise ValueError(f"lobe must be one of {', '.join(LOBES)}, not {lobe!r}")
    if isinstance(nodes, bool) or not isinstance(nodes, int) or not 4 <= nodes <= 256:
        raise ValueError(f"nodes must be an int in [4, 256], not {nodes!r}")
    n_arr = _as_exponent(n)
    theta = _as_incidence(incidence_deg)
    if lobe == "fixed":
        return reflectance_fixed(n, incidence_deg, config, norm)
    result = _float_reflectance(lobe, np.atleast_1d(n_arr), np.atleast_1d(theta), nodes)
    return result.reshape(n_arr.shape + theta.shape)


def quadrature_error(lobe, n, incidence_deg, *, nodes=32):
    """``|R(nodes) - R(2 nodes)|``, the convergence of the float quadrature, on the grid."""
    return np.abs(reflectance(lobe, n, incidence_deg, nodes=nodes)
                  - reflectance(lobe, n, incidence_deg, nodes=2 * nodes))


def _kinked_cells(lo, hi, kink, incidence_deg):
    """The integral of G over cells ``[lo, hi]``, each cut at ``kink`` where it holds it."""
    x, w = _gauss(16)
    total = np.zeros(len(lo))
    for a, b in ((lo, np.clip(kink, lo, hi)), (np.clip(kink, lo, hi), hi)):
        c = a[:, None] + (b - a)[:, None] * x
        total += (ring_weight(c, incidence_deg) * w).sum(axis=1) * (b - a)
    return total


@functools.lru_cache(maxsize=32)
def _cell_weights(cos_frac, theta_key):
    """``W[t, k]``: the integral of G over the cell of cos code k, for each incidence.

    Only codes from the lowest cosine where G is non-zero are kept; returns ``(k0, W)``.
    """
    theta = np.array(theta_key, dtype=np.float64)
    h = 2.0 ** -cos_frac
    one = 1 << cos_frac
    c_min = min(math.cos((math.pi / 2 + math.radians(t)) / 2) for t in theta_key)
    k0 = max(0, int(math.floor(c_min / h)) - 1)
    k = np.arange(k0, one + 1, dtype=np.float64)
    lo = np.maximum(0.0, (k - 0.5) * h)
    hi = np.minimum(1.0, (k + 0.5) * h)
    # Two-point Gauss per cell; for cells this narrow the midpoint's O(h**3) per cell is
    # already far below a 16-bit output's LSB, and halves the work.
    x, w = _gauss(2) if cos_frac <= 16 else (np.array([0.5]), np.array([1.0]))
    weights = np.empty((len(theta), len(k)))
    for i, t in enumerate(theta):
        if t == 0:
            # G = 8 pi c (2 c**2 - 1) above 1/sqrt(2): integrated exactly.
            antiderivative = lambda c: 4 * math.pi * (c ** 4 - c ** 2)
            edge = math.sqrt(0.5)
            weights[i] = (antiderivative(np.maximum(hi, edge))
                          - antiderivative(np.maximum(lo, edge)))
            continue
        total = np.zeros(len(k))
        for xi, wi in zip(x, w):
            total += wi * ring_weight(lo + (hi - lo) * xi, t)
        weights[i] = total * (hi - lo)
        # G is not smooth at the two horizon cosines: the cells next to them are integrated
        # on either side of the kink with 16 points.
        for kink in (math.cos((math.pi / 2 - math.radians(t)) / 2),
                     math.cos((math.pi / 2 + math.radians(t)) / 2)):
            near = np.flatnonzero(np.abs(k * h - kink) <= _KINK_CELLS * h)
            if near.size:
                weights[i, near] = _kinked_cells(lo[near], hi[near], kink, t)
    weights.setflags(write=False)
    return k0, weights


def reflectance_fixed(n, incidence_deg, config=None, norm="corrected"):
    """``R(n, theta_L)`` of the bit-accurate unit.

    The geometry's ``N.H`` is rounded to the nearest code of ``config.cos`` and evaluated by
    :func:`~fxshade.model.evaluate`. When the configuration has a normalization the unit's
    output is the BRDF value; otherwise the raw output is multiplied (in float) by the factor
    of ``norm``. The staircase is integrated exactly (see the module notes); only the codes
    where the unit's output can be non-zero are evaluated.

    Parameters
    ----------
    n : array_like of float
        Exponents; each must be a value of ``config.n`` (an integer for the default).
    incidence_deg : array_like of float
        ``theta_L`` in degrees, in [0, 90).
    config : DatapathConfig, optional
        Defaults to ``DatapathConfig()``.
    norm : Normalization or str
        The float factor for a configuration without a normalization; ``corrected`` by
        default.
    """
    config = DatapathConfig() if config is None else config
    if not isinstance(norm, Normalization):
        norm = Normalization(norm)
    n_arr = _as_exponent(n)
    theta = _as_incidence(incidence_deg)
    n_flat = np.atleast_1d(n_arr).astype(np.float64)
    n_codes = config.n.quantize(n_flat, saturate=True)
    if not np.array_equal(config.n.to_float(n_codes), n_flat):
        raise ValueError(f"n must hold values of the n format {config.n} "
                         f"(0 to {config.n.max_value}, step {config.n.lsb}), not {n!r}")
    if config.n_const is not None and (n_codes != config.n_const).any():
        raise ValueError(f"n must be the configuration's n_const = {config.n_const}")
    theta_key = tuple(float(t) for t in np.atleast_1d(theta))
    k0, weights = _cell_weights(config.cos.frac_bits, theta_key)
    one = config.cos.one
    factor = (np.ones_like(n_flat) if config.normalization.enabled
              else norm.factor(n_flat))
    first = np.maximum(k0, one + 1 - support_sizes(config, n_codes))
    result = np.zeros((len(n_flat), len(theta_key)))
    for i, (n_code, start) in enumerate(zip(n_codes, first)):
        for lo in range(int(start), one + 1, _FIXED_CHUNK):
            codes = np.arange(lo, min(one + 1, lo + _FIXED_CHUNK), dtype=np.int64)
            y = config.out.fmt.to_float(evaluate(codes, n_code, config))
            result[i] += weights[:, lo - k0:lo - k0 + len(codes)] @ y
    result *= factor[:, None]
    return result.reshape(n_arr.shape + theta.shape)


def peak_reflectance(lobe, n, incidence_deg, **kwargs):
    """``max`` over ``incidence_deg`` of ``R``, and the incidence that reaches it, per n."""
    r = np.atleast_2d(reflectance(lobe, np.atleast_1d(n), np.atleast_1d(incidence_deg),
                                  **kwargs))
    index = np.argmax(r, axis=1)
    return r[np.arange(len(r)), index], np.atleast_1d(incidence_deg)[index]


def smallest_b(a, raw_peak, n):
    """The smallest ``B`` with ``(n + a)/B * raw_peak(n) <= 1`` at every given n.

    ``raw_peak`` is the peak reflectance of the raw lobe (:func:`peak_reflectance` of
    ``raw``) at the exponents ``n``; ``R`` is linear in the factor, so this is exact on them.
    """
    return float(np.max((np.asarray(n) + a) * np.asarray(raw_peak)))


def _worst_loss(a, raw_peak, n):
    scaled = (n + a) * raw_peak
    return scaled.min() / scaled.max()


def fit_normalization(raw_peak, n, *, a_range=(0.0, 64.0), integer_a=False):
    """The best ``(A, B)`` with ``R <= 1``: the minimax fit of ``(n + A)/B`` to ``1/R_raw``.

    For each A the smallest admissible B is :func:`smallest_b`; among those, the best A
    maximizes the lowest peak reflectance ``min_n (n + A) raw_peak / B`` (so that the energy
    lost by the most-darkened n is smallest while no n exceeds 1). The ratio is unimodal in
    A here; it is maximized by a scan of ``a_range`` in steps of 1/16 and a golden-section
    refinement (or over the integers, with ``integer_a``, as an integer-n datapath needs).

    Returns
    -------
    dict
        ``a``, ``b``, ``min_peak`` (the lowest peak ``R``, at ``n_min_peak``).
    """
    n = np.asarray(n, dtype=np.float64)
    raw_peak = np.asarray(raw_peak, dtype=np.float64)
    lo, hi = a_range
    if not 0 <= lo < hi:
        raise ValueError(f"a_range must be an interval of A >= 0, not {a_range!r}")
    if integer_a:
        grid = np.arange(math.ceil(lo), math.floor(hi) + 1, dtype=np.float64)
        best = max(grid, key=lambda a: _worst_loss(a, raw_peak, n))
    else:
        grid = np.arange(lo, hi + 1 / 32, 1 / 16)
        best = max(grid, key=lambda a: _worst_loss(a, raw_peak, n))
        left, right = max(lo, best - 1 / 16), min(hi, best + 1 / 16)
        ratio = (math.sqrt(5) - 1) / 2
        for _ in range(60):
            m1 = right - ratio * (right - left)
            m2 = left + ratio * (right - left)
            if _worst_loss(m1, raw_peak, n) < _worst_loss(m2, raw_peak, n):
                left = m1
            else:
                right = m2
        best = (left + right) / 2
    b = smallest_b(best, raw_peak, n)
    scaled = (n + best) * raw_peak / b
    return {"a": float(best), "b": b, "min_peak": float(scaled.min()),
            "n_min_peak": float(n[np.argmin(scaled)])}


def _golden_max(fun, lo, hi, iterations=50):
    """The maximizer of a unimodal ``fun`` on ``[lo, hi]`` and its value."""
    ratio = (math.sqrt(5) - 1) / 2
    for _ in range(iterations):
        m1 = hi - ratio * (hi - lo)
        m2 = lo + ratio * (hi - lo)
        if fun(m1) < fun(m2):
            lo = m1
        else:
            hi = m2
    x = (lo + hi) / 2
    return x, fun(x)


def _bisect_root(fun, lo, hi, iterations=50):
    """A root of ``fun`` on ``[lo, hi]``, where ``fun`` changes sign."""
    f_lo = fun(lo)
    for _ in range(iterations):
        mid = (lo + hi) / 2
        if (fun(mid) > 0) == (f_lo > 0):
            lo = mid
        else:
            hi = mid
    return (lo + hi) / 2


def _interval_above_one(n, r, r_at):
    """The sub-intervals of real n where ``r_at(n) > 1``, from samples ``r`` at ``n``."""
    above = r > 1
    intervals = []
    i = 0
    while i < len(n):
        if not above[i]:
            i += 1
            continue
        j = i
        while j + 1 < len(n) and above[j + 1]:
            j += 1
        lo = n[i] if i == 0 else _bisect_root(lambda x: r_at(x) - 1, n[i - 1], n[i])
        hi = n[j] if j == len(n) - 1 else _bisect_root(lambda x: r_at(x) - 1, n[j], n[j + 1])
        intervals.append((float(lo), float(hi)))
        i = j + 1
    return intervals


def energy_findings(n=None, incidence_deg=None, *, nodes=32):
    """Check the seed paper's two energy claims and derive the corrected normalization.

    ``R`` is computed for the raw seed function on the grid ``n x incidence_deg``; every
    normalized lobe's ``R`` is the raw one times its factor. Extremes found on the grid are
    refined over real n at their incidence (golden section, bisection for where ``R``
    crosses 1).

    Parameters
    ----------
    n : array_like of float, optional
        Sorted exponents in [1, 1000]; the integers 1 to 1000 by default.
    incidence_deg : array_like of float, optional
        Incidence angles in [0, 85] degrees; 0 to 85 in steps of 5 by default.

    Returns
    -------
    dict
        ``peak_incidence_deg`` (where each n's raw ``R`` peaks), the verdicts ``raw_claim``
        and ``seed_claim``, ``smallest_b_a6``, ``best_ab`` (real A), ``best_ab_integer``
        and ``corrected`` (the preset's A and B, its largest and smallest peak ``R``).
    """
    n = np.arange(1.0, 1001.0) if n is None else np.asarray(n, dtype=np.float64)
    theta = (np.arange(0.0, 85.0 + 1e-9, 5.0) if incidence_deg is None
             else np.asarray(incidence_deg, dtype=np.float64))
    if n.ndim != 1 or n.size < 3 or n.min() < N_RANGE[0] or n.max() > N_RANGE[1] \
            or (np.diff(n) <= 0).any():
        raise ValueError(f"n must be a sorted 1-D array of at least 3 exponents in "
                         f"[{N_RANGE[0]:g}, {N_RANGE[1]:g}]")
    if theta.ndim != 1 or theta.size < 1 or theta.min() < INCIDENCE_RANGE[0] \
            or theta.max() > INCIDENCE_RANGE[1]:
        raise ValueError(f"incidence_deg must be a 1-D array of angles in "
                         f"[{INCIDENCE_RANGE[0]:g}, {INCIDENCE_RANGE[1]:g}]")
    raw = reflectance("raw", n, theta, nodes=nodes)
    peak_index = np.argmax(raw, axis=1)
    peak = raw[np.arange(len(n)), peak_index]
    peak_theta = theta[peak_index]
    # The refinements below use the incidence where the grid's extremes were found.

    def raw_at(x, t):
        return float(reflectance("raw", x, t, nodes=nodes))

    def verdict(a, b):
        factor = (n + a) / b
        scaled = peak * factor
        worst = int(np.argmax(scaled))
        t = float(peak_theta[worst])
        lo, hi = n[max(0, worst - 1)], n[min(len(n) - 1, worst + 1)]
        n_star, r_star = _golden_max(lambda x: raw_at(x, t) * (x + a) / b, lo, hi)
        return scaled, t, n_star, r_star

    raw_above = _interval_above_one(n, peak, lambda x: raw_at(x, float(peak_theta[0])))
    seed_scaled, seed_t, seed_n, seed_r = verdict(6.0, 24.55)
    seed_above = _interval_above_one(
        n, seed_scaled, lambda x: raw_at(x, seed_t) * (x + 6.0) / 24.55)
    seed_theta_limit = None
    if seed_r > 1:
        # The largest incidence at which the seed factor still exceeds R = 1 (R falls with
        # the incidence at every n here), at the exponent of the largest excess.
        above = theta[(raw * ((n + 6.0) / 24.55)[:, None] > 1).any(axis=0)]
        below = theta[theta > above.max()] if above.size else theta
        hi = float(below.min()) if below.size else INCIDENCE_RANGE[1]
        seed_theta_limit = _bisect_root(
            lambda t: raw_at(seed_n, t) * (seed_n + 6.0) / 24.55 - 1, float(above.max())
            if above.size else 0.0, hi)
    per_incidence = []
    for j, t in enumerate(theta):
        exceed_raw = n[raw[:, j] > 1]
        exceed_seed = n[raw[:, j] * (n + 6.0) / 24.55 > 1]
        per_incidence.append({
            "incidence_deg": float(t),
            "raw_max_R": float(raw[:, j].max()),
            "raw_n_above_1": [float(exceed_raw.min()), float(exceed_raw.max())]
            if exceed_raw.size else None,
            "seed_max_R": float((raw[:, j] * (n + 6.0) / 24.55).max()),
            "seed_n_above_1": [float(exceed_seed.min()), float(exceed_seed.max())]
            if exceed_seed.size else None})

    def smallest_b_refined(a):
        scaled = (n + a) * peak
        worst = int(np.argmax(scaled))
        t = float(peak_theta[worst])
        lo, hi = n[max(0, worst - 1)], n[min(len(n) - 1, worst + 1)]
        n_star, b_star = _golden_max(lambda x: raw_at(x, t) * (x + a), lo, hi)
        return max(b_star, float(scaled[worst])), n_star

    b6, b6_n = smallest_b_refined(6.0)
    fits = {}
    for name, integer_a in (("best_ab", False), ("best_ab_integer", True)):
        fit = fit_normalization(peak, n, integer_a=integer_a)
        b, b_n = smallest_b_refined(fit["a"])
        fits[name] = {"a": fit["a"], "b": b, "n_max_R": b_n,
                      "min_peak_R": float(((n + fit["a"]) * peak / b).min()),
                      "n_min_peak_R": fit["n_min_peak"]}
    corrected = Normalization(NormKind.CORRECTED)
    c_scaled, c_t, c_n, c_r = verdict(corrected.a, corrected.b)
    return {
        "n_grid": [float(n[0]), float(n[-1]), int(len(n))],
        "incidence_grid_deg": [float(t) for t in theta],
        "quadrature_nodes": nodes,
        "peak_incidence_deg": sorted({float(t) for t in peak_theta}),
        "raw_claim": {
            "claim": "the raw function is not energy conserving for n in [1, 17]",
            "holds": bool((peak[(n >= 1) & (n <= 17)] > 1).all()),
            "n_above_1": raw_above,
            "max_R": float(peak.max()), "n_max_R": float(n[np.argmax(peak)])},
        "seed_claim": {
            "claim": "(n + 6)/24.55 times the function has R <= 1 for every n in [1, 1000]",
            "holds": bool(max(seed_scaled.max(), seed_r) <= 1.0),
            "n_above_1": seed_above,
            "max_R": float(max(seed_scaled.max(), seed_r)), "n_max_R": float(seed_n),
            "incidence_max_R_deg": seed_t,
            "incidence_above_1_deg": seed_theta_limit,
            "min_peak_R": float(seed_scaled.min()),
            "n_min_peak_R": float(n[np.argmin(seed_scaled)])},
        "per_incidence": per_incidence,
        "smallest_b_a6": {"a": 6.0, "b": b6, "n_max_R": b6_n},
        **fits,
        "corrected": {"a": corrected.a, "b": corrected.b,
                      "max_R": float(max(c_scaled.max(), c_r)), "n_max_R": float(c_n),
                      "min_peak_R": float(c_scaled.min()),
                      "n_min_peak_R": float(n[np.argmin(c_scaled)])},
    }
