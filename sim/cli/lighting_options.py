"""Command-line options of the lighting unit and its stages (``--design light``, ``rsqrt``,
``dot``, ``combine``).

The lobe's flags keep their meaning inside the lighting unit: ``--cos-frac`` is the fraction
bits of ``N^.H`` (the lobe's cos), ``--internal-frac`` those of the lobe's squarings,
``--out-frac`` those of its output ``S`` and ``--norm`` its normalization; the pipeline flags
apply to every stage. ``--config`` takes a lighting configuration JSON or a lighting sidecar.
"""

from fxshade.model.lighting import LIGHT_MODES, LightingConfig

__all__ = ["add_lighting_arguments", "lighting_config_from_args", "lighting_unit_from_args",
           "LIGHTING_FLAGS"]

#: The lighting flags and the configuration fields they set.
LIGHTING_FLAGS = {"lights": "lights", "light_mode": "light_mode", "colour_bits": "colour_bits",
                  "n_max": "n_max",
                  "normal_frac": "normal_frac", "direction_frac": "direction_frac",
                  "length_min": "length_min", "length_max": "length_max",
                  "dot_frac": "dot_frac", "table_bits": "table_bits",
                  "table_frac": "table_frac", "rsqrt_steps": "rsqrt_steps"}

#: The lobe's flags that the lighting unit reads, and its fields they set.
_LOBE_FLAGS = {"cos_frac": "cos_frac", "internal_frac": "lobe_internal_frac",
               "out_frac": "lobe_out_frac", "norm": "normalization"}


def add_lighting_arguments(parser):
    group = parser.add_argument_group(
        "lighting unit (with --design light, rsqrt, dot or combine; --cos-frac, "
        "--internal-frac, --out-frac and --norm set the lobe inside it)")
    group.add_argument("--lights", type=int, metavar="K", help="directional lights, 1 to 8 "
                       "(default 1)")
    group.add_argument("--light-mode", choices=LIGHT_MODES,
                       help="parallel: a lane per light, one fragment per clock; multiplexed: "
                            "one lane for the lights in turn, one fragment per K clocks "
                            "(default parallel)")
    group.add_argument("--colour-bits", type=int, metavar="B",
                       help="bits of every colour code, 4 to 12 (default 8)")
    group.add_argument("--n-max", type=int, metavar="N",
                       help="largest shininess, 1 to 1000 (default 128)")
    group.add_argument("--normal-frac", type=int, metavar="F",
                       help="fraction bits of the normal's components (default 14)")
    group.add_argument("--direction-frac", type=int, metavar="F",
                       help="fraction bits of L and H (default 14)")
    group.add_argument("--length-min", type=float, metavar="X",
                       help="shortest accepted normal (default 0.5)")
    group.add_argument("--length-max", type=float, metavar="X",
                       help="longest accepted normal (default 1.0)")
    group.add_argument("--dot-frac", type=int, metavar="F",
                       help="fraction bits of the dot products' magnitudes before the rsqrt "
                            "scaling (default 17)")
    group.add_argument("--table-bits", type=int, metavar="T",
                       help="index bits of the rsqrt seed table (default 10)")
    group.add_argument("--table-frac", type=int, metavar="F",
                       help="fraction bits of a seed-table entry (default 12)")
    group.add_argument("--rsqrt-steps", metavar="F[,F...]",
                       help="fraction bits of each Newton-Raphson step, comma-separated, 0 to 3 "
                            "steps (default 22)")


def _steps(text):
    if text.strip() == "":
        return ()
    try:
        return tuple(int(part) for part in text.split(","))
    except ValueError:
        raise ValueError(f"--rsqrt-steps must be comma-separated integers, not {text!r}") \
            from None


def lighting_config_from_args(args):
    """The lighting configuration that ``--config`` (a configuration or a sidecar of the
    lighting family) and the flags describe."""
    from fxshade.sim.cli.options import load_config_file, with_pipeline
    base = LightingConfig()
    if getattr(args, "config", None):
        data, sidecar = load_config_file(args.config)
        if sidecar is not None and sidecar.get("kind") not in ("light", "dot", "combine"):
            raise ValueError(f"--config: {args.config!r} is the sidecar of a "
                             f"{sidecar.get('kind', 'lobe')} unit, not of the lighting unit")
        base = LightingConfig.from_dict(data)
    changes = {}
    for flag, name in {**LIGHTING_FLAGS, **_LOBE_FLAGS}.items():
        value = getattr(args, flag, None)
        if value is not None:
            changes[name] = _steps(value) if flag == "rsqrt_steps" else value
    if getattr(args, "norm", None) == "custom":
        raise ValueError("--norm custom is not available for the lighting unit: use none, "
                         "seed, blinn or corrected")
    config = base.replace(**changes) if changes else base
    return with_pipeline(config, args)


def lighting_unit_from_args(args, design):
    """The unit ``design`` (``light``, ``rsqrt``, ``dot``, ``combine``) of the flags."""
    from fxshade.hdl.lighting_units import Combine, Dot, Light, Rsqrt
    config = lighting_config_from_args(args)
    if design == "light":
        return Light(config)
    if design == "dot":
        return Dot(config)
    if design == "combine":
        return Combine(config)
    pipeline = config.pipeline
    return Rsqrt(config.rsqrt, multiplier=pipeline.multiplier,
                 registered_stall=pipeline.registered_stall,
                 split_adders=pipeline.split_adders, free_running=pipeline.free_running)
