"""What a worker runs: one exact solve or one learning task, written atomically.

A task whose ``result.json`` exists with its digest is finished (:func:`finished`); an
unfinished one restarts from its last checkpoint (``learn(resume=True)``, the same table as an
uninterrupted run) or from scratch. Every file is written atomically, so a task killed midway
leaves nothing half-written.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from secplan import __version__
from secplan.errors import InputError
from secplan.files import json_number, write_atomic
from secplan.verify.problem.problem import Problem, initial_product_state
from secplan.verify.solvers import solve_game
from secplan.verify.status import Status

from secplan.learning.checkpoint import MANIFEST as CHECKPOINT_MANIFEST, NPZ as CHECKPOINT_NPZ, CheckpointError
from secplan.learning.run import LearningResult, learn

from secplan.reports.studies.plan import SCHEMA, LearnTask, SolveTask, cell_states, problem_digest
from secplan.reports.studies.spec import ModelRef

__all__ = ["run_solve_task", "run_learn_task", "finished", "stored_solution"]


# -- what a worker runs ---------------------------------------------------------------------------
_PROBLEMS: dict[tuple[Any, ...], tuple[Problem, str]] = {}


def _problem(ref: ModelRef, digest: str) -> Problem:
    """The problem of ``ref``, loaded once per worker process (a few are kept), checked against
    the digest the sweep was planned with."""
    k = (ref.model, ref.ids, ref.formula, ref.controller, ref.backend)
    if k in _PROBLEMS and _PROBLEMS[k][1] != digest:
        del _PROBLEMS[k]  # the file may have changed: load it again
    if k not in _PROBLEMS:
        if len(_PROBLEMS) >= 4:
            _PROBLEMS.pop(next(iter(_PROBLEMS)))
        p = ref.load()
        _PROBLEMS[k] = (p, problem_digest(p))
    p, d = _PROBLEMS[k]
    if d != digest:
        raise InputError(f"model {ref.label or ref.model!r} changed since the sweep was planned "
                         f"(problem digest {d[:16]}, expected {digest[:16]})")
    return p


def _read_json(path: Path) -> dict[str, Any] | None:
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return doc if isinstance(doc, dict) else None


def run_solve_task(task: SolveTask) -> dict[str, Any]:
    """Solve a model's game exactly (``solve_game``, L = U certificate) and write
    ``task.path``; read it instead when it is there. Returns the document: ``status``,
    ``certified``, ``value_at_initial``, ``cells`` (values at :func:`cell_states`), ``seconds``."""
    path = Path(task.path)
    doc = stored_solution(task)
    if doc is not None:
        return doc
    problem = _problem(task.model, task.problem)
    t0 = time.perf_counter()
    sol = solve_game(problem.product)
    n0 = initial_product_state(problem)
    cells = problem.product.index.encode(cell_states(problem), int(problem.product.dra.initial))
    certified = sol.status is Status.CERTIFIED
    doc = {
        "schema": SCHEMA, "problem": task.problem, "model": task.model.name, "status": str(sol.status),
        "certified": certified, "max_gap": float(sol.max_gap),
        "value_at_initial": json_number(sol.values[n0]),
        "cells": [json_number(x) for x in np.asarray(sol.values)[cells]],
        "seconds": time.perf_counter() - t0,
    }
    write_atomic(path, json.dumps(doc) + "\n")
    return doc


def run_learn_task(task: LearnTask) -> dict[str, Any] | tuple[dict[str, Any], LearningResult]:
    """Learn, certify, write ``result.json`` (last, atomically) and return it (with the
    ``LearningResult`` for a ``full`` task).

    An unfinished run directory (a checkpoint, no result) is resumed from its checkpoint; one
    whose checkpoint does not fit is started again."""
    run = Path(task.run_dir)
    problem = _problem(task.model, task.problem)
    t0, c0 = time.perf_counter(), time.process_time()
    kw: dict[str, Any] = dict(
        checkpoints=task.checkpoints, model=problem.model.name, formula=problem.objective.text,
        cell_state=problem.model.grid.layout.cell_state if problem.model.grid is not None else None,
    )
    resumed = (run / CHECKPOINT_MANIFEST).is_file()
    try:
        res = learn(problem.product, run, task.config, seed=task.seed, resume=resumed, **kw)
    except CheckpointError:
        resumed = False  # a checkpoint of another configuration: start again (learn overwrites every file)
        for name in (CHECKPOINT_MANIFEST, CHECKPOINT_NPZ):
            (run / name).unlink(missing_ok=True)
        res = learn(problem.product, run, task.config, seed=task.seed, **kw)
    cfg = task.config
    s0 = int(problem.model.game.initial[0])
    n0 = initial_product_state(problem)
    wc = res.worst_case[cfg.extract]
    doc = {
        "schema": SCHEMA, "digest": task.digest, "status": res.status, "model": task.model.name,
        "preset": task.preset, "seed_index": task.seed_index, "seed": task.seed,
        "episodes": int(res.episode), "steps": int(cfg.steps), "extraction": cfg.extract,
        "certified_at_initial": json_number(wc[s0]),
        "greedy_at_initial": json_number(res.worst_case["greedy"][s0]),
        "estimate_at_initial": json_number(res.estimate[n0]),
        "cells": [json_number(x) for x in wc[cell_states(problem)]],
        "rabin_pair": int(res.pair), "resumed": resumed,
        "learn_s": float(res.seconds_learning), "wall_s": time.perf_counter() - t0,
        "cpu_s": time.process_time() - c0,  # of the worker process: below wall_s when it waited for a core
        "config": cfg.resolved(), "secplan": __version__,
    }
    write_atomic(run / "result.json", json.dumps(doc) + "\n")
    return (doc, res) if task.full else doc


def finished(task: LearnTask) -> dict[str, Any] | None:
    """The stored result of a finished task (``result.json`` with its digest), else None."""
    doc = _read_json(Path(task.run_dir) / "result.json")
    if not task.full and doc is not None and doc.get("digest") == task.digest and doc.get("schema") == SCHEMA:
        return doc
    return None



def stored_solution(task: SolveTask) -> dict[str, Any] | None:
    """The stored document of a finished exact solve (``task.path`` with its problem digest), else None."""
    doc = _read_json(Path(task.path))
    if doc is not None and doc.get("problem") == task.problem and doc.get("schema") == SCHEMA:
        return doc
    return None
