"""Letters, cubes, guards and edges of the automata (docs/semantics.md §4): one implementation of turning a
set of letters into a guard.

A letter over the propositions ``ap`` is a bit code (bit i set iff ``ap[i]`` is in the letter);
a cube ``(pos, neg)`` holds for the codes with ``code & pos == pos`` and ``code & neg == 0``; a
guard is a disjunction of cubes. A set of letters is a boolean mask over the ``2^k`` codes or
an int with bit ``code`` set; :func:`edges_from_letter_sets` turns (destination, marks) ->
letter set into the edges of one state, which every automaton builder uses.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from secplan.errors import InputError

__all__ = [
    "Cube",
    "Edge",
    "AutomatonError",
    "MAX_ENUM_AP",
    "guard_mask",
    "mask_cubes",
    "bits_cubes",
    "letter_bits",
    "edges_from_letter_sets",
    "table_edges",
]

#: Most propositions for which letters are enumerated explicitly (2^k codes).
MAX_ENUM_AP = 20

Cube = tuple[int, int]


class AutomatonError(InputError):
    """An automaton is malformed (not deterministic, not complete, bad marks)."""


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
    return bits_cubes(letter_bits(mask), k)


def bits_cubes(bits: int, k: int) -> tuple[Cube, ...]:
    """:func:`mask_cubes` of a letter set given as an int (bit ``code`` set iff letter ``code``
    is in the set).

    >>> bits_cubes(0b1010, 2), bits_cubes(0b0001, 2)
    (((1, 0),), ((0, 3),))
    """
    return _cubes(bits, k - 1)


@lru_cache(maxsize=1 << 16)
def _cubes(b: int, var: int) -> tuple[Cube, ...]:
    """Disjoint cubes (over variables 0..var) covering the letter set ``b`` of 2^(var+1) codes."""
    if b == 0:
        return ()
    n = 1 << (var + 1)
    if b == (1 << n) - 1:
        return ((0, 0),)
    half = n >> 1
    lo = b & ((1 << half) - 1)
    hi = b >> half
    both = lo & hi
    bit = 1 << var
    out: list[Cube] = []
    if both:
        out.extend(_cubes(both, var - 1))
        hi &= ~both
        lo &= ~both
    out.extend((p | bit, q) for p, q in _cubes(hi, var - 1))
    out.extend((p, q | bit) for p, q in _cubes(lo, var - 1))
    return tuple(out)


@dataclass(frozen=True)
class Edge:
    """One edge: a guard (tuple of cubes), a destination and acceptance marks."""

    guard: tuple[Cube, ...]
    dst: int
    marks: int = 0

    def holds(self, code: int) -> bool:
        return any((code & p) == p and (code & n) == 0 for p, n in self.guard)




def letter_bits(letters: NDArray[np.bool_] | int) -> int:
    """A letter set as an int (bit ``code`` set iff letter ``code`` is in it), from a boolean
    mask over the codes or an int (returned as it is).

    >>> letter_bits(np.array([False, True, False, True])), letter_bits(0b101)
    (10, 5)
    """
    if isinstance(letters, (int, np.integer)):
        return int(letters)
    return int.from_bytes(np.packbits(np.asarray(letters, dtype=bool), bitorder="little").tobytes(), "little")


def edges_from_letter_sets(groups: Mapping[tuple[int, int], NDArray[np.bool_] | int], k: int) -> tuple[Edge, ...]:
    """The edges of one state from ``(destination, marks) -> letter set`` (a boolean mask over
    the ``2^k`` codes or an int bitset): one edge per non-empty set, in the order given, its
    guard the disjoint cubes of :func:`bits_cubes`.

    >>> edges_from_letter_sets({(0, 2): 0b10, (1, 0): np.array([True, False]), (2, 0): 0}, 1)
    (Edge(guard=((1, 0),), dst=0, marks=2), Edge(guard=((0, 1),), dst=1, marks=0))
    """
    out = []
    for (dst, marks), letters in groups.items():
        b = letter_bits(letters)
        if b:
            out.append(Edge(bits_cubes(b, k), int(dst), int(marks)))
    return tuple(out)


def table_edges(dst_row: Sequence[int], marks_row: Sequence[int], k: int) -> tuple[Edge, ...]:
    """Edges of one state from its successor and marks over all ``2^k`` letter codes (one edge
    per (successor, marks), guards as disjoint cubes)."""
    groups: dict[tuple[int, int], int] = {}
    for code, key in enumerate(zip(dst_row, marks_row)):
        groups[key] = groups.get(key, 0) | (1 << code)
    return edges_from_letter_sets(groups, k)
