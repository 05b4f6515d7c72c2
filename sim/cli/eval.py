"""``fxshade eval``: one evaluation, with its exact value, error and the float references."""

import numpy as np

from fxshade.model import blinn, evaluate, schlick, seed_exact
from fxshade.model.error import check_measurable
from fxshade.sim.cli.options import add_config_arguments, config_from_args

HELP = "evaluate the unit at one (cos, n) and compare it with the exact and float lobes"


def add_arguments(parser):
    parser.add_argument("--cos", type=float, required=True, help="cosine N.H, a real number")
    parser.add_argument("--n", type=float,
                        help="specular exponent, a real number (required unless --n-const)")
    add_config_arguments(parser)


def run(args):
    config = config_from_args(args)
    cos_code = int(config.cos.quantize(args.cos, saturate=False, name="--cos"))
    if args.n is None:
        if config.n_const is None:
            raise ValueError("--n is required unless the configuration fixes n_const")
        n_code = config.n_const
    else:
        n_code = int(config.n.quantize(args.n, saturate=False, name="--n"))
    y_code = int(evaluate(np.int64(cos_code), np.int64(n_code), config))
    y = float(config.out.fmt.to_float(y_code))
    exact = float(seed_exact(np.int64(cos_code), np.int64(n_code), config))
    try:
        check_measurable(config)
        error = f"{(y - exact) / config.out.fmt.lsb:+.4f} ulp"
    except ValueError as reason:
        error = f"not shown: {reason}"
    c = float(config.cos.to_float(cos_code))
    n = float(config.n.to_float(n_code))
    norm = config.normalization
    factor = norm.factor(n) if norm.enabled else 1.0
    rows = [
        ("cos code", f"{cos_code}  ({c!r} in {config.cos})"),
        ("n code", f"{n_code}  ({n!r} in {config.n})"),
        ("y code", f"{y_code}  (in {config.out.fmt})"),
        ("y", f"{y:.10g}"),
        ("exact", f"{exact:.10g}"),
        ("error", error),
        ("blinn", f"{float(blinn(c, n)) * factor:.10g}"),
        ("schlick", f"{float(schlick(c, n)) * factor:.10g}"),
    ]
    if norm.enabled:
        rows.append(("factor", f"(n + {norm.a:g}) / {norm.b:g} = {factor:.10g} "
                               f"(applied to exact, blinn and schlick)"))
    width = max(len(name) for name, _ in rows)
    for name, value in rows:
        print(f"{name:<{width}}  {value}")
    return 0
