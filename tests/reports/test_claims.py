"""The paper's claims: intended paths with the automaton advanced along the way, and verdicts
on hand-made strategies whose answers are known."""

import numpy as np
import pytest

from secplan.models.game import Owner
from secplan.models.grid import ACTIONS, GridWorld, compile_grid
from secplan.reports.claims import (
    attacker_acts_along,
    check_attacker_quiet,
    check_high_alert,
    check_long_path,
    check_right_lower,
)
from secplan.reports.plots.modes import IntendedPath, intended_path
from secplan.verify.automata.dra import DRA
from secplan.verify.problem.product import build_product

N, S, E, W = (ACTIONS.index(a) for a in "NSEW")


@pytest.fixture(scope="module")
def seen_b():
    """3 x 3 grid, b at (0, 1); mode 1 once b has been read."""
    world = GridWorld((3, 3), labels={(0, 1): {"b"}})
    gg = compile_grid(world)
    dra = DRA.from_function(gg.game.ap, 2, 0, 1, lambda q, l: (1 if q == 1 or "b" in l else 0, 0))
    P = build_product(gg.game, dra, initial=np.arange(gg.game.num_states))
    return gg, P


def _strategy(P, gg, rule):
    """Controller strategy from rule(cell, mode) -> action index."""
    st = np.full(P.num_states, -1, dtype=np.int64)
    for n in np.flatnonzero(P.owner == Owner.CONTROLLER):
        s, q = P.index.decode(int(n))
        st[n] = rule(gg.layout.cell_of(s), q)
    return st


def test_intended_path_advances_automaton_on_cell_letters(seen_b):
    gg, P = seen_b
    # mode 0: go east; mode 1: go south. From (0,0): E to (0,1) (letter of (0,0) is empty: still
    # mode 0), E to (0,2) (reading b there: mode 1), then S, S to the target (2,2).
    st = _strategy(P, gg, lambda cell, q: E if q == 0 else S)
    p = intended_path(P, gg.world, gg.layout, st, (0, 0), 0, (2, 2))
    assert p.cells == ((0, 0), (0, 1), (0, 2), (1, 2), (2, 2))
    assert p.modes == (0, 0, 1, 1, 1)
    assert p.actions == (E, E, S, S)
    assert p.status == "reached"


def test_intended_path_detects_cycles_and_blocked_moves(seen_b):
    gg, P = seen_b
    west = _strategy(P, gg, lambda cell, q: W)
    p = intended_path(P, gg.world, gg.layout, west, (1, 1), 0, (2, 2))
    # (1,1) -> (1,0) -> (1,0): blocked at the wall, the pair ((1,0), 0) repeats
    assert p.cells == ((1, 1), (1, 0), (1, 0)) and p.status == "cycle" and not p.reached


def test_attacker_acts_along_reads_attacker_states_of_the_path(seen_b):
    gg, P = seen_b
    st = _strategy(P, gg, lambda cell, q: E if q == 0 else S)
    p = intended_path(P, gg.world, gg.layout, st, (0, 0), 0, (2, 2))
    att = np.full(P.num_states, -1, dtype=np.int64)
    for n in np.flatnonzero(P.owner == Owner.ATTACKER):
        s, q = P.index.decode(int(n))
        a = int(gg.layout.control_action[s])
        # attack (push west) only in mode 1 at column 2
        att[n] = W if (q == 1 and gg.layout.cell_of(s)[1] == 2) else a
    acts = attacker_acts_along(P, gg.layout, p, att)
    assert acts == [False, False, True, True]
    c = check_attacker_quiet(p, acts, "hand-made")
    assert c.numbers["first_cells"] == 2 and c.numbers["attacked_first"] == 0 and c.holds is True
    c = check_attacker_quiet(p, [True, False, False, False], "hand-made")
    assert c.holds is False  # 1 of the first 2 cells is not fewer than half


def test_long_path_verdicts_on_surveillance_geometry():
    short = IntendedPath(((2, 3), (3, 3), (4, 3)), (0, 0, 0), (S, S), "reached")
    c = check_long_path(short, (3, 3), 2, "x")
    assert c.holds is False and c.numbers["through_short_cell"] and c.numbers["moves"] == 2
    long = IntendedPath(((2, 3), (2, 2), (3, 2), (4, 2), (4, 3)), (0,) * 5, (W, S, S, E), "reached")
    assert check_long_path(long, (3, 3), 2, "x").holds is True
    stuck = IntendedPath(((2, 3), (2, 2), (2, 3)), (0, 0, 0), (W, E), "cycle")
    c = check_long_path(stuck, (3, 3), 2, "x")
    assert c.holds is False and "does not reach" in c.detail


def test_right_lower_with_odd_width_ignores_middle_column():
    v = np.array([[0.2, 0.9, 0.3], [0.2, 0.0, 0.1]])
    c = check_right_lower(v, "s", "m")
    # left = column 0 (mean 0.2), right = column 2 (mean 0.2): not lower
    assert c.numbers["left_mean"] == pytest.approx(0.2) and c.numbers["right_mean"] == pytest.approx(0.2)
    assert c.holds is False
    v[1, 2] = np.nan
    c = check_right_lower(v, "s", "m")
    assert c.numbers["right_mean"] == pytest.approx(0.3) and c.holds is False
    assert check_right_lower(np.array([[0.5, 0.4], [0.7, 0.1]]), "s", "m").holds is True
    # within the margin: not lower; all values tiny: nothing to judge
    assert check_right_lower(np.array([[0.5, 0.495]]), "s", "m").holds is False
    c = check_right_lower(np.array([[2e-3, 1e-9]]), "s", "m")
    assert c.holds is None and "nothing to compare" in c.detail


def test_high_alert_counts_only_deviations_and_their_places():
    w = GridWorld((5, 5), labels={(2, 2): {"a"}, (4, 0): {"e"}})
    ctrl = np.full((5, 5), E)
    att = ctrl.copy()
    att[2, 1] = N  # next to the danger zone
    att[4, 1] = S  # about to win? the controller goes E from (4,1): away from e, but distance 1 to e
    att[0, 4] = E  # no deviation (same as the controller)
    c = check_high_alert(w, ctrl, att, [(2, 2)], [(4, 0)], "hand", "high alert")
    assert c.numbers["attacked"] == 2 and c.numbers["near"] == 2 and c.numbers["cells"] == 25
    assert c.holds is True
    att[0, 4] = W  # far from both
    c = check_high_alert(w, ctrl, att, [(2, 2)], [(4, 0)], "hand", "high alert")
    assert c.numbers["attacked"] == 3 and c.numbers["near"] == 2 and c.holds is False  # 2/3 < 75 %
    many = np.where(np.arange(25).reshape(5, 5) % 3 == 0, W, E)
    c = check_high_alert(w, ctrl, many, [(2, 2)], [(4, 0)], "hand", "high alert")
    assert c.numbers["attacked"] == 9 and c.holds is False  # 36 % of the cells is not "few"


def test_long_run_absorption_and_stationary_distribution_by_hand():
    """s0 --0.3--> loop A (B marks: accepting), --0.7--> s1 <-> s2 (a 2-cycle without B)."""
    from secplan.models.game import GameBuilder
    from secplan.reports.claims import long_run
    from secplan.verify.automata.dra import inf_bit

    b = GameBuilder(ap=["p"])
    s0, a, s1, s2 = (b.add_state(Owner.NATURE) for _ in range(4))
    b.add_choice(s0, "go", {a: 0.3, s1: 0.7}, letter=())
    b.add_choice(a, "loop", {a: 1.0}, letter={"p"})
    b.add_choice(s1, "to2", {s2: 1.0}, letter=())
    b.add_choice(s2, "to1", {s1: 1.0}, letter=())
    dra = DRA.from_function(("p",), 1, 0, 1, lambda q, l: (0, inf_bit(0) if "p" in l else 0))
    P = build_product(b.build(initial=s0), dra)
    none = np.full(P.num_states, -1)
    lr = long_run(P, none, none, P.index.encode(s0, 0))
    by_acc = dict(zip(lr.accepting.tolist(), lr.absorption.tolist()))
    assert by_acc == {True: pytest.approx(0.3), False: pytest.approx(0.7)}
    assert lr.win_probability == pytest.approx(0.3)
    occ = {s: lr.occupancy[P.index.encode(s, 0)] for s in (s0, a, s1, s2)}
    assert occ[s0] == 0 and occ[a] == pytest.approx(0.3) and occ[s1] == pytest.approx(0.35) == occ[s2]


def test_round_stats_of_a_reversing_attacker_on_a_corridor():
    """1 x 2 corridor, controller always E, attacker always W: from (0,1) the robot goes W with
    0.8 (perpendicular moves are blocked), then stays in (0,0) for ever (W and N/S blocked), so
    in the long run every round is an attack with an anomaly, at (0,0)."""
    import types

    from secplan.reports.claims import long_run
    from secplan.reports.tables import round_stats

    gg = compile_grid(GridWorld((1, 2), labels={(0, 1): {"d"}}, initial=(0, 1)))
    dra = DRA.from_function(gg.game.ap, 1, 0, 1, lambda q, l: (0, 0))
    P = build_product(gg.game, dra, initial=np.arange(gg.game.num_states))
    ctrl = np.where(P.owner == Owner.CONTROLLER, E, -1)
    att = np.where(P.owner == Owner.ATTACKER, W, -1)
    start = P.index.encode(gg.layout.controller_state((0, 1)), 0)
    lr = long_run(P, ctrl, att, start)
    prob = types.SimpleNamespace(product=P, model=types.SimpleNamespace(grid=gg))
    st = round_stats(prob, lr)
    assert st["attack_rate"] == pytest.approx(1.0) and st["anomaly_rate"] == pytest.approx(1.0)
    assert st["outside_d_rate"] == pytest.approx(1.0)  # (0,0) is not in d
    assert st["grid_occupancy"].tolist() == [[pytest.approx(1.0), 0.0]]
    assert st["win_probability"] == 0.0 and st["bottom_sccs"] == 1


def test_deviation_that_does_not_change_the_value_is_not_acting(seen_b):
    """On a 3 x 3 grid with value 1 everywhere, pushing west changes nothing: the deviation is
    counted only without values."""
    from secplan.reports.plots.modes import grid_attack_effect, grid_controller

    gg, P = seen_b
    st = _strategy(P, gg, lambda cell, q: E if q == 0 else S)
    p = intended_path(P, gg.world, gg.layout, st, (0, 0), 0, (2, 2))
    att = np.where(P.owner == Owner.ATTACKER, W, -1)
    flat = np.ones(P.num_states)
    assert attacker_acts_along(P, gg.layout, p, att) == [True, True, True, True]
    assert attacker_acts_along(P, gg.layout, p, att, flat) == [False] * 4
    # value 1 only at (0,2): an attack (push west) from (0,1) under E costs 0.8 of it
    v = np.zeros(P.num_states)
    for q in (0, 1):
        v[P.index.encode(gg.layout.controller_state((0, 2)), q)] = 1.0
    nat = P.owner == Owner.NATURE
    from secplan.reports.plots.modes import row_values

    v[nat] = row_values(P, v)[P.row_start[:-1][nat]]
    gc = grid_controller(P, gg.layout, st, 0)
    eff = grid_attack_effect(P, gg.layout, gc, att, v, 0)
    assert eff[0, 1] == pytest.approx(0.8) and eff[1, 1] == pytest.approx(0.0)
    c = check_high_alert(gg.world, gc, np.full((3, 3), W), [(2, 0)], [(0, 2)], "x", "m", effect=eff)
    # all 9 cells deviate (E vs W); only those where the push costs value count as acting
    n = int(np.sum(eff > 1e-9))
    assert 1 <= n < 9 and c.numbers["attacked"] == n and c.numbers["indifferent_deviations"] == 9 - n
