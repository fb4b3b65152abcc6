"""Learn a problem with a preset over several seeds and certify the result (for reports).

:func:`learn_preset` is what ``secplan reproduce`` needs to show the presets side by side: for
each seed one :func:`learning.run.learn` run (its own directory ``OUT/seed-<k>``) with the
preset's configuration -- ``paper`` from the model's hyperparameters, exactly as ``secplan learn
--preset paper`` -- and the certified values (``verify.evaluation``, exact) of the extracted
and the greedy controller at the initial state and along the learning curve.

References
----------
Bozkurt, Wang, Pajic, ICRA 2021, Section V (learning curves of the learned controller);
``shared/notes/learning-quality.md`` (the certified preset).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from secplan.verify.problem.problem import Problem

from secplan.learning.config import MinimaxQConfig
from secplan.learning.run import LearningResult, Progress, learn

__all__ = ["PresetRuns", "preset_config", "learn_preset"]


@dataclass(frozen=True, eq=False)
class PresetRuns:
    """Runs of one preset over several seeds.

    Attributes
    ----------
    preset : the preset's name
    config : the resolved configuration every seed used
    seeds : the seeds
    results : one :class:`learning.run.LearningResult` per seed
    certified : extraction name -> float64 (seeds,), certified value at the initial state
    curve_episodes : int64 (K,), the learning-curve budgets
    curve_certified : float64 (seeds, K), certified value of the extracted controller at the
        initial state (the model's initial game state, automaton initial) along the curve
    """

    preset: str
    config: MinimaxQConfig
    seeds: tuple[int, ...]
    results: tuple[LearningResult, ...]
    certified: dict[str, NDArray[np.float64]]
    curve_episodes: NDArray[np.int64]
    curve_certified: NDArray[np.float64]


def preset_config(problem: Problem, preset: str, **changes: Any) -> MinimaxQConfig:
    """The configuration of ``preset`` for ``problem`` (``paper``: the model's hyperparameters,
    as ``secplan learn --preset paper``), with ``changes`` on top."""
    multi = problem.product.num_pairs > 1
    if preset == "paper":
        return MinimaxQConfig.from_hyperparameters(problem.model.hyper, preset_name="paper", multi_pair=multi,
                                                   **changes)
    return MinimaxQConfig.preset(preset, multi_pair=multi, **changes)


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
    >>> runs.certified["progress"].shape, runs.curve_certified.shape, runs.curve_episodes.tolist()
    ((2,), (2, 2), [2, 4])
    """
    cfg = preset_config(problem, preset, **changes)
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
    names = list(results[0].certified) if results else []
    certified = {n: np.array([float(r.certified[n][s0]) for r in results]) for n in names}
    episodes = results[0].curve["episodes"] if results else np.zeros(0, dtype=np.int64)
    curve = np.array([r.curve["certified"][:, s0] for r in results]).reshape(len(results), len(episodes))
    return PresetRuns(preset, cfg, tuple(int(s) for s in seeds), tuple(results), certified, episodes, curve)
