"""``fxshade design --design light``: the cheapest lighting-unit widths for an output error,
a colour depth and an n range (:mod:`fxshade.model.lighting_sizing`)."""

import json

__all__ = ["add_light_arguments", "run_light"]


def add_light_arguments(parser):
    group = parser.add_argument_group("the lighting unit (with --design light)")
    group.add_argument("--design", choices=["lobe", "light"], default="lobe",
                       help="size the lobe (default) or the fragment-lighting unit")
    group.add_argument("--max-error-lsb", type=float, default=1.0, metavar="E",
                       help="largest error in output LSBs, above 0.5 (default 1: faithful)")
    group.add_argument("--colour-bits", type=int, default=8, metavar="B",
                       help="bits of the colour codes (default 8)")
    group.add_argument("--n-max", type=int, default=128, metavar="N",
                       help="largest shininess (default 128)")
    group.add_argument("--lights", type=int, default=1, metavar="K",
                       help="directional lights (default 1)")
    group.add_argument("--fragments", type=int, default=200_000, metavar="N",
                       help="fragments of the search set (default 200000; the result is "
                            "confirmed on 1000000 others)")
    group.add_argument("--light-table", action="store_true",
                       help="one search per colour depth (8, 10) and n range (16, 64, 128, "
                            "255, 1000): the cost of n")


def _row_text(row):
    if "error" in row:
        return f"{row['colour_bits']:>4} {row['n_max']:>5}  {row['error']}"
    steps = ",".join(map(str, row["rsqrt_steps"])) or "-"
    return (f"{row['colour_bits']:>4} {row['n_max']:>5} {row['normal_frac']:>6} "
            f"{row['dot_frac']:>4} {row['cos_frac']:>4} {row['table_bits']:>3}/"
            f"{row['table_frac']:<3} {steps:>6} {row['lobe_internal_frac']:>4}/"
            f"{row['lobe_out_frac']:<3} {row['dsp_blocks']:>4} {row['rom_bits']:>7} "
            f"{row['confirmed_error_lsb']:>9.3f}")


_HEADER = (" bits n_max normal  dot  cos table   steps lobe     DSP ROM bits  max LSB\n"
           "                                              int/out")


def run_light(args):
    from fxshade.model.lighting_sizing import cheapest_lighting, lighting_table
    target = args.target or "ecp5"
    if args.light_table:
        if args.output:
            raise ValueError("-o writes one configuration; it does not go with --light-table")
        rows = lighting_table(max_error_lsb=args.max_error_lsb, target=target,
                              lights=args.lights, fragments=args.fragments,
                              workers=args.jobs or 1)
        if args.json:
            print(json.dumps(rows, indent=2, sort_keys=True))
            return 0
        print(f"fxshade design: the lighting unit within {args.max_error_lsb:g} LSB, "
              f"{args.lights} light(s), DSP blocks of {target}")
        print(_HEADER)
        for row in rows:
            print(_row_text(row))
        return 0
    result = cheapest_lighting(args.max_error_lsb, args.colour_bits, args.n_max, target,
                               args.lights, args.fragments)
    row = result.row()
    if args.output:
        from fxshade.sim.files import atomic_write, check_output_file
        check_output_file(args.output, "--output")
        text = json.dumps(result.config.to_dict(), indent=2, sort_keys=True) + "\n"
        atomic_write(args.output, lambda file: file.write(text))
    if args.json:
        print(json.dumps(result.to_dict(), indent=2, sort_keys=True, default=str))
        return 0
    print(_HEADER)
    print(_row_text(row))
    if args.output:
        print(f"wrote {args.output} (a lighting configuration: --config of verilog, cosim, "
              f"synth, error and eval with --design light)")
    return 0
