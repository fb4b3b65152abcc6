"""Discount annealing, model-based: raise the surrogate's discounts towards 1 until its greedy
strategies are certified optimal by the exact evaluation.

The default schedule (:func:`default_schedule`) starts at the paper's (0.999, 0.99, 0.9) and
raises the gaps to 1 to increasing powers, so that their ratios shrink too. At every step the surrogate game is solved by
policy iteration (warm-started from the previous step's strategies), and its greedy controller
sigma and attacker tau are judged by :func:`secplan.verify.evaluation.certify`: L(sigma) is the exact
guaranteed value of sigma, U(tau) the exact value the controller can get against tau. A step is
*certified* where L(sigma) = U(tau) (within ``tol``) at every product state of interest: then
both greedy strategies are optimal there. The procedure stops at the first certified step.

Prop. 1 of the paper says the surrogate's values converge to the satisfaction probabilities as
the discounts go to 1 in the right order (gamma_C, gamma_B, gamma faster and faster); it says
nothing about a finite step, so the step at which certification happens is measured here.

References
----------
Bozkurt, Wang, Pajic, ICRA 2021, Prop. 1; Bozkurt, Wang, Zavlanos, Pajic, ICRA 2020 (the
two-discount construction and its limit); Xuan, Bozkurt, Pajic, Wang, arXiv:2404.05074 (2024),
on the discounts' limits.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from secplan.verify.evaluation import CERTIFICATE_TOL, certify
from secplan.verify.problem.product import Product
from secplan.verify.solvers.surrogate import PAPER_DISCOUNTS, solve_surrogate
from secplan.verify.status import Result, Status

__all__ = ["AnnealStep", "AnnealingResult", "default_schedule", "anneal"]


@dataclass(frozen=True)
class AnnealStep:
    """One step of the schedule.

    Attributes
    ----------
    gamma, gamma_b, gamma_c : the discounts
    certified : bool, L(sigma) = U(tau) at every state of interest
    controller_optimal : bool, L(sigma) equals the game value there (only when ``exact`` given)
    max_gap : float, max over the states of interest of U(tau) - L(sigma)
    max_regret : float or None, max of value - L(sigma) (only when ``exact`` given)
    certified_fraction : float, share of the states of interest with L = U
    surrogate_iterations : int
    seconds : float
    """

    gamma: float
    gamma_b: float
    gamma_c: float
    certified: bool
    controller_optimal: bool | None
    max_gap: float
    max_regret: float | None
    certified_fraction: float
    surrogate_iterations: int
    seconds: float


@dataclass(frozen=True, eq=False)
class AnnealingResult(Result):
    """Outcome of :func:`anneal`.

    Attributes
    ----------
    status : Status: CERTIFIED (some step certified) or NOT_CERTIFIED (the schedule ran out)
    steps : tuple of AnnealStep
    certified_at : (gamma, gamma_b, gamma_c) of the first certified step, or None
    controller, attacker : int64 (N,) the greedy strategies of the last step
    lower, upper : float64 (N,) their bounds
    seconds : float
    """

    steps: tuple[AnnealStep, ...]
    certified_at: tuple[float, float, float] | None
    controller: NDArray[np.int64]
    attacker: NDArray[np.int64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]


def default_schedule(steps: int = 4, start: Sequence[float] = PAPER_DISCOUNTS, kind: str = "power") -> list[tuple[float, float, float]]:
    """Discount triples (gamma, gamma_B, gamma_C) from ``start`` towards 1.

    ``kind="power"`` (default): step k raises every gap to 1 to the power k + 1, relative to the
    paper's exponents: ``1 - gamma_C = (1 - start_C)^(k+1)``, and likewise for gamma_B and gamma,
    so with the paper's start 1 - gamma_C = 10^-(1+k), 1 - gamma_B = 10^-(2+2k),
    1 - gamma = 10^-(3+3k): the gaps shrink *and so do their ratios*
    (1 - gamma) / (1 - gamma_B) and (1 - gamma_B) / (1 - gamma_C), which the limit of Prop. 1
    needs. ``kind="linear"``: every gap times 1/10 per step (ratios fixed); measured on the
    surveillance case study this does not converge: the surrogate stays about 0.017 away from
    the exact value (benchmarks/solver.py). Four power steps reach 1 - gamma = 1e-12; beyond
    that float64 linear solves lose their accuracy.

    Examples
    --------
    >>> [tuple(float(f"{1 - g:.0e}") for g in t) for t in default_schedule(2)]
    [(0.001, 0.01, 0.1), (1e-06, 0.0001, 0.01)]
    >>> [tuple(float(f"{1 - g:.0e}") for g in t) for t in default_schedule(2, kind="linear")]
    [(0.001, 0.01, 0.1), (0.0001, 0.001, 0.01)]
    """
    if kind not in ("power", "linear"):
        raise ValueError(f"annealing: schedule kind {kind!r} is not 'power' or 'linear'")
    out = []
    for k in range(int(steps)):
        if kind == "power":
            out.append(tuple(1.0 - (1.0 - float(g)) ** (k + 1) for g in start))
        else:
            out.append(tuple(1.0 - (1.0 - float(g)) * 0.1**k for g in start))
    return out  # type: ignore[return-value]


def anneal(
    product: Product,
    schedule: Sequence[Sequence[float]] | None = None,
    *,
    exact: NDArray[np.float64] | None = None,
    states: NDArray[np.bool_] | None = None,
    tol: float = CERTIFICATE_TOL,
    stop_when_certified: bool = True,
    progress: Callable[[str], None] | None = None,
) -> AnnealingResult:
    """Raise the discounts along ``schedule`` until the greedy surrogate strategies are certified.

    Parameters
    ----------
    product : secplan.verify.problem.product.Product (one Rabin pair)
    schedule : sequence of (gamma, gamma_b, gamma_c); default :func:`default_schedule`
    exact : float array (N,), optional
        The game values (e.g. from :func:`secplan.verify.solvers.game.solve_game`), to
        report the controller's regret ``value - L(sigma)`` as well.
    states : bool array (N,), optional
        The product states that must be certified (default: all).
    tol : float
    stop_when_certified : bool
        Stop at the first certified step (default) or run the whole schedule.
    progress : callable, optional

    Returns
    -------
    AnnealingResult

    Examples
    --------
    A controller state choosing between a B loop and a C loop: the greedy controller picks the
    B loop at once.

    >>> from secplan.models.game import GameBuilder, Owner
    >>> from secplan.verify.automata.dra import DRA, Edge, fin_bit, inf_bit
    >>> from secplan.verify.problem.product import build_product
    >>> b = GameBuilder(ap=["p"]); s = b.add_state(Owner.CONTROLLER)
    >>> n = b.add_state(Owner.NATURE); m = b.add_state(Owner.NATURE)
    >>> b.add_choice(s, "good", {n: 1.0}); b.add_choice(s, "bad", {m: 1.0})
    >>> b.add_choice(n, "tick", {s: 1.0}, letter={"p"}); b.add_choice(m, "tock", {s: 1.0}, letter=())
    >>> gfp = DRA(("p",), 0, 1, ((Edge(((1, 0),), 0, inf_bit(0)), Edge(((0, 1),), 0, 0)),))
    >>> res = anneal(build_product(b.build(initial=s), gfp))
    >>> res.status, res.certified_at, len(res.steps)
    (<Status.CERTIFIED: 'certified'>, (0.999, 0.99, 0.9), 1)
    """
    t0 = time.perf_counter()
    sched = [tuple(float(g) for g in t) for t in (schedule if schedule is not None else default_schedule())]
    if not sched:
        raise ValueError("annealing: the schedule is empty")
    for t in sched:
        if len(t) != 3:
            raise ValueError(f"annealing: schedule entry {t} is not (gamma, gamma_B, gamma_C)")
    mask = np.ones(product.num_states, dtype=bool) if states is None else np.asarray(states, dtype=bool)
    steps: list[AnnealStep] = []
    sigma = tau = None
    certified_at = None
    cert = None
    for g, gb, gc in sched:
        t1 = time.perf_counter()
        sur = solve_surrogate(product, g, gb, gc, controller=sigma, attacker=tau)
        sigma, tau = sur.controller, sur.attacker
        cert = certify(product, sigma, attacker=tau, tol=tol)
        gap = (cert.upper - cert.lower)[mask]
        ok = bool(np.all(cert.certified[mask])) and cert.status in (Status.CERTIFIED, Status.GAP)
        regret = None
        c_opt = None
        if exact is not None:
            r = (np.asarray(exact) - cert.lower)[mask]
            regret = float(r.max()) if r.size else 0.0
            c_opt = bool(regret <= tol)
        step = AnnealStep(g, gb, gc, ok, c_opt, float(gap.max()) if gap.size else 0.0, regret,
                          float(np.mean(cert.certified[mask])) if mask.any() else 1.0, sur.iterations,
                          time.perf_counter() - t1)
        steps.append(step)
        if progress is not None:
            progress(f"discounts ({g:.8g}, {gb:.8g}, {gc:.8g}): certified {step.certified_fraction:.1%}, "
                     f"max gap {step.max_gap:.3g}" + (f", max regret {regret:.3g}" if regret is not None else ""))
        if ok and certified_at is None:
            certified_at = (g, gb, gc)
            if stop_when_certified:
                break
    assert cert is not None and sigma is not None and tau is not None
    return AnnealingResult(
        status=Status.CERTIFIED if certified_at is not None else Status.NOT_CERTIFIED,
        steps=tuple(steps),
        certified_at=certified_at,
        controller=sigma,
        attacker=tau,
        lower=cert.lower,
        upper=cert.upper,
        seconds=time.perf_counter() - t0,
    )
