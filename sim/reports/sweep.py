"""The error-vs-bit-width sweep: independent points, each a pure function of its parameters.

A point is a :class:`SweepPoint` (cos fraction bits, internal fraction bits, rounding); its
configuration is :meth:`DatapathConfig.from_widths` of those with the output fixed at
``out_frac`` fraction bits and no hardware normalization. :func:`sweep_point` measures it:

* quantization against the exact seed function: :func:`~fxshade.model.metrics.quantization_error`
  (every input when at most ``budget`` are lit, else the stated sample);
* approximation against float Blinn: :func:`~fxshade.model.metrics.approximation_error` of the
  unit over :data:`SWEEP_EXPONENTS` and at most ``2**14 + 1`` cos codes;
* energy: the largest ``|R_fixed - R_corrected|`` and the largest ``R_fixed`` over
  :data:`ENERGY_EXPONENTS` x :data:`ENERGY_INCIDENCES`, the unit's raw output being normalized
  by the ``corrected`` factor (see :func:`~fxshade.model.energy.reflectance_fixed`).

Points share nothing but caches, so a pool can map :func:`sweep_point` over them.
"""

from dataclasses import dataclass

import numpy as np

from fxshade.model import DatapathConfig, Rounding
from fxshade.model.energy import reflectance, reflectance_fixed
from fxshade.model.metrics import approximation_error, quantization_error

__all__ = ["SweepPoint", "sweep_point", "run_sweep", "axis_points", "grid_points",
           "SWEEP_EXPONENTS", "ENERGY_EXPONENTS", "ENERGY_INCIDENCES", "COS_FRAC_RANGE",
           "INTERNAL_FRAC_RANGE"]


COS_FRAC_RANGE = range(8, 25)
INTERNAL_FRAC_RANGE = range(10, 33)

#: Exponents of the approximation metric in the sweep: 1 to 16, then log-spaced to 1000.
SWEEP_EXPONENTS = tuple(sorted(set(range(1, 17)) | {int(round(v)) for v in
                                                     np.geomspace(16, 1000, 25)}))
#: Exponents of the energy deviation: broad lobes cost a whole cos range each, narrow ones
#: (where the deviation is largest: n >= 128 at all but the narrowest widths) little.
ENERGY_EXPONENTS = (1, 4, 18, 32, 64, 128, 256, 512, 1000)
#: Normal incidence only: in a run of both sweep axes over (0, 45) degrees, the largest
#: deviation was at 0 degrees at every point (R, and so its error, is largest there).
ENERGY_INCIDENCES = (0.0,)


@dataclass(frozen=True)
class SweepPoint:
    """One configuration of the sweep.

    Parameters
    ----------
    cos_frac : int
        Fraction bits of the cos input, 8 to 24.
    internal_frac : int
        Fraction bits of every squaring (the internal width, the integer bit excluded),
        10 to 32; ``t`` stays exact.
    rounding : str
        ``truncate`` or ``nearest``, for the squarings and the output.
    out_frac : int
        Fraction bits of the output.
    budget : int, optional
        Lit inputs enumerated by the quantization metric before it samples; by default
        ``2**23`` (every input up to 16 cos fraction bits), ``2**21`` (a sample) beyond 16
        cos fraction bits and ``2**18`` for configurations too wide for ``int64``, which
        the model computes with Python integers (their approximation metric also uses
        ``2**12`` cos codes instead of ``2**14``).
    """
    cos_frac: int
    internal_frac: int
    rounding: str = "nearest"
    out_frac: int = 16
    budget: int = None

    def __post_init__(self):
        if self.cos_frac not in COS_FRAC_RANGE:
            raise ValueError(f"cos_frac must lie in [{COS_FRAC_RANGE.start}, "
                             f"{COS_FRAC_RANGE.stop - 1}], not {self.cos_frac!r}")
        if self.internal_frac not in INTERNAL_FRAC_RANGE:
            raise ValueError(f"internal_frac must lie in [{INTERNAL_FRAC_RANGE.start}, "
                             f"{INTERNAL_FRAC_RANGE.stop - 1}], not {self.internal_frac!r}")
        object.__setattr__(self, "rounding", Rounding.parse(self.rounding).value)

    def config(self):
        return DatapathConfig.from_widths(cos_frac=self.cos_frac,
                                          internal_frac=self.internal_frac,
                                          rounding=self.rounding, out_frac=self.out_frac)


def sweep_point(point):
    """Measure one :class:`SweepPoint`; returns a flat dict of plain numbers (a table row)."""
    config = point.config()
    budget = point.budget
    if budget is None:
        budget = (1 << 18 if not config.fits_int64 else
                  1 << 21 if config.cos.frac_bits > 16 else 1 << 23)
    quant = quantization_error(config, budget=budget)
    n_codes = config.n.quantize(np.array(SWEEP_EXPONENTS, dtype=np.float64))
    approx = approximation_error("unit", config, n_codes=n_codes,
                                 max_cos_codes=1 << 14 if config.fits_int64 else 1 << 12)
    n = np.array(ENERGY_EXPONENTS, dtype=np.float64)
    fixed = reflectance_fixed(n, ENERGY_INCIDENCES, config, norm="corrected")
    exact = reflectance("corrected", n, ENERGY_INCIDENCES)
    deviation = np.abs(fixed - exact)
    worst = np.unravel_index(int(np.argmax(deviation)), deviation.shape)
    return {
        "cos_frac": point.cos_frac, "internal_frac": point.internal_frac,
        "rounding": point.rounding, "out_frac": point.out_frac,
        "max_ulp": quant.max_ulp, "mean_ulp": quant.mean_ulp, "faithful": quant.faithful,
        "quant_evaluated": quant.evaluated, "quant_exhaustive": quant.exhaustive,
        "max_abs": approx.max_abs, "rms": approx.rms,
        "max_rel_core50": approx.max_rel_core50, "max_rel_core10": approx.max_rel_core10,
        "approx_inputs": approx.inputs, "approx_all_cos_codes": approx.all_cos_codes,
        "energy_max_deviation": float(deviation[worst]),
        "energy_worst_n": float(n[worst[0]]),
        "energy_worst_incidence_deg": float(ENERGY_INCIDENCES[worst[1]]),
        "energy_max_R": float(fixed.max()),
    }


def axis_points(cos_fracs=COS_FRAC_RANGE, internal_fracs=INTERNAL_FRAC_RANGE,
                roundings=("truncate", "nearest"), *, fixed_cos_frac=16, fixed_internal=24,
                **kwargs):
    """Two one-dimensional sweeps: cos bits at ``fixed_internal``, internal bits at
    ``fixed_cos_frac``; each for every rounding. Points are unique and ordered."""
    points = []
    for rounding in roundings:
        points += [SweepPoint(c, fixed_internal, rounding, **kwargs) for c in cos_fracs]
        points += [SweepPoint(fixed_cos_frac, w, rounding, **kwargs) for w in internal_fracs]
    return list(dict.fromkeys(points))


def grid_points(cos_fracs=COS_FRAC_RANGE, internal_fracs=INTERNAL_FRAC_RANGE,
                roundings=("truncate", "nearest"), **kwargs):
    """Every combination (the full grid is 17 x 23 x 2 = 782 points)."""
    return [SweepPoint(c, w, r, **kwargs) for r in roundings for c in cos_fracs
            for w in internal_fracs]


def run_sweep(points, *, progress=True, jobs=None):
    """:func:`sweep_point` of every point, in order, with progress on stderr.

    ``jobs`` worker processes (default: the machine's cores) share the points; the rows do
    not depend on their number. ``progress``: a bar on a terminal, a start and an end line
    otherwise (:func:`~fxshade.sim.progress.progress_bar`); False shows nothing.
    """
    from fxshade.sim.parallel import map_points
    from fxshade.sim.progress import progress_bar
    points = list(points)
    with progress_bar(len(points), "fxshade report: sweep", unit="point",
                      enabled=progress) as bar:
        def step(point, row):
            bar.set_postfix_str(f"cos {point.cos_frac} int {point.internal_frac} "
                                f"{point.rounding}", refresh=False)
            bar.update()
        return map_points(sweep_point, points, jobs, on_result=step)
