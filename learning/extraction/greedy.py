"""Greedy strategies of a minimax-Q value table, as arrays over product states.

The table ``values[p, q, r]`` (see :mod:`secplan.learning.minimax_q`) is read at product state n =
(s, q) through the product's own index: the rows of n are game rows ``base_row``, so the greedy
choice is the local index of the best row -- argmax for the controller, argmin for the attacker,
lowest index on ties, as in the learner. Where the learner skipped the attacker's turn, the
attacker's strategy is the forced no-attack choice (the other choices were never updated there).

References
----------
Bozkurt, Wang, Pajic, ICRA 2021, Section IV (learning ends with greedy strategies).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from secplan.models.game import Owner
from secplan.models.sparse import best_per_state
from secplan.verify.problem.product import Product

__all__ = ["greedy_strategies", "best_pair"]


def greedy_strategies(
    product: Product,
    values: NDArray[np.float64],
    pair: int = 0,
    skip: NDArray[np.bool_] | None = None,
    forced: NDArray[np.int64] | None = None,
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]:
    """Greedy controller and attacker strategies and the estimate V over product states.

    Parameters
    ----------
    product : the product built from every game state (``initial=arange(S)``)
    values : float64 (P, Q, R_game)
    pair : which pair's table (``multi_pair``)
    skip, forced : from ``ProductEnvironment.attacker_skip`` when the run skipped attacker turns

    Returns
    -------
    controller, attacker : int64 (N,), the Strategy convention
    V : float64 (N,), max / min of the choice values (NaN at nature states)

    Examples
    --------
    >>> from secplan.models.game import GameBuilder
    >>> from secplan.verify.automata.dra import DRA
    >>> from secplan.verify.problem.product import build_product
    >>> b = GameBuilder(ap=["p"]); c = b.add_state(Owner.CONTROLLER); a = b.add_state(Owner.ATTACKER)
    >>> n = b.add_state(Owner.NATURE)
    >>> b.add_choice(c, "x", {a: 1.0}); b.add_choice(c, "y", {a: 1.0})
    >>> b.add_choice(a, "u", {n: 1.0}); b.add_choice(a, "v", {n: 1.0}); b.add_choice(n, "t", {c: 1.0}, letter=())
    >>> P = build_product(b.build(), DRA.from_function(("p",), 1, 0, 1, lambda q, l: (0, 0)))
    >>> ctrl, att, V = greedy_strategies(P, np.array([[[0.2, 0.7, 0.5, 0.5, 0.0]]]))
    >>> ctrl.tolist(), att.tolist(), V[:2].tolist()
    ([1, -1, -1], [-1, 0, -1], [0.7, 0.5])
    """
    owner = np.asarray(product.owner)
    rs = np.asarray(product.row_start)
    cs = product.choice_state
    aut = product.index.aut_state
    table = np.asarray(values)[pair]
    if table.shape != (product.dra.num_states, product.game.num_choices):
        raise ValueError(f"value table of shape {table.shape} does not fit this product")
    qv = table[aut[cs], product.base_row]
    sign = np.where(owner == Owner.ATTACKER, -1.0, 1.0)
    key = sign[cs] * qv
    best, first = best_per_state(key, rs)  # first on ties
    V = sign * best
    if skip is not None and forced is not None:
        gs = product.index.game_state
        sk = (owner == Owner.ATTACKER) & skip[gs, aut]
        if np.any(sk):
            n = np.flatnonzero(sk)
            first = first.copy()
            first[n] = forced[gs[n]]
            V[n] = table[aut[n], product.game.row_start[gs[n]] + forced[gs[n]]]
    ctrl = np.where(owner == Owner.CONTROLLER, first, -1).astype(np.int64)
    att = np.where(owner == Owner.ATTACKER, first, -1).astype(np.int64)
    V = np.where(owner == Owner.NATURE, np.nan, V)
    return ctrl, att, V


def best_pair(product: Product, values: NDArray[np.float64], starts: NDArray[np.int64]) -> int:
    """With several Rabin pairs (pair index in the state), the pair whose greedy estimate is
    largest on average over the product states ``starts``: the controller commits to it, which
    gives a lower bound on the game value."""
    if values.shape[0] == 1:
        return 0
    means = [float(np.nanmean(greedy_strategies(product, values, p)[2][starts])) for p in range(values.shape[0])]
    return int(np.argmax(means))
