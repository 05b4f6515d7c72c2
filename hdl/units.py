"""The units of the lobe family: the seed lobe (and Lyon's, with other squaring counts),
Schlick's lobe and the exact pow, each a :class:`~fxshade.hdl.unit.Unit`.

They share one interface: a signed cosine code ``cos`` and an unsigned exponent code ``n``
(absent from the lobe's ports when its configuration fixes ``n_const``) in, one output code
``y`` out. :func:`design_unit` builds each design of :data:`DESIGNS` at the formats of one lobe
configuration, as ``fxshade compare`` and ``fxshade cosim --design`` use them.
"""

from fxshade.model import DatapathConfig, FixedFormat, Stage, evaluate, lyon, blinn, schlick
from fxshade.model.baselines import PowConfig, SchlickConfig, pow_evaluate, schlick_evaluate
from fxshade.model.inputs import corner_cos_n, exhaustive_cos_n_blocks, random_cos_n, \
    uniform_cos_n

from fxshade.model.targets import PLAIN_MAPPINGS

from .unit import Unit, check_mapping_options

__all__ = ["Lobe", "Schlick", "Pow", "DESIGNS", "design_unit", "lyon_config", "unit_from_dict",
           "unit_from_sidecar"]


#: The designs of the lobe family that :func:`design_unit` builds, in the order of reports.
DESIGNS = ("lobe", "lyon8", "lyon32", "schlick", "pow")


class _CosNUnit(Unit):
    """What the units with a cos and an n input share: their inputs and test vectors."""

    #: The share of :meth:`random_inputs` drawn where the output is not zero.
    lit_fraction = 0.75

    @property
    def lit_limit(self):
        """A bound of ``(1 - c) n`` beyond which the output rounds to zero (about)."""
        return 16.0

    @property
    def n_const(self):
        return None

    @property
    def input_formats(self):
        formats = {"cos": self._config.cos}
        if self.n_const is None:
            formats["n"] = self._config.n
        return formats

    @property
    def output_formats(self):
        return {"y": self._config.out.fmt}

    def _vectors(self, cos, n):
        inputs = {"cos": cos}
        if self.n_const is None:
            inputs["n"] = n
        return inputs

    def corner_inputs(self):
        return self._vectors(*corner_cos_n(self._config.cos, self._config.n,
                                           n_const=self.n_const))

    def uniform_inputs(self, count, seed=0):
        return self._vectors(*uniform_cos_n(self._config.cos, self._config.n, count, seed,
                                            n_const=self.n_const))

    def random_inputs(self, count, seed=0):
        return self._vectors(*random_cos_n(self._config.cos, self._config.n, count, seed,
                                           exponent=self.lit_limit,
                                           lit_fraction=self.lit_fraction,
                                           n_const=self.n_const))

    def exhaustive_blocks(self, rows=1 << 20, *, n_codes=None):
        """Every cos code times every n code (or ``n_codes``), cos varying fastest."""
        for cos, n in exhaustive_cos_n_blocks(self._config.cos, self._config.n, rows,
                                              n_codes=n_codes, n_const=self.n_const):
            yield self._vectors(cos, n)


class Lobe(_CosNUnit):
    """The seed lobe ``max(0, 1 - (1 - c) n / g)**g`` (:class:`~fxshade.hdl.lobe.LobeUnit`),
    normalized or not; Lyon's lobe is the same unit with another number of squarings.

    Parameters
    ----------
    config : DatapathConfig, optional
        Its ``pipeline`` (registers, multiplier mapping, split adders) is part of it.
    name : str, optional
        The default Verilog module name (``fxshade_lobe``).
    """

    kind = "lobe"
    config_type = DatapathConfig

    def __init__(self, config=None, *, name="fxshade_lobe"):
        super().__init__(config)
        self._name = name

    @property
    def name(self):
        return self._name

    @property
    def description(self):
        return f"lobe unit, g = {self._config.exponent} ({self._config.squarings} squarings)"

    @property
    def n_const(self):
        return self._config.n_const

    @property
    def lit_limit(self):
        # (1 - x/g)**g reaches half an output LSB at x = g (1 - 2**(-(F + 1)/g)).
        g, frac = self._config.exponent, self._config.out.fmt.frac_bits
        return g * (1 - 2.0 ** (-(frac + 1) / g))

    @property
    def latency(self):
        from .lobe import latency
        return latency(self._config)

    @property
    def simulatable(self):
        # The plain mappings need no model; ecp5's MULT18X18D has a behavioural one in
        # fxshade/sim/verify/models.
        return self._config.pipeline.multiplier in PLAIN_MAPPINGS + ("ecp5",)

    def _evaluate(self, inputs, threads=None):
        return {"y": evaluate(inputs["cos"], inputs.get("n"), self._config, threads=threads)}

    def component(self, *, behavioural_dsp=False):
        from .lobe import LobeUnit
        return LobeUnit(self._config, behavioural_dsp=behavioural_dsp)

    def reference(self, c, n):
        """The real function the unit approximates: Lyon's lobe with its g."""
        return lyon(c, n, self._config.exponent)


class _Baseline(_CosNUnit):
    """A baseline with a multiplier mapping and a stall option of its own (its configuration
    has no pipeline).

    Parameters
    ----------
    config : optional
        Of the baseline's ``config_type``.
    multiplier : str
        The multiplier mapping, one of ``MULTIPLIER_MAPPINGS``.
    registered_stall : bool
        The pipeline's clock enable from a flip-flop, with a skid buffer at the output
        (:mod:`fxshade.hdl.stall`), as ``Pipeline.registered_stall`` does for the lobe.
    """

    component_name = None

    def __init__(self, config=None, *, multiplier="generic", registered_stall=False):
        super().__init__(config)
        check_mapping_options(multiplier, registered_stall)
        self._multiplier = multiplier
        self._registered_stall = registered_stall

    def options(self):
        return {"multiplier": self._multiplier, "registered_stall": self._registered_stall}

    @property
    def simulatable(self):
        # ecp5's MULT18X18D has a behavioural model in fxshade/sim/verify/models.
        return self._multiplier in ("generic", "ecp5")

    def component(self, *, behavioural_dsp=False):
        from . import baselines
        return getattr(baselines, self.component_name)(
            self._config, target=self._multiplier, behavioural=behavioural_dsp,
            registered_stall=self._registered_stall)


class Schlick(_Baseline):
    """Schlick's lobe ``c / (n - n c + c)`` with a pipelined restoring divider
    (:class:`~fxshade.hdl.baselines.SchlickUnit`)."""

    kind = "schlick"
    config_type = SchlickConfig
    component_name = "SchlickUnit"
    name = "schlick"

    @property
    def description(self):
        return (f"Schlick c/(n - nc + c), {self._config.quotient_bits}-stage restoring "
                f"divider")

    @property
    def latency(self):
        from .baselines import schlick_latency
        return schlick_latency(self._config, self._multiplier)

    def _evaluate(self, inputs, threads=None):
        return {"y": schlick_evaluate(inputs["cos"], inputs["n"], self._config)}

    @property
    def lit_limit(self):
        # c / (n (1 - c) + c) stays above an LSB for almost every c > 0: all of [0, 1].
        return float(self._config.n.max_code + 1)

    def reference(self, c, n):
        return schlick(c, n)


class Pow(_Baseline):
    """The exact ``c**n`` by square and multiply (:class:`~fxshade.hdl.baselines.PowUnit`)."""

    kind = "pow"
    config_type = PowConfig
    component_name = "PowUnit"
    name = "pow_exact"

    @property
    def description(self):
        return (f"exact c^n, square and multiply over {self._config.stages} bits, "
                f"{self._config.multipliers} multipliers")

    @property
    def latency(self):
        from .baselines import pow_latency
        return pow_latency(self._config, self._multiplier)

    def _evaluate(self, inputs, threads=None):
        return {"y": pow_evaluate(inputs["cos"], inputs["n"], self._config)}

    @property
    def lit_limit(self):
        # c**n ~ exp(-(1 - c) n) reaches half an output LSB at (1 - c) n = (F + 1) ln 2.
        return (self._config.out.fmt.frac_bits + 1) * 0.6931471805599453

    def reference(self, c, n):
        return blinn(c, n)


def lyon_config(config, squarings):
    """``config`` with ``squarings`` squarings (g = 2**squarings), otherwise unchanged.

    An exact t stays exact (its fraction bits grow with k); every squaring takes the format of
    the configuration's last one.
    """
    if not isinstance(config, DatapathConfig):
        raise TypeError(f"config must be a DatapathConfig, not {type(config).__name__}")
    t = config.t
    if t.fmt == config.t_full_format:
        frac = config.cos.frac_bits + config.n.frac_bits + squarings
        t = Stage(FixedFormat(False, frac + 1, frac), t.rounding)
    squares = tuple(config.squares[:squarings]) + \
        (config.squares[-1],) * max(0, squarings - config.squarings)
    return config.replace(t=t, squares=squares)


def design_unit(design, config=None):
    """The unit ``design`` (one of :data:`DESIGNS`) at the formats of the lobe configuration
    ``config``, whose ``pipeline.multiplier`` also maps the baselines' multiplications and
    whose ``pipeline.registered_stall`` also chooses their stall.

    Raises
    ------
    ValueError
        For an unknown design, or ``pow`` with a fractional n.
    """
    if config is None:
        config = DatapathConfig()
    elif not isinstance(config, DatapathConfig):
        raise TypeError(f"config must be a DatapathConfig, not {type(config).__name__}")
    if design not in DESIGNS:
        raise ValueError(f"design must be one of {', '.join(DESIGNS)}, not {design!r}")
    # The baselines' products are plain under the ice40 mapping: it changes only squares.
    multiplier = "generic" if config.pipeline.multiplier in PLAIN_MAPPINGS else \
        config.pipeline.multiplier
    options = {"multiplier": multiplier, "registered_stall": config.pipeline.registered_stall}
    if design == "lobe":
        return Lobe(config)
    if design == "lyon8":
        return Lobe(lyon_config(config, 3), name="lyon_g8")
    if design == "lyon32":
        return Lobe(lyon_config(config, 5), name="lyon_g32")
    if design == "schlick":
        return Schlick(SchlickConfig.matching(config), **options)
    return Pow(PowConfig.matching(config), **options)


from .lighting_units import Combine, Dot, Light, Rsqrt  # noqa: E402 (they use Unit only)

_KINDS = {unit.kind: unit for unit in (Lobe, Schlick, Pow, Light, Rsqrt, Dot, Combine)}


def unit_from_dict(data, *, name=None):
    """The unit that :meth:`Unit.to_dict` described.

    Raises
    ------
    ValueError
        For an unknown kind or a bad configuration.
    """
    if not isinstance(data, dict) or "kind" not in data or "config" not in data:
        raise ValueError("a unit description must be an object with the keys kind, config "
                         "and options")
    kind = data["kind"]
    if kind not in _KINDS:
        raise ValueError(f"unit kind must be one of {', '.join(_KINDS)}, not {kind!r}")
    cls = _KINDS[kind]
    config = cls.config_type.from_dict(data["config"])
    options = dict(data.get("options") or {})
    if cls is Lobe:
        if options:
            raise ValueError(f"the lobe unit has no options, not {sorted(options)}")
        return Lobe(config, **({} if name is None else {"name": name}))
    return cls(config, **options)


def unit_from_sidecar(sidecar):
    """The unit a Verilog sidecar describes (a sidecar without ``"kind"``, as written before
    there were several units, is a lobe's)."""
    if not isinstance(sidecar, dict) or "config" not in sidecar:
        raise ValueError("a sidecar must be a JSON object with a 'config' key")
    data = {"kind": sidecar.get("kind", "lobe"), "config": sidecar["config"],
            "options": sidecar.get("options", {})}
    return unit_from_dict(data, name=sidecar.get("top") if data["kind"] == "lobe" else None)
