"""MEC decomposition and accepting end components on hand-solved MDPs (numbers by hand)."""

import numpy as np
import pytest

from secplan.verify.automata.dra import fin_bit, inf_bit
from secplan.verify.mdp import (
    SparseMDP,
    accepting_end_components,
    max_reachability,
    maximal_end_components,
    rabin_targets,
    streett_targets,
)

C0, B0, C1, B1 = fin_bit(0), inf_bit(0), fin_bit(1), inf_bit(1)


def test_mec_chain_and_exit():
    # 0 <-> 1, 1 -> 2 (absorbing), 3 -> 0 or 2 at random (no EC at 3)
    m = SparseMDP.from_rows([[{1: 1.0}], [{0: 1.0}, {2: 1.0}], [{2: 1.0}], [{0: 0.5, 2: 0.5}]])
    ec = maximal_end_components(m)
    assert ec.count == 2
    assert ec.labels.tolist() == [0, 0, 1, -1]
    assert ec.choices.tolist() == [True, True, False, True, False]
    assert [x.tolist() for x in ec.members()] == [[0, 1], [2]]


def test_mec_needs_second_round():
    # 0 -> {1: .5, 2: .5}; 1 -> 0; 2 -> 2 or -> 1.  SCC {0,1,2}? 2 -> 1 -> 0 -> 2: one SCC, but
    # state 0's only choice reaches 2 whose loop is its own EC; after removing nothing the SCC
    # is one MEC {0,1,2}. Restricting state 2 to its self-loop splits it: {2} and no EC at 0, 1.
    m = SparseMDP.from_rows([[{1: 0.5, 2: 0.5}], [{0: 1.0}], [{2: 1.0}, {1: 1.0}]])
    assert maximal_end_components(m).labels.tolist() == [0, 0, 0]
    allowed = np.array([True, True, True, False])
    ec = maximal_end_components(m, allowed)
    assert ec.labels.tolist() == [-1, -1, 0]
    # a random exit is removed only after the SCC split: 0 -> {0:.5, 1:.5}, 1 -> 1 ; 1 -> 0
    m2 = SparseMDP.from_rows([[{0: 0.5, 1: 0.5}], [{1: 1.0}, {2: 1.0}], [{0: 1.0}]])
    ec2 = maximal_end_components(m2, np.array([True, True, False, True]))
    assert ec2.labels.tolist() == [-1, 0, -1]


def test_mec_split_by_c_transition():
    # one MEC {0, 1}: 0 -a-> 1 is a C_0 transition, 0 -b-> 0 is B_0, 1 -> 0 is B_0.
    m = SparseMDP.from_rows([[[(1, 1.0, C0)], [(0, 1.0, B0)]], [[(0, 1.0, B0)]]])
    assert maximal_end_components(m).labels.tolist() == [0, 0]
    t = rabin_targets(m, m.marks, 1)
    # the MEC without the C choice is {0} (self-loop), accepting; 1 is outside but reaches it
    assert t.states.tolist() == [True, False]
    assert t.strategy.tolist() == [1, -1]
    r = max_reachability(m, t.states)
    assert np.allclose(r.values, [1.0, 1.0], atol=1e-12)
    # without the B self-loop only the cycle through the C edge remains: value 0
    no_loop = np.array([True, False, True])
    assert not rabin_targets(m, m.marks, 1, no_loop).states.any()
    # its complement (Streett: Inf C | Fin B) holds on that cycle
    assert streett_targets(m, m.marks, 1, no_loop).states.tolist() == [True, True]


def test_only_one_of_two_pairs():
    # 0 -> 1 (0.4) or 3 (0.6).  {1,2}: 1 -> 2 marked B0|B1, 2 -> 1 marked C1: only pair 0 holds.
    # {3,4}: 3 -> 4 marked B1|C0, 4 -> 3 marked C1: neither pair.
    m = SparseMDP.from_rows(
        [
            [[(1, 0.4), (3, 0.6)]],
            [[(2, 1.0, B0 | B1)]],
            [[(1, 1.0, C1)]],
            [[(4, 1.0, B1 | C0)]],
            [[(3, 1.0, C1)]],
        ]
    )
    t = rabin_targets(m, m.marks, 2)
    assert t.states.tolist() == [False, True, True, False, False]
    assert t.pair.tolist() == [-1, 0, 0, -1, -1]
    assert max_reachability(m, t.states).values[0] == pytest.approx(0.4, abs=1e-12)
    # pair 1 alone: nothing accepts
    t1 = accepting_end_components(m, m.marks, [(C1, B1)])
    assert not t1.states.any()
    # Streett complement with two pairs: {3,4} is good (pair 0: no B0; pair 1: C1 inside), {1,2}
    # is not (B0 without C0): value 0.6
    s = streett_targets(m, m.marks, 2)
    assert s.states.tolist() == [False, False, False, True, True]
    assert max_reachability(m, s.states).values[0] == pytest.approx(0.6, abs=1e-12)


def test_streett_refinement_needs_sub_ec():
    # MEC {0,1}: 0 -a-> 0 (B0), 0 -b-> 1, 1 -> 0 (nothing); pair 1 irrelevant (never marked).
    # The MEC has B0 but no C0: drop choice a; sub-MEC {0,1} via b is good (no B0 at all).
    m = SparseMDP.from_rows([[[(0, 1.0, B0)], [(1, 1.0)]], [[(0, 1.0)]]])
    s = streett_targets(m, m.marks, 2)
    assert s.states.tolist() == [True, True]
    assert s.strategy.tolist() == [1, 0]
    # only the B0 loop allowed: bad
    assert not streett_targets(m, m.marks, 2, np.array([True, False, True])).states.any()


def test_transition_based_mark_only():
    # 0 -a-> 0 unmarked, 0 -b-> {0: .5 (B0), 1: .5}; 1 -> 0.  Only choice b carries B0, on one
    # of its two entries: the EC accepts only when b is used.
    m = SparseMDP.from_rows([[[(0, 1.0)], [(0, 0.5, B0), (1, 0.5)]], [[(0, 1.0)]]])
    t = rabin_targets(m, m.marks, 1)
    assert t.states.tolist() == [True, True]
    assert t.strategy.tolist() == [1, 0]
    only_a = np.array([True, False, True])
    assert not rabin_targets(m, m.marks, 1, only_a).states.any()
    r = max_reachability(m, rabin_targets(m, m.marks, 1, only_a).states, only_a)
    assert r.values.tolist() == [0.0, 0.0]


def test_rabin_strategy_reaches_b_through_earlier_target():
    # pair 0 accepts {0} (B0 loop); pair 1 accepts MEC {0,1,2} through B1 on 0 -> 1 only.
    # State 2 (assigned to pair 1) must move toward the B1 choice, not loop.
    m = SparseMDP.from_rows(
        [
            [[(0, 1.0, B0)], [(1, 1.0, B1 | C0)]],
            [[(2, 1.0, C0)]],
            [[(2, 1.0, C0)], [(0, 1.0, C0)]],
        ]
    )
    t = rabin_targets(m, m.marks, 2)
    assert t.states.all()
    assert t.strategy[2] == 1


# -- against a direct set-based implementation of the definition --------------------------------

from hypothesis import given  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


def _reference_mecs(m, allowed):
    """Iterate: SCCs (by reachability closure) of the graph of the remaining choices; drop the
    choices that leave their SCC; until nothing changes. Returns a set of frozensets."""
    n = m.num_states
    choices = {s: [r for r in range(m.row_start[s], m.row_start[s + 1]) if allowed[r]] for s in range(n)}

    def succ(r):
        return {int(m.successor[e]) for e in range(m.entry_start[r], m.entry_start[r + 1]) if m.probability[e] > 0}

    while True:
        reach = {s: {s} for s in range(n)}
        changed = True
        while changed:
            changed = False
            for s in range(n):
                for r in choices[s]:
                    for t in succ(r):
                        if not reach[t] <= reach[s]:
                            reach[s] |= reach[t]
                            changed = True
        comp = {s: frozenset(t for t in reach[s] if s in reach[t]) for s in range(n)}
        new = {s: [r for r in choices[s] if succ(r) <= comp[s]] for s in range(n)}
        alive = {s for s in range(n) if new[s]}
        new = {s: [r for r in new[s] if succ(r) <= alive] if s in alive else [] for s in range(n)}
        if new == choices:
            return {comp[s] for s in range(n) if choices[s]}, {r for s in range(n) for r in choices[s]}
        choices = new


@st.composite
def mdps(draw):
    n = draw(st.integers(1, 6))
    rows = []
    for _ in range(n):
        chs = []
        for _ in range(draw(st.integers(1, 3))):
            succ = draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=3, unique=True))
            chs.append({t: 1.0 / len(succ) for t in succ})
        rows.append(chs)
    m = SparseMDP.from_rows(rows)
    allowed = np.array(draw(st.lists(st.booleans(), min_size=m.num_choices, max_size=m.num_choices)))
    return m, allowed


@given(mdps())
def test_mecs_match_reference(ma):
    m, allowed = ma
    ec = maximal_end_components(m, allowed)
    want, want_choices = _reference_mecs(m, allowed)
    got = {frozenset(x.tolist()) for x in ec.members()}
    assert got == want
    assert set(np.flatnonzero(ec.choices).tolist()) == want_choices
