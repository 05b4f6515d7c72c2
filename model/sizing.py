"""Accuracy-driven sizing: the cheapest datapath whose error stays within a target.

The search space, for an output with ``F`` fraction bits: t keeps ``t_frac`` fraction bits
(up to exact), the squarings keep ``f_1 >= f_2 >= ... >= f_k`` fraction bits (non-increasing,
since an error made at squaring ``i`` is amplified by up to ``2**(k - i)``, less at each later
stage) between ``F - 1`` and ``F + max_guard``; t, the squarings (all alike) and the output
each round by any of the allowed modes.

The search is exact over that space:

1. Analytic error propagation gives each candidate a rigorous upper bound (for a, b in
   [0, 1], ``|a**2 - b**2| <= 2 |a - b|``, so an error ``e`` at stage ``i`` is at most
   ``2**(k - i) e`` at the end). The cheapest candidate whose upper bound meets the target is
   certain to pass: every dearer candidate is pruned.
2. The rest are visited in order of cost. A candidate is rejected without enumeration if it
   already misses the target on a set of witness inputs (a measured lower bound); otherwise
   :func:`~fxshade.model.error_bound` enumerates every input. The first candidate that meets
   the target over every input is the answer; each failure adds its worst input to the
   witnesses.

The printed bound is thus a maximum measured over every input, not an estimate.

What makes it fast (``fxshade design --table`` runs every width from 8 to 24): configurations
are built only for the candidates visited, costs once per choice of widths; on the witnesses
each stage is computed once for every candidate that shares it (checked against
:func:`~fxshade.model.evaluate` before each enumeration); a failing candidate's enumeration
stops at its first block of inputs over the target (``error_bound(stop_at=...)``), so that
only the answer is enumerated in full. None of this changes the answer or its bound: a
candidate is rejected only on inputs where it misses the target.
"""

import functools
import itertools
from dataclasses import dataclass, field, replace

import numpy as np

from .config import DatapathConfig, Stage
from .datapath import evaluate
from .error import check_measurable, enumerable, error_bound
from .reference import seed_exact
from .fixed import FixedFormat, Rounding, requantize
from .targets import TARGETS
from .tiling import dsp_blocks

__all__ = ["SizingGoal", "Candidate", "SizingResult", "candidates",
           "analytic_bound", "multipliers", "dsp_blocks", "cost", "design", "brute_force"]


@dataclass(frozen=True)
class SizingGoal:
    """What the user asks for.

    Parameters
    ----------
    out_frac : int
        Fraction bits of the output (1.0 is representable); 1 to 40.
    max_error_ulp : float
        Every output must be strictly within this many output LSBs of the exact function;
        1.0 means faithful.
    roundings : tuple of str
        Rounding modes the stages may use.
    n_bits, n_frac, cos_frac, squarings, normalization
        The fixed part of the datapath (``cos_frac`` defaults to ``out_frac``).
    target : str or None
        ``ecp5``, ``ice40`` or ``xilinx``: count DSP blocks first, by the unsigned operand
        widths of the target's DSP block (:attr:`fxshade.model.targets.Target.dsp_widths`).
    max_guard : int
        Squarings keep at most ``out_frac + max_guard`` fraction bits.
    """
    out_frac: int
    max_error_ulp: float = 1.0
    roundings: tuple = ("truncate", "nearest")
    n_bits: int = 10
    n_frac: int = 0
    cos_frac: int = None
    squarings: int = 4
    normalization: str = "none"
    target: str = None
    max_guard: int = 10

    def __post_init__(self):
        if isinstance(self.out_frac, bool) or not isinstance(self.out_frac, int) \
                or not 1 <= self.out_frac <= 40:
            raise ValueError(f"out_frac must be an int in [1, 40], not {self.out_frac!r}")
        if not isinstance(self.max_error_ulp, (int, float)) or not self.max_error_ulp > 0.5:
            raise ValueError(f"max_error_ulp must be a number > 0.5 (the output rounding "
                             f"alone costs up to 0.5 ulp), not {self.max_error_ulp!r}")
        roundings = tuple(Rounding.parse(r, "roundings").value for r in self.roundings)
        if not roundings:
            raise ValueError("roundings must name at least one rounding mode")
        object.__setattr__(self, "roundings", tuple(sorted(set(roundings))))
        if self.cos_frac is None:
            object.__setattr__(self, "cos_frac", self.out_frac)
        if self.target is not None and self.target not in TARGETS:
            raise ValueError(f"target must be one of {', '.join(TARGETS)} or None, "
                             f"not {self.target!r}")
        if isinstance(self.max_guard, bool) or not isinstance(self.max_guard, int) \
                or not 0 <= self.max_guard <= 24:
            raise ValueError(f"max_guard must be an int in [0, 24], not {self.max_guard!r}")
        # Validates n_bits, cos_frac, squarings and the normalization, and that the error
        # can be measured.
        check_measurable(self.base_config())

    def base_config(self):
        """The datapath with t exact and every squaring at ``out_frac + max_guard`` bits."""
        return _base_config(self)


@functools.lru_cache(maxsize=64)
def _base_config(goal):
    return DatapathConfig.from_widths(
        cos_frac=goal.cos_frac, n_bits=goal.n_bits, n_frac=goal.n_frac,
        internal_frac=goal.out_frac + goal.max_guard, out_frac=goal.out_frac,
        squarings=goal.squarings, normalization=goal.normalization)


@dataclass(frozen=True, order=True)
class Candidate:
    """One point of the search space; ordered by cost, then by the widths and roundings."""
    cost: tuple
    t_frac: int
    square_fracs: tuple
    t_rounding: str
    square_rounding: str
    out_rounding: str
    #: The configuration of this point, built once.
    datapath: DatapathConfig = field(default=None, compare=False, repr=False)

    def config(self, goal):
        if self.datapath is not None:
            return self.datapath
        base = goal.base_config()
        return base.replace(t=_stage(self.t_frac, self.t_rounding),
                            squares=tuple(_stage(f, self.square_rounding)
                                          for f in self.square_fracs),
                            out=_out_stage(base.out.fmt, self.out_rounding))


@functools.lru_cache(maxsize=None)
def _stage(frac, rounding):
    """A stage of ``frac`` fraction bits holding 1.0 (stages are immutable: shared)."""
    return Stage(FixedFormat(False, frac + 1, frac), rounding)


@functools.lru_cache(maxsize=None)
def _out_stage(fmt, rounding):
    return Stage(fmt, rounding)


def _rounding_error(rounding, from_frac, to_frac):
    """Largest error of one re-quantization, as a real number."""
    if to_frac >= from_frac:
        return 0.0
    return 2.0 ** -to_frac if rounding == "truncate" else 2.0 ** -(to_frac + 1)


def analytic_bound(config):
    """A rigorous upper bound of the error against the exact function, in output LSBs."""
    error = _rounding_error(config.t.rounding.value, config.t_full_format.frac_bits,
                            config.t.fmt.frac_bits)
    frac = config.t.fmt.frac_bits
    for stage in config.squares:
        error = 2 * error + _rounding_error(stage.rounding.value, 2 * frac,
                                            stage.fmt.frac_bits)
        frac = stage.fmt.frac_bits
    norm = config.normalization
    if norm.enabled:
        factor_max = (config.n_max_code + config.a_code) * config.n.lsb
        recip = norm.recip_code * 2.0 ** -norm.recip_frac_bits
        error = error * factor_max * recip + factor_max * abs(recip - 1 / norm.b)
        frac = config.y_full_format.frac_bits
    error += _rounding_error(config.out.rounding.value, frac, config.out.fmt.frac_bits)
    return error * 2.0 ** config.out.fmt.frac_bits


def multipliers(config):
    """The operand widths ``(a, b)`` of every multiplication of two variables, in order.

    These are the variable ones of ``config.multiplications()``: the multiplications by a
    constant (``n_const``, ``n_const + A``, ``1/B``) are shifts and adds and take no
    multiplier.
    """
    return [(mul.a_width, mul.b_width) for mul in config.multiplications() if mul.variable]


def cost(config, target=None):
    """The cost of a configuration, as a tuple compared lexicographically.

    Without a target: multiplier input bits, then bits of every re-quantized stage, then
    the number of round-to-nearest adders. With a target, DSP blocks come first
    (:func:`fxshade.model.tiling.dsp_blocks` of each of :func:`multipliers`, squares by the
    squarer's plan). Multiplications by a constant are
    not counted.
    """
    return _cost(_width_cost(config, target),
                 (config.t.rounding,) + tuple(s.rounding for s in config.squares)
                 + (config.out.rounding,))


def _width_cost(config, target):
    """The part of :func:`cost` that depends on the formats alone, not on the roundings."""
    widths = multipliers(config)
    bits = sum(a + b for a, b in widths)
    stage_bits = config.t.fmt.word_bits + sum(s.fmt.word_bits for s in config.squares)
    if target is None:
        return (bits, stage_bits)
    blocks = sum(dsp_blocks(mul.a_width, mul.b_width, target, square=mul.square)
                 for mul in config.multiplications() if mul.variable)
    return (blocks, bits, stage_bits)


def _cost(width_cost, roundings):
    """:func:`cost` from :func:`_width_cost` and the roundings (:class:`Rounding` or their
    names) of t, the squarings and the output."""
    names = tuple(getattr(r, "value", r) for r in roundings) \
        if not isinstance(roundings[0], str) else roundings
    return width_cost + (names.count(Rounding.NEAREST.value),)


def candidates(goal):
    """Every candidate of the search space, as :class:`Candidate` (unsorted).

    Their configurations are built when first asked for (:meth:`Candidate.config`): the
    costs need only one configuration per choice of widths, since the roundings change no
    format.
    """
    base = goal.base_config()
    t_exact = base.t_full_format.frac_bits
    low = max(1, goal.out_frac - 1)
    high = goal.out_frac + goal.max_guard
    result = []
    for t_frac in range(low, t_exact + 1):
        t_roundings = goal.roundings if t_frac < t_exact else goal.roundings[:1]
        for fracs in itertools.combinations_with_replacement(range(high, low - 1, -1),
                                                             goal.squarings):
            out_roundings = goal.roundings if goal.out_frac < fracs[-1] or \
                base.normalization.enabled else goal.roundings[:1]
            widths = _width_cost(Candidate((), t_frac, fracs, t_roundings[0], goal.roundings[0],
                                           out_roundings[0]).config(goal), goal.target)
            for t_rounding, square_rounding, out_rounding in itertools.product(
                    t_roundings, goal.roundings, out_roundings):
                roundings = (t_rounding,) + (square_rounding,) * len(fracs) + (out_rounding,)
                result.append(Candidate(_cost(widths, roundings), t_frac, fracs,
                                        t_rounding, square_rounding, out_rounding))
    return result


def _order(candidate):
    """The key of :class:`Candidate`'s order (its compared fields), for a fast sort."""
    return (candidate.cost, candidate.t_frac, candidate.square_fracs, candidate.t_rounding,
            candidate.square_rounding, candidate.out_rounding)


@dataclass(frozen=True)
class SizingResult:
    """The answer of :func:`design`."""
    goal: SizingGoal
    config: DatapathConfig
    bound: object  #: the :class:`~fxshade.model.error.ErrorBound` measured over every input
    analytic_ulp: float
    cost: tuple
    searched: int  #: candidates in the space
    pruned_by_bound: int  #: dearer than the cheapest analytically certain candidate
    rejected_by_witness: int
    #: candidates whose inputs were enumerated (a failing one until a block of inputs missed
    #: the target; the answer over every input)
    enumerated: int
    alternatives: tuple = ()  #: further proven results, dearer, cheapest first

    def to_dict(self):
        config = self.config
        return {
            "out_frac": self.goal.out_frac,
            "max_error_ulp": self.goal.max_error_ulp,
            "target": self.goal.target,
            "proven_max_error_ulp": self.bound.max_ulp,
            "exhaustive": self.bound.exhaustive,
            "analytic_bound_ulp": self.analytic_ulp,
            "t_frac": config.t.fmt.frac_bits,
            "square_fracs": [s.fmt.frac_bits for s in config.squares],
            "roundings": {"t": config.t.rounding.value,
                          "squares": config.squares[0].rounding.value,
                          "out": config.out.rounding.value},
            "multipliers": [f"{a}x{b}" for a, b in multipliers(config)],
            "cost": list(self.cost),
            "searched": self.searched, "pruned_by_bound": self.pruned_by_bound,
            "rejected_by_witness": self.rejected_by_witness, "enumerated": self.enumerated,
        }


def _meets(goal, max_ulp):
    return max_ulp < goal.max_error_ulp


class _Witnesses:
    """Inputs on which candidates are tried before any enumeration, with their exact values.

    The exact value does not depend on the internal widths, so it is computed once per input.
    A small set is tried first, since most candidates that fail do so on a few inputs; the
    worst input of every enumerated failure joins it.

    Candidates share their first stages (the same t, the same first squarings): on the
    witnesses, each stage's codes are computed once per distinct prefix of stages and kept
    (:meth:`outputs`), so that trying a candidate costs a few NumPy operations on small
    arrays rather than a call of :func:`~fxshade.model.evaluate`. :meth:`check` compares
    the two on a candidate.
    """

    #: Stages whose codes are kept, per set (t is stage 0): every one but the last on the
    #: small set; on the large one t and the first squaring (their codes take memory).
    KEEP = (None, 2)

    def __init__(self, config, seed=0, count=1 << 14, first=256):
        rng = np.random.default_rng(seed)
        n = rng.integers(0, config.n.max_code, count, endpoint=True)
        n_value = np.maximum(config.n.to_float(n), config.n.lsb)
        # Near c = 1 for every n, where the lobe is lit and errors are largest.
        d_max = np.minimum(config.cos.one, config.exponent * config.cos.one / n_value)
        cos = config.cos.one - (rng.random(count) * d_max).astype(np.int64)
        self.sets = [[cos[:first], n[:first]], [cos[first:], n[first:]]]
        self.exact = [seed_exact(c, k, config) for c, k in self.sets]
        self._reset(config, 0)
        self._reset(config, 1)

    def _reset(self, config, which):
        """t at its full precision on set ``which``, and an empty cache of its stages."""
        if not hasattr(self, "_t_full"):
            self._t_full, self._stages = [None, None], [None, None]
        cos, n = self.sets[which]
        one_t = config.t_full_format.one
        d = config.cos.one - np.clip(cos, 0, config.cos.one)
        self._t_full[which] = one_t - np.minimum(d * n, one_t)
        self._stages[which] = {}

    def add(self, cos_code, n_code, config):
        small = self.sets[0]
        small[0] = np.append(small[0], cos_code)
        small[1] = np.append(small[1], n_code)
        self.exact[0] = seed_exact(small[0], small[1], config)
        self._reset(config, 0)

    @staticmethod
    def _shared(config):
        """Whether :meth:`outputs` may compute ``config`` by its stages: no normalization,
        and every square well inside ``int64``."""
        fracs = [config.t.fmt.frac_bits] + [s.fmt.frac_bits for s in config.squares]
        return (not config.normalization.enabled and 2 * max(fracs) + 2 < 63
                and config.cos.word_bits + config.n.word_bits < 62
                and config.t_full_format.word_bits < 62)

    def outputs(self, config, which):
        """The output codes of ``config`` on set ``which``, as :func:`evaluate` gives them."""
        cos, n = self.sets[which]
        if not self._shared(config):
            return evaluate(cos, n, config, threads=1)
        stages, keep = self._stages[which], self.KEEP[which]
        x, frac = self._t_full[which], config.t_full_format.frac_bits
        key = ()
        for i, stage in enumerate((config.t,) + config.squares):
            key += (stage.fmt.frac_bits, stage.rounding)
            codes = stages.get(key)
            if codes is None:
                codes = requantize(x if i == 0 else x * x, frac if i == 0 else 2 * frac,
                                   stage.fmt.frac_bits, stage.rounding)
                if keep is None or i < keep:
                    if i < config.squarings:  # the last squaring is never shared
                        stages[key] = codes
            x, frac = codes, stage.fmt.frac_bits
        return requantize(x, frac, config.out.fmt.frac_bits, config.out.rounding)

    def check(self, config):
        """Raise an AssertionError unless :meth:`outputs` equals :func:`evaluate` on every
        witness of ``config``."""
        for which, (cos, n) in enumerate(self.sets):
            if not np.array_equal(self.outputs(config, which),
                                  evaluate(cos, n, config, threads=1)):
                raise AssertionError(f"the shared-stage witnesses differ from evaluate for "
                                     f"{config!r}")

    def max_ulp(self, config):
        """The largest error over the witnesses, stopping at the first set that fails."""
        worst = 0.0
        for which, exact in enumerate(self.exact):
            y = config.out.fmt.to_float(self.outputs(config, which))
            worst = max(worst, float(np.abs(y - exact).max()) * 2.0 ** config.out.fmt.frac_bits)
            yield worst


def design(goal, alternatives=1):
    """The cheapest configuration of the search space that meets ``goal``, proven.

    Parameters
    ----------
    goal : SizingGoal
    alternatives : int
        How many proven configurations to return, cheapest first (for a final choice by
        synthesized cost). Only candidates up to the analytically certain one are visited,
        so fewer may come back.

    Returns
    -------
    SizingResult
        The cheapest; with ``alternatives > 1``, ``result.alternatives`` holds the others
        as ``SizingResult`` objects too.

    Raises
    ------
    ValueError
        If no candidate of the space meets the goal (raise ``max_guard`` or the target).
    """
    if isinstance(alternatives, bool) or not isinstance(alternatives, int) or alternatives < 1:
        raise ValueError(f"alternatives must be an int >= 1, not {alternatives!r}")
    space = sorted(candidates(goal), key=_order)
    configs = {}

    def config_of(index):
        if index not in configs:
            configs[index] = space[index].config(goal)
        return configs[index]
    certain = next((i for i in range(len(space))
                    if analytic_bound(config_of(i)) < goal.max_error_ulp), None)
    visit = len(space) if certain is None else certain + 1
    witnesses = _Witnesses(goal.base_config())
    rejected = enumerated = 0
    found = []
    for index in range(visit):
        candidate, config = space[index], config_of(index)
        if not all(_meets(goal, worst) for worst in witnesses.max_ulp(config)):
            rejected += 1
            continue
        witnesses.check(config)
        if not enumerable(config):
            raise ValueError(f"out_frac={goal.out_frac} with cos_frac={goal.cos_frac} and "
                             f"n_bits={goal.n_bits} has too many inputs to enumerate; "
                             f"lower cos_frac or n_bits")
        # A failing candidate is enumerated only until a block of inputs misses the target.
        bound = error_bound(config, stop_at=goal.max_error_ulp)
        enumerated += 1
        if bound.exhaustive and _meets(goal, bound.max_ulp):
            found.append(SizingResult(
                goal=goal, config=config, bound=bound, analytic_ulp=analytic_bound(config),
                cost=candidate.cost, searched=len(space),
                pruned_by_bound=len(space) - visit, rejected_by_witness=rejected,
                enumerated=enumerated))
            if len(found) == alternatives:
                break
        else:
            witnesses.add(bound.worst_cos_code, bound.worst_n_code, config)
    if not found:
        raise ValueError(f"no configuration with at most {goal.max_guard} guard bits meets "
                         f"max_error_ulp < {goal.max_error_ulp} at out_frac={goal.out_frac}; "
                         f"raise max_guard")
    return replace(found[0], alternatives=tuple(found[1:]))


def brute_force(goal):
    """The cheapest candidate meeting ``goal``, found by enumerating every input of every
    candidate of the space: the reference :func:`design` must agree with (small widths only).

    Returns ``(candidate, config, bound)`` or None.
    """
    passing = []
    for candidate in candidates(goal):
        config = candidate.config(goal)
        bound = error_bound(config)
        if not bound.exhaustive:
            raise ValueError("brute_force needs an input space small enough to enumerate")
        if _meets(goal, bound.max_ulp):
            passing.append((candidate, config, bound))
    return min(passing, key=lambda item: item[0], default=None)
