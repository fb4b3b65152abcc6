"""Grid worlds (docs/semantics.md §2): move distributions, round letters, state counts, layout."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from secplan.models.game import SILENT, GameValidationError, Owner
from secplan.models.grid import ACTIONS, ANOMALY, ATTACK, GridWorld, compile_grid, expected_cell, move_distribution

W = GridWorld((7, 9))
ATK, ANO = ATTACK, ANOMALY


def approx(d):
    return {k: pytest.approx(v, abs=1e-12) for k, v in d.items()}


# -- move distributions (hand-derived numbers) --------------------------------------------------

@pytest.mark.parametrize(
    "action, expected",
    [
        ("N", {(2, 4): 0.8, (3, 3): 0.1, (3, 5): 0.1}),
        ("S", {(4, 4): 0.8, (3, 3): 0.1, (3, 5): 0.1}),
        ("E", {(3, 5): 0.8, (2, 4): 0.1, (4, 4): 0.1}),
        ("W", {(3, 3): 0.8, (2, 4): 0.1, (4, 4): 0.1}),
    ],
)
def test_interior_cell(action, expected):
    assert move_distribution(W, (3, 4), action) == approx(expected)


@pytest.mark.parametrize(
    "cell, action, expected",
    [
        # north wall
        ((0, 4), "N", {(0, 4): 0.8, (0, 3): 0.1, (0, 5): 0.1}),
        ((0, 4), "S", {(1, 4): 0.8, (0, 3): 0.1, (0, 5): 0.1}),
        ((0, 4), "E", {(0, 5): 0.8, (0, 4): 0.1, (1, 4): 0.1}),
        ((0, 4), "W", {(0, 3): 0.8, (0, 4): 0.1, (1, 4): 0.1}),
        # south wall
        ((6, 4), "S", {(6, 4): 0.8, (6, 3): 0.1, (6, 5): 0.1}),
        ((6, 4), "E", {(6, 5): 0.8, (5, 4): 0.1, (6, 4): 0.1}),
        # east wall
        ((3, 8), "E", {(3, 8): 0.8, (2, 8): 0.1, (4, 8): 0.1}),
        ((3, 8), "N", {(2, 8): 0.8, (3, 7): 0.1, (3, 8): 0.1}),
        # west wall
        ((3, 0), "W", {(3, 0): 0.8, (2, 0): 0.1, (4, 0): 0.1}),
        ((3, 0), "S", {(4, 0): 0.8, (3, 1): 0.1, (3, 0): 0.1}),
    ],
)
def test_walls(cell, action, expected):
    assert move_distribution(W, cell, action) == approx(expected)


def test_corners():
    assert move_distribution(W, (0, 0), "N") == approx({(0, 0): 0.9, (0, 1): 0.1})
    assert move_distribution(W, (0, 0), "W") == approx({(0, 0): 0.9, (1, 0): 0.1})
    assert move_distribution(W, (0, 0), "E") == approx({(0, 1): 0.8, (0, 0): 0.1, (1, 0): 0.1})
    assert move_distribution(W, (6, 8), "S") == approx({(6, 8): 0.9, (6, 7): 0.1})


def test_next_to_an_obstacle():
    w = GridWorld((3, 3), obstacles={(1, 2)})
    assert move_distribution(w, (1, 1), "E") == approx({(1, 1): 0.8, (0, 1): 0.1, (2, 1): 0.1})
    assert move_distribution(w, (0, 2), "S") == approx({(0, 2): 0.9, (0, 1): 0.1})  # obstacle below, wall east
    assert expected_cell(w, (1, 1), "E") == (1, 1)
    gg = compile_grid(w)
    assert gg.game.counts()["controller"] == 8 and gg.layout.cell_state[1, 2] == -1
    with pytest.raises(ValueError, match="obstacle"):
        gg.layout.controller_state((1, 2))
    for outside in ((-1, 0), (0, 3), (3, 0)):  # a negative index must not wrap around
        with pytest.raises(ValueError, match="outside the 3 x 3 grid"):
            gg.layout.controller_state(outside)


def test_absorbing_cell():
    w = GridWorld((3, 3), absorbing={(1, 1)}, labels={(1, 1): {"g"}})
    for a in ACTIONS:
        assert move_distribution(w, (1, 1), a) == {(1, 1): 1.0}
        assert expected_cell(w, (1, 1), a) == (1, 1)
    gg = compile_grid(w)
    g, lay = gg.game, gg.layout
    for a in ACTIONS:
        for b in ACTIONS:
            s = lay.nature_state((1, 1), a, b)
            (e,) = g.entries(g.row_start[s])
            assert lay.cell_of(int(g.successor[e])) == (1, 1) and g.probability[e] == 1.0
            assert g.letter_of(e) == ({"g", ATK} if a != b else {"g"})


# -- round letters ---------------------------------------------------------------------------


def nature_entries(gg, cell, a, b):
    g, lay = gg.game, gg.layout
    s = lay.nature_state(cell, a, b)
    assert g.owner[s] == Owner.NATURE and g.num_choices_of[s] == 1
    r = int(g.row_start[s])
    return {lay.cell_of(int(g.successor[e])): (float(g.probability[e]), g.letter_of(e)) for e in g.entries(r)}


def test_letters_interior_attack_north_to_east():
    gg = compile_grid(GridWorld((7, 9), labels={(3, 4): {"d"}}))
    got = nature_entries(gg, (3, 4), "N", "E")
    assert got == {
        (3, 5): (pytest.approx(0.8), {"d", ATK, ANO}),
        (4, 4): (pytest.approx(0.1), {"d", ATK, ANO}),
        (2, 4): (pytest.approx(0.1), {"d", ATK}),
    }


def test_letters_interior_no_attack():
    gg = compile_grid(W)
    assert nature_entries(gg, (3, 4), "N", "N") == {
        (2, 4): (pytest.approx(0.8), frozenset()),
        (3, 3): (pytest.approx(0.1), {ANO}),
        (3, 5): (pytest.approx(0.1), {ANO}),
    }
    # opposite attack: never reaches the expected cell, always an anomaly
    assert nature_entries(gg, (3, 4), "N", "S") == {
        (4, 4): (pytest.approx(0.8), {ATK, ANO}),
        (3, 3): (pytest.approx(0.1), {ATK, ANO}),
        (3, 5): (pytest.approx(0.1), {ATK, ANO}),
    }


def test_letters_north_wall():
    gg = compile_grid(W)
    # a = a' = N at the north wall: the robot stays with 0.8 and that is no anomaly
    assert nature_entries(gg, (0, 4), "N", "N") == {
        (0, 4): (pytest.approx(0.8), frozenset()),
        (0, 3): (pytest.approx(0.1), {ANO}),
        (0, 5): (pytest.approx(0.1), {ANO}),
    }
    # a = E, a' = N: the attacker pushes into the wall; staying is an anomaly, slipping east is not
    assert nature_entries(gg, (0, 4), "E", "N") == {
        (0, 4): (pytest.approx(0.8), {ATK, ANO}),
        (0, 3): (pytest.approx(0.1), {ATK, ANO}),
        (0, 5): (pytest.approx(0.1), {ATK}),
    }


def _oracle(shape, cell, a, b, slip=0.2):
    """Independent letter oracle: brute force over the three executed directions."""
    d = {"N": (-1, 0), "S": (1, 0), "E": (0, 1), "W": (0, -1)}
    perp = {"N": "EW", "S": "EW", "E": "NS", "W": "NS"}

    def go(x, k):
        y = (x[0] + d[k][0], x[1] + d[k][1])
        return y if 0 <= y[0] < shape[0] and 0 <= y[1] < shape[1] else x

    exp = go(cell, a)
    out = {}
    for k, p in ((b, 1 - slip), (perp[b][0], slip / 2), (perp[b][1], slip / 2)):
        y = go(cell, k)
        lp, _ = out.get(y, (0.0, None))
        out[y] = (lp + p, frozenset(({ATK} if a != b else set()) | ({ANO} if y != exp else set())))
    return out


@pytest.mark.parametrize("cell", [(3, 4), (0, 4), (6, 0), (2, 8)])
def test_letters_of_every_action_pair(cell):
    gg = compile_grid(W)
    for a in ACTIONS:
        for b in ACTIONS:
            got = nature_entries(gg, cell, a, b)
            want = _oracle(W.shape, cell, a, b)
            assert set(got) == set(want), (cell, a, b)
            for y in want:
                assert got[y][0] == pytest.approx(want[y][0]) and got[y][1] == want[y][1], (cell, a, b, y)


def test_player_moves_are_silent_and_choice_order_is_actions():
    gg = compile_grid(W)
    g, lay = gg.game, gg.layout
    c = lay.controller_state((2, 3))
    for k, a in enumerate(ACTIONS):
        (e,) = g.entries(int(g.row_start[c]) + k)
        assert g.letter[e] == SILENT and int(g.successor[e]) == lay.attacker_state((2, 3), a)
        for kb, b in enumerate(ACTIONS):
            (e2,) = g.entries(int(g.row_start[lay.attacker_state((2, 3), a)]) + kb)
            assert g.letter[e2] == SILENT and int(g.successor[e2]) == lay.nature_state((2, 3), a, b)
    assert lay.control_action[lay.nature_state((2, 3), "E", "W")] == 2
    assert lay.attack_action[lay.nature_state((2, 3), "E", "W")] == 3


def test_state_counts_7x9():
    c = compile_grid(W).game.counts()
    assert (c["controller"], c["attacker"], c["nature"], c["states"]) == (63, 252, 1008, 1323)
    assert c["choices"] == 63 * 4 + 252 * 4 + 1008
    # entries: one per player choice, and per (cell, a, a') the number of distinct landing cells
    nat = sum(len(_oracle(W.shape, x, a, b)) for x in W.cells() for a in ACTIONS for b in ACTIONS)
    assert c["entries"] == 63 * 4 + 252 * 4 + nat == 4252


def test_world_validation():
    with pytest.raises(GameValidationError, match="outside"):
        GridWorld((2, 2), labels={(2, 0): {"x"}})
    with pytest.raises(GameValidationError, match="obstacle and absorbing|both an obstacle"):
        GridWorld((2, 2), obstacles={(0, 1)}, absorbing={(0, 1)})
    with pytest.raises(GameValidationError, match="reserved"):
        GridWorld((2, 2), labels={(0, 0): {ATK}})
    with pytest.raises(GameValidationError, match="initial cell"):
        GridWorld((2, 2), obstacles={(0, 0)})
    with pytest.raises(GameValidationError, match="slip"):
        GridWorld((2, 2), slip=1.5)
    assert GridWorld((2, 2), labels={(0, 0): {"x"}, (1, 1): set()}) == GridWorld((2, 2), labels={(0, 0): {"x"}})
    assert GridWorld((2, 2), slip=0.1) != GridWorld((2, 2))


# -- every generated grid world validates ----------------------------------------------------


@st.composite
def worlds(draw):
    rows, cols = draw(st.integers(1, 5)), draw(st.integers(1, 5))
    cells = [(r, c) for r in range(rows) for c in range(cols)]
    kinds = draw(st.lists(st.sampled_from([0, 0, 0, 1, 2]), min_size=len(cells), max_size=len(cells)))
    obstacles = {c for c, k in zip(cells, kinds) if k == 1}
    free = [c for c in cells if c not in obstacles]
    if not free:
        obstacles.discard(cells[0])
        free = [cells[0]]
    absorbing = {c for c, k in zip(cells, kinds) if k == 2}
    labels = {c: draw(st.sets(st.sampled_from("abc"), max_size=2)) for c in free if draw(st.booleans())}
    slip = draw(st.sampled_from([0.0, 0.2, 1.0]) | st.floats(0.0, 1.0))
    return GridWorld((rows, cols), labels=labels, obstacles=obstacles, absorbing=absorbing, slip=slip,
                     initial=draw(st.sampled_from(free)))


@given(worlds())
def test_every_generated_world_validates(world):
    gg = compile_grid(world)  # validates (raises otherwise)
    g, lay = gg.game, gg.layout
    sums = np.add.reduceat(g.probability, g.entry_start[:-1])
    assert np.allclose(sums, 1.0, atol=1e-12, rtol=0)
    C = len(world.cells())
    assert g.num_states == 21 * C and lay.num_cells == C
    nat = np.flatnonzero(g.owner == Owner.NATURE)
    assert np.all(g.num_choices_of[nat] == 1)
    # every landing cell is a free neighbour (or the cell itself), never an obstacle
    for s in nat[:: max(1, len(nat) // 40)]:
        x = lay.cell_of(int(s))
        a, b = int(lay.control_action[s]), int(lay.attack_action[s])
        for e in g.entries(int(g.row_start[s])):
            y = lay.cell_of(int(g.successor[e]))
            assert y not in world.obstacles and abs(y[0] - x[0]) + abs(y[1] - x[1]) <= 1
            letter = g.letter_of(e)
            assert (ATK in letter) == (a != b)
            assert (ANO in letter) == (y != expected_cell(world, x, ACTIONS[a]))
            assert letter - {ATK, ANO} == world.label(x)
