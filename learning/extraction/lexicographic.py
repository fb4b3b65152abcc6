"""Lexicographic extraction: near-ties of the final table broken by an earlier snapshot.

At every controller product state the controller takes, among the choices whose final value is
within ``tau`` of the best, the one that the snapshot table (learned earlier, at a smaller
discount, see ``MinimaxQConfig.snapshots``) ranks highest; the lowest index on remaining ties.
The final table is near-optimal but, at discounts close to 1, its near-ties let the greedy
controller close loops in transient modes; the snapshot's discount still charges for loops.
``tau`` is hand-tuned (0.005 on the task-sequence case, measured with ``benchmarks/learner.py --quality``);
:mod:`secplan.learning.extraction.attractor` needs none.

References
----------
Hahn, Perez, Schewe, Somenzi, Trivedi, Wojtczak, "Model-Free Reinforcement Learning for
Stochastic Parity Games", CONCUR 2020 (strategies of the surrogate at small enough 1 - gamma
are optimal; several discounts as lexicographic tie-breakers); Gimbert and Zielonka, "Blackwell
optimal strategies in priority mean-payoff games", GandALF 2010.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from secplan.models.game import Owner
from secplan.models.sparse import best_per_state
from secplan.verify.problem.product import Product

__all__ = ["lexicographic_controller"]


def lexicographic_controller(
    product: Product,
    values: NDArray[np.float64],
    tiebreak: NDArray[np.float64],
    tau: float,
    pair: int = 0,
) -> NDArray[np.int64]:
    """The controller that maximises ``tiebreak`` among the choices within ``tau`` of the best
    of ``values`` (both tables of shape (P, Q, R_game)).

    Returns
    -------
    controller : int64 (N,), local choice index at controller states, -1 elsewhere

    Examples
    --------
    >>> from secplan.models.game import GameBuilder
    >>> from secplan.verify.automata.dra import DRA
    >>> from secplan.verify.problem.product import build_product
    >>> b = GameBuilder(ap=["p"]); c = b.add_state(Owner.CONTROLLER)
    >>> for a in "xyz": b.add_choice(c, a, {c: 1.0}, letter=())
    >>> P = build_product(b.build(), DRA.from_function(("p",), 1, 0, 1, lambda q, l: (0, 0)))
    >>> lexicographic_controller(P, np.array([[[0.50, 0.499, 0.40]]]), np.array([[[0.1, 0.3, 0.9]]]), 0.005).tolist()
    [1]
    """
    if tau < 0:
        raise ValueError(f"tau = {tau} must be >= 0")
    owner = np.asarray(product.owner)
    rs = np.asarray(product.row_start)
    cs = product.choice_state
    aut = product.index.aut_state
    shape = (product.dra.num_states, product.game.num_choices)
    for name, t in (("values", values), ("tiebreak", tiebreak)):
        if np.asarray(t)[pair].shape != shape:
            raise ValueError(f"{name} of shape {np.asarray(t).shape} does not fit this product")
    qv = np.asarray(values)[pair][aut[cs], product.base_row]
    tb = np.asarray(tiebreak)[pair][aut[cs], product.base_row]
    best, _ = best_per_state(qv, rs)
    near = qv >= best[cs] - tau
    # among the near-best choices, the tie-breaker's best, first on ties
    _, first = best_per_state(np.where(near, tb, -np.inf), rs)
    return np.where(owner == Owner.CONTROLLER, first, -1).astype(np.int64)
