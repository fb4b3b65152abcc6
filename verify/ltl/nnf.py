"""Negation normal form: negations only on atomic propositions.

``nnf(f)`` removes ``->``, ``<->`` and ``xor`` and pushes every negation down to the atoms
using the dualities of LTL on infinite words:

* ``!(a & b) = !a | !b``, ``!(a | b) = !a & !b``, ``!X a = X !a``, ``!X[n] a = X[n] !a``,
* ``!F a = G !a``, ``!G a = F !a``, ``!F[i..j] a = G[i..j] !a``, ``!G[i..j] a = F[i..j] !a``,
* ``!(a U b) = !a R !b``, ``!(a R b) = !a U !b``, ``!(a W b) = !a M !b``, ``!(a M b) = !a W !b``,
* ``a -> b = !a | b``, ``a <-> b = (a & b) | (!a & !b)``, ``a xor b = (a & !b) | (!a & b)``.

The result keeps ``U R W M F G X`` and the bounded operators; sub-formulas are shared, so
``<->`` and ``xor`` do not copy their operands. Computed bottom-up (no deep recursion): every
sub-formula g gets both ``nnf(g)`` and ``nnf(!g)``.

References
----------
Baier, Katoen, *Principles of Model Checking*, 2008, §5.1.5 (positive normal form with the
weak-until / release duals); Spot's ``negative_normal_form``.

Examples
--------
>>> from secplan.verify.ltl.parser import parse
>>> from secplan.verify.ltl.printer import to_string
>>> to_string(nnf(parse("!(a U X b)")))
'!a R X!b'
>>> to_string(nnf(parse("!(a W b) | !F[0..2] c")))
'!a M !b | G[0..2]!c'
>>> is_nnf(nnf(parse("!(a <-> G b)")))
True
"""

from __future__ import annotations

from secplan.verify.ltl.ast import (
    FALSE, TRUE, And, Atom, BoundedFinally, BoundedGlobally, Equiv, FalseF, Finally, Formula,
    Globally, Implies, Next, NextN, Not, Or, Release, StrongRelease, TrueF, Until, WeakUntil,
    Xor, subformulas,
)

__all__ = ["nnf", "is_nnf"]

_DUAL: dict[type[Formula], type[Formula]] = {Until: Release, Release: Until, WeakUntil: StrongRelease, StrongRelease: WeakUntil}


def nnf(f: Formula) -> Formula:
    """The negation normal form of ``f`` (equivalent; ``Not`` only directly above an ``Atom``).

    Parameters
    ----------
    f : Formula

    Returns
    -------
    Formula
        Built from constants, atoms, negated atoms, ``& | X X[n] F G F[i..j] G[i..j] U R W M``.
    """
    pos: dict[Formula, Formula] = {}
    neg: dict[Formula, Formula] = {}
    for g in subformulas(f):
        if isinstance(g, TrueF):
            p, n = TRUE, FALSE
        elif isinstance(g, FalseF):
            p, n = FALSE, TRUE
        elif isinstance(g, Atom):
            p, n = g, Not(g)
        elif isinstance(g, Not):
            p, n = neg[g.arg], pos[g.arg]
        elif isinstance(g, And):
            p = And(tuple(pos[c] for c in g.args))
            n = Or(tuple(neg[c] for c in g.args))
        elif isinstance(g, Or):
            p = Or(tuple(pos[c] for c in g.args))
            n = And(tuple(neg[c] for c in g.args))
        elif isinstance(g, Implies):
            a, b = g.left, g.right
            p = Or((neg[a], pos[b]))
            n = And((pos[a], neg[b]))
        elif isinstance(g, Equiv):
            a, b = g.left, g.right
            p = Or((And((pos[a], pos[b])), And((neg[a], neg[b]))))
            n = Or((And((pos[a], neg[b])), And((neg[a], pos[b]))))
        elif isinstance(g, Xor):
            a, b = g.left, g.right
            p = Or((And((pos[a], neg[b])), And((neg[a], pos[b]))))
            n = Or((And((pos[a], pos[b])), And((neg[a], neg[b]))))
        elif isinstance(g, Next):
            p, n = Next(pos[g.arg]), Next(neg[g.arg])
        elif isinstance(g, NextN):
            p, n = NextN(g.n, pos[g.arg]), NextN(g.n, neg[g.arg])
        elif isinstance(g, Finally):
            p, n = Finally(pos[g.arg]), Globally(neg[g.arg])
        elif isinstance(g, Globally):
            p, n = Globally(pos[g.arg]), Finally(neg[g.arg])
        elif isinstance(g, BoundedFinally):
            p, n = BoundedFinally(g.lo, g.hi, pos[g.arg]), BoundedGlobally(g.lo, g.hi, neg[g.arg])
        elif isinstance(g, BoundedGlobally):
            p, n = BoundedGlobally(g.lo, g.hi, pos[g.arg]), BoundedFinally(g.lo, g.hi, neg[g.arg])
        elif type(g) in _DUAL:
            a, b = g.left, g.right  # type: ignore[attr-defined]  # a binary node (a key of _DUAL)
            p = type(g)(pos[a], pos[b])  # type: ignore[call-arg]
            n = _DUAL[type(g)](neg[a], neg[b])  # type: ignore[call-arg]  # a binary node class
        else:  # pragma: no cover - every node class is handled above
            raise TypeError(f"unknown formula node {type(g).__name__}")
        pos[g], neg[g] = p, n
    return pos[f]


def is_nnf(f: Formula) -> bool:
    """True iff ``f`` has no ``-> <-> xor`` and every ``Not`` is directly above an ``Atom``."""
    for g in subformulas(f):
        if isinstance(g, (Implies, Equiv, Xor)):
            return False
        if isinstance(g, Not) and not isinstance(g.arg, Atom):
            return False
    return True
