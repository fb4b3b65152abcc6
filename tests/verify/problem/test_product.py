"""The product of a game and a DRA against a dictionary-based breadth-first construction, and
against the former all-int64 construction (tests/verify/product_reference.py): same numbering,
values and marks, small dtypes, digests of the former products, bounded transient memory."""

import tracemalloc

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from secplan.models.game import SILENT, GameBuilder, Owner
from secplan.models.grid import GridWorld, compile_grid
from secplan.verify.automata.dra import DRA, Edge, fin_bit, inf_bit
from secplan.verify.problem.product import build_product

from secplan_testkit.product_reference import reference_arrays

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
    assert_equals_reference(P, reference_arrays(game, dra, starts))


def assert_equals_reference(P, ref):
    """Every array of the product equal (values, shape; any dtype) to the former int64 build's."""
    for name, want in ref.items():
        got = getattr(P.index, name) if name in ("game_state", "aut_state", "table") else getattr(P, name)
        assert got.shape == want.shape, name
        assert np.array_equal(got, want), name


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


# Product.digest() of the former all-int64 products (commit a17b2dd): strategy files written then
# record these, so they must not change with the dtypes
OLD_DIGESTS = [
    ("surveillance", "paper", None, "2490ad9a98e88b05684b86700cfa896a99a1dfc98b7ad8aaec0e50958ac9fdd2"),
    ("surveillance", "paper", "all", "cc7db05538842416b824ff5cea3a336445984c0e05d7c3679ce6058ac7eb86a6"),
    ("sequence", "paper", None, "da0d01b0b95ad0d32549557d3c62569c23f72e3ef833387843e11ba5da4ec966"),
    ("sequence", "paper", "all", "40b069f3f695bd53603feb54e6135c4b43a379d3998933dc7eb92603a5d7dd7e"),
]


@pytest.mark.parametrize("name,ids,starts,digest", OLD_DIGESTS)
def test_case_studies_equal_the_former_int64_build(name, ids, starts, digest):
    from secplan.models.model import load_model
    from secplan.verify.automata.translate import translate

    m = load_model(name, ids=ids)
    dra = translate(m.formula, backend="own")
    init = None if starts is None else np.arange(m.game.num_states)
    P = build_product(m.game, dra, initial=init)
    assert_equals_reference(P, reference_arrays(m.game, dra, init))
    assert P.digest() == digest


@pytest.mark.parametrize("model,kw,digest", [
    ("examples/robot_intruder.smg", {"formula": 'F "goal"'}, "d23bd38c559d1f63d01fa6358c25f98a4a0d92f2f43f9448e53bdc463d01df15"),
    ("examples/warehouse.toml", {}, "02ec748db16b75845fc4adcae1509c92eca5fe53a3363bdf0abf25966242ad52"),
    ("surveillance", {"ids": "reference"}, "77741f9ce737ec21a74418c34169f94257c88d389351d379ea6e506545fef952"),
])
def test_loaded_problems_equal_the_former_int64_build(model, kw, digest):
    from secplan.verify.problem.problem import load_problem

    P = load_problem(model, **kw).product
    assert_equals_reference(P, reference_arrays(P.game, P.dra, np.arange(P.game.num_states)))
    assert P.digest() == digest


def test_small_dtypes_and_derived_base_entry():
    from secplan.models.model import load_model
    from secplan.verify.automata.translate import translate

    m = load_model("sequence")
    P = build_product(m.game, translate(m.formula, backend="own"), initial=np.arange(m.game.num_states))
    for name in ("row_start", "entry_start", "successor", "base_row"):
        assert getattr(P, name).dtype == np.int32, name
    assert P.index.game_state.dtype == np.int32 and P.index.table.dtype == np.int32
    assert P.index.aut_state.dtype == np.int16
    assert P.marks.dtype == np.uint8 and P.owner.dtype == np.int8 and P.probability.dtype == np.float64
    assert P.explicit_base_entry is None and P.base_entry.dtype == np.int32
    # base_entry is derived, not stored: the game entry of every product entry
    gfirst = np.asarray(P.game.entry_start)[np.asarray(P.base_row)]
    want = np.concatenate([np.arange(a, a + k) for a, k in zip(gfirst, np.diff(P.entry_start))])
    assert np.array_equal(P.base_entry, want)


def test_marks_dtype_follows_the_number_of_pairs():
    from secplan.verify.problem.product import marks_dtype

    b = GameBuilder(ap=["p"])
    s = b.add_state(Owner.NATURE)
    b.add_choice(s, "go", {s: 1.0}, letter={"p"})
    g = b.build(initial=s)
    for k, dt in ((1, np.uint8), (4, np.uint8), (5, np.uint16), (9, np.uint32), (17, np.int64)):
        top = inf_bit(k - 1)
        dra = DRA.from_function(("p",), 1, 0, k, lambda q, l, top=top: (0, top if "p" in l else 0))
        P = build_product(g, dra)
        assert marks_dtype(k) == dt and P.marks.dtype == dt and int(P.marks[0]) == top


@pytest.mark.parametrize("chunk", [1, 7, 1 << 18])
def test_chunk_size_does_not_change_the_product(monkeypatch, chunk):
    """The breadth-first numbering does not depend on how the queue is cut into chunks."""
    from secplan.models.model import load_model
    from secplan.verify.automata.translate import translate
    from secplan.verify.problem import product as product_module

    monkeypatch.setattr(product_module, "CHUNK_ENTRIES", chunk)
    m = load_model("surveillance")
    game = compile_grid(m.grid.world.scaled((4, 5))).game
    dra = translate(m.formula, backend="own")
    for init in (None, np.arange(game.num_states)):
        assert_equals_reference(build_product(game, dra, initial=init), reference_arrays(game, dra, init))


def test_build_transient_memory_is_bounded():
    """30 x 30 sequence-style product (582,981 states): the peak traced allocation during the
    build is at most 1.5 x the product's own arrays (measured 1.30 x: 41.4 MB held, 53.7 MB peak;
    the former int64 build held 95.8 MB and peaked at 274.8 MB, 6.6 x the lean product)."""
    from secplan.models.casestudies import case_study
    from secplan.verify.automata.translate import translate

    cs = case_study("sequence")
    dra = translate(f"({cs.phi_ids['paper']}) | ({cs.phi_task})", backend="own")
    game = compile_grid(cs.world.scaled((30, 30))).game
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        P = build_product(game, dra, initial=np.arange(game.num_states))
        peak = tracemalloc.get_traced_memory()[1] - before
    finally:
        tracemalloc.stop()
    arrays = [P.owner, P.row_start, P.entry_start, P.successor, P.probability, P.marks, P.base_row, P.initial,
              P.index.game_state, P.index.aut_state, P.index.table]
    nbytes = sum(a.nbytes for a in arrays)
    assert P.num_states == 582981
    assert nbytes / P.num_states < 75  # int32 indices, uint8 marks, no stored base_entry (was 164)
    assert peak <= 1.5 * nbytes, (peak, nbytes)


def test_scaled_case_studies_keep_the_sizes_of_the_benchmarks():
    """GridWorld.scaled replaced four copies of the benchmarks' scaling; the 30 x 30 products keep
    the sizes every benchmark table quotes (582,981 and 207,522 product states)."""
    from secplan.models.casestudies import case_study
    from secplan.verify.automata.translate import translate

    for name, states in (("sequence", 582_981), ("surveillance", 207_522)):
        cs = case_study(name)
        world = cs.world.scaled((30, 30))
        assert world.initial == tuple(x * 30 // s for x, s in zip(cs.world.initial, cs.world.shape))
        assert set().union(*world.labels.values()) == set().union(*cs.world.labels.values())
        game = compile_grid(world).game
        dra = translate(f"({cs.phi_ids['paper']}) | ({cs.phi_task})", backend="own")
        assert build_product(game, dra, initial=np.arange(game.num_states)).num_states == states
