"""A minimax-Q run you can trust: one seed, checkpoints, resume, learning curves, strategy files.

:func:`learn` runs the fast kernel (:func:`learning.kernel.run_fast`) in chunks and, at
``checkpoints`` evenly spaced episodes, records a learning-curve point -- the *certified*
worst-case value of the greedy controller (``verify.evaluation.evaluate_controller``, exact) at
every game state with the automaton in its initial state, next to the table's own estimate --
and writes a checkpoint (:mod:`learning.checkpoint`). At the end it writes the greedy controller
and attacker in the strategy format ``secplan evaluate`` reads (``verify.strategy_io``).

Run directory::

    DIR/strategy.npz, DIR/manifest.json     the learned strategies (verify.strategy_io)
    DIR/checkpoint.npz, DIR/checkpoint.json the last checkpoint (learning.checkpoint)
    DIR/curve.npz, DIR/curve.json           the learning curve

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

import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from secplan.learning.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from secplan.learning.config import MinimaxQConfig
from secplan.learning.environment import ProductEnvironment
from secplan.learning.greedy import best_pair, greedy_strategies
from secplan.learning.kernel import run_fast
from secplan.learning.minimax_q import new_values
from secplan.learning.random_stream import stream_state
from secplan.models.game import Owner
from secplan.models.io import write_atomic
from secplan.verify.evaluation import evaluate_controller
from secplan.verify.problem.product import Product
from secplan.verify.problem.strategy_io import write_strategy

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
        curve = {
            "episodes": list(ck.curve_episodes),
            "certified": list(ck.curve_certified),
            "estimate": list(ck.curve_estimate),
            "seconds": list(ck.curve_seconds),
        }
    else:
        values = new_values(env, config)
        ss = np.random.SeedSequence(seed)
        state: int | list[int] = (
            stream_state(ss) if config.threads == 1 else [stream_state(c) for c in ss.spawn(config.threads)]
        )
        episode, seconds = 0, 0.0

    marks = [int(m) for m in checkpoint_marks(config.episodes, checkpoints) if m > episode]
    chunk = max(1, chunk_steps // config.steps)
    status = "done"
    pair = 0
    for mark in marks:
        # -- learn up to the next checkpoint, in chunks (progress bar) --------------------------
        while episode < mark:
            stop = min(mark, episode + chunk)
            t0 = time.perf_counter()
            state = run_fast(env, config, values, state, episode, stop)
            dt = time.perf_counter() - t0
            seconds += dt
            if progress is not None:
                progress(stop, config.episodes, (stop - episode) * config.steps, dt)
            episode = stop

        # -- learning-curve point: certified value of the greedy controller at (s, q0) -----------
        pair = best_pair(product, values, q0s[controller_states])
        ctrl, _, V = greedy_strategies(product, values, pair, skip, forced)
        cert = np.full(S, np.nan)
        est = np.full(S, np.nan)
        est[controller_states] = V[q0s[controller_states]]
        if evaluate:
            L = evaluate_controller(product, ctrl).values
            cert[controller_states] = L[q0s[controller_states]]
        curve["episodes"].append(episode)
        curve["certified"].append(cert)
        curve["estimate"].append(est)
        curve["seconds"].append(seconds)
        arrays = _curve_arrays(curve, S)
        save_checkpoint(out, product, values=values, episode=episode, stream=state, curve=arrays,
                        config=config.to_dict(), seed=seed, checkpoints=checkpoints, seconds=seconds,
                        model=model, formula=formula)
        _write_curve(out, arrays, product, cell_state)
        if until is not None and episode >= until and episode < config.episodes:
            status = "stopped"
            break

    # -- the learned strategies -------------------------------------------------------------------
    pair = best_pair(product, values, q0s[controller_states])
    ctrl, att, V = greedy_strategies(product, values, pair, skip, forced)
    arrays = _curve_arrays(curve, S)
    if status == "done":
        i0 = int(q0s[int(product.game.initial[0])])
        write_strategy(
            out, product, ctrl, att, model=model, formula=formula, source="minimax-q",
            extra={
                "seed": int(seed),
                "config": config.to_dict(),
                "episodes_done": int(episode),
                "rabin_pair": int(pair),
                "seconds_learning": float(seconds),
                "estimate_at_initial": _num(V[i0]),
                "certified_at_initial": _num(arrays["certified"][-1][int(product.game.initial[0])])
                if arrays["certified"].shape[0] else None,
            },
        )
    return LearningResult(status, values, ctrl, att, V, pair, episode, arrays, seconds, out)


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
    import io

    buf = io.BytesIO()
    np.savez(buf, **arrays)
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
