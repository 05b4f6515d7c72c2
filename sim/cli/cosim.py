"""``fxshade cosim``: the emitted Verilog in Verilator, compared bit for bit with the model."""

import time

from fxshade.sim.cli.options import add_config_arguments, config_from_args

HELP = "co-simulate the emitted Verilog in Verilator against the bit-accurate model"


def _probability(text):
    import argparse
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number in [0, 1), not {text!r}") from None
    if not 0 <= value < 1:
        raise argparse.ArgumentTypeError(f"must lie in [0, 1), not {value}")
    return value


def add_arguments(parser):
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--exhaustive", action="store_true",
                      help="every cos code (those outside [-1, 1] included) times every n code")
    mode.add_argument("--count", type=int, metavar="N",
                      help="N uniformly random vectors over the whole input space")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the random vectors and of the stall pattern (default 0)")
    parser.add_argument("--backpressure", type=_probability, default=0.0, metavar="P",
                        help="probability that out_ready is low in a cycle (default 0)")
    parser.add_argument("--gaps", type=_probability, default=0.0, metavar="G",
                        help="probability that no input is offered in a cycle (default 0)")
    parser.add_argument("--name", default="fxshade_lobe",
                        help="Verilog module name (default fxshade_lobe)")
    parser.add_argument("--cache-dir", metavar="DIR",
                        help="build cache (default $FXSHADE_CACHE_DIR, "
                             "$XDG_CACHE_HOME/fxshade or ~/.cache/fxshade)")
    parser.add_argument("--max-report", type=int, default=10, metavar="K",
                        help="mismatches to list (default 10)")
    parser.add_argument("--model-config", metavar="FILE",
                        help="compare with the model of this JSON configuration instead (same "
                             "input formats); shows that differences are caught")
    add_config_arguments(parser)


def run(args):
    from fxshade.sim.verify.cosim import build_config, cosim_exhaustive, cosim_random

    config = config_from_args(args)
    if args.count is not None and args.count < 1:
        raise ValueError(f"--count must be at least 1, not {args.count}")
    if args.seed < 0:
        raise ValueError(f"--seed must be >= 0, not {args.seed}")
    if args.max_report < 0:
        raise ValueError(f"--max-report must be >= 0, not {args.max_report}")
    start = time.perf_counter()
    build = build_config(config, name=args.name, cache_dir=args.cache_dir)
    print(f"build: {'cached' if build.cached else 'compiled'} in {build.seconds:.2f} s "
          f"({build.executable.parent})", flush=True)
    model_config = None
    if args.model_config:
        from fxshade.model import DatapathConfig
        model_config = DatapathConfig.load(args.model_config)
    options = dict(backpressure=args.backpressure, gaps=args.gaps, build=build,
                   max_report=args.max_report, model_config=model_config)
    if args.exhaustive:
        report = cosim_exhaustive(config, seed=args.seed, **options)
    else:
        report = cosim_random(config, args.count, seed=args.seed, **options)
    print(report.summary())
    print(f"wall time: {time.perf_counter() - start:.2f} s (export, build and simulation)")
    print("PASS" if report.ok else "FAIL")
    return 0 if report.ok else 1
