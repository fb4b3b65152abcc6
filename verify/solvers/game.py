"""Exact values and optimal strategies of the product game: the solver's entry point.

:func:`solve_game` dispatches on the acceptance condition: a product with one Rabin pair (or a
Rabin chain) is solved by strategy improvement (:mod:`secplan.verify.solvers.strategy_improvement`);
one with several pairs is first turned into a parity product with the index appearance record
(:mod:`secplan.verify.solvers.parity`). Both end with the L = U certificate.
"""

from __future__ import annotations

from collections.abc import Callable

from typing import cast

from numpy.typing import ArrayLike

from secplan.models.sparse import SparseGame
from secplan.verify.evaluation import CERTIFICATE_TOL
from secplan.verify.problem.product import Product
from secplan.verify.solvers.parity import solve_rabin_game
from secplan.verify.solvers.strategy_improvement import GameSolution, solve_chain_game

__all__ = ["solve_game"]


def solve_game(
    product: SparseGame,
    controller: ArrayLike | None = None,
    *,
    attacker: ArrayLike | None = None,
    tol: float = CERTIFICATE_TOL,
    max_iterations: int = 500,
    method: str = "iterative",
    progress: Callable[[str], None] | None = None,
) -> GameSolution:
    """Solve the product game exactly by strategy improvement and certify the result.

    Parameters
    ----------
    product : secplan.verify.problem.product.Product
    controller : int array (N,), optional
        Warm start (e.g. a learned greedy strategy); default :func:`reach_warm_start` (the
        qualitative almost-sure strategy on the controller's region, greedy for reaching it
        elsewhere).
    attacker : int array (N,), optional
        The attacker strategy tried first in the certificate (e.g. a learned one); default: the
        best response to the final controller strategy, with the qualitative almost-sure
        strategy on the attacker's region. On a gap the attacker is improved from it. (One
        Rabin pair or chains only; ignored with several pairs.)
    tol : float
        Improvement threshold, neutrality tolerance and certificate tolerance.
    max_iterations : int
    method : reachability method of the evaluations ("iterative": policy iteration with sparse
        LU, the default, about five times faster than "lp" on the case studies; "lp"; "auto")
    progress : callable, optional
        Called with a short message after every iteration (the CLI prints it on stderr).

    Returns
    -------
    GameSolution

    Raises
    ------
    ValueError
        A warm start that does not fit the product.

    Examples
    --------
    The stalling game of docs/semantics.md §6: controller state s may loop without B or go to t, and t returns
    to s through B. Under the loop every value is 0 and no single switch looks better; the
    escape step finds value 1.

    >>> import numpy as np
    >>> from secplan.models.game import GameBuilder, Owner
    >>> from secplan.verify.automata.dra import DRA, Edge, inf_bit
    >>> from secplan.verify.problem.product import build_product
    >>> b = GameBuilder(ap=["p"])
    >>> s = b.add_state(Owner.CONTROLLER); t = b.add_state(Owner.NATURE)
    >>> b.add_choice(s, "loop", {s: 1.0}, letter=()); b.add_choice(s, "go", {t: 1.0}, letter=())
    >>> b.add_choice(t, "back", {s: 1.0}, letter={"p"})
    >>> gfp = DRA(("p",), 0, 1, ((Edge(((1, 0),), 0, inf_bit(0)), Edge(((0, 1),), 0, 0)),))
    >>> P = build_product(b.build(initial=s), gfp)
    >>> sol = solve_game(P, controller=np.array([0, -1]))
    >>> sol.status, sol.values.tolist(), sol.controller.tolist(), sol.escapes
    (<Status.CERTIFIED: 'certified'>, [1.0, 1.0], [1, -1], 1)
    """
    if product.num_pairs > 1:
        # several pairs: a product (its automaton's parity product is built); bare games have one
        return solve_rabin_game(cast(Product, product), controller, tol=tol, max_iterations=max_iterations, method=method,
                                progress=progress)
    return solve_chain_game(product, controller, attacker=attacker, tol=tol, max_iterations=max_iterations, method=method,
                            progress=progress)
