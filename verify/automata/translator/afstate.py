"""Automaton states as unfolded formulas modulo propositional equivalence (the "after" function).

A state is a BDD over two kinds of variables: one per atomic proposition (allocated first, so
they are on top) and one per *obligation* ``X p`` (p a formula of the :class:`Store`). The
unfolding of a formula expands every temporal operator by its fixpoint law,

    unfold(F g)   = unfold(g) | X F g          unfold(G g)   = unfold(g) & X G g
    unfold(a U b) = unfold(b) | (unfold(a) & X(a U b))   unfold(a R b) = unfold(b) & (unfold(a) | X(a R b))
    unfold(a W b) = unfold(b) | (unfold(a) & X(a W b))   unfold(a M b) = unfold(b) & (unfold(a) | X(a M b))

and a letter step fixes the proposition variables to the letter (a walk down the top levels of
the BDD, giving one leaf per letter class) and replaces every obligation ``X p`` by
``unfold(p)``. Because states are canonical BDDs, equal states are equal ints, and the set of
reachable states is finite.

References
----------
Esparza, Křetínský, Sickert, *One Theorem to Rule Them All*, J. ACM 2020, Section 3 (the
after-function af and its unfolding variant used by Owl); Owl's ``EquivalenceClass`` and
``ValuationTree`` (symbolic successors).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from secplan.verify.automata.translator.bdd import BDD
from secplan.verify.automata.translator.formula import AND, FF, LIT, OR, TT, U, W, R, M, F, G, X, Store

__all__ = ["AfSpace"]


class AfSpace:
    """Unfolding, letter steps and classification of af-states over the propositions ``aps``.

    Examples
    --------
    >>> s = Store()
    >>> d = s.lit("d")
    >>> sp = AfSpace(s, ("d",))
    >>> q = sp.unfold(s.mk(F, s.mk(G, d)))        # FG d needs one state
    >>> set(sp.successors(q).tolist()) == {q}
    True
    """

    def __init__(self, store: Store, aps: tuple[str, ...]) -> None:
        self.s = store
        self.aps = aps
        self.k = len(aps)
        self.bdd = BDD()
        self.ap_var = {a: self.bdd.new_var() for a in aps}
        self.payload: dict[int, int] = {}  # obligation variable -> formula p (meaning X p)
        self._obl: dict[int, int] = {}  # formula p -> obligation variable
        self._unfold: dict[int, int] = {}
        self._xbdd: dict[int, int] = {}
        self._step_memo: dict[int, int] = {}
        self._succ: dict[int, NDArray[np.int64]] = {}
        self._cls: dict[int, tuple[bool, bool]] = {}
        self.codes = np.arange(1 << self.k, dtype=np.int64)

    # -- formulas -> BDDs ----------------------------------------------------------------------
    def obligation(self, p: int) -> int:
        v = self._obl.get(p)
        if v is None:
            v = self.bdd.new_var()
            self._obl[p] = v
            self.payload[v] = p
        return v

    def xbdd(self, p: int) -> int:
        """BDD of the formula ``X p``."""
        r = self._xbdd.get(p)
        if r is None:
            s, b = self.s, self.bdd
            k = s.kind[p]
            if k == TT:
                r = 1
            elif k == FF:
                r = 0
            elif k == AND:
                r = 1
                for c in s.data[p]:
                    r = b.AND(r, self.xbdd(c))
            elif k == OR:
                r = 0
                for c in s.data[p]:
                    r = b.OR(r, self.xbdd(c))
            else:
                chain = self._lit_chain(p)
                if chain is not None and not chain[1]:
                    # X^k !a = !(X^k a): one variable for both polarities keeps states canonical
                    r = b.NOT(b.var(self.obligation(chain[0])))
                else:
                    r = b.var(self.obligation(p))
            self._xbdd[p] = r
        return r

    def _lit_chain(self, p: int) -> tuple[int, bool] | None:
        """For p = X^k l with l a literal: (X^k of the positive literal, polarity of l)."""
        s = self.s
        k = 0
        q = p
        while s.kind[q] == X:
            q = s.data[q]
            k += 1
        if s.kind[q] != LIT:
            return None
        name, pos = s.data[q]
        if pos:
            return p, True
        r = s.lit(name, True)
        for _ in range(k):
            r = s.mk(X, r)
        return r, False

    def unfold(self, n: int) -> int:
        """BDD of the unfolding of formula ``n``."""
        r = self._unfold.get(n)
        if r is not None:
            return r
        s, b = self.s, self.bdd
        k = s.kind[n]
        if k == TT:
            r = 1
        elif k == FF:
            r = 0
        elif k == LIT:
            name, pos = s.data[n]
            v = self.ap_var[name]
            r = b.var(v) if pos else b.nvar(v)
        elif k == AND:
            r = 1
            for c in s.data[n]:
                r = b.AND(r, self.unfold(c))
        elif k == OR:
            r = 0
            for c in s.data[n]:
                r = b.OR(r, self.unfold(c))
        elif k == X:
            r = self.xbdd(s.data[n])
        elif k == F:
            r = b.OR(self.unfold(s.data[n]), self.xbdd(n))
        elif k == G:
            r = b.AND(self.unfold(s.data[n]), self.xbdd(n))
        else:
            a, c = s.data[n]
            ua, uc, x = self.unfold(a), self.unfold(c), self.xbdd(n)
            if k in (U, W):
                r = b.OR(uc, b.AND(ua, x))
            elif k in (R, M):
                r = b.AND(uc, b.OR(ua, x))
            else:  # pragma: no cover
                raise AssertionError(k)
        self._unfold[n] = r
        return r

    def of_formula(self, n: int) -> int:
        """The initial state of formula ``n``: its unfolding."""
        return self.unfold(n)

    # -- letter steps ---------------------------------------------------------------------------
    def _next(self, leaf: int) -> int:
        """Replace every obligation X p of a proposition-free BDD by unfold(p)."""
        r = self._step_memo.get(leaf)
        if r is None:
            r = self.bdd.compose(leaf, lambda v: self.unfold(self.payload[v]), self._step_memo)
        return r

    def successors(self, q: int) -> NDArray[np.int64]:
        """Successor state of ``q`` for every letter code (array of length 2^k)."""
        r = self._succ.get(q)
        if r is not None:
            return r
        out = np.empty(1 << self.k, dtype=np.int64)
        b = self.bdd
        k = self.k

        def walk(node: int, idx: NDArray[np.int64]) -> None:
            var = b.v[node]
            if node < 2 or var >= k:
                out[idx] = self._next(node)
                return
            bit = (idx >> var) & 1
            walk(b.lo[node], idx[bit == 0])
            walk(b.hi[node], idx[bit == 1])

        walk(q, self.codes)
        self._succ[q] = out
        return out

    # -- classification and rewriting ----------------------------------------------------------
    def classes(self, q: int) -> tuple[bool, bool]:
        """(co-safety, safety) of a state: of all its obligations."""
        r = self._cls.get(q)
        if r is None:
            ps = [self.payload[v] for v in self.bdd.support(q) if v >= self.k]
            r = (all(self.s.is_cosafety(p) for p in ps), all(self.s.is_safety(p) for p in ps))
            self._cls[q] = r
        return r

    def rewrite(self, q: int, fn, memo: dict[int, int]) -> int:
        """Replace every obligation ``X p`` of ``q`` by ``X fn(p)`` (``memo`` per ``fn``)."""
        k = self.k

        def subst(v: int) -> int:
            if v < k:
                return self.bdd.var(v)
            return self.xbdd(fn(self.payload[v]))

        return self.bdd.compose(q, subst, memo)
