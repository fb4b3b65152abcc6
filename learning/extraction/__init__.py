"""Controllers extracted from a learned table: greedy (:mod:`.greedy`), lexicographic near-ties
broken by an earlier snapshot (:mod:`.lexicographic`), and the loop-safe attractor extraction
(:mod:`.attractor`, the ``progress`` extraction); :func:`extract_controller` picks one by name
(``MinimaxQConfig.extract``)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from secplan.verify.problem.product import Product

from secplan.learning.config import EXTRACTIONS, MinimaxQConfig
from secplan.learning.extraction.attractor import progress_controller
from secplan.learning.extraction.greedy import best_pair, greedy_strategies
from secplan.learning.extraction.lexicographic import lexicographic_controller

__all__ = ["extract_controller", "best_pair", "greedy_strategies", "lexicographic_controller", "progress_controller"]


def extract_controller(
    name: str,
    product: Product,
    values: NDArray[np.float64],
    config: MinimaxQConfig,
    snapshots: NDArray[np.float64] | None = None,
    seen: NDArray[np.uint8] | None = None,
    pair: int = 0,
    skip: NDArray[np.bool_] | None = None,
    forced: NDArray[np.int64] | None = None,
) -> NDArray[np.int64]:
    """The controller of extraction ``name`` (``greedy``, ``snapshot``, ``lex``, ``progress``;
    see ``MinimaxQConfig.extract``). ``snapshot`` and ``lex`` use the first snapshot and fall back
    to greedy while there is none."""
    if name not in EXTRACTIONS:
        raise ValueError(f"unknown extraction {name!r}: one of {', '.join(EXTRACTIONS)}")
    first = snapshots[0] if snapshots is not None and len(snapshots) > 0 else None
    if name == "snapshot" and first is not None:
        return greedy_strategies(product, first, pair, skip, forced)[0]
    if name == "lex" and first is not None:
        return lexicographic_controller(product, values, first, config.lex_tau, pair)
    if name == "progress":
        return progress_controller(product, values, seen, pair)
    return greedy_strategies(product, values, pair, skip, forced)[0]
