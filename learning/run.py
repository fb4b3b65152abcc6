"""A minimax-Q run you can trust: one seed, checkpoints, resume, learning curves, strategy files.

:func:`learn` runs the fast kernel (:func:`learning.kernel.run_fast`) in chunks and, at
``checkpoints`` evenly spaced episodes, records a learning-curve point -- the *certified*
worst-case value of the greedy controller (``verify.evaluation.evaluate_controller``, exact) at
every game state with the automaton in its initial state, next to the table's own estimate --
and writes a checkpoint (:mod:`learning.checkpoint`). At the end it writes the extracted controller
(``config.extract``: greedy, snapshot, lex or progress) with the greedy attacker, and the plain
greedy pair, in the strategy format ``secplan evaluate`` reads (``verify.strategy_io``).

Run directory::

    DIR/strategy.npz, DIR/manifest.json     the extracted controller, greedy attacker
    DIR/greedy/strategy.npz, manifest.json  the plain greedy controller and attacker
    DIR/snapshots.npz                       the tables kept at config.snapshots (if any) and the
                                            averaged table (config.average_from)
    DIR/checkpoint.npz, DIR/checkpoint.json the last checkpoint (learning.checkpoint), with the
                                            snapshots and the sampled graph, so --resume keeps them
    DIR/curve.npz, DIR/curve.json           the learning curve (of the extracted controller)

Snapshots: before the first episode whose annealed 1 - gamma is at or below a value of
``config.snapshots`` the table is copied (``MinimaxQConfig.snapshot_episodes``); the chunks are
cut there, which does not change the table. The kernel also records which game entries were
sampled (``seen``): the graph, never the probabilities, that the ``progress`` extraction reads.
With ``config.average_from`` the chunks are also cut every ``average_every`` episodes of the last
part of the run, where the running average of the table is updated (Polyak-Ruppert averaging);
the extractions other than ``greedy`` then read the average.

``curve.npz`` holds ``episodes`` (K,), ``certified`` and ``estimate`` (K, S) over game states
(NaN at states that are not the controller's), ``seconds`` (K,); ``curve.json`` the same points
as lists plus, for grids, ``cell_certified`` (K x rows x columns) and the values at the model's
initial state.

Determinism: the stream state is part of the checkpoint and the kernel is deterministic, so a
resumed run ends with exactly the table of an uninterrupted one (tested), and chunking does not
change the result. With ``config.threads`` W > 1 the W workers draw from streams spawned from
the run's SeedSequence and share the table without locks (see ``learning.kernel.run_fast``): the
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

from secplan.models.game import Owner
from secplan.files import write_atomic
from secplan.verify.evaluation import evaluate_controller
from secplan.verify.problem.product import Product
from secplan.verify.problem.strategy_io import write_strategy

from secplan.learning.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from secplan.learning.config import MinimaxQConfig
from secplan.learning.sampler import ProductEnvironment
from secplan.learning.extraction import extract_controller
from secplan.learning.extraction.greedy import best_pair, greedy_strategies
from secplan.learning.kernel import run_fast
from secplan.learning.minimax_q import new_values
from secplan.learning.random_stream import stream_state

__all__ = ["LearningResult", "learn", "checkpoint_marks"]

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
    certified : extraction name -> float64 (S,), the certified value of that controller at
        (s, q0) for every game state (NaN at non-controller states; empty without ``evaluate``)
    snapshots : float64 (M, P, Q, R), the tables kept at ``config.snapshots``
    seen : uint8 (E_game,), the game entries sampled
    average : float64 (P, Q, R), the averaged table (None without ``config.average_from``)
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
    certified: dict[str, NDArray[np.float64]] = dataclasses.field(default_factory=dict)
    snapshots: NDArray[np.float64] | None = None
    seen: NDArray[np.uint8] | None = None
    average: NDArray[np.float64] | None = None


def checkpoint_marks(episodes: int, checkpoints: int) -> NDArray[np.int64]:
    """Episodes after which a checkpoint (and curve point) is taken: evenly spaced, the last
    one at ``episodes``.

    Examples
    --------
    >>> checkpoint_marks(100, 4).tolist(), checkpoint_marks(3, 8).tolist()
    ([25, 50, 75, 100], [1, 2, 3])
    """
    if checkpoints < 1:
        raise ValueError(f"checkpoints = {checkpoints} must be at least 1")
    m = np.unique(np.linspace(0, episodes, checkpoints + 1).round().astype(np.int64))
    return m[m > 0]


def _q0_states(product: Product) -> NDArray[np.int64]:
    """Product state of (s, q0) for every game state s (-1 where not built)."""
    return product.index.table[:, product.dra.initial].astype(np.int64)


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
    evaluate : compute certified values for the curve (exact; off only for benchmarks)
    extractions : further extractions to compute (and certify) at the end, besides
        ``config.extract`` and ``greedy`` (``LearningResult.controllers`` / ``certified``)

    Raises
    ------
    CheckpointError
        ``resume`` without a matching checkpoint.
    ValueError
        A product not built from every game state.
    """
    out = Path(out_dir)
    q0s = _q0_states(product)
    if np.any(q0s < 0):
        raise ValueError("learning needs the product built from every game state "
                         "(build_product(game, dra, initial=np.arange(game.num_states)))")
    env = ProductEnvironment.build(product.game, product.dra, prune=config.prune_marks)
    skip = forced = None
    if config.skip_attacker:
        skip, forced = env.attacker_skip(config.attack_ap)
    controller_states = np.flatnonzero(product.game.owner == Owner.CONTROLLER)
    S = product.game.num_states

    # -- start or resume -----------------------------------------------------------------------
    curve: dict[str, list[Any]] = {"episodes": [], "certified": [], "estimate": [], "seconds": []}
    snap_at = config.snapshot_episodes()
    M = len(snap_at)
    seen = np.zeros(product.game.num_entries, dtype=np.uint8)
    values_shape = (env.num_pairs, env.num_aut_states, product.game.num_choices)
    snapshots = np.zeros((M, *values_shape))
    taken = np.full(M, -1, dtype=np.int64)  # the episode each snapshot was taken at (-1: not yet)
    avg_at = config.average_episodes()
    average = np.zeros(values_shape)
    averaged = np.zeros(1, dtype=np.int64)  # tables averaged so far
    if resume:
        ck = load_checkpoint(out, product)
        stored = MinimaxQConfig.from_dict(ck.manifest["config"])
        if stored.replace(episodes=config.episodes) != config:
            raise CheckpointError(f"{out / 'checkpoint.json'}: config differs from this run's "
                                  f"({stored.to_dict()} vs {config.to_dict()}); only episodes may change")
        if int(ck.manifest.get("seed", -1)) != int(seed):
            raise CheckpointError(f"{out / 'checkpoint.json'}: seed {ck.manifest.get('seed')} differs from {seed}")
        if ck.episode > config.episodes:
            raise CheckpointError(f"{out / 'checkpoint.json'}: already {ck.episode} episodes, more than {config.episodes}")
        values, episode, state = ck.values.copy(), ck.episode, ck.stream
        seconds = float(ck.manifest.get("seconds", 0.0))
        if "snapshots" in ck.extras:
            snapshots = np.ascontiguousarray(ck.extras["snapshots"], dtype=np.float64)
            taken = np.asarray(ck.extras["snapshot_episodes"], dtype=np.int64)
        if "seen" in ck.extras:
            seen = np.ascontiguousarray(ck.extras["seen"], dtype=np.uint8)
        if "average" in ck.extras:
            average = np.ascontiguousarray(ck.extras["average"], dtype=np.float64)
            averaged = np.asarray(ck.extras["average_count"], dtype=np.int64).reshape(1).copy()
        curve = {
            "episodes": list(ck.curve_episodes),
            "certified": list(ck.curve_certified),
            "estimate": list(ck.curve_estimate),
            "seconds": list(ck.curve_seconds),
        }
    else:
        values = new_values(env, config)
        ss = np.random.SeedSequence(seed)
        state = (  # int | list[int], as a checkpoint's stream
            stream_state(ss) if config.threads == 1 else [stream_state(c) for c in ss.spawn(config.threads)]
        )
        episode, seconds = 0, 0.0

    if snapshots.shape != (M, *values_shape) or taken.shape != (M,):
        raise CheckpointError(f"{out / 'checkpoint.npz'}: snapshots do not fit config.snapshots")

    def take_snapshots() -> None:
        for i in range(M):
            if taken[i] < 0 and snap_at[i] <= episode:
                snapshots[i] = values
                taken[i] = episode

    marks = [int(m) for m in checkpoint_marks(config.episodes, checkpoints) if m > episode]
    chunk = max(1, chunk_steps // config.steps)
    status = "done"
    pair = 0
    for mark in marks:
        # -- learn up to the next checkpoint, in chunks (progress bar), cut at snapshots -------------
        while episode < mark:
            take_snapshots()
            nxt = [a for a in snap_at if a > episode] + [a for a in avg_at if a > episode][:1]
            stop = min([mark, episode + chunk] + nxt)
            t0 = time.perf_counter()
            state = run_fast(env, config, values, state, episode, stop, seen)
            dt = time.perf_counter() - t0
            seconds += dt
            if progress is not None:
                progress(stop, config.episodes, (stop - episode) * config.steps, dt)
            episode = stop
            if episode in avg_at:  # Polyak-Ruppert: the running mean of the tables
                averaged[0] += 1
                average += (values - average) / averaged[0]
        take_snapshots()

        # -- learning-curve point: certified value of the extracted controller at (s, q0) --------
        pair = best_pair(product, values, q0s[controller_states])
        _, _, V = greedy_strategies(product, values, pair, skip, forced)
        ctrl = extract_controller(config.extract, product, average if averaged[0] else values, config,
                                  snapshots[taken >= 0], seen, pair, skip, forced)
        cert = np.full(S, np.nan)
        est = np.full(S, np.nan)
        est[controller_states] = V[q0s[controller_states]]
        if evaluate:
            L = evaluate_controller(product, ctrl).require().values
            cert[controller_states] = L[q0s[controller_states]]
        curve["episodes"].append(episode)
        curve["certified"].append(cert)
        curve["estimate"].append(est)
        curve["seconds"].append(seconds)
        arrays = _curve_arrays(curve, S)
        save_checkpoint(out, product, values=values, episode=episode, stream=state, curve=arrays,
                        config=config.to_dict(), seed=seed, checkpoints=checkpoints, seconds=seconds,
                        model=model, formula=formula,
                        extras={"snapshots": snapshots, "snapshot_episodes": taken, "seen": seen,
                                **({"average": average, "average_count": averaged} if avg_at else {})})
        _write_curve(out, arrays, product, cell_state)
        if until is not None and episode >= until and episode < config.episodes:
            status = "stopped"
            break

    # -- the learned strategies -------------------------------------------------------------------
    pair = best_pair(product, values, q0s[controller_states])
    greedy_ctrl, att, V = greedy_strategies(product, values, pair, skip, forced)
    have = snapshots[taken >= 0]
    names = list(dict.fromkeys((config.extract, "greedy", *extractions)))
    table = average if averaged[0] else values
    controllers = {n: (greedy_ctrl if n == "greedy" else
                       extract_controller(n, product, table, config, have, seen, pair, skip, forced)) for n in names}
    certified: dict[str, NDArray[np.float64]] = {}
    if evaluate:
        for n, c in controllers.items():
            cert = np.full(S, np.nan)
            cert[controller_states] = evaluate_controller(product, c).require().values[q0s[controller_states]]
            certified[n] = cert
    ctrl = controllers[config.extract]
    arrays = _curve_arrays(curve, S)
    if status == "done":
        s0 = int(product.game.initial[0])
        i0 = int(q0s[s0])
        extra = {
            "seed": int(seed),
            "config": config.resolved(),
            "episodes_done": int(episode),
            "rabin_pair": int(pair),
            "seconds_learning": float(seconds),
            "estimate_at_initial": _num(V[i0]),
        }
        for n, d in ((config.extract, out), ("greedy", out / "greedy")):
            write_strategy(
                d, product, controllers[n], att, model=model, formula=formula, source="minimax-q",
                extra={**extra, "extraction": n,
                       "certified_at_initial": _num(certified[n][s0]) if n in certified else None},
            )
        if M or avg_at:
            buf = io.BytesIO()
            np.savez(buf, snapshots=snapshots, snapshot_episodes=taken,
                     one_minus_gamma=np.asarray(config.snapshots, dtype=np.float64),
                     **({"average": average, "average_count": averaged} if avg_at else {}))  # type: ignore[arg-type]  # array names
            write_atomic(out / "snapshots.npz", buf.getvalue())
    return LearningResult(status, values, ctrl, att, V, pair, episode, arrays, seconds, out,
                          controllers, certified, snapshots, seen, average if avg_at else None)


def _num(x: float) -> float | None:
    return None if not np.isfinite(x) else float(x)


def _curve_arrays(curve: dict[str, list[Any]], S: int) -> dict[str, NDArray[Any]]:
    K = len(curve["episodes"])
    return {
        "episodes": np.asarray(curve["episodes"], dtype=np.int64).reshape(K),
        "certified": np.asarray(curve["certified"], dtype=np.float64).reshape(K, S),
        "estimate": np.asarray(curve["estimate"], dtype=np.float64).reshape(K, S),
        "seconds": np.asarray(curve["seconds"], dtype=np.float64).reshape(K),
    }


def _write_curve(out: Path, arrays: dict[str, NDArray[Any]], product: Product, cell_state: NDArray[np.int64] | None) -> None:
    buf = io.BytesIO()
    np.savez(buf, **arrays)  # type: ignore[arg-type]  # array names
    write_atomic(out / "curve.npz", buf.getvalue())
    s0 = int(product.game.initial[0])

    def lst(a: NDArray[np.float64]) -> list[float | None]:
        return [_num(x) for x in a]

    doc: dict[str, Any] = {
        "episodes": arrays["episodes"].tolist(),
        "seconds": arrays["seconds"].tolist(),
        "initial_state": s0,
        "certified_at_initial": [_num(x) for x in arrays["certified"][:, s0]],
        "estimate_at_initial": [_num(x) for x in arrays["estimate"][:, s0]],
        "certified": [lst(r) for r in arrays["certified"]],
        "estimate": [lst(r) for r in arrays["estimate"]],
    }
    if cell_state is not None:
        cs = np.asarray(cell_state)
        doc["cell_certified"] = [
            [[_num(row[s]) if s >= 0 else None for s in line] for line in cs] for row in arrays["certified"]
        ]
    write_atomic(out / "curve.json", json.dumps(doc) + "\n")
