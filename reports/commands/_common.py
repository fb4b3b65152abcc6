"""What the subcommands share: the model's options and the problem from them, JSON output,
atomic writes."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

import numpy as np

from secplan.errors import InputError
from secplan.files import write_atomic
from secplan.models.casestudies import IDS_VARIANTS
from secplan.verify.automata.translate import BACKENDS
from secplan.verify.problem.problem import BYTES_PER_PRODUCT_STATE, DEFAULT_MAX_STATES, Problem, load_problem

__all__ = ["MODEL_HELP", "add_model", "add_ids", "add_controller", "add_backend", "add_objective", "add_max_states", "add_output",
           "problem_from_args", "ids_option", "max_states_option", "verbosity", "print_json", "write_atomic"]

MODEL_HELP = (
    "a case-study name (surveillance, sequence), a grid spec file (.toml) "
    "or a PRISM-games file (.prism, .smg)"
)


def add_model(p: argparse.ArgumentParser, ids: bool = True) -> None:
    """MODEL, ``--ids`` (unless ``ids`` is false) and ``--controller``: what
    :func:`problem_from_args` reads."""
    p.add_argument("model", metavar="MODEL", help=MODEL_HELP)
    if ids:
        add_ids(p)
    add_controller(p)


def add_ids(p: argparse.ArgumentParser) -> None:
    p.add_argument("--ids", choices=IDS_VARIANTS, default=None,
                   help=f"which phi_ids variant of a case study (default: {IDS_VARIANTS[0]}; "
                        "refused for a PRISM-games model)")


def add_controller(p: argparse.ArgumentParser) -> None:
    p.add_argument("--controller", metavar="PLAYER", default=None,
                   help="PRISM-games models: the player that is the controller (default: the first declared)")


def add_objective(p: argparse.ArgumentParser, formula_help: str) -> None:
    """``--formula`` or ``--automaton`` (at most one; read by :func:`problem_from_args`)."""
    g = p.add_mutually_exclusive_group()
    g.add_argument("--formula", metavar="LTL", default=None, help=formula_help)
    g.add_argument("--automaton", metavar="FILE.hoa", default=None,
                   help="a deterministic automaton in HOA v1 instead of a formula (default: none, the formula is translated)")


def add_backend(p: argparse.ArgumentParser) -> None:
    """``--backend`` (read by :func:`problem_from_args`)."""
    p.add_argument("--backend", choices=BACKENDS, default=None,
                   help=f"LTL translator of the objective (default: {BACKENDS[0]}; spot: optional, PyPI spottl; "
                        "refused with --automaton)")


def add_max_states(p: argparse.ArgumentParser) -> None:
    """``--max-states`` (read by :func:`max_states_option`)."""
    p.add_argument("--max-states", type=int, metavar="N", default=None,
                   help="refuse before building a product (or a PRISM-games model) that may have more than N states "
                        f"(game states x automaton states; default {DEFAULT_MAX_STATES:,}, about "
                        f"{DEFAULT_MAX_STATES * BYTES_PER_PRODUCT_STATE / 1e9:.0f} GB)")


def add_output(p: argparse.ArgumentParser, json_help: str = "print one JSON object on stdout (docs/cli.md §3)") -> None:
    """``--json``, and ``--quiet`` / ``--verbose`` (read by :func:`verbosity`): every command has them."""
    p.add_argument("--json", action="store_true", help=json_help)
    g = p.add_mutually_exclusive_group()
    g.add_argument("--quiet", action="store_true",
                   help="no progress or information on stderr (errors still print)")
    g.add_argument("--verbose", action="store_true",
                   help="more detail on stderr (e.g. the solver's per-level log)")


QUIET, NORMAL, VERBOSE = 0, 1, 2
"""What :func:`verbosity` returns."""


def verbosity(args: argparse.Namespace) -> int:
    """``QUIET`` (``--quiet``), ``VERBOSE`` (``--verbose``) or ``NORMAL``: how much goes to stderr."""
    if getattr(args, "quiet", False):
        return QUIET
    return VERBOSE if getattr(args, "verbose", False) else NORMAL


PRISM_SUFFIXES = (".prism", ".smg")


def problem_from_args(args: argparse.Namespace) -> Problem:
    """:func:`secplan.verify.problem.problem.load_problem` on a subcommand's MODEL, ``--ids``
    (:func:`ids_option`), ``--controller``, ``--formula``, ``--automaton`` and ``--backend`` (the
    options a subcommand lacks are None); ``--backend`` with ``--automaton`` is refused (there is
    nothing to translate).

    A PRISM-games model has no formula of its own; a subcommand without ``--automaton`` says
    so naming only ``--formula`` (the library's message offers both)."""
    if (not hasattr(args, "automaton") and getattr(args, "formula", None) is None
            and str(args.model).endswith(PRISM_SUFFIXES)):
        raise InputError(f"{args.model}: a PRISM-games model has no objective formula; give one with --formula")
    backend = getattr(args, "backend", None)
    if backend is not None and getattr(args, "automaton", None) is not None:
        raise InputError(f"--backend {backend}: applies to a formula; the --automaton file is used as it is")
    return load_problem(args.model, ids=ids_option(args), controller=getattr(args, "controller", None),
                        formula=getattr(args, "formula", None), automaton=getattr(args, "automaton", None),
                        backend=backend or BACKENDS[0], max_states=max_states_option(args))


def ids_option(args: argparse.Namespace, model: str | None = None) -> str:
    """``--ids`` (default ``paper``) for ``model`` (default: ``args.model``); refused for a
    PRISM-games model, which has no phi_ids."""
    ids = getattr(args, "ids", None)
    model = str(args.model if model is None else model)
    if ids is not None and model.endswith(PRISM_SUFFIXES):
        raise InputError(f"--ids {ids}: applies to case studies and grid specs; {model} is a PRISM-games model "
                         "(no phi_ids: its objective is --formula)")
    return IDS_VARIANTS[0] if ids is None else ids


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
