"""The fragment-lighting unit and its stages as :class:`~fxshade.hdl.unit.Unit` objects: the
lighting unit (``light``) and, each alone, the rsqrt (``rsqrt``), the dot products (``dot``)
and the colour combine (``combine``), so that every stage is exported, co-simulated and
synthesized by the same flows as the whole.
"""

import numpy as np

from fxshade.model.config import Pipeline
from fxshade.model.fragments import corner_fragments, random_fragments
from fxshade.model.lighting import (CHANNELS, LightingConfig, combine, dot, lighting_evaluate,
                                    lighting_fields, normal_square)
from fxshade.model.rsqrt import RsqrtConfig, rsqrt_evaluate
from fxshade.model.targets import PLAIN_MAPPINGS

from .unit import Unit, check_mapping_options

__all__ = ["Light", "Rsqrt", "Dot", "Combine", "LIGHTING_DESIGNS"]


#: The units of the lighting family, as ``--design`` names them.
LIGHTING_DESIGNS = ("light", "rsqrt", "dot", "combine")

_AXES = ("x", "y", "z")


def _simulatable(mapping):
    # ecp5's MULT18X18D has a behavioural model in fxshade/sim/verify/models.
    return mapping in PLAIN_MAPPINGS + ("ecp5",)


class _NoExhaustive:
    def exhaustive_blocks(self, rows=1 << 20):
        raise ValueError(f"the {self.kind} unit's input space has {self.exhaustive_count:.3g} "
                         f"vectors: too many to enumerate; use random and corner vectors")


class Light(_NoExhaustive, Unit):
    """The fragment-lighting unit (:class:`~fxshade.hdl.lighting.LightingUnit`): the colour of a
    fragment from its normal, the lights and the material, bit-exact to
    :func:`fxshade.model.lighting.lighting_evaluate`.

    Parameters
    ----------
    config : LightingConfig, optional
        Its ``pipeline`` (multiplier mapping, split adders, registered stall) is part of it.
    """

    kind = "light"
    config_type = LightingConfig
    name = "fxshade_light"

    @property
    def description(self):
        c = self._config
        lanes = "" if c.lights == 1 else \
            (" in parallel lanes" if c.lanes > 1 else " multiplexed on one lane")
        return (f"fragment-lighting unit, {c.lights} light(s){lanes}, {c.colour_bits}-bit colour, "
                f"rsqrt by a 2^{c.table_bits} table and {len(c.rsqrt_steps)} Newton step(s)")

    @property
    def input_formats(self):
        return lighting_fields(self._config)[0]

    @property
    def output_formats(self):
        return lighting_fields(self._config)[1]

    @property
    def latency(self):
        from .lighting import lighting_latency
        return lighting_latency(self._config)

    @property
    def samples_per_clock(self):
        return 1 / self._config.clocks_per_fragment

    @property
    def simulatable(self):
        return _simulatable(self._config.pipeline.multiplier)

    def _evaluate(self, inputs, threads=None):
        return lighting_evaluate(inputs, self._config, threads=threads)

    def component(self, *, behavioural_dsp=False):
        from .lighting import LightingUnit
        return LightingUnit(self._config, behavioural_dsp=behavioural_dsp)

    def corner_inputs(self):
        return corner_fragments(self._config)

    def uniform_inputs(self, count, seed=0):
        """Fragments with normals, lights and half vectors uniform in direction (no bias to the
        highlight) and uniform colour codes."""
        return random_fragments(self._config, count, seed, highlight_fraction=0.0)

    def random_inputs(self, count, seed=0):
        return random_fragments(self._config, count, seed)


class _StageOptions:
    """The pipeline options of a stage whose configuration has no pipeline: the multiplier
    mapping, the stall (registered or none) and split adders, as the fields of
    :class:`~fxshade.model.config.Pipeline` of the same names."""

    def __init__(self, config=None, *, multiplier="generic", registered_stall=False,
                 split_adders=False, free_running=False):
        super().__init__(config)
        check_mapping_options(multiplier, registered_stall)
        self._pipeline = Pipeline(multiplier=multiplier, registered_stall=registered_stall,
                                  split_adders=split_adders, free_running=free_running)

    def options(self):
        return {name: getattr(self._pipeline, name)
                for name in ("multiplier", "registered_stall", "split_adders", "free_running")}

    @property
    def simulatable(self):
        return _simulatable(self._pipeline.multiplier)


class Rsqrt(_StageOptions, Unit):
    """The rsqrt stage (:class:`~fxshade.hdl.lighting.RsqrtUnit`): ``x`` in, ``rsqrt(x) ~ y
    2**-e`` out, bit-exact to :func:`fxshade.model.rsqrt.rsqrt_evaluate`."""

    kind = "rsqrt"
    config_type = RsqrtConfig
    name = "fxshade_rsqrt"

    @property
    def description(self):
        c = self._config
        return f"rsqrt by a 2^{c.table_bits} seed table and {len(c.steps)} Newton step(s)"

    @property
    def input_formats(self):
        return {"x": self._config.x}

    @property
    def output_formats(self):
        return {"y": self._config.y_format, "e": self._config.shift_format}

    @property
    def exhaustive_count(self):
        return self._config.x_max_code - self._config.x_min_code + 1

    @property
    def latency(self):
        from .lighting import rsqrt_latency, stage_latency
        return stage_latency(rsqrt_latency(self._config, self._pipeline), self._pipeline)

    def _evaluate(self, inputs, threads=None):
        y, e = rsqrt_evaluate(inputs["x"], self._config)
        return {"y": y, "e": e}

    def component(self, *, behavioural_dsp=False):
        from .lighting import RsqrtUnit
        return RsqrtUnit(self._config, self._pipeline, behavioural_dsp=behavioural_dsp)

    def _range(self):
        return self._config.x_min_code, self._config.x_max_code

    def corner_inputs(self):
        low, high = self._range()
        codes = {low, low + 1, high - 1, high}
        frac = self._config.x.frac_bits
        # Both sides of every change of the shift and of every table interval's end.
        for shift in self._config.shifts:
            edge = 1 << (frac + 2 * shift - 1)
            codes.update({edge - 1, edge, edge + 1})
        for index in range(2 ** (self._config.table_bits - 2), 2 ** self._config.table_bits):
            for shift in self._config.shifts:
                left = self._config.m_frac - frac - 2 * shift
                edge = (index << (self._config.m_frac + 1 - self._config.table_bits))
                edge = edge >> left if left >= 0 else edge << -left
                codes.update({edge - 1, edge})
        return {"x": np.array(sorted(c for c in codes if low <= c <= high), dtype=np.int64)}

    def uniform_inputs(self, count, seed=0):
        low, high = self._range()
        rng = np.random.default_rng(seed)
        return {"x": rng.integers(low, high, size=count, endpoint=True, dtype=np.int64)}

    random_inputs = uniform_inputs

    def exhaustive_blocks(self, rows=1 << 20):
        low, high = self._range()
        for start in range(low, high + 1, rows):
            yield {"x": np.arange(start, min(high, start + rows - 1) + 1, dtype=np.int64)}


class Dot(Unit):
    """The dot-product stage (:class:`~fxshade.hdl.lighting.DotUnit`): ``N`` and ``V`` in,
    ``N.N`` and ``N.V`` out, exact, at the formats of a :class:`LightingConfig`."""

    kind = "dot"
    config_type = LightingConfig
    name = "fxshade_dot"

    @property
    def description(self):
        return "dot products N.N and N.V, exact, by sign and magnitude products"

    @property
    def input_formats(self):
        formats = {f"n{axis}": self._config.normal_format for axis in _AXES}
        formats.update({f"v{axis}": self._config.direction_format for axis in _AXES})
        return formats

    @property
    def output_formats(self):
        return {"nn": self._config.x_format, "nv": self._config.dot_format}

    @property
    def latency(self):
        from .lighting import dot_latency, stage_latency
        return stage_latency(dot_latency(self._config), self._config.pipeline)

    @property
    def simulatable(self):
        return _simulatable(self._config.pipeline.multiplier)

    def _evaluate(self, inputs, threads=None):
        values = {f"n{axis}": inputs[f"n{axis}"] for axis in _AXES}
        values.update({f"l0{axis}": inputs[f"v{axis}"] for axis in _AXES})
        return {"nn": normal_square(values, self._config), "nv": dot(values, "l0", self._config)}

    def component(self, *, behavioural_dsp=False):
        from .lighting import DotUnit
        return DotUnit(self._config, behavioural_dsp=behavioural_dsp)

    def corner_inputs(self):
        codes = []
        for fmt in (self._config.normal_format, self._config.direction_format):
            codes.append(np.array([fmt.min_code, fmt.min_code + 1, -1, 0, 1, fmt.max_code]))
        grid = np.array(np.meshgrid(*([codes[0]] * 3 + [codes[1]] * 3))).reshape(6, -1)
        return dict(zip(self.input_formats, (row.astype(np.int64) for row in grid)))

    def uniform_inputs(self, count, seed=0):
        rng = np.random.default_rng(seed)
        return {field: rng.integers(fmt.min_code, fmt.max_code, size=count, endpoint=True,
                                    dtype=np.int64) for field, fmt in self.input_formats.items()}

    random_inputs = uniform_inputs

    def exhaustive_blocks(self, rows=1 << 20):
        raise ValueError(f"the dot unit's input space has {self.exhaustive_count:.3g} vectors: "
                         f"too many to enumerate; use random and corner vectors")


class Combine(_NoExhaustive, Unit):
    """The colour-combine stage (:class:`~fxshade.hdl.lighting.CombineUnit`): gated ``D_i``,
    ``S_i`` and the colours in, ``{r, g, b}`` out, bit-exact to
    :func:`fxshade.model.lighting.combine`."""

    kind = "combine"
    config_type = LightingConfig
    name = "fxshade_combine"

    def __init__(self, config=None):
        super().__init__(config)
        # The stage alone takes every light's terms at once: the parallel form.
        self._config = self._config.replace(light_mode="parallel")

    @property
    def description(self):
        return (f"colour combine of {self._config.lights} light(s), exact rounding of the "
                f"division by 2^{self._config.colour_bits} - 1")

    @property
    def input_formats(self):
        from .lighting import combine_fields
        return combine_fields(self._config)

    @property
    def output_formats(self):
        return {c: self._config.colour_format for c in CHANNELS}

    @property
    def latency(self):
        from .lighting import combine_latency, stage_latency
        return stage_latency(combine_latency(self._config), self._config.pipeline)

    def _evaluate(self, inputs, threads=None):
        lights = range(self._config.lights)
        return combine(inputs, [inputs[f"d{i}"] for i in lights],
                       [inputs[f"s{i}"] for i in lights], self._config)

    def component(self, *, behavioural_dsp=False):
        from .lighting import CombineUnit
        return CombineUnit(self._config)

    def corner_inputs(self):
        fields = self.input_formats
        rows = []
        for level in (0, 1, 2):
            row = {}
            for name, fmt in fields.items():
                row[name] = (0, fmt.max_code // 2 + 1, fmt.max_code)[level]
            rows.append(row)
        # Saturation at every colour level: full light, full material, no light.
        return {name: np.array([row[name] for row in rows], dtype=np.int64) for name in fields}

    def uniform_inputs(self, count, seed=0):
        rng = np.random.default_rng(seed)
        return {field: rng.integers(fmt.min_code, fmt.max_code, size=count, endpoint=True,
                                    dtype=np.int64) for field, fmt in self.input_formats.items()}

    def random_inputs(self, count, seed=0):
        """Diffuse and specular codes as the lighting unit makes them (below 1 and below the
        lobe's largest output), uniform colours."""
        inputs = self.uniform_inputs(count, seed)
        rng = np.random.default_rng(seed + 1)
        config = self._config
        for light in range(config.lights):
            inputs[f"d{light}"] = rng.integers(0, config.diffuse_format.one, size=count,
                                               endpoint=True, dtype=np.int64)
            inputs[f"s{light}"] = rng.integers(0, config.lobe.max_out_code, size=count,
                                               endpoint=True, dtype=np.int64)
        return inputs
