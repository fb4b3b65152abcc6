"""``secplan reproduce CASE [--ids ...] [--budget quick|paper] [--seeds N] --out DIR``."""

from __future__ import annotations

import argparse
import sys

from secplan.verify.problem.problem import initial_product_state

from secplan.reports.commands._common import max_states_option
from secplan.reports.reproduce import reproduce

__all__ = ["run"]


def run(args: argparse.Namespace) -> int:
    """Run the pipeline of :mod:`reports.reproduce` and print where the report is and the
    headline numbers."""
    def progress(msg: str) -> None:
        print(f"secplan reproduce: {msg}", file=sys.stderr, flush=True)

    res = reproduce(
        args.case,
        args.out,
        ids=args.ids,
        formula=args.formula,
        controller=args.controller,
        budget=args.budget,
        seeds=args.seeds,
        backend=getattr(args, "backend", "own"),
        progress=progress,
        force=bool(getattr(args, "force", False)),
        max_states=max_states_option(args),
    )
    o = res.outcome
    i0 = initial_product_state(o.problem)
    print(f"report: {res.paths['html']}")
    print(f"exact game value at the initial state: {float(o.exact.lower[i0]):.6f} "
          f"({'exact: L = U' if o.certified else 'NOT exact: the solver did not reach L = U'})")
    for p in o.learned:
        print(f"{p.name}: exact worst-case value {float(p.lower[i0]):.6f}, optimality gap "
              f"{float(o.exact.lower[i0] - p.lower[i0]):.6f}" if o.certified else
              f"{p.name}: exact worst-case value {float(p.lower[i0]):.6f}")
    for c in res.claims:
        print(f"claim [{c.verdict()}] {c.strategy}: {c.statement}")
    print(f"Storm cross-check: {o.storm.summary()}")
    print(f"total seconds: {res.seconds:.1f}")
    return 0
