"""Deterministic co-Büchi automata by the breakpoint construction over af-states.

A state is a pair (all, acc) of af-states (:mod:`secplan.verify.automata.translator.afstate`). ``all`` follows
the formula; ``acc`` is a safety formula, the projection of an earlier ``all``, that is being
checked. On a letter, with all' = step(all):

* all' = ff: the rejecting sink (every edge marked);
* all' is a safety state: (all', all'), unmarked (a safety formula fails by reaching ff);
* ``sigma2`` mode and all' is a co-safety state: (all', all'), marked (it must be left);
* otherwise acc' = step(acc); acc' = ff: (all', proj(all')) and a mark (the breakpoint);
  else (all', acc') unmarked.

The run is accepted iff it is marked finitely often. With ``proj = [∅]ν`` (every μ-obligation
replaced by ff) this is a DCA for a Σ2 formula (co-safety over safety): w ⊨ φ iff from some i
on, the projection of af(φ, w_0..i) holds, and proj(step(x)) is implied by step(proj(x)). With
``proj = [X]ν`` it checks condition (1) of the Master Theorem for the guess X.

References
----------
Miyano and Hayashi, *Alternating finite automata on ω-words*, TCS 1984 (breakpoints);
Esparza, Křetínský, Sickert, *One Theorem to Rule Them All*, J. ACM 2020, Theorem 14 (Master
Theorem, condition 1) and Section 6 (the DCA for "eventually af(φ, w)[X]ν holds"); Sickert and
Esparza, LICS 2020 (Σ2 to DCA).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from secplan.verify.automata.translator.afstate import AfSpace
from secplan.verify.automata.translator.interned import InternedAutomaton

__all__ = ["BreakpointDCA"]


class BreakpointDCA(InternedAutomaton):
    """DCA for ``formula`` (see the module docstring); mark 1 on an edge means "rejecting".

    Parameters
    ----------
    space : AfSpace
    formula : int
        A node of ``space.s``.
    proj : callable or None
        Map of obligations ``p -> p'`` applied to build acc from all; None means ``[∅]ν``.
    sigma2 : bool
        Whether ``formula`` is Σ2 (enables the co-safety shortcut).
    """

    def __init__(self, space: AfSpace, formula: int, proj: Callable[[int], int] | None = None, sigma2: bool = True):
        super().__init__()
        self.space = space
        s = space.s
        empty: frozenset[int] = frozenset()
        self.proj_fn = proj if proj is not None else (lambda p: s.nu_rewrite(p, empty))
        self.sigma2 = sigma2
        self._proj_memo: dict[int, int] = {}
        all0 = space.of_formula(formula)
        self.init = self._id(self._settle(all0, None)[0])

    def _proj(self, q: int) -> int:
        return self.space.rewrite(q, self.proj_fn, self._proj_memo)

    def _settle(self, all_: int, acc: int | None) -> tuple[tuple[int, int], int]:
        """Normalised state and mark for all' (acc = step(acc), or None to reset)."""
        if all_ < 2:
            return (all_, all_), int(all_ == 0)
        cos, saf = self.space.classes(all_)
        if saf:
            return (all_, all_), 0
        if self.sigma2 and cos:
            return (all_, all_), 1
        if acc is None:
            return (all_, self._proj(all_)), 0
        if acc == 0:
            return (all_, self._proj(all_)), 1
        return (all_, acc), 0

    def _row(self, i: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """Successor ids and marks (0/1) for every letter code."""
        all_, acc = self.states[i]
        sa = self.space.successors(all_)
        sc = self.space.successors(acc)
        memo: dict[tuple[int, int], tuple[int, int]] = {}
        dst: list[int] = []
        mk: list[int] = []
        for key in zip(sa.tolist(), sc.tolist()):
            v = memo.get(key)
            if v is None:
                st, m = self._settle(key[0], key[1])
                v = (self._id(st), m)
                memo[key] = v
            dst.append(v[0])
            mk.append(v[1])
        return np.array(dst, dtype=np.int64), np.array(mk, dtype=np.int64)

    def universal(self, i: int) -> bool:
        """No mark can occur any more (all = tt)."""
        return self.states[i][0] == 1

    def dead(self, i: int) -> bool:
        """Every further edge is marked (all = ff)."""
        return self.states[i][0] == 0
