"""``fxshade verilog``: the lobe unit as Verilog, with its JSON sidecar."""

import json
import os

from fxshade.model import Pipeline

from fxshade.sim.cli.options import add_config_arguments, config_from_args
from fxshade.sim.files import atomic_files, check_not_inputs, check_output_file

HELP = "write the lobe unit as Verilog (NAME.v) and its interface description (NAME.json)"


def add_arguments(parser):
    parser.add_argument("-o", "--output", required=True, metavar="DIR/NAME.v",
                        help="the Verilog file to write; the sidecar goes next to it as NAME.json "
                             "(missing folders are created)")
    parser.add_argument("--name", metavar="TOP",
                        help="Verilog module name (default: NAME of the output file)")
    group = parser.add_argument_group("pipelining (override the configuration's pipeline)")
    group.add_argument("--registers", choices=["single", "every"],
                       help="one output register, or a register after every multiplication")
    group.add_argument("--mul-input-regs", type=int, metavar="R",
                       help="extra registers before each multiplication (0 to 4)")
    group.add_argument("--mul-output-regs", type=int, metavar="R",
                       help="extra registers after each multiplication (0 to 4)")
    group.add_argument("--multiplier", choices=["generic", "ecp5"],
                       help="multiplications of two variables as inferred a * b (generic) or "
                            "as ECP5 MULT18X18D blocks with their registers")
    group.add_argument("--split-adders", action="store_const", const=True,
                       help="register columns before the output rounding and the clamp of t "
                            "(two cycles more; with --multiplier ecp5 also the last adder of "
                            "each DSP adder tree in two halves, one cycle more each)")
    add_config_arguments(parser)


def run(args):
    from fxshade.hdl.export import verilog
    config = config_from_args(args)
    changes = {name: getattr(args, name)
               for name in ("registers", "mul_input_regs", "mul_output_regs", "multiplier",
                            "split_adders")
               if getattr(args, name) is not None}
    if changes:
        config = config.replace(pipeline=Pipeline(**{**config.pipeline.to_dict(), **changes}))
    stem, extension = os.path.splitext(args.output)
    if extension != ".v":
        raise ValueError(f"--output must name a .v file, not {args.output!r}")
    check_output_file(args.output, "--output")
    check_not_inputs([("--output", args.output), ("the sidecar of --output", stem + ".json")],
                     [("--config", args.config)])
    name = args.name if args.name is not None else os.path.basename(stem)
    verilog_text, sidecar = verilog(config, name=name)
    with atomic_files([args.output, stem + ".json"]) as (v_file, json_file):  # both or neither
        v_file.write(verilog_text)
        json_file.write(json.dumps(sidecar, indent=2, sort_keys=True) + "\n")
    print(f"wrote {args.output} and {stem}.json: module {name}, latency "
          f"{sidecar['latency_cycles']} cycles, max error {sidecar['max_error_ulp']:.4g} ulp")
    return 0
