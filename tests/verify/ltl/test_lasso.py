"""The lasso evaluator: hand-checked words, invariance under unrolling, agreement with Spot."""

import pytest
from hypothesis import given, settings

from secplan_testkit.ltl_strategies import APS, formulas, lassos
from secplan.verify.ltl.ast import expand_bounded
from secplan.verify.ltl.lasso import LassoError, evaluate, holds
from secplan.verify.ltl.parser import parse
from secplan.verify.ltl.printer import to_spot

E = frozenset()
A, B, AB = frozenset("a"), frozenset("b"), frozenset("ab")


@pytest.mark.parametrize("text, prefix, cycle, expected", [
    ("a", [A], [E], True),
    ("a", [], [E], False),
    ("X a", [E, A], [E], True),
    ("X[2] a", [E, E, A], [E], True),
    ("X[2] a", [E, A], [E], False),
    ("F a", [E, E], [E, A], True),
    ("F a", [A], [E], True),
    ("G a", [A], [A, AB], True),
    ("G a", [A, E], [A], False),
    ("GF b", [], [A, B], True),
    ("FG b", [], [A, B], False),
    ("FG b", [A, A], [B], True),
    ("a U b", [A, A], [B], True),
    ("a U b", [A, E], [B], False),
    ("a U b", [], [A], False),          # b never holds: U is strong
    ("a W b", [], [A], True),           # ... W is weak
    ("a R b", [], [B], True),           # b forever
    ("a R b", [B], [AB, E], True),      # released at position 1
    ("a R b", [B, A], [E], False),      # b fails before a release
    ("a M b", [], [B], False),          # M needs a release
    ("a M b", [B], [AB], True),
    ("F[1..2] a", [A, E, E], [E], False),
    ("F[1..2] a", [E, E, A], [E], True),
    ("F<=1 a", [A], [E], True),         # includes the present step
    ("G[0..2] a", [A, A, A], [E], True),
    ("G[0..2] a", [A, A], [E], False),
    ("a xor b", [AB], [E], False),
    ("a <-> b", [E], [A], True),
    ("a -> b", [A], [E], False),
    ("F(a & X a & X X b)", [E, A, A], [B], True),
    ("F(a & X a & X X b)", [], [A, B], False),
])
def test_hand_checked(text, prefix, cycle, expected):
    assert holds(parse(text), prefix, cycle) is expected


def test_positions_of_the_loop():
    # u = {}, v = {a} {} : positions 0, 1, 2; successor of 2 is 1
    assert evaluate(parse("X a"), [E], [A, E]) == [True, False, True]
    assert evaluate(parse("G F a"), [E], [A, E]) == [True, True, True]


def test_bad_lassos():
    with pytest.raises(LassoError, match="non-empty"):
        holds(parse("a"), [A], [])
    with pytest.raises(LassoError, match="string"):
        holds(parse("a"), ["a"], [E])


@given(formulas(), lassos())
def test_unrolling_does_not_change_truth(f, word):
    u, v = word
    t = holds(f, u, v)
    assert holds(f, u + v, v) == t
    assert holds(f, u, v + v) == t
    assert holds(f, u + v[:1], v[1:] + v[:1]) == t   # rotate the loop


@given(formulas(), lassos())
def test_bounded_operators_agree_with_their_expansion(f, word):
    assert holds(f, *word) == holds(expand_bounded(f), *word)


def _spot_word(u, v):
    def letter(s):
        return " & ".join(p if p in s else f"!{p}" for p in APS)
    cyc = "cycle{" + "; ".join(letter(s) for s in v) + "}"
    return "; ".join([letter(s) for s in u] + [cyc])


@pytest.mark.requires_spot
@settings(max_examples=300)
@given(formulas(), lassos())
def test_agrees_with_spot_word_check(f, word):
    import spot
    u, v = word
    aut = spot.translate(spot.formula(to_spot(f)))
    w = spot.parse_word(_spot_word(u, v), aut.get_dict())
    assert holds(f, u, v) == aut.intersects(w.as_automaton())


@pytest.mark.requires_spot
def test_agrees_with_spot_on_spot_random_formulas():
    """Spot's own random formulas (its default operator mix) on a fixed set of lassos."""
    import random

    import spot
    rng = random.Random(5)
    letters = [frozenset(p for p in APS if rng.random() < 0.5) for _ in range(200)]
    agree = sat = 0
    for f in spot.randltl(list(APS), n=300, seed=3, tree_size=(3, 20)):
        aut = spot.translate(f)
        u = [rng.choice(letters) for _ in range(rng.randint(0, 3))]
        v = [rng.choice(letters) for _ in range(rng.randint(1, 4))]
        w = spot.parse_word(_spot_word(u, v), aut.get_dict())
        ours = holds(parse(f.to_str()), u, v)
        assert ours == aut.intersects(w.as_automaton()), (str(f), u, v)
        agree += 1
        sat += ours
    assert agree == 300 and 30 < sat < 270   # both outcomes are exercised
