"""The paper's qualitative claims, computed from strategies and values rather than asserted.

Each check returns a :class:`Claim`: the claim in words, the strategy it is about, whether it
holds (``None``: "not judged", when there is no evidence to judge it on, e.g. no attacked cell;
never counted as holding) and the numbers behind the verdict. The thresholds
that turn numbers into a verdict are module constants and are stated in every claim's detail.

The claims (Bozkurt, Wang, Pajic, ICRA 2021, Section V):

1. Surveillance: the controller takes a long path from b to c instead of the short one through
   (3, 3) (:func:`check_long_path`, on :func:`secplan.reports.plots.modes.intended_path`).
2. Surveillance: the attacker does not act on most of the first cells of that path
   (:func:`check_attacker_quiet`).
3. Sequence: values in the right part of the grid are lower than in the left part
   (:func:`check_right_lower`).
4. Sequence, high-alert mode: the attacker acts in only a few cells, next to the danger zone or
   where the controller is about to win (:func:`check_high_alert`).

References
----------
Bozkurt, Wang, Pajic, "Secure Planning Against Stealthy Attacks via Model-Free Reinforcement
Learning", ICRA 2021, Section V, Figs. 1-2.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from secplan.models.game import Owner
from secplan.models.grid import ACTIONS, GridLayout, GridWorld, expected_cell
from secplan.verify.evaluation import CERTIFICATE_TOL
from secplan.reports.plots.modes import IntendedPath, attack_effect, row_values

__all__ = [
    "Claim",
    "attacker_acts_along",
    "check_long_path",
    "check_attacker_quiet",
    "check_right_lower",
    "check_high_alert",
    "FIRST_CELLS_FRACTION",
    "FEW_CELLS_FRACTION",
    "NEAR_FRACTION",
    "RIGHT_LOWER_MARGIN",
    "LongRun",
    "long_run",
]

Cell = tuple[int, int]

FIRST_CELLS_FRACTION = 0.5
"""'The first cells of the path': the first half of its cells (the target excluded), at least one."""
FEW_CELLS_FRACTION = 0.2
"""'Only a few cells': at most this fraction of the cells that exist in the mode."""
RIGHT_LOWER_MARGIN = 0.01
"""'Lower': the right part's mean value is below the left part's by more than this."""
NEAR_FRACTION = 0.75
"""'Next to the danger zone or where the controller is about to win': at least this fraction of
the attacked cells lie within Manhattan distance 1 of a danger cell, or the controller's intended
move from them enters the goal, or they are within distance 1 of the goal."""


@dataclass(frozen=True)
class Claim:
    """One claim of the paper judged on one strategy."""

    key: str
    statement: str
    strategy: str
    holds: bool | None
    detail: str
    numbers: dict[str, Any] = field(default_factory=dict)

    def verdict(self) -> str:
        return {True: "holds", False: "does not hold", None: "not judged"}[self.holds]

    def unjudged(self, why: str) -> "Claim":
        """This claim as "not judged", with ``why`` in front of its detail."""
        return Claim(self.key, self.statement, self.strategy, None, f"not judged: {why} ({self.detail})",
                     dict(self.numbers, not_judged=why))


def _fmt_cells(cells) -> str:
    return " -> ".join(f"({r},{c})" for r, c in cells)


def attacker_acts_along(product, layout: GridLayout, path: IntendedPath, attacker: NDArray[np.int64],
                        values: NDArray[np.float64] | None = None, tol: float = CERTIFICATE_TOL) -> list[bool]:
    """For every move of ``path``, whether the attacker's strategy deviates from the
    controller's intended action there (attacker state (cell, action) in the cell's mode).

    With ``values`` (e.g. the exact game values) a deviation counts only if it lowers the value
    by more than ``tol`` (an optimal attacker's choice among equally good actions is arbitrary).
    A missing attacker product state counts as no attack.
    """
    rv = row_values(product, values) if values is not None else None
    acts = []
    for x, q, a in zip(path.cells, path.modes, path.actions):
        s = int(layout.attacker_state(x, a))
        n = int(product.index.table[s, q])
        b = int(attacker[n]) if n >= 0 else -1
        act = b >= 0 and b != a
        if act and rv is not None:
            act = attack_effect(product, n, a, b, rv) > tol
        acts.append(bool(act))
    return acts


def check_long_path(path: IntendedPath, short_via: Cell, shortest_moves: int, strategy: str,
                    start_name: str = "b", target_name: str = "c") -> Claim:
    """Claim 1: the path from b to c reaches c, avoids ``short_via`` and is longer than the
    shortest route (``shortest_moves`` moves).

    Examples
    --------
    >>> p = IntendedPath(((2, 3), (2, 4), (3, 4), (4, 4), (4, 3)), (0,) * 5, (2, 1, 1, 3), "reached")
    >>> c = check_long_path(p, (3, 3), 2, "exact optimal")
    >>> c.holds, c.numbers["moves"], c.numbers["through_short_cell"]
    (True, 4, False)
    """
    moves = len(path.cells) - 1
    via = tuple(short_via) in path.cells
    holds = bool(path.reached and not via and moves > shortest_moves)
    if not path.reached:
        why = f"the intended path does not reach {target_name} (it ends in a {path.status} after {moves} moves)"
    elif via:
        why = f"the path goes through {tuple(short_via)} ({moves} moves)"
    else:
        why = f"the path avoids {tuple(short_via)} and takes {moves} moves (shortest: {shortest_moves})"
    detail = f"{why}: {_fmt_cells(path.cells)}."
    statement = (f"The controller takes a long path from {start_name} to {target_name} instead of the short one "
                 f"through {tuple(short_via)}.")
    return Claim("long-path", statement, strategy, holds, detail,
                 {"moves": moves, "shortest_moves": shortest_moves, "reached": path.reached,
                  "status": path.status, "through_short_cell": via, "cells": [list(c) for c in path.cells],
                  "modes": list(path.modes)})


def check_attacker_quiet(path: IntendedPath, acts: list[bool], strategy: str,
                         deviations: list[bool] | None = None) -> Claim:
    """Claim 2: on the first cells of the path (see :data:`FIRST_CELLS_FRACTION`) the attacker
    acts on fewer than half.

    Examples
    --------
    >>> p = IntendedPath(((0, 0), (0, 1), (0, 2), (0, 3), (0, 4)), (0,) * 5, (2, 2, 2, 2), "reached")
    >>> c = check_attacker_quiet(p, [False, False, True, True], "learned")
    >>> c.holds, c.numbers["first_cells"], c.numbers["attacked_first"]
    (True, 2, 0)
    """
    moves = len(acts)
    statement = "The attacker does not act on most of the first cells of the controller's path from b to c."
    if moves == 0:
        return Claim("attacker-quiet", statement, strategy, None, "the path has no moves.", {"moves": 0})
    k = max(1, int(np.ceil(FIRST_CELLS_FRACTION * moves)))
    first = acts[:k]
    n_att = int(sum(first))
    holds = bool(n_att < k / 2)
    attacked = [list(path.cells[i]) for i, a in enumerate(acts) if a]
    detail = (f"the attacker acts on {n_att} of the first {k} path cells ({FIRST_CELLS_FRACTION:.0%} of the "
              f"{moves} cells before the target) and on {int(sum(acts))} of all {moves}; attacked cells: "
              f"{_fmt_cells(attacked) if attacked else 'none'}.")
    if deviations is not None and sum(deviations) != sum(acts):
        detail += (f" (Its strategy also deviates on {int(sum(deviations)) - int(sum(acts))} path cells where the "
                   "deviation does not change the game value; those are not counted as acting.)")
    return Claim("attacker-quiet", statement, strategy, holds, detail,
                 {"moves": moves, "first_cells": k, "attacked_first": n_att, "attacked_total": int(sum(acts)),
                  "attacked_cells": attacked})


def check_right_lower(values: NDArray[np.float64], strategy: str, mode: str) -> Claim:
    """Claim 3: the mean value over the right part of the grid (columns right of the middle) is
    lower than over the left part (columns left of the middle; the middle column of an odd width
    belongs to neither) by more than :data:`RIGHT_LOWER_MARGIN`; ``None`` when every value is
    below the margin (nothing to compare).

    Examples
    --------
    >>> v = np.array([[0.9, 0.5, 0.2], [0.8, 0.5, 0.4]])
    >>> c = check_right_lower(v, "exact", "initial")
    >>> c.holds, round(c.numbers["left_mean"], 3), round(c.numbers["right_mean"], 3)
    (True, 0.85, 0.3)
    """
    v = np.asarray(values, dtype=float)
    cols = v.shape[1]
    left, right = v[:, : cols // 2], v[:, (cols + 1) // 2 :]
    lm = float(np.nanmean(left)) if np.any(np.isfinite(left)) else float("nan")
    rm = float(np.nanmean(right)) if np.any(np.isfinite(right)) else float("nan")
    per_row = [bool(np.nanmean(right[r]) < np.nanmean(left[r]) - RIGHT_LOWER_MARGIN) for r in range(v.shape[0])
               if np.any(np.isfinite(left[r])) and np.any(np.isfinite(right[r]))]
    statement = "In the sequence task the values in the right part of the grid are lower than in the left part."
    if not (np.isfinite(lm) and np.isfinite(rm)):
        return Claim("right-lower", statement, f"{strategy}, mode {mode}", None, "no values in one of the parts.", {})
    holds: bool | None = bool(rm < lm - RIGHT_LOWER_MARGIN)
    detail = (f"mean value over columns 0..{cols // 2 - 1}: {lm:.4f}; over columns {(cols + 1) // 2}..{cols - 1}: "
              f"{rm:.4f} ('lower' means by more than {RIGHT_LOWER_MARGIN}); the right part is lower in "
              f"{sum(per_row)} of {len(per_row)} rows.")
    if float(np.nanmax(v)) < RIGHT_LOWER_MARGIN:
        holds = None
        detail = f"every value is below {RIGHT_LOWER_MARGIN} (largest {float(np.nanmax(v)):.2g}): nothing to compare."
    return Claim("right-lower", statement, f"{strategy}, mode {mode}", holds, detail,
                 {"left_mean": lm, "right_mean": rm, "rows_right_lower": int(sum(per_row)), "rows": len(per_row)})


def _manhattan(a: Cell, cells) -> int:
    return min((abs(a[0] - b[0]) + abs(a[1] - b[1]) for b in cells), default=10**9)


def check_high_alert(world: GridWorld, controller: NDArray[np.int64], attacker: NDArray[np.int64],
                     danger, goal, strategy: str, mode: str, effect: NDArray[np.float64] | None = None,
                     tol: float = CERTIFICATE_TOL) -> Claim:
    """Claim 4: in high-alert mode the attacker deviates in at most :data:`FEW_CELLS_FRACTION`
    of the cells, and at least :data:`NEAR_FRACTION` of those are next to the danger zone or
    where the controller is about to win (see :data:`NEAR_FRACTION`).

    ``controller`` and ``attacker`` are the mode's grid arrays (``secplan.reports.plots.modes``). With
    ``effect`` (``secplan.reports.plots.modes.grid_attack_effect``) a deviation counts only where it
    lowers the value by more than ``tol``.

    Examples
    --------
    >>> w = GridWorld((1, 4), labels={(0, 0): {"a"}, (0, 3): {"e"}})
    >>> ctrl = np.array([[2, 2, 2, 2]]); att = np.array([[2, 3, 2, 2]])
    >>> c = check_high_alert(w, ctrl, att, [(0, 0)], [(0, 3)], "exact", "high alert")
    >>> c.numbers["attacked"], c.numbers["near"], c.holds     # 1 of 4 cells > 20 %: not "few"
    (1, 1, False)
    """
    ctrl, att = np.asarray(controller), np.asarray(attacker)
    exists = ctrl >= 0
    deviating = exists & (att >= 0) & (att != ctrl)
    acting = deviating & (np.nan_to_num(np.asarray(effect), nan=0.0) > tol) if effect is not None else deviating
    idle = int(deviating.sum() - acting.sum())
    cells = [(int(r), int(c)) for r, c in zip(*np.nonzero(acting))]
    danger, goal = [tuple(d) for d in danger], [tuple(g) for g in goal]
    near = []
    for x in cells:
        nxt = expected_cell(world, x, ACTIONS[int(ctrl[x])])
        near.append(_manhattan(x, danger) <= 1 or nxt in goal or _manhattan(x, goal) <= 1)
    n_exist = int(exists.sum())
    frac = len(cells) / n_exist if n_exist else float("nan")
    few = bool(n_exist > 0 and frac <= FEW_CELLS_FRACTION)
    near_frac = (sum(near) / len(cells)) if cells else 1.0
    holds: bool | None = bool(few and near_frac >= NEAR_FRACTION)
    statement = ("In high-alert mode the attacker acts in only a few cells, next to the danger zone or where the "
                 "controller is about to win.")
    if not cells:  # 0 of 0 attacked cells next to anything: no evidence either way
        holds = None
    detail = (f"the attacker deviates in {len(cells)} of {n_exist} cells ({frac:.1%}; 'few' means at most "
              f"{FEW_CELLS_FRACTION:.0%}); {sum(near)} of them are within one cell of the danger zone or of the goal "
              f"(needed: {NEAR_FRACTION:.0%}); attacked cells: {_fmt_cells(cells) if cells else 'none'}.")
    if idle:
        detail += (f" (Its strategy also deviates in {idle} cells where the deviation does not change the game "
                   "value; those are not counted.)")
    if holds is None:
        detail = "not judged: the attacker acts in no cell of this mode, so there is nothing to judge; " + detail
    return Claim("high-alert", statement, f"{strategy}, mode {mode}", holds, detail,
                 {"attacked": len(cells), "cells": n_exist, "fraction": frac, "near": int(sum(near)),
                  "attacked_cells": [list(c) for c in cells], "indifferent_deviations": idle})


# -- why a value is 0 or 1: the long run under fixed strategies ------------------------------------
@dataclass(frozen=True, eq=False)
class LongRun:
    """The long-run behaviour of the Markov chain that two fixed strategies leave, from one start.

    Attributes
    ----------
    occupancy : float (N,) long-run fraction of time in every product state (Cesaro limit)
    bottom : tuple of int arrays, the bottom SCCs reached (product states)
    absorption : float (k,) probability of ending in each bottom SCC
    accepting : bool (k,) whether the Rabin condition holds inside each bottom SCC (some pair
        with a B entry and no C entry among the SCC's entries)
    """

    occupancy: NDArray[np.float64]
    bottom: tuple[NDArray[np.int64], ...]
    absorption: NDArray[np.float64]
    accepting: NDArray[np.bool_]

    @property
    def win_probability(self) -> float:
        """Pr(phi) under the two strategies: the mass of the accepting bottom SCCs."""
        return float(self.absorption[self.accepting].sum())


def long_run(product, controller: NDArray[np.int64], attacker: NDArray[np.int64], start: int) -> LongRun:
    """Bottom SCCs, absorption probabilities and the long-run occupancy of the chain left by
    ``controller`` and ``attacker`` on ``product`` from product state ``start``.

    In a finite Markov chain a run ends in a bottom SCC almost surely and visits every entry of
    it infinitely often, so the Rabin condition holds on the run iff it holds on the bottom
    SCC's entries; the occupancy is sum_k Pr(B_k) pi_k with pi_k the stationary distribution of
    B_k (Baier and Katoen, Principles of Model Checking, Thm. 10.27 and Sect. 10.3).

    Examples
    --------
    A fair coin between a B loop and a plain loop:

    >>> from secplan.models.game import GameBuilder, Owner
    >>> from secplan.verify.automata.dra import DRA, inf_bit
    >>> from secplan.verify.problem.product import build_product
    >>> b = GameBuilder(ap=["p"]); s, w, l = (b.add_state(Owner.NATURE) for _ in range(3))
    >>> b.add_choice(s, "coin", {w: 0.5, l: 0.5}, letter=())
    >>> b.add_choice(w, "w", {w: 1.0}, letter={"p"}); b.add_choice(l, "l", {l: 1.0}, letter=())
    >>> gfp = DRA.from_function(("p",), 1, 0, 1, lambda q, x: (0, inf_bit(0) if "p" in x else 0))
    >>> P = build_product(b.build(), gfp)
    >>> none = np.full(P.num_states, -1)
    >>> lr = long_run(P, none, none, int(P.initial[0]))
    >>> sorted(lr.absorption.tolist()), lr.win_probability, float(lr.occupancy[int(P.initial[0])])
    ([0.5, 0.5], 0.5, 0.0)
    """
    from scipy.sparse import csr_matrix, identity
    from scipy.sparse.csgraph import breadth_first_order, connected_components
    from scipy.sparse.linalg import splu

    N = product.num_states
    owner = np.asarray(product.owner)
    choice = np.where(owner == Owner.CONTROLLER, controller, np.where(owner == Owner.ATTACKER, attacker, 0))
    if np.any(choice < 0):
        bad = int(np.flatnonzero(choice < 0)[0])
        raise ValueError(f"product state {bad}: the strategy has no choice there")
    rows = np.asarray(product.row_start)[:-1] + choice
    es = np.asarray(product.entry_start)
    counts = es[rows + 1] - es[rows]
    src = np.repeat(np.arange(N), counts)
    ent = np.repeat(es[rows] - np.concatenate([[0], np.cumsum(counts)[:-1]]), counts) + np.arange(int(counts.sum()))
    dst = np.asarray(product.successor)[ent]
    prob = np.asarray(product.probability)[ent]
    marks = np.asarray(product.marks)[ent]
    pos = prob > 0
    src, dst, prob, marks = src[pos], dst[pos], prob[pos], marks[pos]
    T = csr_matrix((prob, (src, dst)), shape=(N, N))
    reach = np.zeros(N, dtype=bool)
    reach[breadth_first_order(T, start, directed=True, return_predecessors=False)] = True
    ncomp, lab = connected_components(T, directed=True, connection="strong")
    leaves = np.zeros(ncomp, dtype=bool)
    leaves[np.unique(lab[reach])] = True
    leaves[np.unique(lab[src[lab[src] != lab[dst]]])] = False
    comps = np.flatnonzero(leaves)
    bottom = tuple(np.flatnonzero(lab == c) for c in comps)
    comp_index = np.full(ncomp, -1, dtype=np.int64)
    comp_index[comps] = np.arange(comps.size)
    in_bottom = comp_index[lab] >= 0
    # absorption from start: x_k(start) = e_start^T (I - T_tt)^-1 r_k = y^T r_k with
    # (I - T_tt)^T y = e_start, one sparse solve for all bottom SCCs
    absorption = np.zeros(comps.size)
    if in_bottom[start]:
        absorption[comp_index[lab[start]]] = 1.0
    else:
        trans = np.flatnonzero(reach & ~in_bottom)
        where = np.full(N, -1, dtype=np.int64)
        where[trans] = np.arange(trans.size)
        A = (identity(trans.size, format="csc") - T[trans][:, trans]).T.tocsc()
        e = np.zeros(trans.size)
        e[where[start]] = 1.0
        y = splu(A).solve(e)
        into = (where[src] >= 0) & in_bottom[dst]
        np.add.at(absorption, comp_index[lab[dst[into]]], y[where[src[into]]] * prob[into])
    absorption = np.clip(absorption, 0.0, 1.0)
    # acceptance inside every bottom SCC: the union of its entries' marks
    inside = in_bottom[src] & (lab[src] == lab[dst])
    acc_marks = np.zeros(comps.size, dtype=np.int64)
    np.bitwise_or.at(acc_marks, comp_index[lab[src[inside]]], marks[inside])
    npairs = int(product.num_pairs)
    accepting = np.array([any((m >> (2 * i + 1)) & 1 and not (m >> (2 * i)) & 1 for i in range(npairs))
                          for m in acc_marks.tolist()], dtype=bool)
    # stationary distributions of the bottom SCCs the play can end in
    occupancy = np.zeros(N)
    for k, b in enumerate(bottom):
        if absorption[k] <= 1e-15:
            continue
        if b.size == 1:
            pi = np.ones(1)
        else:
            M = (T[b][:, b].T - identity(b.size, format="csr")).tolil()
            M[b.size - 1, :] = np.ones(b.size)
            rhs = np.zeros(b.size)
            rhs[-1] = 1.0
            pi = splu(M.tocsc()).solve(rhs)
        occupancy[b] += absorption[k] * np.clip(pi, 0.0, None)
    return LongRun(occupancy, bottom, absorption, accepting)
