"""Truth of an LTL formula on an ultimately periodic word u·v^ω, straight from the semantics.

This is the independent oracle of the LTL tests: it shares no code with the translator (only the
syntax tree). The lasso u·v^ω has ``n = |u| + |v|`` distinct positions ``0..n-1``; the successor
of position i is i + 1, except that the successor of the last position is ``|u|``. Every suffix of
the word starts at one of these positions, so a formula denotes a set of positions, computed
bottom-up over sub-formulas:

* literals from the letters, ``X`` through the successor, ``X[n]`` by n successor steps,
  ``F[i..j]`` / ``G[i..j]`` by checking the positions i..j successor steps ahead;
* ``U`` and ``M`` (and ``F``) as **least** fixpoints and ``R`` and ``W`` (and ``G``) as
  **greatest** fixpoints of their one-step unfoldings, iterated until stable:

  - ``a U b = μZ. b ∨ (a ∧ X Z)``,  ``a M b = μZ. b ∧ (a ∨ X Z)``,
  - ``a R b = νZ. b ∧ (a ∨ X Z)``,  ``a W b = νZ. b ∨ (a ∧ X Z)``.

Each iteration is monotone on a lattice of 2^n position sets, so at most n + 1 rounds are needed.

References
----------
Manna, Pnueli, *The Temporal Logic of Reactive and Concurrent Systems*, 1992 (fixpoint
characterisations of the temporal operators); Clarke, Grumberg, Peled, *Model Checking*, 1999,
§3 (LTL semantics); Spot's bounded operators, https://spot.lre.epita.fr/ioltl.html.

Examples
--------
>>> from secplan.verify.ltl.parser import parse
>>> holds(parse("GF b"), [], [{"a"}, {"b"}])
True
>>> holds(parse("FG b"), [], [{"a"}, {"b"}])
False
>>> evaluate(parse("a U b"), [{"a"}, {"a"}, {"b"}], [set()])
[True, True, True, False]
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from secplan.errors import InputError
from secplan.verify.ltl.ast import (
    And, Atom, BoundedFinally, BoundedGlobally, Equiv, FalseF, Finally, Formula, Globally,
    Implies, Next, NextN, Not, Or, Release, StrongRelease, TrueF, Until, WeakUntil, Xor,
    subformulas,
)

__all__ = ["holds", "evaluate", "LassoError"]


class LassoError(InputError):
    """The lasso word is malformed (an empty cycle, a letter that is not a set of names)."""


def _letters(word: Iterable[Iterable[str]], where: str) -> list[frozenset[str]]:
    out = []
    for k, letter in enumerate(word):
        if isinstance(letter, str):
            raise LassoError(f"{where} letter {k}: expected a set of proposition names, got the string {letter!r}")
        out.append(frozenset(letter))
    return out


def evaluate(f: Formula, prefix: Sequence[Iterable[str]], cycle: Sequence[Iterable[str]]) -> list[bool]:
    """Truth of ``f`` at every position of the lasso ``prefix · cycle^ω``.

    Parameters
    ----------
    f : Formula
    prefix, cycle : sequences of sets of proposition names
        The word u and the loop v (non-empty). A proposition not in a letter is false there.

    Returns
    -------
    list of bool
        Entry i is whether the suffix starting at position i satisfies ``f``
        (positions ``0..len(prefix)+len(cycle)-1``).

    Raises
    ------
    LassoError
        If the cycle is empty or a letter is not a collection of names.
    """
    u = _letters(prefix, "prefix")
    v = _letters(cycle, "cycle")
    if not v:
        raise LassoError("the cycle of a lasso word must be non-empty")
    word = u + v
    n = len(word)
    succ = list(range(1, n)) + [len(u)]
    positions = range(n)

    lu, lv = len(u), len(v)

    def ahead(k: int) -> list[int]:
        """The position k successor steps ahead of every position (closed form of succ^k)."""
        return [i + k if i + k < n else lu + (i + k - lu) % lv for i in positions]

    val: dict[Formula, list[bool]] = {}
    for g in subformulas(f):
        if isinstance(g, TrueF):
            r = [True] * n
        elif isinstance(g, FalseF):
            r = [False] * n
        elif isinstance(g, Atom):
            r = [g.name in word[i] for i in positions]
        elif isinstance(g, Not):
            r = [not x for x in val[g.arg]]
        elif isinstance(g, And):
            r = [all(val[c][i] for c in g.args) for i in positions]
        elif isinstance(g, Or):
            r = [any(val[c][i] for c in g.args) for i in positions]
        elif isinstance(g, Implies):
            a, b = val[g.left], val[g.right]
            r = [(not a[i]) or b[i] for i in positions]
        elif isinstance(g, Equiv):
            a, b = val[g.left], val[g.right]
            r = [a[i] == b[i] for i in positions]
        elif isinstance(g, Xor):
            a, b = val[g.left], val[g.right]
            r = [a[i] != b[i] for i in positions]
        elif isinstance(g, Next):
            a = val[g.arg]
            r = [a[succ[i]] for i in positions]
        elif isinstance(g, NextN):
            a = val[g.arg]
            r = [a[p] for p in ahead(g.n)]
        elif isinstance(g, (BoundedFinally, BoundedGlobally)):
            a = val[g.arg]
            rows = [[a[p] for p in ahead(k)] for k in range(g.lo, g.hi + 1)]
            agg = any if isinstance(g, BoundedFinally) else all
            r = [agg(row[i] for row in rows) for i in positions]
        elif isinstance(g, Finally):  # μZ. a ∨ X Z
            r = _fixpoint(n, succ, least=True, step=lambda z, i, a=val[g.arg]: a[i] or z[succ[i]])
        elif isinstance(g, Globally):  # νZ. a ∧ X Z
            r = _fixpoint(n, succ, least=False, step=lambda z, i, a=val[g.arg]: a[i] and z[succ[i]])
        elif isinstance(g, Until):  # μZ. b ∨ (a ∧ X Z)
            a, b = val[g.left], val[g.right]
            r = _fixpoint(n, succ, True, lambda z, i, a=a, b=b: b[i] or (a[i] and z[succ[i]]))
        elif isinstance(g, StrongRelease):  # μZ. b ∧ (a ∨ X Z)
            a, b = val[g.left], val[g.right]
            r = _fixpoint(n, succ, True, lambda z, i, a=a, b=b: b[i] and (a[i] or z[succ[i]]))
        elif isinstance(g, Release):  # νZ. b ∧ (a ∨ X Z)
            a, b = val[g.left], val[g.right]
            r = _fixpoint(n, succ, False, lambda z, i, a=a, b=b: b[i] and (a[i] or z[succ[i]]))
        elif isinstance(g, WeakUntil):  # νZ. b ∨ (a ∧ X Z)
            a, b = val[g.left], val[g.right]
            r = _fixpoint(n, succ, False, lambda z, i, a=a, b=b: b[i] or (a[i] and z[succ[i]]))
        else:  # pragma: no cover - every node class is handled above
            raise TypeError(f"unknown formula node {type(g).__name__}")
        val[g] = r
    return val[f]


def _fixpoint(n: int, succ: list[int], least: bool, step) -> list[bool]:
    """Iterate ``z := step(z)`` from all-false (least) or all-true (greatest) until stable."""
    z = [not least] * n
    for _ in range(n + 1):
        new = [bool(step(z, i)) for i in range(n)]
        if new == z:
            return z
        z = new
    raise AssertionError("fixpoint did not stabilise")  # pragma: no cover - monotone, n+1 rounds


def holds(f: Formula, prefix: Sequence[Iterable[str]], cycle: Sequence[Iterable[str]]) -> bool:
    """Whether the lasso word ``prefix · cycle^ω`` satisfies ``f`` (at its first position).

    >>> from secplan.verify.ltl.parser import parse
    >>> holds(parse("F<=1 a"), [set(), {"a"}], [set()]), holds(parse("F<=1 a"), [set(), set()], [{"a"}])
    (True, False)
    """
    return evaluate(f, prefix, cycle)[0]
