"""``fxshade design``: the cheapest datapath that meets an error target, proven."""

import json
import os

from fxshade.model import DatapathConfig, NormKind
from fxshade.model.sizing import SizingGoal, design
from fxshade.model.targets import TARGETS
from fxshade.sim.files import atomic_write, check_not_inputs, check_output_file
from fxshade.sim.parallel import map_points

HELP = ("search the internal widths and rounding for the cheapest configuration within an "
        "error target, proven over every input")


def add_arguments(parser):
    parser.add_argument("--config", metavar="FILE",
                        help="take the output, cos and n formats, the squarings and the "
                             "normalization from this configuration (flags override)")
    parser.add_argument("--out-frac", type=int, metavar="F",
                        help="fraction bits of the output (required unless --table or "
                             "--config)")
    parser.add_argument("--max-error-ulp", type=float, default=1.0, metavar="E",
                        help="every output strictly within E ulp of the exact function "
                             "(default 1: faithful)")
    parser.add_argument("--rounding", choices=["truncate", "nearest", "both"], default="both",
                        help="rounding modes the stages may use (default both)")
    parser.add_argument("--n-bits", type=int, metavar="B", help="word bits of n (default 10)")
    parser.add_argument("--n-frac", type=int, metavar="F", help="fraction bits of n (default 0)")
    parser.add_argument("--cos-frac", type=int, metavar="C",
                        help="fraction bits of cos (default: as --out-frac)")
    parser.add_argument("--squarings", type=int, metavar="K", help="squarings (default 4)")
    parser.add_argument("--norm", choices=[k.value for k in NormKind if k is not NormKind.CUSTOM],
                        help="normalization (n + A)/B (default none)")
    parser.add_argument("--target", choices=tuple(TARGETS),
                        help="count DSP blocks first (18x18, 16x16 or 25x18 multipliers)")
    parser.add_argument("--synth", type=int, default=0, metavar="K",
                        help="with --target: synthesize the K cheapest proven candidates with "
                             "Yosys and keep the one with the fewest DSPs, then LUTs + FFs "
                             "(default 0: the modelled cost decides)")
    parser.add_argument("--workdir", default="fxshade-design",
                        help="folder for the synthesis runs of --synth (default "
                             "./fxshade-design)")
    parser.add_argument("--max-guard", type=int, default=10, metavar="G",
                        help="squarings keep at most F + G fraction bits (default 10)")
    parser.add_argument("--table", action="store_true",
                        help="print the cheapest configuration for every output width from "
                             "--from to --to")
    parser.add_argument("--from", dest="first", type=int, default=8, metavar="F")
    parser.add_argument("--to", dest="last", type=int, default=24, metavar="F")
    parser.add_argument("--jobs", type=int, metavar="N",
                        help="worker processes for --table (default: the machine's cores)")
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.add_argument("-o", "--output", metavar="CONFIG.json",
                        help="write the configuration (not with --table); missing folders "
                             "are created")


def _fixed_part(args):
    """The datapath's given part: flags, else ``--config``, else the defaults."""
    fixed = {"out_frac": None, "n_bits": 10, "n_frac": 0, "cos_frac": None, "squarings": 4,
             "norm": "none"}
    if args.config:
        config = DatapathConfig.load(args.config)
        if config.normalization.kind is NormKind.CUSTOM:
            raise ValueError("design supports the normalizations none, seed, blinn and "
                             "corrected; the configuration has a custom one")
        if not config.cos.signed:
            raise ValueError("design sizes signed cos inputs; the configuration's is unsigned")
        fixed.update(out_frac=config.out.fmt.frac_bits, n_bits=config.n.word_bits,
                     n_frac=config.n.frac_bits, cos_frac=config.cos.frac_bits,
                     squarings=config.squarings, norm=config.normalization.kind.value)
    for name in fixed:
        if getattr(args, name) is not None:
            fixed[name] = getattr(args, name)
    return fixed


def _goal(args, out_frac):
    fixed = _fixed_part(args)
    roundings = ("truncate", "nearest") if args.rounding == "both" else (args.rounding,)
    return SizingGoal(out_frac=out_frac, max_error_ulp=args.max_error_ulp,
                      roundings=roundings, n_bits=fixed["n_bits"], n_frac=fixed["n_frac"],
                      cos_frac=fixed["cos_frac"], squarings=fixed["squarings"],
                      normalization=fixed["norm"], target=args.target,
                      max_guard=args.max_guard)


def _solve(goal, synth, workdir):
    """The proven winner as a dict; with ``synth`` candidates, chosen by synthesized cost."""
    if not synth:
        return design(goal).to_dict()
    from fxshade.sim.synthesis.choose import choose_by_synthesis
    choice = choose_by_synthesis(design(goal, alternatives=synth), goal.target,
                                 os.path.join(workdir, f"out{goal.out_frac}"))
    row = choice.result.to_dict()
    row["resources"] = choice.resources
    row["synthesized_candidates"] = [
        {"square_fracs": [s.fmt.frac_bits for s in result.config.squares],
         "t_frac": result.config.t.fmt.frac_bits, "resources": resources}
        for result, resources in choice.tried]
    return row, choice.result.config


def _row(point):
    goal, synth, workdir = point
    solved = _solve(goal, synth, workdir)
    return solved[0] if synth else solved


def _print_table(rows):
    header = ("out_frac", "proven ulp", "t", "squarings", "rounding t/sq/out", "multipliers",
              "cost", "LUT/carry/FF/DSP")
    lines = [header]
    for row in rows:
        roundings = row["roundings"]
        r = row.get("resources")
        lines.append((str(row["out_frac"]), f"{row['proven_max_error_ulp']:.4f}",
                      str(row["t_frac"]), ",".join(map(str, row["square_fracs"])),
                      "/".join(roundings[k][0] for k in ("t", "squares", "out")),
                      " ".join(row["multipliers"]), ",".join(map(str, row["cost"])),
                      "-" if r is None else f"{r['luts']}/{r['carry']}/{r['ffs']}/{r['dsps']}"))
    widths = [max(len(line[i]) for line in lines) for i in range(len(header))]
    for line in lines:
        print("  ".join(cell.ljust(width) for cell, width in zip(line, widths)).rstrip())


def run(args):
    if args.table:
        if args.output:
            raise ValueError("-o writes one configuration; it does not go with --table")
        if not 1 <= args.first <= args.last <= 40:
            raise ValueError(f"--from and --to must satisfy 1 <= from <= to <= 40, "
                             f"not {args.first} and {args.last}")
        _check_synth(args)
        points = [(_goal(args, f), args.synth, args.workdir)
                  for f in range(args.first, args.last + 1)]
        rows = map_points(_row, points, args.jobs)
        if args.json:
            print(json.dumps(rows, indent=2, sort_keys=True))
        else:
            _print_table(rows)
        return 0
    out_frac = _fixed_part(args)["out_frac"]
    if out_frac is None:
        raise ValueError("--out-frac is required unless --table or --config")
    _check_synth(args)
    if args.output:  # before the search, which can take minutes
        check_output_file(args.output, "--output")
        check_not_inputs([("--output", args.output)], [("--config", args.config)])
    goal = _goal(args, out_frac)
    if args.synth:
        row, config = _solve(goal, args.synth, args.workdir)
    else:
        result = design(goal)
        row, config = result.to_dict(), result.config
    if args.output:
        atomic_write(args.output, lambda file: file.write(config.to_json()))
    if args.json:
        print(json.dumps(row, indent=2, sort_keys=True))
    else:
        print(f"proven max error {row['proven_max_error_ulp']:.6f} ulp over every input "
              f"(analytic bound {row['analytic_bound_ulp']:.3f})")
        print(f"t frac {row['t_frac']}, squarings frac {row['square_fracs']}, "
              f"rounding {row['roundings']}")
        print(f"multipliers {' '.join(row['multipliers'])}, cost {row['cost']}")
        print(f"searched {row['searched']} candidates: {row['pruned_by_bound']} pruned by the "
              f"analytic bound, {row['rejected_by_witness']} rejected on witness inputs, "
              f"{row['enumerated']} enumerated")
        for tried in row.get("synthesized_candidates", []):
            r = tried["resources"]
            print(f"synthesized t {tried['t_frac']} squarings {tried['square_fracs']}: "
                  f"{r['luts']} LUTs, {r['carry']} carry, {r['ffs']} FFs, {r['dsps']} DSPs")
        if args.output:
            print(f"wrote {args.output}")
    return 0


def _check_synth(args):
    if args.synth < 0:
        raise ValueError(f"--synth must be >= 0, not {args.synth}")
    if args.synth and args.target is None:
        raise ValueError("--synth needs --target")
