"""Accepting end components for transition-based Rabin and Streett conditions.

The marks of every entry are a bitmask (bit 2i: the entry is in C_i, bit 2i+1: in B_i). A run
satisfies the **Rabin** condition iff for some i it takes C_i entries finitely often and B_i
entries infinitely often; it satisfies the complementary **Streett** condition iff for every i
it takes B_i entries finitely often or C_i entries infinitely often.

In an MDP the maximal probability of an omega-regular condition equals the maximal probability
of reaching the union of the end components that can satisfy it (every choice of an EC taken
infinitely often takes each of its entries infinitely often almost surely), so these functions
return that union (the *target*) plus, for every target state, a choice that keeps the play
inside its EC and satisfies the condition there almost surely.

- Rabin pair (C, B): the MECs of the MDP without the choices that have a C entry, that contain
  a choice with a B entry (the acceptance sits on transitions, so B is tested on the EC's
  choices, not on its states). Pure memoryless in-EC strategy: the attractor to a B choice.
- Streett (all pairs): iterated refinement: a MEC that has a B_i choice but no C_i choice loses
  its B_i choices and is decomposed again (Chatterjee, de Alfaro, Henzinger). With one pair the
  Streett condition Inf(C) | Fin(B) is the Rabin condition with the pairs (∅, C) and (B, true),
  which is how it is solved then (so the in-EC strategy is pure memoryless and optimal); with
  several pairs Streett needs memory in general and the returned pure choice is only a
  heuristic (``memoryless_optimal`` is False).

References
----------
de Alfaro, *Formal Verification of Probabilistic Systems*, PhD thesis 1997 (accepting end
components); Baier and Katoen, *Principles of Model Checking*, 2008, Thm. 10.127 (Rabin
acceptance in MDPs); Chatterjee, de Alfaro, Henzinger, "The complexity of stochastic Rabin and
Streett games", ICALP 2005 (Streett refinement, memory).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from numba import njit

from secplan.verify.mdp._sparse import (
    Arrays,
    any_per_state,
    arrays,
    backward_reach,
    choice_toward,
    marked_choices,
    per_choice,
    to_local,
)
from secplan.verify.mdp.end_components import maximal_end_components
from secplan.verify.status import Result, Status

__all__ = ["TargetRegion", "accepting_end_components", "rabin_targets", "streett_targets"]

RabinPair = tuple[int, "int | None"]
"""(fin mask, inf mask) over entry marks; inf ``None`` means every entry (Inf(true))."""


@dataclass(frozen=True, eq=False)
class TargetRegion(Result):
    """The union of the accepting end components and a strategy inside them.

    Attributes
    ----------
    status : Status
        OK.
    states : bool (N,)
        States in some accepting EC.
    strategy : int64 (N,)
        Local choice index of an in-EC strategy at target states (-1 elsewhere).
    pair : int64 (N,)
        The pair whose EC a target state was assigned to (-1 elsewhere, and for Streett with
        several pairs).
    memoryless_optimal : bool
        Whether following ``strategy`` satisfies the condition almost surely from every target
        state (always for Rabin; for Streett with one pair).
    """

    states: NDArray[np.bool_]
    strategy: NDArray[np.int64]
    pair: NDArray[np.int64]
    memoryless_optimal: bool


def _attractor_rows(a: Arrays, ec_choices: NDArray[np.bool_], goal_choices: NDArray[np.bool_], within: NDArray[np.bool_]):
    """Rows at ``within`` states: a goal choice where the state has one, else an EC choice one
    step closer (in the graph of ``ec_choices``) to a state with a goal choice."""
    goal_states = any_per_state(a, goal_choices) & within
    _, toward = backward_reach(a, goal_states, ec_choices, sources=within)
    rows = choice_toward(a, ec_choices, toward)
    del toward
    # goal states take their first goal choice, states that cannot reach a goal (ECs without
    # one) their first EC choice
    _finish_rows(a.row_start, rows, goal_states, goal_choices, ec_choices, within)
    return rows


@njit(cache=True)
def _in_labels(labels, keep):
    """(N,) whether each state lies in a component ``k`` with ``keep[k]`` (label -1: none)."""
    out = np.zeros(labels.shape[0], dtype=np.bool_)
    for s in range(labels.shape[0]):
        if labels[s] >= 0:
            out[s] = keep[labels[s]]
    return out


@njit(cache=True)
def _finish_rows(rs, rows, goal_states, goal_choices, ec_choices, within):
    for s in range(rows.shape[0]):
        if not within[s]:
            rows[s] = -1
            continue
        if goal_states[s]:
            rows[s] = -1
            for c in range(rs[s], rs[s + 1]):
                if goal_choices[c]:
                    rows[s] = c
                    break
        if rows[s] < 0:
            for c in range(rs[s], rs[s + 1]):
                if ec_choices[c]:
                    rows[s] = c
                    break


def accepting_end_components(
    model: Any,
    marks: NDArray[np.integer],
    pairs: Sequence[RabinPair],
    allowed: NDArray[np.bool_] | None = None,
) -> TargetRegion:
    """Union of the end components accepting the Rabin condition given by ``pairs``.

    Parameters
    ----------
    model : sparse MDP (``row_start``, ``entry_start``, ``successor``, ``probability``)
    marks : int64 (E,)
        Marks of every entry.
    pairs : sequence of (fin, inf)
        Bitmasks over ``marks``: a run is accepted iff for some pair it takes entries with a
        ``fin`` bit finitely often and entries with an ``inf`` bit infinitely often
        (``inf=None``: any entry).
    allowed : bool (R,), optional

    Examples
    --------
    A state with a marked self-loop (B_0) and one with an unmarked one:

    >>> from secplan.verify.mdp import SparseMDP
    >>> m = SparseMDP.from_rows([[[(0, 1.0, 2)], [(1, 1.0)]], [[(1, 1.0)]]])
    >>> t = accepting_end_components(m, m.marks, [(1, 2)])
    >>> t.states.tolist(), t.strategy.tolist()
    ([True, False], [0, -1])
    """
    t0 = time.perf_counter()
    a = arrays(model, allowed)
    mk = _marks(a, marks)
    N = a.num_states
    target = np.zeros(N, dtype=bool)
    rows = np.full(N, -1, dtype=np.int64)
    pair_of = np.full(N, -1, dtype=np.int64)
    # every EC that avoids some choices lies inside a MEC of all allowed choices and uses only
    # that MEC's choices: decompose once, then refine inside it per pair
    base = maximal_end_components(a, a.allowed)
    for i, (fin, inf) in enumerate(pairs):
        if base.count == 0:
            break
        if fin:
            bad = marked_choices(a, mk, int(fin))
            mec = maximal_end_components(a, base.choices & ~bad, states=base.in_ec)
            del bad
        else:
            mec = base
        if mec.count == 0:
            continue
        good_c = mec.choices & marked_choices(a, mk, None if inf is None else int(inf))
        acc = np.zeros(mec.count, dtype=bool)
        acc[mec.labels[any_per_state(a, good_c)]] = True
        acc_s = _in_labels(mec.labels, acc)
        new = acc_s & ~target
        if not new.any():
            continue
        # attractor over the whole accepting MECs: a path through an earlier target state is fine,
        # that state keeps its own (accepting) strategy
        r = _attractor_rows(a, mec.choices, good_c, acc_s)
        np.copyto(rows, r, where=new)
        del r
        pair_of[new] = i
        target |= new
    return TargetRegion(Status.OK, target, to_local(a, rows), pair_of, True, seconds=time.perf_counter() - t0)


def _marks(a: Arrays, marks: NDArray[np.integer]) -> NDArray[np.integer]:
    """``marks`` as an integer array (its own type, not copied) with one entry per entry."""
    mk = np.asarray(marks)
    if mk.dtype.kind not in "iu":
        mk = mk.astype(np.int64)
    if mk.shape != a.successor.shape:
        raise ValueError(f"marks must have one entry per MDP entry ({a.successor.size}), got shape {mk.shape}")
    return mk


def rabin_targets(
    model: Any, marks: NDArray[np.integer], num_pairs: int, allowed: NDArray[np.bool_] | None = None
) -> TargetRegion:
    """Accepting ECs of the transition-based Rabin condition with ``num_pairs`` pairs
    (C_i = bit 2i, B_i = bit 2i+1 of ``marks``).

    Examples
    --------
    >>> from secplan.verify.mdp import SparseMDP
    >>> m = SparseMDP.from_rows([[[(0, 0.5, 2), (1, 0.5)]], [[(0, 1.0, 1)]]])  # B_0, then C_0
    >>> rabin_targets(m, m.marks, 1).states.tolist()
    [False, False]
    """
    return accepting_end_components(model, marks, [(1 << (2 * i), 1 << (2 * i + 1)) for i in range(num_pairs)], allowed)


def streett_targets(
    model: Any, marks: NDArray[np.integer], num_pairs: int, allowed: NDArray[np.bool_] | None = None
) -> TargetRegion:
    """Good ECs of the Streett condition that complements the Rabin condition with
    ``num_pairs`` pairs: for every i, Inf(C_i) or Fin(B_i).

    Examples
    --------
    >>> from secplan.verify.mdp import SparseMDP
    >>> m = SparseMDP.from_rows([[[(0, 0.5, 2), (1, 0.5)]], [[(0, 1.0, 1)]]])  # B_0, then C_0
    >>> streett_targets(m, m.marks, 1).states.tolist()
    [True, True]
    """
    if num_pairs == 0:  # the empty Rabin condition is false, its complement true: every EC
        return accepting_end_components(model, marks, [(0, None)], allowed)
    if num_pairs == 1:  # Inf(C) | Fin(B) = Rabin {(∅, C), (B, true)}
        return accepting_end_components(model, marks, [(0, 1), (2, None)], allowed)
    t0 = time.perf_counter()
    a = arrays(model, allowed)
    mk = _marks(a, marks)
    N = a.num_states
    has_c = np.stack([marked_choices(a, mk, 1 << (2 * i)) for i in range(num_pairs)], axis=1)
    has_b = np.stack([marked_choices(a, mk, 1 << (2 * i + 1)) for i in range(num_pairs)], axis=1)
    target = np.zeros(N, dtype=bool)
    rows = np.full(N, -1, dtype=np.int64)
    cand = a.allowed.copy()
    while cand.any():
        mec = maximal_end_components(a, cand)
        if mec.count == 0:
            break
        lab_c = mec.labels[a.choice_state]  # (R,)
        ok_c = None
        in_c = mec.choices
        C = np.zeros((mec.count, num_pairs), dtype=bool)
        B = np.zeros((mec.count, num_pairs), dtype=bool)
        for i in range(num_pairs):
            C[lab_c[in_c & has_c[:, i]], i] = True
            B[lab_c[in_c & has_b[:, i]], i] = True
        failing = B & ~C  # (K, k)
        ok = ~failing.any(axis=1)
        ok_s = _in_labels(mec.labels, ok)
        if ok_s.any():
            need = np.zeros(a.num_choices, dtype=bool)
            for i in range(num_pairs):
                need |= in_c & has_c[:, i] & B[np.maximum(lab_c, 0), i]
            ok_c = per_choice(a, ok_s)
            r = _attractor_rows(a, in_c & ok_c, need & ok_c, ok_s)
            np.copyto(rows, r, where=ok_s)
            target |= ok_s
        # failing MECs lose the B_i choices of their failing pairs and are decomposed again
        drop = np.zeros(a.num_choices, dtype=bool)
        for i in range(num_pairs):
            drop |= has_b[:, i] & failing[np.maximum(lab_c, 0), i]
        cand = in_c & ~(per_choice(a, ok_s) if ok_c is None else ok_c) & ~drop
    return TargetRegion(Status.OK, target, to_local(a, rows), np.full(N, -1, dtype=np.int64), False,
                        seconds=time.perf_counter() - t0)
