"""A minimax-Q run you can trust: one seed, checkpoints, resume, learning curves, strategy files.

:func:`learn` runs the fast kernel (:func:`secplan.learning.kernel.run_fast`) in chunks and, at
``checkpoints`` evenly spaced episodes, records a learning-curve point -- the exact
worst-case value of the greedy controller (``secplan.verify.evaluation.evaluate_controller``, exact) at
every game state with the automaton in its initial state, next to the table's own estimate --
and writes a checkpoint (:mod:`secplan.learning.checkpoint`). At the end it writes the extracted controller
(``config.extract``: greedy, snapshot, lex or progress) with the greedy attacker, and the plain
greedy pair, in the strategy format ``secplan evaluate`` reads (``secplan.verify.problem.strategy_io``).

Run directory::

    DIR/strategy.npz, DIR/manifest.json     the extracted controller, greedy attacker
    DIR/greedy/strategy.npz, manifest.json  the plain greedy controller and attacker
    DIR/snapshots.npz                       the tables kept at config.snapshots (if any) and the
                                            averaged table (config.average_from)
    DIR/checkpoint.npz, DIR/checkpoint.json the last checkpoint (secplan.learning.checkpoint), with the
                                            snapshots and the sampled graph, so --resume keeps them
    DIR/curve.npz, DIR/curve.json           the learning curve (of the extracted controller)

Snapshots: before the first episode whose annealed 1 - gamma is at or below a value of
``config.snapshots`` the table is copied (``MinimaxQConfig.snapshot_episodes``); the chunks are
cut there, which does not change the table. The kernel also records which game entries were
sampled (``seen``): the graph, never the probabilities, that the ``progress`` extraction reads.
With ``config.average_from`` the chunks are also cut every ``average_every`` episodes of the last
part of the run, where the running average of the table is updated (Polyak-Ruppert averaging);
the extractions other than ``greedy`` then read the average.

``LearningResult.curve`` holds ``episodes`` (K,), ``worst_case`` (the exact worst-case value L
of the controller) and ``estimate`` (K, S) over game states (NaN at states that are not the
controller's), ``seconds`` (K,). The files keep their keys: ``curve.npz`` holds the same arrays
with ``worst_case`` stored as ``certified``; ``curve.json`` the same points as lists
(``certified``, ``estimate``) plus, for grids, ``cell_certified`` (K x rows x columns) and the
values at the model's initial state (``certified_at_initial``, ``estimate_at_initial``).

Each distinct controller is evaluated exactly once: the final curve point's evaluation of the
extracted controller is the one its strategy file records. An evaluation whose status is not exact
(``not_converged``, ``solver_error``) does not stop the run: its values are NaN, and the strategy
files are still written, their manifest naming the status (``extra.evaluation_status``).

Determinism: the stream state is part of the checkpoint and the kernel is deterministic, so a
resumed run ends with exactly the table of an uninterrupted one (tested), and chunking does not
change the result. With ``config.threads`` W > 1 the W workers draw from streams spawned from
the run's SeedSequence and share the table without locks (see ``secplan.learning.kernel.run_fast``): the
result then depends on thread timing.

References
----------
Bozkurt, Wang, Pajic, ICRA 2021, Section V (learning curves of the learned controller).
"""

from __future__ import annotations

import dataclasses
import io
import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from secplan.errors import InputError
from secplan.models.game import Owner
from secplan.files import json_number, write_atomic
from secplan.verify.evaluation import evaluate_controller
from secplan.verify.problem.product import Product
from secplan.verify.problem.strategy_io import MANIFEST as STRATEGY_MANIFEST, NPZ as STRATEGY_NPZ, write_strategy
from secplan.verify.status import Status

from secplan.learning.checkpoint import MANIFEST as CHECKPOINT_MANIFEST, NPZ as CHECKPOINT_NPZ
from secplan.learning.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from secplan.learning.config import MinimaxQConfig
from secplan.learning.sampler import ProductEnvironment
from secplan.learning.extraction import extract_controller
from secplan.learning.extraction.greedy import best_pair, greedy_strategies
from secplan.learning.kernel import run_fast
from secplan.learning.minimax_q import new_values
from secplan.learning.random_stream import stream_state

__all__ = ["LearningResult", "learn", "checkpoint_marks", "RUN_FILES"]

CURVE_NPZ, CURVE_JSON, SNAPSHOTS_NPZ, GREEDY_DIR = "curve.npz", "curve.json", "snapshots.npz", "greedy"
RUN_FILES: tuple[str, ...] = (STRATEGY_NPZ, STRATEGY_MANIFEST, CHECKPOINT_NPZ, CHECKPOINT_MANIFEST,
                              CURVE_NPZ, CURVE_JSON, SNAPSHOTS_NPZ, GREEDY_DIR)
"""Every name :func:`learn` writes into its run directory (``greedy`` is a folder of strategy files)."""

Progress = Callable[[int, int, int, float], None]
"""``progress(episodes_done, episodes_total, steps_since_last_call, seconds_of_that_chunk)``."""


@dataclass(frozen=True, eq=False)
class LearningResult:
    """What :func:`learn` leaves behind.

    Attributes
    ----------
    status : "done" (all episodes) or "stopped" (``until`` reached; resume to finish)
    values : float64 (P, Q, R_game), the table
    controller, attacker : int64 (N,), greedy strategies over product states
    estimate : float64 (N,), the table's V
    pair : the Rabin pair the strategies use
    episode : episodes done
    curve : dict of arrays (see the module docstring)
    seconds_learning : seconds spent in the kernel (this call and the resumed part)
    directory : the run directory
    controllers : extraction name -> int64 (N,) controller (``config.extract`` and ``greedy``,
        plus those asked for with ``extractions``)
    worst_case : extraction name -> float64 (S,), the exact worst-case value L of that controller at
        (s, q0) for every game state (NaN at non-controller states; empty without ``evaluate``)
    snapshots : float64 (M, P, Q, R), the tables kept at ``config.snapshots``
    seen : uint8 (E_game,), the game entries sampled
    average : float64 (P, Q, R), the averaged table (None without ``config.average_from``)
    evaluation_status : extraction name -> the status of its exact evaluation (empty without
        ``evaluate``); where it is not exact (e.g. ``not_converged``) its ``worst_case`` values
        are NaN and the strategy manifest records it as ``evaluation_status``
    """

    status: str
    values: NDArray[np.float64]
    controller: NDArray[np.int64]
    attacker: NDArray[np.int64]
    estimate: NDArray[np.float64]
    pair: int
    episode: int
    curve: dict[str, NDArray[Any]]
    seconds_learning: float
    directory: Path
    controllers: dict[str, NDArray[np.int64]] = dataclasses.field(default_factory=dict)
    worst_case: dict[str, NDArray[np.float64]] = dataclasses.field(default_factory=dict)
    snapshots: NDArray[np.float64] | None = None
    seen: NDArray[np.uint8] | None = None
    average: NDArray[np.float64] | None = None
    evaluation_status: dict[str, Status] = dataclasses.field(default_factory=dict)


def checkpoint_marks(episodes: int, checkpoints: int) -> NDArray[np.int64]:
    """Episodes after which a checkpoint (and curve point) is taken: evenly spaced, the last
    one at ``episodes``.

    Examples
    --------
    >>> checkpoint_marks(100, 4).tolist(), checkpoint_marks(3, 8).tolist()
    ([25, 50, 75, 100], [1, 2, 3])
    """
    if checkpoints < 1:
        raise InputError(f"checkpoints = {checkpoints} must be at least 1")
    m = np.unique(np.linspace(0, episodes, checkpoints + 1).round().astype(np.int64))
    return m[m > 0]


@dataclass(frozen=True, eq=False)
class _Setting:
    """What stays fixed during one :func:`learn` call: the product and its sampler, the
    configuration, the run's identity and where its files go."""

    product: Product
    config: MinimaxQConfig
    env: ProductEnvironment
    out: Path
    seed: int
    checkpoints: int
    model: str
    formula: str | None
    cell_state: NDArray[np.int64] | None
    evaluate: bool
    skip: NDArray[np.bool_] | None
    forced: NDArray[np.int64] | None
    q0s: NDArray[np.int64]
    """Product state of (s, q0) for every game state s."""
    controller_states: NDArray[np.int64]
    """The controller's game states."""
    snap_at: list[int]
    """``config.snapshot_episodes()``."""
    avg_at: list[int]
    """``config.average_episodes()``."""

    @property
    def q0(self) -> NDArray[np.int64]:
        """Product state of (s, q0) for each of ``controller_states``."""
        return self.q0s[self.controller_states]

    @property
    def values_shape(self) -> tuple[int, int, int]:
        return (self.env.num_pairs, self.env.num_aut_states, self.product.game.num_choices)


@dataclass(eq=False)
class _RunState:
    """What a run has learned so far; the phases of :func:`learn` update it (the arrays in place)
    and a checkpoint stores it."""

    values: NDArray[np.float64]
    stream: int | list[int]
    episode: int
    seconds: float
    curve: dict[str, list[Any]]
    snapshots: NDArray[np.float64]
    taken: NDArray[np.int64]
    """The episode each snapshot was taken at (-1: not yet)."""
    seen: NDArray[np.uint8]
    average: NDArray[np.float64]
    averaged: NDArray[np.int64]
    """Tables averaged so far (one entry, updated in place)."""

    @classmethod
    def fresh(cls, st: _Setting) -> _RunState:
        """Episode 0: a new table and the streams of ``st.seed``."""
        run = cls.empty(st)
        run.values = new_values(st.env, st.config)
        ss = np.random.SeedSequence(st.seed)
        threads = st.config.threads
        run.stream = stream_state(ss) if threads == 1 else [stream_state(c) for c in ss.spawn(threads)]
        return run

    @classmethod
    def resume(cls, st: _Setting) -> _RunState:
        """The checkpoint in ``st.out``, checked against this run (same configuration except the
        episodes, same seed, no more episodes done than asked for)."""
        out, config, seed = st.out, st.config, st.seed
        ck = load_checkpoint(out, st.product)
        stored = MinimaxQConfig.from_dict(ck.manifest["config"])
        if stored.replace(episodes=config.episodes) != config:
            said = "; ".join(_differences(stored.to_dict(), config.to_dict())) or f"{stored} vs {config}"
            raise CheckpointError(f"{out / CHECKPOINT_MANIFEST}: config differs from this run's ({said}); "
                                  "only episodes may change")
        if int(ck.manifest.get("seed", -1)) != int(seed):
            raise CheckpointError(f"{out / CHECKPOINT_MANIFEST}: seed {ck.manifest.get('seed')} differs from {seed}")
        if ck.episode > config.episodes:
            raise CheckpointError(f"{out / CHECKPOINT_MANIFEST}: already {ck.episode} episodes, more than {config.episodes}")
        run = cls.empty(st)
        run.values, run.episode, run.stream = ck.values.copy(), ck.episode, ck.stream
        run.seconds = float(ck.manifest.get("seconds", 0.0))
        if "snapshots" in ck.extras:
            run.snapshots = np.ascontiguousarray(ck.extras["snapshots"], dtype=np.float64)
            run.taken = np.asarray(ck.extras["snapshot_episodes"], dtype=np.int64)
        if "seen" in ck.extras:
            run.seen = np.ascontiguousarray(ck.extras["seen"], dtype=np.uint8)
        if "average" in ck.extras:
            run.average = np.ascontiguousarray(ck.extras["average"], dtype=np.float64)
            run.averaged = np.asarray(ck.extras["average_count"], dtype=np.int64).reshape(1).copy()
        run.curve = {
            "episodes": list(ck.curve_episodes),
            "worst_case": list(ck.curve_worst_case),
            "estimate": list(ck.curve_estimate),
            "seconds": list(ck.curve_seconds),
        }
        M = len(st.snap_at)
        if run.snapshots.shape != (M, *st.values_shape) or run.taken.shape != (M,):
            raise CheckpointError(f"{out / CHECKPOINT_NPZ}: snapshots do not fit config.snapshots")
        return run

    @classmethod
    def empty(cls, st: _Setting) -> _RunState:
        """Nothing learned, no stream yet: what :meth:`fresh` and :meth:`resume` fill in."""
        M = len(st.snap_at)
        return cls(
            values=np.zeros(st.values_shape), stream=0, episode=0, seconds=0.0,
            curve={"episodes": [], "worst_case": [], "estimate": [], "seconds": []},
            snapshots=np.zeros((M, *st.values_shape)), taken=np.full(M, -1, dtype=np.int64),
            seen=np.zeros(st.product.game.num_entries, dtype=np.uint8),
            average=np.zeros(st.values_shape), averaged=np.zeros(1, dtype=np.int64),
        )

    def take_snapshots(self, snap_at: list[int]) -> None:
        """Copy the table for every snapshot due at this episode and not taken yet."""
        for i, at in enumerate(snap_at):
            if self.taken[i] < 0 and at <= self.episode:
                self.snapshots[i] = self.values
                self.taken[i] = self.episode

    def table(self) -> NDArray[np.float64]:
        """The table the extractions read: the running average once there is one, else the table."""
        return self.average if self.averaged[0] else self.values

    def extras(self, st: _Setting) -> dict[str, NDArray[Any]]:
        """The optional checkpoint arrays (``secplan.learning.checkpoint.EXTRAS``)."""
        return {"snapshots": self.snapshots, "snapshot_episodes": self.taken, "seen": self.seen,
                **({"average": self.average, "average_count": self.averaged} if st.avg_at else {})}


def _differences(stored: dict[str, Any], now: dict[str, Any], prefix: str = "") -> list[str]:
    """The fields of a checkpoint's configuration (``MinimaxQConfig.to_dict``) other than
    ``episodes`` that differ from this run's, with both values; nested ones dotted.

    Examples
    --------
    >>> _differences({"episodes": 8, "alpha_end": 0.005, "final": {"gamma": 0.99, "gamma_B": 0.9}},
    ...              {"episodes": 16, "alpha_end": 0.01, "final": {"gamma": 0.99, "gamma_B": 0.5}})
    ['alpha_end: 0.005 in the checkpoint, 0.01 now', 'final.gamma_B: 0.9 in the checkpoint, 0.5 now']
    """
    said: list[str] = []
    for key, old in stored.items():
        new = now.get(key)
        if old == new or (key == "episodes" and not prefix):
            continue
        if isinstance(old, dict) and isinstance(new, dict):
            said += _differences(old, new, f"{prefix}{key}.")
        else:
            said.append(f"{prefix}{key}: {old!r} in the checkpoint, {new!r} now")
    return said


@dataclass(frozen=True, eq=False)
class _WorstCase:
    """The exact worst-case value of one controller at (s, q0) for every game state s (NaN at
    the attacker's and nature's states, and everywhere when the evaluation's status is not
    exact), with that status (None: not evaluated)."""

    controller: NDArray[np.int64]
    values: NDArray[np.float64]
    status: Status | None
    exact: bool = False


def _worst_case(st: _Setting, controller: NDArray[np.int64]) -> _WorstCase:
    """Evaluate ``controller`` exactly (``secplan.verify.evaluation.evaluate_controller``); a status that
    is not exact leaves the values NaN and is recorded instead of raised, so a run that learned
    all its episodes still writes its strategies."""
    row = np.full(st.product.game.num_states, np.nan)
    if not st.evaluate:
        return _WorstCase(controller, row, None)
    ev = evaluate_controller(st.product, controller)
    if ev.exact:
        row[st.controller_states] = ev.values[st.q0]
    return _WorstCase(controller, row, ev.status, ev.exact)


def _learn_until(st: _Setting, run: _RunState, mark: int, chunk: int, progress: Progress | None) -> None:
    """Learn up to episode ``mark`` in chunks of at most ``chunk`` episodes (``progress`` after
    each), cut where a snapshot is due and where the average is updated."""
    config = st.config
    while run.episode < mark:
        run.take_snapshots(st.snap_at)
        nxt = [a for a in st.snap_at if a > run.episode] + [a for a in st.avg_at if a > run.episode][:1]
        stop = min([mark, run.episode + chunk] + nxt)
        t0 = time.perf_counter()
        run.stream = run_fast(st.env, config, run.values, run.stream, run.episode, stop, run.seen)
        dt = time.perf_counter() - t0
        run.seconds += dt
        if progress is not None:
            progress(stop, config.episodes, (stop - run.episode) * config.steps, dt)
        run.episode = stop
        if run.episode in st.avg_at:  # Polyak-Ruppert: the running mean of the tables
            run.averaged[0] += 1
            run.average += (run.values - run.average) / run.averaged[0]
    run.take_snapshots(st.snap_at)


def _curve_point(st: _Setting, run: _RunState) -> _WorstCase:
    """Append the learning-curve point of this episode (the exact worst-case value of the
    extracted controller at (s, q0), and the table's estimate), write the checkpoint and the
    curve files, and return the controller's evaluation."""
    product, config = st.product, st.config
    S = product.game.num_states
    pair = best_pair(product, run.values, st.q0)
    _, _, V = greedy_strategies(product, run.values, pair, st.skip, st.forced)
    ctrl = extract_controller(config.extract, product, run.table(), config, run.snapshots[run.taken >= 0],
                              run.seen, pair, st.skip, st.forced)
    wc = _worst_case(st, ctrl)
    est = np.full(S, np.nan)
    est[st.controller_states] = V[st.q0]
    run.curve["episodes"].append(run.episode)
    run.curve["worst_case"].append(wc.values)
    run.curve["estimate"].append(est)
    run.curve["seconds"].append(run.seconds)
    arrays = _curve_arrays(run.curve, S)
    save_checkpoint(st.out, product, values=run.values, episode=run.episode, stream=run.stream, curve=arrays,
                    config=config.to_dict(), seed=st.seed, checkpoints=st.checkpoints, seconds=run.seconds,
                    model=st.model, formula=st.formula, extras=run.extras(st))
    _write_curve(st.out, arrays, product, st.cell_state)
    return wc


def _finish(st: _Setting, run: _RunState, status: str, last: _WorstCase | None,
            extractions: tuple[str, ...]) -> LearningResult:
    """Extract the controllers, evaluate each once (``last``, the final curve point's evaluation,
    is reused for the same controller) and, when the run is done, write the strategy files and
    the snapshots."""
    product, config, out = st.product, st.config, st.out
    pair = best_pair(product, run.values, st.q0)
    greedy_ctrl, att, V = greedy_strategies(product, run.values, pair, st.skip, st.forced)
    have = run.snapshots[run.taken >= 0]
    names = list(dict.fromkeys((config.extract, "greedy", *extractions)))
    controllers = {n: (greedy_ctrl if n == "greedy" else
                       extract_controller(n, product, run.table(), config, have, run.seen, pair, st.skip, st.forced))
                   for n in names}
    evaluations: dict[str, _WorstCase] = {}
    if st.evaluate:
        known = [last] if last is not None else []  # one exact evaluation per distinct controller
        for n, c in controllers.items():
            wc = next((w for w in known if np.array_equal(w.controller, c)), None) or _worst_case(st, c)
            evaluations[n] = wc
            known.append(wc)
    worst_case = {n: w.values for n, w in evaluations.items()}
    statuses = {n: w.status for n, w in evaluations.items() if w.status is not None}
    inexact = {n for n, w in evaluations.items() if not w.exact}
    S = product.game.num_states
    arrays = _curve_arrays(run.curve, S)
    if status == "done":
        s0 = int(product.game.initial[0])
        i0 = int(st.q0s[s0])
        extra = {
            "seed": int(st.seed),
            "config": config.resolved(),
            "episodes_done": int(run.episode),
            "rabin_pair": int(pair),
            "seconds_learning": float(run.seconds),
            "estimate_at_initial": json_number(V[i0]),
        }
        for n, d in ((config.extract, out), ("greedy", out / GREEDY_DIR)):
            more: dict[str, Any] = {"extraction": n,
                                    "certified_at_initial": json_number(worst_case[n][s0]) if n in worst_case else None}
            if n in inexact:
                more["evaluation_status"] = str(statuses[n])  # no exact value
            write_strategy(d, product, controllers[n], att, model=st.model, formula=st.formula,
                           source="minimax-q", extra={**extra, **more})
        if st.snap_at or st.avg_at:
            buf = io.BytesIO()
            np.savez(buf, snapshots=run.snapshots, snapshot_episodes=run.taken,
                     one_minus_gamma=np.asarray(config.snapshots, dtype=np.float64),
                     **({"average": run.average, "average_count": run.averaged} if st.avg_at else {}))  # type: ignore[arg-type]  # array names
            write_atomic(out / SNAPSHOTS_NPZ, buf.getvalue())
    return LearningResult(status, run.values, controllers[config.extract], att, V, pair, run.episode, arrays,
                          run.seconds, out, controllers, worst_case, run.snapshots, run.seen,
                          run.average if st.avg_at else None, statuses)


def learn(
    product: Product,
    out_dir: str | os.PathLike[str],
    config: MinimaxQConfig = MinimaxQConfig(),
    seed: int = 0,
    checkpoints: int = 8,
    resume: bool = False,
    *,
    model: str = "",
    formula: str | None = None,
    cell_state: NDArray[np.int64] | None = None,
    progress: Progress | None = None,
    until: int | None = None,
    evaluate: bool = True,
    chunk_steps: int = 2**23,
    extractions: tuple[str, ...] = (),
) -> LearningResult:
    """Learn with minimax-Q on ``product``'s game and automaton and write the run directory.

    Parameters
    ----------
    product : built from every game state (``build_product(game, dra, initial=arange(S))``)
    out_dir : the run directory
    config : hyperparameters and budget
    seed : the run's ``SeedSequence`` seed
    checkpoints : number of checkpoints (learning-curve points)
    resume : continue from the checkpoint in ``out_dir`` (same product, same configuration
        except possibly more episodes, same seed)
    model, formula : recorded in the manifests
    cell_state : a grid layout's ``cell_state`` (rows x columns) for per-cell curves
    progress : called after every chunk of about ``chunk_steps`` steps
    until : stop after the first checkpoint at or after this episode (status "stopped")
    evaluate : compute the exact worst-case values for the curve (off only for benchmarks)
    extractions : further extractions to compute (and certify) at the end, besides
        ``config.extract`` and ``greedy`` (``LearningResult.controllers`` / ``worst_case``)

    Raises
    ------
    CheckpointError
        ``resume`` without a matching checkpoint.
    ValueError
        A product not built from every game state.
    """
    out = Path(out_dir)
    S = product.game.num_states
    q0s = np.asarray(product.index.encode(np.arange(S), int(product.dra.initial)), dtype=np.int64)
    if np.any(q0s < 0):
        raise ValueError("learning needs the product built from every game state "
                         "(build_product(game, dra, initial=np.arange(game.num_states)))")
    env = ProductEnvironment.build(product.game, product.dra, prune=config.prune_marks)
    skip = forced = None
    if config.skip_attacker:
        skip, forced = env.attacker_skip(config.attack_ap)
    st = _Setting(product, config, env, out, int(seed), checkpoints, model, formula, cell_state, evaluate,
                  skip, forced, q0s, np.flatnonzero(product.game.owner == Owner.CONTROLLER),
                  config.snapshot_episodes(), config.average_episodes())
    run = _RunState.resume(st) if resume else _RunState.fresh(st)
    chunk = max(1, chunk_steps // config.steps)
    status, last = "done", None
    for mark in [int(m) for m in checkpoint_marks(config.episodes, checkpoints) if m > run.episode]:
        _learn_until(st, run, mark, chunk, progress)
        last = _curve_point(st, run)
        if until is not None and until <= run.episode < config.episodes:
            status = "stopped"
            break
    return _finish(st, run, status, last, extractions)


def _curve_arrays(curve: dict[str, list[Any]], S: int) -> dict[str, NDArray[Any]]:
    K = len(curve["episodes"])
    return {
        "episodes": np.asarray(curve["episodes"], dtype=np.int64).reshape(K),
        "worst_case": np.asarray(curve["worst_case"], dtype=np.float64).reshape(K, S),
        "estimate": np.asarray(curve["estimate"], dtype=np.float64).reshape(K, S),
        "seconds": np.asarray(curve["seconds"], dtype=np.float64).reshape(K),
    }


def _write_curve(out: Path, arrays: dict[str, NDArray[Any]], product: Product, cell_state: NDArray[np.int64] | None) -> None:
    buf = io.BytesIO()
    # the file keeps its keys (a user-facing format): worst_case is stored as "certified"
    np.savez(buf, **{("certified" if k == "worst_case" else k): a for k, a in arrays.items()})  # type: ignore[arg-type]  # array names
    write_atomic(out / CURVE_NPZ, buf.getvalue())
    s0 = int(product.game.initial[0])

    def lst(a: NDArray[np.float64]) -> list[float | None]:
        return [json_number(x) for x in a]

    doc: dict[str, Any] = {
        "episodes": arrays["episodes"].tolist(),
        "seconds": arrays["seconds"].tolist(),
        "initial_state": s0,
        "certified_at_initial": [json_number(x) for x in arrays["worst_case"][:, s0]],
        "estimate_at_initial": [json_number(x) for x in arrays["estimate"][:, s0]],
        "certified": [lst(r) for r in arrays["worst_case"]],
        "estimate": [lst(r) for r in arrays["estimate"]],
    }
    if cell_state is not None:
        cs = np.asarray(cell_state)
        doc["cell_certified"] = [
            [[json_number(row[s]) if s >= 0 else None for s in line] for line in cs] for row in arrays["worst_case"]
        ]
    write_atomic(out / CURVE_JSON, json.dumps(doc) + "\n")
