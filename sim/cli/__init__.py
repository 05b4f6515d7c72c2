"""The ``fxshade`` command line: one subcommand per module, each with its own ``--help``.

A subcommand module defines ``HELP`` (one line), ``add_arguments(parser)`` and
``run(args) -> int``. Modules are imported only when their subcommand runs or ``--help``
lists them, so that a subcommand never pays for another's imports.
"""

import argparse
import importlib
import sys

__all__ = ["main", "COMMANDS"]


#: Subcommand name -> module that implements it.
COMMANDS = {
    "eval": "fxshade.sim.cli.eval",
    "vectors": "fxshade.sim.cli.vectors",
    "bench": "fxshade.sim.cli.bench",
    "error": "fxshade.sim.cli.error",
    "verilog": "fxshade.sim.cli.verilog",
    "cosim": "fxshade.sim.cli.cosim",
    "synth": "fxshade.sim.cli.synth",
    "compare": "fxshade.sim.cli.compare",
    "energy": "fxshade.sim.cli.energy",
    "report": "fxshade.sim.cli.report",
    "design": "fxshade.sim.cli.design",
}


def build_parser():
    parser = argparse.ArgumentParser(
        prog="fxshade",
        description="Bit-accurate model, RTL and reports of the division-free specular lobe "
                    "((cos - 1) n/16 + 1)^16.")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, module_name in COMMANDS.items():
        module = importlib.import_module(module_name)
        sub = subparsers.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(sub)
        sub.set_defaults(run=module.run)
    return parser


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.run(args) or 0
    except (ValueError, TypeError, OSError) as error:
        print(f"fxshade {args.command}: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
