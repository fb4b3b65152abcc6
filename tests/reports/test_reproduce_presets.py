"""``secplan reproduce`` learns with both presets and shows them side by side; with the paper
budget its seeds run through the executor of ``secplan sweep``."""

from pathlib import Path

import numpy as np
import pytest

from secplan.reports.studies import ModelRef
from secplan.reports.studies.pipeline import Budget, compute, initial_state
from secplan.reports.tables import presets_table
from secplan.verify.evaluation import evaluate_controller
from secplan.verify.problem.problem import load_problem
from secplan.verify.problem.strategy_io import load_strategy

pytestmark = pytest.mark.slow

GRID = Path(__file__).resolve().parents[2] / "examples" / "goal_trap.toml"
TINY = dict(episodes=256, steps=64, seeds=2, checkpoints=2, storm_timeout=1.0, certified_budget=(256, 64))


@pytest.fixture(scope="module")
def problem():
    return load_problem(GRID)


def _compute(problem, out, **kw):
    return compute(problem, Budget("tiny", **{**TINY, **kw}), runs_dir=out, model_ref=ModelRef(str(GRID)))


def test_both_presets_certified_by_re_evaluating_their_strategy_files(problem, tmp_path):
    outcome = _compute(problem, tmp_path / "runs")
    assert [r.preset for r in outcome.presets] == ["paper", "certified"]
    paper, cert = outcome.presets
    assert cert.config["counterfactual"] is True and cert.extraction == "progress"
    assert paper.config["counterfactual"] is False and paper.extraction == "greedy"
    n0 = initial_state(problem)
    for r in outcome.presets:
        assert r.worst_case.shape == (2,) and r.curve_worst_case.shape == (2, 2)
        for k, run in enumerate(r.runs):
            # the strategy file of the run, evaluated again from disk, gives the reported value
            sf = load_strategy(tmp_path / run, problem.product)  # named relative to the report folder
            assert evaluate_controller(problem.product, sf.controller).values[n0] == pytest.approx(r.worst_case[k], abs=1e-12)
            assert r.curve_worst_case[k, -1] == pytest.approx(r.worst_case[k], abs=1e-12)
    # the game value bounds every learned controller; the table shows it with the median gap
    exact = float(outcome.exact.lower[n0])
    assert exact > 0.1 and np.all(paper.worst_case <= exact + 1e-9) and np.all(cert.worst_case <= exact + 1e-9)
    table = presets_table(outcome)
    assert [row[0] for row in table.rows] == ["paper", "certified"]
    assert table.rows[1][-1] == pytest.approx(exact - float(np.median(cert.worst_case)), abs=1e-12)


def test_dask_executor_gives_the_same_results_as_inline(problem, tmp_path):
    inline = _compute(problem, tmp_path / "inline", seeds=1)
    dask = _compute(problem, tmp_path / "dask", seeds=1, executor="dask")
    for a, b in zip(inline.presets, dask.presets):
        assert a.preset == b.preset
        assert np.array_equal(a.worst_case, b.worst_case) and np.array_equal(a.curve_worst_case, b.curve_worst_case)
    assert (tmp_path / "dask" / "certified" / "seed-0" / "result.json").is_file()  # written by the sweep's task
