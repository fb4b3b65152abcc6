"""The case-study registry against docs/semantics.md §2.1 and the paper."""

import pytest

from secplan.models.casestudies import CASE_STUDIES, Hyperparameters, case_study
from secplan.models.grid import compile_grid

PAPER = "F(anomaly & X(anomaly & X F[0..1](attack & X F attack)))"


def test_registry_names():
    assert sorted(CASE_STUDIES) == ["sequence", "surveillance"]
    with pytest.raises(ValueError, match="unknown case study 'nope'; known: sequence, surveillance"):
        case_study("nope")


def test_surveillance_labels():
    w = case_study("surveillance").world
    assert w.shape == (7, 9) and w.slip == 0.2 and not w.obstacles and not w.absorbing
    assert w.initial == (2, 3)
    assert [c for c in w.cells() if "b" in w.label(c)] == [(2, 3)]
    assert [c for c in w.cells() if "c" in w.label(c)] == [(4, 3)]
    not_d = sorted(c for c in w.cells() if "d" not in w.label(c))
    assert not_d == sorted([(r, 0) for r in range(7)] + [(3, 5)])
    assert w.label((2, 3)) == {"b", "d"} and w.label((4, 3)) == {"c", "d"}
    assert w.label_names == ("b", "c", "d")


def test_sequence_labels():
    w = case_study("sequence").world
    assert w.shape == (7, 9) and w.slip == 0.2
    assert dict(w.labels) == {(0, 1): {"b"}, (0, 7): {"c"}, (3, 4): {"a"}, (6, 1): {"e"}, (6, 7): {"d"}}
    assert w.label(w.initial) == frozenset()  # the paper fixes no start; ours is unlabelled
    assert "does not fix" in case_study("sequence").description or "fixes no" in case_study("sequence").description


def test_formulas():
    s, q = case_study("surveillance"), case_study("sequence")
    assert s.phi_task == "GF b & GF c & FG d"
    assert q.phi_task == "F(b & F(c & F(d & F e))) & G !a"
    assert s.phi_ids == {"paper": PAPER, "reference": "F(anomaly & X anomaly & (X X attack | X X X attack))"}
    assert q.phi_ids == {
        "paper": PAPER,
        "reference": "F(anomaly & X anomaly & ((X X attack & X X X F attack) | (X X X attack & X X X X F attack)))",
    }


def test_hyperparameters_are_the_papers():
    h = case_study("surveillance").hyper
    assert h == case_study("sequence").hyper == Hyperparameters()
    assert (h.gamma, h.gamma_B, h.gamma_C) == (0.999, 0.99, 0.9)
    assert (h.episodes, h.steps) == (2**19, 2**10)
    for k in (0, 1, 1000, 2**13, 14745, 14746, 2**14, 2**19 - 1):
        ref = max(0.5 - k / 2**15, 0.05)  # the reference implementation's schedule
        assert h.alpha(k) == pytest.approx(ref, abs=1e-15) and h.epsilon(k) == pytest.approx(ref, abs=1e-15)
    assert h.alpha(14745) > 0.05 and h.alpha(14746) == 0.05


def test_hyperparameters_validate():
    with pytest.raises(ValueError, match="gamma_B"):
        Hyperparameters(gamma_B=1.0)
    with pytest.raises(ValueError, match="episodes"):
        Hyperparameters(episodes=0)


@pytest.mark.parametrize("name", ["surveillance", "sequence"])
def test_state_counts(name):
    c = compile_grid(case_study(name).world).game.counts()
    assert (c["controller"], c["attacker"], c["nature"]) == (63, 252, 1008)


@pytest.mark.requires_spot
def test_ids_variants_by_spot():
    import spot

    paper = spot.formula(PAPER)
    seq_ref = spot.formula(case_study("sequence").phi_ids["reference"])
    surv_ref = spot.formula(case_study("surveillance").phi_ids["reference"])
    # docs/semantics.md §2.1: the sequence's reference formula is equivalent to phi_ids; surveillance's is not
    assert spot.are_equivalent(paper, seq_ref)
    assert not spot.are_equivalent(paper, surv_ref)
    # it only drops the after-detection clause, so phi_ids implies it
    assert spot.translate(spot.formula_And([paper, spot.formula_Not(surv_ref)])).is_empty()
    # DRA sizes of docs/semantics.md §4 (Spot, deterministic, transition-based)
    for f, n in ((case_study("sequence").phi_task, 5), (surv_ref, 5), (seq_ref, 6)):
        assert spot.translate(f, "deterministic", "generic").num_states() == n
