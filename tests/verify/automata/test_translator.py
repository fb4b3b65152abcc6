"""The own LTL -> DRA translator (verify/automata/translator): case-study sizes (docs/semantics.md §4), the lasso
evaluator as oracle (no Spot), Spot language equivalence, one pair where Spot finds one, limits."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from secplan_testkit.ltl_strategies import formulas, lassos
from secplan.verify.automata.dra import DRA, Edge
from secplan.verify.automata.hoa import from_hoa, to_hoa
from secplan.verify.ltl import parse, to_spot
from secplan.verify.ltl.lasso import holds
from secplan.verify.automata.translate import translate
from secplan.verify.automata.translator import TranslationLimit, translate_own

IDS1 = "F(anomaly & X anomaly & (X X attack | X X X attack))"
IDS2 = "F(anomaly & X(anomaly & X F<=1(attack & X F attack)))"
IDS2_REF = "F(anomaly & X anomaly & ((X X attack & X X X F attack) | (X X X attack & X X X X F attack)))"
TASK1 = "GF b & GF c & FG d"
TASK2 = "F(b & F(c & F(d & F e))) & G !a"
# docs/semantics.md §4: Spot 2.13's one-pair sizes, completed
CASES = [(TASK1, 2), (TASK2, 6), (IDS1, 5), (IDS2, 6), (IDS2_REF, 6),
         (f"({IDS1}) | ({TASK1})", 9), (f"({IDS1}) | ({TASK2})", 25),
         (f"({IDS2}) | ({TASK1})", 11), (f"({IDS2}) | ({TASK2})", 31),
         (f"({IDS2_REF}) | ({TASK1})", 11), (f"({IDS2_REF}) | ({TASK2})", 31)]


@pytest.mark.parametrize("formula, states", CASES)
def test_case_study_sizes_and_one_pair(formula, states):
    a = translate(formula)
    a.check()
    assert (a.num_states, a.num_pairs) == (states, 1)


def test_case_study_words():
    """Hand-made words: the IDS fires on two anomalies followed by an attack within two steps."""
    a = translate(f"({IDS1}) | ({TASK2})")
    u, m = "anomaly", "attack"
    assert a.accepts_lasso([{u}, {u}, set(), {m}], [set()])            # XXX attack
    assert not a.accepts_lasso([{u}, {u}, set(), set(), {m}], [set()])  # too late
    assert a.accepts_lasso([{"b"}, {"c"}, {"d"}, {"e"}], [set()])      # the task
    assert not a.accepts_lasso([{"b"}, {"c"}, {"a"}, {"d"}, {"e"}], [set()])  # entered a
    b = translate(TASK1)
    assert b.accepts_lasso([], [{"b", "d"}, {"c", "d"}])
    assert not b.accepts_lasso([], [{"b", "d"}, {"c"}])
    assert not b.accepts_lasso([], [{"b", "d"}, {"d"}])


@settings(max_examples=200)
@given(formulas(max_leaves=9), st.lists(lassos(), min_size=4, max_size=4))
def test_translator_agrees_with_lasso_evaluator(f, words):
    a = translate_own(f)
    for u, v in words:
        assert a.accepts_lasso(u, v) == holds(f, u, v), (str(f), u, v)


@pytest.mark.slow
@pytest.mark.requires_spot
@settings(max_examples=200)
@given(formulas(max_leaves=10))
def test_translator_equivalent_to_spot(f):
    import spot

    a = translate_own(f)
    a.check()
    ours = spot.automaton(to_hoa(a))
    theirs = spot.translate(to_spot(f), "deterministic")
    if not spot.are_equivalent(ours, theirs):
        w = ours.exclusive_word(theirs)
        pytest.fail(f"{f}: not equivalent to Spot; a word in exactly one language: {w}")


@pytest.mark.slow
@pytest.mark.requires_spot
@pytest.mark.parametrize("formula", [
    "GF a & FG b", "G(a -> F b)", "(F a & G b) | (GF c & FG !a)",
    "a U (b & G F c)", "G(a | X F b) & F G(c -> X c)", "FG a | FG b", "GF a | GF b",
])
def test_one_pair_when_spot_finds_one(formula):
    import spot

    dpa = spot.reduce_parity(spot.translate(formula, "parity min odd", "deterministic"))
    assert from_hoa(dpa.to_str("hoa")).num_pairs == 1  # Spot: a one-pair DRA exists (notes §1)
    a = translate_own(formula)
    assert a.num_pairs == 1
    assert spot.are_equivalent(spot.automaton(to_hoa(a)), formula)


def test_two_pairs_for_streett_shape():
    a = translate_own("GF a | FG b")
    assert a.num_pairs == 2  # no one-pair DRA exists (notes §1)
    assert a.accepts_lasso([], [{"a"}, set()]) and a.accepts_lasso([], [{"b"}])
    assert not a.accepts_lasso([], [{"b"}, set()])


def test_constants_and_formula_objects():
    assert translate_own("true").accepts_lasso([], [set()])
    f = translate_own("false")
    assert f.num_pairs == 0 and not f.accepts_lasso([], [set()])
    assert translate_own(parse("G a")).num_states == 2


@pytest.mark.parametrize("text, message", [
    ("", "column 1"), ("a U", "column"), ("(a & b", "expected '\\)'"), ("a ?? b", "column"), ("F[3..1] a", "lower bound"),
])
def test_bad_input(text, message):
    with pytest.raises(ValueError, match=message):
        translate_own(text)


def test_state_limit_raises_instead_of_hanging():
    with pytest.raises(TranslationLimit, match="more than 10 automaton states"):
        translate_own(f"({IDS2}) | ({TASK2})", max_states=10)
    with pytest.raises(TranslationLimit, match="atomic propositions"):
        translate_own(" & ".join(f"F p{i}" for i in range(17)))


@pytest.mark.slow
@pytest.mark.requires_spot
@settings(max_examples=80)
@given(formulas(max_leaves=10))
def test_internal_nnf_and_rewrites_are_equivalences(f):
    """Stage check (notes §3, property 4): the NNF conversion and the constructor rewrites of
    verify/automata/translator/formula.py preserve the language."""
    import spot

    from secplan.verify.automata.translator.formula import Store, from_ast

    s = Store()
    text = s.show(from_ast(s, f))
    assert spot.are_equivalent(spot.formula(text), spot.formula(to_spot(f))), (str(f), text)


NON_DELTA2 = ["G(a -> (b U G c))", "F(a & G(b U c)) | G(!a)", "G(F a U G b)", "(a U G b) U c",
              "F(!Xc W (b xor FX(d | XXa)))", "G((c U b) xor X(G(Fa M a) R c))", "GF(a U (F(!b W c) xor FX!G!c))"]
# the formulas of NON_DELTA2 that reach the Master-Theorem fallback; the others are not Δ2 as
# written but their normal form is, so the fast path takes them
FALLBACK = {"G(a -> (b U G c))", "G((c U b) xor X(G(Fa M a) R c))", "GF(a U (F(!b W c) xor FX!G!c))"}


@pytest.mark.parametrize("formula", NON_DELTA2)
def test_master_theorem_fallback_on_lassos(formula):
    from secplan.verify.automata.translator import fast_path_applies

    f = parse(formula)
    a = translate_own(f)
    a.check()
    letters = [frozenset(x) for x in ([], ["a"], ["b"], ["c"], ["a", "b"], ["b", "c"], ["a", "c"], ["d"], ["a", "b", "c"])]
    import random

    rng = random.Random(7)
    for _ in range(300):
        u = [rng.choice(letters) for _ in range(rng.randint(0, 3))]
        v = [rng.choice(letters) for _ in range(rng.randint(1, 4))]
        assert a.accepts_lasso(u, v) == holds(f, u, v), (formula, u, v)
    assert fast_path_applies(f) is (formula not in FALLBACK)


@pytest.mark.slow
@pytest.mark.requires_spot
@pytest.mark.parametrize("formula", NON_DELTA2)
def test_master_theorem_fallback_equivalent_to_spot(formula):
    import spot

    assert spot.are_equivalent(spot.automaton(to_hoa(translate_own(formula))), formula)


@pytest.mark.parametrize("small, big, included", [
    ("FG a", "F a", True), ("F a", "FG a", False), ("GF a & GF b", "GF a", True), ("GF a", "GF a & GF b", False),
    ("G a", "FG a", True), ("FG a", "GF a", True), ("GF a", "FG a", False), ("a U b", "F b", True),
])
def test_one_pair_language_inclusion(small, big, included):
    """The exact inclusion check between one-pair DRAs used to drop subsumed Master-Theorem pairs."""
    from secplan.verify.automata.translator.normalform import Limits, _included

    def tables(f):
        a = translate_own(f)
        a = DRA(ap=("a", "b"), initial=a.initial, num_pairs=a.num_pairs, edges=tuple(
            tuple(Edge(tuple((_lift(p, a.ap), _lift(n, a.ap)) for p, n in e.guard), e.dst, e.marks) for e in es)
            for es in a.edges))
        d, m = a.code_table()
        return d, m, a.initial, a.num_pairs

    assert _included(tables(small), tables(big), Limits()) is included


def _lift(bits, ap):
    """Re-index a cube bitmask over ``ap`` to the alphabet ("a", "b")."""
    return sum(1 << ("a", "b").index(x) for i, x in enumerate(ap) if bits >> i & 1)
