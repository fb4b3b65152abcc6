"""IDS formulas (equivalence with the strings of docs/semantics.md §2.1) and the window-IDS analysis."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from secplan.models.casestudies import case_study
from secplan.verify.ltl.ast import And, Atom, Or, Until, atoms
from secplan.verify.ltl.ids import (
    after_detection, alarm, combine, detect, ids_formula, paper_ids, win,
)
from secplan.verify.ltl.ids_analysis import (
    analyse_window_ids, expected_steps_to_first_alarm, simulate_first_alarm,
    window_false_alarm_probability,
)
from secplan.verify.ltl.lasso import holds
from secplan.verify.ltl.parser import parse
from secplan.verify.ltl.printer import to_spot

# the case studies' formula strings (docs/semantics.md §2.1, models/casestudies.py), checked against the builders
PAPER = case_study("surveillance").phi_ids["paper"]
REF_SURV = case_study("surveillance").phi_ids["reference"]
REF_SEQ = case_study("sequence").phi_ids["reference"]

IDS_APS = ("anomaly", "attack")
ids_letters = st.frozensets(st.sampled_from(IDS_APS))
ids_lassos = st.tuples(st.lists(ids_letters, max_size=8), st.lists(ids_letters, min_size=1, max_size=4))


def test_paper_ids_is_the_design_formula():
    assert paper_ids() == parse(PAPER)
    assert ids_formula("paper", "surveillance") == parse(PAPER)
    assert ids_formula("paper", "sequence") == parse(PAPER)
    assert parse(case_study("sequence").phi_ids["paper"]) == paper_ids()


@given(ids_lassos)
def test_variants_agree_with_design_strings_on_lassos(word):
    assert holds(ids_formula("reference", "surveillance"), *word) == holds(parse(REF_SURV), *word)
    assert holds(ids_formula("reference", "sequence"), *word) == holds(parse(REF_SEQ), *word)
    assert holds(paper_ids(), *word) == holds(parse(REF_SEQ), *word)


@pytest.mark.requires_spot
@pytest.mark.parametrize("ours, text", [
    (lambda: paper_ids(), PAPER), (lambda: paper_ids(), REF_SEQ),
    (lambda: ids_formula("reference", "surveillance"), REF_SURV),
    (lambda: ids_formula("reference", "sequence"), REF_SEQ),
])
def test_variants_equivalent_by_spot(ours, text):
    import spot
    assert spot.are_equivalent(spot.formula(to_spot(ours())), spot.formula(text))


@pytest.mark.requires_spot
def test_paper_and_reference_surveillance_differ():
    """Without the after-detection clause the formula is strictly weaker (a single attack suffices)."""
    import spot
    p, r = spot.formula(PAPER), spot.formula(REF_SURV)
    assert not spot.are_equivalent(p, r)
    assert spot.contains(r, p)   # L(paper) is a subset of L(reference)


def test_alarm_counts_consecutive_anomalies_for_m0():
    u, e = frozenset({"anomaly"}), frozenset()
    f = alarm([0])
    assert holds(f, [e, u, u], [e])
    assert not holds(f, [], [u, e])           # anomalies forever, never two in a row
    g = alarm([1])                            # the second within 2 steps
    assert holds(g, [], [u, e])
    assert not holds(g, [], [u, e, e])
    h = alarm([0, 0])                         # three in a row
    assert holds(h, [u, u, u], [e]) and not holds(h, [], [u, u, e])
    assert alarm([]) == parse("F anomaly")


def test_detect_window():
    m, e = frozenset({"attack"}), frozenset()
    assert holds(detect(1), [e, e, m], [e]) and holds(detect(1), [e, m], [e])
    assert not holds(detect(1), [m, e, e], [e])          # the present step does not count
    assert not holds(detect(1), [e, e, e, m], [e])


def test_after_detection_requires_a_later_attack():
    u, m, e = frozenset({"anomaly"}), frozenset({"attack"}), frozenset()
    word_once = ([u, u, m], [e])
    word_twice = ([u, u, m, e, m], [e])
    assert holds(ids_formula("reference", "surveillance"), *word_once)
    assert not holds(paper_ids(), *word_once)
    assert holds(paper_ids(), *word_twice)
    assert after_detection(parse("attack")) == parse("attack & X F attack")


def test_combine_rejects_other_shapes():
    with pytest.raises(ValueError, match="Until"):
        combine(Until(Atom("a"), Atom("anomaly")), detect(1))


def test_win_and_names():
    task = parse("GF b & GF c & FG d")
    f = win(paper_ids(), task)
    assert f == Or((paper_ids(), task)) and atoms(f) == {"anomaly", "attack", "b", "c", "d"}
    assert atoms(paper_ids(2, 3, anomaly="u", attack="m")) == {"u", "m"}
    with pytest.raises(ValueError, match="variant"):
        ids_formula("strict")
    with pytest.raises(ValueError, match="window"):
        alarm([-1])
    assert And((Atom("x"), Atom("y"))) == parse("x & y")


# ---- analysis

def test_paper_false_alarm_probability():
    assert window_false_alarm_probability(4, 1, 0.1) == pytest.approx(1 - 0.9**4 - 4 * 0.1 * 0.9**3)
    assert round(window_false_alarm_probability(4, 1, 0.1), 4) == 0.0523


def test_paper_expected_steps():
    r = analyse_window_ids(4, 1, 0.1)
    assert r.status == "ok" and r.chain_states == 4
    assert r.expected_steps_to_alarm == pytest.approx(46.900369, abs=1e-5)
    assert round(r.expected_steps_to_alarm) == 47


@pytest.mark.parametrize("w, k, p, expected", [
    (1, 0, 0.25, 4.0),                       # first anomaly: geometric, 1 / p
    (5, 0, 0.2, 5.0),                        # K = 0: any anomaly raises the alarm
    (2, 1, 0.1, (1 + 0.1) / 0.1**2),         # two consecutive anomalies: (1 + p) / p^2
    (3, 2, 0.5, (1 + 0.5 + 0.25) / 0.125),   # three consecutive: (1 + p + p^2) / p^3
    (3, 1, 1.0, 2.0),                        # always anomalous: alarm at step K + 1
])
def test_expected_steps_closed_forms(w, k, p, expected):
    assert expected_steps_to_first_alarm(w, k, p) == pytest.approx(expected, rel=1e-9)


def test_no_alarm_possible():
    assert expected_steps_to_first_alarm(4, 1, 0.0) == math.inf
    r = analyse_window_ids(3, 3, 0.5)
    assert r.status == "never" and r.false_alarm_probability == 0.0 and math.isinf(r.expected_steps_to_alarm)


@pytest.mark.parametrize("w, k, p", [(4, 1, 0.1), (6, 2, 0.15)])
def test_expected_steps_monte_carlo(w, k, p):
    t = simulate_first_alarm(w, k, p, np.random.default_rng(20210530), runs=20_000, max_steps=1500)
    assert (t <= 1500).all()
    exact = expected_steps_to_first_alarm(w, k, p)
    se = t.std() / math.sqrt(len(t))
    assert abs(t.mean() - exact) < 4 * se


def test_false_alarm_monte_carlo():
    rng = np.random.default_rng(7)
    windows = rng.random((200_000, 4)) < 0.1
    freq = (windows.sum(axis=1) > 1).mean()
    assert abs(freq - window_false_alarm_probability(4, 1, 0.1)) < 4 * math.sqrt(0.0523 * 0.9477 / 200_000)


@pytest.mark.parametrize("w, k, p, msg", [
    (0, 1, 0.1, "window"), (4, -1, 0.1, "anomalies"), (4, 1, 1.5, r"\[0, 1\]"),
    (4, 1, -0.1, r"\[0, 1\]"), (4, 1, float("nan"), r"\[0, 1\]"), (2.5, 1, 0.1, "window"),
])
def test_bad_input(w, k, p, msg):
    with pytest.raises(ValueError, match=msg):
        analyse_window_ids(w, k, p)


def test_chain_limit():
    with pytest.raises(ValueError, match="over the limit"):
        expected_steps_to_first_alarm(200, 100, 0.1)


def _window_brute(word, w, k):
    """Some window of w consecutive steps of the lasso has more than k anomalies (unrolled)."""
    u, v = word
    n = len(u) + len(v)
    seq = list(u) + list(v) * (w + n)
    return any(sum("anomaly" in seq[t + i] for i in range(w)) > k for t in range(n))


@given(ids_lassos, st.integers(1, 5), st.integers(0, 3))
def test_window_alarm_semantics(word, w, k):
    from secplan.verify.ltl.ids import window_alarm
    assert holds(window_alarm(w, k), *word) == _window_brute(word, w, k)


@given(ids_lassos, st.integers(2, 6))
def test_window_alarm_k1_is_nested_alarm(word, w):
    from secplan.verify.ltl.ids import window_alarm
    assert holds(window_alarm(w, 1), *word) == holds(alarm([w - 2]), *word)


@pytest.mark.requires_spot
@pytest.mark.parametrize("w", [2, 3, 4, 5])
def test_window_alarm_k1_equivalent_by_spot(w):
    import spot
    from secplan.verify.ltl.ids import window_alarm
    assert spot.are_equivalent(spot.formula(to_spot(window_alarm(w, 1))), spot.formula(to_spot(alarm([w - 2]))))


def test_window_alarm_limits():
    from secplan.verify.ltl.ast import FALSE
    from secplan.verify.ltl.ids import window_alarm
    assert window_alarm(2, 2) == FALSE
    with pytest.raises(ValueError, match="over the limit"):
        window_alarm(60, 10)
    with pytest.raises(ValueError, match="window"):
        window_alarm(0, 1)
