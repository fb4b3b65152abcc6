"""Our exact evaluations against Storm's LTL check of the same induced MDP (within 1e-6)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from secplan.models.game import GameBuilder, Owner
from secplan.verify.automata.dra import DRA
from secplan.verify.evaluation import evaluate_attacker, evaluate_controller
from secplan.verify.problem.product import build_product
from secplan.verify.problem.strategy_io import greedy_from_values

from secplan_testkit.evaluation_oracle import random_products

pytestmark = pytest.mark.requires_stormpy

TOL = 1e-6


def _agree(ours, storm):
    chk = storm.checked
    assert chk.any()
    assert np.all(np.isfinite(ours[chk]))
    d = np.abs(ours[chk] - storm.values[chk])
    assert d.max() <= TOL, f"max difference {d.max()} at product state {np.flatnonzero(chk)[d.argmax()]}"


def _case(name, ids="paper"):
    from secplan.models.model import load_model
    from secplan.verify.automata.translate import translate

    m = load_model(name, ids=ids)
    dra = translate(m.formula, backend="own")
    return m, build_product(m.game, dra, initial=np.arange(m.game.num_states))


@pytest.mark.parametrize("name,ids", [("surveillance", "paper"), ("surveillance", "reference"), ("sequence", "paper")])
def test_case_studies_fixed_strategies(name, ids):
    from secplan.verify.storm import check_attacker, check_controller

    m, P = _case(name, ids)
    north = np.where(P.owner == Owner.CONTROLLER, 0, -1)
    low = evaluate_controller(P, north)
    _agree(low.values, check_controller(P, north, m.formula))
    up = evaluate_attacker(P, low.strategy)
    _agree(up.values, check_attacker(P, low.strategy, m.formula))
    # a greedy controller of U (a different, less trivial strategy) and the greedy attacker
    gc, ga = greedy_from_values(P, 0.5 * (low.values + up.values))
    low2 = evaluate_controller(P, gc)
    storm2 = check_controller(P, gc, m.formula)
    _agree(low2.values, storm2)
    _agree(evaluate_attacker(P, ga).values, check_attacker(P, ga, m.formula))
    # the initial product state is among the checked ones, and there both agree
    n0 = P.index.encode(int(m.game.initial[0]), P.dra.initial)
    assert storm2.checked[n0]
    assert abs(low2.values[n0] - storm2.values[n0]) <= TOL


def _fragment_game():
    """Silent fragments with a random silent branch before an attacker decision and two
    attacker decisions in a row: c -> nature h (silent 1/2, 1/2) -> attacker x1 | attacker x2;
    x2 -> attacker x3 (silent) -> lettered moves. Letters: p on 'good' moves."""
    b = GameBuilder(ap=["p"])
    c = b.add_state(Owner.CONTROLLER, "c")
    h = b.add_state(Owner.NATURE, "h")
    x1 = b.add_state(Owner.ATTACKER, "x1")
    x2 = b.add_state(Owner.ATTACKER, "x2")
    x3 = b.add_state(Owner.ATTACKER, "x3")
    d = b.add_state(Owner.CONTROLLER, "d")
    b.add_choice(c, "go", {h: 1.0})
    b.add_choice(c, "wait", {c: 0.5, d: 0.5}, letter=())
    b.add_choice(h, "coin", {x1: 0.5, x2: 0.5})
    b.add_choice(x1, "good", {c: 0.7, d: 0.3}, letter={"p"})
    b.add_choice(x1, "bad", {d: 1.0}, letter=())
    b.add_choice(x2, "on", {x3: 1.0})
    b.add_choice(x2, "off", {c: 1.0}, letter={"p"})
    b.add_choice(x3, "p", {d: 1.0}, letter={"p"})
    b.add_choice(x3, "q", {c: 0.4, d: 0.6}, letter=())
    b.add_choice(d, "back", {c: 1.0}, letter=())
    b.add_choice(d, "p", {d: 1.0}, letter={"p"})
    return b.build(initial=c)


@pytest.mark.parametrize("formula", ["GF p", "FG !p", "F(p & X p)", "GF p & FG !p | X p"])
def test_composite_silent_fragments(formula):
    from secplan.verify.storm import check_attacker, check_controller, induced_mdp
    from secplan.verify.automata.translate import translate

    game = _fragment_game()
    P = build_product(game, translate(formula, backend="own"), initial=np.arange(game.num_states))
    for sigma in ([0, 0], [0, 1], [1, 0], [1, 1]):
        ctrl = np.full(P.num_states, -1)
        for n in range(P.num_states):
            s, _ = P.index.decode(n)
            if s == 0:
                ctrl[n] = sigma[0]
            elif s == 5:
                ctrl[n] = sigma[1]
        low = evaluate_controller(P, ctrl)
        _agree(low.values, check_controller(P, ctrl, formula))
        _agree(evaluate_attacker(P, low.strategy).values, check_attacker(P, low.strategy, formula))
    # from c under "go" the fragment has 2 (x1) x 3 (x2: off, or on then p/q) = 6 composite decisions
    go = np.where(P.index.game_state == 0, 0, np.where(P.index.game_state == 5, 0, -1))
    mdp = induced_mdp(P, go, Owner.CONTROLLER)
    n0 = P.index.encode(0, P.dra.initial)
    pre = mdp.pre_state[n0]
    assert mdp.row_start[pre + 1] - mdp.row_start[pre] == 6


def test_parenthesised_for_storm():
    """'X p & q' is (X p) & q; Storm's parser would read X(p & q) without full parentheses."""
    from secplan.verify.storm import check_controller, storm_formula
    from secplan.verify.automata.translate import translate

    b = GameBuilder(ap=["p", "q"])
    s0 = b.add_state(Owner.NATURE)
    s1 = b.add_state(Owner.NATURE)
    b.add_choice(s0, "a", {s1: 1.0}, letter={"q"})
    b.add_choice(s1, "a", {s1: 1.0}, letter={"p"})
    game = b.build(initial=s0)
    f = "X p & q"
    P = build_product(game, translate(f, backend="own"))
    none = np.full(P.num_states, -1)
    ours = evaluate_controller(P, none).values
    assert ours[P.initial[0]] == 1.0  # word q p p ...: q now and p next
    st = check_controller(P, none, f)
    assert st.values[P.initial[0]] == pytest.approx(1.0, abs=TOL)
    assert "(X (" in storm_formula(f)


def _random_game(rng, n_cells):
    """A grid-like random game: controller -> attacker (silent) -> nature (lettered), plus two
    absorbing traps (letters {}, {x}, {y, z}) that nature enters with small probability, so that
    values are not only 0 and 1."""
    b = GameBuilder(ap=["x", "y", "z"])
    letters = [(), ("x",), ("y",), ("x", "y"), ("z",), ("x", "z")]
    traps = [b.add_state(Owner.NATURE, f"trap{i}") for i in range(3)]
    for t, l in zip(traps, [(), ("x",), ("y", "z")]):
        b.add_choice(t, "stay", {t: 1.0}, letter=l)
    C = [b.add_state(Owner.CONTROLLER) for _ in range(n_cells)]
    A = [[b.add_state(Owner.ATTACKER) for _ in range(2)] for _ in range(n_cells)]
    Nn = [[[b.add_state(Owner.NATURE) for _ in range(2)] for _ in range(2)] for _ in range(n_cells)]
    for i in range(n_cells):
        for a in range(2):
            b.add_choice(C[i], f"c{a}", {A[i][a]: 1.0})
            for k in range(2):
                b.add_choice(A[i][a], f"a{k}", {Nn[i][a][k]: 1.0})
                succ = [C[int(t)] for t in rng.choice(n_cells, size=3, replace=False)] + [traps[int(rng.integers(3))]]
                w = np.concatenate([rng.integers(4, 12, size=3), rng.integers(0, 2, size=1)])
                b.add_choice(
                    Nn[i][a][k], "m",
                    [(t, float(wi) / w.sum(), letters[int(rng.integers(len(letters)))]) for t, wi in zip(succ, w)],
                )
    return b.build(initial=C[0])


@pytest.mark.parametrize("seed,formula", [(1, "GF x & FG !y"), (2, "(GF x -> GF y) & FG !z"), (3, "F(x & X(y & X z)) | GF y")])
def test_random_induced_mdps_with_formulas(seed, formula):
    from secplan.verify.storm import check_attacker, check_controller
    from secplan.verify.automata.translate import translate

    rng = np.random.default_rng(seed)
    game = _random_game(rng, 60)
    P = build_product(game, translate(formula, backend="own"), initial=np.arange(game.num_states))
    assert 300 <= P.num_states <= 3000
    ctrl = np.where(P.owner == Owner.CONTROLLER, rng.integers(0, 2, P.num_states), -1)
    low = evaluate_controller(P, ctrl)
    _agree(low.values, check_controller(P, ctrl, formula))
    att = np.where(P.owner == Owner.ATTACKER, rng.integers(0, 2, P.num_states), -1)
    up = evaluate_attacker(P, att)
    _agree(up.values, check_attacker(P, att, formula))
    assert np.mean((up.values > 1e-6) & (up.values < 1 - 1e-6)) > 0.2  # not merely qualitative


@pytest.mark.parametrize("seed,pairs", [(4, 1), (5, 2), (6, 3)])
def test_random_induced_mdps_with_rabin_pairs(seed, pairs):
    """Random DRAs with several pairs: Storm checks the product's Rabin condition as LTL over
    mark labels (Streett for the attacker: memoryless strategies do not suffice there)."""
    from secplan.verify.storm import check_attacker, check_controller

    rng = np.random.default_rng(seed)
    game = _random_game(rng, 50)
    ap = ("x", "y", "z")
    # C_i on a fifth of the edges, B_i on half of them
    marks = np.zeros((3, 8), dtype=np.int64)
    for i in range(pairs):
        marks |= (rng.random((3, 8)) < 0.2).astype(np.int64) << (2 * i)
        marks |= (rng.random((3, 8)) < 0.5).astype(np.int64) << (2 * i + 1)
    tab = rng.integers(0, 3, size=(3, 8)), marks

    def delta(q, letter):
        code = sum(1 << i for i, a in enumerate(ap) if a in letter)
        return int(tab[0][q, code]), int(tab[1][q, code])

    dra = DRA.from_function(ap, 3, 0, pairs, delta)
    P = build_product(game, dra, initial=np.arange(game.num_states))
    assert P.num_states <= 2000
    ctrl = np.where(P.owner == Owner.CONTROLLER, rng.integers(0, 2, P.num_states), -1)
    low = evaluate_controller(P, ctrl)
    _agree(low.values, check_controller(P, ctrl, None))
    att = np.where(P.owner == Owner.ATTACKER, rng.integers(0, 2, P.num_states), -1)
    up = evaluate_attacker(P, att)
    _agree(up.values, check_attacker(P, att, None))
    frac = lambda v: np.mean((v > 1e-6) & (v < 1 - 1e-6))  # noqa: E731
    assert max(frac(low.values), frac(up.values)) > 0.2  # not merely qualitative


@given(random_products(num_pairs=2))
def test_two_pairs_tiny_against_storm(P):
    from secplan.verify.storm import check_attacker, check_controller

    sigma = np.where(P.owner == Owner.CONTROLLER, 0, -1)
    _agree(evaluate_controller(P, sigma, method="iterative").values, check_controller(P, sigma, None))
    tau = np.where(P.owner == Owner.ATTACKER, 1, -1)
    _agree(evaluate_attacker(P, tau, method="iterative").values, check_attacker(P, tau, None))


# -- the vectorised exploration of induced_mdp: the same arrays as the loop ----------------------

_MDP_FIELDS = ("row_start", "entry_start", "successor", "probability", "node_state", "node_letter", "pre_state")


def _same_mdp(a, b):
    for f in _MDP_FIELDS:
        x, y = getattr(a, f), getattr(b, f)
        assert x.dtype == y.dtype and np.array_equal(x, y), f  # bit for bit, probabilities included
    assert a.labels.keys() == b.labels.keys()
    for k in a.labels:
        assert np.array_equal(a.labels[k], b.labels[k]), k


def _both_paths(P, strategy, fixed, **kw):
    from secplan.verify.storm import induced_mdp

    loop = induced_mdp(P, strategy, fixed, method="loop", **kw)
    vec = induced_mdp(P, strategy, fixed, method="vector", **kw)
    _same_mdp(loop, vec)
    _same_mdp(loop, induced_mdp(P, strategy, fixed, **kw))  # "auto" takes the vector path
    return loop


def _random_strategy(P, player, rng):
    k = np.diff(P.row_start)
    return np.where(P.owner == player, rng.integers(0, 1 << 30, P.num_states) % k, -1)


@pytest.mark.parametrize("name,ids", [("surveillance", "paper"), ("surveillance", "reference"), ("sequence", "paper")])
def test_vectorised_induced_mdp_case_studies(name, ids):
    _, P = _case(name, ids)
    rng = np.random.default_rng(7)
    north = np.where(P.owner == Owner.CONTROLLER, 0, -1)
    for fixed, sigma in ((Owner.CONTROLLER, north), (Owner.CONTROLLER, _random_strategy(P, Owner.CONTROLLER, rng)),
                         (Owner.ATTACKER, _random_strategy(P, Owner.ATTACKER, rng))):
        mdp = _both_paths(P, sigma, fixed)
        assert mdp.num_states > 1000
        _both_paths(P, sigma, fixed, mark_labels=True)
        some = rng.random(P.num_states) < 0.05
        _both_paths(P, sigma, fixed, states=some)


@pytest.mark.parametrize("seed", [11, 12, 13])
def test_vectorised_induced_mdp_random_grid_like_games(seed):
    from secplan.verify.automata.translate import translate

    rng = np.random.default_rng(seed)
    game = _random_game(rng, 40)
    P = build_product(game, translate("(GF x -> GF y) & F(z & X x)", backend="own"), initial=np.arange(game.num_states))
    for fixed in (Owner.CONTROLLER, Owner.ATTACKER):
        _both_paths(P, _random_strategy(P, fixed, rng), fixed)
        _both_paths(P, _random_strategy(P, fixed, rng), fixed, mark_labels=True)


def test_vectorised_induced_mdp_refuses_two_decisions_and_auto_falls_back():
    from secplan.verify.automata.translate import translate
    from secplan.verify.storm import StormBridgeError, induced_mdp

    game = _fragment_game()  # nature's coin leads to two attacker decisions (x1, x2)
    P = build_product(game, translate("GF p", backend="own"), initial=np.arange(game.num_states))
    go = np.where(P.owner == Owner.CONTROLLER, 0, -1)
    with pytest.raises(StormBridgeError, match="vectorised"):
        induced_mdp(P, go, Owner.CONTROLLER, method="vector")
    _same_mdp(induced_mdp(P, go, Owner.CONTROLLER, method="loop"), induced_mdp(P, go, Owner.CONTROLLER))
    # too many decisions: both paths end in the loop's error
    with pytest.raises(StormBridgeError, match="more than 2"):
        induced_mdp(P, go, Owner.CONTROLLER, max_options=2)


@st.composite
def _silent_games(draw):
    """Small random games with silent entries (only towards higher state numbers: no silent
    cycle), shared successors, zero-probability entries and all three owners."""
    n = draw(st.integers(3, 10))
    b = GameBuilder(ap=["x", "y"])
    owners = [draw(st.sampled_from([Owner.CONTROLLER, Owner.ATTACKER, Owner.NATURE])) for _ in range(n)]
    for o in owners:
        b.add_state(o)
    letters = [None, None, None, (), ("x",), ("y",), ("x", "y")]  # None: silent
    for s, o in enumerate(owners):
        for c in range(1 if o == Owner.NATURE else draw(st.integers(1, 3))):
            succ = draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=3))
            w = draw(st.lists(st.integers(0, 3), min_size=len(succ), max_size=len(succ)))
            if sum(w) == 0:
                w[0] = 1
            ent = []
            for t, wi in zip(succ, w):
                lt = letters[draw(st.integers(0, len(letters) - 1))]
                if lt is None and t <= s:
                    lt = ()
                ent.append((t, wi / sum(w), lt))
            b.add_choice(s, f"a{c}", ent)
    return b.build(initial=0)


@given(_silent_games(), st.sampled_from([Owner.CONTROLLER, Owner.ATTACKER]), st.integers(0, 2**32 - 1),
       st.booleans())
def test_vectorised_induced_mdp_random_silent_games(game, fixed, seed, marks):
    from secplan.verify.automata.translate import translate
    from secplan.verify.storm import StormBridgeError, induced_mdp

    P = build_product(game, translate("GF x & F(y & X !x)", backend="own"), initial=np.arange(game.num_states))
    rng = np.random.default_rng(seed)
    sigma = _random_strategy(P, fixed, rng)
    try:
        loop = induced_mdp(P, sigma, fixed, method="loop", mark_labels=marks)
    except StormBridgeError:
        return
    try:
        vec = induced_mdp(P, sigma, fixed, method="vector", mark_labels=marks)
    except StormBridgeError as exc:
        assert "vectorised" in str(exc)
    else:
        _same_mdp(loop, vec)
    _same_mdp(loop, induced_mdp(P, sigma, fixed, mark_labels=marks))


# -- the phases of the vectorised exploration, one at a time --------------------------------------


def _tiny_flat():
    """Four states, one row each: 0 -silent .5-> 1, 0 -lettered .5-> 2; 1 -silent-> 2;
    2 -lettered-> 2 and -silent, p = 0-> 3; 3 -silent-> 0 (3 is unreachable)."""
    from secplan.verify.storm import induced

    return induced._Flat(
        es=np.array([0, 2, 3, 5, 6]),
        succ=np.array([1, 2, 2, 2, 3, 0]),
        prob=np.array([0.5, 0.5, 1.0, 1.0, 0.0, 1.0]),
        letter=np.array([-1, 0, -1, 0, -1, -1]),
        rel_first=np.arange(4),
        rel_cnt=np.ones(4, dtype=np.int64),
    )


def test_vectorised_phase_needed_states_and_heights():
    from secplan.verify.storm import induced

    need, height = induced._needed_states_and_heights(_tiny_flat(), np.array([0]))
    assert need.tolist() == [True, True, True, False]  # the p = 0 entry does not reach 3
    assert height.tolist() == [2, 1, 0, 3]


def test_vectorised_phase_options_by_height():
    from secplan.verify.storm import induced

    flat = _tiny_flat()
    need, height = induced._needed_states_and_heights(flat, np.array([0]))
    table = induced._options_by_height(flat, need, height, induced._NodeKey(1, 1), None, 8)
    assert table.count.tolist() == [1, 1, 1, 0]
    # one decision each, all to the node (state 2, letter 0): 0's is .5 lettered + .5 * 1 silent
    for n in range(3):
        o = table.first[n]
        assert table.key[table.start[o]:table.start[o + 1]].tolist() == [2]
        assert table.val[table.start[o]:table.start[o + 1]].tolist() == [1.0]


def test_vectorised_phase_first_distinct_keeps_first_of_equal_decisions():
    from secplan.verify.storm import induced

    # candidates: state 0 {1: .5, 2: .5}, state 0 the same, state 1 the same, state 0 {1: 1}, state 0 {1: .5, 2: .5}
    c_state = np.array([0, 0, 1, 0, 0])
    c_start = np.array([0, 2, 4, 6, 7, 9])
    c_key = np.array([1, 2, 1, 2, 1, 2, 1, 1, 2])
    c_val = np.array([0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 1.0, 0.5, 0.5])
    assert induced._first_distinct(c_state, c_start, c_key, c_val).tolist() == [0, 2, 3]
