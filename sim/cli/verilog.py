"""``fxshade verilog``: a unit as Verilog, with its JSON sidecar."""

import json
import os

from fxshade.sim.cli.options import add_config_arguments, unit_from_args
from fxshade.sim.files import atomic_files, check_not_inputs, check_output_file

HELP = "write a unit as Verilog (NAME.v) and its interface description (NAME.json)"


def add_arguments(parser):
    parser.add_argument("-o", "--output", required=True, metavar="DIR/NAME.v",
                        help="the Verilog file to write; the sidecar goes next to it as NAME.json "
                             "(missing folders are created)")
    parser.add_argument("--name", metavar="TOP",
                        help="Verilog module name (default: NAME of the output file)")
    add_design_argument(parser)
    group = parser.add_argument_group("test bench and packaging")
    group.add_argument("--testbench", action="store_true",
                       help="also write a self-checking Verilog test bench TOP_tb.v and its "
                            "golden files TOP_<field>.hex next to NAME.v (TOP: --name)")
    group.add_argument("--tb-count", type=int, default=1000, metavar="N",
                       help="random vectors in the test bench (default: 1000)")
    group.add_argument("--tb-seed", type=int, default=1, metavar="S",
                       help="seed of the vectors and of the bench's stalls (default: 1)")
    group.add_argument("--fusesoc", action="store_true",
                       help="also write a FuseSoC core NAME.core (with the test bench if "
                            "--testbench)")
    add_config_arguments(parser, pipeline=True)


def add_design_argument(parser):
    from fxshade.hdl.lighting_units import LIGHTING_DESIGNS
    from fxshade.hdl.units import DESIGNS
    from fxshade.sim.cli.lighting_options import add_lighting_arguments
    parser.add_argument("--design", choices=DESIGNS + LIGHTING_DESIGNS, default=None,
                        help="the unit: the lobe (default), Lyon g = 8 or 32, Schlick or the "
                             "exact pow, at the configuration's cos, n and output formats; or "
                             "the fragment-lighting unit (light) or one of its stages (rsqrt, "
                             "dot, combine), with the lighting flags")
    add_lighting_arguments(parser)


def run(args):
    from fxshade.hdl.export import verilog
    stem, extension = os.path.splitext(args.output)
    if extension != ".v":
        raise ValueError(f"--output must name a .v file, not {args.output!r}")
    check_output_file(args.output, "--output")
    check_not_inputs([("--output", args.output), ("the sidecar of --output", stem + ".json")],
                     [("--config", args.config)])
    unit = unit_from_args(args)
    name = args.name if args.name is not None else os.path.basename(stem)
    if args.testbench and not (args.tb_count >= 1 and 0 <= args.tb_seed < 1 << 32):
        raise ValueError(f"--tb-count must be >= 1 and --tb-seed in [0, 2**32), not "
                         f"{args.tb_count} and {args.tb_seed}")
    from fxshade.sim.tools.yowasp import note_first_yosys
    note_first_yosys("fxshade verilog")
    verilog_text, sidecar = verilog(unit, name=name)
    bound = ""
    if unit.kind == "lobe":
        # A separate step from the export: the model's error bound over every input.
        from fxshade.model import error_bound
        sidecar["max_error_ulp"] = float(error_bound(unit.config).max_ulp)
        bound = f", max error {sidecar['max_error_ulp']:.4g} ulp"
    with atomic_files([args.output, stem + ".json"]) as (v_file, json_file):  # both or neither
        v_file.write(verilog_text)
        json_file.write(json.dumps(sidecar, indent=2, sort_keys=True) + "\n")
    print(f"wrote {args.output} and {stem}.json: {unit.kind} unit, module {name}, latency "
          f"{sidecar['latency_cycles']} cycles{bound}")
    if args.testbench or args.fusesoc:
        from fxshade.sim.verify.kit import write_kit
        for line in write_kit(unit, sidecar, args.output, verilog_text=verilog_text,
                              testbench=args.testbench, fusesoc=args.fusesoc,
                              count=args.tb_count, seed=args.tb_seed):
            print(line)
    return 0
