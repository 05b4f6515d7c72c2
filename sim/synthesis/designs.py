"""The designs that ``fxshade synth`` and ``fxshade compare`` build, at matched formats.

Every design is built from one lobe configuration: the units of :data:`DESIGNS`
(:func:`fxshade.hdl.units.design_unit`: the lobe unit itself, Lyon's lobe with g = 8 and g = 32,
Schlick's lobe and the exact pow at the same cos, n and output formats, every multiplication
mapped as the configuration's ``pipeline.multiplier`` says) and a lone 18 x 18 multiplier
between fabric registers, the reference for Fmax.
"""

from dataclasses import dataclass, replace

from fxshade.hdl.units import DESIGNS as UNIT_DESIGNS, design_unit, lyon_config
from fxshade.model import DatapathConfig
from fxshade.model.targets import LONE_MULTIPLIER_BITS, MULTIPLIER_MAPPINGS

__all__ = ["DESIGNS", "Design", "build_design", "design_from_unit", "lyon_config",
           "lobe_with_multiplier", "LONE_MULTIPLIER_BITS"]


#: Names of the designs, in the order of reports.
DESIGNS = UNIT_DESIGNS + ("multiplier",)

@dataclass
class Design:
    """A design ready for synthesis.

    ``unit`` is its :class:`~fxshade.hdl.unit.Unit` (None for the lone multiplier), whose
    ``evaluate`` is its bit-accurate model and ``reference(c, n)`` the real function it
    implements (floats); ``rtlil`` is its RTLIL with the hierarchy kept, for netlist checks.
    """
    name: str
    top: str
    verilog: str
    latency_cycles: int
    description: str
    unit: object = None
    rtlil: str = None

    @property
    def config(self):
        return None if self.unit is None else self.unit.config

    @property
    def output_format(self):
        return None if self.unit is None else self.unit.output_format()

    @property
    def evaluate(self):
        """``evaluate(cos_code, n_code)`` -> output codes, broadcast; None for the lone
        multiplier."""
        if self.unit is None:
            return None
        unit = self.unit

        def evaluate(cos_code, n_code):
            import numpy as np
            cos_code, n_code = np.broadcast_arrays(cos_code, n_code)
            inputs = {"cos": cos_code.reshape(-1)}
            if "n" in unit.input_formats:
                inputs["n"] = n_code.reshape(-1)
            return unit.evaluate(inputs)["y"].reshape(cos_code.shape)
        return evaluate

    @property
    def reference(self):
        return None if self.unit is None else self.unit.reference


def lobe_with_multiplier(config, dsp):
    """``config`` whose pipeline maps its variable multiplications onto ``dsp``."""
    if not isinstance(config, DatapathConfig):
        raise TypeError(f"config must be a DatapathConfig, not {type(config).__name__}")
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


def design_from_unit(unit, name=None):
    """The :class:`Design` of any unit (:mod:`fxshade.hdl.units`), named ``name`` (default:
    the unit's kind)."""
    from fxshade.hdl.export import rtlil_text, verilog
    text, sidecar = verilog(unit)
    return Design(name or unit.kind, unit.name, text, sidecar["latency_cycles"],
                  unit.description, unit, rtlil_text(unit))


def build_design(name, config=None, *, dsp=None):
    """Build one of :data:`DESIGNS` at the formats of the lobe configuration ``config``.

    Parameters
    ----------
    name : str
        ``lobe``, ``lyon8``, ``lyon32``, ``schlick``, ``pow`` or ``multiplier``.
    config : DatapathConfig, optional
        The lobe configuration whose cos, n and output formats every design shares, and whose
        ``pipeline.multiplier`` maps every design's multiplications.
    dsp : str, optional
        Overrides ``config.pipeline.multiplier``.

    Raises
    ------
    ValueError
        For an unknown name or mapping, or ``pow`` with a fractional n.
    """
    if config is None:
        config = DatapathConfig()
    if name not in DESIGNS:
        raise ValueError(f"design must be one of {', '.join(DESIGNS)}, not {name!r}")
    if dsp is not None:
        if dsp not in MULTIPLIER_MAPPINGS:
            raise ValueError(f"dsp must be one of {', '.join(map(repr, MULTIPLIER_MAPPINGS))}, "
                             f"not {dsp!r}")
        config = lobe_with_multiplier(config, dsp)
    if name == "multiplier":
        text, latency, description = _lone_multiplier(config.pipeline.multiplier)
        return Design(name, "lone_multiplier", text, latency, description)
    return design_from_unit(design_unit(name, config), name)
