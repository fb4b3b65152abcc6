"""Summaries never say more than the report. A Storm check that did not run for
a pair says "not checked" and why; a claim with no evidence is "not judged", never "holds"."""

import importlib.util
import types

import numpy as np

from secplan.models.grid import GridWorld
from secplan.reports.studies import pipeline
from secplan.reports.cases import judge_claims, learned_nothing, panel_modes
from secplan.reports.claims import check_high_alert
from secplan.reports.studies.pipeline import StormVerdict, StrategyPair
from secplan.reports.plots.modes import follow_word
from secplan.reports.reproduce import _tally
from secplan.verify.problem.problem import load_problem


def test_storm_summary_names_what_was_not_checked():
    s = StormVerdict("agrees", "...", 0.0, ("surrogate greedy",), ("exact optimal: Storm did not finish within 30 s",))
    line = s.summary()
    assert line.startswith("agrees for surrogate greedy")
    assert "not checked: exact optimal: Storm did not finish within 30 s" in line
    assert StormVerdict("timed out", "exact optimal: Storm did not finish").summary().startswith("not checked")


def test_storm_check_records_a_timed_out_pair(monkeypatch):
    """The `reproduce sequence` case: Storm timed out on the exact pair and agreed on another;
    the status line said "agrees" only."""
    problem = load_problem("surveillance")
    n = problem.product.num_states
    a = StrategyPair("exact optimal", np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64), np.zeros(n))
    b = StrategyPair("surrogate greedy", np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64), np.zeros(n))
    calls = iter([("timeout", None), ("ok", (np.zeros(n), np.ones(n, dtype=bool), 0.1))])
    monkeypatch.setattr(pipeline, "_call_with_timeout", lambda fn, args, t: next(calls))
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: object() if name == "stormpy" else real(name, *a))
    s = pipeline._storm_check(problem, [a, b], timeout=1.0)
    assert s.status == "agrees" and s.checked == ("surrogate greedy",)
    assert s.not_checked == ("exact optimal: Storm did not finish within 1 s",)
    assert "not checked: exact optimal" in s.summary()


def test_high_alert_with_no_attacked_cell_is_not_judged():
    w = GridWorld((1, 4), labels={(0, 0): {"a"}, (0, 3): {"e"}})
    ctrl = np.array([[2, 2, 2, 2]])
    c = check_high_alert(w, ctrl, ctrl.copy(), [(0, 0)], [(0, 3)], "learned, seed 0", "high alert")
    assert c.holds is None and c.verdict() == "not judged" and c.detail.startswith("not judged")


def test_tally_counts_not_judged_apart():
    mk = lambda h: types.SimpleNamespace(holds=h)  # noqa: E731
    assert _tally([mk(True), mk(None), mk(None), mk(False)]) == \
        "holds for 1, does not hold for 1, not judged for 2 of 4 strategy checks"
    assert "holds" not in _tally([mk(None)])


def test_claims_of_a_learner_that_learned_nothing_are_not_judged():
    problem = load_problem("sequence")
    P = problem.product
    n = P.num_states
    exact = StrategyPair("exact optimal", np.where(P.owner == 0, 0, -1), np.where(P.owner == 1, 0, -1),
                         np.random.default_rng(0).random(n))
    nothing = StrategyPair("learned, seed 0", exact.controller, exact.attacker, np.zeros(n), estimate=np.zeros(n))
    assert learned_nothing(nothing) and not learned_nothing(exact)
    outcome = types.SimpleNamespace(problem=problem, exact=exact, learned=(nothing,),
                                    pairs=lambda learned=None: [exact, nothing],
                                    tie_values=lambda pair: None)
    qs = {m.key: follow_word(P.dra, m.word) for m in panel_modes(problem.model)}
    claims = judge_claims(outcome, qs)
    mine = [c for c in claims if c.strategy.startswith("learned, seed 0")]
    assert mine and all(c.holds is None and c.verdict() == "not judged" for c in mine)
    assert any(c.holds is not None for c in claims if c.strategy.startswith("exact"))
