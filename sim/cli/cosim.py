"""``fxshade cosim``: the emitted Verilog in Verilator, compared bit for bit with the model."""

import time

from fxshade.sim.cli.options import add_config_arguments, unit_from_args
from fxshade.sim.cli.verilog import add_design_argument
from fxshade.sim.progress import callback, progress_bar
from fxshade.sim.tools.yowasp import note_first_yosys

HELP = "co-simulate the emitted Verilog in Verilator against the bit-accurate model"

#: Above this many vectors, an exhaustive run says how long it will take before it starts.
LONG_RUN_VECTORS = 1 << 31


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
                      help="N random vectors (see --distribution)")
    parser.add_argument("--distribution", choices=["lit", "uniform"], default="lit",
                        help="random vectors: most where the output is non-zero, as `vectors` "
                             "draws them (lit, default), or uniform over the input space")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the random vectors and of the stall pattern (default 0)")
    parser.add_argument("--backpressure", type=_probability, default=0.0, metavar="P",
                        help="probability that out_ready is low in a cycle (default 0)")
    parser.add_argument("--gaps", type=_probability, default=0.0, metavar="G",
                        help="probability that no input is offered in a cycle (default 0)")
    parser.add_argument("--name", default=None,
                        help="Verilog module name (default: the unit's, fxshade_lobe for the "
                             "lobe)")
    parser.add_argument("--cache-dir", metavar="DIR",
                        help="build cache (default $FXSHADE_CACHE_DIR, "
                             "$XDG_CACHE_HOME/fxshade or ~/.cache/fxshade)")
    parser.add_argument("--max-report", type=int, default=10, metavar="K",
                        help="mismatches to list (default 10)")
    parser.add_argument("--model-config", metavar="FILE",
                        help="compare with the model of this JSON lobe configuration instead "
                             "(same input formats); shows that differences are caught")
    add_design_argument(parser)
    add_config_arguments(parser, pipeline=True)


def run(args):
    from fxshade.sim.verify.cosim import (build_unit, check_simulatable, cosim_exhaustive,
                                          cosim_random, cosim_vectors)
    from fxshade.sim.tools.cache import cache_root

    if args.count is not None and args.count < 1:
        raise ValueError(f"--count must be at least 1, not {args.count}")
    if args.seed < 0:
        raise ValueError(f"--seed must be >= 0, not {args.seed}")
    if args.max_report < 0:
        raise ValueError(f"--max-report must be >= 0, not {args.max_report}")
    unit = unit_from_args(args)
    check_simulatable(unit)
    # Every input is checked before the long steps.
    model_unit = None
    if args.model_config:
        from fxshade.hdl.units import Lobe
        from fxshade.sim.cli.options import load_config_file
        from fxshade.model import DatapathConfig
        data, _ = load_config_file(args.model_config)
        model_unit = Lobe(DatapathConfig.from_dict(data))
    cache_root(args.cache_dir)
    if args.exhaustive and unit.exhaustive_count > LONG_RUN_VECTORS:
        hours = unit.exhaustive_count / 20e6 / 3600
        print(f"fxshade cosim: {unit.exhaustive_count:.3g} vectors, about {hours:,.1f} hours "
              f"at 20 M vectors/s; reduce --cos-frac or --n-bits for a shorter run", flush=True)
    start = time.perf_counter()
    note_first_yosys("fxshade cosim")
    print(f"fxshade cosim: {unit.description}; building (Verilator)", flush=True)
    build = build_unit(unit, name=args.name, cache_dir=args.cache_dir)
    print(f"build: {'cached' if build.cached else 'compiled'} in {build.seconds:.2f} s "
          f"({build.executable.parent})", flush=True)
    options = dict(backpressure=args.backpressure, gaps=args.gaps, build=build,
                   max_report=args.max_report, model_config=model_unit)
    total = unit.exhaustive_count if args.exhaustive else args.count
    with progress_bar(total, "fxshade cosim", unit="vector", unit_scale=True) as bar:
        options["progress"] = callback(bar)
        if args.exhaustive:
            report = cosim_exhaustive(unit, seed=args.seed, **options)
        else:
            report = cosim_random(unit, args.count, seed=args.seed,
                                  distribution=args.distribution, **options)
    corners = None
    if not args.exhaustive:
        # The unit's corner vectors too, under the same stalls.
        options.pop("progress")
        corners = cosim_vectors(unit, unit.corner_inputs(), seed=args.seed, **options)
    print(report.summary())
    if corners is not None:
        print(f"corner vectors: {corners.vectors} of {corners.expected_vectors} checked, "
              f"{corners.mismatches} mismatches"
              + ("" if corners.protocol_error is None else
                 f", protocol error: {corners.protocol_error}"))
        for mismatch in corners.first_mismatches:
            print(f"  mismatch: {mismatch}")
    ok = report.ok and (corners is None or corners.ok)
    print(f"wall time: {time.perf_counter() - start:.2f} s (export, build and simulation)")
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1
