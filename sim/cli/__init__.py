"""The ``fxshade`` command line: one subcommand per module, each with its own ``--help``.

A subcommand module defines ``HELP`` (one line), ``add_arguments(parser)`` and
``run(args) -> int``. Modules are imported only when their subcommand runs or ``--help``
lists them, so that a subcommand never pays for another's imports.

Exit status and errors: 0 on success; 2 for bad input (a ``ValueError`` or ``TypeError``,
whose message names the parameter, or an argparse error); 1 for a run that failed otherwise
(:class:`~fxshade.model.errors.FxshadeError`, a failed or missing tool, an ``OSError``, a
missing Python package), or a check that did not pass; 130 when interrupted by Ctrl-C or
SIGTERM (which is turned into ``KeyboardInterrupt``, so that temporary files are removed as
on Ctrl-C). Each error is one line ``fxshade COMMAND: error: ...`` on stderr; ``--debug``
prints the traceback instead, with the same exit status.
"""

import argparse
import contextlib
import importlib
import signal
import sys
import traceback

from fxshade.model import __version__
from fxshade.model.errors import FxshadeError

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
    "render": "fxshade.sim.cli.render",
    "explore": "fxshade.sim.cli.explore",
}


def build_parser():
    parser = argparse.ArgumentParser(
        prog="fxshade",
        description="Bit-accurate model, RTL and reports of the division-free specular lobe "
                    "((cos - 1) n/16 + 1)^16.")
    parser.add_argument("--version", action="version", version=f"fxshade {__version__}")
    parser.add_argument("--debug", action="store_true",
                        help="on an error, print the traceback instead of one line")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, module_name in COMMANDS.items():
        module = importlib.import_module(module_name)
        sub = subparsers.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(sub)
        sub.set_defaults(run=module.run)
    return parser


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt(signal.Signals(signum).name)


@contextlib.contextmanager
def _sigterm_as_interrupt():
    """SIGTERM raises KeyboardInterrupt in the main thread for the block, as Ctrl-C does."""
    try:
        previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    except ValueError:  # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _one_line(error):
    if isinstance(error, OSError) and error.strerror and error.filename is not None:
        text = f"{error.filename}: {error.strerror}"
    elif isinstance(error, ModuleNotFoundError):
        text = (f"the Python package {error.name!r} is not installed (pip install "
                f"{error.name}); it is a dependency of fxshade: reinstall fxshade")
    else:
        text = str(error) or type(error).__name__
    return " ".join(text.split())


def main(argv=None):
    """Run the ``fxshade`` command line on ``argv`` (default ``sys.argv[1:]``); returns the
    exit status (see the module documentation)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    prefix = f"fxshade {args.command}"
    try:
        with _sigterm_as_interrupt():
            return args.run(args) or 0
    except KeyboardInterrupt:
        if args.debug:
            traceback.print_exc()
        print(f"{prefix}: interrupted", file=sys.stderr)
        return 130
    except (ValueError, TypeError) as error:
        return _report(args, prefix, error, 2)
    except (FxshadeError, OSError, ModuleNotFoundError) as error:
        return _report(args, prefix, error, 1)


def _report(args, prefix, error, status):
    if args.debug:
        traceback.print_exc()
    else:
        print(f"{prefix}: error: {_one_line(error)}", file=sys.stderr)
    return status


if __name__ == "__main__":
    sys.exit(main())
