"""``fxshade render``: a scene rendered as float Blinn-Phong, the float seed formula and the
bit-accurate lighting unit (and, for small images, the simulated RTL), with FLIP, PSNR, LSB
errors and banding."""

import os
import sys

HELP = ("render a scene (sphere, torus, terrain, an OBJ mesh or a JSON scene) through the "
        "lighting unit and against float Blinn-Phong and the seed formula")

_COLOUR_FLAGS = (("ka", "ambient reflectance"), ("kd", "diffuse reflectance"),
                 ("ks", "specular reflectance"), ("ambient", "ambient light"))


_EPILOG = """outputs in --out: blinn_phong.png (a), seed.png (b), unit.png (c) and, with --rtl,
rtl.png (d), the full-size images; comparison.png (a, b, c side by side), highlight.png (the
highlight enlarged), difference.png (c - b and c - a in output LSBs on one colour scale),
difference_unit_seed.png (c - b on its own scale), flip.png (FLIP of c against b and a) and
metrics.json. The unit's outputs are linear colour codes k / (2^bits - 1); the PNGs show them
sRGB-encoded at 8 bits. A .json scene is {"geometry": "sphere|torus|terrain|PATH.obj",
"lights": [{"direction": [x, y, z], "colour": [r, g, b]}], "material": {"ka": [r, g, b],
"kd": [...], "ks": [...], "n": 64}, "ambient": [r, g, b]} (every key but geometry optional);
the lighting flags override it. The unit gets one light lane per scene light unless --lights
or --config says otherwise."""


def add_arguments(parser):
    import argparse
    from fxshade.model.lighting import NORMALIZATIONS
    parser.epilog = _EPILOG
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    from fxshade.sim.cli.lighting_options import add_lighting_arguments
    from fxshade.sim.render.gbuffer import SIZE_RANGE
    parser.add_argument("--scene", default="sphere", metavar="NAME|PATH",
                        help="sphere, torus, terrain (matplotlib's jacksboro_fault_dem sample), "
                             "an .obj mesh or a .json scene file (default sphere)")
    parser.add_argument("--size", type=int, default=512, metavar="PIXELS",
                        help=f"image side, {SIZE_RANGE[0]} to {SIZE_RANGE[1]} (default 512)")
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="folder for the PNGs, figures and metrics.json (created if missing)")
    parser.add_argument("--rtl", action="store_true",
                        help="also simulate the RTL with Verilator (images of at most 64 x 64) "
                             "and check it bit for bit against the model")
    parser.add_argument("--cache-dir", metavar="DIR",
                        help="build cache for the Verilator harness and the G-buffers (default "
                             "$FXSHADE_CACHE_DIR or ~/.cache/fxshade)")
    group = parser.add_argument_group("lighting (override the scene file's)")
    group.add_argument("--light", action="append", metavar="X,Y,Z[:R,G,B]",
                       help="a directional light: the direction towards it (view space, x "
                            "right, y up, z to the viewer; normalized) and its colour (default "
                            "white); once per light, 1 to 8 (default one from the upper left)")
    for name, text in _COLOUR_FLAGS:
        group.add_argument(f"--{name}", metavar="R,G,B",
                           help=f"{text}, linear, each in [0, 1]")
    group.add_argument("--n", type=int, metavar="N", help="shininess, an integer in [0, n_max] "
                                                          "(default 64)")
    config = parser.add_argument_group("configuration (flags override --config)")
    config.add_argument("--config", metavar="FILE",
                        help="a lighting configuration JSON or a lighting sidecar")
    config.add_argument("--cos-frac", type=int, metavar="F",
                        help="fraction bits of N^.H, the lobe's cos (default 18)")
    config.add_argument("--internal-frac", type=int, metavar="F",
                        help="fraction bits of the lobe's squarings (default 22)")
    config.add_argument("--out-frac", type=int, metavar="F",
                        help="fraction bits of the lobe's output (default 16)")
    config.add_argument("--norm", choices=list(NORMALIZATIONS),
                        help="the lobe's normalization s(n) (default seed)")
    add_lighting_arguments(parser)


def _colour(text, flag):
    try:
        values = [float(part) for part in text.split(",")]
    except ValueError:
        raise ValueError(f"--{flag} must be three comma-separated numbers, not {text!r}") \
            from None
    if len(values) != 3:
        raise ValueError(f"--{flag} must be three comma-separated numbers, not {text!r}")
    return values


def scene_from_args(args):
    """``(name, geometry, Scene)`` of ``--scene`` and the lighting flags."""
    from fxshade.sim.render.gbuffer import BUILTIN_SCENES
    from fxshade.sim.render.scene import DEFAULT_SCENE, Material, Scene, load_scene, \
        parse_light
    geometry, scene = args.scene, DEFAULT_SCENE
    if args.scene.lower().endswith(".json"):
        geometry, scene = load_scene(args.scene)
    elif args.scene not in BUILTIN_SCENES and not args.scene.lower().endswith(".obj"):
        raise ValueError(f"--scene must be one of {', '.join(BUILTIN_SCENES)}, an .obj mesh or "
                         f"a .json scene file, not {args.scene!r}")
    lights = scene.lights
    if args.light:
        if len(args.light) > 8:
            raise ValueError(f"--light is given {len(args.light)} times: at most 8 lights")
        lights = tuple(parse_light(text) for text in args.light)
    material = {name: getattr(scene.material, name) for name in ("ka", "kd", "ks", "n")}
    ambient = scene.ambient
    try:
        for name, _ in _COLOUR_FLAGS:
            value = getattr(args, name)
            if value is None:
                continue
            if name == "ambient":
                ambient = _colour(value, name)
            else:
                material[name] = _colour(value, name)
        if args.n is not None:
            material["n"] = args.n
        built = Scene(lights, Material(**material), ambient)
    except ValueError as error:
        raise ValueError(f"{error}") from None
    name = os.path.splitext(os.path.basename(geometry))[0]
    return name, geometry, built


def _config(args, scene):
    from fxshade.sim.cli.lighting_options import lighting_config_from_args
    config = lighting_config_from_args(args)
    if args.lights is None and not args.config:
        config = config.replace(lights=len(scene.lights))
    return config


def _format(value, digits=4):
    if value is None:
        return "-"
    if value == float("inf"):
        return "inf"
    return f"{value:.{digits}f}"


def print_table(comparison, out=None):
    """The short table of ``fxshade render`` (on ``out``, default ``sys.stdout``)."""
    out = sys.stdout if out is None else out
    from fxshade.model.lighting import CHANNELS
    metrics = comparison.metrics
    normals = metrics["normals"]
    frame = comparison.frame
    print(f"scene {comparison.name}, {frame.size} x {frame.size}, {normals['shaded']} pixels "
          f"shaded; normals rescaled into [{frame.config.length_min}, "
          f"{frame.config.length_max}]: {normals['rescaled_short']} short, "
          f"{normals['rescaled_long']} long; {normals['dropped']} dropped (zero)", file=out)
    header = ("", "FLIP mean", "p50", "p95", "p99", "PSNR dB", "max LSB", "mean LSB")
    rows = [header]
    for key, label in (("unit_vs_seed", "(c) unit vs (b) seed"),
                       ("unit_vs_blinn_phong", "(c) unit vs (a) Blinn-Phong")):
        m = metrics[key]
        rows.append((label, _format(m["flip_mean"]), _format(m["flip_p50"]),
                     _format(m["flip_p95"]), _format(m["flip_p99"]), _format(m["psnr"], 2),
                     _format(m["max_lsb"], 3), _format(m["mean_lsb"], 3)))
    widths = [max(len(row[i]) for row in rows) for i in range(len(header))]
    for row in rows:
        print("  ".join([row[0].ljust(widths[0])] + [cell.rjust(w) for cell, w in
                                                      zip(row[1:], widths[1:])]), file=out)
    band = metrics["banding"]
    if band["centre"] is not None:
        def triple(values):
            return "/".join(f"{values[c]:g}" for c in CHANNELS)
        print(f"banding in the highlight ({band['highlight_pixels']} pixels, r/g/b): "
              f"{triple(band['levels'])} levels (the rounded seed formula "
              f"{triple(band['levels_reference'])}); largest step along row "
              f"{band['centre'][0]}: {triple(band['max_step_lsb'])} LSB (rounded seed "
              f"{triple(band['max_step_reference_lsb'])})", file=out)
    seconds = comparison.seconds
    print(f"(c) bit-accurate model: {seconds['unit']:.3f} s for {normals['shaded']} fragments",
          file=out)
    if comparison.rtl is not None:
        print(f"(d) RTL (Verilator): identical to (c) at every pixel ({seconds['rtl']:.2f} s)",
              file=out)


def run(args):
    from fxshade.sim.files import atomic_files, check_output_folder
    from fxshade.sim.render.comparison import compare_renderings, comparison_files
    from fxshade.sim.render.gbuffer import check_size, geometry_gbuffer
    from fxshade.sim.render.shading import RTL_SIZE_MAX
    size = check_size(args.size, "--size")
    if args.rtl and size > RTL_SIZE_MAX:
        raise ValueError(f"--rtl simulates images of at most {RTL_SIZE_MAX} x {RTL_SIZE_MAX} "
                         f"pixels: give --size {RTL_SIZE_MAX} or less, not {size}")
    folder = check_output_folder(args.out, "--out")
    name, geometry, scene = scene_from_args(args)
    config = _config(args, scene)
    gbuffer = geometry_gbuffer(geometry, size, args.cache_dir)
    comparison = compare_renderings(name, gbuffer, scene, config, rtl=args.rtl,
                                    cache_dir=args.cache_dir)
    files = comparison_files(comparison)
    names = sorted(files)
    with atomic_files([os.path.join(folder, n) for n in names], flag="--out",
                      binary=True) as handles:
        for handle, n in zip(handles, names):
            handle.write(files[n])
    print_table(comparison)
    print(f"wrote {len(names)} files to {args.out}: {', '.join(names)}")
    return 0
