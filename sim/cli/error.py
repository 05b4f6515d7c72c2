"""``fxshade error``: the configuration's error bound against the exact function."""

import json

from fxshade.model import error_bound
from fxshade.sim.cli.options import add_config_arguments, config_from_args

HELP = "measure the error bound (output ulps) against the exact seed function, exhaustively"


def add_arguments(parser):
    parser.add_argument("--json", action="store_true", help="print a JSON object")
    add_config_arguments(parser)


def run(args):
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
