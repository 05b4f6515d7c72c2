"""``fxshade synth``: synthesize a design for an FPGA and report its cost and Fmax."""

import json
import statistics
import sys
import tempfile

from fxshade.sim.cli.options import (add_config_arguments, check_frequency, check_jobs,
                                      config_from_args)
from fxshade.sim.synthesis.designs import DESIGNS, build_design
from fxshade.model.targets import TARGETS
from fxshade.sim.synthesis.synth import (WASM_NOTE, default_device, place_and_route_seeds,
                                          synthesize)
from fxshade.sim.tools.yowasp import note_first_yosys

HELP = "synthesize the lobe unit or a baseline with Yosys and nextpnr (YoWASP), out of context"


def add_arguments(parser):
    add_config_arguments(parser, pipeline=True)
    parser.add_argument("--target", choices=tuple(TARGETS), default="ecp5",
                        help="FPGA family (default ecp5)")
    from fxshade.hdl.lighting_units import LIGHTING_DESIGNS
    from fxshade.sim.cli.lighting_options import add_lighting_arguments
    parser.add_argument("--design", choices=DESIGNS + LIGHTING_DESIGNS, default="lobe",
                        help="the lobe unit (default), Lyon g = 8 or 32, Schlick, exact pow, or "
                             "a lone 18x18 multiplier; all at the configuration's formats; or "
                             "the fragment-lighting unit (light) or one of its stages (rsqrt, "
                             "dot, combine), with the lighting flags")
    add_lighting_arguments(parser)
    parser.add_argument("--device", help="ecp5: 12k, 25k (default), 45k, 85k; ice40: up5k "
                                         "(default), u4k, hx8k, ...; xilinx: xc7 (default), xcu")
    parser.add_argument("--package", help="nextpnr package (default CABGA256 on ECP5, sg48 "
                                          "on the UP5K)")
    parser.add_argument("--speed", help="ECP5 speed grade 6 (default), 7 or 8")
    parser.add_argument("--freq", type=float, metavar="MHZ",
                        help="nextpnr target frequency (default 400 on ECP5, 100 on iCE40)")
    parser.add_argument("--seed", type=int, default=1, help="nextpnr placement seed")
    parser.add_argument("--seeds", metavar="LIST",
                        help="place and route the one netlist with each of these seeds (such "
                             "as 1-8 or 1,3,5) and report each Fmax, their min, median and "
                             "max; the rest of the report is the first seed's")
    parser.add_argument("--jobs", type=int, default=1, metavar="N",
                        help="nextpnr runs at a time with --seeds (default 1)")
    parser.add_argument("--no-pnr", action="store_true", help="run Yosys only")
    parser.add_argument("--workdir", metavar="DIR",
                        help="keep the tools' files and logs here (default: a temporary one)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


def parse_seeds(text):
    """The seeds of ``--seeds``: comma-separated ints >= 1 or ranges ``A-B``, distinct."""
    seeds = []
    for part in text.split(","):
        low, dash, high = part.strip().partition("-")
        try:
            span = range(int(low), int(high) + 1) if dash else [int(low)]
        except ValueError:
            raise ValueError(f"--seeds must list ints >= 1 or ranges A-B, such as 1-8 or "
                             f"1,3,5, not {text!r}") from None
        seeds.extend(span)
    if not seeds or min(seeds) < 1 or len(set(seeds)) != len(seeds):
        raise ValueError(f"--seeds must list distinct seeds >= 1, not {text!r}")
    return seeds


def seed_summary(fmax_by_seed):
    """``{"fmax_mhz": {seed: MHz}, "min", "median", "max", "best_seed"}`` of a sweep."""
    values = list(fmax_by_seed.values())
    best = max(fmax_by_seed, key=lambda seed: (fmax_by_seed[seed], -seed))
    return {"fmax_mhz": {str(seed): fmax for seed, fmax in fmax_by_seed.items()},
            "min": min(values), "median": statistics.median(values), "max": max(values),
            "best_seed": best}


def run(args):
    check_frequency(args.freq)
    seeds = parse_seeds(args.seeds) if args.seeds is not None else None
    check_jobs(args.jobs)
    if seeds is not None and args.no_pnr:
        raise ValueError("--seeds needs place and route; drop --no-pnr")
    device = default_device(args.target, args.device, args.package, args.speed)
    if seeds is not None and not device.target.place_and_route:
        raise ValueError(f"--seeds needs place and route, which {args.target} does not run "
                         f"(Yosys only)")
    if args.freq is not None and not 1 <= args.freq <= 2000:
        raise ValueError(f"--freq must lie in [1, 2000] MHz, not {args.freq}")
    note_first_yosys("fxshade synth")
    from fxshade.hdl.lighting_units import LIGHTING_DESIGNS
    if args.design in LIGHTING_DESIGNS:
        from fxshade.sim.cli.options import unit_from_args
        from fxshade.sim.synthesis.designs import design_from_unit
        design = design_from_unit(unit_from_args(args), args.design)
    else:
        design = build_design(args.design, config_from_args(args))
    print(f"fxshade synth: {design.description} on {device.describe()}; {WASM_NOTE}",
          file=sys.stderr, flush=True)
    with tempfile.TemporaryDirectory(prefix="fxshade-synth-") as scratch:
        result = synthesize(design.verilog, design.top, device, args.workdir or scratch,
                            latency_cycles=design.latency_cycles, freq_mhz=args.freq,
                            place_and_route=not args.no_pnr,
                            seed=seeds[0] if seeds else args.seed)
        sweep = None
        if seeds is not None and result.fmax_mhz is not None:
            fmax = {seeds[0]: result.fmax_mhz}
            if len(seeds) > 1:
                fmax.update(place_and_route_seeds(result, device, seeds[1:], jobs=args.jobs))
            sweep = seed_summary(fmax)
        if args.workdir is None:
            result.workdir = None
    if args.json:
        data = result.to_dict()
        data["design"] = args.design
        data["description"] = design.description
        if sweep is not None:
            data["seeds"] = sweep
        if design.unit is not None:
            from fxshade.hdl.export import sidecar
            data["unit"] = sidecar(design.unit)
        print(json.dumps(data, indent=2, sort_keys=True))
    else:
        print(f"{design.description}")
        print(result.summary())
        if sweep is not None:
            listed = ", ".join(f"{seed}: {fmax:.1f}" for seed, fmax in sweep["fmax_mhz"].items())
            print(f"  Fmax by seed (MHz): {listed}")
            print(f"  Fmax over {len(sweep['fmax_mhz'])} seeds: min {sweep['min']:.1f}, median "
                  f"{sweep['median']:.1f}, max {sweep['max']:.1f} MHz (seed "
                  f"{sweep['best_seed']})")
    return 0
