"""The fragment-lighting unit: the OpenGL fixed-function colour of a fragment, without a
division, around the seed lobe.

Per fragment and colour channel, with K directional lights and an infinite viewer::

    colour = ka la + sum_i lc_i (kd max(0, N^.L_i) + ks s(n) lobe(N^.H_i) [N^.L_i > 0])

saturated to [0, 1], where ``N^ = N rsqrt(N.N)`` and ``lobe`` with its normalization ``s(n)``
is the lobe unit of :attr:`LightingConfig.lobe`. The datapath, every width read from the
configuration (the dot products are scaled by ``rsqrt(N.N)`` instead of normalizing ``N``:
two multiplications per light instead of three for the normal and none per light, and the
rsqrt runs beside the dot products rather than before them)::

    x    = N.N                                exact
    y, e = rsqrt(x)                           the rsqrt unit (table and Newton-Raphson),
                                              rsqrt(x) ~ y 2**-e
    dl_i = N.L_i, dh_i = N.H_i                exact; gate_i = dl_i > 0, exact
    |dh_i|' = round(|dh_i| 2**-e)             at dot_frac bits, below 2 (|N| 2**-e < 2**1/2)
    cos_i = sign(dh_i) round(|dh_i|' y)       in the lobe's cos format
    D_i  = round(|dl_i|' y) if gate_i         diffuse, same format, else 0
    S_i  = lobe(cos_i, n) if gate_i           the lobe unit's output code, else 0
    A    = ka la 2**F + sum_i lc_i (kd D_i 2**(F - Fc) + ks S_i 2**(F - Fs))   exact
    out  = min(C, round(A / (C 2**F)))        C = 2**colour_bits - 1, ties up

with colours as unsigned normalized codes (``code / C``), ``Fc`` and ``Fs`` the fraction bits
of the lobe's cos and output and ``F`` the larger. Lights and material travel with each
fragment in the input stream: a renderer holds them constant while a draw call's fragments
stream (uniform state), and per-fragment material (a textured ``kd``) works the same way.
"""

import functools
import math
from dataclasses import dataclass, field, fields, replace

import numpy as np

from .config import DatapathConfig, Pipeline
from .datapath import evaluate as lobe_evaluate
from .fixed import FixedFormat, check_codes, check_int
from .reference import lyon
from .rsqrt import RsqrtConfig, reduce, rsqrt_steps

__all__ = ["CHANNELS", "DIRECTION_LENGTH_MAX", "LIGHT_MODES", "NORMALIZATIONS", "LightingConfig",
           "lighting_fields", "check_fragments", "lighting_evaluate", "lighting_accumulators",
           "round_accumulators", "lighting_reference", "lighting_error_lsb"]


#: The colour channels, in port order.
CHANNELS = ("r", "g", "b")

#: The longest ``L`` or ``H`` accepted: unit vectors from the host, with room for their
#: quantization. It keeps ``|N.L| 2**-e < 2**1/2 * 1.25 < 2`` in the one integer bit of
#: :attr:`LightingConfig.dot_magnitude_format`, and the scaled dot products below 2.
DIRECTION_LENGTH_MAX = 1.25

#: How the lights share the datapath: ``parallel`` (a lane per light, one fragment per clock)
#: or ``multiplexed`` (one lane, the lights in turn: one fragment per ``lights`` clocks).
LIGHT_MODES = ("parallel", "multiplexed")

#: The lobe normalizations the unit offers (:class:`~fxshade.model.config.NormKind` presets).
NORMALIZATIONS = ("none", "seed", "blinn", "corrected")

_AXES = ("x", "y", "z")


#: The parameters of the rsqrt and lobe configurations that a LightingConfig sets from its own
#: fields, by the name the stage's errors give them.
_STAGE_NAMES = {"steps": "rsqrt_steps", "internal_frac": "lobe_internal_frac",
                "out_frac": "lobe_out_frac"}


def _stage_error(error):
    """A stage configuration's ValueError, its parameter renamed to the LightingConfig field."""
    text = str(error)
    for name, field_name in _STAGE_NAMES.items():
        if text.startswith(name) and not text[len(name):len(name) + 1].isalpha() and \
                text[len(name):len(name) + 1] != "_":
            return ValueError(field_name + text[len(name):])
    return ValueError(text)


@dataclass(frozen=True)
class LightingConfig:
    """Formats and options of the fragment-lighting unit.

    Parameters
    ----------
    normal_frac : int
        Fraction bits of the normal's components, 6 to 20; they are signed with one integer
        bit, so a component lies in [-2, 2).
    length_min, length_max : float
        The accepted length of ``N``, ``0 < length_min <= length_max < 2``; interpolated unit
        normals are shorter than 1. The model refuses normals outside the range.
    direction_frac : int
        Fraction bits of ``L`` and ``H`` (unit vectors from the host), 6 to 20, signed with
        one integer bit.
    colour_bits : int
        Bits of every colour code, 4 to 12; a code ``k`` means ``k / (2**colour_bits - 1)``.
    n_max : int
        The largest shininess, 1 to 1000 (integer exponents; GL's range is 0 to 128).
    lights : int
        Directional lights, 1 to 8.
    light_mode : str
        ``parallel``: one lane (dot products, scalings, lobe) per light, one fragment per
        clock. ``multiplexed``: one lane that takes the lights in turn and accumulates their
        terms, one fragment per ``lights`` clocks, with a light's share of the multipliers.
        The outputs are the same (the accumulation is exact).
    dot_frac : int
        Fraction bits kept of the dot products' magnitudes before the rsqrt scaling, 8 to 30.
    cos_frac : int
        Fraction bits of the scaled ``N^.H`` (the lobe's cos) and ``N^.L``, 8 to 30.
    table_bits, table_frac, rsqrt_steps : int, int, tuple of int
        The rsqrt unit's seed table and Newton-Raphson steps (:class:`RsqrtConfig`).
    lobe_internal_frac, lobe_out_frac : int
        Fraction bits of the lobe's squarings and of its output ``S``.
    normalization : str
        The lobe's energy normalization (``none``, ``seed``, ``blinn``, ``corrected``).
    pipeline : Pipeline
        Register placement and multiplier mapping of the RTL, shared by every stage.

    Raises
    ------
    ValueError
        For a field outside its range or an impossible combination, naming the field: the
        rsqrt's (:class:`RsqrtConfig`) and the lobe's (:class:`DatapathConfig`) errors name
        the field of this class that sets them.
    """
    normal_frac: int = 14
    length_min: float = 0.5
    length_max: float = 1.0
    direction_frac: int = 14
    colour_bits: int = 8
    n_max: int = 128
    lights: int = 1
    light_mode: str = "parallel"
    dot_frac: int = 17
    cos_frac: int = 18
    table_bits: int = 10
    table_frac: int = 12
    rsqrt_steps: tuple = (22,)
    lobe_internal_frac: int = 22
    lobe_out_frac: int = 16
    normalization: str = "seed"
    pipeline: Pipeline = field(default_factory=Pipeline)

    def __post_init__(self):
        if not isinstance(self.rsqrt_steps, (tuple, list)) or len(self.rsqrt_steps) > 3:
            raise ValueError(f"rsqrt_steps must be a tuple of at most 3 fraction-bit counts, "
                             f"not {self.rsqrt_steps!r}")
        object.__setattr__(self, "rsqrt_steps", tuple(self.rsqrt_steps))
        for index, frac in enumerate(self.rsqrt_steps):
            check_int(frac, f"rsqrt_steps[{index}]", 2, 30)
        if self.normalization not in NORMALIZATIONS:
            raise ValueError(f"normalization must be one of {', '.join(NORMALIZATIONS)}, not "
                             f"{self.normalization!r}")
        if self.light_mode not in LIGHT_MODES:
            raise ValueError(f"light_mode must be one of {', '.join(LIGHT_MODES)}, not "
                             f"{self.light_mode!r}")
        check_int(self.normal_frac, "normal_frac", 6, 20)
        check_int(self.direction_frac, "direction_frac", 6, 20)
        check_int(self.colour_bits, "colour_bits", 4, 12)
        check_int(self.n_max, "n_max", 1, 1000)
        check_int(self.lights, "lights", 1, 8)
        check_int(self.dot_frac, "dot_frac", 8, 30)
        check_int(self.cos_frac, "cos_frac", 8, 30)
        check_int(self.table_bits, "table_bits", 2, 12)
        check_int(self.table_frac, "table_frac", 2, 30)
        check_int(self.lobe_internal_frac, "lobe_internal_frac", 8, 40)
        check_int(self.lobe_out_frac, "lobe_out_frac", 4, 30)
        for name in ("length_min", "length_max"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                    not math.isfinite(value):
                raise ValueError(f"{name} must be a finite number, not {value!r}")
        if not 0 < self.length_min <= self.length_max < 2:
            raise ValueError(f"length_min and length_max must satisfy 0 < length_min <= "
                             f"length_max < 2, not {self.length_min} and {self.length_max}")
        if not isinstance(self.pipeline, Pipeline):
            raise TypeError(f"pipeline must be a Pipeline, not {type(self.pipeline).__name__}")
        if self.pipeline.registers != "every" or self.pipeline.mul_input_regs or \
                self.pipeline.mul_output_regs:
            raise ValueError("the lighting unit's pipeline must have registers='every' and no "
                             "extra multiplier registers (mul_input_regs = mul_output_regs = 0)")
        # Built here, so that a bad combination fails now, naming its field.
        try:
            self.rsqrt
            self.lobe
        except ValueError as error:
            raise _stage_error(error) from None
        dot_frac_max = self.dot_exact_frac + self.rsqrt.shift_min - 1
        if self.dot_frac > dot_frac_max:
            raise ValueError(f"dot_frac must be at most {dot_frac_max} (the exact dot's fraction "
                             f"bits less the rsqrt's left shift and a rounding bit), not "
                             f"{self.dot_frac}")
        if self.accumulator_bits > 62:
            raise ValueError(f"the colour accumulator needs {self.accumulator_bits} bits; at most "
                             f"62 are supported (fewer lights, colour bits or fraction bits)")

    # The lanes.

    @property
    def lanes(self):
        """Lanes of the datapath: one per light in ``parallel`` mode, else one."""
        return self.lights if self.light_mode == "parallel" else 1

    @property
    def clocks_per_fragment(self):
        """Clocks the unit takes per fragment at full rate: 1, or ``lights`` when
        multiplexed."""
        return self.lights // self.lanes

    # Formats of the ports.

    @property
    def normal_format(self):
        return FixedFormat(True, self.normal_frac + 2, self.normal_frac)

    @property
    def direction_format(self):
        return FixedFormat(True, self.direction_frac + 2, self.direction_frac)

    @property
    def colour_format(self):
        return FixedFormat(False, self.colour_bits, 0)

    @property
    def colour_max(self):
        """``C``, the code of 1.0."""
        return 2 ** self.colour_bits - 1

    def colour_codes(self, values):
        """The codes nearest to colour values in [0, 1] (``round(v C)``): int64."""
        return np.rint(np.asarray(values, dtype=np.float64) * self.colour_max).astype(np.int64)

    @property
    def n_format(self):
        return FixedFormat(False, self.n_max.bit_length(), 0)

    # The stages' configurations.

    @property
    def x_format(self):
        """``N.N``, exact: twice the normal's fraction bits, below 12."""
        return FixedFormat(False, 2 * self.normal_frac + 4, 2 * self.normal_frac)

    @property
    def rsqrt(self):
        """The rsqrt unit's configuration, for ``x`` in ``[length_min**2, length_max**2]``."""
        return _rsqrt_config(self.x_format, self.length_min ** 2, self.length_max ** 2,
                             self.table_bits, self.table_frac, self.rsqrt_steps)

    @property
    def lobe(self):
        """The lobe unit's configuration: its cos is the scaled ``N^.H``."""
        return _lobe_config(self.cos_frac, self.n_format.word_bits, self.lobe_internal_frac,
                            self.lobe_out_frac, self.normalization, self.pipeline)

    @property
    def dot_exact_frac(self):
        """Fraction bits of the exact dot products ``N.L`` and ``N.H``."""
        return self.normal_frac + self.direction_frac

    @property
    def dot_format(self):
        """The exact signed dot product: three products of components below 2 in magnitude."""
        return FixedFormat(True, self.dot_exact_frac + 5, self.dot_exact_frac)

    @property
    def dot_magnitude_format(self):
        """``|N.L|' = round(|N.L| 2**-e)`` at ``dot_frac`` bits (at most ``dot_exact_frac``):
        below ``2**1/2 |L|``, so one integer bit holds it."""
        frac = min(self.dot_frac, self.dot_exact_frac)
        return FixedFormat(False, frac + 1, frac)

    @property
    def cos_format(self):
        """The scaled dot products, signed (``|N^.L| <= |L| < 2``)."""
        return self.lobe.cos

    @property
    def diffuse_format(self):
        """``D``, non-negative."""
        return FixedFormat(False, self.cos_frac + 1, self.cos_frac)

    @property
    def specular_format(self):
        """``S``, the lobe's output."""
        return self.lobe.out.fmt

    @property
    def combine_frac(self):
        """``F``: the fraction bits of the colour accumulator."""
        return max(self.cos_frac, self.specular_format.frac_bits)

    @property
    def term_bits(self):
        """Bits of ``kd D 2**(F - Fc) + ks S 2**(F - Fs)``."""
        f = self.combine_frac
        diffuse = self.colour_bits + self.diffuse_format.word_bits + f - self.cos_frac
        specular = self.colour_bits + self.specular_format.word_bits + \
            f - self.specular_format.frac_bits
        return max(diffuse, specular) + 1

    @property
    def accumulator_bits(self):
        """Bits of ``A``: the ambient product and one ``lc`` term per light."""
        ambient = 2 * self.colour_bits + self.combine_frac
        light = self.colour_bits + self.term_bits
        return max(ambient, light) + math.ceil(math.log2(self.lights + 1))

    @property
    def divide_constants(self):
        """``(M, s)``: ``floor(B / C) = (B M) >> s`` for every ``0 <= B < C**2``, with
        ``M = ceil(2**s / C)`` and the smallest such ``s`` (division by an invariant integer:
        ``(M C - 2**s) (C**2 - 1) < 2**s`` suffices)."""
        c_max = self.colour_max
        s = 2 * self.colour_bits
        while True:
            m = -(-(1 << s) // c_max)
            if (m * c_max - (1 << s)) * (c_max * c_max - 1) < (1 << s):
                return m, s
            s += 1

    @property
    def rounded_bits(self):
        """Bits of ``B = (A + C 2**(F - 1)) >> F``."""
        return self.accumulator_bits - self.combine_frac + 1

    def multiplications(self):
        """Every multiplication of the datapath, as :class:`~fxshade.model.config.Multiplication`
        records: the one inventory that the RTL builds and sizing prices.

        ``normal_square_{x,y,z}`` (the magnitudes of N's components squared); per lane ``i``
        (:attr:`lanes`: a light each, or one lane for every light) the magnitude products
        ``dot_l{i}{x,y,z}`` and ``dot_h{i}{x,y,z}``; the rsqrt's steps,
        ``rsqrt{k}_square`` (``y**2``), ``rsqrt{k}_m`` (``m y**2``) and ``rsqrt{k}_h``
        (``y h``); ``scale_l{i}``, ``scale_h{i}`` (``|d|' y``); the lobe's own, prefixed
        ``lobe{i}_``; the colour products, in the fabric: ``ka{c}`` (``ka la``), ``kd{i}{c}``,
        ``ks{i}{c}`` and ``lc{i}{c}``; and ``divide`` (by the constant ``M``).
        """
        from .config import Multiplication
        normal = self.normal_format.word_bits
        direction = self.direction_format.word_bits
        result = [Multiplication(f"normal_square_{axis}", normal, normal, square=True)
                  for axis in _AXES]
        for light in range(self.lanes):
            for vector in "lh":
                result += [Multiplication(f"dot_{vector}{light}{axis}", normal, direction)
                           for axis in _AXES]
        rsqrt = self.rsqrt
        result += rsqrt.multiplications()
        magnitude = self.dot_magnitude_format.word_bits
        y_width = rsqrt.y_format.word_bits
        colour = self.colour_bits
        term = self.term_bits
        for light in range(self.lanes):
            result += [Multiplication(f"scale_{vector}{light}", magnitude, y_width)
                       for vector in "lh"]
            result += [replace(mul, name=f"lobe{light}_{mul.name}")
                       for mul in self.lobe.multiplications()]
        result += [Multiplication(f"ka{c}", colour, colour, fabric=True) for c in CHANNELS]
        for light in range(self.lanes):
            result += [Multiplication(f"kd{light}{c}", self.diffuse_format.word_bits, colour,
                                      fabric=True) for c in CHANNELS]
            result += [Multiplication(f"ks{light}{c}", self.specular_format.word_bits, colour,
                                      fabric=True) for c in CHANNELS]
            result += [Multiplication(f"lc{light}{c}", term, colour, fabric=True)
                       for c in CHANNELS]
        magic, _ = self.divide_constants
        result.append(Multiplication("divide", 2 * colour, magic.bit_length(), magic))
        return tuple(result)

    # Serialization.

    def replace(self, **changes):
        return replace(self, **changes)

    def summary(self):
        """The configuration in one line of words, for reports and logs.

        For example, for the default: ``1 light, N s16.14 (|N| 0.5 to 1), L and H s16.14,
        colour 8 bits, n 1 to 128, dot 17 bits, rsqrt table 10 index bits x 12 fraction bits
        + Newton 22 bits; lobe: cos s20.18 / n u8.0 / out u20.16, ...`` (the lobe as
        :meth:`DatapathConfig.summary <fxshade.model.config.DatapathConfig.summary>` words it,
        with the shared RTL options). :meth:`to_dict` has every field.
        """
        lights = f"{self.lights} light{'s' if self.lights > 1 else ''}"
        newton = (" + Newton " + "/".join(map(str, self.rsqrt_steps)) + " bits"
                  if self.rsqrt_steps else ", no Newton step")
        return (f"{lights}, N {self.normal_format} (|N| {self.length_min:g} to "
                f"{self.length_max:g}), L and H {self.direction_format}, colour "
                f"{self.colour_bits} bits, n 1 to {self.n_max}, dot {self.dot_frac} bits, "
                f"rsqrt table {self.table_bits} index bits x {self.table_frac} fraction bits"
                f"{newton}; lobe: {self.lobe.summary()}")

    def to_dict(self):
        data = {f.name: getattr(self, f.name) for f in fields(self)}
        data["rsqrt_steps"] = list(self.rsqrt_steps)
        data["pipeline"] = self.pipeline.to_dict()
        return data

    @classmethod
    def from_dict(cls, data):
        if not isinstance(data, dict):
            raise ValueError(f"a lighting configuration must be an object, not {data!r}")
        known = {f.name for f in fields(cls)}
        if set(data) - known:
            raise ValueError(f"unknown lighting configuration keys: "
                             f"{', '.join(sorted(set(data) - known))}")
        values = dict(data)
        if "pipeline" in values:
            values["pipeline"] = Pipeline.from_dict(values["pipeline"])
        if "rsqrt_steps" in values:
            if not isinstance(values["rsqrt_steps"], list):
                raise ValueError(f"rsqrt_steps must be a list, not {values['rsqrt_steps']!r}")
            values["rsqrt_steps"] = tuple(values["rsqrt_steps"])
        return cls(**values)


@functools.lru_cache(maxsize=256)
def _rsqrt_config(x, x_min, x_max, table_bits, table_frac, steps):
    # Shared by the configurations that agree on them: the table and its proof are built once.
    return RsqrtConfig(x=x, x_min=x_min, x_max=x_max, table_bits=table_bits,
                       table_frac=table_frac, steps=steps)


@functools.lru_cache(maxsize=256)
def _lobe_config(cos_frac, n_bits, internal_frac, out_frac, normalization, pipeline):
    return DatapathConfig.from_widths(cos_frac=cos_frac, n_bits=n_bits,
                                      internal_frac=internal_frac, out_frac=out_frac,
                                      normalization=normalization, pipeline=pipeline)


def lighting_fields(config):
    """``(inputs, outputs)``: ``{field: FixedFormat}`` of the unit's ports, in port order.

    Inputs: ``nx ny nz``; per light ``i``: ``l{i}x l{i}y l{i}z`` (``L``), ``h{i}x h{i}y h{i}z``
    (``H``), ``lc{i}r lc{i}g lc{i}b`` (its colour); the material ``ka* kd* ks*`` per channel
    and ``n``; the ambient light ``la*``. Outputs: ``r g b``.
    """
    inputs = {f"n{axis}": config.normal_format for axis in _AXES}
    for light in range(config.lights):
        inputs.update({f"l{light}{axis}": config.direction_format for axis in _AXES})
        inputs.update({f"h{light}{axis}": config.direction_format for axis in _AXES})
        inputs.update({f"lc{light}{c}": config.colour_format for c in CHANNELS})
    for name in ("ka", "kd", "ks"):
        inputs.update({f"{name}{c}": config.colour_format for c in CHANNELS})
    inputs["n"] = config.n_format
    inputs.update({f"la{c}": config.colour_format for c in CHANNELS})
    return inputs, {c: config.colour_format for c in CHANNELS}


def check_fragments(inputs, config):
    """``inputs`` as flat int64 arrays, checked; raises naming the field.

    Parameters
    ----------
    inputs : dict of array_like
        ``{field: codes}`` of :func:`lighting_fields`, every field of the same length.
    config : LightingConfig

    Returns
    -------
    dict
        ``{field: int64 array}``, in port order.

    Raises
    ------
    ValueError
        For missing or unknown fields, fields of unequal lengths, a code outside its format,
        a normal whose length lies outside ``[length_min, length_max]``, an ``L`` or ``H``
        longer than :data:`DIRECTION_LENGTH_MAX`, or ``n`` above ``n_max``.
    TypeError
        For codes not of an integer dtype (as :func:`~fxshade.model.fixed.check_codes`).
    """
    formats, _ = lighting_fields(config)
    if not isinstance(inputs, dict):
        raise ValueError(f"inputs must be a dict of the fields {', '.join(formats)}, not "
                         f"{type(inputs).__name__}")
    missing = [name for name in formats if name not in inputs]
    unknown = sorted(map(str, set(inputs) - set(formats)))
    if missing or unknown:
        parts = ([f"lacks {', '.join(missing)}"] if missing else []) + \
            ([f"has unknown fields {', '.join(unknown)}"] if unknown else [])
        raise ValueError(f"inputs {' and '.join(parts)} (the fields of {config.lights} "
                         f"light(s) are {', '.join(formats)})")
    checked = {name: check_codes(np.asarray(inputs[name]).reshape(-1), fmt,
                                 f"inputs[{name!r}]").astype(np.int64)
               for name, fmt in formats.items()}
    first = next(iter(formats))
    for name, codes in checked.items():
        if len(codes) != len(checked[first]):
            raise ValueError(f"inputs[{name!r}] has {len(codes)} codes and inputs[{first!r}] "
                             f"{len(checked[first])}: every field must have the same length")
    n = checked["n"]
    if n.size and n.max() > config.n_max:
        raise ValueError(f"inputs['n'] must lie in [0, {config.n_max}] (n_max), not "
                         f"{int(n.max())}")
    x = normal_square(checked, config)
    rsqrt = config.rsqrt
    bad = (x < rsqrt.x_min_code) | (x > rsqrt.x_max_code)
    if bad.any():
        index = int(np.flatnonzero(bad)[0])
        length = math.sqrt(int(x[index]) * 2.0 ** -config.x_format.frac_bits)
        raise ValueError(f"the normal (nx, ny, nz) must have a length in [{config.length_min}, "
                         f"{config.length_max}] (length_min, length_max), not {length:.6g} "
                         f"at fragment {index}")
    # |V|**2 <= 1.25**2 in codes: 16 V.V <= 25 2**(2 frac).
    limit = 25 << (2 * config.direction_frac)
    for light in range(config.lights):
        for vector in "lh":
            codes = [checked[f"{vector}{light}{axis}"] for axis in _AXES]
            long = 16 * sum(c * c for c in codes) > limit
            if long.any():
                index = int(np.flatnonzero(long)[0])
                length = math.sqrt(sum(int(c[index]) ** 2 for c in codes)) * \
                    2.0 ** -config.direction_frac
                name = f"{vector}{light}"
                raise ValueError(f"the vector ({name}x, {name}y, {name}z) must have a length of "
                                 f"at most {DIRECTION_LENGTH_MAX} (a unit vector), not "
                                 f"{length:.6g} at fragment {index}")
    return checked


def normal_square(inputs, config):
    """``N.N`` codes (:attr:`LightingConfig.x_format`), exact."""
    return sum(inputs[f"n{axis}"] * inputs[f"n{axis}"] for axis in _AXES)


def dot(inputs, vector, config):
    """``N.V`` codes for the light vector ``vector`` (``"l0"``, ``"h0"``, ...), exact."""
    return sum(inputs[f"n{axis}"] * inputs[f"{vector}{axis}"] for axis in _AXES)


def dot_magnitude(dots, e, config):
    """``|d|' = round(|d| 2**-e)`` codes of :attr:`LightingConfig.dot_magnitude_format` for exact
    dot products ``dots`` and the rsqrt shifts ``e``."""
    fmt = config.dot_magnitude_format
    shift = config.dot_exact_frac - fmt.frac_bits + e
    magnitude = (np.abs(dots) + (np.int64(1) << (shift - 1))) >> shift
    if magnitude.size and magnitude.max() > fmt.max_code:
        raise AssertionError("a dot product's magnitude exceeds its format")
    return magnitude


def scale(dots, y, e, config):
    """``sign(d) round(|d|' y)`` in the cos format: the rsqrt scaling of exact dot products
    ``dots`` (``rsqrt(N.N) ~ y 2**-e``); exact when the cos format has as many fraction bits
    as the product or more."""
    product = dot_magnitude(dots, e, config) * y
    shift = config.dot_magnitude_format.frac_bits + config.rsqrt.y_format.frac_bits - \
        config.cos_frac
    if shift > 0:
        rounded = (product + (np.int64(1) << (shift - 1))) >> shift
    else:
        rounded = product << -shift
    return np.where(dots < 0, -rounded, rounded)


def accumulate(inputs, diffuse, specular, config):
    """The accumulators ``{r, g, b}`` (``A``, :attr:`LightingConfig.accumulator_bits`) from
    the diffuse and specular codes of every light (lists of arrays, already gated)."""
    f = config.combine_frac
    fd = f - config.cos_frac
    fs = f - config.specular_format.frac_bits
    accumulators = {}
    for c in CHANNELS:
        acc = (inputs[f"ka{c}"] * inputs[f"la{c}"]) << f
        for light, (d, s) in enumerate(zip(diffuse, specular)):
            term = ((inputs[f"kd{c}"] * d) << fd) + ((inputs[f"ks{c}"] * s) << fs)
            acc = acc + inputs[f"lc{light}{c}"] * term
        accumulators[c] = acc
    return accumulators


def combine(inputs, diffuse, specular, config):
    """The output codes ``{r, g, b}`` from the diffuse and specular codes of every light
    (lists of arrays, already gated)."""
    return round_accumulators(accumulate(inputs, diffuse, specular, config), config)


def round_accumulators(accumulators, config):
    """``min(C, round(A / (C 2**F)))``, ties up, exactly: the output codes of the
    accumulators ``{r, g, b}``."""
    f = config.combine_frac
    c_max = config.colour_max
    return {c: np.minimum(c_max, ((acc + (c_max << (f - 1))) >> f) // c_max)
            for c, acc in accumulators.items()}


def lighting_evaluate(inputs, config=None, *, threads=None, checked=False):
    """The bit-accurate colour codes of fragments.

    Parameters
    ----------
    inputs : dict of array_like
        ``{field: codes}`` of :func:`lighting_fields`.
    config : LightingConfig, optional
    threads : int, optional
        Threads of the lobe's model.
    checked : bool
        Whether ``inputs`` were already checked by :func:`check_fragments`.

    Returns
    -------
    dict
        ``{"r", "g", "b"}``: int64 codes.

    Raises
    ------
    ValueError
        As :func:`check_fragments`: for a missing field, a code outside its format, a normal
        outside the length range, a light vector too long or an exponent above ``n_max``.
    TypeError
        For codes not of an integer dtype.
    """
    config = LightingConfig() if config is None else config
    if not checked:
        inputs = check_fragments(inputs, config)
    return combine(inputs, *_terms(inputs, config, threads), config)


def lighting_accumulators(inputs, config=None, *, threads=None, checked=False):
    """The colour accumulators of fragments before their rounding, bit-accurate:
    ``{"r", "g", "b"}`` of int64 codes ``A``, with ``out = min(C, round(A / (C 2**F)))``
    (:func:`round_accumulators`); ``A / (C 2**F)`` is the output in LSBs, unrounded.

    Parameters and errors as :func:`lighting_evaluate`.
    """
    config = LightingConfig() if config is None else config
    if not checked:
        inputs = check_fragments(inputs, config)
    return accumulate(inputs, *_terms(inputs, config, threads), config)


def _terms(inputs, config, threads):
    """``(diffuse, specular)``: the gated codes ``D_i`` and ``S_i`` of every light."""
    rsqrt = config.rsqrt
    e, m = reduce(normal_square(inputs, config), rsqrt)
    y = rsqrt_steps(m, rsqrt)
    diffuse, specular = [], []
    lobe = config.lobe
    for light in range(config.lights):
        dl = dot(inputs, f"l{light}", config)
        dh = dot(inputs, f"h{light}", config)
        gate = dl > 0
        diffuse.append(np.where(gate, scale(dl, y, e, config), 0))
        s = lobe_evaluate(scale(dh, y, e, config), inputs["n"], lobe, threads=threads)
        specular.append(np.where(gate, s, 0))
    return diffuse, specular


def lighting_reference(inputs, config=None, *, lobe=None):
    """The same formula in float64 with exact normalization and dot products and the seed
    lobe in real arithmetic: ``{"r", "g", "b"}`` in output LSBs (unrounded, saturated).

    ``lobe``, a function ``lobe(c, n)`` of float arrays (``c = N^.H``), replaces the seed lobe
    (for instance by Blinn-Phong's ``cos**n``); the normalization ``s(n)`` and the gating stay.
    """
    config = LightingConfig() if config is None else config
    inputs = check_fragments(inputs, config)
    fn = 2.0 ** -config.normal_frac
    fl = 2.0 ** -config.direction_frac
    normal = [inputs[f"n{axis}"] * fn for axis in _AXES]
    inv_length = 1.0 / np.sqrt(sum(v * v for v in normal))
    c_max = float(config.colour_max)
    settings = config.lobe
    if lobe is None:
        def lobe(c, n):
            return lyon(c, n, settings.exponent)
    n = inputs["n"].astype(np.float64)
    norm = settings.normalization.factor(n) if settings.normalization.enabled else 1.0
    outputs = {}
    terms = []
    for light in range(config.lights):
        dl = sum(normal[i] * (inputs[f"l{light}{axis}"] * fl) for i, axis in enumerate(_AXES))
        dh = sum(normal[i] * (inputs[f"h{light}{axis}"] * fl) for i, axis in enumerate(_AXES))
        gate = dl > 0
        diffuse = np.where(gate, dl * inv_length, 0.0)
        specular = np.where(gate, lobe(dh * inv_length, n) * norm, 0.0)
        terms.append((diffuse, specular))
    for c in CHANNELS:
        total = inputs[f"ka{c}"] * inputs[f"la{c}"] / c_max ** 2
        for light, (diffuse, specular) in enumerate(terms):
            total = total + inputs[f"lc{light}{c}"] / c_max * (
                inputs[f"kd{c}"] / c_max * diffuse + inputs[f"ks{c}"] / c_max * specular)
        outputs[c] = np.clip(total, 0.0, 1.0) * c_max
    return outputs


def lighting_error_lsb(inputs, config=None, *, threads=None):
    """``|out - reference|`` in output LSBs, the largest over the channels, per fragment."""
    config = LightingConfig() if config is None else config
    got = lighting_evaluate(inputs, config, threads=threads)
    want = lighting_reference(inputs, config)
    return np.max([np.abs(got[c] - want[c]) for c in CHANNELS], axis=0)
