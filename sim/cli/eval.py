"""``fxshade eval``: one evaluation, with its exact value, error and the float references."""

import numpy as np

from fxshade.model import blinn, evaluate, schlick, seed_exact
from fxshade.model.error import check_measurable
from fxshade.sim.cli.options import add_config_arguments, config_from_args

HELP = ("evaluate the unit at one (cos, n) and compare it with the exact and float lobes; or "
        "the lighting unit at one fragment (--design light)")


def add_arguments(parser):
    from fxshade.sim.cli.light import add_eval_arguments
    from fxshade.sim.cli.lighting_options import add_lighting_arguments
    parser.add_argument("--design", choices=["lobe", "light"], default="lobe",
                        help="the lobe (default) or the fragment-lighting unit")
    parser.add_argument("--cos", type=float, help="cosine N.H, a real number (the lobe)")
    parser.add_argument("--n", type=float,
                        help="specular exponent, a real number (required unless --n-const)")
    add_config_arguments(parser)
    add_lighting_arguments(parser)
    add_eval_arguments(parser)


def run(args):
    if args.design == "light":
        from fxshade.sim.cli.light import run_eval
        from fxshade.sim.cli.options import unit_from_args
        return run_eval(args, unit_from_args(args))
    if args.cos is None:
        raise ValueError("--cos is required for the lobe")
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
