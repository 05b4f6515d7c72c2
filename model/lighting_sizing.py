"""Sizing of the fragment-lighting unit: the cheapest widths for a stated output error.

:func:`cheapest_lighting` searches the widths of :class:`~fxshade.model.lighting.LightingConfig`
(``normal_frac``, ``dot_frac``, ``cos_frac``, ``table_bits``, ``table_frac``, the fraction bits
of each of ``rsqrt_steps`` for each count of steps tried, ``lobe_internal_frac`` and
``lobe_out_frac``) for the cheapest configuration whose error stays below ``max_error_lsb``
output LSBs; :func:`lighting_table` runs it for each colour depth and shininess range, to show
what the highlight costs as ``n`` grows.

**The error** is the unit's own, as :func:`~fxshade.model.lighting.lighting_error_lsb` measures
it: the output against the same formula in float64 on the same input codes (the quantization
of the inputs is the upstream's and is not counted; faithful is below 1 LSB). Under this
measure the normal's width matters only through the dot products' rounding, which needs
``dot_frac <= normal_frac + direction_frac + e_min - 1``: every candidate's normal gets the
fewest bits that its ``dot_frac`` allows, unless pinned (``fixed={"normal_frac": ...}``). The
search measures every candidate with the widest normal (20 bits, or the pinned width), so that
they all share one set of fragments and its noise; the confirmation measures the result as it
is, on fragments quantized to its own normal.

The input space is far too large to enumerate, so unlike :func:`fxshade.model.sizing.design`
this is a measurement, not a proof, made robust two ways:

- The fragments: half of the set from :func:`~fxshade.model.fragments.random_fragments`, half
  from :func:`~fxshade.model.fragments.stress_fragments` (the steepest part of the lobe just
  below saturation, where an error ``dc`` of the cos costs about ``C n dc`` LSBs and which
  random colours rarely reach), and :func:`~fxshade.model.fragments.corner_fragments`.
- The worst rounding phase: a fragment's error is taken as ``0.5 + |min(C, A / (C 2**F)) -
  reference|``, from the accumulator before its rounding
  (:func:`~fxshade.model.lighting.lighting_accumulators`). It bounds the error of the
  rounded output on the same fragment, and it is what that error reaches on some fragment of
  a large set, whereas the rounded error reaches it only where the exact value lies near a
  rounding boundary: its sample maximum converges far more slowly.

The configuration found is confirmed on a larger set of other seeds (random and stress
fragments in chunks, and the corners); a confirmation that fails adds its worst fragments to
the search set and the search runs again. The rsqrt's own error is proven
(:attr:`~fxshade.model.rsqrt.RsqrtConfig.error_bound`). The search keeps only configurations
that :class:`~fxshade.model.lighting.LightingConfig` accepts and whose lobe the model runs in
``int64`` (``cos_frac <= 26`` with the exact ``t``, ``lobe_internal_frac <= 30``).

**The cost** (:func:`lighting_cost`), compared lexicographically:

1. DSP blocks of the target: every record of ``LightingConfig.multiplications()`` that
   multiplies two variables, by :func:`fxshade.model.tiling.dsp_blocks` (a square by the
   squarer's plan); fabric records (the colour products) and products by constants (the
   normalization's ``1/B``, the division by ``2**b - 1``) take none.
2. Fabric bits: ``a * b`` for each fabric ``a x b`` product (``b`` gated rows of ``a`` bits),
   ``rows * (width + 1)`` for the fabric rows of each square the squarer's plan splits, and
   the rsqrt table's ``2**table_bits * (table_frac + 1)`` ROM bits.
3. Multiplier bits: ``a + b`` of every DSP product, so that a width that changes no block
   and no fabric still costs something (the normal's, for instance).

**The search** is greedy: for each count of Newton-Raphson steps it starts from generous
widths, which must pass, then repeatedly takes the cheapest single move that still passes,
among lowering one width by 1, 2, 4 or 8 bits or to the largest value with fewer DSP blocks,
and stops when no move passes. The moves are tried cheapest first and the first that passes
is taken, so that a step costs one full measurement (about 0.1 s for 2e5 fragments); a
candidate is first tried on the worst fragments seen so far (the witnesses) and measured in
full only if it passes there. The result is a local minimum of the cost: no single width can
be lowered. Nothing is cached across calls but the stages' configurations.
"""

import math
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field, fields

import numpy as np

from .datapath import _recip_split
from .fixed import check_int
from .fragments import corner_fragments, random_fragments, stress_fragments
from .lighting import CHANNELS, LightingConfig, check_fragments, lighting_accumulators, \
    lighting_reference, round_accumulators
from .targets import target as _target
from .tiling import dsp_blocks, square_plan

__all__ = ["LightingCost", "LightingSizing", "lighting_cost", "cheapest_lighting",
           "lighting_table", "SEARCHED", "CONFIRM_CHUNK"]


#: The fields :func:`cheapest_lighting` searches (``rsqrt_steps`` element by element).
SEARCHED = ("normal_frac", "dot_frac", "cos_frac", "table_bits", "table_frac", "rsqrt_steps",
            "lobe_internal_frac", "lobe_out_frac")

#: Fragments per chunk of the confirmation set (chunk ``i`` drawn with seed
#: ``confirm_seed + i``), so that its memory stays bounded.
CONFIRM_CHUNK = 1 << 17

#: The search range of each width: the configuration's own, narrowed to where the model runs
#: the lobe in int64 (cos_frac, lobe_internal_frac).
_RANGES = {"normal_frac": (6, 20), "dot_frac": (8, 30), "cos_frac": (8, 26),
           "table_bits": (2, 12), "table_frac": (2, 30), "step": (2, 30),
           "lobe_internal_frac": (8, 30), "lobe_out_frac": (4, 26)}

#: The generous start of each width, and of the steps by their count.
_GENEROUS = {"dot_frac": 28, "cos_frac": 26, "table_bits": 12,
             "table_frac": 24, "lobe_internal_frac": 30, "lobe_out_frac": 26}
_GENEROUS_STEPS = {0: (), 1: (28,), 2: (16, 28), 3: (12, 20, 28)}

#: How many of a failing measurement's worst fragments join the witnesses, and their limit.
_WITNESSES_PER_FAILURE = 64
_WITNESSES_MAX = 1 << 13


@dataclass(frozen=True)
class LightingCost:
    """The cost of a lighting configuration on a target (see the module's docstring).

    Attributes
    ----------
    dsp_blocks : int
        DSP blocks of the products of two variables.
    fabric_bits : int
        Adder bits of the fabric products and of the squarers' fabric rows.
    rom_bits : int
        ROM bits of the rsqrt seed table, ``2**table_bits * (table_frac + 1)``.
    multiplier_bits : int
        Operand bits of the DSP products.
    """
    dsp_blocks: int
    fabric_bits: int
    rom_bits: int
    multiplier_bits: int

    @property
    def key(self):
        """``(dsp_blocks, fabric_bits + rom_bits, multiplier_bits)``: compared
        lexicographically, smaller is cheaper."""
        return (self.dsp_blocks, self.fabric_bits + self.rom_bits, self.multiplier_bits)

    def to_dict(self):
        return {f.name: getattr(self, f.name) for f in fields(self)}


def lighting_cost(config, target="ecp5"):
    """The :class:`LightingCost` of ``config`` on ``target`` (``ecp5``, ``ice40`` or
    ``xilinx``), from :meth:`LightingConfig.multiplications`.

    Raises
    ------
    ValueError
        For an unknown target.
    """
    _target(target)
    dsps = fabric = multiplier = 0
    for mul in config.multiplications():
        if mul.fabric:
            fabric += mul.a_width * mul.b_width
        elif mul.variable:
            dsps += dsp_blocks(mul.a_width, mul.b_width, target, square=mul.square)
            multiplier += mul.a_width + mul.b_width
            if mul.square:
                plan = square_plan(mul.a_width, target)
                fabric += plan.rows * (plan.width + 1)
    table = 2 ** config.table_bits * (config.table_frac + 1)
    return LightingCost(dsps, fabric, table, multiplier)


@dataclass(frozen=True)
class LightingSizing:
    """The answer of :func:`cheapest_lighting`.

    Attributes
    ----------
    config : LightingConfig
    cost : LightingCost
        On ``target``.
    target : str
    max_error_lsb : float
        The bound asked for.
    search_error_lsb : float
        The largest worst-phase error over the search set (below the bound less the margin),
        measured with the widest normal (see the module's docstring).
    confirmed_error_lsb : float
        The largest worst-phase error over the confirmation set (below the bound).
    rounded_error_lsb : float
        The largest error of the output codes over the confirmation set
        (:func:`~fxshade.model.lighting.lighting_error_lsb`; at most the worst-phase one).
    margin : float
        How far below the bound the search set had to stay: the ``margin`` asked for, raised
        by the gaps of failed confirmations.
    fragments, seed : int
        The search set: ``random_fragments(config, fragments // 2, seed)``,
        ``stress_fragments(config, fragments - fragments // 2, seed)`` and the corner
        fragments, plus ``extra_fragments`` worst fragments of failed confirmations.
    confirm_fragments, confirm_seed : int
        The confirmation set: ``confirm_fragments`` fragments in chunks of
        :data:`CONFIRM_CHUNK`, chunk ``i`` drawn with seed ``confirm_seed + i``, random for an
        even ``i`` and stress for an odd one, and the corner fragments. Without confirmation
        (``confirm_fragments=0``) the confirmed and rounded errors are those of the search set.
    extra_fragments : int
    measured : int
        Configurations measured in full over the search set.
    screened : int
        Configurations rejected on the witnesses alone.
    seconds : float
        Wall time of the search.
    goal : dict
        The parameters of the search (bound, colour depth, ``n_max``, lights, normalization,
        target).
    """
    config: LightingConfig
    cost: LightingCost
    target: str
    max_error_lsb: float
    search_error_lsb: float
    confirmed_error_lsb: float
    rounded_error_lsb: float
    margin: float
    fragments: int
    seed: int
    confirm_fragments: int
    confirm_seed: int
    extra_fragments: int = 0
    measured: int = 0
    screened: int = 0
    seconds: float = 0.0
    goal: dict = field(default_factory=dict)

    def row(self):
        """One row of :func:`lighting_table`: the goal, the widths, the cost and the errors,
        as plain values."""
        config = self.config
        return {**self.goal, "normal_frac": config.normal_frac, "dot_frac": config.dot_frac,
                "cos_frac": config.cos_frac, "table_bits": config.table_bits,
                "table_frac": config.table_frac, "rsqrt_steps": list(config.rsqrt_steps),
                "lobe_internal_frac": config.lobe_internal_frac,
                "lobe_out_frac": config.lobe_out_frac, **self.cost.to_dict(),
                "search_error_lsb": self.search_error_lsb,
                "confirmed_error_lsb": self.confirmed_error_lsb,
                "rounded_error_lsb": self.rounded_error_lsb, "margin": self.margin,
                "seconds": round(self.seconds, 2)}

    def to_dict(self):
        return {"config": self.config.to_dict(), "cost": self.cost.to_dict(),
                "target": self.target, "max_error_lsb": self.max_error_lsb,
                "search_error_lsb": self.search_error_lsb,
                "confirmed_error_lsb": self.confirmed_error_lsb,
                "rounded_error_lsb": self.rounded_error_lsb, "margin": self.margin,
                "fragments": self.fragments,
                "seed": self.seed, "confirm_fragments": self.confirm_fragments,
                "confirm_seed": self.confirm_seed, "extra_fragments": self.extra_fragments,
                "measured": self.measured, "screened": self.screened,
                "seconds": self.seconds, "goal": dict(self.goal)}


def _formats_key(config):
    """What the fragments and the reference depend on: the input formats and ranges."""
    return (config.normal_frac, config.direction_frac, config.length_min, config.length_max,
            config.colour_bits, config.n_max, config.lights, config.normalization)


def _errors(inputs, reference, config, rounded=False):
    """Per fragment, the largest over the channels: the worst-phase error ``0.5 + |min(C,
    A / (C 2**F)) - reference|`` in output LSBs or, with ``rounded``, the error of the output
    codes (:func:`~fxshade.model.lighting.lighting_error_lsb`)."""
    accumulators = lighting_accumulators(inputs, config, checked=True)
    c_max = config.colour_max
    if rounded:
        got = round_accumulators(accumulators, config)
        return np.max([np.abs(got[c] - reference[c]) for c in CHANNELS], axis=0)
    scale = 1.0 / (c_max * 2.0 ** config.combine_frac)
    return 0.5 + np.max([np.abs(np.minimum(c_max, accumulators[c] * scale) - reference[c])
                         for c in CHANNELS], axis=0)


def _take(inputs, index):
    return {name: codes[index] for name, codes in inputs.items()}


def _join(*sets):
    return {name: np.concatenate([s[name] for s in sets]) for name in sets[0]}


class _Measure:
    """The search set of fragments, per input format, with its reference; the witnesses; and
    the confirmation."""

    #: Search sets kept (each format of the normal has its own).
    KEEP = 4

    def __init__(self, fragments, seed, confirm_fragments, confirm_seed):
        self.fragments, self.seed = fragments, seed
        self.confirm_fragments, self.confirm_seed = confirm_fragments, confirm_seed
        self.sets = {}
        self.witnesses = np.zeros(0, dtype=np.int64)
        self.witness_sets = {}
        self.extra = []  # (chunk, index array) of confirmation fragments
        self.measured = self.screened = 0

    @property
    def extra_count(self):
        return sum(len(index) for _, index in self.extra)

    def _chunk(self, config, chunk):
        """Chunk ``chunk`` of the confirmation set: random fragments for an even one, stress
        fragments for an odd one, of seed ``confirm_seed + chunk``."""
        start = chunk * CONFIRM_CHUNK
        count = min(CONFIRM_CHUNK, self.confirm_fragments - start)
        draw = stress_fragments if chunk % 2 else random_fragments
        return draw(config, count, self.confirm_seed + chunk)

    def search_set(self, config):
        key = _formats_key(config)
        if key not in self.sets:
            half = self.fragments // 2
            parts = [random_fragments(config, half, self.seed),
                     stress_fragments(config, self.fragments - half, self.seed),
                     corner_fragments(config)]
            parts += [_take(self._chunk(config, chunk), index) for chunk, index in self.extra]
            inputs = check_fragments(_join(*parts), config)
            if len(self.sets) >= self.KEEP:
                self.sets.pop(next(iter(self.sets)))
            self.sets[key] = (inputs, lighting_reference(inputs, config))
        return self.sets[key]

    def _witness_set(self, config):
        key = _formats_key(config)
        cached = self.witness_sets.get(key)
        if cached is None or cached[0] is not self.witnesses:
            inputs, reference = self.search_set(config)
            cached = (self.witnesses, _take(inputs, self.witnesses),
                      {c: reference[c][self.witnesses] for c in CHANNELS})
            self.witness_sets[key] = cached
        return cached[1], cached[2]

    def _add_witnesses(self, errors):
        count = min(_WITNESSES_PER_FAILURE, len(errors))
        worst = np.argpartition(errors, -count)[-count:]
        merged = np.union1d(self.witnesses, worst)
        if len(merged) > _WITNESSES_MAX:  # the new ones and as many of the others as fit
            others = np.setdiff1d(merged, worst)
            merged = np.union1d(worst, others[len(others) - (_WITNESSES_MAX - len(worst)):])
        self.witnesses = merged

    def passes(self, config, bound):
        """``(passed, max error)``: whether ``config``'s worst-phase error is below ``bound``
        on the search set (on the witnesses first)."""
        if len(self.witnesses):
            inputs, reference = self._witness_set(config)
            worst = float(_errors(inputs, reference, config).max())
            if worst >= bound:
                self.screened += 1
                return False, worst
        inputs, reference = self.search_set(config)
        errors = _errors(inputs, reference, config)
        self.measured += 1
        worst = float(errors.max())
        if worst >= bound:
            self._add_witnesses(errors)
        return worst < bound, worst

    def confirm(self, config, bound, keep=256):
        """``(worst-phase, rounded)``: the largest errors over the confirmation set (its
        chunks and the corners); where the first reaches the bound, the worst ``keep`` of its
        fragments join the search set."""
        worst = rounded = 0.0
        failing = []
        chunks = -(-self.confirm_fragments // CONFIRM_CHUNK)
        for chunk in range(-1, chunks):
            inputs = corner_fragments(config) if chunk < 0 else self._chunk(config, chunk)
            inputs = check_fragments(inputs, config)
            reference = lighting_reference(inputs, config)
            errors = _errors(inputs, reference, config)
            worst = max(worst, float(errors.max()))
            rounded = max(rounded, float(_errors(inputs, reference, config, True).max()))
            if chunk >= 0:
                failing += [(float(errors[i]), chunk, int(i))
                            for i in np.flatnonzero(errors >= bound)]
        if failing:
            failing = sorted(failing, reverse=True)[:keep]
            for chunk in sorted({c for _, c, _ in failing}):
                self.extra.append((chunk, np.array(sorted(i for _, c, i in failing
                                                          if c == chunk), dtype=np.int64)))
            self.sets.clear()
            self.witness_sets.clear()
            self.witnesses = np.zeros(0, dtype=np.int64)
        return worst, rounded


class _Space:
    """Configurations of the search, built once each, with their costs."""

    def __init__(self, base, target, pinned):
        self.base, self.target, self.pinned = base, target, pinned
        self.configs, self.costs, self.dot_max = {}, {}, {}

    def coordinates(self, steps):
        """The coordinates of the descent: the searched fields but the normal's (derived from
        ``dot_frac`` by :meth:`config`) and the pinned ones, each of the ``steps``
        fraction-bit counts as ``("rsqrt_steps", i)``."""
        names = [name for name in SEARCHED if name not in ("rsqrt_steps", "normal_frac")
                 and name not in self.pinned]
        if "rsqrt_steps" not in self.pinned:
            names += [("rsqrt_steps", i) for i in range(steps)]
        return names

    @staticmethod
    def get(values, name):
        if isinstance(name, tuple):
            return values["rsqrt_steps"][name[1]]
        return values[name]

    @staticmethod
    def put(values, name, value):
        values = dict(values)
        if isinstance(name, tuple):
            steps = list(values["rsqrt_steps"])
            steps[name[1]] = value
            values["rsqrt_steps"] = tuple(steps)
        else:
            values[name] = value
        return values

    @staticmethod
    def range(name):
        return _RANGES["step" if isinstance(name, tuple) else name]

    def config(self, values):
        """The configuration of ``values`` (the searched fields; the normal's, unless pinned,
        the fewest bits that ``dot_frac`` allows), or None if refused or if its lobe leaves
        the model's int64 route."""
        key = tuple(sorted(values.items()))
        if key not in self.configs:
            try:
                values = {**self.pinned, **values}
                if "normal_frac" not in self.pinned:
                    values["normal_frac"] = self.normal_frac(values["dot_frac"])
                config = self.base.replace(**values)
                lobe = config.lobe
                if not (lobe.fits_int64 or _recip_split(lobe) is not None):
                    config = None
            except ValueError:
                config = None
            self.configs[key] = config
        return self.configs[key]

    def measured(self, config):
        """The configuration that the search measures for ``config``: the same but for the
        normal, at its widest (or pinned) width, so that every candidate is measured on the
        same fragments (the normal's width changes no error)."""
        return config.replace(normal_frac=self.pinned.get("normal_frac",
                                                          _RANGES["normal_frac"][1]))

    def normal_frac(self, dot_frac):
        """The fewest fraction bits of the normal that keep ``dot_frac`` bits of the dot
        products (:attr:`LightingConfig.dot_frac`'s limit), 20 at most."""
        low, high = _RANGES["normal_frac"]
        return next((nf for nf in range(low, high + 1) if self.dot_frac_max(nf) >= dot_frac),
                    high)

    def dot_frac_max(self, normal_frac):
        """The most fraction bits the dot products may keep with ``normal_frac``."""
        if normal_frac not in self.dot_max:
            trial = self.base.replace(normal_frac=normal_frac, dot_frac=8)
            self.dot_max[normal_frac] = trial.dot_exact_frac + trial.rsqrt.shift_min - 1
        return self.dot_max[normal_frac]

    def cost(self, config):
        if config not in self.costs:
            self.costs[config] = lighting_cost(config, self.target)
        return self.costs[config]


def _generous(space, steps):
    """The generous start for ``steps`` Newton-Raphson steps: every width at its start value
    (pinned ones at theirs), the dot product's fraction bits at most what the widest (or the
    pinned) normal allows, and the colour fractions lowered together where the accumulator's
    62 bits refuse them; None if nothing is accepted."""
    values = {name: space.pinned.get(name, value) for name, value in _GENEROUS.items()}
    values["rsqrt_steps"] = space.pinned.get("rsqrt_steps", _GENEROUS_STEPS[steps])
    if "dot_frac" not in space.pinned:
        values["dot_frac"] = min(values["dot_frac"], space.dot_frac_max(
            space.pinned.get("normal_frac", _RANGES["normal_frac"][1])))
    for _ in range(32):
        if space.config(values) is not None:
            return values
        for name in ("cos_frac", "lobe_out_frac"):
            if name not in space.pinned and values[name] > _RANGES[name][0]:
                values[name] -= 1
    return None


def _dsp_jump(space, values, name, low, dsps):
    """The largest value of coordinate ``name`` below its current one, not below ``low``,
    whose configuration takes fewer than ``dsps`` blocks (None if none): a binary search,
    the blocks falling as the width does."""
    def fewer(value):
        config = space.config(space.put(values, name, value))
        return config is not None and space.cost(config).dsp_blocks < dsps
    high = space.get(values, name) - 1
    if high < low or not fewer(low):
        return None
    while low < high:
        middle = (low + high + 1) // 2
        if fewer(middle):
            low = middle
        else:
            high = middle - 1
    return low


def _moves(space, values, names, failed):
    """Candidate moves from ``values``, cheapest first, as ``(cost key, values, config)``:
    each coordinate lowered by 1, 2, 4 or 8 or to the largest value with fewer DSP blocks,
    never to a value at or below one that failed before (``failed``, by coordinate)."""
    dsps = space.cost(space.config(values)).dsp_blocks
    found = {}
    for name in names:
        value = space.get(values, name)
        low = max(space.range(name)[0], failed.get(name, -1) + 1)
        targets = {value - step for step in (1, 2, 4, 8) if value - step >= low}
        jump = _dsp_jump(space, values, name, low, dsps)
        if jump is not None:
            targets.add(jump)
        for lower in targets:
            moved = space.put(values, name, lower)
            config = space.config(moved)
            if config is not None:
                found[config] = (space.cost(config).key, moved, name, lower)
    return sorted(found.values(), key=lambda item: (item[0], sorted(item[1].items())))


def _descend(space, measure, values, names, bound):
    """The greedy descent from ``values``: the cheapest passing move, until none passes; then
    once more without the pruning of values that failed before. Returns ``(values, error)``,
    or ``(None, error)`` if ``values`` themselves miss ``bound``."""
    passed, worst = measure.passes(space.measured(space.config(values)), bound)
    if not passed:
        return None, worst
    failed, last = {}, False
    while True:
        for _, moved, name, lower in _moves(space, values, names, failed):
            passed, error = measure.passes(space.measured(space.config(moved)), bound)
            if passed:
                values, worst, last = moved, error, False
                break
            failed[name] = max(failed.get(name, -1), lower)
        else:
            if last:
                return values, worst
            failed, last = {}, True  # the last pass: every move once more


def _check_int(value, name, low, high=None):
    return check_int(value, name, low, high, numpy_ints=True)


def _search(space, measure, counts, bound):
    """The cheapest result of the descents for each count of steps, as ``(values, error)``,
    or None."""
    best = None
    for count in counts:
        start = _generous(space, count)
        if start is None:
            continue
        values, worst = _descend(space, measure, start, space.coordinates(count), bound)
        if values is None:
            continue
        if best is None or space.cost(space.config(values)).key < \
                space.cost(space.config(best[0])).key:
            best = (values, worst)
    return best


def cheapest_lighting(max_error_lsb=1.0, colour_bits=8, n_max=128, target="ecp5", lights=1,
                      fragments=200_000, seed=0, *, confirm_fragments=1_000_000,
                      confirm_seed=None, margin=0.15, normalization="seed", steps=(1, 2),
                      fixed=None, rounds=3):
    """The cheapest lighting configuration whose measured error is below ``max_error_lsb``.

    Parameters
    ----------
    max_error_lsb : float
        Every fragment's worst-phase error (see the module's docstring; it bounds
        :func:`~fxshade.model.lighting.lighting_error_lsb`, the largest over the channels)
        must be below this many output LSBs on the confirmation set; > 0.5 (the output
        rounding alone costs half an LSB). 1.0 is faithful.
    colour_bits : int
        Bits of the colour codes, 4 to 12.
    n_max : int
        The largest shininess, 1 to 1000.
    target : str
        ``ecp5``, ``ice40`` or ``xilinx``: whose DSP blocks the cost counts.
    lights : int
        Directional lights, 1 to 8.
    fragments : int
        Random and stress fragments of the search set, half each (besides the corner
        fragments), >= 1000.
    seed : int
        Seed of the search set's random and stress fragments.
    confirm_fragments : int
        Fragments of the confirmation set, >= 0 (0: no confirmation; see
        :class:`LightingSizing`).
    confirm_seed : int, optional
        Seed of the confirmation set's first chunk; defaults to ``seed + 1``.
    margin : float
        The search set must stay this far below ``max_error_lsb`` (0 to 0.5): a larger set
        finds larger errors near the edge of a search's result, since its worst cases need
        several roundings at their worst at once. A failed confirmation raises it by the gap
        it found before the next round.
    normalization : str
        The lobe's normalization (``none``, ``seed``, ``blinn``, ``corrected``).
    steps : tuple of int
        The counts of Newton-Raphson steps to search (0 to 3 each); the cheapest wins.
    fixed : dict, optional
        Other :class:`LightingConfig` fields, held at these values: the input formats
        (``direction_frac``, ``length_min``, ``length_max``), the ``pipeline``, or any
        searched field to pin it (``rsqrt_steps`` as a whole).
    rounds : int
        Searches at most, each after a failed confirmation, 1 to 10.

    Returns
    -------
    LightingSizing

    Raises
    ------
    ValueError
        For a parameter out of its range (naming it), or if no configuration of the search
        space meets the bound (even the generous widths miss it), or none passes its
        confirmation within ``rounds``.
    """
    started = time.perf_counter()
    if isinstance(max_error_lsb, bool) or not isinstance(max_error_lsb, (int, float)) or \
            not math.isfinite(max_error_lsb) or not max_error_lsb > 0.5:
        raise ValueError(f"max_error_lsb must be a number > 0.5 (the output rounding alone "
                         f"costs half an LSB), not {max_error_lsb!r}")
    if isinstance(margin, bool) or not isinstance(margin, (int, float)) or \
            not 0 <= margin <= 0.5:
        raise ValueError(f"margin must be a number in [0, 0.5], not {margin!r}")
    _target(target)
    fragments = _check_int(fragments, "fragments", 1000)
    seed = _check_int(seed, "seed", 0)
    confirm_fragments = _check_int(confirm_fragments, "confirm_fragments", 0)
    confirm_seed = seed + 1 if confirm_seed is None else _check_int(confirm_seed,
                                                                    "confirm_seed", 0)
    rounds = _check_int(rounds, "rounds", 1, 10)
    if not isinstance(steps, (tuple, list)) or not steps or \
            any(isinstance(s, bool) or s not in (0, 1, 2, 3) for s in steps):
        raise ValueError(f"steps must be a non-empty tuple of step counts in [0, 3], "
                         f"not {steps!r}")
    fixed = dict(fixed or {})
    allowed = {f.name for f in fields(LightingConfig)} - {"colour_bits", "n_max", "lights",
                                                          "normalization"}
    unknown = sorted(set(fixed) - allowed)
    if unknown:
        raise ValueError(f"fixed must name fields of LightingConfig other than colour_bits, "
                         f"n_max, lights and normalization (parameters here), not "
                         f"{', '.join(map(str, unknown))}")
    base_fields = {k: v for k, v in fixed.items() if k not in SEARCHED}
    pinned = {k: v for k, v in fixed.items() if k in SEARCHED}
    if "rsqrt_steps" in pinned:
        pinned["rsqrt_steps"] = tuple(pinned["rsqrt_steps"])
    base = LightingConfig(colour_bits=colour_bits, n_max=n_max, lights=lights,
                          normalization=normalization, **base_fields)
    goal = {"max_error_lsb": max_error_lsb, "colour_bits": colour_bits, "n_max": n_max,
            "lights": lights, "normalization": normalization, "target": target}
    space = _Space(base, target, pinned)
    measure = _Measure(fragments, seed, confirm_fragments, confirm_seed)
    counts = (len(pinned["rsqrt_steps"]),) if "rsqrt_steps" in pinned else \
        tuple(sorted(set(steps)))
    bound = max_error_lsb - margin
    for _ in range(rounds):
        best = _search(space, measure, counts, bound)
        if best is None:
            raise ValueError(f"no configuration meets max_error_lsb < {max_error_lsb} (less "
                             f"the margin {margin}) for colour_bits={colour_bits}, "
                             f"n_max={n_max}, lights={lights} and normalization="
                             f"{normalization!r}: even the widest searched widths miss it "
                             f"(or fixed={fixed!r} refuses them)")
        values, worst = best
        config = space.config(values)
        if confirm_fragments:
            confirmed, rounded = measure.confirm(config, max_error_lsb)
        else:
            inputs, reference = measure.search_set(space.measured(config))
            confirmed = worst
            rounded = float(_errors(inputs, reference, space.measured(config),
                                    rounded=True).max())
        if confirmed < max_error_lsb:
            break
        bound -= confirmed - worst
    else:
        raise ValueError(f"no configuration passed the confirmation over "
                         f"{confirm_fragments} fragments in {rounds} rounds (raise rounds, "
                         f"margin or fragments)")
    return LightingSizing(config=config, cost=space.cost(config), target=target,
                          max_error_lsb=max_error_lsb, search_error_lsb=worst,
                          confirmed_error_lsb=confirmed, rounded_error_lsb=rounded,
                          margin=round(max_error_lsb - bound, 12), fragments=fragments,
                          seed=seed,
                          confirm_fragments=confirm_fragments, confirm_seed=confirm_seed,
                          extra_fragments=measure.extra_count, measured=measure.measured,
                          screened=measure.screened,
                          seconds=time.perf_counter() - started, goal=goal)


def _table_case(arguments):
    n_max, colour_bits, kwargs = arguments
    try:
        return cheapest_lighting(colour_bits=colour_bits, n_max=n_max, **kwargs).row()
    except ValueError as error:
        if "no configuration" not in str(error):
            raise
        return {"max_error_lsb": kwargs.get("max_error_lsb", 1.0), "colour_bits": colour_bits,
                "n_max": n_max, "lights": kwargs.get("lights", 1),
                "normalization": kwargs.get("normalization", "seed"),
                "target": kwargs.get("target", "ecp5"), "error": str(error)}


def lighting_table(n_ranges=(16, 64, 128, 255, 1000), colour_bits=(8, 10), *, workers=1,
                   **kwargs):
    """:func:`cheapest_lighting` for every colour depth and ``n_max``: one row per case.

    Parameters
    ----------
    n_ranges : tuple of int
        The ``n_max`` of each case, 1 to 1000.
    colour_bits : tuple of int
        The colour depths, 4 to 12.
    workers : int
        Processes that run cases side by side, 1 to 64 (each case is one process's work;
        with more than one, each process's model runs one thread).
    **kwargs
        The other parameters of :func:`cheapest_lighting` (``max_error_lsb``, ``target``,
        ``lights``, ``fragments``, ``seed``, ...), the same for every case.

    Returns
    -------
    list of dict
        :meth:`LightingSizing.row` for each case, colour depth outer, ``n_max`` inner; a
        case that no configuration meets has an ``error`` entry instead of widths.
    """
    for name, values, low, high in (("n_ranges", n_ranges, 1, 1000),
                                    ("colour_bits", colour_bits, 4, 12)):
        if not isinstance(values, (tuple, list)) or not values:
            raise ValueError(f"{name} must be a non-empty tuple of ints, not {values!r}")
        for value in values:
            _check_int(value, name, low, high)
    workers = _check_int(workers, "workers", 1, 64)
    cases = [(int(n), int(bits), kwargs) for bits in colour_bits for n in n_ranges]
    if workers == 1 or len(cases) == 1:
        return [_table_case(case) for case in cases]
    with ProcessPoolExecutor(max_workers=workers, initializer=_one_thread) as pool:
        return list(pool.map(_table_case, cases))


def _one_thread():
    import os
    os.environ["FXSHADE_THREADS"] = "1"
