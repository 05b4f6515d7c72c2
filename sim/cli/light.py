"""``fxshade eval``, ``vectors`` and ``error`` for the lighting unit (``--design light``).

The lobe's commands call these when ``--design`` names the lighting unit; the flags of the
lighting configuration are those of :mod:`fxshade.sim.cli.lighting_options`.
"""

import json

import numpy as np

__all__ = ["add_eval_arguments", "run_eval", "run_vectors", "run_error"]


def add_eval_arguments(parser):
    group = parser.add_argument_group("one fragment (with --design light)")
    group.add_argument("--normal", metavar="X,Y,Z", default="0,0,1",
                       help="the normal N, not normalized (its length must lie in the "
                            "configured range; default 0,0,1)")
    group.add_argument("--light", metavar="X,Y,Z", action="append",
                       help="direction to a light (normalized here), once per light "
                            "(default 0,0,1 for each)")
    group.add_argument("--view", metavar="X,Y,Z", default="0,0,1",
                       help="direction to the viewer (normalized here); H = normalize(L + V) "
                            "(default 0,0,1)")
    for name, default, text in (("ka", "0.05,0.05,0.05", "ambient reflectance"),
                                ("kd", "0.5,0.4,0.3", "diffuse reflectance"),
                                ("ks", "0.3,0.3,0.3", "specular reflectance"),
                                ("la", "1,1,1", "ambient light"),
                                ("lc", "1,1,1", "every light's colour")):
        group.add_argument(f"--{name}", metavar="R,G,B", default=default,
                           help=f"{text}, each in [0, 1] (default {default})")


def _triple(text, flag):
    try:
        values = [float(part) for part in text.split(",")]
    except ValueError:
        raise ValueError(f"--{flag} must be three comma-separated numbers, not {text!r}") \
            from None
    if len(values) != 3 or not all(np.isfinite(values)):
        raise ValueError(f"--{flag} must be three finite comma-separated numbers, not {text!r}")
    return np.array(values)


def _direction(text, flag):
    vector = _triple(text, flag)
    length = float(np.linalg.norm(vector))
    if length == 0:
        raise ValueError(f"--{flag} must not be the zero vector")
    return vector / length


def _colour(text, flag, config):
    values = _triple(text, flag)
    if ((values < 0) | (values > 1)).any():
        raise ValueError(f"--{flag} must lie in [0, 1] per channel, not {text!r}")
    return config.colour_codes(values)


def fragment_from_args(args, config):
    """The input codes of the one fragment the flags describe."""
    from fxshade.model.fragments import quantize_directions
    from fxshade.model.lighting import CHANNELS, lighting_fields
    normal = quantize_directions(_triple(args.normal, "normal")[None],
                                 config.normal_format)[0]
    lights = args.light or ["0,0,1"] * config.lights
    if len(lights) != config.lights:
        raise ValueError(f"--light is given {len(lights)} times for --lights {config.lights}")
    view = _direction(args.view, "view")
    inputs = {f"n{axis}": normal[i] for i, axis in enumerate("xyz")}
    for index, text in enumerate(lights):
        direction = _direction(text, "light")
        half = direction + view
        if np.linalg.norm(half) == 0:
            raise ValueError("--light and --view must not be opposite")
        half = half / np.linalg.norm(half)
        for vector, name in ((direction, "l"), (half, "h")):
            codes = quantize_directions(vector[None], config.direction_format)[0]
            inputs.update({f"{name}{index}{axis}": codes[i] for i, axis in enumerate("xyz")})
        lc = _colour(args.lc, "lc", config)
        inputs.update({f"lc{index}{c}": lc[i] for i, c in enumerate(CHANNELS)})
    for name in ("ka", "kd", "ks", "la"):
        codes = _colour(getattr(args, name), name, config)
        inputs.update({f"{name}{c}": codes[i] for i, c in enumerate(CHANNELS)})
    if args.n is None:
        raise ValueError("--n is required: the shininess, an integer in [0, n_max]")
    if args.n != int(args.n) or not 0 <= args.n <= config.n_max:
        raise ValueError(f"--n must be an integer in [0, {config.n_max}] (n_max), not {args.n}")
    inputs["n"] = int(args.n)
    formats, _ = lighting_fields(config)
    return {name: np.array([inputs[name]], dtype=np.int64) for name in formats}


def run_eval(args, unit):
    from fxshade.model.lighting import CHANNELS, lighting_reference
    config = unit.config
    inputs = fragment_from_args(args, config)
    got = unit.evaluate(inputs)
    want = lighting_reference(inputs, config)
    length = float(np.sqrt(sum(int(inputs[f"n{a}"][0]) ** 2 for a in "xyz"))) * \
        config.normal_format.lsb
    rows = [("normal", f"{[int(inputs[f'n{a}'][0]) for a in 'xyz']} (length {length:.6f}, "
                       f"{config.normal_format})")]
    for index in range(config.lights):
        for name in "lh":
            rows.append((f"{name}{index}", str([int(inputs[f"{name}{index}{a}"][0])
                                                for a in "xyz"])))
    rows.append(("n", str(int(inputs["n"][0]))))
    rows.append(("colour", " ".join(f"{c}={int(got[c][0])}" for c in CHANNELS)
                 + f"  (codes of {config.colour_bits} bits, {config.colour_max} = 1.0)"))
    rows.append(("reference", " ".join(f"{c}={float(want[c][0]):.4f}" for c in CHANNELS)))
    rows.append(("error", " ".join(f"{c}={float(got[c][0] - want[c][0]):+.4f}" for c in CHANNELS)
                 + " LSB"))
    width = max(len(name) for name, _ in rows)
    for name, value in rows:
        print(f"{name:<{width}}  {value}")
    return 0


def run_vectors(args, unit, output):
    from fxshade.sim.verify.vectors import unit_golden_blocks, write_unit_csv
    if args.exhaustive:
        raise ValueError(f"--exhaustive: the {unit.kind} unit's input space is too large to "
                         f"enumerate; use --count")
    if args.format == "hex":
        raise ValueError("--format hex is available for the lobe family only; the lighting "
                         "unit's vectors are CSV")
    if isinstance(args.count, bool) or args.count < 1:
        raise ValueError(f"--count must be an int >= 1, not {args.count}")
    corners = unit.corner_inputs()
    random = unit.random_inputs(args.count, args.seed)
    rows = write_unit_csv(output, unit, unit_golden_blocks(unit, [corners, random]))
    print(f"wrote {rows} vectors ({len(next(iter(corners.values())))} corners, {args.count} "
          f"random) to {output}; the header names the ports, the sidecar of `fxshade verilog "
          f"--design {unit.kind}` their formats")
    return 0


def run_error(args, unit):
    from fxshade.model.lighting_error import blinn_phong_gap, lighting_error_bound
    from fxshade.model.lighting import CHANNELS
    config = unit.config
    bound = lighting_error_bound(config, args.count, args.seed)
    gap = blinn_phong_gap(config)
    if args.json:
        print(json.dumps({"error": bound.to_dict(), "blinn_phong_gap": gap}, indent=2,
                         sort_keys=True))
        return 0
    print(f"fragments   {bound.how}")
    print("max error   " + "  ".join(f"{c} {bound.max_lsb[c]:.4f}" for c in CHANNELS) + " LSB")
    print("mean error  " + "  ".join(f"{c} {bound.mean_lsb[c]:.4f}" for c in CHANNELS) + " LSB")
    print(f"faithful    {'yes' if bound.faithful else 'no'} (every channel within 1 LSB)")
    print(f"worst       {bound.worst}")
    print(f"seed lobe against cos^n (the formula's own error, {config.normalization} "
          f"normalization, full-intensity specular, in LSBs of {config.colour_bits} bits):")
    print("  " + "  ".join(f"n={row['n']}: {row['max_lsb']:.1f}" for row in gap))
    return 0
