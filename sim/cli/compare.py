"""``fxshade compare``: every design side by side at matched output formats
(:mod:`fxshade.sim.synthesis.compare` is the engine; this module parses and prints)."""


import math
import os
import sys
from pathlib import Path


from fxshade.model.targets import TARGETS

from fxshade.sim.cli.options import add_config_arguments, check_frequency, config_from_args
from fxshade.sim.files import check_not_inputs, check_output_folder
from fxshade.sim.progress import progress_bar
from fxshade.sim.synthesis.compare import (OUTPUT_FILES, compute_ratios, division_check,
                                           division_verdict, error_metrics, error_sampling,
                                           logic_note, write_outputs)
from fxshade.sim.synthesis.designs import DESIGNS, build_design
from fxshade.sim.synthesis.synth import (SynthError, WASM_NOTE, default_device, synthesize)
from fxshade.sim.tools.yowasp import note_first_yosys

HELP = "compare the lobe unit with Lyon g=8/32, Schlick and exact pow: error, cost and Fmax"

def add_arguments(parser):
    add_config_arguments(parser, pipeline=True)
    parser.add_argument("-o", "--output", metavar="DIR", required=True,
                        help="folder for compare.{csv,json,md,png} and the tools' work folders "
                             "(missing folders are created)")
    parser.add_argument("--target", choices=tuple(TARGETS), default="ecp5",
                        help="FPGA family (default ecp5)")
    parser.add_argument("--device", help="device (default: the target's, LFE5U-25F on ecp5)")
    parser.add_argument("--package", help="nextpnr package")
    parser.add_argument("--speed", help="ECP5 speed grade (default 6)")
    parser.add_argument("--fallback-device", default="85k", metavar="DEV",
                        help="ecp5: place designs with more DSP blocks than the device has on "
                             "this one instead (default 85k; 'none' to skip them)")
    parser.add_argument("--designs", nargs="+", choices=DESIGNS, default=list(DESIGNS),
                        metavar="NAME", help=f"a subset of {', '.join(DESIGNS)}")
    parser.add_argument("--no-synth", action="store_true",
                        help="errors and division checks only, no Yosys/nextpnr cost")
    parser.add_argument("--freq", type=float, metavar="MHZ", help="nextpnr target frequency")


def _progress(message):
    print(f"fxshade compare: {message}", file=sys.stderr, flush=True)


def _compare_designs(args, config, device, fallback, output, bar, steps):
    """The rows of every design, each step shown on ``bar``: which design, which step and
    which tool runs."""
    state = {"step": ""}

    def stage(name, what):
        state["step"] = f"{name}: {what}"
        bar.set_postfix_str(state["step"])

    def tool(message):
        words = message.split()
        ran = words[1] if len(words) > 1 and words[0] == "running" else message
        bar.set_postfix_str(f"{state['step']} ({ran})")

    def say(message):
        bar.write(f"fxshade compare: {message}")
    rows = []
    for name in args.designs:
        if name == "pow" and config.n.frac_bits:
            say("pow skipped: square and multiply needs an integer n")
            bar.update(steps)
            continue
        dsp = "generic" if name == "multiplier" else config.pipeline.multiplier
        notes = []
        stage(name, "Verilog export (Yosys)")
        try:
            design = build_design(name, config, dsp=dsp)
        except ValueError as error:
            if dsp == "generic":
                raise
            notes.append(f"{error}; built with generic multipliers")
            say(f"{name}: {notes[-1]}")
            design = build_design(name, config)
            dsp = "generic"
        row = {"design": name, "description": design.description, "multipliers": dsp,
               "latency_cycles": design.latency_cycles, "notes": notes,
               "larger_device": False}
        if hasattr(design.config, "quotient_bits"):
            row["quotient_bits"] = design.config.quotient_bits
        bar.update()
        stage(name, "error and netlist check")
        metrics = error_metrics(design)
        if metrics:
            row.update(metrics)
        row.update(division_check(design, output / name / "netlist", tool))
        row["division_ok"] = division_verdict(row)
        bar.update()
        if not args.no_synth:
            stage(name, "synthesis")
            try:
                result = synthesize(design.verilog, design.top, device, output / name,
                                    latency_cycles=design.latency_cycles, freq_mhz=args.freq,
                                    progress=tool)
                if result.fmax_mhz is None and fallback is not None and \
                        result.dsps > (device.dsp_capacity or math.inf):
                    row["notes"].append(f"{result.dsps} DSPs exceed {device.describe()}: "
                                        f"placed on {fallback.describe()}")
                    row["larger_device"] = True
                    result = synthesize(design.verilog, design.top, fallback,
                                        output / name / "fallback",
                                        latency_cycles=design.latency_cycles,
                                        freq_mhz=args.freq, progress=tool)
                row.update({key: getattr(result, key) for key in
                            ("device", "luts", "carry", "logic", "ffs", "dsps", "fmax_mhz")})
                row["logic_plus_ffs"] = result.logic + result.ffs
                row["notes"] += result.notes
            except SynthError as error:
                row["notes"].append(f"synthesis failed: {error}")
            bar.update()
        rows.append(row)
        say(f"{name}: done")
    return rows


def run(args):
    config = config_from_args(args)
    if config.normalization.enabled:
        raise ValueError("compare measures the lobe against Blinn's cos^n: use --norm none")
    output = Path(args.output)
    check_frequency(args.freq)
    # Before minutes of synthesis: the folder can be made, and no input is overwritten.
    check_output_folder(output, "--output")
    check_not_inputs([("--output", output / name) for name in OUTPUT_FILES],
                     [("--config", args.config)])
    config_path = args.config and os.path.realpath(args.config)
    for name in args.designs:
        work = os.path.realpath(output / name)
        if config_path and os.path.commonpath([config_path, work]) == work:
            raise ValueError(f"--output: the work folder {str(output / name)!r} of {name} "
                             f"holds the input file {args.config!r} of --config; choose "
                             f"another --output")
    device = default_device(args.target, args.device, args.package, args.speed)
    fallback = None
    if args.target == "ecp5" and args.fallback_device != "none":
        fallback = default_device("ecp5", args.fallback_device, None, device.speed)
    _progress(f"{len(args.designs)} designs on {device.describe()}; {WASM_NOTE}")
    note_first_yosys("fxshade compare")
    steps = 2 if args.no_synth else 3  # export, netlist check, synthesis
    with progress_bar(len(args.designs) * steps, "fxshade compare", unit="step") as bar:
        rows = _compare_designs(args, config, device, fallback, output, bar, steps)
    ratios = compute_ratios(rows)
    cos, n = error_sampling(config.cos, config.n)
    meta = {"device": device.describe(), "config": config.to_dict(),
            "config_summary": config.summary(),
            "error_sampling": f"{len(cos)} cos codes in [0, 1] x {len(n)} n codes",
            "dsp_mapping": config.pipeline.multiplier,
            "logic_note": logic_note(TARGETS[args.target])}
    write_outputs(rows, ratios, meta, output)
    print((output / "compare.md").read_text(encoding="utf-8"))
    failed = [row["design"] for row in rows if row.get("division_ok") is False]
    if failed:
        print(f"fxshade compare: division check failed for {', '.join(failed)}",
              file=sys.stderr)
        return 1
    return 0
