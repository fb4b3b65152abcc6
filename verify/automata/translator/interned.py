"""The skeleton the translator's on-the-fly automata share (:class:`InternedAutomaton`): states
interned as ids in the order they are found, and every state's transition table computed once."""

from __future__ import annotations

from collections.abc import Hashable

import numpy as np
from numpy.typing import NDArray

__all__ = ["InternedAutomaton"]


class InternedAutomaton:
    """States ``states[i]`` (any hashable value) with ids in discovery order, ``initial()`` the
    id in ``self.init``, and ``table(i)``: successor ids and marks for every letter code,
    computed by the subclass's ``_row(i)`` once per state.

    Examples
    --------
    >>> class Counter(InternedAutomaton):  # counts letters modulo 2; mark on the wrap
    ...     def __init__(self):
    ...         super().__init__()
    ...         self.init = self._id(0)
    ...     def _row(self, i):
    ...         n = self.states[i]
    ...         return np.array([self._id((n + 1) % 2)]), np.array([int(n == 1)])
    >>> a = Counter(); a.table(a.initial()), a.table(1)[1].tolist(), a.states
    ((array([1]), array([0])), [1], [0, 1])
    """

    init: int

    def __init__(self) -> None:
        self.states: list = []
        self._index: dict[Hashable, int] = {}
        self._table: dict[int, tuple[NDArray[np.int64], NDArray[np.int64]]] = {}

    def _id(self, state: Hashable) -> int:
        """The id of ``state``, a new one (the next) the first time it is seen."""
        i = self._index.get(state)
        if i is None:
            i = len(self.states)
            self.states.append(state)
            self._index[state] = i
        return i

    def initial(self) -> int:
        return self.init

    def table(self, i: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """Successor ids and marks for every letter code (memoised)."""
        r = self._table.get(i)
        if r is None:
            r = self._row(i)
            self._table[i] = r
        return r

    def _row(self, i: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        raise NotImplementedError
