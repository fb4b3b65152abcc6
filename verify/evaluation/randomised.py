"""Exact worst-case value of a randomised memoryless controller on the product game.

A randomised controller picks choice r at product state n with probability ``pi(r)``. Fixing it
turns every controller state into a nature-like state: :func:`mix_controller` replaces the
choices of each controller state by ONE choice whose entries are those of all its choices,
entry e of choice r weighted ``pi(r) * P(e)``, with the successor and the acceptance marks of e.
A run of the mixed product has the distribution over (state, entry) sequences that the
randomised controller induces on the original one, so every path property -- the Rabin
condition on the entries' marks included -- has the same probability for every attacker
strategy. What remains is an attacker MDP, solved by
:func:`secplan.verify.evaluation.evaluate_controller` with the (only) choice 0 at every controller
state: the exact minimum satisfaction probability and the attacker's best response (a
memoryless strategy of the attacker states, whose choices and numbering are unchanged).

When every controller distribution is a Dirac, :func:`evaluate_randomised_controller` evaluates
the pure strategy on the original product instead, so the numbers are exactly those of
``secplan evaluate --strategy``.

References
----------
Baier and Katoen, *Principles of Model Checking*, 2008, Section 10.6 (MDPs with randomised
schedulers induce Markov chains); Chatterjee, de Alfaro, Henzinger, "The complexity of stochastic
Rabin and Streett games", ICALP 2005 (memoryless strategies of the opponent).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import ArrayLike, NDArray

from secplan.models.game import Owner
from secplan.verify.evaluation.evaluate import CERTIFICATE_TOL, Evaluation, evaluate_controller
from secplan.verify.problem.product import Product
from secplan.verify.problem.strategies import StrategyError, describe_state

__all__ = ["validate_distribution", "pure_strategy", "mix_controller", "evaluate_randomised_controller"]

def validate_distribution(product: Product, distribution: ArrayLike, tol: float = 1e-6) -> NDArray[np.float64]:
    """Check a randomised controller, a probability of every product choice (R,), and return it
    as float64, renormalised per controller state and 0 at every other state.

    Raises
    ------
    StrategyError
        Wrong shape, a negative or non-finite entry, or a controller state whose probabilities
        do not sum to 1 within ``tol``; the message names the product state.

    Examples
    --------
    >>> from secplan.verify.problem.problem import load_problem
    >>> smg = "examples/robot_intruder.smg"  # the repository's example (tests/test_doctests.py runs in its root)
    >>> P = load_problem(smg, formula='F "goal"').product
    >>> pi = np.zeros(P.num_choices); pi[P.row_start[:-1][P.owner == Owner.CONTROLLER]] = 1.0
    >>> pi[:3] = [1.0, 1.0, 0.0]                           # state 0: sums to 2
    >>> try:
    ...     validate_distribution(P, pi)
    ... except StrategyError as exc:
    ...     print(exc)
    randomised controller at product state 0 (game state 0: state 0 [s=0], automaton state 0): probabilities sum to 2.0, not 1
    >>> pi[:3] = [0.5, 0.5, 0.0]
    >>> validate_distribution(P, pi)[:3].tolist()
    [0.5, 0.5, 0.0]
    """
    pi = np.asarray(distribution, dtype=np.float64)
    R = product.num_choices
    if pi.shape != (R,):
        raise StrategyError(f"randomised controller has shape {pi.shape}; expected ({R},), one entry per product choice")
    mine = product.owner[product.choice_state] == Owner.CONTROLLER
    bad = mine & ~(np.isfinite(pi) & (pi >= 0))
    if bad.any():
        n = int(product.choice_state[np.flatnonzero(bad)[0]])
        raise StrategyError(f"randomised controller at {describe_state(product, n)}: probabilities must be finite and >= 0")
    pi = np.where(mine, pi, 0.0)
    sums = np.add.reduceat(pi, product.row_start[:-1]) if R else np.zeros(0)
    ctrl = product.owner == Owner.CONTROLLER
    off = ctrl & (np.abs(sums - 1.0) > tol)
    if off.any():
        n = int(np.flatnonzero(off)[0])
        raise StrategyError(f"randomised controller at {describe_state(product, n)}: probabilities sum to {float(sums[n])!r}, not 1")
    scale = np.where(ctrl, sums, 1.0)[product.choice_state]
    out = pi / scale
    out.setflags(write=False)
    return out


def pure_strategy(product: Product, distribution: NDArray[np.float64]) -> NDArray[np.int64] | None:
    """The pure strategy (local choice index at controller states, -1 elsewhere) when every
    controller distribution is a Dirac, else ``None``."""
    ctrl = product.owner == Owner.CONTROLLER
    mine = ctrl[product.choice_state]
    dirac = mine & (distribution >= 1.0 - CERTIFICATE_TOL)
    count = np.bincount(product.choice_state[dirac], minlength=product.num_states)
    if np.any(count[ctrl] != 1):
        return None
    local = np.arange(product.num_choices, dtype=np.int64) - product.row_start[product.choice_state]
    out = np.full(product.num_states, -1, dtype=np.int64)
    out[product.choice_state[dirac]] = local[dirac]
    return out


def mix_controller(product: Product, distribution: ArrayLike) -> Product:
    """The product with the randomised controller folded in: every controller state keeps one
    choice, the mixture of its choices (see the module docstring); other states are unchanged.

    Entries of probability-0 choices are dropped. ``base_row`` of a mixed choice is the state's
    first game choice (its action name means nothing); ``base_entry`` is kept per entry, so the
    letters and marks of the mixed entries are those of the original ones.

    Examples
    --------
    >>> from secplan.verify.problem.problem import load_problem
    >>> smg = "examples/robot_intruder.smg"  # the repository's example (tests/test_doctests.py runs in its root)
    >>> P = load_problem(smg, formula='F "goal"').product
    >>> pi = np.zeros(P.num_choices); pi[P.row_start[:-1][P.owner == Owner.CONTROLLER]] = 1.0
    >>> pi[:3] = [0.5, 0.5, 0.0]                          # state 0: north or south
    >>> M = mix_controller(P, pi)
    >>> M.num_states == P.num_states, int(np.diff(M.row_start)[0]), M.probability[:3].tolist()
    (True, 1, [0.125, 0.375, 0.5])
    """
    pi = validate_distribution(product, distribution)
    ctrl = product.owner == Owner.CONTROLLER
    cs = product.choice_state
    row_ctrl = ctrl[cs]
    lens = np.diff(product.entry_start)
    entry_row = np.repeat(np.arange(product.num_choices, dtype=np.int64), lens)
    weight = np.where(row_ctrl[entry_row], pi[entry_row], 1.0)
    keep = ~row_ctrl[entry_row] | (pi[entry_row] > 0)
    # new rows: one per controller state, the old ones elsewhere; ordered by state (entries of a
    # state are contiguous in the old layout, so a stable selection keeps them in order)
    first_row = product.row_start[:-1]
    new_row_of_old = np.where(row_ctrl, first_row[cs], np.arange(product.num_choices, dtype=np.int64))
    kept_rows = np.unique(new_row_of_old)  # sorted: the new rows in order
    renum = np.full(product.num_choices, -1, dtype=np.int64)
    renum[kept_rows] = np.arange(kept_rows.size, dtype=np.int64)
    e_new_row = renum[new_row_of_old[entry_row]][keep]
    nrows = np.bincount(cs[kept_rows], minlength=product.num_states)
    nent = np.bincount(e_new_row, minlength=kept_rows.size)
    arrays = dict(
        row_start=np.concatenate([[0], np.cumsum(nrows)]).astype(np.int64),
        entry_start=np.concatenate([[0], np.cumsum(nent)]).astype(np.int64),
        successor=product.successor[keep].astype(np.int64),
        probability=(product.probability * weight)[keep].astype(np.float64),
        marks=product.marks[keep].astype(np.int64),
        base_row=product.base_row[kept_rows].astype(np.int64),
        explicit_base_entry=product.base_entry[keep].astype(np.int64),
    )
    for a in arrays.values():
        a.setflags(write=False)
    return dataclasses.replace(product, **arrays)


def evaluate_randomised_controller(product: Product, distribution: ArrayLike, method: str = "auto") -> Evaluation:
    """Exact minimum satisfaction probability (L) of a randomised memoryless controller at every
    product state, and the attacker's best response (over the original product's choices).

    Parameters
    ----------
    product : Product
    distribution : float array (R,)
        Probability of every product choice at controller states (each state's sum 1); ignored
        elsewhere.
    method : reachability method, as in :func:`secplan.verify.evaluation.evaluate_controller`

    Examples
    --------
    In ``examples/robot_intruder.smg`` the robot's north reaches the goal with probability 3/4
    and otherwise meets the intruder, who blocks it (a trap); south is a trap. Moving north with
    probability x and south otherwise is worth 3x/4 against the blocking intruder:

    >>> from secplan.verify.problem.problem import load_problem
    >>> smg = "examples/robot_intruder.smg"  # the repository's example (tests/test_doctests.py runs in its root)
    >>> P = load_problem(smg, formula='F "goal"').product
    >>> n0 = P.index.encode(0, P.dra.initial)
    >>> pi = np.zeros(P.num_choices); pi[P.row_start[:-1][P.owner == Owner.CONTROLLER]] = 1.0
    >>> r = P.row_start[n0]; pi[r:r + 3] = [0.4, 0.6, 0.0]
    >>> ev = evaluate_randomised_controller(P, pi)
    >>> round(float(ev.values[n0]), 12), ev.fixed
    (0.3, 'randomised controller')
    """
    pi = validate_distribution(product, distribution)
    pure = pure_strategy(product, pi)
    if pure is not None:
        return evaluate_controller(product, pure, method=method)
    mixed = mix_controller(product, pi)
    only = np.where(mixed.owner == Owner.CONTROLLER, 0, -1).astype(np.int64)
    return dataclasses.replace(evaluate_controller(mixed, only, method=method), fixed="randomised controller")
