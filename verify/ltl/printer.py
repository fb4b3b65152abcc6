"""Printing LTL formulas: secplan/Spot syntax that round-trips, and Storm's syntax.

:func:`to_string` writes the syntax of :mod:`secplan.verify.ltl.parser` with the fewest parentheses
that keep ``parse(to_string(f)) == f``. :func:`to_spot` quotes every proposition and parenthesises every
operand (Spot reads it unchanged, including ``W M xor <-> X[n] F[i..j]``).
:func:`to_storm` writes a **fully parenthesised** formula over ``! & | X F G U`` with quoted
propositions: Storm's property parser binds ``X``, ``F``, ``G`` weaker than ``&``
(``X "u" & "p"`` is ``X("u" & "p")`` there), so every operand is put in parentheses, and the
other operators are rewritten into these (docs/semantics.md §9).

All three printers work bottom-up over distinct sub-formulas (no deep recursion).

References
----------
Spot, *Syntax of LTL formulas*, https://spot.lre.epita.fr/ioltl.html;
Storm property syntax, https://www.stormchecker.org/documentation/background/properties.html.

Examples
--------
>>> from secplan.verify.ltl.parser import parse
>>> to_string(parse("GF b & (a | X !c) U d"))
'GF b & (a | X!c) U d'
>>> to_spot(parse("F<=1 a"))
'F[0..1] "a"'
>>> to_spot(parse("G(a -> X b)"))
'G("a" -> (X "b"))'
>>> to_storm(parse("X u & p"))
'(X ("u")) & ("p")'
"""

from __future__ import annotations

import re

from secplan.verify.ltl.ast import (
    DEFAULT_SIZE_LIMIT,
    And,
    Atom,
    BoundedFinally,
    BoundedGlobally,
    Equiv,
    FalseF,
    Finally,
    Formula,
    Globally,
    Implies,
    Next,
    NextN,
    Not,
    Or,
    Release,
    StrongRelease,
    TrueF,
    Until,
    WeakUntil,
    Xor,
    children,
    expand_bounded,
    subformulas,
    with_children,
)
from secplan.verify.ltl.parser import KEYWORDS

__all__ = ["to_string", "to_spot", "to_storm", "quote_atom"]

_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_.]*\Z")

# Precedence levels (see the parser): 1 -> <->, 2 |, 3 xor, 4 &, 5 U R W M, 6 prefix, 7 primary.
_BIN: dict[type[Formula], tuple[str, int]] = {Implies: ("->", 1), Equiv: ("<->", 1), Xor: ("xor", 3),
        Until: ("U", 5), Release: ("R", 5), WeakUntil: ("W", 5), StrongRelease: ("M", 5)}


def quote_atom(name: str, always: bool = False) -> str:
    """The proposition as written in a formula: bare when it lexes as itself, else quoted.

    >>> quote_atom("a"), quote_atom("Foo"), quote_atom("x y"), quote_atom("U")
    ('a', '"Foo"', '"x y"', '"U"')
    """
    bare = (not always and _IDENT.match(name) is not None and name not in KEYWORDS
            and not (len(name) > 1 and name[0] in "FGX" and (name[1].isalpha() or name[1] == "_")))
    return name if bare else f'"{name}"'


def _prefix(op: str, text: str, level: int, child_is_prefix: bool, need: int = 6) -> str:
    """``op`` applied to an operand printed as ``text`` at ``level``: ``GF b``, ``X!a``, ``X(a | b)``."""
    if level < need:
        return f"{op}({text})"
    if op == "!" or child_is_prefix or text[0] == "!":
        return f"{op}{text}"
    return f"{op} {text}"


def _print(f: Formula, always_quote: bool, full: bool = False) -> str:
    memo: dict[Formula, tuple[str, int]] = {}
    letter_prefix = (Next, Finally, Globally, NextN, BoundedFinally, BoundedGlobally)

    def wrap(g: Formula, need: int) -> str:
        text, level = memo[g]
        return text if level >= (7 if full else need) else f"({text})"

    for g in subformulas(f):
        if isinstance(g, TrueF):
            memo[g] = ("true", 7)
        elif isinstance(g, FalseF):
            memo[g] = ("false", 7)
        elif isinstance(g, Atom):
            memo[g] = (quote_atom(g.name, always_quote), 7)
        elif isinstance(g, (Not, Next, Finally, Globally, NextN, BoundedFinally, BoundedGlobally)):
            if isinstance(g, Not):
                op = "!"
            elif isinstance(g, Next):
                op = "X"
            elif isinstance(g, Finally):
                op = "F"
            elif isinstance(g, Globally):
                op = "G"
            elif isinstance(g, NextN):
                op = f"X[{g.n}]"
            elif isinstance(g, BoundedFinally):
                op = f"F[{g.lo}..{g.hi}]"
            else:
                op = f"G[{g.lo}..{g.hi}]"
            text, level = memo[g.arg]
            memo[g] = (_prefix(op, text, level, isinstance(g.arg, letter_prefix), 7 if full else 6), 6)
        elif isinstance(g, And):
            memo[g] = (" & ".join(wrap(c, 5) for c in g.args), 4)
        elif isinstance(g, Or):
            memo[g] = (" | ".join(wrap(c, 3) for c in g.args), 2)
        else:
            op, level = _BIN[type(g)]
            if level in (1, 5):  # right-associative
                left, right = wrap(g.left, level + 1), wrap(g.right, level)  # type: ignore[attr-defined]  # binary
            else:  # xor: left-associative
                left, right = wrap(g.left, level), wrap(g.right, level + 1)  # type: ignore[attr-defined]  # binary
            memo[g] = (f"{left} {op} {right}", level)
    return memo[f][0]


def to_string(f: Formula) -> str:
    """The formula in secplan's (Spot-compatible) syntax; ``parse(to_string(f)) == f``.

    >>> from secplan.verify.ltl.ast import Atom, Until, Or
    >>> to_string(Until(Atom("a"), Until(Atom("b"), Atom("c"))))
    'a U b U c'
    >>> to_string(Until(Until(Atom("a"), Atom("b")), Atom("c")))
    '(a U b) U c'
    """
    return _print(f, always_quote=False)


def to_spot(f: Formula) -> str:
    """The formula for ``spot.formula``: every proposition quoted, every operand parenthesised.

    Full parentheses make the text independent of operator precedence.

    >>> from secplan.verify.ltl.parser import parse
    >>> to_spot(parse("a | b & X c"))
    '"a" | ("b" & (X "c"))'
    """
    return _print(f, always_quote=True, full=True)


def _basic(f: Formula) -> Formula:
    """Rewrite into ``true false atom ! & | X F G U`` (bounded operators expanded)."""
    f = expand_bounded(f, DEFAULT_SIZE_LIMIT)
    memo: dict[Formula, Formula] = {}
    for g in subformulas(f):
        cs = tuple(memo[c] for c in children(g))
        if isinstance(g, Implies):
            a, b = cs
            r: Formula = Or((Not(a), b))
        elif isinstance(g, Equiv):
            a, b = cs
            r = Or((And((a, b)), And((Not(a), Not(b)))))
        elif isinstance(g, Xor):
            a, b = cs
            r = Or((And((a, Not(b))), And((Not(a), b))))
        elif isinstance(g, Release):  # a R b = !(!a U !b)
            a, b = cs
            r = Not(Until(Not(a), Not(b)))
        elif isinstance(g, WeakUntil):  # a W b = (a U b) | G a
            a, b = cs
            r = Or((Until(a, b), Globally(a)))
        elif isinstance(g, StrongRelease):  # a M b = b U (a & b)
            a, b = cs
            r = Until(b, And((a, b)))
        elif cs == children(g):
            r = g
        else:
            r = with_children(g, cs)
        memo[g] = r
    return memo[f]


def to_storm(f: Formula) -> str:
    """The formula for Storm's property parser: fully parenthesised, propositions quoted.

    Only ``! & | X F G U``, ``true`` and ``false`` are used; ``-> <-> xor R W M`` and the
    bounded operators are rewritten first.

    >>> from secplan.verify.ltl.parser import parse
    >>> to_storm(parse("G(a -> F b)"))
    'G ((!("a")) | (F ("b")))'
    """
    g = _basic(f)
    memo: dict[Formula, str] = {}
    for h in subformulas(g):
        if isinstance(h, TrueF):
            memo[h] = "true"
        elif isinstance(h, FalseF):
            memo[h] = "false"
        elif isinstance(h, Atom):
            memo[h] = f'"{h.name}"'
        elif isinstance(h, Not):
            memo[h] = f"!({memo[h.arg]})"
        elif isinstance(h, Next):
            memo[h] = f"X ({memo[h.arg]})"
        elif isinstance(h, Finally):
            memo[h] = f"F ({memo[h.arg]})"
        elif isinstance(h, Globally):
            memo[h] = f"G ({memo[h.arg]})"
        elif isinstance(h, And):
            memo[h] = " & ".join(f"({memo[c]})" for c in h.args)
        elif isinstance(h, Or):
            memo[h] = " | ".join(f"({memo[c]})" for c in h.args)
        elif isinstance(h, Until):
            memo[h] = f"({memo[h.left]}) U ({memo[h.right]})"
        else:  # pragma: no cover - _basic leaves nothing else
            raise AssertionError(type(h).__name__)
    return memo[g]


# The text of a formula is the printer's: installed here so that ast.py imports nothing of ltl.
Formula.__str__ = to_string  # type: ignore[method-assign, assignment]
