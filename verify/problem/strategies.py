"""Strategies on the product: validation of strategy arrays and the choices a strategy leaves.

A pure memoryless strategy of a player is an int64 array over product states: the local choice
index at the player's states, -1 elsewhere (docs/semantics.md §6). :func:`validate_strategy` is the one
check every consumer runs (evaluation, solvers, strategy files, Storm); its errors name the
product state with its game state and automaton state.

Examples
--------
>>> from secplan.verify.problem.problem import load_problem
>>> P = load_problem("surveillance").product
>>> validate_strategy(P, np.where(P.owner == 0, 7, -1), 0)
Traceback (most recent call last):
...
secplan.verify.problem.strategies.StrategyError: controller strategy at product state 0 (...): choice 7 is out of range 0..3
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from secplan.errors import InputError
from secplan.models.game import Owner
from secplan.models.sparse import SparseGame
from secplan.verify.problem.product import Product

__all__ = ["StrategyError", "describe_state", "validate_strategy", "allowed_choices", "lift_game_strategy"]


class StrategyError(InputError):
    """A strategy array does not fit the product (length, range, owner)."""


def describe_state(product: SparseGame, n: int) -> str:
    """``product state n (game state s: NAME, automaton state q)``, for error messages."""
    if not isinstance(product, Product):  # a bare game (e.g. solvers.reachability.ArrayGame)
        return f"state {n}"
    s, q = product.index.decode(n)
    return f"product state {n} (game state {s}: {product.game.state_name(s)}, automaton state {q})"


def validate_strategy(product: SparseGame, strategy: ArrayLike, player: Owner | int) -> NDArray[np.int64]:
    """Check a strategy array of ``player`` over the product's states; return it as int64.

    Raises
    ------
    StrategyError
        Wrong length or dtype, a choice out of range at a state the player owns, or a value
        other than -1 at another state; the message names the product state and its
        (game state, automaton state).
    """
    player = Owner(int(player))
    who = player.name.lower()
    arr = np.asarray(strategy)
    N = product.num_states
    if arr.ndim != 1 or arr.shape[0] != N:
        raise StrategyError(f"{who} strategy has shape {arr.shape}; expected ({N},), one entry per product state")
    if arr.dtype.kind not in "iu":
        if arr.dtype.kind == "f" and np.all(np.isfinite(arr)) and np.all(arr == np.round(arr)):
            arr = arr.astype(np.int64)
        else:
            raise StrategyError(f"{who} strategy must be an integer array, not {arr.dtype}")
    arr = arr.astype(np.int64)
    mine = product.owner == player
    k = np.diff(product.row_start)
    bad = mine & ((arr < 0) | (arr >= k))
    if bad.any():
        n = int(np.flatnonzero(bad)[0])
        raise StrategyError(
            f"{who} strategy at {describe_state(product, n)}: choice {int(arr[n])} is out of range 0..{int(k[n]) - 1}"
        )
    other = ~mine & (arr != -1)
    if other.any():
        n = int(np.flatnonzero(other)[0])
        owner = Owner(int(product.owner[n])).name.lower()
        raise StrategyError(
            f"{who} strategy at {describe_state(product, n)}: the state is owned by the {owner}, so the entry must be -1, "
            f"not {int(arr[n])}"
        )
    return arr


def allowed_choices(product: SparseGame, strategy: ArrayLike, player: Owner | int) -> NDArray[np.bool_]:
    """(R,) the choices left when ``player`` follows ``strategy`` (validated): the chosen row at
    the player's states, every row elsewhere."""
    player = Owner(int(player))
    arr = validate_strategy(product, strategy, player)
    rs = np.asarray(product.row_start)
    mine = np.asarray(product.owner) == player
    allowed = ~np.repeat(mine, np.diff(rs))  # every row of the other owners' states
    allowed[rs[:-1][mine] + arr[mine]] = True  # the chosen row at the player's states
    return allowed


def lift_game_strategy(product: Product, strategy: ArrayLike, player: Owner | int) -> NDArray[np.int64]:
    """A memoryless strategy over game states (local choice indices, -1 elsewhere) as a strategy
    over product states (the same choice whatever the automaton state)."""
    arr = np.asarray(strategy, dtype=np.int64)
    if arr.shape != (product.game.num_states,):
        raise StrategyError(f"game strategy has shape {arr.shape}; expected ({product.game.num_states},)")
    out = arr[product.index.game_state]
    return np.where(product.owner == Owner(int(player)), out, -1).astype(np.int64)
