"""Automaton modes and grid slices of product-game strategies and values.

A memoryless strategy on the product is a finite-memory strategy on the game whose modes are
automaton states (docs/semantics.md §6). The figures and the claims look at one mode at a time: a mode is
chosen by *following the automaton on letters* (:func:`follow_word`), never by a hard-coded
state index, and a product array is then cut into a rows x columns picture for that mode
(:func:`grid_controller`, :func:`grid_attacker`, :func:`grid_values`).
:func:`intended_path` follows the controller's most likely cell sequence (its intended moves)
with the automaton advanced on the letters along the way.

Conventions: strategies are int64 arrays over product states holding the *local* choice index
at the states of the player and -1 elsewhere; for a grid the local choice k is ``ACTIONS[k]``
for both players (secplan.models.grid). A cell whose product state does not exist in the mode (not
reachable) gets -1 (actions) or NaN (values).

References
----------
Bozkurt, Wang, Pajic, ICRA 2021, Section V and Figs. 1-2 (strategies drawn per automaton mode).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from secplan.models.grid import ACTIONS, GridLayout, GridWorld, expected_cell
from secplan.models.sparse import row_values

__all__ = [
    "follow_word",
    "grid_controller",
    "grid_attacker",
    "grid_values",
    "row_values",
    "attack_effect",
    "grid_attack_effect",
    "IntendedPath",
    "intended_path",
]

Cell = tuple[int, int]


def follow_word(dra, word: Iterable[Iterable[str]], start: int | None = None) -> int:
    """The automaton state reached from ``start`` (default: the initial state) on ``word``.

    Examples
    --------
    >>> from secplan.verify.automata.dra import DRA
    >>> seen = DRA.from_function(("u",), 2, 0, 1, lambda q, l: (1 if (q or "u" in l) else 0, 0))
    >>> follow_word(seen, []), follow_word(seen, [set(), {"u"}, set()])
    (0, 1)
    """
    q = int(dra.initial if start is None else start)
    for letter in word:
        q, _ = dra.step(q, frozenset(letter))
    return int(q)


def _cell_product_states(product, layout: GridLayout, q: int) -> NDArray[np.int64]:
    """Product state of (controller state of every cell, q); -1 for obstacles / unreachable."""
    cs = layout.cell_state
    out = np.full(cs.shape, -1, dtype=np.int64)
    ok = cs >= 0
    out[ok] = product.index.table[cs[ok], q]
    return out


def grid_controller(product, layout: GridLayout, strategy: NDArray[np.int64], q: int) -> NDArray[np.int64]:
    """The controller's action index (into ``ACTIONS``) at every cell in mode ``q``; -1 where the
    product state (cell, q) does not exist or the strategy has no choice there."""
    n = _cell_product_states(product, layout, q)
    out = np.full(n.shape, -1, dtype=np.int64)
    ok = n >= 0
    out[ok] = np.asarray(strategy)[n[ok]]
    return out


def grid_attacker(
    product, layout: GridLayout, controller: NDArray[np.int64], attacker: NDArray[np.int64], q: int
) -> NDArray[np.int64]:
    """The attacker's executed action at every cell in mode ``q`` when the controller plays the
    grid action ``controller`` (from :func:`grid_controller`); -1 where there is none.

    The attacker state after the controller's (silent) move is (cell, controller action) with
    the automaton still in ``q``. The attacker deviates where the result differs from
    ``controller``.
    """
    cs = layout.cell_state
    out = np.full(cs.shape, -1, dtype=np.int64)
    ok = (cs >= 0) & (controller >= 0)
    if not np.any(ok):
        return out
    att_states = layout.num_cells + 4 * cs[ok] + controller[ok]
    n = product.index.table[att_states, q]
    vals = np.where(n >= 0, np.asarray(attacker)[np.maximum(n, 0)], -1)
    out[ok] = vals
    return out


def grid_values(product, layout: GridLayout, values: NDArray[np.float64], q: int) -> NDArray[np.float64]:
    """``values`` (over product states) at every cell's controller state in mode ``q``; NaN where
    that product state does not exist."""
    n = _cell_product_states(product, layout, q)
    out = np.full(n.shape, np.nan)
    ok = n >= 0
    out[ok] = np.asarray(values, dtype=np.float64)[n[ok]]
    return out


def attack_effect(product, state: int, no_attack: int, chosen: int, rv: NDArray[np.float64]) -> float:
    """How much the attacker's ``chosen`` local choice at product ``state`` lowers the value
    compared with ``no_attack`` (the controller's own action), under row values ``rv``."""
    r0 = int(product.row_start[state])
    return float(rv[r0 + no_attack] - rv[r0 + chosen])


def grid_attack_effect(product, layout: GridLayout, controller: NDArray[np.int64], attacker: NDArray[np.int64],
                       values: NDArray[np.float64], q: int) -> NDArray[np.float64]:
    """Per cell in mode ``q``: the value without attack minus the value of the attacker's chosen
    action (``values`` over product states, e.g. the exact game values). 0 where the attacker
    does not deviate or is indifferent; NaN where there is no attacker state.

    Examples
    --------
    >>> from secplan.models.grid import GridWorld, compile_grid
    >>> from secplan.verify.automata.dra import DRA
    >>> from secplan.verify.problem.product import build_product
    >>> gg = compile_grid(GridWorld((1, 2)))
    >>> P = build_product(gg.game, DRA.from_function(gg.game.ap, 1, 0, 1, lambda q, l: (0, 0)),
    ...                   initial=np.arange(gg.game.num_states))
    >>> v = np.zeros(P.num_states); v[P.index.encode(gg.layout.controller_state((0, 1)), 0)] = 1.0
    >>> nat = P.owner == 2; v[nat] = row_values(P, v)[P.row_start[:-1][nat]]  # Pr(next cell is (0, 1))
    >>> east = np.where(P.owner == 0, 2, -1); west = np.where(P.owner == 1, 3, -1)
    >>> grid_attack_effect(P, gg.layout, grid_controller(P, gg.layout, east, 0), west, v, 0).round(2).tolist()
    [[0.8, 0.8]]
    """
    rv = row_values(product, values)
    cs = layout.cell_state
    out = np.full(cs.shape, np.nan)
    for r, c in zip(*np.nonzero((cs >= 0) & (controller >= 0))):
        a = int(controller[r, c])
        n = int(product.index.table[layout.num_cells + 4 * int(cs[r, c]) + a, q])
        if n >= 0:
            out[r, c] = attack_effect(product, n, a, int(attacker[n]), rv)
    return out


@dataclass(frozen=True)
class IntendedPath:
    """A controller's intended cell sequence.

    Attributes
    ----------
    cells : the visited cells, the start first
    modes : the automaton state at each cell (before the cell's round)
    actions : the controller's action index at each cell but the last
    status : "reached" (the target was entered), "cycle" (a (cell, mode) pair repeated),
        "stopped" (no product state or no choice), or "too long"
    """

    cells: tuple[Cell, ...]
    modes: tuple[int, ...]
    actions: tuple[int, ...]
    status: str

    @property
    def reached(self) -> bool:
        return self.status == "reached"

    def __len__(self) -> int:
        return len(self.cells)


def intended_path(
    product,
    world: GridWorld,
    layout: GridLayout,
    strategy: NDArray[np.int64],
    start: Cell,
    q: int,
    target: Cell | Sequence[Cell],
    max_steps: int | None = None,
) -> IntendedPath:
    """Follow the controller's intended moves from ``start`` in mode ``q`` until a target cell.

    At cell x in mode q the controller picks a = strategy[(x, q)]; the robot goes to
    expected(x, a) and the automaton reads the round's letter L(x) (no attack, no anomaly: the
    intended move). Stops on entering a target, on a repeated (cell, mode) pair, or when the
    product state or the choice is missing.

    Examples
    --------
    >>> from secplan.models.grid import GridWorld, compile_grid
    >>> from secplan.verify.automata.dra import DRA
    >>> from secplan.verify.problem.product import build_product
    >>> gg = compile_grid(GridWorld((1, 3)))
    >>> one = DRA.from_function(gg.game.ap, 1, 0, 1, lambda q, l: (0, 0))
    >>> P = build_product(gg.game, one, initial=np.arange(gg.game.num_states))
    >>> east = np.where(P.owner == 0, 2, -1)          # local choice 2 is "E"
    >>> p = intended_path(P, gg.world, gg.layout, east, (0, 0), 0, (0, 2))
    >>> p.cells, p.status
    (((0, 0), (0, 1), (0, 2)), 'reached')
    """
    targets = {tuple(target)} if np.ndim(target) == 1 else {tuple(t) for t in target}  # type: ignore[arg-type]
    limit = max_steps if max_steps is not None else layout.num_cells * product.dra.num_states + 1
    cells: list[Cell] = [tuple(map(int, start))]  # type: ignore[list-item]
    modes = [int(q)]
    actions: list[int] = []
    seen = {(cells[0], modes[0])}
    status = "too long"
    for _ in range(limit):
        x, qx = cells[-1], modes[-1]
        s = int(layout.cell_state[x])
        n = int(product.index.table[s, qx]) if s >= 0 else -1
        a = int(strategy[n]) if n >= 0 else -1
        if a < 0:
            status = "stopped"
            break
        y = expected_cell(world, x, ACTIONS[a])
        q2, _ = product.dra.step(qx, world.label(x))
        actions.append(a)
        cells.append(y)
        modes.append(int(q2))
        if y in targets:
            status = "reached"
            break
        if (y, int(q2)) in seen:
            status = "cycle"
            break
        seen.add((y, int(q2)))
    return IntendedPath(tuple(cells), tuple(modes), tuple(actions), status)
