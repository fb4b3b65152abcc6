"""The pipeline that computes a report's outcome: solve, learn, evaluate, cross-check.

:func:`compute` turns a loaded :class:`secplan.verify.problem.problem.Problem` into an
:class:`Outcome` (plain arrays, frozen):

1. solve the product game exactly (strategy improvement with its L = U certificate) and the
   discounted surrogate of Prop. 1 (values and greedy strategies);
2. learn with minimax-Q over several seeds (generators from one ``SeedSequence``), with
   checkpoints for the learning curve;
3. evaluate every controller strategy exactly (its certified worst-case value, the attacker's
   best response) and every attacker strategy (the controller's best response);
4. cross-check evaluations with Storm (each call in a child process with a timeout).

Nothing here draws or writes a report: :mod:`secplan.reports.reproduce` turns an outcome into one.
"""

from __future__ import annotations

import tempfile
import time
import types
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from secplan.errors import InputError
from secplan.models.game import Owner
from secplan.verify.evaluation import CERTIFICATE_TOL, certify
from secplan.verify.problem.problem import initial_product_state
from secplan.verify.solvers import solve_game, solve_surrogate
from secplan.verify.status import Status
from secplan.verify.storm import check_controller

from secplan.learning.config import MinimaxQConfig, resolve_config

from secplan.reports.studies.seeds import run_seeds
from secplan.reports.studies.spec import ModelRef

__all__ = [
    "Budget",
    "BUDGETS",
    "StrategyPair",
    "LearningCurve",
    "StormVerdict",
    "Outcome",
    "PresetResult",
    "compute",
    "initial_state",
    "STORM_PRECISION",
    "STORM_TIMEOUT",
]


@dataclass(frozen=True)
class Budget:
    """How much learning a run does.

    Attributes
    ----------
    name : "quick" or "paper"
    episodes, steps : minimax-Q episodes and steps (rounds) per episode
    seeds : number of learning runs
    checkpoints : learning-curve points per run (the last one is the end of learning)
    storm_timeout : seconds each Storm cross-check may take
    certified_budget : episodes and steps of the ``certified`` preset's runs, or None for the
        preset's own budget (2^15 x 2^10)
    executor : "inline" (the seeds one after the other in this process) or "dask" (a local Dask
        cluster, one single-threaded worker per core: the executor of ``secplan sweep``)
    """

    name: str
    episodes: int
    steps: int
    seeds: int
    checkpoints: int
    storm_timeout: float = 30.0
    certified_budget: tuple[int, int] | None = None
    executor: str = "inline"


BUDGETS: Mapping[str, Budget] = types.MappingProxyType({
    # quick: the whole `reproduce surveillance` in well under 3 minutes on a 2-core machine; the
    # certified preset at the same number of steps
    "quick": Budget("quick", episodes=2**14, steps=2**9, seeds=3, checkpoints=8, storm_timeout=30.0,
                    certified_budget=(2**14, 2**9)),
    # the paper's budget (Section V): 2^19 episodes of 2^10 steps; the certified preset at its own
    # budget (2^15 x 2^10); the seeds on a local Dask cluster
    "paper": Budget("paper", episodes=2**19, steps=2**10, seeds=3, checkpoints=12, storm_timeout=120.0,
                    executor="dask"),
})  # read-only, like every public registry


@dataclass(frozen=True, eq=False)
class StrategyPair:
    """Controller and attacker strategies (product arrays, local choice or -1) with their exact
    evaluations.

    Attributes
    ----------
    name : which strategies ("exact optimal", "surrogate greedy", "learned, seed 0", ...)
    controller, attacker : int64 (N,)
    lower : float (N,) certified value of the controller (worst case over all attackers)
    upper : float (N,) or None, value of the controller's best response to the attacker
    estimate : float (N,) or None, the method's own value estimate (surrogate values, Q values)
    response : int64 (N,) or None, the controller's best response to the attacker (attains upper)
    """

    name: str
    controller: NDArray[np.int64]
    attacker: NDArray[np.int64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64] | None = None
    estimate: NDArray[np.float64] | None = None
    response: NDArray[np.int64] | None = None


@dataclass(frozen=True, eq=False)
class LearningCurve:
    """Exact worst-case value of the greedy controller at checkpoints.

    ``worst_case`` and ``estimate`` (the learner's own V) are at the model's initial state,
    ``mean_worst_case`` and ``mean_estimate`` are means over the controller's game states with the
    automaton initial (every cell of a grid); all have shape (seeds, checkpoints)."""

    episodes: NDArray[np.int64]
    worst_case: NDArray[np.float64]
    estimate: NDArray[np.float64]
    mean_worst_case: NDArray[np.float64] | None = None
    mean_estimate: NDArray[np.float64] | None = None


@dataclass(frozen=True)
class StormVerdict:
    """Storm's check of the evaluations of some strategy pairs.

    ``status`` is "agrees" or "disagrees" (over the pairs in ``checked``), or, when no pair was
    checked, "skipped", "timed out" or "failed"; ``not_checked`` holds "pair: reason" for every
    pair Storm did not check. Use :meth:`summary` for one line that never says more than that.
    """

    status: str
    detail: str
    max_difference: float | None = None
    checked: tuple[str, ...] = ()
    not_checked: tuple[str, ...] = ()

    def summary(self) -> str:
        """One line: what agreed or disagreed, and what was not checked and why.

        Examples
        --------
        >>> StormVerdict("agrees", "", 0.0, ("learned",), ("exact optimal: timed out",)).summary()
        'agrees for learned (max difference 0.00e+00); not checked: exact optimal: timed out'
        >>> StormVerdict("skipped", "stormpy is not installed").summary()
        'not checked (skipped): stormpy is not installed'
        """
        if self.status not in ("agrees", "disagrees"):
            return f"not checked ({self.status}): {self.detail}"
        diff = f" (max difference {self.max_difference:.2e})" if self.max_difference is not None else ""
        line = f"{self.status} for {', '.join(self.checked) or 'every pair'}{diff}"
        if self.not_checked:
            line += "; not checked: " + "; ".join(self.not_checked)
        return line


@dataclass(frozen=True, eq=False)
class PresetResult:
    """One learning preset over the seeds, for the side-by-side comparison of the report.

    Attributes
    ----------
    preset : "paper" or "certified"
    config : the fully resolved configuration every seed used (``MinimaxQConfig.resolved``)
    extraction : the controller extraction of the preset (``greedy`` for paper)
    worst_case : float (seeds,), exact worst-case value at the initial state of each seed's
        extracted controller
    curve_episodes : int (K,), the checkpoints
    curve_worst_case : float (seeds, K), the same value along the learning curve
    runs : the run directories (relative to the report), or () when none was kept
    """

    preset: str
    config: Mapping[str, Any]
    extraction: str
    worst_case: NDArray[np.float64]
    curve_episodes: NDArray[np.int64]
    curve_worst_case: NDArray[np.float64]
    runs: tuple[str, ...] = ()


@dataclass(frozen=True, eq=False)
class Outcome:
    """Everything the numbers of a report come from.

    ``problem`` is a :class:`secplan.verify.problem.problem.Problem` (model, objective, product);
    ``exact`` holds the exact values in ``lower`` (= ``upper`` where certified). ``seconds`` is
    in the order the steps ran; an outcome is never changed after it is built (frozen, and
    :func:`compute` takes what it does not measure itself, such as the load time, as arguments).
    """

    problem: Any
    budget: Budget
    exact: StrategyPair
    exact_status: str
    certified: bool
    surrogate: StrategyPair | None
    learned: tuple[StrategyPair, ...]
    curve: LearningCurve | None
    storm: StormVerdict
    seconds: dict[str, float]
    seeds: tuple[int, ...] = ()
    extra: Mapping[str, Any] = field(default_factory=dict)
    backend: str = "own"
    presets: tuple[PresetResult, ...] = ()
    """Every learning preset side by side (``certified`` is the run behind ``learned``, ``paper``
    the one behind ``paper_recipe``)."""
    paper_recipe: tuple[StrategyPair, ...] = ()
    """The paper's recipe (preset ``paper``, greedy extraction) per seed, shown beside ``learned``
    (the ``certified`` preset, the default of ``secplan learn``)."""

    def tie_values(self, pair: StrategyPair) -> NDArray[np.float64] | None:
        """Values that decide whether an attacker's deviation matters: the exact game values for
        the exact optimal pair (its choice among equally good actions is the solver's,
        arbitrary); None (every deviation counts) for the other pairs."""
        return self.exact.lower if pair is self.exact else None

    def pairs(self, learned: int | None = None) -> list[StrategyPair]:
        """The exact pair, the surrogate pair (if any) and the first ``learned`` learned pairs
        (all when None)."""
        ls = list(self.learned) if learned is None else list(self.learned[:learned])
        return [self.exact] + ([self.surrogate] if self.surrogate is not None else []) + ls



initial_state = initial_product_state
"""The product state of the model's initial game state with the automaton initial
(:func:`secplan.verify.problem.problem.initial_product_state`, under the name the report modules use)."""


def _seed_states(seed: int, n: int) -> list[int]:
    """``n`` independent 64-bit stream states from one SeedSequence (docs/style.md §8)."""
    return [int(c.generate_state(1, dtype=np.uint64)[0]) for c in np.random.SeedSequence(seed).spawn(n)]


def _solve_exact(problem, progress: Callable[[str], None] | None = None) -> tuple[StrategyPair, str, bool, float]:
    """The exact game solution (strategy improvement) with its L = U certificate, exactly as
    ``secplan solve`` computes it (same tolerance, no warm start)."""
    t0 = time.perf_counter()
    sol = solve_game(problem.product, tol=CERTIFICATE_TOL, progress=progress)
    pair = StrategyPair("exact optimal", np.asarray(sol.controller), np.asarray(sol.attacker),
                        np.asarray(sol.values), np.asarray(sol.upper), None, None)
    status = (f"{sol.status} ({sol.iterations} strategy evaluations, {sol.escapes} escapes; "
              f"{int(np.sum(sol.certified))} of {sol.certified.size} states certified, max gap {sol.max_gap:.2e})")
    return pair, status, sol.status is Status.CERTIFIED, time.perf_counter() - t0


def _solve_surrogate(problem) -> tuple[StrategyPair, float]:
    h = problem.model.hyper
    t0 = time.perf_counter()
    s = solve_surrogate(problem.product, h.gamma, h.gamma_B, h.gamma_C)
    cert = certify(problem.product, s.controller, s.attacker).require()
    name = "surrogate greedy" if s.status is Status.OPTIMAL else f"surrogate greedy ({s.status})"
    return (StrategyPair(name, s.controller, s.attacker, cert.lower, cert.upper, s.values,
                         cert.upper_eval.strategy),
            time.perf_counter() - t0)


def _learning_config(problem, budget: Budget):
    changes: dict[str, Any] = {"episodes": budget.episodes, "steps": budget.steps}
    if budget.name != "paper":
        # a short run: the schedules reach their floor halfway through (the paper's 2^-15 per
        # episode would leave alpha and epsilon near their start values)
        h = problem.model.hyper
        changes["alpha_decay"] = (h.alpha_start - h.alpha_end) / max(1.0, 0.5 * budget.episodes)
        changes["epsilon_decay"] = (h.epsilon_start - h.epsilon_end) / max(1.0, 0.5 * budget.episodes)
    return MinimaxQConfig.from_hyperparameters(problem.model.hyper, **changes)


def _learn(problem, budget: Budget, seeds: int, seed: int, runs_dir: Path | None,
           progress: Callable[[str], None] | None, ref: ModelRef | None = None,
           ) -> tuple[tuple[StrategyPair, ...], tuple[StrategyPair, ...], LearningCurve, float, dict[str, Any],
                      tuple[PresetResult, ...]]:
    """``seeds`` runs of :func:`secplan.learning.run.learn` with the ``certified`` preset (the
    default of ``secplan learn``: the "learned" pairs) and ``seeds`` runs with the paper's recipe
    at ``budget`` (the "paper recipe" pairs), each writing its run directory under ``runs_dir``
    (so ``secplan evaluate --strategy`` can read it), then the exact certificate of every pair.
    Returns the learned pairs, the paper-recipe pairs, the learned pairs' learning curve, the
    seconds, the manifest's ``learning`` entry and both presets side by side."""
    P = problem.product
    g0 = int(problem.model.game.initial[0])
    cfg = _learning_config(problem, budget)
    ctrl_states = np.flatnonzero(np.asarray(problem.model.game.owner) == Owner.CONTROLLER)
    t0 = time.perf_counter()
    # int seeds for learn's own SeedSequence: children 0..seeds-1 of one SeedSequence for the paper
    # recipe (as before presets), the next `seeds` children for the certified preset
    states = [int(s % 2**63) for s in _seed_states(seed, 2 * seeds)]
    seed_list, cert_seeds = states[:seeds], states[seeds:]
    episodes, steps = budget.certified_budget or (None, None)
    ccfg = resolve_config("certified", problem.model.hyper, multi_pair=P.num_pairs > 1,
                          **({"episodes": episodes, "steps": steps} if episodes else {}))
    with tempfile.TemporaryDirectory() as tmp:
        base = runs_dir if runs_dir is not None else Path(tmp)
        results = run_seeds(problem, ref, cfg, seed_list, base, budget.checkpoints, budget.executor)
        cresults = run_seeds(problem, ref, ccfg, cert_seeds, base / "certified", budget.checkpoints, budget.executor)
    t_learn = sum(r.seconds_learning for r in results + cresults)

    def pairs_of(runs, name: str) -> tuple[StrategyPair, ...]:
        """Each run's extracted controller (``LearningResult.controller``) and greedy attacker."""
        out = []
        for k, res in enumerate(runs):
            cert = certify(P, res.controller, res.attacker).require()
            out.append(StrategyPair(f"{name}, seed {k}", res.controller, res.attacker, cert.lower, cert.upper,
                                    res.estimate, cert.upper_eval.strategy))
        return tuple(out)

    learned = pairs_of(cresults, "learned")
    paper = pairs_of(results, "paper recipe")
    marks = np.asarray(cresults[0].curve["episodes"], dtype=np.int64) if cresults else np.zeros(0, np.int64)
    curve = LearningCurve(
        marks,
        np.array([np.asarray(r.curve["worst_case"], dtype=float)[:, g0] for r in cresults]),
        np.array([np.asarray(r.curve["estimate"], dtype=float)[:, g0] for r in cresults]),
        np.array([np.nanmean(np.asarray(r.curve["worst_case"], dtype=float)[:, ctrl_states], axis=1) for r in cresults]),
        np.array([np.nanmean(np.asarray(r.curve["estimate"], dtype=float)[:, ctrl_states], axis=1) for r in cresults]))
    kept = runs_dir is not None
    presets = (
        PresetResult("paper", cfg.resolved(), "greedy", np.array([p.lower[initial_state(problem)] for p in paper]),
                     np.asarray(results[0].curve["episodes"], dtype=np.int64) if results else np.zeros(0, np.int64),
                     np.array([np.asarray(r.curve["worst_case"], dtype=float)[:, g0] for r in results]),
                     tuple(f"runs/seed-{k}" for k in range(seeds)) if kept else ()),
        PresetResult("certified", ccfg.resolved(), ccfg.extract,
                     np.array([float(r.worst_case[ccfg.extract][g0]) for r in cresults]),
                     marks, curve.worst_case,
                     tuple(f"runs/certified/seed-{k}" for k in range(seeds)) if kept else ()),
    )
    if progress:
        for k, v in enumerate(presets[1].worst_case):
            progress(f"learned (certified preset, {ccfg.extract} extraction), seed {k}: exact worst-case value "
                     f"{v:.4f} at the initial state")
        for k, v in enumerate(presets[0].worst_case):
            progress(f"paper recipe (greedy extraction), seed {k}: exact worst-case value {v:.4f} at the initial state")
    info = {"config": ccfg.to_dict(), "seeds": cert_seeds, "seconds_minimax_q": t_learn,
            "runs": list(presets[1].runs) if kept else None,
            "executor": budget.executor,
            "paper_recipe": {"config": cfg.to_dict(), "seeds": seed_list,
                             "runs": list(presets[0].runs) if kept else None}}
    return learned, paper, curve, time.perf_counter() - t0, info, presets


STORM_PRECISION = 1e-8
"""Absolute precision of Storm's interval iteration (sound; agreement is judged at 1e-6)."""
STORM_TIMEOUT = 60.0
"""Default seconds one Storm check may take (budgets set their own)."""


def _call_with_timeout(fn: Callable[..., Any], args: tuple[Any, ...], seconds: float) -> tuple[str, Any]:
    """Run ``fn(*args)`` in a child process; ``("ok", result)``, ``("error", message)`` or
    ``("timeout", None)``. The child is killed on timeout (Storm's model checking cannot be
    interrupted from Python).

    The child comes from a fork server, not a fork of this process: this process may run threads
    by now (a Dask client of the learning runs, numba's pool) that a fork would copy mid-lock. The
    server is a fresh interpreter that imports this module and stormpy once, on the first call
    (3.5 to 4 s, before the timeout starts), and forks each child from there: 0.2 to 0.4 s per
    call on the surveillance product, as a fork of this process (0.3 to 0.45 s); a spawned child
    took 2.5 to 3 s per call. ``fn`` and ``args`` travel pickled (1.3 MB for the 14,553-state
    surveillance product). As with the Dask executor, a script that calls this needs the usual
    ``if __name__ == "__main__":`` guard (the child imports the script's main module)."""
    import multiprocessing as mp

    try:
        ctx = mp.get_context("forkserver")
    except ValueError:  # pragma: no cover - no fork server (not POSIX): run inline
        try:
            return "ok", fn(*args)
        except Exception as exc:
            return "error", f"{type(exc).__name__}: {exc}"
    ctx.set_forkserver_preload([__name__, "stormpy"])  # read when the server starts (once per process)
    recv, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(send, fn, args), daemon=True)
    proc.start()
    send.close()
    try:
        if recv.poll(seconds):
            return recv.recv()
        return "timeout", None
    except EOFError:
        return "error", f"the Storm process ended without a result (exit code {proc.exitcode})"
    finally:
        if proc.is_alive():
            proc.kill()
        proc.join(5)
        recv.close()


def _child(send: Any, fn: Callable[..., Any], args: tuple[Any, ...]) -> None:
    """The child of :func:`_call_with_timeout`: ``fn(*args)``, or its error, sent to the parent."""
    try:
        send.send(("ok", fn(*args)))
    except BaseException as exc:  # reported to the parent
        send.send(("error", f"{type(exc).__name__}: {exc}"))


def _storm_values(product, controller, text, precision=STORM_PRECISION):
    r = check_controller(product, controller, text, precision=precision)
    return np.asarray(r.values), np.asarray(r.checked), float(r.check_seconds)


def _storm_check(problem, pairs: Sequence[StrategyPair], tol: float = 1e-6,
                 timeout: float = STORM_TIMEOUT, unsent: Sequence[StrategyPair] = ()) -> StormVerdict:
    """Hand Storm the MDP induced by each controller of ``pairs`` with the original LTL formula
    and compare its Pmin with secplan's certified values at every state with the automaton
    initial. Each Storm call runs in a child process and gets ``timeout`` seconds. The pairs of
    ``unsent`` are listed as not checked (not sent to Storm), so the verdict names every pair."""
    text = getattr(problem.objective, "text", None)
    if not text:
        return StormVerdict("skipped", "the objective is a HOA automaton, not a formula Storm can read")
    import importlib.util

    if importlib.util.find_spec("stormpy") is None:
        return StormVerdict("skipped", "stormpy is not installed")
    worst, names, secs, states, notes = 0.0, [], 0.0, 0, []
    for pair in pairs:
        status, res = _call_with_timeout(_storm_values, (problem.product, pair.controller, text), timeout)
        if status == "timeout":
            notes.append(f"{pair.name}: Storm did not finish within {timeout:g} s")
            continue
        if status == "error":  # a cross-check: Storm's failure is reported, not fatal
            notes.append(f"{pair.name}: {res}")
            continue
        values, chk, t = res
        d = float(np.max(np.abs(values[chk] - np.asarray(pair.lower)[chk]))) if chk.any() else 0.0
        worst = max(worst, d)
        names.append(pair.name)
        secs += t
        states = int(chk.sum())
    if not names:
        timed_out = bool(notes) and all("did not finish" in n for n in notes)
        notes += [f"{p.name}: {NOT_SENT}" for p in unsent]
        return StormVerdict("timed out" if timed_out else "failed", "; ".join(notes), None, (), tuple(notes))
    notes += [f"{p.name}: {NOT_SENT}" for p in unsent]
    status = "agrees" if worst <= tol else "disagrees"
    detail = (f"Storm's Pmin of phi_win on the MDP induced by the {' and the '.join(names)} "
              f"controller{'s' if len(names) > 1 else ''} vs secplan's certified values at {states} states "
              f"(automaton initial): max difference {worst:.2e} (Storm check {secs:.1f} s)")
    if notes:
        detail += "; not checked: " + "; ".join(notes)
    return StormVerdict(status, detail, worst, tuple(names), tuple(notes))


NOT_SENT = "not sent to Storm (seed 0 of each preset is cross-checked)"
"""Why a learned pair of another seed is not checked by Storm (each check takes a Storm run)."""


def compute(problem, budget: Budget, seeds: int | None = None, seed: int = 0,
            progress: Callable[[str], None] | None = None, runs_dir: str | Path | None = None,
            seconds: Mapping[str, float] | None = None, backend: str = "own",
            model_ref: ModelRef | None = None, storm: bool = True) -> Outcome:
    """Solve, learn and evaluate: the numbers of a report. Learning runs are written under
    ``runs_dir`` (``seed-0``, ``seed-1``, ...) when given. ``seconds`` are the times of the steps
    that ran before (loading the model, translating, building the product), kept first in the
    outcome's timings; ``backend`` is the LTL translator that built the automaton; ``model_ref``
    how a worker of the Dask executor loads the model (default: by its name); ``storm`` False
    skips the Storm cross-check (its verdict is "skipped", every strategy not checked)."""
    seeds = budget.seeds if seeds is None else int(seeds)
    if seeds < 0:
        raise InputError(f"--seeds {seeds}: must be >= 0")
    secs: dict[str, float] = dict(seconds or {})
    say = progress or (lambda m: None)
    exact, status, certified, secs["exact solve and certificate"] = _solve_exact(problem)
    say(f"exact: {status}")
    surrogate = None
    extra: dict[str, Any] = {}
    if problem.product.num_pairs == 1:
        surrogate, secs["surrogate solve and evaluation"] = _solve_surrogate(problem)
    learned: tuple[StrategyPair, ...] = ()
    paper: tuple[StrategyPair, ...] = ()
    curve = None
    presets: tuple[PresetResult, ...] = ()
    if seeds > 0:
        learned, paper, curve, secs["learning and evaluations"], extra["learning"], presets = _learn(
            problem, budget, seeds, seed, Path(runs_dir) if runs_dir is not None else None, progress, model_ref)
    t1 = time.perf_counter()
    if storm:
        verdict = _storm_check(problem, [exact] + ([surrogate] if surrogate else []) + list(learned[:1]) + list(paper[:1]),
                               timeout=budget.storm_timeout, unsent=list(learned[1:]) + list(paper[1:]))
        secs["Storm cross-check"] = time.perf_counter() - t1
    else:
        verdict = StormVerdict("skipped", "--no-storm was given")
    return Outcome(problem, budget, exact, status, certified, surrogate, learned, curve, verdict, secs,
                   tuple(range(seeds)), extra, backend, presets, paper)
