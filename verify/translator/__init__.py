"""secplan's own LTL -> DRA translator (work in progress)."""

from __future__ import annotations

from typing import Any

from ..automaton import DRA

__all__ = ["translate_own"]


def translate_own(formula: Any, **options: Any) -> DRA:
    """Not available yet: use ``translate(formula, backend="spot")``."""
    raise NotImplementedError("the own LTL -> DRA translator is not finished yet; use backend='spot'")
