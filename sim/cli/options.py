"""Command-line options that describe a datapath configuration, shared by every subcommand.

``--config FILE`` loads a JSON configuration; the width flags then override its fields. With
no ``--config``, the flags modify the default configuration.
"""

from fxshade.model.targets import MULTIPLIER_MAPPINGS
from fxshade.model import (DatapathConfig, FixedFormat, Normalization, NormKind, Pipeline,
                           Rounding, Stage)
from fxshade.model.fixed import MAX_CODE_BITS

__all__ = ["add_config_arguments", "add_pipeline_arguments", "config_from_args",
           "load_config_file", "base_unit_from_args", "unit_from_args", "PIPELINE_FLAGS",
           "check_frequency", "with_pipeline"]


def add_config_arguments(parser, *, pipeline=False):
    """The configuration flags; with ``pipeline``, also the flags of the RTL's pipeline (for
    the commands that build hardware: verilog, cosim, synth, compare, design)."""
    group = parser.add_argument_group("configuration (flags override --config)")
    group.add_argument("--config", metavar="FILE",
                       help="JSON configuration file, or the sidecar JSON of `fxshade verilog` "
                            "(its config)")
    group.add_argument("--cos-frac", type=int, metavar="F",
                       help="fraction bits of the signed cos input (default 16)")
    group.add_argument("--n-bits", type=int, metavar="B", help="word bits of n (default 10)")
    group.add_argument("--n-frac", type=int, metavar="F",
                       help="fraction bits of n (default 0: integer n)")
    group.add_argument("--t-frac", type=int, metavar="F",
                       help="fraction bits of t (default: exact)")
    group.add_argument("--internal-frac", type=int, metavar="F",
                       help="fraction bits of every squaring (default 22)")
    group.add_argument("--rounding", choices=[r.value for r in Rounding],
                       help="rounding of t and of every squaring (default nearest)")
    group.add_argument("--out-frac", type=int, metavar="F",
                       help="fraction bits of the output (default 16)")
    group.add_argument("--out-rounding", choices=[r.value for r in Rounding],
                       help="rounding of the output (default: as --rounding)")
    group.add_argument("--squarings", type=int, metavar="K",
                       help="number of squarings k, exponent g = 2**k (default 4)")
    group.add_argument("--norm", choices=[kind.value for kind in NormKind],
                       help="normalization (n + A)/B (default none)")
    group.add_argument("--norm-a", type=float, metavar="A", help="A of --norm custom")
    group.add_argument("--norm-b", type=float, metavar="B", help="B of --norm custom")
    group.add_argument("--recip-frac", type=int, metavar="F",
                       help="fraction bits of the constant 1/B (default 32)")
    group.add_argument("--n-const", type=int, metavar="CODE",
                       help="fix n to this code at elaboration")


    if pipeline:
        add_pipeline_arguments(parser)


def add_pipeline_arguments(parser):
    group = parser.add_argument_group("pipelining (override the configuration's pipeline)")
    group.add_argument("--registers", choices=["single", "every"],
                       help="single: one output register; every: also a register after the "
                            "clamp of t to [0, 1] and after every multiplication (default "
                            "every)")
    group.add_argument("--mul-input-regs", type=int, metavar="R",
                       help="extra registers before each multiplication (0 to 4; default 0)")
    group.add_argument("--mul-output-regs", type=int, metavar="R",
                       help="extra registers after each multiplication (0 to 4; default 0)")
    group.add_argument("--multiplier", choices=list(MULTIPLIER_MAPPINGS),
                       help="multiplications of two variables as inferred a * b (generic, "
                            "default); as ECP5 MULT18X18D blocks with their registers, each "
                            "square on one block and fabric rows (ecp5); or as generic with "
                            "each square one inferred product of the block's width and fabric "
                            "rows (ice40: 16x16, xilinx: 17x17); "
                            "the baselines' multiplications too")
    group.add_argument("--split-adders", action="store_const", const=True,
                       help="register columns before the output rounding and the clamp of t "
                            "(two cycles more; with --multiplier ecp5 also the last adder of "
                            "each DSP adder tree in two halves, one cycle more each)")
    group.add_argument("--registered-stall", action="store_const", const=True,
                       help="clock enables and input ready from a flip-flop, with a one-entry "
                            "skid buffer at the output, instead of the combinational global "
                            "stall (same latency and throughput; the baselines' too)")
    group.add_argument("--free-running", action="store_const", const=True,
                       help="no clock enable: the pipeline moves every clock into an output "
                            "FIFO, and input ready comes from credits (three cycles more, same "
                            "throughput; the lobe and the lighting unit)")


PIPELINE_FLAGS = ("registers", "mul_input_regs", "mul_output_regs", "multiplier", "split_adders",
                  "registered_stall", "free_running")


def load_config_file(path):
    """The JSON file ``path`` as ``(config dict, sidecar or None)``: a configuration, or a
    sidecar of ``fxshade verilog``, whose ``config`` field is the configuration."""
    import json
    try:
        with open(path, encoding="utf-8") as file:
            data = json.load(file)
    except OSError as error:
        raise ValueError(f"--config: cannot read {path!r} ({error.strerror})") from None
    except json.JSONDecodeError as error:
        raise ValueError(f"--config: {path!r} is not JSON ({error})") from None
    if isinstance(data, dict) and "config" in data and "top" in data:
        return data["config"], data
    return data, None


def base_unit_from_args(args):
    """The unit of a sidecar given to ``--config``, or None for a plain configuration."""
    if not getattr(args, "config", None):
        return None
    _, sidecar = load_config_file(args.config)
    if sidecar is None:
        return None
    from fxshade.hdl.units import unit_from_sidecar
    return unit_from_sidecar(sidecar)


def _base_config(args):
    if not args.config:
        return DatapathConfig()
    data, sidecar = load_config_file(args.config)
    if sidecar is not None and sidecar.get("kind", "lobe") != "lobe":
        raise ValueError(f"--config: {args.config!r} is the sidecar of a "
                         f"{sidecar['kind']} unit; this command takes a lobe configuration")
    try:
        return DatapathConfig.from_dict(data)
    except (TypeError, KeyError) as error:
        raise ValueError(f"--config: {args.config!r}: {error}") from None


def with_pipeline(config, args):
    """``config`` with the pipeline flags of ``args`` applied."""
    changes = {name: getattr(args, name) for name in PIPELINE_FLAGS
               if getattr(args, name, None) is not None}
    for name in ("mul_input_regs", "mul_output_regs"):
        if name in changes:
            _check_range(f"--{name.replace('_', '-')}", changes[name], 0, 4)
    if not changes:
        return config
    return config.replace(pipeline=Pipeline(**{**config.pipeline.to_dict(), **changes}))


def unit_from_args(args):
    """The unit a hardware command acts on: ``--design`` at the configuration's formats, else
    the unit of a sidecar given to ``--config`` (its kind and configuration, the flags
    applied to a lobe's), else the lobe of the configuration."""
    from fxshade.hdl.lighting_units import LIGHTING_DESIGNS
    from fxshade.hdl.units import Lobe, design_unit
    from fxshade.sim.cli.lighting_options import lighting_unit_from_args
    design = getattr(args, "design", None)
    base = base_unit_from_args(args)
    if design in LIGHTING_DESIGNS or (design is None and base is not None and
                                      base.kind in LIGHTING_DESIGNS):
        design = design or base.kind
        if base is not None and base.kind != design:
            raise ValueError(f"--design {design} contradicts --config, the sidecar of a "
                             f"{base.kind} unit")
        return lighting_unit_from_args(args, design)
    if base is not None and base.kind != "lobe":
        if design is not None and design != base.kind:
            raise ValueError(f"--design {design} contradicts --config, the sidecar of a "
                             f"{base.kind} unit")
        given = [name for name in (*_WIDTH_FLAGS, *PIPELINE_FLAGS)
                 if getattr(args, name, None) is not None]
        if given:
            raise ValueError(f"--config is the sidecar of a {base.kind} unit: its formats are "
                             f"fixed, so --{given[0].replace('_', '-')} does not apply")
        return base
    config = config_from_args(args)
    if design is None:
        return Lobe(config)
    return design_unit(design, config)


_WIDTH_FLAGS = ("cos_frac", "n_bits", "n_frac", "t_frac", "internal_frac", "rounding",
                "out_frac", "out_rounding", "squarings", "norm", "norm_a", "norm_b",
                "recip_frac", "n_const")


def _stage(stage, frac=None, rounding=None):
    """``stage`` with new fraction bits (its integer bits kept) and/or rounding."""
    fmt = stage.fmt
    if frac is not None:
        fmt = FixedFormat(fmt.signed, fmt.word_bits - fmt.frac_bits + frac, frac)
    return Stage(fmt, stage.rounding if rounding is None else rounding)


def _check_range(flag, value, low, high):
    if not low <= value <= high:
        raise ValueError(f"{flag} must lie in [{low}, {high}], not {value}")


def check_frequency(freq_mhz, flag="--freq"):
    """Refuse a target frequency that is not a finite number of MHz in (0, 10000]."""
    if freq_mhz is not None and not 0 < freq_mhz <= 10000:
        raise ValueError(f"{flag} must be a frequency in MHz in (0, 10000], not {freq_mhz:g}")


def check_jobs(jobs, flag="--jobs"):
    """Refuse a number of worker processes below 1 (None, the default, passes)."""
    if jobs is not None and jobs < 1:
        raise ValueError(f"{flag} must be an int >= 1, not {jobs}")


def config_from_args(args):
    """The configuration that ``--config`` and the width flags describe.

    Each flag changes only what it names in the loaded (or default) configuration; the other
    stages keep their own widths and roundings. A t that was exact stays exact when the cos
    or n fraction bits or the squarings change, and the output grows integer bits when the
    normalization needs them.
    """
    base = with_pipeline(_base_config(args), args)
    given = {name: getattr(args, name) for name in _WIDTH_FLAGS
             if getattr(args, name, None) is not None}
    if not given:
        return base
    norm_kind = given.get("norm", base.normalization.kind.value)
    if ("norm_a" in given or "norm_b" in given) and norm_kind != "custom":
        raise ValueError("--norm-a and --norm-b go with --norm custom")
    if norm_kind == "custom" and base.normalization.kind.value != "custom":
        missing = [flag for flag, name in (("--norm-a", "norm_a"), ("--norm-b", "norm_b"))
                   if name not in given]
        if missing:
            raise ValueError(f"--norm custom needs {' and '.join(missing)}: the "
                             f"normalization (n + A)/B has no default A or B")
    t_was_exact = base.t.fmt.frac_bits == base.t_full_format.frac_bits
    changes = {}
    cos, n = base.cos, base.n
    if "cos_frac" in given:
        _check_range("--cos-frac", given["cos_frac"], 1, 60 - cos.int_bits - int(cos.signed))
        cos = FixedFormat(cos.signed, cos.word_bits - cos.frac_bits + given["cos_frac"],
                          given["cos_frac"])
    if "n_bits" in given or "n_frac" in given:
        n_bits = given.get("n_bits", n.word_bits)
        _check_range("--n-bits", n_bits, 1, 61)
        n_frac = given.get("n_frac", min(n.frac_bits, n_bits))
        _check_range("--n-frac", n_frac, 0, n_bits)
        n = FixedFormat(False, n_bits, n_frac)
    changes.update(cos=cos, n=n)
    squares = list(base.squares)
    if "squarings" in given:
        _check_range("--squarings", given["squarings"], 1, 6)
        squares = (squares + [squares[-1]] * 6)[:given["squarings"]]
    rounding = given.get("rounding")
    if "internal_frac" in given:
        _check_range("--internal-frac", given["internal_frac"], 1, 512)
    squares = [_stage(stage, given.get("internal_frac"), rounding) for stage in squares]
    t_frac = given.get("t_frac")
    if t_frac is None and t_was_exact:
        k = len(squares)
        t_frac = cos.frac_bits + n.frac_bits + k
    if t_frac is not None:
        _check_range("--t-frac", t_frac, 1, 512)
    changes.update(t=_stage(base.t, t_frac, rounding), squares=tuple(squares))
    out = _stage(base.out, given.get("out_frac"), given.get("out_rounding", rounding))
    if "norm" in given or "norm_a" in given or "norm_b" in given or "recip_frac" in given:
        changes["normalization"] = Normalization(
            norm_kind,
            a=given.get("norm_a", base.normalization.a) if norm_kind == "custom" else None,
            b=given.get("norm_b", base.normalization.b) if norm_kind == "custom" else None,
            recip_frac_bits=given.get("recip_frac", base.normalization.recip_frac_bits))
    if "n_const" in given:
        changes["n_const"] = given["n_const"]
    # The output's word first as wide as allowed, then as narrow as its largest value needs
    # (never narrower than it was).
    wide = base.replace(**changes, out=Stage(
        FixedFormat(False, MAX_CODE_BITS - 1, out.fmt.frac_bits), out.rounding))
    needed = max(wide.max_out_code.bit_length(), out.fmt.frac_bits + 1, out.fmt.word_bits
                 if "out_frac" not in given else 0)
    return wide.replace(out=Stage(FixedFormat(False, needed, out.fmt.frac_bits), out.rounding))
