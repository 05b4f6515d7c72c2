"""``fxshade vectors``: golden vectors for users' own test benches."""

import os

from fxshade.sim.cli.options import add_config_arguments, config_from_args
from fxshade.sim.files import check_not_inputs, check_output_file
from fxshade.sim.verify.vectors import (exhaustive_blocks, exhaustive_bytes, exhaustive_count,
                                        golden_blocks, random_inputs, write_csv, write_hex)

HELP = "write golden (cos_code, n_code, y_code) vectors as CSV or $readmemh hex files"

#: Default of ``--max-gb``: the largest output of ``--exhaustive``, in 10**9 bytes.
DEFAULT_MAX_GB = 2.0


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
                        help="output file (hex: its name without extension is the stem); "
                             "missing folders are created; written whole or not at all")
    parser.add_argument("--max-gb", type=float, default=DEFAULT_MAX_GB, metavar="GB",
                        help=f"refuse an --exhaustive output larger than GB gigabytes "
                             f"(default {DEFAULT_MAX_GB:g})")
    parser.add_argument("--design", choices=["lobe", "light"], default="lobe",
                        help="the lobe (default), or the fragment-lighting unit: its corner "
                             "fragments and --count random ones, as CSV whose header names the "
                             "ports (in_nx, ..., out_r, out_g, out_b)")
    add_config_arguments(parser)
    from fxshade.sim.cli.lighting_options import add_lighting_arguments
    add_lighting_arguments(parser)


def _check_size(config, fmt, max_gb):
    if not max_gb > 0:
        raise ValueError(f"--max-gb must be a number > 0, not {max_gb}")
    rows = exhaustive_count(config)
    cos_count = config.cos.max_code - config.cos.min_code + 1
    size = exhaustive_bytes(config, fmt)
    if size > max_gb * 1e9:
        raise ValueError(
            f"--exhaustive asks for {rows:,} vectors ({cos_count:,} cos codes of {config.cos} "
            f"x {rows // cos_count:,} n codes), about {size / 1e9:.3g} GB of {fmt}, above "
            f"--max-gb {max_gb:g}: narrow --cos-frac or --n-bits, fix --n-const, or raise "
            f"--max-gb")


def run(args):
    if args.design == "light":
        from fxshade.sim.cli.light import run_vectors
        from fxshade.sim.cli.options import unit_from_args
        check_output_file(args.output, "--output")
        check_not_inputs([("--output", args.output)], [("--config", args.config)])
        return run_vectors(args, unit_from_args(args), args.output)
    config = config_from_args(args)
    fmt = args.format or ("hex" if args.output.endswith((".hex", ".mem")) else "csv")
    check_output_file(args.output, "--output")
    if fmt == "csv":
        outputs = [args.output]
    else:
        stem = os.path.splitext(args.output)[0]
        outputs = [f"{stem}_{name}.hex" for name in ("cos", "n", "y")]
    check_not_inputs([("--output", path) for path in outputs], [("--config", args.config)])
    if args.exhaustive:
        _check_size(config, fmt, args.max_gb)
        blocks = exhaustive_blocks(config)
    else:
        blocks = [random_inputs(config, args.count, args.seed)]
    blocks = golden_blocks(config, blocks)
    if fmt == "csv":
        rows = write_csv(args.output, blocks)
        print(f"wrote {rows} vectors to {args.output}")
    else:
        paths, rows = write_hex(stem, blocks, config)
        print(f"wrote {rows} vectors to {', '.join(paths)}")
    return 0
