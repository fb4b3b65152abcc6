"""What the agents of the environments see: the one place that knows the observation layout.

An observation is an int64 vector:

==========  ====================================  ==========================================
model       controller                            attacker
==========  ====================================  ==========================================
grid        ``[row, column, q]``                  ``[row, column, q, a]``, a the controller's
                                                  action (index into N, S, E, W)
otherwise   ``[s, q]``                            ``[s, q]``
==========  ====================================  ==========================================

with s the game state and q the automaton state. Both players know the current cell and the
automaton state (docs/semantics.md §2: no sensing attack); the attacker also sees the controller's action,
which in a PRISM-games model is part of the game state. Actions are local choice indices
``0..k-1`` of the current state; the action mask marks the ``k`` legal ones among
``num_actions`` (the largest ``k`` of the player's states).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from secplan.models.game import Owner
from secplan.models.grid import ACTIONS, GridGame, GridLayout
from secplan.verify.problem.problem import Problem
from secplan.verify.problem.product import Product

__all__ = ["ObservationLayout"]


@dataclass(frozen=True, eq=False)
class ObservationLayout:
    """Observations and action masks of the controller and the attacker on a product.

    Attributes
    ----------
    product : the product game
    grid : the compiled grid (world, game, layout) of a grid model, else ``None``

    Examples
    --------
    >>> from secplan.verify.problem.problem import load_problem
    >>> p = load_problem("surveillance")
    >>> obs = ObservationLayout.of(p)
    >>> n = p.product.index.encode(p.model.grid.layout.controller_state((2, 3)), 0)
    >>> obs.observe(n).tolist(), obs.state_of(obs.observe(n), Owner.CONTROLLER) == n
    ([2, 3, 0], True)
    >>> obs.nvec(Owner.CONTROLLER).tolist(), obs.nvec(Owner.ATTACKER).tolist(), obs.num_actions(Owner.ATTACKER)
    ([7, 9, 11], [7, 9, 11, 4], 4)
    >>> obs.describe(n)
    'observation [2, 3, 0] (cell (2, 3), automaton state 0)'
    """

    product: Product
    grid: GridGame | None = None

    @staticmethod
    def of(problem: Problem) -> ObservationLayout:
        """The layout of a loaded problem."""
        return ObservationLayout(problem.product, problem.model.grid)

    @property
    def cells(self) -> GridLayout | None:
        """The grid layout (cells <-> game states), or ``None``."""
        return None if self.grid is None else self.grid.layout

    def nvec(self, player: Owner | int) -> NDArray[np.int64]:
        """Upper bounds (exclusive) of every component, for ``gymnasium.spaces.MultiDiscrete``."""
        Q = self.product.dra.num_states
        cells = self.cells
        if cells is not None:
            rows, cols = cells.shape
            base = [rows, cols, Q]
            return np.array(base + ([len(ACTIONS)] if Owner(int(player)) == Owner.ATTACKER else []), dtype=np.int64)
        return np.array([self.product.game.num_states, Q], dtype=np.int64)

    def num_actions(self, player: Owner | int) -> int:
        """The largest number of choices of a state of ``player`` (at least 1)."""
        k = np.diff(self.product.game.row_start)[self.product.game.owner == Owner(int(player))]
        return max(int(k.max()) if k.size else 1, 1)

    def observe(self, n: int, player: Owner | int | None = None) -> NDArray[np.int64]:
        """The observation at product state ``n`` in ``player``'s layout (default: the owner's;
        nature states as the controller's). The attacker's view of a state where no controller
        action is pending has action component 0."""
        s, q = self.product.index.decode(int(n))
        cells = self.cells
        if cells is None:
            return np.array([s, q], dtype=np.int64)
        r, c = cells.cell_of(s)
        if player is None:
            player = Owner.ATTACKER if self.product.owner[n] == Owner.ATTACKER else Owner.CONTROLLER
        if Owner(int(player)) == Owner.ATTACKER:
            return np.array([r, c, q, max(int(cells.control_action[s]), 0)], dtype=np.int64)
        return np.array([r, c, q], dtype=np.int64)

    def state_of(self, observation: NDArray[np.int64], player: Owner | int) -> int:
        """The product state of ``player`` that ``observation`` describes (-1 if none)."""
        o = [int(v) for v in np.asarray(observation).ravel()]
        cells = self.cells
        if cells is None:
            s, q = o
        else:
            r, c, q = o[:3]
            s = int(cells.cell_state[r, c])
            if s >= 0 and Owner(int(player)) == Owner.ATTACKER:
                s = cells.attacker_state((r, c), o[3])
        if s < 0 or not 0 <= q < self.product.dra.num_states:
            return -1
        return int(self.product.index.encode(s, q))

    def mask(self, n: int) -> NDArray[np.int8]:
        """The action mask at product state ``n``: 1 for the legal local choices."""
        k = int(self.product.row_start[n + 1] - self.product.row_start[n])
        owner = int(self.product.owner[n])
        m = np.zeros(self.num_actions(owner if owner != Owner.NATURE else Owner.CONTROLLER), dtype=np.int8)
        m[:k] = 1
        return m

    def action_names(self, n: int) -> list[str]:
        """The action names of the choices of product state ``n``."""
        g = self.product.game
        rows = range(int(self.product.row_start[n]), int(self.product.row_start[n + 1]))
        return [g.action_names[int(g.action[self.product.base_row[r]])] for r in rows]

    def describe(self, n: int) -> str:
        """``observation [..] (cell (r, c) | game state name, automaton state q)`` for messages."""
        s, q = self.product.index.decode(int(n))
        cells = self.cells
        where = f"cell {cells.cell_of(s)}" if cells is not None else self.product.game.state_name(s)
        if cells is not None and self.product.owner[n] == Owner.ATTACKER:
            where += f", controller action {ACTIONS[int(cells.control_action[s])]}"
        return f"observation {self.observe(n).tolist()} ({where}, automaton state {q})"
