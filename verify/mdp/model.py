"""A bare MDP in Storm's sparse layout (states -> rows -> entries), with entry marks.

The analyses in :mod:`verify.mdp` accept any object with ``row_start``, ``entry_start``,
``successor`` and ``probability`` arrays (a Game, a Product); :class:`SparseMDP` is the minimal
such object, handy for tests and hand-made examples.

References
----------
Storm's sparse matrices with row groups (``SparseMatrixBuilder``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from secplan.models.game import SparseLayout

__all__ = ["SparseMDP"]


@dataclass(frozen=True, eq=False)
class SparseMDP(SparseLayout):
    """An MDP: state ``s`` owns rows ``row_start[s]:row_start[s+1]``; row ``r`` owns entries
    ``entry_start[r]:entry_start[r+1]`` with ``successor``, ``probability`` and acceptance
    ``marks`` (bit 2i: C_i, bit 2i+1: B_i, as on product entries).

    Examples
    --------
    >>> m = SparseMDP.from_rows([[{0: 0.5, 1: 0.5}, [(1, 1.0, 2)]], [{1: 1.0}]])
    >>> m.num_states, m.row_start.tolist(), m.marks.tolist()
    (2, [0, 2, 3], [0, 0, 2, 0])
    """

    row_start: NDArray[np.int64]
    entry_start: NDArray[np.int64]
    successor: NDArray[np.int64]
    probability: NDArray[np.float64]
    marks: NDArray[np.int64]

    @staticmethod
    def from_rows(
        states: Sequence[Sequence[Mapping[int, float] | Sequence[tuple[int, float] | tuple[int, float, int]]]],
    ) -> SparseMDP:
        """Build from, for every state, a list of choices; a choice is ``{successor: p}`` or a
        list of ``(successor, p)`` / ``(successor, p, marks)`` tuples."""
        rs, es, succ, prob, marks = [0], [0], [], [], []
        for choices in states:
            if not choices:
                raise ValueError(f"state {len(rs) - 1} has no choices")
            for ch in choices:
                items = list(ch.items()) if isinstance(ch, Mapping) else list(ch)
                for it in items:
                    succ.append(int(it[0]))
                    prob.append(float(it[1]))
                    marks.append(int(it[2]) if len(it) > 2 else 0)
                es.append(len(succ))
            rs.append(len(es) - 1)
        N = len(rs) - 1
        if any(not 0 <= t < N for t in succ):
            raise ValueError(f"a successor is out of range 0..{N - 1}")
        return SparseMDP(
            np.asarray(rs, dtype=np.int64),
            np.asarray(es, dtype=np.int64),
            np.asarray(succ, dtype=np.int64),
            np.asarray(prob, dtype=np.float64),
            np.asarray(marks, dtype=np.int64),
        )
