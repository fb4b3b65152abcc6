"""Strategy files: a directory with ``strategy.npz`` and ``manifest.json`` (STYLE 14).

Format (schema ``secplan.strategy`` version 1)::

    DIR/strategy.npz     numpy archive, loaded with allow_pickle=False
        controller       int64 (N,)  local choice index at controller product states, -1 elsewhere
        attacker         int64 (N,)  optional; local choice index at attacker states, -1 elsewhere
    DIR/manifest.json    one JSON object
        schema           "secplan.strategy"
        schema_version   1
        model            model name (case study, spec name, PRISM file stem)
        formula          the controller's objective as text (null if given as an automaton)
        game_digest      Game.digest() of the game the product was built from
        product_digest   Product.digest(): structure and numbering of the product states
        automaton        {"hoa": HOA v1 text, "digest": sha256 of it}
        product          {"states", "choices", "entries", "automaton_states", "game_states"}
        arrays           names of the arrays in strategy.npz
        source           who wrote it ("greedy", "minimax-q", ...)
        created          UTC time, ISO 8601
        packages         versions of secplan, numpy, python
        extra            free-form JSON object (seeds, hyperparameters, ...)

N is the number of product states of the product built from every game state with the automaton
in its initial state (``build_product(game, dra, initial=arange(S))``, as the commands do); the
strategy arrays follow the project's convention. Both files are written atomically (temporary
file in the same directory, then ``os.replace``); loading checks the schema, the shapes and the
digests and raises :class:`StrategyFileError` (a ``ValueError``) naming the file and the field.

References
----------
numpy ``.npz`` format (``numpy.savez``, ``allow_pickle=False``); Hanoi Omega-Automata format v1.
"""

from __future__ import annotations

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
from numpy.typing import ArrayLike, NDArray

from secplan.models.game import Owner
from secplan.files import package_versions, write_atomic
from secplan.models.sparse import best_per_state, row_values
from secplan.verify.automata.hoa import to_hoa
from secplan.verify.problem.product import Product
from secplan.verify.problem.strategies import validate_strategy

__all__ = [
    "SCHEMA",
    "SCHEMA_VERSION",
    "StrategyFileError",
    "StrategyFile",
    "greedy_strategies",
    "write_strategy",
    "write_greedy",
    "load_strategy",
]

SCHEMA = "secplan.strategy"
SCHEMA_VERSION = 1
NPZ = "strategy.npz"
MANIFEST = "manifest.json"


class StrategyFileError(ValueError):
    """A strategy directory is missing, malformed, or does not belong to the given product."""


@dataclass(frozen=True, eq=False)
class StrategyFile:
    """A loaded strategy directory."""

    controller: NDArray[np.int64]
    attacker: NDArray[np.int64] | None
    manifest: dict[str, Any]
    path: Path


def greedy_strategies(product: Product, values: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The greedy controller (argmax) and attacker (argmin) of ``values`` over product states:
    at each player state the choice with the best expected successor value (first on ties).

    Examples
    --------
    >>> from secplan.models.game import GameBuilder
    >>> from secplan.verify.automata.dra import DRA, Edge
    >>> from secplan.verify.problem.product import build_product
    >>> b = GameBuilder(ap=["p"]); c = b.add_state(Owner.CONTROLLER); x = b.add_state(Owner.ATTACKER)
    >>> b.add_choice(c, "a", {x: 1.0}); b.add_choice(c, "b", {c: 1.0}, letter=())
    >>> b.add_choice(x, "u", {c: 1.0}, letter=()); b.add_choice(x, "v", {x: 1.0}, letter={"p"})
    >>> true = DRA(("p",), 0, 0, ((Edge(((0, 0),), 0, 0),),))
    >>> P = build_product(b.build(), true)
    >>> [s.tolist() for s in greedy_strategies(P, np.array([0.2, 0.7]))]
    [[0, -1], [-1, 0]]
    """
    v = np.asarray(values, dtype=np.float64)
    N = product.num_states
    if v.shape != (N,):
        raise ValueError(f"values must have one entry per product state ({N}), got shape {v.shape}")
    v = np.nan_to_num(v, nan=0.0)
    q = row_values(product, v)
    out = []
    for owner in (Owner.CONTROLLER, Owner.ATTACKER):
        _, first = best_per_state(q, product.row_start, maximise=owner == Owner.CONTROLLER)
        out.append(np.where(product.owner == owner, first, -1).astype(np.int64))
    return out[0], out[1]


def _hoa(product: Product) -> str:
    return to_hoa(product.dra)


def write_strategy(
    directory: str | os.PathLike[str],
    product: Product,
    controller: ArrayLike,
    attacker: ArrayLike | None = None,
    *,
    model: str = "",
    formula: str | None = None,
    source: str = "",
    extra: dict[str, Any] | None = None,
) -> Path:
    """Validate and write a strategy directory (see the module docstring); returns its path."""
    d = Path(directory)
    arrays = {"controller": validate_strategy(product, controller, Owner.CONTROLLER)}
    if attacker is not None:
        arrays["attacker"] = validate_strategy(product, attacker, Owner.ATTACKER)
    hoa = _hoa(product)
    buf = io.BytesIO()
    np.savez(buf, **arrays)  # type: ignore[arg-type]  # array names
    manifest = {
        "schema": SCHEMA,
        "schema_version": SCHEMA_VERSION,
        "model": model,
        "formula": formula,
        "game_digest": product.game.digest(),
        "product_digest": product.digest(),
        "automaton": {"hoa": hoa, "digest": hashlib.sha256(hoa.encode()).hexdigest()},
        "product": {
            "states": product.num_states,
            "choices": product.num_choices,
            "entries": product.num_entries,
            "automaton_states": product.dra.num_states,
            "game_states": product.game.num_states,
        },
        "arrays": sorted(arrays),
        "source": source,
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "packages": package_versions("secplan", "numpy", "scipy", "cvxpy", "highspy"),
        "extra": extra or {},
    }
    d.mkdir(parents=True, exist_ok=True)
    write_atomic(d / NPZ, buf.getvalue())
    write_atomic(d / MANIFEST, json.dumps(manifest, indent=2) + "\n")
    return d


def write_greedy(
    directory: str | os.PathLike[str], product: Product, values: ArrayLike, **manifest: Any
) -> Path:
    """Write the two greedy strategies of ``values`` (:func:`greedy_strategies`) to a directory."""
    c, a = greedy_strategies(product, values)
    manifest.setdefault("source", "greedy")
    return write_strategy(directory, product, c, a, **manifest)


def load_strategy(directory: str | os.PathLike[str], product: Product | None = None) -> StrategyFile:
    """Load a strategy directory; with ``product``, check that it belongs to it (digests,
    sizes) and validate the arrays.

    Raises
    ------
    StrategyFileError
        Missing files, bad JSON, wrong schema, missing arrays, or a digest that does not match.
    """
    d = Path(directory)
    mpath, npath = d / MANIFEST, d / NPZ
    if not d.is_dir():
        raise StrategyFileError(f"{d}: no such strategy directory")
    for p in (mpath, npath):
        if not p.is_file():
            raise StrategyFileError(f"{d}: missing {p.name} (a strategy directory holds {NPZ} and {MANIFEST})")
    try:
        manifest = json.loads(mpath.read_text())
    except json.JSONDecodeError as exc:
        raise StrategyFileError(f"{mpath}: not valid JSON: line {exc.lineno} column {exc.colno}: {exc.msg}") from None
    if not isinstance(manifest, dict):
        raise StrategyFileError(f"{mpath}: must hold one JSON object")
    if manifest.get("schema") != SCHEMA:
        raise StrategyFileError(f"{mpath}: field 'schema' is {manifest.get('schema')!r}, expected {SCHEMA!r}")
    if manifest.get("schema_version") != SCHEMA_VERSION:
        raise StrategyFileError(
            f"{mpath}: field 'schema_version' is {manifest.get('schema_version')!r}; this secplan reads {SCHEMA_VERSION}"
        )
    try:
        with np.load(npath, allow_pickle=False) as z:
            arrays = {k: np.asarray(z[k]) for k in z.files}
    except (ValueError, OSError, EOFError, zipfile.BadZipFile) as exc:
        raise StrategyFileError(f"{npath}: not a readable numpy archive ({exc or type(exc).__name__})") from None
    if "controller" not in arrays:
        raise StrategyFileError(f"{npath}: no array 'controller' (has {sorted(arrays)})")
    ctrl, att = arrays["controller"], arrays.get("attacker")
    if product is not None:
        if manifest.get("game_digest") != product.game.digest():
            raise StrategyFileError(
                f"{mpath}: field 'game_digest' does not match the model's game: the strategy was written for "
                f"another model (manifest model {manifest.get('model')!r})"
            )
        if manifest.get("product_digest") != product.digest():
            size = manifest.get("product", {}).get("states")
            raise StrategyFileError(
                f"{mpath}: field 'product_digest' does not match the product of this model and objective "
                f"(manifest: {size} product states, formula {manifest.get('formula')!r}; here: "
                f"{product.num_states} product states)"
            )
        try:
            ctrl = validate_strategy(product, ctrl, Owner.CONTROLLER)
            if att is not None:
                att = validate_strategy(product, att, Owner.ATTACKER)
        except ValueError as exc:
            raise StrategyFileError(f"{npath}: {exc}") from None
    else:
        ctrl = ctrl.astype(np.int64)
        att = None if att is None else att.astype(np.int64)
    return StrategyFile(ctrl, att, manifest, d)
