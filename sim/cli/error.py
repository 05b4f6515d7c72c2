"""``fxshade error``: the configuration's error bound against the exact function."""

import json

from fxshade.model import error_bound
from fxshade.sim.cli.options import add_config_arguments, config_from_args

HELP = ("measure the error bound (output ulps) against the exact seed function, exhaustively; "
        "or the lighting unit's, in output LSBs (--design light)")


def add_arguments(parser):
    parser.add_argument("--json", action="store_true", help="print a JSON object")
    parser.add_argument("--design", choices=["lobe", "light"], default="lobe",
                        help="the lobe (default), or the fragment-lighting unit against the "
                             "float64 reference of its formula over corner and random "
                             "fragments, and its lobe against cos^n per n")
    parser.add_argument("--count", type=int, default=1_000_000, metavar="N",
                        help="random fragments of --design light (default 1000000)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the fragments (default 0)")
    add_config_arguments(parser)
    from fxshade.sim.cli.lighting_options import add_lighting_arguments
    add_lighting_arguments(parser)


def run(args):
    if args.design == "light":
        from fxshade.sim.cli.light import run_error
        from fxshade.sim.cli.options import unit_from_args
        return run_error(args, unit_from_args(args))
    config = config_from_args(args)
    bound = error_bound(config)
    if args.json:
        print(json.dumps(bound.to_dict(), indent=2, sort_keys=True))
        return 0
    how = "every input" if bound.exhaustive else "random inputs"
    print(f"inputs      {bound.inputs} ({how})")
    print(f"max error   {bound.max_ulp:.6f} ulp at cos_code={bound.worst_cos_code}, "
          f"n_code={bound.worst_n_code}")
    print(f"mean error  {bound.mean_ulp:.6f} ulp")
    print(f"faithful    {'yes' if bound.faithful else 'no'} (max < 1 ulp)")
    return 0
