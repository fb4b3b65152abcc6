"""``secplan reproduce CASE [--ids ...] [--budget quick|paper] [--seeds N] [--no-storm | --storm-timeout S] --out DIR``."""

from __future__ import annotations

import argparse
import sys

from secplan.verify.problem.problem import initial_product_state

from secplan.reports.commands._common import (
    NORMAL,
    VERBOSE,
    add_backend,
    add_controller,
    add_ids,
    add_max_states,
    add_output,
    ids_option,
    max_states_option,
    print_json,
    verbosity,
)
from secplan.reports.reproduce import BUDGETS, reproduce
from secplan.verify.automata.translate import BACKENDS

__all__ = ["add_arguments", "run"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("case", metavar="CASE", help="surveillance, sequence, or any MODEL that solve accepts")
    add_ids(p)
    p.add_argument("--formula", metavar="LTL", default=None,
                   help="objective of the controller (default: the model's phi_win)")
    add_controller(p)
    p.add_argument("--budget", choices=tuple(BUDGETS), default="quick",
                   help="learning budget: quick (the default, minutes) or the paper's 2^19 episodes x 2^10 steps")
    p.add_argument("--seeds", type=int, default=None, help="learning seeds (default: by budget)")
    add_backend(p)
    p.add_argument("--out", metavar="DIR", required=True,
                   help="the report folder; refused if it holds another report")
    p.add_argument("--force", action="store_true",
                   help="replace the report already in --out (its files are removed first)")
    add_max_states(p)
    storm = p.add_mutually_exclusive_group()
    storm.add_argument("--no-storm", action="store_true",
                       help="skip the Storm cross-check (the report lists every strategy as not checked, with this reason)")
    storm.add_argument("--storm-timeout", metavar="S", type=float, default=None,
                       help="seconds each Storm check may take (default: by budget, quick 30, paper 120)")
    add_output(p)



def run(args: argparse.Namespace) -> int:
    """Run the pipeline of :mod:`secplan.reports.reproduce` and print where the report is and the
    headline numbers (``--json``: as one object). stderr: one line per step (none with
    ``--quiet``; ``--verbose`` adds the seconds of each step at the end)."""
    level = verbosity(args)

    def progress(msg: str) -> None:
        if level >= NORMAL:
            print(f"secplan reproduce: {msg}", file=sys.stderr, flush=True)

    res = reproduce(
        args.case,
        args.out,
        ids=ids_option(args, args.case),
        formula=args.formula,
        controller=args.controller,
        budget=args.budget,
        seeds=args.seeds,
        backend=args.backend or BACKENDS[0],
        progress=progress,
        force=bool(getattr(args, "force", False)),
        max_states=max_states_option(args),
        storm=not getattr(args, "no_storm", False),
        storm_timeout=getattr(args, "storm_timeout", None),
    )
    o = res.outcome
    i0 = initial_product_state(o.problem)
    if level >= VERBOSE:
        for step, seconds in o.seconds.items():
            progress(f"{step}: {seconds:.1f} s")
    if args.json:
        game_value = float(o.exact.lower[i0])
        print_json({
            "report": str(res.paths["html"]), "paths": {k: str(v) for k, v in res.paths.items()},
            "game_value": game_value, "exact": bool(o.certified),
            "learned": [{"name": p.name, "value": float(p.lower[i0]),
                         "optimality_gap": game_value - float(p.lower[i0]) if o.certified else None}
                        for p in o.learned],
            "claims": [{"key": c.key, "strategy": c.strategy, "verdict": c.verdict(), "statement": c.statement}
                       for c in res.claims],
            "storm": {"status": o.storm.status, "summary": o.storm.summary(), "checked": list(o.storm.checked),
                      "not_checked": list(o.storm.not_checked)},
            "seconds": res.seconds,
        })
        return 0
    print(f"report: {res.paths['html']}")
    print(f"exact game value at the initial state: {float(o.exact.lower[i0]):.6f} "
          f"({'exact: L = U' if o.certified else 'NOT exact: the solver did not reach L = U'})")
    for p in o.learned + o.paper_recipe:
        print(f"{p.name}: exact worst-case value {float(p.lower[i0]):.6f}, optimality gap "
              f"{float(o.exact.lower[i0] - p.lower[i0]):.6f}" if o.certified else
              f"{p.name}: exact worst-case value {float(p.lower[i0]):.6f}")
    for c in res.claims:
        print(f"claim [{c.verdict()}] {c.strategy}: {c.statement}")
    print(f"Storm cross-check: {o.storm.summary()}")
    print(f"total seconds: {res.seconds:.1f}")
    return 0
