"""``secplan sweep SPEC.toml [--resume | --force] --out DIR [--workers N] [--scheduler ADDRESS]``: a study of many
learning runs on Dask (``secplan.reports.studies``), its results table and report (``secplan.reports.sweep``).

Without ``--scheduler`` a ``LocalCluster`` with ``--workers`` single-threaded worker processes
(default: one per core) is started and closed at the end; with ``--scheduler tcp://HOST:PORT``
the tasks go to that Dask scheduler (its workers must see the same files: the model files and
``--out``). ``--out`` must be new or empty (``secplan.reports.outputs.prepare_sweep_dir``):
``--resume`` continues the sweep of the same plan there, or of a plan this one extends
(finished tasks are skipped, unfinished ones restarted), ``--force`` replaces what secplan
wrote there; a start that fails before any task ran leaves nothing behind (a ``--scheduler``
that cannot be reached: exit code 2).
Progress (tasks done, running, failed, time left) goes to stderr; the table of what ran, what
was skipped and what failed, with each error, to stdout. Exit code 2 on a bad spec (the message
names the file, the key and its line), 1 when a task failed, 0 otherwise.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from secplan.errors import InputError
from secplan.reports.commands._common import NORMAL, VERBOSE, add_output, print_json, verbosity
from secplan.reports.outputs import check_writable, first_missing, prepare_sweep_dir, undo_start
from secplan.reports.studies import (
    SweepProgress,
    load_sweep_spec,
    plan_digest,
    plan_document,
    plan_sweep,
    run_tasks,
    write_plan,
)
from secplan.reports.studies.executor import ERROR_FILE, local_workers
from secplan.reports.render import format_cell
from secplan.reports.sweep import SUMMARY_COLUMNS, summary_rows, write_sweep_report

__all__ = ["add_arguments", "run"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", metavar="SPEC.toml", help="the sweep spec (schema: reports/studies/spec.py)")
    p.add_argument("--out", metavar="DIR", required=True,
                   help="results.csv, the report, one run directory per task; refused unless new or empty")
    p.add_argument("--resume", action="store_true",
                   help="continue the sweep in --out (the same spec, or one that adds seeds, budgets or models: "
                        "finished tasks are skipped)")
    p.add_argument("--force", action="store_true",
                   help="replace what secplan wrote in --out (its files are removed first; other files are kept)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes of the local cluster (default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="an existing Dask scheduler (tcp://HOST:PORT) instead of a local cluster (default: none, "
                        "a local cluster)")
    add_output(p)



def _clock(seconds: float | None) -> str:
    if seconds is None:
        return "?"
    s = int(round(seconds))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


def _printer(every: float = 5.0, level: int = NORMAL):
    """The progress callback: a line when the counts change, and every ``every`` seconds (every
    second with ``VERBOSE``); nothing with ``QUIET``."""
    every = 1.0 if level >= VERBOSE else every
    last: dict[str, Any] = {"state": None, "t": 0.0}

    def show(p: SweepProgress) -> None:
        if level < NORMAL:
            return
        state = (p.done, p.failed, p.running)
        now = time.monotonic()
        if state == last["state"] and now - float(last["t"]) < every:
            return
        last["state"], last["t"] = state, now
        skipped = f" ({p.skipped} skipped)" if p.skipped else ""
        print(f"secplan sweep: {p.done}/{p.total} done{skipped}, {p.running} running, {p.failed} failed, "
              f"{_clock(p.elapsed)} elapsed, about {_clock(p.left)} left", file=sys.stderr, flush=True)

    return show


def _table(columns, rows) -> str:
    text = [[str(c) for c in columns]] + [[format_cell(v) for v in r] for r in rows]
    widths = [max(len(r[i]) for r in text) for i in range(len(columns))]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in text)


def run(args: argparse.Namespace) -> int:
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers {args.workers}: must be at least 1")
    if args.workers is not None and args.scheduler is not None:
        raise InputError("--workers starts a local cluster; with --scheduler the scheduler's workers run the tasks")
    if args.force and args.resume:
        raise InputError("--force and --resume: choose one (--resume continues the sweep in --out, "
                         "--force replaces what is there)")
    out = check_writable(args.out)
    spec = load_sweep_spec(args.spec)
    plan = plan_sweep(spec, out)
    prepare_sweep_dir(out, plan_document(plan), plan_digest, force=args.force, resume=args.resume)
    created, fresh = first_missing(out), not (out / "plan.json").exists()
    write_plan(plan)
    workers = args.scheduler or f"LocalCluster, {local_workers(args.workers)} single-threaded processes"
    level = verbosity(args)
    if level >= NORMAL:
        print(f"secplan sweep: {len(plan.tasks)} tasks ({len(spec.models)} models x {len(spec.cells)} configurations "
              f"x {len(spec.seeds)} seeds), {len(plan.solves)} exact solves; {workers}", file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    try:
        outcomes, exact = run_tasks(plan.tasks, solves=plan.solves, scheduler=args.scheduler, workers=args.workers,
                                    progress=_printer(level=level))
    except BaseException as exc:
        started = (out / "runs").exists() or (out / "exact").exists()
        if fresh and not started:
            undo_start(out, ["plan.json"], created)  # nothing ran (e.g. no scheduler at that address)
        if args.scheduler is not None and not started and isinstance(exc, (OSError, ValueError)):
            # distributed's words for an address it cannot parse or reach
            raise InputError(f"--scheduler {args.scheduler}: cannot connect: {exc}") from None
        raise
    seconds = time.perf_counter() - t0
    paths = write_sweep_report(plan, outcomes, exact, out, seconds=seconds, workers=workers)
    failed = [o for o in outcomes if o.outcome == "failed"]
    n = {k: sum(o.outcome == k for o in outcomes) for k in ("ran", "skipped", "failed")}
    if args.json:
        print_json({
            "results": str(paths["csv"]), "report": str(paths["html"]), "tasks": len(outcomes), **n,
            "rows": [dict(zip(SUMMARY_COLUMNS, r)) for r in summary_rows(outcomes, exact)],
            "failures": [{"task": o.task.key, "model": o.task.model.name, "preset": o.task.preset,
                          "seed_index": o.task.seed_index, "error": str(o.error),
                          "traceback": str(Path(o.task.run_dir) / ERROR_FILE)} for o in failed],
            "seconds": seconds,
        })
        return 1 if failed else 0
    print(_table(SUMMARY_COLUMNS, summary_rows(outcomes, exact)))
    for o in failed:
        print(f"failed: task {o.task.key} ({o.task.model.name}, {o.task.preset}, seed index {o.task.seed_index}): "
              f"{o.error} (traceback: {Path(o.task.run_dir) / ERROR_FILE})")
    print(f"tasks: {n['ran']} ran, {n['skipped']} skipped (finished before), {n['failed']} failed; "
          f"{seconds:.1f} s")
    print(f"results: {paths['csv']}")
    print(f"report: {paths['html']}")
    return 1 if failed else 0
