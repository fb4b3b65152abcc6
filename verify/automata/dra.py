"""Deterministic Rabin automata with transition-based acceptance (docs/semantics.md §4).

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

from secplan.verify.automata.cubes import (
    MAX_ENUM_AP,
    AutomatonError,
    Cube,
    Edge,
    bits_cubes,
    edges_from_letter_sets,
    guard_mask,
    mask_cubes,
    table_edges,
)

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
    "StateBasedDRA",
    "bits_cubes",
    "table_edges",
]

def fin_bit(pair: int) -> int:
    """Mark bit of C_pair (the Fin set)."""
    return 1 << (2 * pair)


def inf_bit(pair: int) -> int:
    """Mark bit of B_pair (the Inf set)."""
    return 1 << (2 * pair + 1)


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
        only for at most 16 propositions). Determinism is :meth:`code_table`'s check."""
        k = len(self.ap)
        if k > 16:
            raise AutomatonError(f"check() enumerates 2^{k} letters; too many propositions")
        missing = np.argwhere(self.code_table()[0] < 0)
        if missing.size:
            q, code = (int(x) for x in missing[0])
            raise AutomatonError(f"state {q} has no edge for letter {self.letter_of_code(code)}: not complete")

    def letter_of_code(self, code: int) -> frozenset[str]:
        return frozenset(a for i, a in enumerate(self.ap) if code >> i & 1)

    def code_table(self) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """Successor and marks over all ``2^k`` letter codes: arrays of shape ``(Q, 2^k)``; a
        missing edge gives successor -1. Raises :class:`AutomatonError` for overlapping guards
        (the one determinism check: :meth:`check` and :meth:`is_complete` use it)."""
        k = len(self.ap)
        dst = np.full((self.num_states, 1 << k), -1, dtype=np.int64)
        marks = np.zeros((self.num_states, 1 << k), dtype=np.int64)
        for q, es in enumerate(self.edges):
            for e in es:
                m = guard_mask(e.guard, k)
                if (dst[q, m] >= 0).any():
                    code = int(np.flatnonzero(m & (dst[q] >= 0))[0])
                    raise AutomatonError(
                        f"state {q} has several edges for letter {set(self.letter_of_code(code))}: not deterministic"
                    )
                dst[q, m] = e.dst
                marks[q, m] = e.marks
        return dst, marks

    def is_complete(self) -> bool:
        """Whether every state has an edge for every letter."""
        return bool((self.code_table()[0] >= 0).all())

    def complete(self) -> DRA:
        """This automaton with missing edges sent to a new rejecting sink (its self-loop is in
        every C_i); ``self`` when already complete.

        Examples
        --------
        >>> a = DRA(ap=("p",), initial=0, num_pairs=1, edges=((Edge(((1, 0),), 0, inf_bit(0)),),))
        >>> b = a.complete()
        >>> b.num_states, b.step(0, set()), b.step(1, {"p"})
        (2, (1, 0), (1, 1))
        """
        k = len(self.ap)
        dst, _ = self.code_table()
        if (dst >= 0).all():
            return self
        sink = self.num_states
        states = []
        for q, es in enumerate(self.edges):
            states.append(tuple(es) + edges_from_letter_sets({(sink, 0): dst[q] < 0}, k))
        all_fin = sum(fin_bit(i) for i in range(self.num_pairs))
        states.append((Edge(((0, 0),), sink, all_fin),))
        return DRA(ap=self.ap, initial=self.initial, num_pairs=self.num_pairs, edges=tuple(states), name=self.name)

    def accepting_marks(self, marks: int) -> bool:
        """Rabin condition on the set of marks seen infinitely often (a bitmask).

        >>> a = DRA(ap=(), initial=0, num_pairs=2, edges=((Edge(((0, 0),), 0, 0),),))
        >>> a.accepting_marks(inf_bit(1)), a.accepting_marks(inf_bit(0) | fin_bit(0))
        (True, False)
        """
        return any(marks >> (2 * i + 1) & 1 and not marks >> (2 * i) & 1 for i in range(self.num_pairs))

    def accepts_lasso(self, prefix: Sequence[Iterable[str]], cycle: Sequence[Iterable[str]]) -> bool:
        """Whether the run on the lasso word ``prefix · cycle^ω`` is accepting.

        The prefix is read, then the cycle repeatedly until the state at the start of the cycle
        repeats; the marks of the repeated part are the marks seen infinitely often.

        Examples
        --------
        >>> a = DRA(ap=("p",), initial=0, num_pairs=1,
        ...         edges=((Edge(((1, 0),), 0, inf_bit(0)), Edge(((0, 1),), 0, 0)),))
        >>> a.accepts_lasso([set()], [{"p"}, set()]), a.accepts_lasso([{"p"}], [set()])
        (True, False)
        """
        if len(cycle) == 0:
            raise ValueError("a lasso word needs a non-empty cycle")
        q = self.initial
        for letter in prefix:
            q, _ = self.step(q, letter)
        codes = [self.code(l) for l in cycle]
        seen: dict[int, int] = {}
        marks_per_round: list[int] = []
        while q not in seen:
            seen[q] = len(marks_per_round)
            m = 0
            for c in codes:
                q, mk = self.step_code(q, c)
                m |= mk
            marks_per_round.append(m)
        inf = 0
        for m in marks_per_round[seen[q]:]:
            inf |= m
        return self.accepting_marks(inf)

    def state_based(self) -> StateBasedDRA:
        """A state-based view: states are pairs (q, marks of the edge that entered q), each
        carrying its marks; the edges of the returned automaton carry their source's marks.

        Examples
        --------
        >>> a = DRA(ap=("p",), initial=0, num_pairs=1,
        ...         edges=((Edge(((1, 0),), 0, inf_bit(0)), Edge(((0, 1),), 0, 0)),))
        >>> v = a.state_based()
        >>> v.origin.tolist(), v.marks.tolist()
        ([0, 0], [0, 2])
        """
        k = len(self.ap)
        dst, marks = self.code_table()
        if (dst < 0).any():
            raise AutomatonError("state_based() needs a complete automaton; call complete() first")
        index: dict[tuple[int, int], int] = {(self.initial, 0): 0}
        order = [(self.initial, 0)]
        rows: list[list[int]] = []
        i = 0
        while i < len(order):
            q, _ = order[i]
            succ = []
            for d, m in zip(dst[q].tolist(), marks[q].tolist()):
                key = (d, m)
                if key not in index:
                    index[key] = len(order)
                    order.append(key)
                succ.append(index[key])
            rows.append(succ)
            i += 1
        states = []
        for n, (q, m) in enumerate(order):
            groups: dict[tuple[int, int], int] = {}
            for code, t in enumerate(rows[n]):
                groups[t, m] = groups.get((t, m), 0) | (1 << code)
            states.append(edges_from_letter_sets(groups, k))
        view = DRA(ap=self.ap, initial=0, num_pairs=self.num_pairs, edges=tuple(states), name=self.name)
        return StateBasedDRA(
            dra=view,
            origin=np.array([q for q, _ in order], dtype=np.int64),
            marks=np.array([m for _, m in order], dtype=np.int64),
        )

    @staticmethod
    def from_table(
        ap: Sequence[str],
        dst: NDArray[np.int64],
        marks: NDArray[np.int64],
        initial: int,
        num_pairs: int,
        name: str = "",
    ) -> DRA:
        """Build a DRA from successor and marks tables of shape ``(Q, 2^k)`` over letter codes.

        >>> a = DRA.from_table(("p",), np.array([[0, 0]]), np.array([[0, 2]]), 0, 1)
        >>> a.step(0, {"p"}), a.num_states
        ((0, 2), 1)
        """
        ap = tuple(ap)
        k = len(ap)
        dst = np.asarray(dst, dtype=np.int64)
        marks = np.asarray(marks, dtype=np.int64)
        if k <= 4:
            d, m = dst.tolist(), marks.tolist()
            edges = tuple(table_edges(d[q], m[q], k) for q in range(len(d)))
        else:  # group letters with numpy, one bitset per (successor, marks)
            stride = int(marks.max(initial=0)) + 1
            keys = dst * stride + marks
            states = []
            for q in range(dst.shape[0]):
                uniq, inv = np.unique(keys[q], return_inverse=True)
                states.append(edges_from_letter_sets(
                    {(key // stride, key % stride): inv == g for g, key in enumerate(uniq.tolist())}, k))
            edges = tuple(states)
        return DRA(ap=ap, initial=int(initial), num_pairs=num_pairs, edges=edges, name=name)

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


@dataclass(frozen=True, eq=False)
class StateBasedDRA:
    """A state-based view of a DRA (:meth:`DRA.state_based`).

    Attributes
    ----------
    dra : DRA
        The view as a transition-based DRA whose edges carry the marks of their source state.
    origin : int64 (n,)
        The original automaton state of each view state.
    marks : int64 (n,)
        The acceptance marks of each view state (state-based acceptance).
    """

    dra: DRA
    origin: NDArray[np.int64]
    marks: NDArray[np.int64]
