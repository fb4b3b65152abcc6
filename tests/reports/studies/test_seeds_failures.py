"""``run_seeds`` (what ``secplan reproduce`` runs on the Dask executor) keeps the cause of a
failed learning run: bad input is raised as itself (exit code 2), anything else is an internal
error that carries the worker's traceback."""

from __future__ import annotations

from pathlib import Path

import pytest

from secplan.learning.config import MinimaxQConfig
from secplan.models.model import ModelError
from secplan.reports.studies import ModelRef, TaskOutcome, seeds
from secplan.verify.problem.problem import load_problem

WORKER_TRACEBACK = 'Traceback (most recent call last):\n  File "worker.py", line 9, in run_learn_task\nZeroDivisionError: x\n'


@pytest.fixture(scope="module")
def problem():
    return load_problem("sequence")


def _failing(monkeypatch, exc: BaseException) -> list:
    seen = []

    def run_tasks(tasks, **kwargs):
        seen.append(kwargs)
        return [TaskOutcome(t, "failed", error=f"{type(exc).__name__}: {exc}", exception=exc,
                            traceback=WORKER_TRACEBACK) for t in tasks], {}

    monkeypatch.setattr(seeds, "run_tasks", run_tasks)
    return seen


def test_bad_input_in_a_worker_is_raised_as_itself(monkeypatch, problem, tmp_path):
    cause = ModelError("sequence.toml: no such file")
    seen = _failing(monkeypatch, cause)
    with pytest.raises(ModelError) as info:
        seeds.run_seeds(problem, ModelRef("sequence"), MinimaxQConfig(episodes=4, steps=8), [1, 2], tmp_path, 2, "dask")
    assert info.value is cause
    assert seen == [{}]  # the local cluster's size is the executor's default (dask.system.CPU_COUNT)


def test_a_bug_in_a_worker_is_an_internal_error_with_the_workers_traceback(monkeypatch, problem, tmp_path):
    _failing(monkeypatch, ZeroDivisionError("x"))
    with pytest.raises(RuntimeError) as info:
        seeds.run_seeds(problem, ModelRef("sequence"), MinimaxQConfig(episodes=4, steps=8), [1], tmp_path, 2, "dask")
    msg = str(info.value)
    assert msg.startswith(f"learning run {tmp_path / 'seed-0'} failed: ZeroDivisionError: x; the worker's traceback "
                          f"({Path(tmp_path / 'seed-0' / 'error.txt')}):\n")
    assert msg.endswith(WORKER_TRACEBACK)
