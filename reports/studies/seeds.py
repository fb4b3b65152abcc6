"""Learn a problem over several seeds: in this process or on the executor of studies.

:func:`run_seeds` is what ``secplan reproduce`` runs for each preset: one
:func:`secplan.learning.run.learn` run per seed (its own directory ``OUT/seed-<k>``), one after
the other here or as tasks of :func:`secplan.reports.studies.executor.run_tasks` on a local Dask
cluster. :func:`learn_preset` resolves a preset's configuration (``paper`` from the model's
hyperparameters, exactly as ``secplan learn --preset paper``) and returns the exact worst-case
values (``secplan.verify.evaluation``) of the extracted and the greedy controller at the initial state
and along the learning curve.

References
----------
Bozkurt, Wang, Pajic, ICRA 2021, Section V (learning curves of the learned controller);
``benchmarks/learner.py --quality`` and the README's "Learning" (the certified preset).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from secplan.errors import InputError, MissingDependency
from secplan.verify.problem.problem import Problem

from secplan.learning.config import MinimaxQConfig, resolve_config
from secplan.learning.run import LearningResult, Progress, learn

from secplan.reports.studies.executor import ERROR_FILE, run_tasks
from secplan.reports.studies.plan import make_learn_task, problem_digest
from secplan.reports.studies.spec import ModelRef

__all__ = ["PresetRuns", "learn_preset", "run_seeds"]


@dataclass(frozen=True, eq=False)
class PresetRuns:
    """Runs of one preset over several seeds.

    Attributes
    ----------
    preset : the preset's name
    config : the resolved configuration every seed used
    seeds : the seeds
    results : one :class:`secplan.learning.run.LearningResult` per seed
    worst_case : extraction name -> float64 (seeds,), exact worst-case value at the initial state
    curve_episodes : int64 (K,), the learning-curve budgets
    curve_worst_case : float64 (seeds, K), exact worst-case value of the extracted controller at the
        initial state (the model's initial game state, automaton initial) along the curve
    """

    preset: str
    config: MinimaxQConfig
    seeds: tuple[int, ...]
    results: tuple[LearningResult, ...]
    worst_case: dict[str, NDArray[np.float64]]
    curve_episodes: NDArray[np.int64]
    curve_worst_case: NDArray[np.float64]


def learn_preset(
    problem: Problem,
    preset: str,
    seeds: Sequence[int],
    out_dir: str | os.PathLike[str],
    *,
    checkpoints: int = 8,
    progress: Progress | None = None,
    **changes: Any,
) -> PresetRuns:
    """Learn ``problem`` with ``preset`` once per seed and certify every run.

    Examples
    --------
    >>> import tempfile
    >>> from secplan.verify.problem.problem import load_problem
    >>> prob = load_problem("surveillance")
    >>> with tempfile.TemporaryDirectory() as d:
    ...     runs = learn_preset(prob, "certified", [0, 1], d, checkpoints=2, episodes=4, steps=32)
    >>> runs.worst_case["progress"].shape, runs.curve_worst_case.shape, runs.curve_episodes.tolist()
    ((2,), (2, 2), [2, 4])
    """
    cfg = resolve_config(preset, problem.model.hyper, multi_pair=problem.product.num_pairs > 1, **changes)
    out = Path(out_dir)
    grid = problem.model.grid
    s0 = int(problem.model.game.initial[0])
    results = []
    for seed in seeds:
        results.append(learn(
            problem.product, out / f"seed-{int(seed)}", cfg, seed=int(seed), checkpoints=checkpoints,
            model=problem.model.name, formula=problem.objective.text,
            cell_state=grid.layout.cell_state if grid is not None else None, progress=progress,
        ))
    names = list(results[0].worst_case) if results else []
    worst_case = {n: np.array([float(r.worst_case[n][s0]) for r in results]) for n in names}
    episodes = results[0].curve["episodes"] if results else np.zeros(0, dtype=np.int64)
    curve = np.array([r.curve["worst_case"][:, s0] for r in results]).reshape(len(results), len(episodes))
    return PresetRuns(preset, cfg, tuple(int(s) for s in seeds), tuple(results), worst_case, episodes, curve)


def run_seeds(problem, ref: ModelRef | None, cfg: MinimaxQConfig, seeds: Sequence[int], base: Path,
               checkpoints: int, executor: str) -> list[LearningResult]:
    """One :func:`secplan.learning.run.learn` run per seed (directory ``base/seed-<k>``): one after the
    other in this process, or (``executor`` "dask") as tasks of the executor of ``secplan sweep``
    (:func:`secplan.reports.studies.executor.run_tasks`) on a local Dask cluster, one single-threaded worker per
    core, whose workers load the model by ``ref``."""
    if executor == "dask":
        if ref is None:
            raise ValueError("the Dask executor needs a ModelRef (how a worker loads the model)")
        digest = problem_digest(problem)
        tasks = [make_learn_task(ref, problem, cfg, s, base, checkpoints=checkpoints, seed_index=k,
                                 run_dir=base / f"seed-{k}", full=True, digest=digest) for k, s in enumerate(seeds)]
        outcomes, _ = run_tasks(tasks)  # one worker per core (local_workers)
        failed = [o for o in outcomes if o.learning is None]
        if failed:
            o = failed[0]
            if isinstance(o.exception, (InputError, MissingDependency)):
                raise o.exception  # bad input (a model that changed, say), reported as such
            raise RuntimeError(f"learning run {o.task.run_dir} failed: {o.error}; the worker's traceback "
                               f"({Path(o.task.run_dir) / ERROR_FILE}):\n{o.traceback}")
        return [o.learning for o in outcomes if o.learning is not None]  # (none failed)
    grid = problem.model.grid
    return [learn(problem.product, base / f"seed-{k}", cfg, seed=s, checkpoints=checkpoints,
                  model=str(getattr(problem.model, "name", "")), formula=getattr(problem.objective, "text", None),
                  cell_state=grid.layout.cell_state if grid is not None else None)
            for k, s in enumerate(seeds)]
