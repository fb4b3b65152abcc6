"""Any policy checked against ground truth: its exact worst-case value on the product game.

A *policy* is a Python callable from the controller's observation
(:class:`secplan.learning.envs.observation.ObservationLayout`: ``[row, column, q]`` on grids, ``[s, q]``
otherwise; the observation of :class:`secplan.learning.envs.controller.ControllerEnv`) to an action (an
integer, a local choice index) or to a probability vector over the ``num_actions`` actions (a
randomised policy, e.g. a softmax network). :func:`query_policy` calls it once per controller
state of the product -- every (game state, automaton state) pair the controller can be in --
and :func:`evaluate_policy` computes the exact minimum satisfaction probability from every
product state against the attacker's best response
(:func:`secplan.verify.evaluation.randomised.evaluate_randomised_controller`; for a randomised policy the attacker
faces an MDP) and the upper bound U of the best controller against that response: where
U = L the policy is optimal.

Because the automaton state is part of the observation, a memoryless policy of the
observations is a finite-memory policy of the game, which is all the controller ever needs
(docs/semantics.md §6).

References
----------
Bozkurt, Wang, Pajic, ICRA 2021 (the product game and its attacker); Chatterjee, Jurdzinski,
Henzinger, SODA 2004 (pure memoryless strategies suffice on the product).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from secplan.errors import InputError
from secplan.learning.envs.observation import ObservationLayout
from secplan.models.game import Owner
from secplan.verify.evaluation import CERTIFICATE_TOL, Evaluation, evaluate_attacker
from secplan.verify.problem.problem import Problem
from secplan.verify.evaluation.randomised import evaluate_randomised_controller, pure_strategy

__all__ = ["Policy", "PolicyError", "PolicyEvaluation", "query_policy", "evaluate_policy"]

Policy = Callable[[NDArray[np.int64]], Any]
"""``policy(observation) -> action | probability vector``."""

PROBABILITY_TOLERANCE = 1e-6


class PolicyError(InputError):
    """A policy raised, or returned something that is not a legal action or distribution; the
    message names the observation."""


@dataclass(frozen=True, eq=False)
class PolicyEvaluation:
    """The exact worst-case value of a policy.

    Attributes
    ----------
    values : float64 (N,)
        L: satisfaction probability under the policy and the attacker's best response.
    upper : float64 (N,)
        U: the best controller value against that response (U >= game value >= L).
    certified : bool (N,)
        ``U - L <= tol``: the policy is optimal there.
    distribution : float64 (R,)
        The policy's probability of every product choice at controller states (0 elsewhere).
    strategy : int64 (N,) or None
        The pure strategy when the policy is deterministic, else ``None``.
    attacker : int64 (N,)
        The attacker's best response.
    lower_eval, upper_eval : Evaluation
    queries : int
        Calls of the policy (one per controller state of the product).
    seconds : float
    """

    values: NDArray[np.float64]
    upper: NDArray[np.float64]
    certified: NDArray[np.bool_]
    distribution: NDArray[np.float64]
    strategy: NDArray[np.int64] | None
    attacker: NDArray[np.int64]
    lower_eval: Evaluation
    upper_eval: Evaluation
    queries: int
    seconds: float

    @property
    def randomised(self) -> bool:
        return self.strategy is None


def _as_distribution(out: Any, k: int, A: int, where: str) -> NDArray[np.float64]:
    """The policy's answer as a distribution over the ``A`` actions (``k`` of them legal)."""
    if isinstance(out, tuple):
        raise PolicyError(f"policy returned a tuple at {where}; return an action or a probability vector "
                          "(for stable-baselines3, wrap model.predict(obs)[0])")
    try:
        arr = np.asarray(out)
    except Exception as exc:  # noqa: BLE001 - anything unconvertible is the policy's error
        raise PolicyError(f"policy returned {out!r} at {where}: not an action or a probability vector") from exc
    legal = f"legal actions: 0..{k - 1}"
    if arr.dtype.kind in "iu" and arr.size == 1:
        a = int(arr.reshape(()))
        if not 0 <= a < k:
            raise PolicyError(f"policy returned action {a} at {where}; {legal}")
        d = np.zeros(A)
        d[a] = 1.0
        return d
    if arr.dtype.kind == "f" and arr.ndim == 1 and arr.size == A:
        p = arr.astype(np.float64)
        if not np.all(np.isfinite(p)) or np.any(p < -PROBABILITY_TOLERANCE):
            raise PolicyError(f"policy returned probabilities {p.tolist()} at {where}: not finite and >= 0")
        p = np.clip(p, 0.0, None)
        if np.any(p[k:] > PROBABILITY_TOLERANCE):
            bad = int(np.flatnonzero(p[k:] > PROBABILITY_TOLERANCE)[0]) + k
            raise PolicyError(f"policy gives probability {p[bad]!r} to illegal action {bad} at {where}; {legal}")
        total = float(p[:k].sum())
        if abs(total - 1.0) > PROBABILITY_TOLERANCE:
            raise PolicyError(f"policy's probabilities sum to {total!r} at {where}, not 1")
        p[k:] = 0.0
        return p / total
    raise PolicyError(f"policy returned {arr.tolist()!r} (dtype {arr.dtype}, shape {arr.shape}) at {where}: "
                      f"expected an integer action or a float vector of {A} probabilities")


def query_policy(problem: Problem, policy: Policy) -> NDArray[np.float64]:
    """Ask ``policy`` at every controller state of the product (in product-state order) and
    return its probability of every product choice (R,), 0 at the other states.

    Raises
    ------
    PolicyError
        The policy raised, returned an illegal action, or a vector that is not a distribution
        over the legal actions; the message names the observation.

    Examples
    --------
    >>> from secplan.verify.problem.problem import load_problem
    >>> smg = "examples/robot_intruder.smg"  # the repository's example (tests/test_doctests.py runs in its root)
    >>> p = load_problem(smg, formula='F "goal"')
    >>> query_policy(p, lambda obs: 0)[:3].tolist()          # state 0: always north
    [1.0, 0.0, 0.0]
    >>> try:
    ...     query_policy(p, lambda obs: 2 if obs[0] == 0 else 1)
    ... except PolicyError as exc:
    ...     print(exc)
    policy returned action 1 at observation [2, 0] (state 2 [s=2], automaton state 0); legal actions: 0..0
    """
    P = problem.product
    layout = ObservationLayout.of(problem)
    A = layout.num_actions(Owner.CONTROLLER)
    pi = np.zeros(P.num_choices, dtype=np.float64)
    for n in np.flatnonzero(P.owner == Owner.CONTROLLER).tolist():  # Python ints
        lo, hi = int(P.row_start[n]), int(P.row_start[n + 1])
        obs = layout.observe(n, Owner.CONTROLLER)
        try:
            out = policy(obs)
        except Exception as exc:  # noqa: BLE001 - the policy's failure, reported with its input
            raise PolicyError(f"policy raised {type(exc).__name__}: {exc} at {layout.describe(n)}") from exc
        pi[lo:hi] = _as_distribution(out, hi - lo, A, layout.describe(n))[: hi - lo]
    pi.setflags(write=False)
    return pi


def evaluate_policy(problem: Problem, policy: Policy, tol: float = CERTIFICATE_TOL, method: str = "auto") -> PolicyEvaluation:
    """The exact worst-case value of ``policy`` at every product state (see the module docstring).

    Examples
    --------
    The robot of ``examples/robot_intruder.smg`` moving north is worth 3/4 (the intruder blocks
    when it can); a fair coin between north and south is worth 3/8:

    >>> from secplan.verify.problem.problem import load_problem
    >>> smg = "examples/robot_intruder.smg"  # the repository's example (tests/test_doctests.py runs in its root)
    >>> p = load_problem(smg, formula='F "goal"')
    >>> n0 = p.product.index.encode(0, p.product.dra.initial)
    >>> north = evaluate_policy(p, lambda obs: 0)
    >>> float(north.values[n0]), bool(north.certified[n0]), north.randomised, north.queries
    (0.75, True, False, 4)
    >>> coin = evaluate_policy(p, lambda obs: np.array([0.5, 0.5, 0.0]) if obs[0] == 0 else 0)
    >>> round(float(coin.values[n0]), 12), bool(coin.certified[n0]), coin.randomised
    (0.375, False, True)
    """
    t0 = time.perf_counter()
    P = problem.product
    pi = query_policy(problem, policy)
    low = evaluate_randomised_controller(P, pi, method=method)
    up = evaluate_attacker(P, low.strategy, method=method)
    ok = np.abs(up.values - low.values) <= tol
    for a in (ok,):
        a.setflags(write=False)
    return PolicyEvaluation(
        values=low.values,
        upper=up.values,
        certified=ok,
        distribution=pi,
        strategy=pure_strategy(P, pi),
        attacker=low.strategy,
        lower_eval=low,
        upper_eval=up,
        queries=int(np.sum(P.owner == Owner.CONTROLLER)),
        seconds=time.perf_counter() - t0,
    )
