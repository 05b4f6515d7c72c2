"""``fxshade vectors``: golden vectors for users' own test benches."""

import os

from fxshade.sim.cli.options import add_config_arguments, config_from_args
from fxshade.sim.verify.vectors import exhaustive_blocks, golden_blocks, random_inputs, write_csv, write_hex

HELP = "write golden (cos_code, n_code, y_code) vectors as CSV or $readmemh hex files"


def add_arguments(parser):
    which = parser.add_mutually_exclusive_group(required=True)
    which.add_argument("--count", type=int, metavar="N", help="N random vectors")
    which.add_argument("--exhaustive", action="store_true",
                       help="every cos code times every n code")
    parser.add_argument("--seed", type=int, default=0, help="seed of --count (default 0)")
    parser.add_argument("--format", choices=["csv", "hex"],
                        help="csv (header cos_code,n_code,y_code; signed decimal) or hex "
                             "(OUT_cos.hex, OUT_n.hex, OUT_y.hex for $readmemh); default: "
                             "from the extension of -o")
    parser.add_argument("-o", "--output", required=True, metavar="FILE",
                        help="output file (hex: its name without extension is the stem)")
    add_config_arguments(parser)


def run(args):
    config = config_from_args(args)
    fmt = args.format or ("hex" if args.output.endswith((".hex", ".mem")) else "csv")
    if args.exhaustive:
        blocks = exhaustive_blocks(config)
    else:
        blocks = [random_inputs(config, args.count, args.seed)]
    blocks = golden_blocks(config, blocks)
    if fmt == "csv":
        rows = write_csv(args.output, blocks)
        print(f"wrote {rows} vectors to {args.output}")
    else:
        paths, rows = write_hex(os.path.splitext(args.output)[0], blocks, config)
        print(f"wrote {rows} vectors to {', '.join(paths)}")
    return 0
