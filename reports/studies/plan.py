"""A sweep's plan: its tasks, their identities and seeds, and the exact solves they share.

A **cell** is one (model, IDS variant, configuration); its seeds are children of one
``SeedSequence`` whose entropy is the root seed and the cell's digest, so a task's seed -- and its
result -- depends neither on the worker that runs it nor on the order. ``seeds = 3`` takes
children 0, 1, 2 and ``seeds = [3, 4]`` children 3 and 4, so a study can grow without rerunning
what it has.

Each **task** learns (:func:`secplan.learning.run.learn`) and certifies its controllers exactly.
Its identity is the SHA-256 of its resolved configuration (:attr:`LearnTask.digest`: the
product's digest and the objective, ``MinimaxQConfig.resolved()``, the seed and the
checkpoints); its run directory ``OUT/runs/<digest[:16]>`` holds the usual strategy files
(``secplan evaluate --strategy`` reads it) and, written last and atomically, ``result.json``.
The exact game value of each model is solved once (:class:`SolveTask`,
``OUT/exact/<digest[:16]>.json``) and shared by its tasks.

References
----------
NumPy ``SeedSequence`` (spawn keys).
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from secplan.errors import InputError
from secplan.files import write_atomic
from secplan.models.game import Owner
from secplan.verify.problem.problem import Problem

from secplan.learning.config import MinimaxQConfig, resolve_config

from secplan.reports.studies.spec import ModelRef, SweepSpec, config_changes

__all__ = [
    "SCHEMA", "SolveTask", "LearnTask", "SweepPlan", "problem_digest", "cell_seed", "cell_states", "config_for",
    "make_learn_task", "plan_sweep", "plan_document", "plan_digest", "write_plan",
]

SCHEMA = 1
"""The version of the task and result documents (``result.json``, ``exact/*.json``, ``plan.json``)."""

# -- tasks --------------------------------------------------------------------------------------
def _sha(obj: Any) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def problem_digest(problem: Problem) -> str:
    """SHA-256 of what a problem's learning depends on: the product (game, automaton, numbering)
    and the objective's text."""
    return _sha({"product": problem.product.digest(), "objective": problem.objective.text})


def cell_seed(root: int, cell_digest: str, index: int) -> int:
    """The learning seed of child ``index`` of a cell's ``SeedSequence`` (entropy: the root seed
    and the cell's digest): the same for every worker and order.

    Examples
    --------
    >>> a = [cell_seed(0, "ab" * 32, k) for k in range(3)]
    >>> a[2] == cell_seed(0, "ab" * 32, 2) != cell_seed(1, "ab" * 32, 2), len(set(a))
    (True, 3)
    """
    ss = np.random.SeedSequence([int(root), int(cell_digest[:16], 16)], spawn_key=(int(index),))
    return int(ss.generate_state(2, dtype=np.uint64)[0] % np.uint64(2**63))


def cell_states(problem: Problem) -> NDArray[np.int64]:
    """The game states a sweep's gaps are averaged over: the controller state of every grid cell
    (row by row, obstacles left out), or every controller state of a model that is not a grid."""
    grid = problem.model.grid
    if grid is not None:
        cs = np.asarray(grid.layout.cell_state, dtype=np.int64)
        return cs[cs >= 0]
    return np.flatnonzero(np.asarray(problem.model.game.owner) == Owner.CONTROLLER).astype(np.int64)


@dataclass(frozen=True)
class SolveTask:
    """The exact game of one model, solved once per sweep and shared by its tasks."""

    model: ModelRef
    problem: str  # problem_digest
    path: str  # OUT/exact/<digest[:16]>.json


@dataclass(frozen=True)
class LearnTask:
    """One learning run and its certificate: everything a worker needs, picklable."""

    digest: str
    model: ModelRef
    problem: str  # problem_digest
    preset: str
    options: tuple[tuple[str, Any], ...]
    config: MinimaxQConfig
    seed_index: int
    seed: int
    checkpoints: int
    run_dir: str
    full: bool = False
    """Return the whole :class:`secplan.learning.run.LearningResult` (tables, controllers, curve) in
    :attr:`TaskOutcome.learning`; such a task always runs (that result is not kept on disk)."""

    @property
    def key(self) -> str:
        return self.digest[:16]


def config_for(problem: Problem, preset: str, options: Sequence[tuple[str, Any]]) -> MinimaxQConfig:
    """The resolved configuration of a cell, as ``secplan learn`` resolves it
    (:func:`secplan.learning.config.resolve_config`: ``paper`` from the model's hyperparameters, other
    presets from their fields; the options on top)."""
    return resolve_config(preset, problem.model.hyper, multi_pair=problem.product.num_pairs > 1,
                          **config_changes(options))


def make_learn_task(model: ModelRef, problem: Problem, config: MinimaxQConfig, seed: int, runs_dir: str | os.PathLike[str],
                    *, checkpoints: int = 2, seed_index: int = 0, preset: str = "",
                    options: Sequence[tuple[str, Any]] = (), digest: str | None = None,
                    run_dir: str | os.PathLike[str] | None = None, full: bool = False) -> LearnTask:
    """One learning task (for :func:`run_tasks`), its run directory ``runs_dir/<digest[:16]>``
    (or ``run_dir``); ``full``: return the whole ``LearningResult`` too.

    ``secplan reproduce`` and library users build their seeds' tasks with this, e.g.::

        ref = ModelRef("sequence", ids="paper")
        tasks = [make_learn_task(ref, problem, cfg, s, out, run_dir=out / f"seed-{k}", full=True)
                 for k, s in enumerate(seeds)]
        outcomes, _ = run_tasks(tasks, workers=2)        # or client=..., scheduler=..., inline=True
        results = [o.learning for o in outcomes]         # LearningResult, as learn() returns it
    """
    pd = digest or problem_digest(problem)
    d = _sha({"schema": SCHEMA, "problem": pd, "config": config.resolved(), "seed": int(seed),
              "checkpoints": int(checkpoints)})
    return LearnTask(d, model, pd, preset or config.preset_name, tuple(options), config, int(seed_index), int(seed),
                     int(checkpoints), str(Path(run_dir) if run_dir is not None else Path(runs_dir) / d[:16]), full)


@dataclass(frozen=True)
class SweepPlan:
    """The tasks of a sweep (in spec order) and the exact solves they share."""

    spec: SweepSpec
    tasks: tuple[LearnTask, ...]
    solves: tuple[SolveTask, ...]
    out: str


def plan_sweep(spec: SweepSpec, out: str | os.PathLike[str]) -> SweepPlan:
    """Load every model here (cheap: the product, not its solution), resolve every cell's
    configuration and seeds, and name every task.

    Raises
    ------
    SpecError
        A model that does not load, or a configuration the model rejects (file, key, line).
    """
    out = Path(out).resolve()
    tasks: list[LearnTask] = []
    solves: dict[str, SolveTask] = {}
    for ref in spec.models:
        try:
            problem = ref.load()
        except (InputError, OSError) as exc:
            raise spec.error(ref.key, f"model {ref.label!r} (ids {ref.ids}): {exc}") from None
        pd = problem_digest(problem)
        solves.setdefault(pd, SolveTask(ref, pd, str(out / "exact" / f"{pd[:16]}.json")))
        for preset, opts, key in spec.cells:
            try:
                cfg = config_for(problem, preset, opts)
            except (InputError, TypeError) as exc:
                raise spec.error(key, f"configuration {preset} {dict(opts)} for {ref.name}: {exc}") from None
            cell = _sha({"schema": SCHEMA, "problem": pd, "config": cfg.resolved(), "checkpoints": spec.checkpoints})
            for k in spec.seeds:
                tasks.append(make_learn_task(ref, problem, cfg, cell_seed(spec.seed, cell, k), out / "runs",
                                             checkpoints=spec.checkpoints, seed_index=k, preset=preset, options=opts,
                                             digest=pd))
    first: dict[str, LearnTask] = {}
    for t in tasks:  # the same computation listed twice (e.g. two files with one content) runs once
        first.setdefault(t.digest, t)
    unique = tuple(first.values())
    return SweepPlan(spec, unique, tuple(solves.values()), str(out))

def plan_digest(document: Mapping[str, Any]) -> str:
    """The identity of a plan: SHA-256 of its task digests and the problems of its exact solves
    (as sets), read from a :func:`plan_document` (so a ``plan.json`` written before the plan had a
    ``digest`` field gets the same one). Two specs with this digest compute the same thing,
    whatever their names, file paths, order or ``--out``.

    Raises
    ------
    KeyError, TypeError
        ``document`` is not a plan document.
    """
    return _sha({"schema": SCHEMA, "tasks": sorted(str(t["digest"]) for t in document["tasks"]),
                 "exact": sorted(str(s["problem"]) for s in document["exact"])})


def plan_document(plan: SweepPlan) -> dict[str, Any]:
    """A JSON description of a plan (``OUT/plan.json``): its :func:`plan_digest`, every task's
    digest, model, preset, options, seed and run directory."""
    doc = _plan_fields(plan)
    return {"schema": doc.pop("schema"), "digest": plan_digest(doc), **doc}


def _plan_fields(plan: SweepPlan) -> dict[str, Any]:
    return {
        "schema": SCHEMA, "name": plan.spec.name, "spec": plan.spec.file, "seed": plan.spec.seed,
        "seeds": list(plan.spec.seeds), "checkpoints": plan.spec.checkpoints,
        "tasks": [{"digest": t.digest, "model": t.model.name, "preset": t.preset,
                   "options": {k: v for k, v in t.options}, "seed_index": t.seed_index, "seed": t.seed,
                   "run_dir": os.path.relpath(t.run_dir, plan.out), "config": t.config.to_dict()}
                  for t in plan.tasks],
        "exact": [{"problem": s.problem, "model": s.model.name, "path": os.path.relpath(s.path, plan.out)}
                  for s in plan.solves],
    }


def write_plan(plan: SweepPlan) -> Path:
    """Write ``OUT/plan.json`` (atomically) and return its path."""
    p = Path(plan.out) / "plan.json"
    write_atomic(p, json.dumps(plan_document(plan), indent=1, default=str) + "\n")
    return p

