"""The design spaces of ``fxshade explore``: which widths and options vary, and the points drawn.

A point is a configuration, held as ``{axis: value}`` in plain JSON values (``rsqrt_steps`` a
list); :meth:`Space.config` builds its :class:`~fxshade.model.lighting.LightingConfig` or
:class:`~fxshade.model.config.DatapathConfig`. A space is a product of axes, each a tuple of
values; it is walked as a grid (every combination, in order) or sampled (``count`` distinct
combinations drawn with a seed). Combinations that the configuration refuses (it raises
``ValueError``) are skipped and counted by the reason given, never replaced by another point.
"""

import itertools
from dataclasses import dataclass, field

import numpy as np

from fxshade.model.error import check_measurable
from fxshade.model.lighting import NORMALIZATIONS

__all__ = ["Axis", "Space", "Sample", "DESIGNS", "GRID_MAX", "space_for", "parse_values",
           "LIGHT_AXES", "LOBE_AXES"]


@dataclass(frozen=True)
class Axis:
    """One parameter of a configuration and the values a sweep gives it.

    Parameters
    ----------
    name : str
        The field of the configuration (``cos_frac``, ``rsqrt_steps``, ...).
    values : tuple
        Its values in order: ints, strings, or tuples of ints (``rsqrt_steps``).
    short : str
        The prefix of the value in a point's one-line summary (``cf`` in ``cf18``).
    kind : str
        ``int``, ``choice`` (one of ``choices``) or ``steps`` (tuples of ints).
    choices : tuple
        The allowed values of a ``choice`` axis.
    """
    name: str
    values: tuple
    short: str
    kind: str = "int"
    choices: tuple = ()

    def with_values(self, values):
        return Axis(self.name, tuple(values), self.short, self.kind, self.choices)

    def text(self, value):
        """``value`` as it appears in a summary and on the command line (``16+22``, ``none``)."""
        if self.kind == "steps":
            return "+".join(str(v) for v in value) if value else "none"
        return str(value)


#: The most combinations a grid walks (each costs a configuration check, ~0.1 to 1 ms).
GRID_MAX = 1 << 14


def _ints(low, high, step=1):
    return tuple(range(low, high + 1, step))


#: The lighting unit's axes and their default values (the other fields keep their defaults,
#: or are fixed by a single-valued axis).
LIGHT_AXES = (
    Axis("normal_frac", _ints(10, 18, 2), "nf"),
    Axis("dot_frac", _ints(12, 24, 2), "df"),
    Axis("cos_frac", _ints(10, 22, 2), "cf"),
    Axis("table_bits", _ints(6, 11), "tb"),
    Axis("table_frac", _ints(8, 16, 2), "tf"),
    Axis("rsqrt_steps", ((14,), (18,), (22,), (12, 22)), "rs", "steps"),
    Axis("lobe_internal_frac", _ints(14, 26, 2), "li"),
    Axis("lobe_out_frac", _ints(10, 18, 2), "lo"),
    Axis("normalization", NORMALIZATIONS, "", "choice", NORMALIZATIONS),
    Axis("colour_bits", (8,), "cb"),
    Axis("n_max", (128,), "nm"),
    Axis("lights", (1,), "l"),
    Axis("direction_frac", (14,), "vf"),
)

#: The lobe's axes (``n`` has ``n_bits`` bits, ``t`` is exact).
LOBE_AXES = (
    Axis("cos_frac", _ints(10, 16, 2), "cf"),
    Axis("internal_frac", _ints(12, 26, 2), "if"),
    Axis("out_frac", _ints(10, 16, 2), "of"),
    Axis("rounding", ("truncate", "nearest"), "", "choice", ("truncate", "nearest")),
    Axis("normalization", NORMALIZATIONS, "", "choice", NORMALIZATIONS),
    Axis("n_bits", (10,), "nb"),
)

#: The designs and their default axes.
DESIGNS = {"light": LIGHT_AXES, "lobe": LOBE_AXES}


def parse_values(axis, text):
    """The values of ``axis`` written as on the command line.

    ``LO:HI`` or ``LO:HI:STEP`` (inclusive) or a comma list for an int axis; a comma list of
    choices; a comma list of ``+``-joined step widths (``22,16+22``, ``none`` for no step) for
    ``rsqrt_steps``.

    Raises
    ------
    ValueError
        For text that is not of that form, naming the axis.
    """
    flag = f"--axis {axis.name}"
    text = text.strip()
    if not text:
        raise ValueError(f"{flag}: give at least one value")
    if axis.kind == "choice":
        values = tuple(p.strip() for p in text.split(","))
        bad = [v for v in values if v not in axis.choices]
        if bad:
            raise ValueError(f"{flag}: {bad[0]!r} is not one of {', '.join(axis.choices)}")
    else:
        values = _numbers(axis, text)
        if values is None:
            forms = {"int": "LO:HI, LO:HI:STEP (inclusive, HI >= LO, STEP >= 1) or V1,V2,...",
                     "steps": "widths joined by + per count of steps, comma-separated "
                              "(e.g. 22,16+22; none for no step)"}[axis.kind]
            raise ValueError(f"{flag}: {text!r} is not of the form {forms}")
    if len(set(values)) != len(values):
        raise ValueError(f"{flag}: {text!r} repeats a value")
    return values


def _numbers(axis, text):
    """The values of an int or steps axis, or None if ``text`` is not of their form."""
    try:
        if axis.kind == "steps":
            return tuple(() if p.strip() == "none" else tuple(int(v) for v in p.split("+"))
                         for p in text.split(","))
        if ":" not in text:
            return tuple(int(p) for p in text.split(","))
        parts = [int(p) for p in text.split(":")]
    except ValueError:
        return None
    if len(parts) not in (2, 3) or (len(parts) == 3 and parts[2] < 1) or parts[1] < parts[0]:
        return None
    return tuple(range(parts[0], parts[1] + 1, parts[2] if len(parts) == 3 else 1))


@dataclass
class Sample:
    """The points of a space that a walk gave, and those it skipped.

    Attributes
    ----------
    points : list of dict
        ``{axis: value}`` of each valid point, in the order of the walk.
    invalid : int
        Combinations refused by the configuration.
    reasons : dict
        ``{message: count}`` of the refusals (the configuration's ValueError messages).
    tried : int
        Combinations looked at (valid and invalid).
    """
    points: list
    invalid: int = 0
    reasons: dict = field(default_factory=dict)
    tried: int = 0

    def to_dict(self):
        return {"points": len(self.points), "invalid": self.invalid, "tried": self.tried,
                "invalid_reasons": dict(sorted(self.reasons.items()))}


@dataclass(frozen=True)
class Space:
    """A design and the axes of its sweep.

    Parameters
    ----------
    design : str
        ``light`` (the fragment-lighting unit) or ``lobe``.
    axes : tuple of Axis
    """
    design: str
    axes: tuple

    def __post_init__(self):
        if self.design not in DESIGNS:
            raise ValueError(f"design must be one of {', '.join(DESIGNS)}, not "
                             f"{self.design!r}")

    @property
    def size(self):
        """Combinations in the grid."""
        size = 1
        for axis in self.axes:
            size *= len(axis.values)
        return size

    @property
    def varying(self):
        """The axes with more than one value."""
        return tuple(axis for axis in self.axes if len(axis.values) > 1)

    def point(self, values):
        """``{axis: value}`` in JSON values from the axes' values in order."""
        return {axis.name: list(value) if axis.kind == "steps" else value
                for axis, value in zip(self.axes, values)}

    def config(self, point):
        """The configuration of ``point``.

        Raises
        ------
        ValueError
            If the configuration refuses the combination (or, for the lobe, if its error
            cannot be measured in float64).
        """
        values = dict(point)
        if self.design == "light":
            from fxshade.model.lighting import LightingConfig
            if "rsqrt_steps" in values:
                values["rsqrt_steps"] = tuple(values["rsqrt_steps"])
            return LightingConfig(**values)
        from fxshade.model.config import DatapathConfig
        config = DatapathConfig.from_widths(**values)
        check_measurable(config)
        return config

    def summary(self, point):
        """A short one-line description of ``point``: its value on each varying axis."""
        axes = self.varying or self.axes
        return " ".join(f"{axis.short}{axis.text(_as_value(axis, point[axis.name]))}"
                        for axis in axes)

    def to_dict(self):
        return {"design": self.design,
                "axes": {axis.name: [list(v) if axis.kind == "steps" else v
                                     for v in axis.values] for axis in self.axes}}

    def _check(self, values, sample):
        point = self.point(values)
        sample.tried += 1
        try:
            self.config(point)
        except ValueError as error:
            sample.invalid += 1
            reason = str(error)
            sample.reasons[reason] = sample.reasons.get(reason, 0) + 1
            return None
        return point

    def grid(self):
        """Every combination, the last axis varying fastest, as a :class:`Sample`.

        Raises
        ------
        ValueError
            If the grid has more than :data:`GRID_MAX` combinations.
        """
        if self.size > GRID_MAX:
            raise ValueError(f"--grid: the space has {self.size:,} combinations, more than "
                             f"{GRID_MAX:,}; narrow the axes (--axis) or draw --points")
        sample = Sample([])
        for values in itertools.product(*(axis.values for axis in self.axes)):
            point = self._check(values, sample)
            if point is not None:
                sample.points.append(point)
        return sample

    def random(self, count, seed=0):
        """``count`` distinct valid combinations drawn with ``seed``, as a :class:`Sample`.

        Combinations are drawn uniformly without replacement; refused ones are counted and
        skipped. A grid of at most :data:`GRID_MAX` combinations is walked in a random order
        to its end if need be, so fewer than ``count`` points come back only when it holds
        fewer valid ones; a larger space is drawn from (each axis's value uniform and
        independent) at most ``1000 + 100 count`` times.

        Raises
        ------
        ValueError
            For a ``count`` below 1 or a negative ``seed``.
        """
        for name, value, low in (("count", count, 1), ("seed", seed, 0)):
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ValueError(f"{name} must be an int >= {low}, not {value!r}")
        rng = np.random.default_rng(seed)
        sizes = [len(axis.values) for axis in self.axes]
        if self.size <= GRID_MAX:
            order = (np.unravel_index(int(flat), sizes) for flat in rng.permutation(self.size))
        else:
            order = (tuple(int(rng.integers(size)) for size in sizes)
                     for _ in range(1000 + 100 * count))
        sample = Sample([])
        seen = set()
        for index in order:
            if len(sample.points) == count:
                break
            index = tuple(int(i) for i in index)
            if index in seen:
                continue
            seen.add(index)
            point = self._check([axis.values[i] for axis, i in zip(self.axes, index)],
                                sample)
            if point is not None:
                sample.points.append(point)
        return sample


def _as_value(axis, value):
    return tuple(value) if axis.kind == "steps" else value


def space_for(design, overrides=None):
    """The :class:`Space` of ``design`` with some axes' values replaced.

    Parameters
    ----------
    design : str
        ``light`` or ``lobe``.
    overrides : dict, optional
        ``{axis name: values}`` (a tuple, or text for :func:`parse_values`).

    Raises
    ------
    ValueError
        For an unknown design or axis, naming the allowed ones.
    """
    if design not in DESIGNS:
        raise ValueError(f"--design must be one of {', '.join(DESIGNS)}, not {design!r}")
    axes = {axis.name: axis for axis in DESIGNS[design]}
    for name, values in (overrides or {}).items():
        if name not in axes:
            raise ValueError(f"--axis: {name!r} is not an axis of the {design} design; its axes "
                             f"are {', '.join(axes)}")
        if isinstance(values, str):
            values = parse_values(axes[name], values)
        axes[name] = axes[name].with_values(values)
    return Space(design, tuple(axes.values()))
