"""What the library knows about each FPGA family, in one place, as FloPoCo's ``Target``.

Everything that prices or maps hardware reads these records: the sizing search counts DSP
blocks by :attr:`Target.dsp_widths`, :mod:`fxshade.hdl.dsp` cuts operands into limbs of that
width, and the synthesis runs take their default part, their DSP capacity check, their
nextpnr frequency and their cell classes from here. This module is data only; it imports
nothing of the library.
"""

import re
from dataclasses import dataclass

__all__ = ["Target", "TARGETS", "target", "MULTIPLIER_MAPPINGS", "PLAIN_MAPPINGS",
           "MEMORY_STYLES", "memory_attributes",
           "MULTIPLIER_BUILDS", "LONE_MULTIPLIER_BITS"]


@dataclass(frozen=True)
class Target:
    """One FPGA family.

    Parameters
    ----------
    name : str
        ``ecp5``, ``ice40`` or ``xilinx``.
    dsp_block : str
        The DSP primitive the sizing search counts.
    dsp_widths : tuple of int
        ``(a, b)``: the unsigned operand widths of one DSP block. A signed primitive gives its
        unsigned operands one bit less than its signed width.
    dsp_registers : tuple of str
        The optional register stages inside the DSP block, operands to product, in order.
    devices : tuple of str
        The devices a synthesis run may name (for ``xilinx``, the ``synth_xilinx -family``).
    dsp_capacities : tuple of (str, int)
        ``(device, DSP blocks)`` for the devices whose capacity is known.
    default_device : str
    packages : tuple of (str, str)
        ``(device, default nextpnr package)``; empty without place and route.
    speeds : tuple of str
        The speed grades, slowest first; empty if the family has none to choose.
    default_speed : str or None
    freq_mhz : float or None
        nextpnr's default target frequency; None without place and route.
    ff_prefixes, dsp_cells, carry_cells : tuple of str
        Cell classes of Yosys's netlist: flip-flops (by prefix), DSP blocks and carry cells
        (by name).
    lut_pattern : str
        A regular expression matching, whole, the names of the LUT cells (logic, shift
        register and distributed-RAM LUTs).
    carry_lut_sites : int
        LUT sites one carry cell occupies besides the LUTs counted (two for an ECP5 CCU2C;
        none where the carry shares its LUT's site or has its own).
    """
    name: str
    dsp_block: str
    dsp_widths: tuple
    dsp_registers: tuple
    devices: tuple
    dsp_capacities: tuple
    default_device: str
    packages: tuple
    speeds: tuple
    default_speed: str
    freq_mhz: float
    ff_prefixes: tuple
    dsp_cells: tuple
    carry_cells: tuple
    lut_pattern: str
    carry_lut_sites: int

    @property
    def place_and_route(self):
        """Whether the library places and routes designs for this family (with nextpnr)."""
        return self.freq_mhz is not None

    def dsp_capacity(self, device):
        """DSP blocks of ``device``, or None if unknown."""
        return dict(self.dsp_capacities).get(device)

    def default_package(self, device):
        """The default nextpnr package of ``device``, or None."""
        return dict(self.packages).get(device)

    def cell_class(self, cell):
        """``"luts"``, ``"carry"``, ``"ffs"``, ``"dsps"`` or None for a Yosys cell type."""
        if re.fullmatch(self.lut_pattern, cell):
            return "luts"
        if cell in self.carry_cells:
            return "carry"
        if cell.startswith(self.ff_prefixes):
            return "ffs"
        if cell in self.dsp_cells:
            return "dsps"
        return None


#: The families, by name.
TARGETS = {
    # MULT18X18D with SIGNEDA = SIGNEDB = 0 (as fxshade.hdl.dsp maps it); optional registers
    # REG_INPUTA/B, REG_PIPELINE, REG_OUTPUT. 25F: 28 blocks (DESIGN.md).
    "ecp5": Target(
        name="ecp5", dsp_block="MULT18X18D", dsp_widths=(18, 18),
        dsp_registers=("input", "pipeline", "output"),
        devices=("12k", "25k", "45k", "85k"),
        dsp_capacities=(("12k", 28), ("25k", 28), ("45k", 72), ("85k", 156)),
        default_device="25k",
        packages=(("12k", "CABGA256"), ("25k", "CABGA256"), ("45k", "CABGA256"),
                  ("85k", "CABGA381")),
        speeds=("6", "7", "8"), default_speed="6", freq_mhz=400.0,
        ff_prefixes=("TRELLIS_FF",), dsp_cells=("MULT18X18D",), carry_cells=("CCU2C",),
        lut_pattern=r"LUT4|TRELLIS_DPR16X4", carry_lut_sites=2),
    # SB_MAC16 16x16 unsigned; optional input (A/B_REG), pipeline (the 8x8 product and
    # PIPELINE_16x16_MULT_REG) and output registers. Only the UP5K and U4K have DSPs.
    "ice40": Target(
        name="ice40", dsp_block="SB_MAC16", dsp_widths=(16, 16),
        dsp_registers=("input", "pipeline", "output"),
        devices=("hx1k", "hx8k", "lp8k", "up5k", "u4k", "u1k"),
        dsp_capacities=(("up5k", 8), ("u4k", 8)),
        default_device="up5k",
        packages=(("hx1k", "tq144"), ("hx8k", "ct256"), ("lp8k", "cm81"), ("up5k", "sg48"),
                  ("u4k", "sg48"), ("u1k", "swg16tr")),
        speeds=(), default_speed=None, freq_mhz=100.0,
        ff_prefixes=("SB_DFF",), dsp_cells=("SB_MAC16",), carry_cells=("SB_CARRY",),
        lut_pattern=r"SB_LUT4", carry_lut_sites=0),
    # DSP48E1 is signed 25x18: unsigned operands get 24x17. Optional AREG/BREG, MREG, PREG.
    # Synthesis only (no place and route here).
    "xilinx": Target(
        name="xilinx", dsp_block="DSP48E1", dsp_widths=(24, 17),
        dsp_registers=("input", "pipeline", "output"),
        devices=("xc7", "xcu", "xcup", "xc6s"),
        dsp_capacities=(), default_device="xc7", packages=(), speeds=(), default_speed=None,
        freq_mhz=None,
        ff_prefixes=("FDRE", "FDSE", "FDCE", "FDPE", "FDRE_1", "LDCE", "LDPE"),
        dsp_cells=("DSP48E1", "DSP48E2", "DSP48A1"), carry_cells=("CARRY4", "CARRY8"),
        lut_pattern=r"LUT\d+|SRL.*|RAM.*", carry_lut_sites=0),
}


def target(name):
    """The :class:`Target` called ``name``.

    Raises
    ------
    ValueError
        If ``name`` is not one of :data:`TARGETS`.
    """
    try:
        return TARGETS[name]
    except (KeyError, TypeError):
        raise ValueError(f"target must be one of {', '.join(TARGETS)}, not {name!r}") from None


#: How the RTL builds a multiplication of two variables: ``generic`` (``a * b``, mapped by
#: synthesis), ``ecp5`` (MULT18X18D with its registers; squares on one block and fabric rows)
#: or ``ice40`` / ``xilinx`` (``a * b`` as generic, but squares by that target's plan: one
#: inferred product of the block's width, SB_MAC16 16x16 or DSP48E1 17x17 unsigned, and fabric
#: rows, in the same column).
MULTIPLIER_MAPPINGS = ("generic", "ecp5", "ice40", "xilinx")

#: The mappings whose Verilog is plain (inferred products): simulatable without vendor models.
PLAIN_MAPPINGS = ("generic", "ice40", "xilinx")

#: The memory styles the RTL asks for, by multiplier mapping (which names a family; ``generic``
#: leaves the choice to synthesis) and kind: ``ram`` the output FIFO of a free-running pipeline,
#: ``rom`` the rsqrt's seed table, ``delay`` the long delay lines of a pipeline's carried values
#: (:class:`fxshade.hdl.pipe.Pipe`). ECP5's block RAM takes 5.6 to 5.8 ns from the clock to its
#: output without its output register, which Yosys does not infer: on ECP5 the FIFO and the
#: delay lines are LUT RAM and the seed table is LUT logic. Elsewhere the delay lines are
#: register chains (which Yosys maps to shift-register LUTs on xc7).
MEMORY_STYLES = {"ecp5": {"ram": "distributed", "rom": "logic", "delay": "distributed"},
                 "xilinx": {"ram": "distributed"}}

#: The Yosys attribute of each kind of memory.
_STYLE_ATTRIBUTES = {"ram": "ram_style", "rom": "rom_style", "delay": "ram_style"}


def memory_attributes(mapping, kind):
    """The attributes of a memory of ``kind`` (``"ram"``, ``"rom"`` or ``"delay"``) for the
    multiplier ``mapping``: ``{"ram_style": ...}``, ``{"rom_style": ...}``, or nothing (for
    ``"delay"``: no delay lines, register chains)."""
    style = MEMORY_STYLES.get(mapping, {}).get(kind)
    return {} if style is None else {_STYLE_ATTRIBUTES[kind]: style}


#: The mappings :class:`fxshade.hdl.dsp.Multiplier` builds: generic, and those that instantiate
#: primitives (the plain square mappings build their products as generic ones).
MULTIPLIER_BUILDS = tuple(name for name in MULTIPLIER_MAPPINGS
                          if name == "generic" or name not in PLAIN_MAPPINGS)

#: Operand width of the lone multiplier, the Fmax reference of the synthesis reports: one
#: ECP5 MULT18X18D.
LONE_MULTIPLIER_BITS = TARGETS["ecp5"].dsp_widths[0]
