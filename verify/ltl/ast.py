"""Abstract syntax of LTL formulas (docs/semantics.md §3): frozen, hashable nodes with structural equality.

Every node is a frozen dataclass; two formulas are equal iff they have the same tree. ``And`` and
``Or`` are n-ary and flatten nested nodes of their own kind on construction, so
``And((a, And((b, c)))) == And((a, b, c))``. Hashes are computed once per node (children's hashes
are cached), so formulas are cheap dictionary keys even when large; equality compares hashes
first and walks the trees without recursion, so formulas thousands of levels deep (expanded
bounded operators) work everywhere. Every pass in :mod:`secplan.verify.ltl` is bottom-up over
:func:`subformulas`, never recursive.

Bounded operators are kept as nodes so that printing round-trips: ``NextN(n, f)`` is ``X[n] f``,
``BoundedFinally(lo, hi, f)`` is ``F[lo..hi] f`` and ``BoundedGlobally(lo, hi, f)`` is
``G[lo..hi] f``. The paper's ``F<=k f`` is ``BoundedFinally(0, k, f)``: secplan's bounded
eventually *includes the present step* (Spot's ``F[0..k]``, docs/semantics.md §3). :func:`expand_bounded`
rewrites them into plain ``X``, ``|`` and ``&``.

The operators ``&``, ``|`` and ``~`` are overloaded on formulas for building them in code
(``a & b`` is ``And((a, b))``, ``~a`` is ``Not(a)``).

References
----------
Pnueli, *The temporal logic of programs*, FOCS 1977 (LTL);
Spot's formula syntax, https://spot.lre.epita.fr/ioltl.html (operators and bounded forms);
Bozkurt, Wang, Pajic, ICRA 2021, Section II (the bounded eventually of the IDS formulas).

Examples
--------
>>> a, b = Atom("a"), Atom("b")
>>> f = Until(a, And((b, Next(a))))
>>> sorted(atoms(f)), size(f)
(['a', 'b'], 6)
>>> (a & b) & a == And((a, b, a))
True
>>> expand_bounded(BoundedFinally(1, 2, a)) == Next(Or((a, Next(a))))
True
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, fields
from typing import ClassVar

from secplan.errors import InputError

__all__ = [
    "Formula", "TrueF", "FalseF", "Atom", "Not", "And", "Or", "Implies", "Equiv", "Xor",
    "Next", "NextN", "Finally", "Globally", "Until", "Release", "WeakUntil", "StrongRelease",
    "BoundedFinally", "BoundedGlobally", "FormulaError", "FormulaLimitError",
    "TRUE", "FALSE", "conj", "disj", "atoms", "size", "children", "with_children",
    "subformulas", "expanded_size", "expand_bounded", "DEFAULT_SIZE_LIMIT",
]

#: Largest formula size that :func:`expand_bounded` produces before it refuses.
DEFAULT_SIZE_LIMIT = 100_000


class FormulaError(InputError):
    """A formula node is built with bad arguments (a bad bound, an empty conjunction, ...)."""


class FormulaLimitError(FormulaError):
    """A formula (or its bounded-operator expansion) exceeds a configured size limit."""


_FIELD_NAMES: dict[type, tuple[str, ...]] = {}


def _field_names(cls: type) -> tuple[str, ...]:
    names = _FIELD_NAMES.get(cls)
    if names is None:
        names = _FIELD_NAMES[cls] = tuple(f.name for f in fields(cls))
    return names


class Formula:
    """Base class of all LTL formula nodes."""

    __slots__ = ()
    #: Names of the fields that hold sub-formulas, in order.
    _child_fields: ClassVar[tuple[str, ...]] = ()

    def __post_init__(self) -> None:
        names = _field_names(type(self))
        object.__setattr__(self, "_h", hash((type(self).__name__,) + tuple(getattr(self, n) for n in names)))

    def __hash__(self) -> int:
        return self._h  # type: ignore[attr-defined]

    def __eq__(self, other: object) -> bool:
        """Structural equality, iterative (deep formulas do not hit the recursion limit)."""
        if self is other:
            return True
        if not isinstance(other, Formula):
            return NotImplemented
        stack: list[tuple[object, object]] = [(self, other)]
        while stack:
            x, y = stack.pop()
            if x is y:
                continue
            if type(x) is not type(y) or x._h != y._h:  # type: ignore[attr-defined]
                return False
            for n in _field_names(type(x)):
                a, b = getattr(x, n), getattr(y, n)
                if isinstance(a, Formula):
                    stack.append((a, b))
                elif isinstance(a, tuple):
                    if len(a) != len(b):
                        return False
                    stack.extend(zip(a, b))
                elif a != b:
                    return False
        return True

    def __and__(self, other: Formula) -> Formula:
        return And((self, other))

    def __or__(self, other: Formula) -> Formula:
        return Or((self, other))

    def __invert__(self) -> Formula:
        return Not(self)

    # __str__ (the formula in secplan's syntax) is installed by secplan.verify.ltl.printer, which
    # the package's __init__ always imports: this module stays a leaf of the import graph.


def _check_formula(value: object, where: str) -> None:
    if not isinstance(value, Formula):
        raise FormulaError(f"{where}: expected a Formula, got {type(value).__name__}")


def _check_int(value: object, where: str) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise FormulaError(f"{where}: expected a non-negative int, got {value!r}")


@dataclass(frozen=True, eq=False)
class TrueF(Formula):
    """The constant ``true``."""


@dataclass(frozen=True, eq=False)
class FalseF(Formula):
    """The constant ``false``."""


TRUE: Formula = TrueF()
FALSE: Formula = FalseF()


@dataclass(frozen=True, eq=False)
class Atom(Formula):
    """An atomic proposition ``name`` (any non-empty string without ``"`` or a line break)."""

    name: str

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name or any(ch in self.name for ch in '"\n\r'):
            raise FormulaError(f"bad atomic proposition name {self.name!r}")
        Formula.__post_init__(self)


@dataclass(frozen=True, eq=False)
class _Unary(Formula):
    """A node with one sub-formula, ``arg`` (checked)."""

    arg: Formula
    _child_fields: ClassVar[tuple[str, ...]] = ("arg",)

    def __post_init__(self) -> None:
        _check_formula(self.arg, type(self).__name__)
        Formula.__post_init__(self)


@dataclass(frozen=True, eq=False)
class _Binary(Formula):
    """A node with two sub-formulas, ``left`` and ``right`` (checked)."""

    left: Formula
    right: Formula
    _child_fields: ClassVar[tuple[str, ...]] = ("left", "right")

    def __post_init__(self) -> None:
        _check_formula(self.left, type(self).__name__)
        _check_formula(self.right, type(self).__name__)
        Formula.__post_init__(self)


@dataclass(frozen=True, eq=False)
class _Nary(Formula):
    """A node with at least two sub-formulas ``args``, flattened (``And`` inside ``And``)."""

    args: tuple[Formula, ...]
    _child_fields: ClassVar[tuple[str, ...]] = ("args",)

    def __post_init__(self) -> None:
        cls = type(self)
        flat: list[Formula] = []
        for g in tuple(self.args):
            _check_formula(g, cls.__name__)
            if type(g) is cls:
                flat.extend(g.args)
            else:
                flat.append(g)
        if len(flat) < 2:
            raise FormulaError(f"{cls.__name__} needs at least 2 arguments, got {len(flat)}"
                               " (use conj/disj for 0 or 1)")
        object.__setattr__(self, "args", tuple(flat))
        Formula.__post_init__(self)


@dataclass(frozen=True, eq=False)
class Not(_Unary):
    """``! arg``."""


@dataclass(frozen=True, eq=False)
class And(_Nary):
    """``args[0] & args[1] & ...`` (at least two arguments, flattened)."""


@dataclass(frozen=True, eq=False)
class Or(_Nary):
    """``args[0] | args[1] | ...`` (at least two arguments, flattened)."""


@dataclass(frozen=True, eq=False)
class Implies(_Binary):
    """``left -> right``."""


@dataclass(frozen=True, eq=False)
class Equiv(_Binary):
    """``left <-> right``."""


@dataclass(frozen=True, eq=False)
class Xor(_Binary):
    """``left xor right``."""


@dataclass(frozen=True, eq=False)
class Next(_Unary):
    """``X arg``: arg holds at the next position."""


@dataclass(frozen=True, eq=False)
class NextN(Formula):
    """``X[n] arg``: arg holds n positions ahead (``X[0] f`` is ``f``)."""

    n: int
    arg: Formula
    _child_fields: ClassVar[tuple[str, ...]] = ("arg",)

    def __post_init__(self) -> None:
        _check_int(self.n, "NextN bound")
        _check_formula(self.arg, "NextN")
        Formula.__post_init__(self)


@dataclass(frozen=True, eq=False)
class Finally(_Unary):
    """``F arg``: eventually."""


@dataclass(frozen=True, eq=False)
class Globally(_Unary):
    """``G arg``: always."""


@dataclass(frozen=True, eq=False)
class Until(_Binary):
    """``left U right`` (strong until)."""


@dataclass(frozen=True, eq=False)
class Release(_Binary):
    """``left R right`` (weak release, the dual of U)."""


@dataclass(frozen=True, eq=False)
class WeakUntil(_Binary):
    """``left W right`` = ``(left U right) | G left``."""


@dataclass(frozen=True, eq=False)
class StrongRelease(_Binary):
    """``left M right`` = ``right U (left & right)`` (the dual of W)."""


def _bounded_post_init(self: Formula, name: str) -> None:
    _check_int(self.lo, f"{name} lower bound")  # type: ignore[attr-defined]
    _check_int(self.hi, f"{name} upper bound")  # type: ignore[attr-defined]
    if self.lo > self.hi:  # type: ignore[attr-defined]
        raise FormulaError(f"{name}[{self.lo}..{self.hi}]: lower bound exceeds upper bound")  # type: ignore[attr-defined]
    _check_formula(self.arg, name)  # type: ignore[attr-defined]
    Formula.__post_init__(self)


@dataclass(frozen=True, eq=False)
class BoundedFinally(Formula):
    """``F[lo..hi] arg``: arg holds at some position lo..hi steps ahead (both included).

    ``F[0..k]`` is the paper's ``F<=k`` as secplan reads it (includes the present step).
    """

    lo: int
    hi: int
    arg: Formula
    _child_fields: ClassVar[tuple[str, ...]] = ("arg",)

    def __post_init__(self) -> None:
        _bounded_post_init(self, "F")


@dataclass(frozen=True, eq=False)
class BoundedGlobally(Formula):
    """``G[lo..hi] arg``: arg holds at every position lo..hi steps ahead (both included)."""

    lo: int
    hi: int
    arg: Formula
    _child_fields: ClassVar[tuple[str, ...]] = ("arg",)

    def __post_init__(self) -> None:
        _bounded_post_init(self, "G")


# --------------------------------------------------------------------------------------------
# Generic helpers


def conj(*fs: Formula) -> Formula:
    """Conjunction of any number of formulas: ``true`` for none, the formula itself for one."""
    fs = tuple(fs)
    if not fs:
        return TRUE
    return fs[0] if len(fs) == 1 else And(fs)


def disj(*fs: Formula) -> Formula:
    """Disjunction of any number of formulas: ``false`` for none, the formula itself for one."""
    fs = tuple(fs)
    if not fs:
        return FALSE
    return fs[0] if len(fs) == 1 else Or(fs)


def children(f: Formula) -> tuple[Formula, ...]:
    """The direct sub-formulas of ``f``, left to right."""
    out: list[Formula] = []
    for name in f._child_fields:
        v = getattr(f, name)
        if isinstance(v, tuple):
            out.extend(v)
        else:
            out.append(v)
    return tuple(out)


def with_children(f: Formula, new: Iterable[Formula]) -> Formula:
    """A copy of ``f`` with its direct sub-formulas replaced (same count, same order)."""
    new = tuple(new)
    if isinstance(f, (And, Or)):
        return type(f)(new)
    if not f._child_fields:
        if new:
            raise FormulaError(f"{type(f).__name__} has no sub-formulas")
        return f
    if len(new) != len(f._child_fields):
        raise FormulaError(f"{type(f).__name__} takes {len(f._child_fields)} sub-formulas, got {len(new)}")
    kw = {name: getattr(f, name) for name in _field_names(type(f))}
    kw.update(zip(f._child_fields, new))
    return type(f)(**kw)


def subformulas(f: Formula) -> Iterator[Formula]:
    """Every distinct sub-formula of ``f`` (including ``f``), children before parents."""
    seen: set[Formula] = set()
    order: list[Formula] = []
    stack: list[tuple[Formula, bool]] = [(f, False)]
    while stack:
        g, done = stack.pop()
        if done:
            if g not in seen:
                seen.add(g)
                order.append(g)
            continue
        if g in seen:
            continue
        stack.append((g, True))
        for c in reversed(children(g)):
            if c not in seen:
                stack.append((c, False))
    return iter(order)


def atoms(f: Formula) -> frozenset[str]:
    """Names of the atomic propositions that occur in ``f``.

    >>> sorted(atoms(And((Atom("b"), Finally(Atom("a"))))))
    ['a', 'b']
    """
    return frozenset(g.name for g in subformulas(f) if isinstance(g, Atom))


def size(f: Formula) -> int:
    """Number of nodes of the syntax tree of ``f`` (an n-ary ``And``/``Or`` counts once).

    Shared sub-formulas count once per occurrence; computed without walking the tree more
    than once per distinct sub-formula.

    >>> size(Or((Atom("a"), Atom("b"), Not(Atom("a")))))
    5
    """
    memo: dict[Formula, int] = {}
    for g in subformulas(f):
        memo[g] = 1 + sum(memo[c] for c in children(g))
    return memo[f]


def expanded_size(f: Formula) -> int:
    """Size that :func:`expand_bounded` would give ``f``, computed without expanding.

    >>> expanded_size(BoundedFinally(0, 2, Atom("a")))   # a | X(a | X a)
    7
    """
    memo: dict[Formula, int] = {}
    for g in subformulas(f):
        if isinstance(g, NextN):
            memo[g] = g.n + memo[g.arg]
        elif isinstance(g, (BoundedFinally, BoundedGlobally)):
            k = g.hi - g.lo
            memo[g] = g.lo + (k + 1) * memo[g.arg] + 2 * k
        else:
            memo[g] = 1 + sum(memo[c] for c in children(g))
    return memo[f]


def _next_power(n: int, g: Formula) -> Formula:
    for _ in range(n):
        g = Next(g)
    return g


def expand_bounded(f: Formula, limit: int = DEFAULT_SIZE_LIMIT) -> Formula:
    """Rewrite ``X[n]``, ``F[i..j]`` and ``G[i..j]`` into ``X``, ``|`` and ``&``.

    ``F[i..j] g = X^i (g | X(g | ... X g))`` with j - i + 1 copies of g, and dually for ``G``
    with ``&``. Sub-formulas are shared, so the result is a DAG of the size of the input plus
    the bounds.

    Parameters
    ----------
    f : Formula
    limit : int
        Largest allowed :func:`expanded_size` of the result.

    Raises
    ------
    FormulaLimitError
        If the expansion would exceed ``limit`` nodes (checked before anything is built).

    Examples
    --------
    >>> a = Atom("a")
    >>> expand_bounded(BoundedGlobally(0, 1, a)) == And((a, Next(a)))
    True
    >>> expand_bounded(NextN(2, a)) == Next(Next(a))
    True
    """
    n = expanded_size(f)
    if n > limit:
        raise FormulaLimitError(f"expanding the bounded operators gives a formula of {n} nodes, "
                                f"over the limit of {limit}")
    memo: dict[Formula, Formula] = {}
    for g in subformulas(f):
        if isinstance(g, NextN):
            memo[g] = _next_power(g.n, memo[g.arg])
        elif isinstance(g, (BoundedFinally, BoundedGlobally)):
            body = memo[g.arg]
            op = Or if isinstance(g, BoundedFinally) else And
            acc = body
            for _ in range(g.hi - g.lo):
                acc = op((body, Next(acc)))
            memo[g] = _next_power(g.lo, acc)
        else:
            cs = children(g)
            new = tuple(memo[c] for c in cs)
            memo[g] = g if new == cs else with_children(g, new)
    return memo[f]


def map_formula(f: Formula, fn: Callable[[Formula, tuple[Formula, ...]], Formula]) -> Formula:
    """Bottom-up rewrite: ``fn(g, new_children)`` gives the image of every distinct sub-formula g."""
    memo: dict[Formula, Formula] = {}
    for g in subformulas(f):
        memo[g] = fn(g, tuple(memo[c] for c in children(g)))
    return memo[f]


__all__.append("map_formula")
