"""Parser: Spot's precedence and syntax, error columns, limits."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from secplan.verify.ltl.ast import (
    FALSE, TRUE, And, Atom, BoundedFinally, BoundedGlobally, Equiv, Finally, Globally, Implies,
    FalseF, Next, NextN, Not, Or, Release, StrongRelease, TrueF, Until, WeakUntil, Xor,
    expand_bounded, subformulas,
)
from secplan.verify.ltl.parser import ParseError, parse
from secplan.verify.ltl.printer import to_spot, to_string

a, b, c, d = (Atom(x) for x in "abcd")

CASES = [
    ("a -> b -> c", Implies(a, Implies(b, c))),
    ("a <-> b -> c", Equiv(a, Implies(b, c))),
    ("a -> b <-> c", Implies(a, Equiv(b, c))),
    ("a xor b -> c", Implies(Xor(a, b), c)),
    ("a xor b xor c", Xor(Xor(a, b), c)),
    ("a | b xor c", Or((a, Xor(b, c)))),
    ("a & b xor c", Xor(And((a, b)), c)),
    ("a xor b | c", Or((Xor(a, b), c))),
    ("a | b & c", Or((a, And((b, c))))),
    ("a & b U c", And((a, Until(b, c)))),
    ("a U b U c", Until(a, Until(b, c))),
    ("a U b W c", Until(a, WeakUntil(b, c))),
    ("a W b M c", WeakUntil(a, StrongRelease(b, c))),
    ("a R b", Release(a, b)),
    ("a V b", Release(a, b)),
    ("!a U b", Until(Not(a), b)),
    ("X a U b", Until(Next(a), b)),
    ("F a & b", And((Finally(a), b))),
    ("G a -> b", Implies(Globally(a), b)),
    ("GFa", Globally(Finally(a))),
    ("Foo", Finally(Atom("oo"))),
    ('"Foo"', Atom("Foo")),
    ("X1", Atom("X1")),
    ("Xtrue", Next(TRUE)),
    ("aUb", Atom("aUb")),
    ("x.y & _q1", And((Atom("x.y"), Atom("_q1")))),
    ('"foo bar" | "U"', Or((Atom("foo bar"), Atom("U")))),
    ("1 & 0 | True | FALSE", Or((And((TRUE, FALSE)), TRUE, FALSE))),
    ("a && b || ~c", Or((And((a, b)), Not(c)))),
    ("a => b <=> c ^ d", Implies(a, Equiv(b, Xor(c, d)))),
    ("a & (b & c)", And((a, b, c))),
    ("X[3] a", NextN(3, a)),
    ("X [2] a U b", Until(NextN(2, a), b)),
    ("F[2..4] a", BoundedFinally(2, 4, a)),
    ("F [ 0 : 1 ] a", BoundedFinally(0, 1, a)),
    ("G[1..3]a", BoundedGlobally(1, 3, a)),
    ("F<=2 a", BoundedFinally(0, 2, a)),
    ("G<=2 a", BoundedGlobally(0, 2, a)),
    ("F[2..] a", NextN(2, Finally(a))),
    ("G[0..$] a", Globally(a)),
    ("X!a", Next(Not(a))),
    ("!X a", Not(Next(a))),
    ("((a))", a),
]


@pytest.mark.parametrize("text, expected", CASES)
def test_parse_cases(text, expected):
    assert parse(text) == expected


# texts whose reading in Spot differs from ours only in the cases we reject on purpose
SPOT_TEXTS = [t for t, _ in CASES if "<=" not in t.replace("<=>", "")] + [
    "GFb & GFc & FGd", "F(b & F(c & F(d & F e))) & G !a",
    "F(anomaly & X(anomaly & X F[0..1](attack & X F attack)))",
    "a U b R c -> d xor a | !b & X c W d", "!a -> b M c U d", "X[2]X a U F[1..2] b",
]


@pytest.mark.requires_spot
@pytest.mark.parametrize("text", SPOT_TEXTS)
def test_parse_agrees_with_spot(text):
    import spot
    ours = parse(text)
    assert spot.formula(to_spot(ours)) == spot.formula(text)
    if not any(isinstance(g, (TrueF, FalseF)) for g in subformulas(ours)):  # Spot folds constants
        assert canon(expand_bounded(ours)) == canon(from_spot(spot.formula(text)))


def from_spot(f):
    """Our AST of a spot.formula, read node by node (independent of any printer)."""
    import spot
    k = f.kind()
    kids = [from_spot(f[i]) for i in range(f.size())]
    if k == spot.op_tt:
        return TRUE
    if k == spot.op_ff:
        return FALSE
    if k == spot.op_ap:
        return Atom(f.ap_name())
    simple = {spot.op_Not: Not, spot.op_X: Next, spot.op_F: Finally, spot.op_G: Globally,
              spot.op_Implies: Implies, spot.op_Equiv: Equiv, spot.op_Xor: Xor, spot.op_U: Until,
              spot.op_R: Release, spot.op_W: WeakUntil, spot.op_M: StrongRelease}
    if k in simple:
        return simple[k](*kids)
    if k == spot.op_And:
        return And(tuple(kids))
    if k == spot.op_Or:
        return Or(tuple(kids))
    raise AssertionError(f"unexpected Spot operator in {f}")


def canon(f):
    """Sort the arguments of commutative nodes, as Spot does, so trees can be compared."""
    from secplan.verify.ltl.ast import children, map_formula, with_children
    def fn(g, cs):
        if isinstance(g, (And, Or)):
            return type(g)(tuple(sorted(cs, key=repr)))
        if isinstance(g, (Xor, Equiv)):
            return type(g)(*sorted(cs, key=repr))
        return with_children(g, cs) if cs != children(g) else g
    return map_formula(f, fn)


@pytest.mark.requires_spot
def test_parse_spot_random_formulas():
    """Spot prints random formulas with its minimal parentheses; we must read the same tree."""
    import spot
    n = 0
    for f in spot.randltl(["a", "b", "c"], n=1000, seed=11, tree_size=(3, 25)):
        text = f.to_str()
        ours = parse(text)
        if spot.formula(text) != f:  # Spot's parser folded constants
            continue
        assert canon(expand_bounded(ours)) == canon(from_spot(spot.formula(text))), text
        assert spot.formula(to_spot(ours)) == spot.formula(text), text
        n += 1
    assert n > 900


def test_paper_bounded_eventually_includes_present():
    assert expand_bounded(parse("F<=1 a")) == Or((a, Next(a)))


@pytest.mark.parametrize("text, column, expected", [
    ("a & (b", 7, "')'"),
    ("a &", 4, "a formula"),
    ("a b", 3, "a binary operator or end of formula"),
    ("F[3..1] a", 3, "a lower bound of at most 1"),
    ("F[1 2] a", 5, "'..' or ':'"),
    ("X[a] b", 3, "a number"),
    ('a | "b', 5, "a closing"),
    ("a # b", 3, "an operator"),
    ("", 1, "a formula"),
    ("F[0..99999] a", 6, "a bound of at most"),
    ("a & )", 5, "a formula"),
])
def test_parse_errors_name_column_and_expected(text, column, expected):
    with pytest.raises(ParseError) as ei:
        parse(text)
    assert ei.value.column == column
    assert expected in ei.value.expected
    assert f"column {column}" in str(ei.value)


def test_parse_error_is_value_error():
    assert issubclass(ParseError, ValueError)


def test_deep_nesting_is_an_error_not_a_crash():
    text = "(" * 5000 + "a" + ")" * 5000
    with pytest.raises(ParseError, match="nested parentheses"):
        parse(text)
    assert parse("(" * 900 + "a" + ")" * 900) == a
    assert parse("a -> (" * 900 + "b" + ")" * 900).__class__ is Implies


def test_long_chains_parse_without_recursion():
    n = 5000
    f = parse(" U ".join(["a"] * n))
    depth = 0
    while isinstance(f, Until):
        f, depth = f.right, depth + 1
    assert depth == n - 1
    g = parse("X " * n + "a")
    assert g.__class__ is Next
    assert len(parse(" & ".join(f"p{i}" for i in range(n))).args) == n


@settings(max_examples=50)
@given(st.text(alphabet="ab&|!()XFGU[]0123.<=->\" ", max_size=20))
def test_parse_never_crashes(text):
    """Any text parses or raises ParseError; what parses prints back to the same formula."""
    try:
        f = parse(text)
    except ParseError:
        return
    assert parse(to_string(f)) == f
