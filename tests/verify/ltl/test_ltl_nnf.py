"""NNF and simplification are equivalences: checked with the lasso evaluator and with Spot."""

import pytest
from hypothesis import given, settings

from secplan_testkit.ltl_strategies import formulas, lassos
from secplan.verify.ltl.ast import FALSE, TRUE, size
from secplan.verify.ltl.lasso import holds
from secplan.verify.ltl.nnf import is_nnf, nnf
from secplan.verify.ltl.parser import parse
from secplan.verify.ltl.printer import to_spot, to_string
from secplan.verify.ltl.simplify import simplify


@given(formulas(), lassos())
def test_nnf_agrees_on_lassos(f, word):
    g = nnf(f)
    assert is_nnf(g)
    assert holds(g, *word) == holds(f, *word)


@given(formulas(), lassos())
def test_simplify_agrees_on_lassos(f, word):
    g = simplify(f)
    assert holds(g, *word) == holds(f, *word)
    assert size(g) <= size(f)


@given(formulas())
def test_simplify_is_idempotent_on_constants(f):
    g = simplify(f)
    assert g in (TRUE, FALSE) or not any(c in (TRUE, FALSE) for c in _all(g))


def _all(f):
    from secplan.verify.ltl.ast import subformulas
    return list(subformulas(f))


@pytest.mark.requires_spot
@settings(max_examples=200)
@given(formulas())
def test_nnf_and_simplify_equivalent_by_spot(f):
    import spot
    ref = spot.formula(to_spot(f))
    assert spot.are_equivalent(spot.formula(to_spot(nnf(f))), ref)
    assert spot.are_equivalent(spot.formula(to_spot(simplify(f))), ref)


@pytest.mark.parametrize("text, expected", [
    ("!(a U b)", "!a R !b"),
    ("!(a R b)", "!a U !b"),
    ("!(a W b)", "!a M !b"),
    ("!(a M b)", "!a W !b"),
    ("!X[2] a", "X[2]!a"),
    ("!G[1..2] a", "F[1..2]!a"),
    ("!(a -> b)", "a & !b"),
    ("!!a", "a"),
    ("!GF a", "FG!a"),
])
def test_nnf_cases(text, expected):
    assert to_string(nnf(parse(text))) == expected


@pytest.mark.parametrize("text, expected", [
    ("a U false", "false"), ("false U a", "a"), ("true U a", "F a"), ("a R true", "true"),
    ("false R a", "G a"), ("a W false", "G a"), ("true W a", "true"), ("a M true", "F a"),
    ("false M a", "false"), ("true M a", "a"), ("a & !a & b", "false"), ("a | b | !a", "true"),
    ("a & b & a", "a & b"), ("X[0] a", "a"), ("F[0..0] a", "a"), ("G[2..3] true", "true"),
    ("F F a", "F a"), ("G G a", "G a"), ("G F G a", "FG a"), ("a -> false", "!a"),
    ("true <-> a", "a"), ("a xor true", "!a"), ("a xor a", "false"), ("a U a", "a"),
])
def test_simplify_cases(text, expected):
    assert to_string(simplify(parse(text))) == expected


def test_nnf_shares_operands_of_equiv():
    """<-> doubles its operands in NNF; sharing keeps the DAG linear in a chain of them."""
    g = nnf(parse(" <-> ".join(f"p{i}" for i in range(30))))
    from secplan.verify.ltl.ast import subformulas
    assert len(list(subformulas(g))) < 1000
