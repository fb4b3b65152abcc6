"""The ``secplan`` command line (docs/cli.md).

Each subcommand lives in ``reports/commands/<name>.py`` as ``run(args) -> int``. Exit codes:
0 success, 2 bad input (a message on stderr), 1 a failure or a bug (one line on stderr, the
traceback in a file), 130 interrupted; :func:`main` says which exceptions are which.
"""

from __future__ import annotations

import argparse
import importlib
import os
import shlex
import sys
import tempfile
import time
import traceback
from collections.abc import Sequence

from secplan import __version__
from secplan.errors import InputError, MissingDependency, SecplanError
from secplan.files import write_atomic

__all__ = ["main", "build_parser", "COMMANDS"]

COMMANDS: dict[str, str] = {
    "show": "summarise a model; for grids, draw its cells and labels",
    "translate": "translate an LTL formula to a deterministic Rabin automaton",
    "solve": "solve the product game exactly",
    "learn": "learn controller and attacker strategies with minimax-Q",
    "evaluate": "certified worst-case value of a controller strategy or policy",
    "reproduce": "the paper's case study end to end: solve, learn, evaluate, report",
    "sweep": "a study of many learning runs (models, presets, options, seeds) on Dask",
    "ids-analysis": "false-alarm rate of a window IDS without attacker",
}
"""Subcommand -> its one-line help; ``reports/commands/<name>.py`` (dashes as underscores) adds
its arguments (``add_arguments(parser)``) and runs it (``run(args)``)."""


class _CommandParser(argparse.ArgumentParser):
    """The parser of one subcommand; its module adds the arguments the first time the
    subcommand is parsed or its help is shown, so that a command imports only its own module
    (``secplan translate`` does not load the learner or Dask)."""

    command = ""

    def build(self) -> argparse.ArgumentParser:
        """Add the subcommand's arguments (once) and return the parser."""
        if self.command:
            name, self.command = self.command, ""
            importlib.import_module(f"secplan.reports.commands.{name.replace('-', '_')}").add_arguments(self)
        return self

    def parse_known_args(self, args=None, namespace=None):
        self.build()
        return super().parse_known_args(args, namespace)

    def format_usage(self) -> str:
        self.build()
        return super().format_usage()

    def format_help(self) -> str:
        self.build()
        return super().format_help()


def build_parser() -> argparse.ArgumentParser:
    """The ``secplan`` parser: one subparser per entry of ``COMMANDS`` (built when used, see
    ``_CommandParser``); ``--help`` shows the defaults."""
    parser = argparse.ArgumentParser(prog="secplan", description="Security-aware planning against stealthy actuation attacks.")
    parser.add_argument("--version", action="version", version=f"secplan {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=_CommandParser)
    for name, help in COMMANDS.items():
        sub.add_parser(name, help=help).command = name
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one subcommand; the exit code is 0, 2 for bad input, 1 for a failure, 130 if interrupted.

    Bad input is an :class:`~secplan.errors.InputError` (a user's model, formula, file, option),
    an :class:`OSError` (a missing or unreadable file) or a missing optional dependency
    (:class:`~secplan.errors.MissingDependency`): its message, no traceback. Anything else is a
    failure: a :class:`~secplan.errors.SecplanError` reported on purpose (a result that did not
    converge), or a bug (a plain ``ValueError`` from numpy included). A failure prints one line
    on stderr, its type, the first line of its message and the path of a file in the temporary
    folder that holds the traceback (``secplan-error-TIMESTAMP-PID.txt``; printed instead when
    the file cannot be written). ``--debug`` or ``SECPLAN_DEBUG=1`` prints the traceback in
    every case, and then writes no file.
    """
    parser = build_parser()
    parser.add_argument("--debug", action="store_true",
                        help="print the traceback of every error, bad input included (or set SECPLAN_DEBUG=1)")
    args = parser.parse_args(argv)
    debug = args.debug or os.environ.get("SECPLAN_DEBUG", "") not in ("", "0")
    name = args.command.replace("-", "_")
    try:
        module = importlib.import_module(f"secplan.reports.commands.{name}")
        return int(module.run(args) or 0)
    except (InputError, MissingDependency, OSError) as exc:
        if debug:
            traceback.print_exc()
        print(f"secplan {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"secplan {args.command}: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:
        if isinstance(exc, SecplanError):  # StatusError
            what = "failed (not a bug: a result that did not converge or is not certified)"
        else:
            what = "internal error (a bug)"
        lines = str(exc).strip().splitlines()
        said = f"{type(exc).__name__}: {lines[0]}" if lines else type(exc).__name__
        if debug:
            traceback.print_exc()
            where = "the traceback is above"
        else:
            where = _save_traceback(sys.argv[1:] if argv is None else list(argv))
        print(f"secplan {args.command}: {what}: {said}; {where}", file=sys.stderr)
        return 1


def _save_traceback(argv: list[str]) -> str:
    """Write the traceback being handled, after the command line and the versions, to a new file
    in the temporary folder; return where it is, for the error line (if the file cannot be
    written: print the traceback and say so)."""
    stamp = time.strftime("%Y%m%d-%H%M%S")
    path = os.path.join(tempfile.gettempdir(), f"secplan-error-{stamp}-{os.getpid()}.txt")
    tb = traceback.format_exc()
    try:
        write_atomic(path, f"secplan {shlex.join(argv)}\n"
                           f"secplan {__version__}, Python {sys.version.split()[0]}\n\n{tb}")
    except OSError as exc:
        sys.stderr.write(tb)
        return f"the traceback is above (it could not be written to {path}: {exc.strerror or exc})"
    return f"traceback in {path} (rerun with --debug to print it)"


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
