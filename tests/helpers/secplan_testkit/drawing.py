"""Random structures for hypothesis tests that shrink: :class:`DrawnRng` answers the few
``numpy.random.Generator`` calls the test generators make (``integers``, ``random``, ``choice``)
with hypothesis draws, so one generator serves both seeded tests (``default_rng(seed)``) and
property tests, and hypothesis draws every owner, choice count, successor, weight and letter
itself: a failing game shrinks to a small one instead of to another seed."""

from __future__ import annotations

from typing import Any

import numpy as np
from hypothesis import strategies as st


class DrawnRng:
    """The ``Generator`` methods used by the test generators, backed by ``draw``. Sampling
    weights (``p=``) are ignored: hypothesis explores every option."""

    def __init__(self, draw: Any) -> None:
        self._draw = draw

    def integers(self, low: int, high: int | None = None, size: int | None = None):
        if high is None:
            low, high = 0, low
        one = st.integers(int(low), int(high) - 1)
        if size is None:
            return self._draw(one)
        return np.array(self._draw(st.lists(one, min_size=int(size), max_size=int(size))), dtype=np.int64)

    def random(self, size: int | None = None):
        one = st.floats(0.0, 1.0, exclude_max=True, allow_nan=False)
        if size is None:
            return self._draw(one)
        return np.array(self._draw(st.lists(one, min_size=int(size), max_size=int(size))), dtype=np.float64)

    def choice(self, a: Any, size: int | None = None, replace: bool = True, p: Any = None):
        items = list(range(a)) if isinstance(a, (int, np.integer)) else list(a)
        index = st.integers(0, len(items) - 1)
        if size is None:
            return items[self._draw(index)]
        n = int(size)
        picks = self._draw(st.lists(index, min_size=n, max_size=n, unique=not replace))
        return np.array([items[i] for i in picks])


@st.composite
def drawn_rng(draw) -> DrawnRng:
    """A :class:`DrawnRng` for ``@given``."""
    return DrawnRng(draw)
