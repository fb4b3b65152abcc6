"""What the subcommands share: the problem from their options, JSON output, atomic writes."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

import numpy as np

from secplan.errors import InputError
from secplan.files import write_atomic
from secplan.verify.problem.problem import Problem, load_problem

__all__ = ["problem_from_args", "max_states_option", "print_json", "write_atomic"]


PRISM_SUFFIXES = (".prism", ".smg")


def problem_from_args(args: argparse.Namespace, backend: str = "own") -> Problem:
    """:func:`secplan.verify.problem.problem.load_problem` on a subcommand's MODEL, ``--ids``,
    ``--controller``, ``--formula`` and ``--automaton`` (the options a subcommand lacks are None).

    A PRISM-games model has no formula of its own; a subcommand without ``--automaton`` says
    so naming only ``--formula`` (the library's message offers both)."""
    if (not hasattr(args, "automaton") and getattr(args, "formula", None) is None
            and str(args.model).endswith(PRISM_SUFFIXES)):
        raise InputError(f"{args.model}: a PRISM-games model has no objective formula; give one with --formula")
    return load_problem(args.model, ids=getattr(args, "ids", "paper"), controller=getattr(args, "controller", None),
                        formula=getattr(args, "formula", None), automaton=getattr(args, "automaton", None),
                        backend=backend, max_states=max_states_option(args))


def max_states_option(args: argparse.Namespace) -> int | None:
    """``--max-states`` (None: the default limit), checked to be a positive integer."""
    n = getattr(args, "max_states", None)
    if n is not None and not 1 <= n <= 2**63 - 1:
        raise InputError(f"--max-states {n if abs(n) < 10**30 else str(n)[:12] + '...'}: "
                         "must be an integer from 1 to 2^63-1")
    return n


def print_json(obj: Any) -> None:
    json.dump(obj, sys.stdout, indent=2, default=_json_default)
    sys.stdout.write("\n")


def _json_default(o: Any) -> Any:
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")
