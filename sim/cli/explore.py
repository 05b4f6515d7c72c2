"""``fxshade explore``: the cost-quality frontier of a design's widths and options.

Sweeps a grid or a seeded random sample of configurations of the lighting unit or the lobe,
measures each point's error, modelled cost, FLIP on rendered scenes (the lighting unit) and,
with ``--synth``, its synthesis; writes ``points.csv``, ``points.json`` and ``frontier.png``
into ``--output`` and names the cheapest configuration within ``--max-lsb``/``--max-flip``.
Points run on a local process pool or a Dask cluster (``--scheduler``) and are cached, so
that a sweep resumes where it stopped.
"""

import sys

from fxshade.model.targets import TARGETS
from fxshade.sim.cli.options import check_jobs

HELP = ("sweep a design's widths and options, measure error and cost per point, and plot "
        "the Pareto frontier (locally or on a Dask cluster)")


def add_arguments(parser):
    from fxshade.sim.explore.metrics import FLIP_SCENES, FLIP_SIZE, FRAGMENTS
    from fxshade.sim.explore.space import DESIGNS
    parser.add_argument("--design", choices=tuple(DESIGNS), default="light",
                        help="the fragment-lighting unit (default) or the lobe")
    walk = parser.add_mutually_exclusive_group()
    walk.add_argument("--points", type=int, default=200, metavar="N",
                      help="draw N distinct valid configurations at random (default 200)")
    walk.add_argument("--grid", action="store_true",
                      help="every combination of the axes' values instead")
    parser.add_argument("--seed", type=int, default=0, metavar="S",
                        help="seed of the random draw of the points (default 0)")
    parser.add_argument("--axis", action="append", default=[], metavar="NAME=VALUES",
                        help="the values of one axis: LO:HI[:STEP] (inclusive) or V1,V2,... "
                             "(rsqrt_steps: 22,16+22,none); repeat for more axes; a single "
                             "value fixes it (see --list-axes)")
    parser.add_argument("--list-axes", action="store_true",
                        help="print the design's axes and their default values, and exit")
    parser.add_argument("--fragments", type=int, default=FRAGMENTS, metavar="N",
                        help=f"light: random fragments of the error, besides the corner "
                             f"fragments (default {FRAGMENTS})")
    parser.add_argument("--no-stress", action="store_true",
                        help="light: all the error's fragments uniformly random, none drawn "
                             "near the highlight's saturation (where the error peaks)")
    parser.add_argument("--fragment-seed", type=int, default=0, metavar="S",
                        help="seed of the error's random fragments (light) or samples (a "
                             "lobe too large to enumerate) (default 0)")
    parser.add_argument("--no-flip", action="store_true",
                        help="light: do not render the scenes for FLIP (the slowest metric)")
    parser.add_argument("--scenes", default=",".join(FLIP_SCENES), metavar="A,B",
                        help=f"light: the scenes of FLIP, some of {', '.join(FLIP_SCENES)} "
                             f"(default all)")
    parser.add_argument("--scene-size", type=int, default=FLIP_SIZE, metavar="PX",
                        help=f"light: the scenes' width and height in pixels (default "
                             f"{FLIP_SIZE})")
    parser.add_argument("--target", choices=tuple(TARGETS), default="ecp5",
                        help="the family whose modelled cost the frontier, the plot and the "
                             "budget use (the CSV has every family's; default ecp5)")
    parser.add_argument("--synth", choices=tuple(TARGETS), metavar="FAMILY",
                        help="also synthesize every point for this family (ecp5, ice40, "
                             "xilinx): DSPs, LUTs, FFs, Fmax (minutes per point)")
    parser.add_argument("--max-lsb", type=float, metavar="X",
                        help="name the cheapest point whose largest error is at most X LSB")
    parser.add_argument("--max-flip", type=float, metavar="X",
                        help="light: name the cheapest point whose mean FLIP is at most X "
                             "(with --max-lsb: both)")
    parser.add_argument("--jobs", type=int, metavar="N",
                        help="local worker processes (default: the machine's cores)")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                        help="run the points on the Dask cluster of this scheduler instead "
                             "(needs fxshade[cluster])")
    parser.add_argument("--cache-dir", metavar="DIR",
                        help="where finished points are kept (default: explore/ in the "
                             "fxshade cache, $FXSHADE_CACHE_DIR)")
    parser.add_argument("--no-cache", action="store_true",
                        help="measure every point, reading and writing no cache")
    parser.add_argument("-o", "--output", default="fxshade-explore", metavar="DIR",
                        help="folder of points.csv, points.json and frontier.png (default "
                             "./fxshade-explore; created if missing)")
    parser.add_argument("--no-progress", action="store_true", help="show no progress bar")


def _overrides(texts):
    overrides = {}
    for text in texts:
        name, sep, values = text.partition("=")
        if not sep or not name.strip():
            raise ValueError(f"--axis must be NAME=VALUES, not {text!r}")
        if name.strip() in overrides:
            raise ValueError(f"--axis {name.strip()} is given twice")
        overrides[name.strip()] = values
    return overrides


def _check_args(args):
    for name in ("points", "fragments", "seed", "fragment_seed"):
        value = getattr(args, name)
        low = 1 if name == "points" else 0
        if value < low:
            raise ValueError(f"--{name.replace('_', '-')} must be an int >= {low}, not {value}")
    check_jobs(args.jobs)
    if args.scheduler is not None and "://" not in args.scheduler:
        raise ValueError(f"--scheduler must be an address such as tcp://HOST:PORT, not "
                         f"{args.scheduler!r}")
    for flag in ("max_lsb", "max_flip"):
        value = getattr(args, flag)
        if value is not None and not 0 <= value < float("inf"):
            raise ValueError(f"--{flag.replace('_', '-')} must be a finite number >= 0, not "
                             f"{value}")
    if args.no_cache and args.cache_dir:
        raise ValueError("--no-cache and --cache-dir contradict each other")


def run(args):
    from fxshade.sim.explore import explore
    from fxshade.sim.explore.space import space_for
    _check_args(args)
    space = space_for(args.design, _overrides(args.axis))
    if args.list_axes:
        for axis in space.axes:
            print(f"{axis.name}: {', '.join(axis.text(v) for v in axis.values)}")
        return 0
    report = explore(space, points=None if args.grid else args.points, seed=args.seed,
                     fragments=args.fragments, fragment_seed=args.fragment_seed,
                     stress=not args.no_stress,
                     flip=None if not args.no_flip else False,
                     scenes=tuple(s.strip() for s in args.scenes.split(",")),
                     scene_size=args.scene_size, target=args.target, synth=args.synth,
                     max_lsb=args.max_lsb, max_flip=args.max_flip,
                     jobs=args.jobs, scheduler=args.scheduler,
                     cache=None if args.no_cache else (args.cache_dir or True),
                     output=args.output, progress=not args.no_progress)
    for line in report.lines():
        print(line)
    if (args.max_lsb is not None or args.max_flip is not None) and report.choice is None:
        bounds = " and ".join(f"{flag} {value:g}" for flag, value in
                              (("--max-lsb", args.max_lsb), ("--max-flip", args.max_flip))
                              if value is not None)
        print(f"fxshade explore: error: no point of the sweep is within {bounds}",
              file=sys.stderr)
        return 1
    return 0
