"""The executor of studies: learning tasks and exact solves on Dask (``dask.distributed``).

:func:`run_tasks` skips finished tasks (their ``result.json`` is read from disk) and submits the
others with their digest as key. A worker that dies mid-task is retried by the Dask scheduler
(``distributed.scheduler.allowed-failures``); a failing task does not stop the others: its
outcome is ``failed`` with the error (``type: first line``), and the full traceback, formatted
where the task ran, goes to ``RUN_DIR/error.txt`` (:data:`ERROR_FILE`).

References
----------
Dask distributed (https://distributed.dask.org): ``LocalCluster``, ``Client.submit``, worker
failure handling.
"""

from __future__ import annotations

import logging
import time
import traceback
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dask.distributed import Client, LocalCluster, wait
from dask.system import CPU_COUNT

from secplan.files import write_atomic
from secplan.learning.run import LearningResult

from secplan.reports.studies.plan import LearnTask, SolveTask
from secplan.reports.studies.worker import finished, run_learn_task, run_solve_task, stored_solution

__all__ = ["TaskOutcome", "SweepProgress", "run_tasks", "local_workers", "ERROR_FILE"]

ERROR_FILE = "error.txt"
"""The file in a failed task's run directory that holds the task's full traceback."""

@dataclass(frozen=True)
class TaskOutcome:
    """What became of one task: ``ran``, ``skipped`` (finished before) or ``failed``."""

    task: LearnTask
    outcome: str
    result: dict[str, Any] | None = None
    error: str | None = None
    learning: LearningResult | None = None
    """The whole learning result, for tasks made with ``full=True``."""
    exception: BaseException | None = None
    """A failed task's exception (without its traceback; a cancelled task: None)."""
    traceback: str | None = None
    """A failed task's full traceback, formatted where it ran (also in ``RUN_DIR/error.txt``)."""


@dataclass(frozen=True)
class SweepProgress:
    """A progress report of :func:`run_tasks` (the command prints it; the core never prints)."""

    total: int
    done: int  # ran + skipped
    skipped: int
    failed: int
    running: int
    elapsed: float
    left: float | None  # estimated seconds left (None: no estimate yet)


def local_workers(workers: int | None = None) -> int:
    """The worker processes of a local cluster: ``workers``, else one per core that this process
    may use (``dask.system.CPU_COUNT`` respects CPU affinity and cgroup quotas; ``os.cpu_count()``
    counts the machine's cores)."""
    return workers or CPU_COUNT


def _error_text(exc: BaseException | None) -> str:
    if exc is None:
        return "unknown error"
    msg = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {msg[0] if msg else ''}".rstrip(": ")


def _traceback_text(exc: BaseException | None, tb: Any) -> str:
    """The full traceback of a task's exception (``tb``: the traceback where it ran)."""
    if exc is None:
        return "unknown error (the task ended without an exception: a lost worker or a cancelled task)\n"
    return "".join(traceback.format_exception(type(exc), exc, tb))


def run_tasks(
    tasks: Sequence[LearnTask],
    *,
    solves: Sequence[SolveTask] = (),
    client: Client | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: Callable[[SweepProgress], None] | None = None,
    interval: float = 1.0,
    inline: bool = False,
) -> tuple[list[TaskOutcome], dict[str, dict[str, Any]]]:
    """Run learning tasks (and exact solves) on Dask; return the tasks' outcomes in the order
    given and the solves' documents (or ``{"error": ...}``) by problem digest.

    Finished tasks (:func:`finished`) are skipped; the others are submitted with their digest
    as key. Without ``client`` or ``scheduler`` a ``LocalCluster`` is started with ``workers``
    single-threaded worker processes (default: one per core) and closed at the end.
    ``progress`` is called about every ``interval`` seconds and when a task ends. ``inline``
    runs the same task functions one after the other in this process, without Dask (the same
    results; for small studies and debugging). A script that starts a local cluster this way
    needs the usual ``if __name__ == "__main__":`` guard (Dask starts its workers by spawning).
    """
    t0 = time.perf_counter()
    outcomes: dict[str, TaskOutcome] = {}
    todo: dict[str, LearnTask] = {}
    for t in tasks:
        doc = finished(t)
        if doc is not None:
            outcomes[t.digest] = TaskOutcome(t, "skipped", doc)
        else:
            todo.setdefault(t.digest, t)
    exact: dict[str, dict[str, Any]] = {}
    solve_todo = []
    for s in solves:
        doc = stored_solution(s)
        if doc is not None:
            exact[s.problem] = doc
        else:
            solve_todo.append(s)
    total = len({t.digest for t in tasks})
    skipped = sum(o.outcome == "skipped" for o in outcomes.values())

    def report(running: int) -> None:
        if progress is None:
            return
        ran = [o for o in outcomes.values() if o.outcome != "skipped"]
        done = sum(o.outcome != "failed" for o in outcomes.values())
        failed = len(outcomes) - done
        left = None
        if ran:
            left = (time.perf_counter() - t0) / len(ran) * (total - len(outcomes))
        progress(SweepProgress(total, done, skipped, failed, running, time.perf_counter() - t0, left))

    report(0)
    if inline:
        queue: list[tuple[str, SolveTask | LearnTask]] = [*(("solve", s) for s in solve_todo),
                                                          *(("learn", t) for t in todo.values())]
        for kind, item in queue:
            try:
                value, failure = (run_solve_task(item) if isinstance(item, SolveTask) else run_learn_task(item)), None
            except Exception as exc:  # one failing task does not stop the others
                value, failure = None, (exc, _traceback_text(exc, exc.__traceback__))
            _record(kind, item, value, failure, outcomes, exact)
            report(0)
    elif todo or solve_todo:
        if client is not None:  # the caller's: not closed here
            _execute(client, list(todo.values()), solve_todo, outcomes, exact, report, interval)
        elif scheduler is not None:
            with Client(scheduler) as own:
                _execute(own, list(todo.values()), solve_todo, outcomes, exact, report, interval)
        else:
            with warnings.catch_warnings():  # no dashboard; its HTTP port may be taken: harmless
                warnings.filterwarnings("ignore", "Port .* is already in use", UserWarning)
                cluster = LocalCluster(n_workers=local_workers(workers), threads_per_worker=1, processes=True,
                                       dashboard_address=None, silence_logs=logging.CRITICAL)
            with cluster, Client(cluster) as own:
                _execute(own, list(todo.values()), solve_todo, outcomes, exact, report, interval)
    report(0)
    return [outcomes[t.digest] for t in tasks], exact


def _record(kind: str, item: Any, value: Any, failure: tuple[BaseException | None, str] | None,
            outcomes: dict[str, TaskOutcome], exact: dict[str, dict[str, Any]]) -> None:
    """Keep a task's result, or its failure: ``(exception, full traceback text)``."""
    exc, text = failure if failure is not None else (None, None)
    err = _error_text(exc) if failure is not None else None
    if kind == "solve":
        exact[item.problem] = value if value is not None else {"error": err}
        return
    if failure is not None:
        try:
            write_atomic(Path(item.run_dir) / ERROR_FILE, failure[1])
        except OSError:  # an unwritable run directory: the outcome keeps the traceback still
            pass
        if exc is not None:
            exc = exc.with_traceback(None)  # the text has it; the frames need not stay alive
    else:
        (Path(item.run_dir) / ERROR_FILE).unlink(missing_ok=True)  # of an earlier failed attempt
    learning = None
    if isinstance(value, tuple):
        value, learning = value
    outcomes[item.digest] = TaskOutcome(item, "ran" if failure is None else "failed", value, err, learning,
                                        exc, text)


def _execute(client: Client, todo: list[LearnTask], solve_todo: list[SolveTask], outcomes: dict[str, TaskOutcome],
             exact: dict[str, dict[str, Any]], report: Callable[[int], None], interval: float) -> None:
    futures: dict[Any, tuple[str, Any]] = {}
    for s in solve_todo:
        f = client.submit(run_solve_task, s, key=f"solve-{s.problem[:16]}", pure=False, priority=10)
        futures[f] = ("solve", s)
    for t in todo:
        g = client.submit(run_learn_task, t, key=f"learn-{t.key}", pure=False)
        futures[g] = ("learn", t)
    keys = {f.key for f, (kind, _) in futures.items() if kind == "learn"}
    pending = set(futures)
    last = 0.0
    while pending:
        try:
            done, pending = wait(pending, timeout=interval, return_when="FIRST_COMPLETED")
        except TimeoutError:
            done = set()
        for f in done:
            kind, item = futures[f]
            if f.status == "finished":
                value, failure = f.result(), None
            else:
                exc = f.exception() if f.status == "error" else None
                tb = f.traceback() if f.status == "error" else None  # the worker's, through tblib
                value, failure = None, (exc, _traceback_text(exc, tb))
            f.release()
            _record(kind, item, value, failure, outcomes, exact)
        now = time.perf_counter()
        if done or now - last >= interval:
            last = now
            try:
                threads = sum(client.nthreads().values())
                # tasks on a worker, up to one per thread (the rest wait in the worker's queue)
                running = min(threads, sum(len(set(v) & keys) for v in client.processing().values()))
            except Exception:  # pragma: no cover - the scheduler went away; the futures say so
                running = 0
            report(min(running, len(pending)))


