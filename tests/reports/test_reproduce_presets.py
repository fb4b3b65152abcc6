"""``secplan reproduce`` learns with both presets and shows them side by side; with the paper
budget its seeds run through the executor of ``secplan sweep``."""

from pathlib import Path

import numpy as np
import pytest

from secplan.reports.studies import ModelRef
from secplan.reports.studies.pipeline import NOT_SENT, Budget, compute, initial_state
from secplan.reports.tables import headline, presets_table, results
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


def test_learned_is_the_certified_preset_and_the_paper_recipe_is_beside_it(problem, tmp_path):
    """Every place that says "learned" shows the certified preset (the default of secplan learn);
    the paper preset's controllers are the "paper recipe"; Storm names every one of them."""
    outcome = _compute(problem, tmp_path / "runs")
    paper, cert = outcome.presets
    n0 = initial_state(problem)
    assert [p.name for p in outcome.learned] == ["learned, seed 0", "learned, seed 1"]
    assert [p.name for p in outcome.paper_recipe] == ["paper recipe, seed 0", "paper recipe, seed 1"]
    for pairs, preset in ((outcome.learned, cert), (outcome.paper_recipe, paper)):
        for k, pair in enumerate(pairs):
            # the pair's controller is the one of the preset's strategy file, and so is its value
            sf = load_strategy(tmp_path / preset.runs[k], problem.product)
            assert np.array_equal(pair.controller, sf.controller)
            assert pair.lower[n0] == pytest.approx(preset.worst_case[k], abs=1e-12)
    assert np.array_equal(outcome.curve.worst_case, cert.curve_worst_case)
    assert outcome.extra["learning"]["runs"] == ["runs/certified/seed-0", "runs/certified/seed-1"]
    assert outcome.extra["learning"]["paper_recipe"]["runs"] == ["runs/seed-0", "runs/seed-1"]
    # the headline and results.csv call the certified preset's values "learned"
    rows = dict(headline(outcome).rows)
    v = cert.worst_case
    assert rows["learned (certified preset): certified value, mean (min, max) of 2 seeds"] == (
        f"{v.mean():.4f} ({v.min():.4f}, {v.max():.4f})")
    w = paper.worst_case
    assert rows["paper recipe (paper preset): certified value, mean (min, max) of 2 seeds"] == (
        f"{w.mean():.4f} ({w.min():.4f}, {w.max():.4f})")
    table = results(outcome)
    cell = table.rows[[r[:2] for r in table.rows].index(("0", "0"))]
    s0 = problem.model.grid.layout.controller_state((0, 0))
    i = problem.product.index.encode(s0, int(problem.product.dra.initial))
    col = dict(zip(table.columns, cell))
    assert col["learned_certified"] == pytest.approx(np.mean([p.lower[i] for p in outcome.learned]), abs=1e-12)
    assert col["paper_recipe_certified"] == pytest.approx(np.mean([p.lower[i] for p in outcome.paper_recipe]), abs=1e-12)
    # every strategy is either checked by Storm or listed as not checked with its reason
    storm = outcome.storm
    named = list(storm.checked) + [n.split(": ")[0] for n in storm.not_checked]
    assert sorted(named) == sorted(p.name for p in outcome.pairs() + list(outcome.paper_recipe))
    assert f"learned, seed 1: {NOT_SENT}" in storm.not_checked
    assert f"paper recipe, seed 1: {NOT_SENT}" in storm.not_checked


def test_dask_executor_gives_the_same_results_as_inline(problem, tmp_path):
    inline = _compute(problem, tmp_path / "inline", seeds=1)
    dask = _compute(problem, tmp_path / "dask", seeds=1, executor="dask")
    for a, b in zip(inline.presets, dask.presets):
        assert a.preset == b.preset
        assert np.array_equal(a.worst_case, b.worst_case) and np.array_equal(a.curve_worst_case, b.curve_worst_case)
    assert (tmp_path / "dask" / "certified" / "seed-0" / "result.json").is_file()  # written by the sweep's task
