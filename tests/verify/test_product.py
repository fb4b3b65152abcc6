"""The product of a game and a DRA against a dictionary-based breadth-first construction."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from secplan.models.game import SILENT, GameBuilder, Owner
from secplan.models.grid import GridWorld, compile_grid
from secplan.verify.automata.dra import DRA, Edge, fin_bit, inf_bit
from secplan.verify.problem.product import build_product

AP = ("x", "y")
LETTERS = [frozenset(), frozenset({"x"}), frozenset({"y"}), frozenset({"x", "y"})]


def reference_product(game, dra, starts):
    """(s, q) pairs reachable from starts, and per pair the list of (dst pair, p, marks) of
    every game entry, by a plain BFS over dictionaries."""
    seen = {}
    queue = [(int(s), dra.initial) for s in starts]
    for n in queue:
        seen.setdefault(n, None)
    out = {}
    i = 0
    order = list(dict.fromkeys(queue))
    while i < len(order):
        s, q = order[i]
        i += 1
        rows = []
        for r in game.choices(s):
            ents = []
            for e in game.entries(r):
                l = game.letter_of(e)
                t = int(game.successor[e])
                if l is None:
                    q2, mk = q, 0
                else:
                    q2, mk = dra.step(q, l)
                ents.append(((t, q2), float(game.probability[e]), mk))
                if (t, q2) not in seen:
                    seen[(t, q2)] = None
                    order.append((t, q2))
            rows.append(ents)
        out[(s, q)] = rows
    return out


@st.composite
def games_and_dras(draw):
    n = draw(st.integers(1, 6))
    b = GameBuilder(ap=AP)
    owners = [draw(st.sampled_from(list(Owner))) for _ in range(n)]
    for o in owners:
        b.add_state(o)
    for s, o in enumerate(owners):
        for c in range(1 if o == Owner.NATURE else draw(st.integers(1, 2))):
            succ = draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=3, unique=True))
            w = draw(st.lists(st.integers(0, 3), min_size=len(succ), max_size=len(succ)))
            if sum(w) == 0:
                w[0] = 1
            # silent entries only forward (s -> t > s) so that no silent cycle exists
            ents = []
            for t, wi in zip(succ, w):
                silent = t > s and draw(st.booleans())
                ents.append((t, wi / sum(w), None if silent else draw(st.sampled_from(LETTERS))))
            b.add_choice(s, f"a{c}", ents)
    game = b.build(initial=0)
    nq = draw(st.integers(1, 3))
    table = {(q, l): (draw(st.integers(0, nq - 1)), draw(st.integers(0, 15))) for q in range(nq) for l in LETTERS}
    dra = DRA.from_function(AP, nq, draw(st.integers(0, nq - 1)), 2, lambda q, l: table[(q, l)])
    starts = draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=n))
    return game, dra, np.array(starts)


@given(games_and_dras())
def test_matches_reference(gds):
    game, dra, starts = gds
    P = build_product(game, dra, initial=starts)
    ref = reference_product(game, dra, starts)
    assert P.num_states == len(ref)
    pairs = {P.index.decode(n) for n in range(P.num_states)}
    assert pairs == set(ref)
    for n in range(P.num_states):
        s, q = P.index.decode(n)
        assert P.index.encode(s, q) == n
        assert P.owner[n] == game.owner[s]
        rows = ref[(s, q)]
        assert P.row_start[n + 1] - P.row_start[n] == len(rows)
        for k, ents in enumerate(rows):
            r = P.row_start[n] + k
            assert P.base_row[r] == game.row_start[s] + k
            assert P.action[r] == game.action[game.row_start[s] + k]
            got = [
                (P.index.decode(int(P.successor[e])), float(P.probability[e]), int(P.marks[e]))
                for e in range(P.entry_start[r], P.entry_start[r + 1])
            ]
            assert got == ents
            ge = range(game.entry_start[P.base_row[r]], game.entry_start[P.base_row[r] + 1])
            assert [int(P.base_entry[e]) for e in range(P.entry_start[r], P.entry_start[r + 1])] == list(ge)
    assert [P.index.decode(int(i)) for i in P.initial] == [(int(s), dra.initial) for s in starts]
    # unreachable pairs are -1 in the table
    assert int((P.index.table >= 0).sum()) == P.num_states


def test_silent_entries_keep_automaton_state_and_carry_no_marks():
    b = GameBuilder(ap=["p"])
    c = b.add_state(Owner.CONTROLLER)
    nat = b.add_state(Owner.NATURE)
    b.add_choice(c, "go", {nat: 1.0})  # silent
    b.add_choice(nat, "move", {c: 1.0}, letter={"p"})
    # q0 --p--> q1 (B0), q1 --p--> q0 (C0), !p stays
    dra = DRA.from_function(("p",), 2, 0, 1, lambda q, l: ((1 - q), inf_bit(0) if q == 0 else fin_bit(0)) if "p" in l else (q, 0))
    P = build_product(b.build(initial=c), dra)
    assert P.num_states == 4
    assert P.sizes() == {"game_states": 2, "automaton_states": 2, "product_states": 4, "product_choices": 4,
                         "product_entries": 4}
    for n in range(4):
        s, q = P.index.decode(n)
        e = P.entry_start[P.row_start[n]]
        t = P.index.decode(int(P.successor[e]))
        if s == c:
            assert P.letter[e] == SILENT and t == (nat, q) and P.marks[e] == 0
        else:
            assert t == (c, 1 - q) and P.marks[e] == (inf_bit(0) if q == 0 else fin_bit(0))


def test_zero_probability_entry_to_unreached_state():
    # the entry 0 -> 2 has probability 0; the product still holds its target
    b = GameBuilder(ap=["p"])
    for _ in range(3):
        b.add_state(Owner.NATURE)
    b.add_choice(0, "a", [(1, 1.0, ()), (2, 0.0, ())])
    b.add_choice(1, "a", {1: 1.0}, letter=())
    b.add_choice(2, "a", {2: 1.0}, letter=())
    one = DRA(("p",), 0, 1, ((Edge(((0, 0),), 0, 0),),))
    P = build_product(b.build(initial=0), one)
    assert P.num_states == 3


def test_bad_initial_state():
    gg = compile_grid(GridWorld((2, 2)))
    one = DRA((), 0, 0, ((Edge(((0, 0),), 0, 0),),))
    with pytest.raises(ValueError, match="initial game state 999 is out of range"):
        build_product(gg.game, one, initial=np.array([999]))


def test_case_study_sizes():
    """Sizes with every game state as a start (what the commands build), from the own translator."""
    from secplan.models.model import load_model
    from secplan.verify.automata.translate import translate

    for name, q, n in (("surveillance", 11, 14553), ("sequence", 31, 41013)):
        m = load_model(name)
        dra = translate(m.formula, backend="own")
        P = build_product(m.game, dra, initial=np.arange(m.game.num_states))
        assert dra.num_states == q
        assert P.num_states == n
        assert P.game.num_states == 1323
        # every cell's controller state with the automaton initial is a state of the product
        assert np.all(P.index.table[: 63, dra.initial] >= 0)
