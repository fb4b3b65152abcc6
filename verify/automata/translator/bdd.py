"""A small reduced ordered BDD package (enough for the translator's canonical states).

Nodes are ints: 0 is false, 1 is true, every other node is an interned triple
``(var, low, high)`` with ``var`` smaller than the variables below it. Variables are allocated
in order by :meth:`BDD.new_var`, so the first allocated variables sit at the top (the
translator allocates the atomic propositions first, which makes "cofactor by a letter" a walk
down the top levels).

References
----------
Bryant, *Graph-based algorithms for Boolean function manipulation*, IEEE Trans. Computers 1986
(ROBDDs, apply with a computed table).
"""

from __future__ import annotations

from collections.abc import Callable

from secplan.verify.automata.translator.formula import TranslationLimit

__all__ = ["BDD"]


class BDD:
    """A reduced ordered BDD manager.

    Examples
    --------
    >>> b = BDD()
    >>> x, y = b.var(b.new_var()), b.var(b.new_var())
    >>> b.OR(b.AND(x, y), b.AND(x, b.NOT(y))) == x
    True
    >>> b.support(b.AND(x, y))
    frozenset({0, 1})
    """

    def __init__(self, max_nodes: int = 500_000) -> None:
        self.v: list[int] = [1 << 30, 1 << 30]
        self.lo: list[int] = [0, 1]
        self.hi: list[int] = [0, 1]
        self._unique: dict[tuple[int, int, int], int] = {}
        self._and: dict[tuple[int, int], int] = {}
        self._or: dict[tuple[int, int], int] = {}
        self._not: dict[int, int] = {}
        self._support: dict[int, frozenset[int]] = {0: frozenset(), 1: frozenset()}
        self.num_vars = 0
        self.max_nodes = max_nodes

    def new_var(self) -> int:
        self.num_vars += 1
        return self.num_vars - 1

    def node(self, var: int, lo: int, hi: int) -> int:
        if lo == hi:
            return lo
        key = (var, lo, hi)
        n = self._unique.get(key)
        if n is None:
            n = len(self.v)
            if n >= self.max_nodes:
                raise TranslationLimit(f"more than {self.max_nodes} BDD nodes")
            self.v.append(var)
            self.lo.append(lo)
            self.hi.append(hi)
            self._unique[key] = n
        return n

    def var(self, i: int) -> int:
        return self.node(i, 0, 1)

    def nvar(self, i: int) -> int:
        return self.node(i, 1, 0)

    def AND(self, a: int, b: int) -> int:
        if a == 0 or b == 0:
            return 0
        if a == 1:
            return b
        if b == 1 or a == b:
            return a
        if a > b:
            a, b = b, a
        key = (a, b)
        r = self._and.get(key)
        if r is not None:
            return r
        va, vb = self.v[a], self.v[b]
        if va == vb:
            r = self.node(va, self.AND(self.lo[a], self.lo[b]), self.AND(self.hi[a], self.hi[b]))
        elif va < vb:
            r = self.node(va, self.AND(self.lo[a], b), self.AND(self.hi[a], b))
        else:
            r = self.node(vb, self.AND(a, self.lo[b]), self.AND(a, self.hi[b]))
        self._and[key] = r
        return r

    def OR(self, a: int, b: int) -> int:
        if a == 1 or b == 1:
            return 1
        if a == 0:
            return b
        if b == 0 or a == b:
            return a
        if a > b:
            a, b = b, a
        key = (a, b)
        r = self._or.get(key)
        if r is not None:
            return r
        va, vb = self.v[a], self.v[b]
        if va == vb:
            r = self.node(va, self.OR(self.lo[a], self.lo[b]), self.OR(self.hi[a], self.hi[b]))
        elif va < vb:
            r = self.node(va, self.OR(self.lo[a], b), self.OR(self.hi[a], b))
        else:
            r = self.node(vb, self.OR(a, self.lo[b]), self.OR(a, self.hi[b]))
        self._or[key] = r
        return r

    def NOT(self, a: int) -> int:
        if a < 2:
            return 1 - a
        r = self._not.get(a)
        if r is None:
            r = self.node(self.v[a], self.NOT(self.lo[a]), self.NOT(self.hi[a]))
            self._not[a] = r
        return r

    def support(self, a: int) -> frozenset[int]:
        r = self._support.get(a)
        if r is None:
            r = self.support(self.lo[a]) | self.support(self.hi[a]) | {self.v[a]}
            self._support[a] = r
        return r

    def compose(self, a: int, subst: Callable[[int], int], memo: dict[int, int]) -> int:
        """Replace every variable v of ``a`` by the BDD ``subst(v)`` (``memo`` caches per node;
        reuse it only with the same ``subst``)."""
        if a < 2:
            return a
        r = memo.get(a)
        if r is None:
            s = subst(self.v[a])
            lo = self.compose(self.lo[a], subst, memo)
            hi = self.compose(self.hi[a], subst, memo)
            # ite(s, hi, lo)
            r = self.OR(self.AND(s, hi), self.AND(self.NOT(s), lo)) if lo != hi else lo
            memo[a] = r
        return r
