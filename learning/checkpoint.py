"""Learning checkpoints: ``checkpoint.npz`` plus a JSON manifest, written atomically (STYLE 14).

Format (schema ``secplan.learning-checkpoint`` version 1)::

    DIR/checkpoint.npz     loaded with allow_pickle=False
        values             float64 (P, Q, R_game)  the minimax-Q table (learning.minimax_q)
        episode            int64 (1,)              episodes done
        stream             uint64 (W,)             SplitMix64 state(s) after them (W = threads)
        curve_episodes     int64 (K,)              learning-curve points so far (learning.run)
        curve_certified    float64 (K, S)          certified value of the greedy controller at (s, q0)
        curve_estimate     float64 (K, S)          the table's own estimate V(s, q0)
        curve_seconds      float64 (K,)            learning seconds up to each point
        snapshots          float64 (M, P, Q, R)    optional: the tables kept at MinimaxQConfig.snapshots
        snapshot_episodes  int64 (M,)              optional: the episode each was taken at
        seen               uint8 (E_game,)         optional: game entries sampled so far
        average            float64 (P, Q, R)       optional: running average of the table (average_from)
        average_count      int64 (1,)              optional: tables averaged so far
    DIR/checkpoint.json
        schema, schema_version, model, formula, game_digest, product_digest,
        automaton {"hoa", "digest"}, config (MinimaxQConfig.to_dict()), seed, episode,
        checkpoints, seconds, created, packages

The manifest is written after the arrays and names the episode they hold, so a run killed
between the two writes is detected. Loading checks the schema and that the checkpoint belongs
to the given product and configuration, and raises :class:`CheckpointError` (a ``ValueError``)
naming the file and the field.

References
----------
numpy ``.npz`` format (``allow_pickle=False``); Hanoi Omega-Automata format v1 (the automaton).
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import hashlib
import io
import json
import os
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from secplan.files import package_versions, write_atomic
from secplan.verify.automata.hoa import to_hoa
from secplan.verify.problem.product import Product

__all__ = ["SCHEMA", "SCHEMA_VERSION", "CheckpointError", "Checkpoint", "save_checkpoint", "load_checkpoint", "EXTRAS"]

EXTRAS = ("snapshots", "snapshot_episodes", "seen", "average", "average_count")
"""Optional arrays a checkpoint may hold."""

SCHEMA = "secplan.learning-checkpoint"
SCHEMA_VERSION = 1
NPZ = "checkpoint.npz"
MANIFEST = "checkpoint.json"


class CheckpointError(ValueError):
    """A checkpoint is missing, malformed, or does not belong to this run."""


@dataclass(frozen=True, eq=False)
class Checkpoint:
    """A loaded checkpoint."""

    values: NDArray[np.float64]
    episode: int
    stream: int | list[int]
    """One state (one thread) or one per worker thread."""
    curve_episodes: NDArray[np.int64]
    curve_certified: NDArray[np.float64]
    curve_estimate: NDArray[np.float64]
    curve_seconds: NDArray[np.float64]
    manifest: dict[str, Any]
    extras: dict[str, NDArray[Any]] = dataclasses.field(default_factory=dict)
    """The optional arrays (``snapshots``, ``snapshot_episodes``, ``seen``) that are present."""


def _hoa(product: Product) -> str:
    return to_hoa(product.dra)


def save_checkpoint(
    directory: str | os.PathLike[str],
    product: Product,
    *,
    values: NDArray[np.float64],
    episode: int,
    stream: int | list[int],
    curve: dict[str, NDArray[Any]],
    config: dict[str, Any],
    seed: int,
    checkpoints: int,
    seconds: float,
    model: str = "",
    formula: str | None = None,
    extras: dict[str, NDArray[Any]] | None = None,
) -> Path:
    """Write ``checkpoint.npz`` then ``checkpoint.json`` atomically into ``directory``
    (``extras``: any of ``EXTRAS``)."""
    extras = dict(extras or {})
    unknown = set(extras) - set(EXTRAS)
    if unknown:
        raise ValueError(f"unknown checkpoint arrays {sorted(unknown)}; allowed: {EXTRAS}")
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    np.savez(
        buf,
        values=np.asarray(values, dtype=np.float64),
        episode=np.array([episode], dtype=np.int64),
        stream=np.array([stream] if isinstance(stream, int) else list(stream), dtype=np.uint64),
        curve_episodes=np.asarray(curve["episodes"], dtype=np.int64),
        curve_certified=np.asarray(curve["certified"], dtype=np.float64),
        curve_estimate=np.asarray(curve["estimate"], dtype=np.float64),
        curve_seconds=np.asarray(curve["seconds"], dtype=np.float64),
        **{k: np.asarray(v) for k, v in extras.items()},  # type: ignore[arg-type]  # array names
    )
    hoa = _hoa(product)
    manifest = {
        "schema": SCHEMA,
        "schema_version": SCHEMA_VERSION,
        "model": model,
        "formula": formula,
        "game_digest": product.game.digest(),
        "product_digest": product.digest(),
        "automaton": {"hoa": hoa, "digest": hashlib.sha256(hoa.encode()).hexdigest()},
        "config": config,
        "seed": int(seed),
        "episode": int(episode),
        "checkpoints": int(checkpoints),
        "seconds": float(seconds),
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "packages": package_versions("secplan", "numpy", "numba"),
    }
    write_atomic(d / NPZ, buf.getvalue())
    write_atomic(d / MANIFEST, json.dumps(manifest, indent=2) + "\n")
    return d


def load_checkpoint(directory: str | os.PathLike[str], product: Product) -> Checkpoint:
    """Load the checkpoint in ``directory`` and check that it belongs to ``product``."""
    d = Path(directory)
    mpath, npath = d / MANIFEST, d / NPZ
    if not mpath.is_file() or not npath.is_file():
        raise CheckpointError(f"{d}: no checkpoint to resume from ({MANIFEST} and {NPZ} are needed)")
    try:
        manifest = json.loads(mpath.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise CheckpointError(f"{mpath}: not JSON ({exc})") from None
    if not isinstance(manifest, dict):
        raise CheckpointError(f"{mpath}: not a checkpoint manifest (a JSON {type(manifest).__name__}, not an object)")
    if manifest.get("schema") != SCHEMA or manifest.get("schema_version") != SCHEMA_VERSION:
        raise CheckpointError(f"{mpath}: schema {manifest.get('schema')!r} version "
                              f"{manifest.get('schema_version')!r}, expected {SCHEMA!r} version {SCHEMA_VERSION}")
    if manifest.get("game_digest") != product.game.digest():
        raise CheckpointError(f"{mpath}: game_digest differs: the checkpoint was learned on another game")
    if manifest.get("product_digest") != product.digest():
        raise CheckpointError(f"{mpath}: product_digest differs: the checkpoint belongs to another objective or product")
    try:
        with np.load(npath, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
        # a truncated or corrupted file (np.load raises BadZipFile, EOFError, ... for those)
        raise CheckpointError(f"{npath}: unreadable, truncated or corrupted ({type(exc).__name__}: {exc})") from None
    need = ("values", "episode", "stream", "curve_episodes", "curve_certified", "curve_estimate", "curve_seconds")
    for k in need:
        if k not in arrays:
            raise CheckpointError(f"{npath}: array {k!r} is missing")
    episode = int(arrays["episode"][0])
    if episode != manifest.get("episode"):
        raise CheckpointError(f"{npath}: holds episode {episode} but {MANIFEST} says {manifest.get('episode')} "
                              "(interrupted while writing?)")
    values = np.ascontiguousarray(arrays["values"], dtype=np.float64)
    if values.ndim != 3 or values.shape[1:] != (product.dra.num_states, product.game.num_choices):
        raise CheckpointError(f"{npath}: values has shape {values.shape}, which does not fit the product")
    return Checkpoint(
        values=values,
        episode=episode,
        stream=int(arrays["stream"][0]) if arrays["stream"].size == 1 else [int(x) for x in arrays["stream"]],
        curve_episodes=arrays["curve_episodes"].astype(np.int64),
        curve_certified=arrays["curve_certified"].astype(np.float64),
        curve_estimate=arrays["curve_estimate"].astype(np.float64),
        curve_seconds=arrays["curve_seconds"].astype(np.float64),
        manifest=manifest,
        extras={k: arrays[k] for k in EXTRAS if k in arrays},
    )
