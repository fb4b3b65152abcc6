"""Minimisation (verify/automata/minimise.py): hand-checked reductions and language preservation on random
DRAs (all short lassos; Spot equivalence when installed)."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from secplan.verify.automata.dra import DRA, Edge, fin_bit, inf_bit
from secplan.verify.automata.hoa import to_hoa
from secplan.verify.automata.minimise import drop_useless_pairs, minimise, strip_transient_marks, trim

T = ((0, 0),)
P, NP = ((1, 0),), ((0, 1),)


def _words(letters, max_prefix=2, max_cycle=3):
    for lp in range(max_prefix + 1):
        for u in itertools.product(letters, repeat=lp):
            for lc in range(1, max_cycle + 1):
                for v in itertools.product(letters, repeat=lc):
                    yield list(u), list(v)


def test_copies_collapse_and_unreachable_states_go():
    e = lambda d: (Edge(P, d, inf_bit(0)), Edge(NP, 1 - d, 0))
    a = DRA(ap=("p",), initial=0, num_pairs=1, edges=(e(0), e(1), (Edge(T, 0, 0),)))
    assert trim(a).num_states == 2
    m = minimise(a)
    assert m.num_states == 1 and m.step(0, {"p"}) == (0, inf_bit(0)) and m.step(0, set()) == (0, 0)


def test_marks_between_sccs_are_dropped():
    # 0 -p-> 1 (marked C and B), 1 loops with B: the 0 -> 1 edge is taken at most once
    a = DRA(ap=("p",), initial=0, num_pairs=1,
            edges=((Edge(P, 1, fin_bit(0) | inf_bit(0)), Edge(NP, 0, 0)), (Edge(T, 1, inf_bit(0)),)))
    assert strip_transient_marks(a).step(0, {"p"}) == (1, 0)


def test_useless_and_subsumed_pairs_are_dropped():
    # pair 0 never accepts (B_0 ⊆ C_0); pair 2 is pair 1 with a larger C
    m1 = fin_bit(0) | inf_bit(0) | inf_bit(1) | inf_bit(2) | fin_bit(2)
    m2 = inf_bit(1) | inf_bit(2)
    a = DRA(ap=("p",), initial=0, num_pairs=3, edges=((Edge(P, 0, m1), Edge(NP, 0, m2)),))
    b = drop_useless_pairs(a)
    assert b.num_pairs == 1 and b.step(0, {"p"}) == (0, inf_bit(0))


def test_pairs_of_exclusive_disjuncts_merge():
    # state 0 (before the first letter) goes to the GF p part on p and to the FG p part on !p:
    # the two pairs live in different SCCs, so one pair suffices
    gfp = (Edge(P, 1, inf_bit(0)), Edge(NP, 1, 0))
    fgp = (Edge(P, 2, inf_bit(1)), Edge(NP, 2, fin_bit(1) | inf_bit(1)))
    a = DRA(ap=("p",), initial=0, num_pairs=2, edges=((Edge(P, 1, 0), Edge(NP, 2, 0)), gfp, fgp))
    m = minimise(a)
    assert m.num_pairs == 1 and m.num_states == 3
    for u, v in _words([set(), {"p"}]):
        assert m.accepts_lasso(u, v) == a.accepts_lasso(u, v)


@st.composite
def dras(draw, max_states=4, max_pairs=2):
    n = draw(st.integers(1, max_states))
    pairs = draw(st.integers(0, max_pairs))
    edges = []
    for _ in range(n):
        d = draw(st.lists(st.integers(0, n - 1), min_size=2, max_size=2))
        m = draw(st.lists(st.integers(0, (1 << (2 * pairs)) - 1), min_size=2, max_size=2))
        edges.append((Edge(P, d[0], m[0]), Edge(NP, d[1], m[1])))
    return DRA(ap=("p",), initial=draw(st.integers(0, n - 1)), num_pairs=pairs, edges=tuple(edges))


@settings(max_examples=150)
@given(dras())
def test_minimise_preserves_the_language_on_all_short_lassos(a):
    m = minimise(a)
    assert m.num_states <= a.num_states
    for u, v in _words([set(), {"p"}]):
        assert m.accepts_lasso(u, v) == a.accepts_lasso(u, v), (u, v)


@pytest.mark.requires_spot
@settings(max_examples=60)
@given(dras(max_states=5, max_pairs=3))
def test_minimise_is_equivalent_for_spot(a):
    import spot

    assert spot.are_equivalent(spot.automaton(to_hoa(a)), spot.automaton(to_hoa(minimise(a))))


def test_minimise_reaches_the_minimal_dfa_of_a_safety_language():
    # G(p -> X p) with two copies 1, 2 of the "p seen" state (1 -p-> 2 -p-> 1); 3 is the sink
    a = DRA.from_table(("p",), np.array([[0, 1], [3, 2], [3, 1], [3, 3]]),
                       np.array([[2, 2], [2, 2], [2, 2], [1, 1]]), 0, 1)
    m = minimise(a)
    assert m.num_states == 3


def test_marks_of_pairs_dead_in_an_scc_are_cleared():
    """State 0 loops on !p with C (a long-lived rejecting SCC), p leads to the accepting sink 1
    (B loop). C on the loop of 0 cannot matter (pair 0 accepts no cycle there): it is removed,
    the B loop stays, and the language (F p) is unchanged."""
    import numpy as np

    from secplan.verify.automata.dra import DRA, fin_bit, inf_bit
    from secplan.verify.automata.minimise import clear_dead_marks_tables, minimise

    dst = np.array([[0, 1], [1, 1]])
    marks = np.array([[fin_bit(0), 0], [inf_bit(0), inf_bit(0)]])
    d, m, i, p = clear_dead_marks_tables(dst, marks, 0, 1)
    assert m.tolist() == [[0, 0], [inf_bit(0), inf_bit(0)]]
    a = DRA.from_table(("p",), dst, marks, 0, 1)
    b = minimise(a)
    for prefix, cycle in [([], [set()]), ([set()], [{"p"}]), ([{"p"}], [set()]), ([], [set(), {"p"}])]:
        assert a.accepts_lasso(prefix, cycle) == b.accepts_lasso(prefix, cycle)
    assert a.accepts_lasso([], [set()]) is False and a.accepts_lasso([{"p"}], [set()]) is True
    tab_d, tab_m = b.tabulate([frozenset(), frozenset({"p"})])
    assert not np.any(tab_m & fin_bit(0))
