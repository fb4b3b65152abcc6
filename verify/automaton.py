"""Deterministic Rabin automata with transition-based acceptance (DESIGN §5).

A DRA over the atomic propositions ``ap`` has states ``0..n-1``, an initial state, and for
every state a list of edges ``(guard, dst, marks)``. A guard is a disjunction of cubes; a cube
``(pos, neg)`` holds for a letter whose bit code ``code`` (bit i set iff ``ap[i]`` is in the
letter) has ``code & pos == pos`` and ``code & neg == 0``. Deterministic and complete: every
letter satisfies exactly one edge guard of every state.

Acceptance ``Acc = {(C_i, B_i)}``: the marks of an edge are a bitmask; bit ``2 i`` means the edge
is in C_i (must occur finitely often), bit ``2 i + 1`` means it is in B_i (must occur infinitely
often). A run is accepted iff for some i its C_i edges occur finitely often and its B_i edges
infinitely often.

References
----------
Hanoi Omega-Automata format v1 (transition-based acceptance sets);
Bozkurt, Wang, Pajic, ICRA 2021, Section III (DRA of phi_win).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "Cube",
    "Edge",
    "DRA",
    "AutomatonError",
    "fin_bit",
    "inf_bit",
    "guard_mask",
    "mask_cubes",
    "MAX_ENUM_AP",
]

#: Most propositions for which letters are enumerated explicitly (2^k codes).
MAX_ENUM_AP = 20

Cube = tuple[int, int]


class AutomatonError(ValueError):
    """An automaton is malformed (not deterministic, not complete, bad marks)."""


def fin_bit(pair: int) -> int:
    """Mark bit of C_pair (the Fin set)."""
    return 1 << (2 * pair)


def inf_bit(pair: int) -> int:
    """Mark bit of B_pair (the Inf set)."""
    return 1 << (2 * pair + 1)


def guard_mask(guard: Iterable[Cube], k: int) -> NDArray[np.bool_]:
    """Boolean array over the ``2^k`` letter codes: which letters satisfy ``guard``.

    Examples
    --------
    >>> guard_mask([(1, 2)], 2).tolist()
    [False, True, False, False]
    """
    if k > MAX_ENUM_AP:
        raise AutomatonError(f"cannot enumerate 2^{k} letters (at most {MAX_ENUM_AP} propositions)")
    codes = np.arange(1 << k, dtype=np.int64)
    m = np.zeros(1 << k, dtype=bool)
    for p, n in guard:
        m |= ((codes & p) == p) & ((codes & n) == 0)
    return m


def mask_cubes(mask: NDArray[np.bool_], k: int) -> tuple[Cube, ...]:
    """A small cover by cubes of the letter set ``mask`` (length ``2^k``), by Shannon expansion on
    the highest variable with the shared part factored out; the cubes are pairwise disjoint.

    Examples
    --------
    >>> mask_cubes(np.array([False, True, False, True]), 2)
    ((1, 0),)
    >>> mask_cubes(np.ones(4, dtype=bool), 2)
    ((0, 0),)
    """
    out: list[Cube] = []

    def rec(m: NDArray[np.bool_], var: int, pos: int, neg: int) -> None:
        if not m.any():
            return
        if m.all():
            out.append((pos, neg))
            return
        half = m.shape[0] // 2
        lo, hi = m[:half], m[half:]
        both = lo & hi
        if both.any():
            rec(both, var - 1, pos, neg)
            rec(hi & ~both, var - 1, pos | (1 << var), neg)
            rec(lo & ~both, var - 1, pos, neg | (1 << var))
        else:
            rec(hi, var - 1, pos | (1 << var), neg)
            rec(lo, var - 1, pos, neg | (1 << var))

    rec(np.asarray(mask, dtype=bool), k - 1, 0, 0)
    return tuple(out)


@dataclass(frozen=True)
class Edge:
    """One edge: a guard (tuple of cubes), a destination and acceptance marks."""

    guard: tuple[Cube, ...]
    dst: int
    marks: int = 0

    def holds(self, code: int) -> bool:
        return any((code & p) == p and (code & n) == 0 for p, n in self.guard)


@dataclass(frozen=True, eq=False)
class DRA:
    """An immutable deterministic, complete, transition-based Rabin automaton.

    Examples
    --------
    A one-state automaton for ``GF p``: the edge on ``p`` is in B_0.

    >>> a = DRA(ap=("p",), initial=0, num_pairs=1,
    ...         edges=((Edge(((1, 0),), 0, inf_bit(0)), Edge(((0, 1),), 0, 0)),))
    >>> a.step(0, frozenset({"p"}))
    (0, 2)
    >>> dst, marks = a.tabulate([frozenset(), frozenset({"p"})])
    >>> dst.tolist(), marks.tolist()
    ([[0, 0]], [[0, 2]])
    """

    ap: tuple[str, ...]
    initial: int
    num_pairs: int
    edges: tuple[tuple[Edge, ...], ...]
    name: str = ""

    def __post_init__(self) -> None:
        n = len(self.edges)
        if n == 0:
            raise AutomatonError("an automaton needs at least one state")
        if not 0 <= self.initial < n:
            raise AutomatonError(f"initial state {self.initial} out of range 0..{n - 1}")
        if len(set(self.ap)) != len(self.ap):
            raise AutomatonError(f"duplicate atomic propositions in {self.ap}")
        if len(self.ap) > 62:
            raise AutomatonError(f"{len(self.ap)} atomic propositions: at most 62 are supported")
        if self.num_pairs < 0 or self.num_pairs > 31:
            raise AutomatonError(f"{self.num_pairs} Rabin pairs: at most 31 are supported")
        allowed = (1 << (2 * self.num_pairs)) - 1
        for q, es in enumerate(self.edges):
            for e in es:
                if not 0 <= e.dst < n:
                    raise AutomatonError(f"state {q}: edge to {e.dst} out of range 0..{n - 1}")
                if e.marks & ~allowed:
                    raise AutomatonError(f"state {q}: edge marks {e.marks:#x} use sets beyond {self.num_pairs} pairs")

    # -- basic queries ---------------------------------------------------------
    @property
    def num_states(self) -> int:
        return len(self.edges)

    def code(self, letter: Iterable[str]) -> int:
        """Bit code of a letter; propositions not in ``ap`` are ignored."""
        idx = {a: i for i, a in enumerate(self.ap)}
        c = 0
        for a in letter:
            i = idx.get(a)
            if i is not None:
                c |= 1 << i
        return c

    def step_code(self, q: int, code: int) -> tuple[int, int]:
        """Successor and marks from ``q`` on a letter code."""
        for e in self.edges[q]:
            if e.holds(code):
                return e.dst, e.marks
        raise AutomatonError(f"state {q} has no edge for letter code {code:#x}: the automaton is not complete")

    def step(self, q: int, letter: Iterable[str]) -> tuple[int, int]:
        """Successor and marks from ``q`` on a letter (a set of propositions)."""
        return self.step_code(q, self.code(letter))

    def tabulate(self, letters: Sequence[Iterable[str]]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """Successor and marks tables of shape ``(num_states, len(letters))``."""
        codes = [self.code(l) for l in letters]
        dst = np.empty((self.num_states, len(codes)), dtype=np.int64)
        marks = np.empty((self.num_states, len(codes)), dtype=np.int64)
        for q in range(self.num_states):
            for j, c in enumerate(codes):
                dst[q, j], marks[q, j] = self.step_code(q, c)
        return dst, marks

    def check(self) -> None:
        """Raise :class:`AutomatonError` unless deterministic and complete (enumerates letters;
        only for at most 16 propositions)."""
        k = len(self.ap)
        if k > 16:
            raise AutomatonError(f"check() enumerates 2^{k} letters; too many propositions")
        for q, es in enumerate(self.edges):
            for code in range(1 << k):
                hits = sum(1 for e in es if e.holds(code))
                if hits == 0:
                    raise AutomatonError(f"state {q} has no edge for letter {self.letter_of_code(code)}: not complete")
                if hits > 1:
                    raise AutomatonError(f"state {q} has {hits} edges for letter {self.letter_of_code(code)}: not deterministic")

    def letter_of_code(self, code: int) -> frozenset[str]:
        return frozenset(a for i, a in enumerate(self.ap) if code >> i & 1)

    @staticmethod
    def from_function(
        ap: Sequence[str],
        num_states: int,
        initial: int,
        num_pairs: int,
        delta: Callable[[int, frozenset[str]], tuple[int, int]],
        name: str = "",
    ) -> DRA:
        """Build an explicit DRA from ``delta(q, letter) -> (dst, marks)`` by enumerating all
        letters over ``ap`` (one full-minterm cube per letter; merged per (dst, marks))."""
        ap = tuple(ap)
        k = len(ap)
        full = (1 << k) - 1
        states = []
        for q in range(num_states):
            groups: dict[tuple[int, int], list[Cube]] = {}
            for code in range(1 << k):
                letter = frozenset(a for i, a in enumerate(ap) if code >> i & 1)
                d, m = delta(q, letter)
                groups.setdefault((int(d), int(m)), []).append((code, full & ~code))
            states.append(tuple(Edge(tuple(cubes), d, m) for (d, m), cubes in groups.items()))
        return DRA(ap=ap, initial=initial, num_pairs=num_pairs, edges=tuple(states), name=name)
