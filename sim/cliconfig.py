"""Command-line options that describe a datapath configuration, shared by every subcommand.

``--config FILE`` loads a JSON configuration; the width flags then override its fields. With
no ``--config``, the flags modify the default configuration.
"""

from fxshade.model import DatapathConfig, NormKind, Rounding

__all__ = ["add_config_arguments", "config_from_args"]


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


def _summary(config):
    """The few numbers of ``config`` that :meth:`DatapathConfig.from_widths` takes."""
    squares = config.squares
    norm = config.normalization
    return {
        "cos_frac": config.cos.frac_bits,
        "n_bits": config.n.word_bits,
        "n_frac": config.n.frac_bits,
        "t_frac": config.t.fmt.frac_bits,
        "internal_frac": squares[0].fmt.frac_bits,
        "rounding": squares[0].rounding.value,
        "out_frac": config.out.fmt.frac_bits,
        "out_rounding": config.out.rounding.value,
        "squarings": len(squares),
        "normalization": norm.kind.value,
        "norm_a": norm.a if norm.kind.value == "custom" else None,
        "norm_b": norm.b if norm.kind.value == "custom" else None,
        "recip_frac_bits": norm.recip_frac_bits,
        "n_const": config.n_const,
    }


def config_from_args(args):
    """The configuration that ``--config`` and the width flags describe."""
    base = DatapathConfig.load(args.config) if args.config else DatapathConfig()
    given = {name: getattr(args, name) for name in _WIDTH_FLAGS
             if getattr(args, name, None) is not None}
    if not given:
        return base
    widths = _summary(base)
    renames = {"norm": "normalization", "recip_frac": "recip_frac_bits"}
    for name, value in given.items():
        widths[renames.get(name, name)] = value
    if "t_frac" not in given and ("cos_frac" in given or "n_frac" in given
                                  or "squarings" in given):
        widths["t_frac"] = None
    if "rounding" in given and "out_rounding" not in given:
        widths["out_rounding"] = None
    if widths["normalization"] != "custom":
        widths["norm_a"] = widths["norm_b"] = None
    return DatapathConfig.from_widths(**widths, pipeline=base.pipeline)
