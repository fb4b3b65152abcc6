"""Syntactic simplification of LTL formulas (equivalence-preserving rewrite rules).

Applied bottom-up, once per distinct sub-formula, after the children are simplified:

* constants: ``!true = false``, ``a & false = false``, ``a & true = a``, ``X true = true``,
  ``F false = false``, ``a U true = true``, ``false U b = b``, ``true U b = F b``,
  ``a R false = false``, ``true R b = b``, ``false R b = G b``, ``a W false = G a``,
  ``false W b = b``, ``true W b = true``, ``a M true = F a``, ``true M b = b``,
  ``false M b = false`` and their duals; ``-> <-> xor`` with a constant operand;
* ``!!a = a``; duplicate operands of ``&`` / ``|`` are dropped; ``a & !a = false`` and
  ``a | !a = true``; nested ``&`` / ``|`` flatten;
* idempotence: ``F F a = F a``, ``G G a = G a``, ``a U a = a``, ``a R a = a``, ``a W a = a``,
  ``a M a = a``; absorption ``F G F a = G F a``, ``G F G a = F G a``;
* bounded operators: ``X[0] a = a``, ``F[0..0] a = a``, ``G[0..0] a = a``, constants through
  ``X[n]``/``F[i..j]``/``G[i..j]``.

Every rule is an LTL equivalence on infinite words; the tests check ``simplify(f)`` against
``f`` with the lasso evaluator on random words and with Spot.

References
----------
Somenzi, Bloem, *Efficient Büchi automata from LTL formulae*, CAV 2000 (rewrite rules);
Spot's ``tl_simplifier`` (basic rules), https://spot.lre.epita.fr/tl.pdf §5.

Examples
--------
>>> from secplan.verify.ltl.parser import parse
>>> from secplan.verify.ltl.printer import to_string
>>> to_string(simplify(parse("(a & true) U (b | false) & !!c & X true")))
'a U b & c'
>>> to_string(simplify(parse("F F G F a | (b & !b)")))
'GF a'
"""

from __future__ import annotations

from secplan.verify.ltl.ast import (
    FALSE, TRUE, And, Atom, BoundedFinally, BoundedGlobally, Equiv, FalseF, Finally, Formula,
    Globally, Implies, Next, NextN, Not, Or, Release, StrongRelease, TrueF, Until, WeakUntil,
    Xor, conj, disj, map_formula,
)

__all__ = ["simplify"]


def _t(g: Formula) -> bool:
    return isinstance(g, TrueF)


def _f(g: Formula) -> bool:
    return isinstance(g, FalseF)


def _neg(g: Formula) -> Formula:
    if _t(g):
        return FALSE
    if _f(g):
        return TRUE
    if isinstance(g, Not):
        return g.arg
    return Not(g)


def _junction(args: tuple[Formula, ...], is_and: bool) -> Formula:
    absorbing, neutral = (_f, _t) if is_and else (_t, _f)
    out: list[Formula] = []
    seen: set[Formula] = set()
    for g in args:
        for h in (g.args if isinstance(g, And if is_and else Or) else (g,)):
            if absorbing(h):
                return FALSE if is_and else TRUE
            if neutral(h) or h in seen:
                continue
            seen.add(h)
            out.append(h)
    for h in out:  # a & !a = false, a | !a = true
        if isinstance(h, Not) and h.arg in seen:
            return FALSE if is_and else TRUE
    return conj(*out) if is_and else disj(*out)


def _rule(g: Formula, cs: tuple[Formula, ...]) -> Formula:
    if isinstance(g, (TrueF, FalseF, Atom)):
        return g
    if isinstance(g, Not):
        return _neg(cs[0])
    if isinstance(g, And):
        return _junction(cs, True)
    if isinstance(g, Or):
        return _junction(cs, False)
    if isinstance(g, (Implies, Equiv, Xor)):
        a, b = cs
        if isinstance(g, Implies):
            if _t(a) or _f(b):
                return _neg(a) if _f(b) and not _t(a) else b
            if _f(a) or _t(b):
                return TRUE
            return TRUE if a == b else Implies(a, b)
        if isinstance(g, Xor):  # a xor b = a <-> !b
            for x, y in ((a, b), (b, a)):
                if _t(x):
                    return _neg(y)
                if _f(x):
                    return y
            return FALSE if a == b else Xor(a, b)
        for x, y in ((a, b), (b, a)):
            if _t(x):
                return y
            if _f(x):
                return _neg(y)
        return TRUE if a == b else Equiv(a, b)
    if isinstance(g, (Next, NextN, BoundedFinally, BoundedGlobally)):
        a = cs[0]
        if _t(a) or _f(a):
            return a
        if isinstance(g, NextN):
            return a if g.n == 0 else NextN(g.n, a)
        if isinstance(g, Next):
            return Next(a)
        if g.hi == 0:
            return a
        return type(g)(g.lo, g.hi, a)
    if isinstance(g, Finally):
        a = cs[0]
        if _t(a) or _f(a) or isinstance(a, Finally):
            return a
        if isinstance(a, Globally) and isinstance(a.arg, Finally):  # F G F a = G F a
            return a
        return Finally(a)
    if isinstance(g, Globally):
        a = cs[0]
        if _t(a) or _f(a) or isinstance(a, Globally):
            return a
        if isinstance(a, Finally) and isinstance(a.arg, Globally):  # G F G a = F G a
            return a
        return Globally(a)
    a, b = cs
    if a == b:
        return a
    if isinstance(g, Until):
        if _t(b) or _f(b) or _f(a):
            return b
        return Finally(b) if _t(a) else Until(a, b)
    if isinstance(g, Release):
        if _t(b) or _f(b) or _t(a):
            return b
        return Globally(b) if _f(a) else Release(a, b)
    if isinstance(g, WeakUntil):
        if _t(b) or _t(a):
            return TRUE
        if _f(a):
            return b
        return Globally(a) if _f(b) else WeakUntil(a, b)
    if isinstance(g, StrongRelease):
        if _f(b) or _f(a):
            return FALSE
        if _t(a):
            return b
        return Finally(a) if _t(b) else StrongRelease(a, b)
    raise TypeError(f"unknown formula node {type(g).__name__}")  # pragma: no cover


def simplify(f: Formula) -> Formula:
    """An equivalent formula with the rules of the module docstring applied bottom-up.

    Parameters
    ----------
    f : Formula

    Returns
    -------
    Formula
        Never larger than ``f`` (:func:`secplan.verify.ltl.ast.size`), except that ``true U b`` /
        ``false R b`` become the same-size ``F b`` / ``G b``.
    """
    return map_formula(f, _rule)

