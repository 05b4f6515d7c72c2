"""``fxshade synth``: synthesize a design for an FPGA and report its cost and Fmax."""

import json
import sys
import tempfile

from fxshade.sim.cli.options import add_config_arguments, check_frequency, config_from_args
from fxshade.sim.synthesis.designs import DESIGNS, build_design
from fxshade.model.targets import TARGETS
from fxshade.sim.synthesis.synth import WASM_NOTE, default_device, synthesize
from fxshade.sim.tools.yowasp import note_first_yosys

HELP = "synthesize the lobe unit or a baseline with Yosys and nextpnr (YoWASP), out of context"


def add_arguments(parser):
    add_config_arguments(parser, pipeline=True)
    parser.add_argument("--target", choices=tuple(TARGETS), default="ecp5",
                        help="FPGA family (default ecp5)")
    from fxshade.hdl.lighting_units import LIGHTING_DESIGNS
    from fxshade.sim.cli.lighting_options import add_lighting_arguments
    parser.add_argument("--design", choices=DESIGNS + LIGHTING_DESIGNS, default="lobe",
                        help="the lobe unit (default), Lyon g = 8 or 32, Schlick, exact pow, or "
                             "a lone 18x18 multiplier; all at the configuration's formats; or "
                             "the fragment-lighting unit (light) or one of its stages (rsqrt, "
                             "dot, combine), with the lighting flags")
    add_lighting_arguments(parser)
    parser.add_argument("--device", help="ecp5: 12k, 25k (default), 45k, 85k; ice40: up5k "
                                         "(default), u4k, hx8k, ...; xilinx: xc7 (default), xcu")
    parser.add_argument("--package", help="nextpnr package (default CABGA256 on ECP5, sg48 "
                                          "on the UP5K)")
    parser.add_argument("--speed", help="ECP5 speed grade 6 (default), 7 or 8")
    parser.add_argument("--freq", type=float, metavar="MHZ",
                        help="nextpnr target frequency (default 400 on ECP5, 100 on iCE40)")
    parser.add_argument("--seed", type=int, default=1, help="nextpnr placement seed")
    parser.add_argument("--no-pnr", action="store_true", help="run Yosys only")
    parser.add_argument("--workdir", metavar="DIR",
                        help="keep the tools' files and logs here (default: a temporary one)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


def run(args):
    check_frequency(args.freq)
    device = default_device(args.target, args.device, args.package, args.speed)
    if args.freq is not None and not 1 <= args.freq <= 2000:
        raise ValueError(f"--freq must lie in [1, 2000] MHz, not {args.freq}")
    note_first_yosys("fxshade synth")
    from fxshade.hdl.lighting_units import LIGHTING_DESIGNS
    if args.design in LIGHTING_DESIGNS:
        from fxshade.sim.cli.options import unit_from_args
        from fxshade.sim.synthesis.designs import design_from_unit
        design = design_from_unit(unit_from_args(args), args.design)
    else:
        design = build_design(args.design, config_from_args(args))
    print(f"fxshade synth: {design.description} on {device.describe()}; {WASM_NOTE}",
          file=sys.stderr, flush=True)
    with tempfile.TemporaryDirectory(prefix="fxshade-synth-") as scratch:
        result = synthesize(design.verilog, design.top, device, args.workdir or scratch,
                            latency_cycles=design.latency_cycles, freq_mhz=args.freq,
                            place_and_route=not args.no_pnr, seed=args.seed)
        if args.workdir is None:
            result.workdir = None
    if args.json:
        data = result.to_dict()
        data["design"] = args.design
        data["description"] = design.description
        if design.unit is not None:
            from fxshade.hdl.export import sidecar
            data["unit"] = sidecar(design.unit)
        print(json.dumps(data, indent=2, sort_keys=True))
    else:
        print(f"{design.description}")
        print(result.summary())
    return 0
