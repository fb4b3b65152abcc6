"""Hash-consed LTL formulas in negation normal form, the translator's internal representation.

A :class:`Store` interns every node as an int id, so equal formulas are equal ints and the
per-node caches (classes, rewrites) are dictionaries on ints. Nodes:

=====  ==============================  ===================================================
kind   fields                          meaning
=====  ==============================  ===================================================
TT/FF                                  true / false
LIT    (name, positive)                an atomic proposition or its negation
AND/OR frozenset of ids                n-ary, flattened, with constants folded
X      id                              next
F/G    id                              eventually / always
U/R    (left, right)                   until / release
W/M    (left, right)                   weak until / strong release
=====  ==============================  ===================================================

Constructors fold constants and apply equivalences that keep formulas small, lower their
alternation and expose more of the boolean structure to the clause-level construction: ``X``
distributes over ``&`` and ``|``, ``F`` over ``|``, ``G`` over ``&``, ``F F g = F g``,
``tt U b = F b``, ``F(a U b) = F b``, ``F(a W b) = F b | FG a``, ``F(a R b) = F(a & b) | FG b``,
``G(a U b) = G(a | b) & GF b``, ``G(a M b) = G b & GF(a & b)``, suffix-invariant formulas
(GF, FG) are pulled out of F and G, and so on (Babiak et al., TACAS 2012, Section 4; Spot's
``ltl_simplifier``).

Syntactic classes (Manna-Pnueli hierarchy): *co-safety* (Σ1, only F, U, M, X), *safety* (Π1,
only G, R, W, X), Σ2 (co-safety over safety) and Π2 (safety over co-safety).

References
----------
Manna and Pnueli, *A hierarchy of temporal properties*, PODC 1990; Esparza, Křetínský, Sickert,
*One Theorem to Rule Them All*, LICS 2018 / J. ACM 2020 (the rewrites φ[X]ν and φ[Y]μ of the
Master Theorem, Definitions 11-12).
"""

from __future__ import annotations

from typing import Any

from secplan.errors import InputError
from secplan.verify.ltl import ast as A

__all__ = ["Store", "TT", "FF", "LIT", "AND", "OR", "X", "F", "G", "U", "R", "W", "M", "TranslationLimit"]

TT, FF, LIT, AND, OR, X, F, G, U, R, W, M = range(12)
_NAMES = ["tt", "ff", "lit", "&", "|", "X", "F", "G", "U", "R", "W", "M"]
_MU = (F, U, M)
_NU = (G, R, W)


class TranslationLimit(InputError):
    """A formula exceeds a configured limit of the translator."""


class Store:
    """Interning table of NNF formula nodes; see the module docstring.

    Examples
    --------
    >>> s = Store()
    >>> a = s.lit("a")
    >>> s.mk(F, s.mk(F, a)) == s.mk(F, a), s.show(s.mk(U, s.tt, a))
    (True, 'F a')
    """

    def __init__(self, max_nodes: int = 20_000) -> None:
        self.kind: list[int] = []
        self.data: list[Any] = []
        self._index: dict[tuple[int, Any], int] = {}
        self.max_nodes = max_nodes
        self.tt = self._intern(TT, None)
        self.ff = self._intern(FF, None)
        # keyed by (operation, node) or (operation, node, node set)
        self._cache: dict[tuple[str, int] | tuple[str, int, frozenset[int]], Any] = {}

    # -- construction ----------------------------------------------------------------------------
    def _intern(self, kind: int, data: Any) -> int:
        key = (kind, data)
        n = self._index.get(key)
        if n is None:
            n = len(self.kind)
            if n >= self.max_nodes:
                raise TranslationLimit(f"formula too large: more than {self.max_nodes} distinct subformulas")
            self.kind.append(kind)
            self.data.append(data)
            self._index[key] = n
        return n

    def lit(self, name: str, positive: bool = True) -> int:
        return self._intern(LIT, (name, positive))

    def neg_lit(self, n: int) -> int:
        name, pos = self.data[n]
        return self.lit(name, not pos)

    def conj(self, args: Any) -> int:
        return self._nary(AND, args)

    def disj(self, args: Any) -> int:
        return self._nary(OR, args)

    def _nary(self, kind: int, args: Any) -> int:
        unit, zero = (self.tt, self.ff) if kind == AND else (self.ff, self.tt)
        flat: set[int] = set()
        for a in args:
            k = self.kind[a]
            if a == zero:
                return zero
            if a == unit:
                continue
            if k == kind:
                flat.update(self.data[a])
            else:
                flat.add(a)
        # complementary literals
        for a in flat:
            if self.kind[a] == LIT and self.neg_lit(a) in flat:
                return zero
        if not flat:
            return unit
        if len(flat) == 1:
            return next(iter(flat))
        return self._intern(kind, frozenset(flat))

    def mk(self, kind: int, a: int, b: int | None = None) -> int:
        """Build a temporal node with constant folding and small equivalences."""
        tt, ff = self.tt, self.ff
        if kind == X:
            if a in (tt, ff) or self.is_suspendable(a):  # X s = s for suffix-invariant s
                return a
            # X distributes over & and | (exposes clauses); only over small nodes, so that long
            # chains such as F[0..k] stay linear in k
            if self.kind[a] == AND and len(self.data[a]) <= 4:
                return self.conj(self.mk(X, c) for c in self.data[a])
            if self.kind[a] == OR and len(self.data[a]) <= 4:
                return self.disj(self.mk(X, c) for c in self.data[a])
            return self._intern(X, a)
        if kind == F:
            ka = self.kind[a]
            if a in (tt, ff) or ka == F or self.is_suspendable(a):
                return a
            if ka == OR:
                return self.disj(self.mk(F, c) for c in self.data[a])
            if ka == X:  # F X g = X F g
                return self.mk(X, self.mk(F, self.data[a]))
            if ka == U:  # F(a U b) = F b
                return self.mk(F, self.data[a][1])
            if ka == M:  # F(a M b) = F(a & b)
                return self.mk(F, self.conj((self.data[a][0], self.data[a][1])))
            if ka == W:  # F(a W b) = F b | F G a
                x, y = self.data[a]
                return self.disj((self.mk(F, y), self.mk(F, self.mk(G, x))))
            if ka == R:  # F(a R b) = F(a & b) | F G b
                x, y = self.data[a]
                return self.disj((self.mk(F, self.conj((x, y))), self.mk(F, self.mk(G, y))))
            if ka == AND:
                kids = self.data[a]
                susp = [c for c in kids if self.is_suspendable(c)]
                if susp:  # F(x & s) = F x & s for a suffix-invariant s
                    rest = self.conj(c for c in kids if not self.is_suspendable(c))
                    return self.conj([self.mk(F, rest), *susp])
                if all(self.kind[c] == G for c in kids):  # F(G x & G y) = FG x & FG y
                    return self.conj(self.mk(F, c) for c in kids)
            return self._intern(F, a)
        if kind == G:
            ka = self.kind[a]
            if a in (tt, ff) or ka == G or self.is_suspendable(a):
                return a
            if ka == AND:
                return self.conj(self.mk(G, c) for c in self.data[a])
            if ka == X:  # G X g = X G g
                return self.mk(X, self.mk(G, self.data[a]))
            if ka == R:  # G(a R b) = G b
                return self.mk(G, self.data[a][1])
            if ka == W:  # G(a W b) = G(a | b)
                return self.mk(G, self.disj((self.data[a][0], self.data[a][1])))
            if ka == U:  # G(a U b) = G(a | b) & G F b
                x, y = self.data[a]
                return self.conj((self.mk(G, self.disj((x, y))), self.mk(G, self.mk(F, y))))
            if ka == M:  # G(a M b) = G b & G F(a & b)
                x, y = self.data[a]
                return self.conj((self.mk(G, y), self.mk(G, self.mk(F, self.conj((x, y))))))
            if ka == OR:
                kids = self.data[a]
                susp = [c for c in kids if self.is_suspendable(c)]
                if susp:  # G(x | s) = G x | s for a suffix-invariant s
                    rest = self.disj(c for c in kids if not self.is_suspendable(c))
                    return self.disj([self.mk(G, rest), *susp])
                if all(self.kind[c] == F for c in kids):  # G(F x | F y) = GF x | GF y
                    return self.disj(self.mk(G, c) for c in kids)
            return self._intern(G, a)
        assert b is not None
        # a suffix-invariant operand s (GF, FG, ...) holds everywhere or nowhere:
        # s U b = b | (s & F b), s W b = b | s, s R b = G b | (s & b), s M b = s & b;
        # a U s = s, a W s = s | G a, a R s = s, a M s = s & F a
        if kind in (U, W, R, M) and a not in (tt, ff) and b not in (tt, ff):
            if self.is_suspendable(a):
                if kind == U:
                    return self.disj((b, self.conj((a, self.mk(F, b)))))
                if kind == W:
                    return self.disj((b, a))
                if kind == R:
                    return self.disj((self.mk(G, b), self.conj((a, b))))
                return self.conj((a, b))
            if self.is_suspendable(b):
                if kind in (U, R):
                    return b
                if kind == W:
                    return self.disj((b, self.mk(G, a)))
                return self.conj((b, self.mk(F, a)))
        if kind == U:
            if b in (tt, ff) or a == ff or a == b or self._all_kind(b, F, OR):  # a U F b = F b
                return b
            if a == tt:
                return self.mk(F, b)
            if self.kind[a] == G:  # G a U b = b | (G a & F b)
                return self.disj((b, self.conj((a, self.mk(F, b)))))
            return self._intern(U, (a, b))
        if kind == R:
            if b in (tt, ff) or a == tt or a == b or self._all_kind(b, G, AND):  # a R G b = G b
                return b
            if a == ff:
                return self.mk(G, b)
            return self._intern(R, (a, b))
        if kind == W:
            if b == tt or a == tt:
                return tt
            if a == ff or a == b:
                return b
            if b == ff:
                return self.mk(G, a)
            if self.kind[a] == G:  # G a W b = b | G a
                return self.disj((b, a))
            return self._intern(W, (a, b))
        if kind == M:
            if b == ff or a == ff:
                return ff
            if a == tt or a == b:
                return b
            if b == tt:
                return self.mk(F, a)
            return self._intern(M, (a, b))
        raise AssertionError(kind)

    # -- structure ---------------------------------------------------------------------------
    def children(self, n: int) -> tuple[int, ...]:
        k = self.kind[n]
        if k in (TT, FF, LIT):
            return ()
        if k in (AND, OR):
            return tuple(self.data[n])
        if k in (X, F, G):
            return (self.data[n],)
        return self.data[n]

    def rebuild(self, n: int, kids: tuple[int, ...] | list[int]) -> int:
        k = self.kind[n]
        if k in (TT, FF, LIT):
            return n
        if k == AND:
            return self.conj(kids)
        if k == OR:
            return self.disj(kids)
        if k in (X, F, G):
            return self.mk(k, kids[0])
        return self.mk(k, kids[0], kids[1])

    def negate(self, n: int) -> int:
        """NNF of ``!n``."""
        key = ("neg", n)
        r = self._cache.get(key)
        if r is not None:
            return r
        k = self.kind[n]
        if k == TT:
            r = self.ff
        elif k == FF:
            r = self.tt
        elif k == LIT:
            r = self.neg_lit(n)
        elif k == AND:
            r = self.disj(self.negate(c) for c in self.data[n])
        elif k == OR:
            r = self.conj(self.negate(c) for c in self.data[n])
        elif k == X:
            r = self.mk(X, self.negate(self.data[n]))
        elif k == F:
            r = self.mk(G, self.negate(self.data[n]))
        elif k == G:
            r = self.mk(F, self.negate(self.data[n]))
        else:
            a, b = self.data[n]
            dual = {U: R, R: U, W: M, M: W}[k]
            r = self.mk(dual, self.negate(a), self.negate(b))
        self._cache[key] = r
        self._cache[("neg", r)] = n
        return r

    def size(self, n: int) -> int:
        return 1 + sum(self.size(c) for c in self.children(n))

    def aps(self, n: int) -> set[str]:
        key = ("aps", n)
        r = self._cache.get(key)
        if r is None:
            r = {self.data[n][0]} if self.kind[n] == LIT else set().union(*(self.aps(c) for c in self.children(n)))
            self._cache[key] = r
        return r

    # -- syntactic classes -------------------------------------------------------------------
    def _cls(self, n: int) -> tuple[bool, bool, bool, bool]:
        """(co-safety, safety, Σ2, Π2) of node n."""
        key = ("cls", n)
        r = self._cache.get(key)
        if r is not None:
            return r
        k = self.kind[n]
        kids = [self._cls(c) for c in self.children(n)]
        if k in (TT, FF, LIT):
            r = (True, True, True, True)
        else:
            cos = all(c[0] for c in kids) and k not in _NU
            saf = all(c[1] for c in kids) and k not in _MU
            if k in _NU:
                s2 = saf
            else:
                s2 = all(c[2] for c in kids)
            if k in _MU:
                p2 = cos
            else:
                p2 = all(c[3] for c in kids)
            r = (cos, saf, s2 or saf or cos, p2 or saf or cos)
        self._cache[key] = r
        return r

    def is_cosafety(self, n: int) -> bool:
        return self._cls(n)[0]

    def is_safety(self, n: int) -> bool:
        return self._cls(n)[1]

    def is_sigma2(self, n: int) -> bool:
        return self._cls(n)[2]

    def is_pi2(self, n: int) -> bool:
        return self._cls(n)[3]

    def _all_kind(self, n: int, kind: int, nary: int) -> bool:
        """n is a ``kind`` node, or an ``nary`` node of ``kind`` nodes (F x | F y, G x & G y)."""
        k = self.kind[n]
        return k == kind or (k == nary and all(self.kind[c] == kind for c in self.data[n]))

    def is_suspendable(self, n: int) -> bool:
        """Syntactically suffix-invariant (w ⊨ n iff every suffix does): G F x, F G x, and
        boolean combinations and X of those."""
        key = ("susp", n)
        r = self._cache.get(key)
        if r is None:
            k = self.kind[n]
            if k == G:
                r = self.kind[self.data[n]] == F
            elif k == F:
                r = self.kind[self.data[n]] == G
            elif k in (AND, OR, X):
                r = all(self.is_suspendable(c) for c in self.children(n))
            else:
                r = False
            self._cache[key] = r
        return r

    # -- Master Theorem rewrites (EKS, Definitions 11 and 12) -------------------------------------
    def nu_rewrite(self, n: int, xs: frozenset[int]) -> int:
        """``n[X]ν``: F g -> tt if F g ∈ X else ff; a U b -> a' W b' if ∈ X else ff;
        a M b -> a' R b' if ∈ X else ff; other operators rewritten homomorphically. Safety."""
        key = ("nu", n, xs)
        r = self._cache.get(key)
        if r is not None:
            return r
        k = self.kind[n]
        if k in (TT, FF, LIT):
            r = n
        elif k == F:
            r = self.tt if n in xs else self.ff
        elif k in (U, M):
            if n in xs:
                a, b = self.data[n]
                r = self.mk(W if k == U else R, self.nu_rewrite(a, xs), self.nu_rewrite(b, xs))
            else:
                r = self.ff
        else:
            r = self.rebuild(n, [self.nu_rewrite(c, xs) for c in self.children(n)])
        self._cache[key] = r
        return r

    def mu_rewrite(self, n: int, ys: frozenset[int]) -> int:
        """``n[Y]μ``: G g -> tt if G g ∈ Y else ff; a R b -> tt if ∈ Y else a' M b';
        a W b -> tt if ∈ Y else a' U b'; other operators homomorphically. Co-safety."""
        key = ("mu", n, ys)
        r = self._cache.get(key)
        if r is not None:
            return r
        k = self.kind[n]
        if k in (TT, FF, LIT):
            r = n
        elif k == G:
            r = self.tt if n in ys else self.ff
        elif k in (R, W):
            if n in ys:
                r = self.tt
            else:
                a, b = self.data[n]
                r = self.mk(M if k == R else U, self.mu_rewrite(a, ys), self.mu_rewrite(b, ys))
        else:
            r = self.rebuild(n, [self.mu_rewrite(c, ys) for c in self.children(n)])
        self._cache[key] = r
        return r

    def fixpoints_in_scope(self, n: int) -> tuple[list[int], list[int]]:
        """μ-subformulas in the scope of a ν-operator, and ν-subformulas in the scope of a
        μ-operator (the only ones the Master Theorem needs to guess), in a fixed order."""
        mus: dict[int, None] = {}
        nus: dict[int, None] = {}
        seen: set[tuple[int, bool, bool]] = set()

        def walk(m: int, under_nu: bool, under_mu: bool) -> None:
            key = (m, under_nu, under_mu)
            if key in seen:
                return
            seen.add(key)
            k = self.kind[m]
            if k in _MU and under_nu:
                mus[m] = None
            if k in _NU and under_mu:
                nus[m] = None
            for c in self.children(m):
                walk(c, under_nu or k in _NU, under_mu or k in _MU)

        walk(n, False, False)
        return list(mus), list(nus)

    # -- printing ------------------------------------------------------------------------------
    def show(self, n: int) -> str:
        """Spot-syntax text of node n (fully parenthesised binary operators)."""
        k = self.kind[n]
        if k == TT:
            return "1"
        if k == FF:
            return "0"
        if k == LIT:
            name, pos = self.data[n]
            q = name if name.isidentifier() and name not in ("U", "R", "W", "M", "X", "F", "G", "xor") else f'"{name}"'
            return q if pos else f"!{q}"
        if k in (AND, OR):
            op = " & " if k == AND else " | "
            return "(" + op.join(sorted(self.show(c) for c in self.data[n])) + ")"
        if k in (X, F, G):
            return f"{_NAMES[k]} {self.show(self.data[n])}"
        a, b = self.data[n]
        return f"({self.show(a)} {_NAMES[k]} {self.show(b)})"


def from_ast(store: Store, f: Any) -> int:
    """Convert a :mod:`secplan.verify.ltl` formula into an NNF node of ``store``."""
    memo: dict[tuple[int, bool], int] = {}

    def go(g: Any, neg: bool) -> int:
        key = (id(g), neg)
        r = memo.get(key)
        if r is not None:
            return r
        r = conv(g, neg)
        memo[key] = r
        return r

    def conv(g: Any, neg: bool) -> int:
        s = store
        if isinstance(g, A.TrueF):
            return s.ff if neg else s.tt
        if isinstance(g, A.FalseF):
            return s.tt if neg else s.ff
        if isinstance(g, A.Atom):
            return s.lit(g.name, not neg)
        if isinstance(g, A.Not):
            return go(g.arg, not neg)
        if isinstance(g, A.And):
            kids = [go(c, neg) for c in g.args]
            return s.disj(kids) if neg else s.conj(kids)
        if isinstance(g, A.Or):
            kids = [go(c, neg) for c in g.args]
            return s.conj(kids) if neg else s.disj(kids)
        if isinstance(g, A.Implies):
            a, b = go(g.left, True), go(g.right, False)  # !a | b
            return s.negate(s.disj((a, b))) if neg else s.disj((a, b))
        if isinstance(g, (A.Equiv, A.Xor)):
            equiv = isinstance(g, A.Equiv) != neg
            a, na = go(g.left, False), go(g.left, True)
            b, nb = go(g.right, False), go(g.right, True)
            if equiv:
                return s.disj((s.conj((a, b)), s.conj((na, nb))))
            return s.disj((s.conj((a, nb)), s.conj((na, b))))
        if isinstance(g, A.Next):
            return s.mk(X, go(g.arg, neg))
        if isinstance(g, A.NextN):
            r = go(g.arg, neg)
            for _ in range(g.n):
                r = s.mk(X, r)
            return r
        if isinstance(g, A.Finally):
            return s.mk(G if neg else F, go(g.arg, neg))
        if isinstance(g, A.Globally):
            return s.mk(F if neg else G, go(g.arg, neg))
        if isinstance(g, (A.BoundedFinally, A.BoundedGlobally)):
            # F[lo..hi] f = X^lo (f | X(f | ...)) with hi-lo X's inside; G dually
            inner = go(g.arg, neg)
            is_or = isinstance(g, A.BoundedFinally) != neg
            shifted = inner
            for _ in range(g.lo):
                shifted = s.mk(X, shifted)
            terms = [shifted]
            for _ in range(g.hi - g.lo):
                terms.append(s.mk(X, terms[-1]))
            return s.disj(terms) if is_or else s.conj(terms)
        kinds = {A.Until: (U, R), A.Release: (R, U), A.WeakUntil: (W, M), A.StrongRelease: (M, W)}
        for cls, (pos, dual) in kinds.items():
            if isinstance(g, cls):
                return s.mk(dual if neg else pos, go(g.left, neg), go(g.right, neg))
        raise TypeError(f"not an LTL formula node: {type(g).__name__}")

    return go(f, False)
