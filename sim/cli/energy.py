"""``fxshade energy``: directional-hemispherical reflectance R(n, theta_L) of every lobe."""

import json

import numpy as np

from fxshade.model.energy import LOBES, N_RANGE, reflectance
from fxshade.sim.cli.options import add_config_arguments, config_from_args

HELP = ("directional-hemispherical reflectance R(n, incidence) of the raw, seed, blinn, "
        "blinn-exact, corrected and fixed-point lobes")

_DEFAULT_N = "1,2,4,8,12,16,17,18,20,24,32,64,128,256,512,1000"
_DEFAULT_INCIDENCE = "0,30,60,85"


def _number_list(text, name, lo, hi, hi_open=False):
    try:
        values = [float(item) for item in text.split(",") if item.strip()]
    except ValueError:
        raise ValueError(f"--{name} must be a comma-separated list of numbers, "
                         f"not {text!r}") from None
    closing = ")" if hi_open else "]"
    if not values or any(not lo <= v <= hi or (hi_open and v == hi) for v in values):
        raise ValueError(f"--{name} values must lie in [{lo:g}, {hi:g}{closing}, not {text!r}")
    return values


def add_arguments(parser):
    parser.add_argument("--n", default=_DEFAULT_N, metavar="LIST",
                        help=f"comma-separated exponents in [{N_RANGE[0]:g}, {N_RANGE[1]:g}]"
                             f" (default {_DEFAULT_N})")
    parser.add_argument("--incidence", default=_DEFAULT_INCIDENCE, metavar="LIST",
                        help="comma-separated incidence angles theta_L in degrees, in [0, 90)"
                             f" (default {_DEFAULT_INCIDENCE})")
    parser.add_argument("--fixed-norm", default="corrected",
                        choices=["seed", "blinn", "corrected"],
                        help="float factor of the fixed lobe when the configuration has no "
                             "normalization (default corrected)")
    parser.add_argument("--json", action="store_true",
                        help='print JSON records {"n", "incidence_deg", "lobe", "R"}')
    add_config_arguments(parser)


def records(n, incidence, config, fixed_norm="corrected"):
    """Every (n, incidence, lobe) with its R, in that order of nesting."""
    table = {lobe: reflectance(lobe, n, incidence, config=config, norm=fixed_norm)
             for lobe in LOBES}
    return [{"n": nv, "incidence_deg": tv, "lobe": lobe, "R": float(table[lobe][i, j])}
            for i, nv in enumerate(n) for j, tv in enumerate(incidence) for lobe in LOBES]


def run(args):
    n = _number_list(args.n, "n", *N_RANGE)
    incidence = _number_list(args.incidence, "incidence", 0.0, 90.0, hi_open=True)
    config = config_from_args(args)
    if config.n.lsb > 0 and any(not np.isclose(v / config.n.lsb, round(v / config.n.lsb))
                                for v in n):
        raise ValueError(f"--n values must be multiples of the n format's step "
                         f"{config.n.lsb:g} (the fixed lobe evaluates them as codes)")
    rows = records(n, incidence, config, args.fixed_norm)
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    print(f"{'n':>8} {'incidence':>9} " + " ".join(f"{lobe:>11}" for lobe in LOBES))
    for i in range(0, len(rows), len(LOBES)):
        group = rows[i:i + len(LOBES)]
        print(f"{group[0]['n']:8g} {group[0]['incidence_deg']:9g} "
              + " ".join(f"{row['R']:11.6f}" for row in group))
    return 0
