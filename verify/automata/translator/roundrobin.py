"""Deterministic Büchi automata for conjunctions ``GF ψ_1 & ... & GF ψ_n`` of co-safety ψ_i.

One tracker at a time: the state (i, t) follows the af-state t of ``F ψ_i``. When t reaches tt,
the tracker of ψ_{i+1} starts on the same letter (so several can finish on one letter); when
the last one finishes, the edge is marked and ψ_1's tracker restarts on the next letter. A run
is marked infinitely often iff every ψ_i holds infinitely often. ``GF b & GF c`` needs two
states.

References
----------
Owl's ``DeterministicConstructions.GfCoSafety`` (round robin over co-safety trackers);
Esparza, Křetínský, Sickert, J. ACM 2020, Section 6 (condition 2 of the Master Theorem).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from secplan.verify.automata.translator.afstate import AfSpace
from secplan.verify.automata.translator.formula import F
from secplan.verify.automata.translator.interned import InternedAutomaton

__all__ = ["RoundRobinDBA"]


class RoundRobinDBA(InternedAutomaton):
    """DBA for ``GF ψ_1 & ... & GF ψ_n``; mark 1 on an edge means "accepting".

    Examples
    --------
    >>> from secplan.verify.automata.translator.formula import Store
    >>> s = Store()
    >>> sp = AfSpace(s, ("b", "c"))
    >>> rr = RoundRobinDBA(sp, [s.lit("b"), s.lit("c")])
    >>> dst, mk = rr.table(rr.initial())   # codes: {}, {b}, {c}, {b, c}
    >>> len(rr.states), mk.tolist()
    (2, [0, 0, 0, 1])
    """

    def __init__(self, space: AfSpace, psis: list[int]) -> None:
        if not psis:
            raise ValueError("a round robin needs at least one GF condition")
        super().__init__()
        self.space = space
        self.start = [space.of_formula(space.s.mk(F, p)) for p in psis]
        self.n = len(psis)
        self.init = self._id((0, self.start[0]))

    def _row(self, q: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        i, t = self.states[q]
        sp = self.space
        succ = sp.successors(t)
        n_codes = succ.shape[0]
        dst = np.empty(n_codes, dtype=np.int64)
        mk = np.zeros(n_codes, dtype=np.int64)
        for c in range(n_codes):
            j, t2 = i, int(succ[c])
            while t2 == 1:
                j += 1
                if j == self.n:
                    mk[c] = 1
                    j, t2 = 0, self.start[0]
                    break
                t2 = int(sp.successors(self.start[j])[c])
            dst[c] = self._id((j, t2))
        return dst, mk

    def universal(self, q: int) -> bool:
        return False

    def dead(self, q: int) -> bool:
        return self.states[q][1] == 0
