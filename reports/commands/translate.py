"""``secplan translate FORMULA [--backend own|spot] [--format hoa|json | --json]``: LTL -> DRA (docs/cli.md §3).

``--format hoa`` prints a complete deterministic automaton in HOA v1; ``--format json`` prints
one object with ``ap``, ``initial``, ``states``, ``pairs``, ``acceptance`` (the HOA condition)
and ``edges`` (``src``, ``dst``, ``label`` in HOA label syntax over AP indices, ``cubes`` as
``[pos, neg]`` bitmasks over ``ap``, ``fin`` and ``inf``: the pairs whose C or B set holds the
edge). A formula that does not parse, or exceeds the translator's limits, exits with code 2.
"""

from __future__ import annotations

import argparse
import sys

from secplan.errors import InputError
from secplan.reports.commands._common import VERBOSE, add_output, print_json, verbosity
from secplan.verify.automata.hoa import acceptance_string, guard_label, to_hoa
from secplan.verify.automata.translate import BACKENDS, translate

__all__ = ["add_arguments", "run", "dra_json", "FORMATS"]

FORMATS = ("hoa", "json")
"""``--format``: HOA v1 text or one JSON object."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("formula", metavar="FORMULA", help="an LTL formula in Spot's syntax, e.g. 'GF b & FG d'")
    p.add_argument("--backend", choices=BACKENDS, default=BACKENDS[0],
                   help="secplan's own translator (own, the default) or Spot (optional, PyPI spottl)")
    p.add_argument("--format", choices=FORMATS, default=None,
                   help="HOA v1 text (hoa, the default) or one JSON object (json, the same as --json)")
    add_output(p, json_help="print one JSON object on stdout (the same as --format json)")



def dra_json(dra) -> dict:
    """The JSON object of ``--format json`` for a DRA."""
    k = len(dra.ap)
    edges = []
    for q, es in enumerate(dra.edges):
        for e in es:
            edges.append({
                "src": q,
                "dst": e.dst,
                "label": guard_label(e.guard, k),
                "cubes": [[p, n] for p, n in e.guard],
                "fin": [i for i in range(dra.num_pairs) if e.marks >> (2 * i) & 1],
                "inf": [i for i in range(dra.num_pairs) if e.marks >> (2 * i + 1) & 1],
            })
    return {
        "ap": list(dra.ap),
        "initial": dra.initial,
        "states": dra.num_states,
        "pairs": dra.num_pairs,
        "acceptance": acceptance_string(dra.num_pairs),
        "edges": edges,
    }


def run(args: argparse.Namespace) -> int:
    """Translate ``args.formula`` with ``args.backend`` and print it in ``args.format`` (``--json``:
    json); ``--verbose`` adds the automaton's size on stderr."""
    if args.json and args.format == "hoa":
        raise InputError("--json and --format hoa: choose one (--json is --format json)")
    fmt = "json" if args.json else (args.format or FORMATS[0])
    if not args.formula.strip():
        raise InputError("FORMULA: empty formula")
    dra = translate(args.formula, backend=args.backend)  # no Spot: SpotUnavailable, exit 2 in the CLI
    if verbosity(args) >= VERBOSE:
        print(f"secplan translate: {dra.num_states} states, {dra.num_pairs} Rabin pair(s), {len(dra.ap)} atomic "
              f"proposition(s) ({args.backend} translator)", file=sys.stderr, flush=True)
    if fmt == "hoa":
        sys.stdout.write(to_hoa(dra))
    else:
        print_json(dra_json(dra))
    return 0
