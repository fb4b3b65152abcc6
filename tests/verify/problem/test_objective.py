"""resolve_objective: formula vs automaton vs the model's own, label checks, messages with origin and column."""

from types import SimpleNamespace

import pytest

from secplan.verify.automata.dra import DRA, Edge, inf_bit
from secplan.verify.ltl.parser import parse
from secplan.verify.problem.objective import ObjectiveError, resolve_objective


def stand_in(formula="GF a", ap=("a", "b"), origin="spec.toml line 3 (formulas.task)"):
    return SimpleNamespace(name="toy", game=SimpleNamespace(ap=ap), formula=formula, formula_origin=origin)


def buchi_gf_a() -> DRA:
    """GF a: one state, a-edges in B_0."""
    return DRA(("a",), 0, 1, ((Edge(((1, 0),), 0, inf_bit(0)), Edge(((0, 1),), 0, 0)),))


@pytest.fixture
def fake_translate(monkeypatch):
    calls = []

    def translate(formula, backend="own", **kw):
        calls.append((formula, backend))
        return buchi_gf_a()

    from secplan.verify.problem import objective

    monkeypatch.setattr(objective, "translate", translate)
    return calls


def test_model_formula_is_parsed_and_translated(fake_translate):
    o = resolve_objective(stand_in())
    assert o.text == "GF a" and o.formula == parse("GF a")
    assert o.origin == "spec.toml line 3 (formulas.task)"
    assert o.dra.num_states == 1
    assert fake_translate == [("GF a", "own")]


def test_explicit_formula_overrides_and_backend_passes(fake_translate):
    o = resolve_objective(stand_in(), formula="F b", backend="spot")
    assert o.text == "F b" and o.origin == "--formula"
    assert fake_translate == [("F b", "spot")]


def test_parse_error_names_origin_and_column(fake_translate):
    with pytest.raises(ObjectiveError) as ei:
        resolve_objective(stand_in(formula="GF a & (b"))
    msg = str(ei.value)
    assert "spec.toml line 3 (formulas.task)" in msg and "column 10" in msg and "')'" in msg
    assert fake_translate == []


def test_unknown_label(fake_translate):
    with pytest.raises(ObjectiveError, match=r"unknown label 'x' in formula \(--formula\); "
                                             r"the model's propositions are a, b"):
        resolve_objective(stand_in(), formula="F x")


def test_no_formula():
    with pytest.raises(ObjectiveError, match="no objective formula.*--formula"):
        resolve_objective(stand_in(formula=None))


def test_formula_and_automaton_together():
    with pytest.raises(ObjectiveError, match="not both"):
        resolve_objective(stand_in(), formula="F a", automaton_path="x.hoa")


def test_automaton_file(tmp_path):
    from secplan.verify.automata.hoa import save_hoa
    p = tmp_path / "gfa.hoa"
    save_hoa(buchi_gf_a(), p)
    o = resolve_objective(stand_in(formula=None), automaton_path=str(p))
    assert o.formula is None and o.text is None and o.origin == f"automaton file {p}"
    assert o.dra.num_states == 1 and o.dra.step(0, {"a"}) == (0, inf_bit(0))
    with pytest.raises(ObjectiveError, match="unknown label 'a' in automaton"):
        resolve_objective(stand_in(ap=("b",)), automaton_path=str(p))


def test_missing_automaton_file(tmp_path):
    with pytest.raises(OSError):
        resolve_objective(stand_in(), automaton_path=str(tmp_path / "none.hoa"))


@pytest.mark.requires_spot
def test_real_case_study_with_spot_backend():
    """docs/semantics.md §4: the paper phi_ids (equivalent to ids2) | surveillance task: 11 states, one pair."""
    from secplan.models.model import load_model
    m = load_model("surveillance")
    o = resolve_objective(m, backend="spot")
    assert o.formula is not None and {"anomaly", "attack", "b", "c", "d"} == set(o.dra.ap)
    assert o.dra.num_pairs == 1 and o.dra.num_states == 11
    assert "surveillance" in o.origin
    with pytest.raises(ObjectiveError, match="unknown label 'zz'.*anomaly"):
        resolve_objective(m, formula="F zz", backend="spot")
