"""Printers: round trip through the parser, Spot's reading, Storm's fully parenthesised form."""

import pytest
from hypothesis import given

from secplan_testkit.ltl_strategies import formulas
from secplan.verify.ltl.ast import And, Atom, Next, Until, expand_bounded
from secplan.verify.ltl.parser import parse
from secplan.verify.ltl.printer import quote_atom, to_spot, to_storm, to_string


@given(formulas(max_leaves=10))
def test_round_trip(f):
    assert parse(to_string(f)) == f
    assert parse(to_spot(f)) == f


@pytest.mark.parametrize("name", ["a", "Foo", "X1", "x y", "U", "true", "xor", "1a", "G_b", "a.b"])
def test_atom_names_round_trip(name):
    f = And((Atom(name), Next(Atom(name))))
    assert parse(to_string(f)) == f
    assert quote_atom(name, always=True) == f'"{name}"'


@pytest.mark.parametrize("text, expected", [
    ("GF b & GF c & FG d", "GF b & GF c & FG d"),
    ("F(b & F(c & F(d & F e))) & G !a", "F(b & F(c & F(d & F e))) & G!a"),
    ("F(anomaly & X(anomaly & X F<=1(attack & X F attack)))",
     "F(anomaly & X(anomaly & XF[0..1](attack & XF attack)))"),
    ("(a U b) U c", "(a U b) U c"),
    ("a -> (b -> c)", "a -> b -> c"),
    ("(a -> b) -> c", "(a -> b) -> c"),
    ("(a xor b) xor c", "a xor b xor c"),
    ("a xor (b xor c)", "a xor (b xor c)"),
    ("!(a & b)", "!(a & b)"),
])
def test_to_string_minimal_parentheses(text, expected):
    assert to_string(parse(text)) == expected


@pytest.mark.requires_spot
@given(formulas(max_leaves=10))
def test_spot_reads_the_same_formula(f):
    """Spot parses to_spot(f) and to_string(f) into the same formula as its own parse of the expansion."""
    import spot
    g = spot.formula(to_spot(f))
    assert spot.are_equivalent(g, spot.formula(to_spot(expand_bounded(f))))
    assert spot.formula(to_string(f)) == g


def test_to_storm_parenthesises_every_operand():
    text = to_storm(parse("X u & p"))
    assert text == '(X ("u")) & ("p")'
    assert to_storm(Until(Atom("a"), Atom("b"))) == '("a") U ("b")'


@pytest.mark.requires_spot
@given(formulas(max_leaves=8))
def test_to_storm_is_equivalent(f):
    """Storm's text, read by Spot (fully parenthesised, so precedence does not matter), is equivalent."""
    import spot
    storm_text = to_storm(f)
    assert all(op not in storm_text for op in ("->", "<->", "xor", " R ", " W ", " M ", "["))
    assert spot.are_equivalent(spot.formula(storm_text), spot.formula(to_spot(f)))


@pytest.mark.requires_stormpy
@pytest.mark.parametrize("text", ["X u & p", "G(a -> F b) & (a W b)", "F<=2 a | a M b"])
def test_storm_parses_to_storm_output(text):
    import stormpy
    props = stormpy.parse_properties(f"P=? [ {to_storm(parse(text))} ]")
    assert len(props) == 1


def test_deep_formulas_do_not_recurse():
    """Expanded bounded operators are thousands of levels deep; every pass is iterative."""
    from secplan.verify.ltl.lasso import holds
    from secplan.verify.ltl.nnf import nnf
    from secplan.verify.ltl.simplify import simplify
    f = parse("G(a -> F[0..800] b) & X[3000] !c")
    g = expand_bounded(f)
    assert parse(to_string(g)) == g
    for h in (nnf(g), simplify(g)):
        assert holds(h, [{"a"}], [set(), {"b"}]) and not holds(h, [{"a"}], [set()])
    assert to_storm(g).count("X") == 3000 + 800
