"""DRA extensions (verify/automata/dra.py): completion, state-based view, lasso acceptance, tables."""

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from secplan.verify.automata.dra import DRA, AutomatonError, Edge, bits_cubes, fin_bit, guard_mask, inf_bit, mask_cubes

# GF p: the p-edge is in B_0
GFP = DRA(ap=("p",), initial=0, num_pairs=1, edges=((Edge(((1, 0),), 0, inf_bit(0)), Edge(((0, 1),), 0, 0)),))
# FG p as a one-state co-Büchi automaton: the !p-edge is in C_0, every edge in B_0
FGP = DRA(ap=("p",), initial=0, num_pairs=1,
          edges=((Edge(((1, 0),), 0, inf_bit(0)), Edge(((0, 1),), 0, fin_bit(0) | inf_bit(0))),))


def test_accepts_lasso_hand_checked():
    assert GFP.accepts_lasso([], [{"p"}, set()])
    assert not GFP.accepts_lasso([{"p"}] * 3, [set()])
    assert FGP.accepts_lasso([set(), set()], [{"p"}])
    assert not FGP.accepts_lasso([], [{"p"}, set()])
    with pytest.raises(ValueError, match="non-empty cycle"):
        GFP.accepts_lasso([], [])


def test_accepts_lasso_waits_for_the_cycle_state_to_repeat():
    # a 2-state counter: the mark is only on the edge 1 -> 0 reading p; cycle "p" of length 1
    # visits 0, 1, 0, 1, ... so the marked edge occurs infinitely often
    e0 = (Edge(((1, 0),), 1, 0), Edge(((0, 1),), 0, 0))
    e1 = (Edge(((1, 0),), 0, inf_bit(0)), Edge(((0, 1),), 1, 0))
    a = DRA(ap=("p",), initial=0, num_pairs=1, edges=(e0, e1))
    assert a.accepts_lasso([], [{"p"}])
    assert not a.accepts_lasso([{"p"}], [set()])


def test_complete_adds_a_rejecting_sink():
    part = DRA(ap=("p", "q"), initial=0, num_pairs=1, edges=((Edge(((1, 0),), 0, inf_bit(0)),),))
    assert not part.is_complete()
    full = part.complete()
    full.check()
    assert full.num_states == 2 and full.is_complete()
    assert full.step(0, {"q"})[0] == 1
    assert full.step(1, {"p"}) == (1, fin_bit(0))
    assert not full.accepts_lasso([], [{"p"}, {"q"}]) and full.accepts_lasso([], [{"p"}])
    assert GFP.complete() is GFP


def test_state_based_view_accepts_the_same_words():
    v = FGP.state_based()
    # states: (0, entered by nothing), (0, entered on p), (0, entered on !p)
    assert v.dra.num_states == 3 and v.origin.tolist() == [0, 0, 0]
    assert sorted(v.marks.tolist()) == [0, inf_bit(0), fin_bit(0) | inf_bit(0)]
    for q in range(v.dra.num_states):  # every edge carries its source state's marks
        assert all(e.marks == v.marks[q] for e in v.dra.edges[q])
    for u in itertools.product([set(), {"p"}], repeat=2):
        for c in itertools.product([set(), {"p"}], repeat=2):
            assert v.dra.accepts_lasso(list(u), list(c)) == FGP.accepts_lasso(list(u), list(c))


def test_code_table_and_from_table_round_trip():
    dst, marks = FGP.code_table()
    assert dst.tolist() == [[0, 0]] and marks.tolist() == [[fin_bit(0) | inf_bit(0), inf_bit(0)]]
    b = DRA.from_table(FGP.ap, dst, marks, 0, 1)
    assert b.step(0, set()) == FGP.step(0, set()) and b.step(0, {"p"}) == FGP.step(0, {"p"})


def test_overlapping_guards_are_rejected():
    bad = DRA(ap=("p",), initial=0, num_pairs=0, edges=((Edge(((0, 0),), 0), Edge(((1, 0),), 0)),))
    with pytest.raises(AutomatonError, match="not deterministic"):
        bad.code_table()
    with pytest.raises(AutomatonError, match="not deterministic"):
        bad.check()


@given(st.integers(0, 4), st.data())
def test_cube_covers_are_exact_and_disjoint(k, data):
    bits = data.draw(st.integers(0, (1 << (1 << k)) - 1))
    cubes = bits_cubes(bits, k)
    mask = np.array([bool(bits >> c & 1) for c in range(1 << k)])
    total = np.zeros(1 << k, dtype=int)
    for cube in cubes:
        total += guard_mask([cube], k)
    assert (total == mask).all()  # covers exactly, each letter at most once
    assert mask_cubes(mask, k) == cubes
