"""Command-line options that describe a datapath configuration, shared by every subcommand.

``--config FILE`` loads a JSON configuration; the width flags then override its fields. With
no ``--config``, the flags modify the default configuration.
"""

from fxshade.model import DatapathConfig, FixedFormat, Normalization, NormKind, Rounding, Stage
from fxshade.model.fixed import MAX_CODE_BITS

__all__ = ["add_config_arguments", "config_from_args", "check_frequency"]


def add_config_arguments(parser):
    group = parser.add_argument_group("configuration (flags override --config)")
    group.add_argument("--config", metavar="FILE", help="JSON configuration file")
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


def config_from_args(args):
    """The configuration that ``--config`` and the width flags describe.

    Each flag changes only what it names in the loaded (or default) configuration; the other
    stages keep their own widths and roundings. A t that was exact stays exact when the cos
    or n fraction bits or the squarings change, and the output grows integer bits when the
    normalization needs them.
    """
    base = DatapathConfig.load(args.config) if args.config else DatapathConfig()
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
