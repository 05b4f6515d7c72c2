"""The designs that ``fxshade synth`` and ``fxshade compare`` build, at matched formats.

Every design is built from one lobe configuration: the lobe unit itself, Lyon's lobe with
g = 8 and g = 32 (the same unit with 3 and 5 squarings), Schlick's lobe and the exact pow with
the same cos, n and output formats, and a lone 18 x 18 multiplier between fabric registers,
the reference for Fmax.
"""

from dataclasses import dataclass, fields, replace

from fxshade.model import DatapathConfig, FixedFormat, Stage, blinn, evaluate, lyon, schlick
from fxshade.model.baselines import PowConfig, SchlickConfig, pow_evaluate, schlick_evaluate
from fxshade.model.targets import LONE_MULTIPLIER_BITS, MULTIPLIER_MAPPINGS

__all__ = ["DESIGNS", "Design", "build_design", "lyon_config", "lobe_with_multiplier",
           "LONE_MULTIPLIER_BITS"]


#: Names of the designs, in the order of reports.
DESIGNS = ("lobe", "lyon8", "lyon32", "schlick", "pow", "multiplier")

@dataclass
class Design:
    """A design ready for synthesis.

    ``evaluate(cos_code, n_code)`` is its bit-accurate model (None for the lone multiplier),
    ``reference(c, n)`` the real function it implements (floats), ``output_format`` the
    format of its output codes and ``config`` its configuration.
    """
    name: str
    top: str
    verilog: str
    latency_cycles: int
    description: str
    config: object = None
    evaluate: object = None
    output_format: FixedFormat = None
    reference: object = None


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


def lobe_with_multiplier(config, dsp):
    """``config`` whose pipeline maps its variable multiplications onto ``dsp``.

    Raises
    ------
    ValueError
        If the lobe unit's :class:`~fxshade.model.config.Pipeline` has no ``multiplier``
        option.
    """
    if not any(f.name == "multiplier" for f in fields(config.pipeline)):
        raise ValueError(f"the lobe unit's pipeline has no multiplier option: dsp={dsp!r} "
                         f"applies to the baselines only here")
    return config.replace(pipeline=replace(config.pipeline, multiplier=dsp))


def _lone_multiplier(dsp):
    bits = LONE_MULTIPLIER_BITS
    if dsp == "generic":
        text = (f"module lone_multiplier(input clk, input [{bits - 1}:0] a, "
                f"input [{bits - 1}:0] b, output reg [{2 * bits - 1}:0] p);\n"
                f"  reg [{bits - 1}:0] ra, rb;\n"
                "  always @(posedge clk) begin ra <= a; rb <= b; p <= ra * rb; end\n"
                "endmodule\n")
        return text, 2, f"{bits} x {bits} inferred multiplier between fabric registers"
    from amaranth.back import verilog
    from amaranth.hdl import Elaboratable, Module, Signal
    from fxshade.hdl.dsp import Multiplier

    class LoneMultiplier(Elaboratable):
        def __init__(self):
            self.a = Signal(bits, name="a")
            self.b = Signal(bits, name="b")
            self.p = Signal(2 * bits, name="p")
            self.multiplier = Multiplier(bits, bits, target=dsp)

        def elaborate(self, platform):
            m = Module()
            m.submodules.multiplier = multiplier = self.multiplier
            ra, rb = Signal(bits), Signal(bits)
            m.d.sync += [ra.eq(self.a), rb.eq(self.b), self.p.eq(multiplier.p)]
            m.d.comb += [multiplier.en.eq(1), multiplier.a.eq(ra), multiplier.b.eq(rb)]
            return m

    top = LoneMultiplier()
    text = verilog.convert(top, name="lone_multiplier", ports=[top.a, top.b, top.p],
                           emit_src=False)
    return (text, 2 + top.multiplier.latency,
            f"{bits} x {bits} {dsp} Multiplier between fabric registers")


def build_design(name, config=None, *, dsp="generic"):
    """Build one of :data:`DESIGNS` at the formats of the lobe configuration ``config``.

    Parameters
    ----------
    name : str
        ``lobe``, ``lyon8``, ``lyon32``, ``schlick``, ``pow`` or ``multiplier``.
    config : DatapathConfig, optional
        The lobe configuration whose cos, n and output formats every design shares.
    dsp : str
        The :class:`~fxshade.hdl.dsp.Multiplier` target of every design's variable
        multiplications, ``generic`` (inferred by synthesis) or ``ecp5`` (MULT18X18D with its
        registers). For the lobe units it sets ``config.pipeline.multiplier``.

    Raises
    ------
    ValueError
        For an unknown name or target, or ``pow`` with a fractional n.
    """
    if config is None:
        config = DatapathConfig()
    if name not in DESIGNS:
        raise ValueError(f"design must be one of {', '.join(DESIGNS)}, not {name!r}")
    if dsp not in MULTIPLIER_MAPPINGS:
        raise ValueError(f"dsp must be one of {', '.join(map(repr, MULTIPLIER_MAPPINGS))}, "
                         f"not {dsp!r}")
    if name in ("lobe", "lyon8", "lyon32"):
        from fxshade.hdl.export import verilog
        if dsp != "generic":
            config = lobe_with_multiplier(config, dsp)
        lobe = {"lobe": config, "lyon8": lyon_config(config, 3),
                "lyon32": lyon_config(config, 5)}[name]
        top = {"lobe": "fxshade_lobe", "lyon8": "lyon_g8", "lyon32": "lyon_g32"}[name]
        text, sidecar = verilog(lobe, top)
        return Design(name, top, text, sidecar["latency_cycles"],
                      f"lobe unit, g = {lobe.exponent} ({lobe.squarings} squarings)", lobe,
                      lambda c, n, cfg=lobe: evaluate(c, n, cfg), lobe.out.fmt,
                      lambda c, n, g=lobe.exponent: lyon(c, n, g))
    if name == "multiplier":
        text, latency, description = _lone_multiplier(dsp)
        return Design(name, "lone_multiplier", text, latency, description)
    from fxshade.hdl.baselines import PowUnit, SchlickUnit, verilog
    if name == "schlick":
        schlick_config = SchlickConfig.matching(config)
        text, sidecar = verilog(SchlickUnit(schlick_config, target=dsp), "schlick")
        return Design(name, "schlick", text, sidecar["latency_cycles"],
                      f"Schlick c/(n - nc + c), {schlick_config.quotient_bits}-stage restoring "
                      f"divider", schlick_config,
                      lambda c, n: schlick_evaluate(c, n, schlick_config),
                      schlick_config.out.fmt, schlick)
    power = PowConfig.matching(config)
    text, sidecar = verilog(PowUnit(power, target=dsp), "pow_exact")
    return Design(name, "pow_exact", text, sidecar["latency_cycles"],
                  f"exact c^n, square and multiply over {power.stages} bits, "
                  f"{power.multipliers} multipliers", power,
                  lambda c, n: pow_evaluate(c, n, power), power.out.fmt, blinn)
