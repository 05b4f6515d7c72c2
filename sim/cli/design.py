"""``fxshade design``: the cheapest datapath that meets an error target, proven."""

import json
import os
import sys

from fxshade.model import DatapathConfig, NormKind
from fxshade.model.sizing import SizingGoal, design
from fxshade.model.targets import TARGETS
from fxshade.sim.cli.options import add_pipeline_arguments, with_pipeline
from fxshade.sim.files import atomic_write, check_not_inputs, check_output_file
from fxshade.sim.parallel import map_points
from fxshade.sim.progress import callback, progress_bar
from fxshade.sim.tools.yowasp import note_first_yosys

HELP = ("search the internal widths and rounding for the cheapest configuration within an "
        "error target, proven over every input")


def add_arguments(parser):
    parser.add_argument("--config", metavar="FILE",
                        help="take the output, cos and n formats, the squarings, the "
                             "normalization and the pipeline from this configuration (flags "
                             "override)")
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
                        help="count DSP blocks first, at the unsigned operand widths of each "
                             "family's block: " + _dsp_widths_text())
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
    parser.add_argument("--from", dest="first", type=int, default=8, metavar="F",
                        help="--table: the narrowest output, in fraction bits (default 8)")
    parser.add_argument("--to", dest="last", type=int, default=24, metavar="F",
                        help="--table: the widest output, in fraction bits (default 24; each "
                             "width takes seconds to minutes)")
    parser.add_argument("--jobs", type=int, metavar="N",
                        help="worker processes for --table (default: the machine's cores)")
    parser.add_argument("--json", action="store_true",
                        help="print the result as JSON, for scripts (cost_terms names the "
                             "entries of cost)")
    parser.add_argument("-o", "--output", metavar="CONFIG.json",
                        help="write the configuration (not with --table); missing folders "
                             "are created")
    add_pipeline_arguments(parser)
    from fxshade.sim.cli.design_light import add_light_arguments
    add_light_arguments(parser)

def _dsp_widths_text():
    """``ecp5 18x18 (MULT18X18D), ...``, from the target descriptions."""
    return ", ".join(f"{name} {t.dsp_widths[0]}x{t.dsp_widths[1]} ({t.dsp_block})"
                     for name, t in TARGETS.items())


def _quiet(message):
    """Tool messages of the synthesis runs in --table's worker processes: not shown."""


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


def _pipeline(args):
    """The pipeline of the written configuration and of --synth's candidates: --config's,
    with the pipeline flags applied (the search itself does not depend on it)."""
    base = DatapathConfig.load(args.config) if args.config else DatapathConfig()
    return with_pipeline(base, args).pipeline


def _goal(args, out_frac):
    fixed = _fixed_part(args)
    roundings = ("truncate", "nearest") if args.rounding == "both" else (args.rounding,)
    return SizingGoal(out_frac=out_frac, max_error_ulp=args.max_error_ulp,
                      roundings=roundings, n_bits=fixed["n_bits"], n_frac=fixed["n_frac"],
                      cos_frac=fixed["cos_frac"], squarings=fixed["squarings"],
                      normalization=fixed["norm"], target=args.target,
                      max_guard=args.max_guard)


def _solve(goal, synth, workdir, pipeline, bar=None):
    """The proven winner as a dict; with ``synth`` candidates, chosen by synthesized cost.

    ``bar(count)``, if given, makes the progress bar of the ``count`` synthesis runs; without
    it (in --table's workers) they run silently.
    """
    if not synth:
        return _with_cost_terms(design(goal).to_dict())
    from fxshade.sim.synthesis.choose import choose_by_synthesis
    searched = design(goal, alternatives=synth)
    folder = os.path.join(workdir, f"out{goal.out_frac}")
    if bar is None:
        choice = choose_by_synthesis(searched, goal.target, folder, progress=_quiet,
                                     pipeline=pipeline)
    else:
        with bar(1 + len(searched.alternatives)) as shown:
            choice = choose_by_synthesis(
                searched, goal.target, folder, step=callback(shown), pipeline=pipeline,
                progress=lambda message: shown.set_postfix_str(
                    " ".join(message.split()[:2])))
    row = _with_cost_terms(choice.result.to_dict())
    row["resources"] = choice.resources
    row["synthesized_candidates"] = [
        {"square_fracs": [s.fmt.frac_bits for s in result.config.squares],
         "t_frac": result.config.t.fmt.frac_bits, "resources": resources}
        for result, resources in choice.tried]
    return row, choice.result.config


#: What each entry of :func:`fxshade.model.sizing.cost` counts, in order (DSP blocks first
#: with a target).
COST_TERMS = ("multiplier input bits", "bits of the re-quantized stages (t and the "
              "squarings)", "round-to-nearest adders")


def _with_cost_terms(row):
    row["cost_terms"] = (["DSP blocks"] if row["target"] else []) + list(COST_TERMS)
    return row


def _cost_text(row):
    """``6 DSP blocks (ecp5 MULT18X18D), 155 multiplier input bits, ...``"""
    cost = list(row["cost"])
    parts = []
    if row["target"]:
        parts.append(f"{cost.pop(0)} DSP blocks ({row['target']} "
                     f"{TARGETS[row['target']].dsp_block})")
    bits, stage_bits, adders = cost
    parts += [f"{bits} multiplier input bits", f"{stage_bits} bits in the re-quantized "
              f"stages (t and the squarings)", f"{adders} round-to-nearest adders"]
    return ", ".join(parts)


_ROUNDING_WORDS = {"nearest": "rounded to nearest", "truncate": "truncated"}


def _print_summary(row):
    """The result of one search, every number said with what it is."""
    fracs = ", ".join(map(str, row["square_fracs"]))
    roundings = row["roundings"]
    over = "every input" if row.get("exhaustive", True) else "the inputs enumerated"
    print(f"output: {row['out_frac']} fraction bits, every output within "
          f"{row['max_error_ulp']:g} ulp (output LSB) of the exact function")
    print(f"proven max error: {row['proven_max_error_ulp']:.6f} ulp, measured over {over} "
          f"(the analytic bound said {row['analytic_bound_ulp']:.3f} ulp)")
    print(f"t = 1 - (1 - cos) n/16: {row['t_frac']} fraction bits, "
          f"{_ROUNDING_WORDS[roundings['t']]}")
    print(f"squarings: {fracs} fraction bits, {_ROUNDING_WORDS[roundings['squares']]}; "
          f"output {_ROUNDING_WORDS[roundings['out']]}")
    print(f"multipliers (operand bits a x b, one per multiplication of two variables): "
          f"{' '.join(row['multipliers'])}")
    print(f"cost: {_cost_text(row)}")
    print(f"search: {row['searched']} candidate configurations; {row['pruned_by_bound']} "
          f"dearer than one the analytic bound proves, {row['rejected_by_witness']} "
          f"over the target on a few witness inputs, {row['enumerated']} checked over "
          f"every input")
    if "resources" in row:
        print(f"synthesized: {_resources_text(row['resources'])}")
    for tried in row.get("synthesized_candidates", []):
        print(f"  candidate t {tried['t_frac']} fraction bits, squarings "
              f"{', '.join(map(str, tried['square_fracs']))}: "
              f"{_resources_text(tried['resources'])}")


def _resources_text(r):
    return f"{r['dsps']} DSP blocks, {r['luts']} LUTs, {r['carry']} carry cells, {r['ffs']} FFs"


def _row(point):
    goal, synth, workdir, pipeline = point
    solved = _solve(goal, synth, workdir, pipeline)
    return solved[0] if synth else solved


def _print_table(rows):
    header = ("out_frac", "proven ulp", "t", "squarings", "rounding t/sq/out", "multipliers",
              "cost", "LUT/carry/FF/DSP")
    costs = (["DSP blocks"] if rows and rows[0]["target"] else []) + list(COST_TERMS)
    legend = ["proven ulp: the largest error over every input, in output LSBs",
              "t, squarings: fraction bits of t and of each squaring",
              "rounding t/sq/out: of t, the squarings and the output (n: to nearest, "
              "t: truncated)",
              "multipliers: operand bits a x b of each multiplication of two variables",
              "cost: " + ", ".join(costs)]
    if any("resources" in row for row in rows):
        legend.append("LUT/carry/FF/DSP: LUTs, carry cells, flip-flops and DSP blocks after "
                      "synthesis")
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
    print()
    for line in legend:
        print(line)


def run(args):
    if args.design == "light":
        from fxshade.sim.cli.design_light import run_light
        return run_light(args)
    if args.table:
        if args.output:
            raise ValueError("-o writes one configuration; it does not go with --table")
        if not 1 <= args.first <= args.last <= 40:
            raise ValueError(f"--from and --to must satisfy 1 <= from <= to <= 40, "
                             f"not {args.first} and {args.last}")
        _check_synth(args)
        if args.synth:
            note_first_yosys("fxshade design")
        pipeline = _pipeline(args)
        # Widest first: a width's search takes about twice the time of the next narrower
        # one, so the workers, given the widest first, finish together.
        points = [(_goal(args, f), args.synth, args.workdir, pipeline)
                  for f in range(args.last, args.first - 1, -1)]
        with progress_bar(len(points), "fxshade design: table", unit="width") as bar:
            def step(point, row):
                bar.set_postfix_str(f"out_frac {point[0].out_frac} done", refresh=False)
                bar.update()
            rows = map_points(_row, points, args.jobs, on_result=step)[::-1]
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
    # The search reports no progress of its own: say that it runs (it takes seconds to
    # minutes, more for wide outputs).
    print(f"fxshade design: searching the widths for {out_frac} output fraction bits",
          file=sys.stderr, flush=True)
    if args.synth:
        note_first_yosys("fxshade design")
        row, config = _solve(goal, args.synth, args.workdir, _pipeline(args),
                             bar=lambda count: progress_bar(
            count, "fxshade design: Yosys runs", unit="candidate"))
    else:
        result = design(goal)
        row, config = _with_cost_terms(result.to_dict()), result.config
    config = config.replace(pipeline=_pipeline(args))
    if args.output:
        atomic_write(args.output, lambda file: file.write(config.to_json()))
    if args.json:
        print(json.dumps(row, indent=2, sort_keys=True))
    else:
        _print_summary(row)
        if args.output:
            print(f"wrote {args.output}")
    return 0


def _check_synth(args):
    if args.synth < 0:
        raise ValueError(f"--synth must be >= 0, not {args.synth}")
    if args.synth and args.target is None:
        raise ValueError("--synth needs --target")
