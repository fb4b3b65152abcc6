"""The fast minimax-Q kernel: the update of ``secplan.learning.minimax_q.run_reference`` in numba.

Same loop, same SplitMix64 stream, same arithmetic in the same order, compiled with
``@njit(cache=True)``; with the same stream state it leaves the same value table, bit for bit
(``tests/learning/test_kernel.py``, ``test_presets.py``, ``test_equivalence_random.py``). See
:mod:`secplan.learning.minimax_q` for the update and the episode structure. The schedules of every
episode (alpha, epsilon, the three discounts) come as arrays from ``MinimaxQConfig.schedule``,
the same arrays the reference loop reads.

Counterfactual updates (``_episodes_cf``) run on a transposed copy of the table, ``vt[p, r, q]``,
so that replaying a sample from all Q automaton states reads and writes contiguous memory: V(s, y)
is computed for every y at once (a loop over the choices with a vectorisable inner loop over y),
the per-letter successor and class tables ``next_t[l, y]``, ``class_t[p, l, y]`` are contiguous in
y, and each backup is one pass over the row. Where the order of the Q updates could matter (the
pending choice belongs to the current state) it replays in the reference loop's order. About 5x
the former rate on the task-sequence case (Q = 31; ``benchmarks/learner.py`` prints both kernels). With one stream state (``config.threads`` = 1, the default) the kernel is
single-threaded and deterministic: the whole case-study table (< 1 MB) stays in cache, and one core
reaches the throughput the benchmarks ask for (``benchmarks/learner.py``). With W > 1 stream states
:func:`run_fast` runs W Hogwild threads on the one table, whose result depends on thread timing.

References
----------
Bozkurt, Wang, Pajic, ICRA 2021, Algorithm 1; Lam, Pitrou, Seibert, "Numba: a LLVM-based Python
JIT compiler", LLVM-HPC 2015.
"""

from __future__ import annotations

import weakref
from collections.abc import Sequence

import numpy as np
from numba import njit, prange
from numpy.typing import NDArray

from secplan.learning.config import MinimaxQConfig
from secplan.learning.sampler import ProductEnvironment
from secplan.learning.minimax_q import check_table

__all__ = ["run_fast", "splitmix_next", "splitmix_stream"]

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_TO_UNIT = 2.0**-53


@njit(cache=True, inline="always")
def splitmix_next(state: np.uint64) -> tuple[np.uint64, float]:
    """One SplitMix64 step: the new state and a uniform float in [0, 1) (see random_stream)."""
    state = state + _GOLDEN
    z = state
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    z = z ^ (z >> _S31)
    return state, float(z >> _S11) * _TO_UNIT


@njit(cache=True)
def splitmix_stream(state: np.uint64, n: int) -> NDArray[np.float64]:
    """The first ``n`` uniforms of the stream from ``state`` (for tests)."""
    out = np.empty(n)
    for i in range(n):
        state, out[i] = splitmix_next(state)
    return out


# -- blocks of an episode, shared by both kernels -----------------------------------------------
# Inlined into the kernels (inline="always"). The helpers that read or write the table take
# ``tr``: False for values[p, q, r] (_episodes), True for the transposed vt[p, r, q]
# (_episodes_cf); every call passes a constant, so the compiler folds the branch away. Their
# draws and arithmetic are those of learning.minimax_q, in its order. The blocks run at every
# step (the greedy choice, the plain backups, exploration, sampling an entry, the vectorised
# V(s, y)) stay written out in the kernels: as inlined helpers with array arguments they cost
# 5-20 % of the throughput (benchmarks/learner.py), too much to pay for shorter code.


@njit(cache=True, inline="always")
def _backup(table, p, q, r, target, alpha, direct, tr):  # pragma: no cover - compiled
    # Q(p, q, r) <- target for a direct move, else Q + alpha * (target - Q)
    if direct:
        new = target
    else:
        old = table[p, r, q] if tr else table[p, q, r]
        new = old + alpha * (target - old)
    if tr:
        table[p, r, q] = new
    else:
        table[p, q, r] = new


@njit(cache=True, inline="always")
def _schedule(alphas, epsilons, discs, i, rewards, discount):  # pragma: no cover - compiled
    # alpha and epsilon of the episode's schedule row i; fills the rewards and discounts per class
    rewards[1] = 1.0 - discs[i, 1]
    discount[0] = discs[i, 0]
    discount[1] = discs[i, 1]
    discount[2] = discs[i, 2]
    return alphas[i], epsilons[i]


@njit(cache=True, inline="always")
def _reset(state, starts, P, Q):  # pragma: no cover - compiled
    # the start of an episode: a game start state s, an automaton state q, a pair p (if several)
    state, u = splitmix_next(state)
    s = starts[int(u * starts.shape[0])]
    state, u = splitmix_next(state)
    q = int(u * Q)
    p = 0
    if P > 1:
        state, u = splitmix_next(state)
        p = int(u * P)
    return state, s, q, p


@njit(cache=True, inline="always")
def _best_with_ties(table, p, q, r0, nchoice, maximise, u, tr):  # pragma: no cover - compiled
    # learning.minimax_q.best_choice_with_ties
    v = table[p, r0, q] if tr else table[p, q, r0]
    ties = 1
    for c in range(1, nchoice):
        x = table[p, r0 + c, q] if tr else table[p, q, r0 + c]
        if (x > v) if maximise else (x < v):
            v = x
            ties = 1
        elif x == v:
            ties += 1
    j = int(u * ties)
    for c in range(nchoice):
        if (table[p, r0 + c, q] if tr else table[p, q, r0 + c]) == v:
            if j == 0:
                return c
            j -= 1
    return 0


@njit(cache=True, inline="always")
def _letter_class(classes, p, q, l, tr):  # pragma: no cover - compiled
    # the reward class of letter l from (p, q): entry_class[p, q, l], or class_t[p, l, q] with tr
    return classes[p, l, q] if tr else classes[p, q, l]


@njit(cache=True, inline="always")
def _aut_step(nexts, q, l, tr):  # pragma: no cover - compiled
    # the automaton's successor of q on letter l: aut_next[q, l], or next_t[l, q] with tr
    return nexts[l, q] if tr else nexts[q, l]


@njit(cache=True, inline="always")
def _cf_restart(cR, cD, cq):  # pragma: no cover - compiled
    # a new pending row: the replay from every automaton state x starts at x, reward 0, discount 1
    for x in range(cq.shape[0]):
        cR[x] = 0.0
        cD[x] = 1.0
        cq[x] = x


@njit(cache=True, inline="always")
def _cf_letter(cR, cD, cq, classes, nexts, p, l, rewards, discount, tr):  # pragma: no cover - compiled
    # letter l in the replay from every automaton state x: its reward and discount, its step
    for x in range(cq.shape[0]):
        y = cq[x]
        cx = _letter_class(classes, p, y, l, tr)
        cR[x] = cR[x] + cD[x] * rewards[cx]
        cD[x] = cD[x] * discount[cx]
        cq[x] = _aut_step(nexts, y, l, tr)


@njit(cache=True, inline="always")
def _state_value(table, p, q, s, owner, row_start, skip, forced, tr):  # pragma: no cover - compiled
    # V(s, q) as in learning.minimax_q (the forced choice where the attacker's turn is skipped)
    r0 = row_start[s]
    o = owner[s]
    if o == 1 and skip[s, q]:
        return table[p, r0 + forced[s], q] if tr else table[p, q, r0 + forced[s]]
    v = table[p, r0, q] if tr else table[p, q, r0]
    for c in range(1, row_start[s + 1] - r0):
        x = table[p, r0 + c, q] if tr else table[p, q, r0 + c]
        if o == 0:
            if x > v:
                v = x
        elif x < v:
            v = x
    return v


@njit(cache=True, inline="always")
def _backup_cf_seq(table, p, row, s, cR, cD, cq, alpha, direct, owner, row_start, skip, forced, tr):  # pragma: no cover
    # the counterfactual backup of the pending row from every automaton state x, one x after
    # the other as in the reference loop: Q(p, x, row) towards cR[x] + cD[x] * V(s, cq[x])
    for x in range(cq.shape[0]):
        vx = _state_value(table, p, cq[x], s, owner, row_start, skip, forced, tr)
        _backup(table, p, x, row, cR[x] + cD[x] * vx, alpha, direct, tr)


@njit(cache=True)
def _episodes(
    values, owner, row_start, entry_start, successor, cumulative, letter, aut_next, entry_class, next_t, class_t,
    starts, skip, forced, direct, learn_nature, random_ties, counterfactual, k0, k1, stride, T,
    alphas, epsilons, discs, first_k, state, seen,
):  # pragma: no cover - compiled
    # episodes k0, k0 + stride, ... below k1, one after the other, on one stream; the schedules
    # of episode k are alphas/epsilons/discs[k - first_k] (MinimaxQConfig.schedule)
    P = values.shape[0]
    Q = values.shape[1]
    rewards = np.zeros(3)
    discount = np.zeros(3)
    cR = np.zeros(Q)  # counterfactual reward, discount and automaton state per start x
    cD = np.ones(Q)
    cq = np.zeros(Q, dtype=np.int64)
    for k in range(k0, k1, stride):
        alpha, epsilon = _schedule(alphas, epsilons, discs, k - first_k, rewards, discount)
        state, s, q, p = _reset(state, starts, P, Q)
        pending_row = -1  # the player's choice awaiting its backup, from automaton state pending_q
        pending_q = -1
        R = 0.0  # the reward and discount collected since that choice
        D = 1.0
        nature_row = -1  # nature's choice awaiting its backup (learn_nature)
        nature_q = -1
        nature_r = 0.0
        nature_d = 1.0
        t = 0
        while True:
            o = owner[s]
            r0 = row_start[s]
            nchoice = row_start[s + 1] - r0
            skipped = o == 1 and skip[s, q]
            best = forced[s] if skipped else 0
            v = values[p, q, r0 + best]
            ties = 1
            if o == 0:
                for c in range(1, nchoice):
                    x = values[p, q, r0 + c]
                    if x > v:
                        best = c
                        v = x
                        ties = 1
                    elif x == v:
                        ties += 1
            elif o == 1 and not skipped:
                for c in range(1, nchoice):
                    x = values[p, q, r0 + c]
                    if x < v:
                        best = c
                        v = x
                        ties = 1
                    elif x == v:
                        ties += 1
            if nature_row >= 0:
                old = values[p, nature_q, nature_row]
                values[p, nature_q, nature_row] = old + alpha * (nature_r + nature_d * v - old)
                nature_row = -1
            stop_here = t >= T and (o != 2 or learn_nature)
            if pending_row >= 0 and (o != 2 or stop_here):
                if counterfactual:
                    _backup_cf_seq(values, p, pending_row, s, cR, cD, cq, alpha, direct[pending_row],
                                   owner, row_start, skip, forced, False)
                elif direct[pending_row]:
                    values[p, pending_q, pending_row] = R + D * v
                else:
                    old = values[p, pending_q, pending_row]
                    values[p, pending_q, pending_row] = old + alpha * (R + D * v - old)
                pending_row = -1
            if stop_here:
                break
            c = best
            if o != 2 and not skipped:
                state, u = splitmix_next(state)
                if u < epsilon:
                    state, u = splitmix_next(state)
                    c = int(u * nchoice)
                elif ties > 1 and random_ties:
                    state, u = splitmix_next(state)
                    c = _best_with_ties(values, p, q, r0, nchoice, o == 0, u, False)
            row = r0 + c
            if o != 2:
                pending_row = row
                pending_q = q
                R = 0.0
                D = 1.0
                if counterfactual:
                    _cf_restart(cR, cD, cq)
            lo = entry_start[row]
            hi = entry_start[row + 1]
            e = lo
            if hi - lo > 1:
                state, u = splitmix_next(state)
                u = u * cumulative[hi - 1]
                while e < hi - 1 and u >= cumulative[e]:
                    e += 1
            seen[e] = 1
            l = letter[e]
            r_e = 0.0
            d_e = 1.0
            if l >= 0:
                cls = entry_class[p, q, l]
                r_e = rewards[cls]
                d_e = discount[cls]
                R = R + D * r_e
                D = D * d_e
                t += 1
                if counterfactual and pending_row >= 0:
                    _cf_letter(cR, cD, cq, entry_class, aut_next, p, l, rewards, discount, False)
            if o == 2 and learn_nature:
                nature_row = row
                nature_q = q
                nature_r = r_e
                nature_d = d_e
            if l >= 0:
                q = aut_next[q, l]
            s = successor[e]
    return state


@njit(cache=True)
def _episodes_cf(
    vt, owner, row_start, entry_start, successor, cumulative, letter, aut_next, entry_class, next_t, class_t,
    starts, skip, forced, direct, learn_nature, random_ties, counterfactual, k0, k1, stride, T,
    alphas, epsilons, discs, first_k, state, seen,
):  # pragma: no cover - compiled
    # _episodes with counterfactual updates on the transposed table vt[p, r, q] = values[p, q, r]:
    # the replay from every automaton state x runs along contiguous rows of vt, V(s, y) is
    # computed once for every y (vectorised), and the per-letter tables next_t[l, x],
    # class_t[p, l, x] are contiguous in x. Same draws, same arithmetic, same order of the
    # updates as _episodes (where the order could matter -- the pending row belongs to the
    # current state -- it falls back to the sequential replay), hence the same table.
    P = vt.shape[0]
    Q = vt.shape[2]
    rewards = np.zeros(3)
    discount = np.zeros(3)
    cR = np.zeros(Q)
    cD = np.ones(Q)
    cq = np.zeros(Q, dtype=np.int64)
    vs = np.zeros(Q)
    for k in range(k0, k1, stride):
        alpha, epsilon = _schedule(alphas, epsilons, discs, k - first_k, rewards, discount)
        state, s, q, p = _reset(state, starts, P, Q)
        pending_row = -1
        nature_row = -1
        nature_q = -1
        nature_r = 0.0
        nature_d = 1.0
        t = 0
        while True:
            o = owner[s]
            r0 = row_start[s]
            nchoice = row_start[s + 1] - r0
            skipped = o == 1 and skip[s, q]
            best = forced[s] if skipped else 0
            v = vt[p, r0 + best, q]
            ties = 1
            if o == 0:
                for c in range(1, nchoice):
                    x = vt[p, r0 + c, q]
                    if x > v:
                        best = c
                        v = x
                        ties = 1
                    elif x == v:
                        ties += 1
            elif o == 1 and not skipped:
                for c in range(1, nchoice):
                    x = vt[p, r0 + c, q]
                    if x < v:
                        best = c
                        v = x
                        ties = 1
                    elif x == v:
                        ties += 1
            if nature_row >= 0:
                old = vt[p, nature_row, nature_q]
                vt[p, nature_row, nature_q] = old + alpha * (nature_r + nature_d * v - old)
                nature_row = -1
            stop_here = t >= T and (o != 2 or learn_nature)
            if pending_row >= 0 and (o != 2 or stop_here):
                dr = direct[pending_row]
                if r0 <= pending_row < r0 + nchoice:
                    # the row is one of s's own: sequential, as the reference loop
                    _backup_cf_seq(vt, p, pending_row, s, cR, cD, cq, alpha, dr, owner, row_start, skip, forced, True)
                else:
                    # V(s, y) for every automaton state y at once
                    for y in range(Q):
                        vs[y] = vt[p, r0, y]
                    if o == 0:
                        for c in range(1, nchoice):
                            for y in range(Q):
                                x = vt[p, r0 + c, y]
                                vs[y] = x if x > vs[y] else vs[y]
                    else:
                        for c in range(1, nchoice):
                            for y in range(Q):
                                x = vt[p, r0 + c, y]
                                vs[y] = x if x < vs[y] else vs[y]
                        if o == 1 and forced[s] >= 0:
                            rf = r0 + forced[s]
                            for y in range(Q):
                                if skip[s, y]:
                                    vs[y] = vt[p, rf, y]
                    if dr:
                        for x in range(Q):
                            vt[p, pending_row, x] = cR[x] + cD[x] * vs[cq[x]]
                    else:
                        for x in range(Q):
                            old = vt[p, pending_row, x]
                            vt[p, pending_row, x] = old + alpha * (cR[x] + cD[x] * vs[cq[x]] - old)
                pending_row = -1
            if stop_here:
                break
            c = best
            if o != 2 and not skipped:
                state, u = splitmix_next(state)
                if u < epsilon:
                    state, u = splitmix_next(state)
                    c = int(u * nchoice)
                elif ties > 1 and random_ties:
                    state, u = splitmix_next(state)
                    c = _best_with_ties(vt, p, q, r0, nchoice, o == 0, u, True)
            row = r0 + c
            if o != 2:
                pending_row = row
                _cf_restart(cR, cD, cq)
            lo = entry_start[row]
            hi = entry_start[row + 1]
            e = lo
            if hi - lo > 1:
                state, u = splitmix_next(state)
                u = u * cumulative[hi - 1]
                while e < hi - 1 and u >= cumulative[e]:
                    e += 1
            seen[e] = 1
            l = letter[e]
            r_e = 0.0
            d_e = 1.0
            if l >= 0:
                cls = class_t[p, l, q]
                r_e = rewards[cls]
                d_e = discount[cls]
                t += 1
                if pending_row >= 0:
                    _cf_letter(cR, cD, cq, class_t, next_t, p, l, rewards, discount, True)
            if o == 2 and learn_nature:
                nature_row = row
                nature_q = q
                nature_r = r_e
                nature_d = d_e
            if l >= 0:
                q = next_t[l, q]
            s = successor[e]
    return state


_ARRAYS: "weakref.WeakKeyDictionary[ProductEnvironment, dict]" = weakref.WeakKeyDictionary()


@njit(cache=True, parallel=True)
def _episodes_parallel(
    values_, owner_, row_start_, entry_start_, successor_, cumulative_, letter_, aut_next_, entry_class_, next_t_,
    class_t_, starts_, skip_, forced_, direct_, learn_nature_, random_ties_, counterfactual_, first, last, steps_,
    alphas_, epsilons_, discs_, states, seen_, transposed,
):  # pragma: no cover - compiled
    # worker w runs episodes first + w, first + w + W, ... on its own stream states[w]; all
    # workers update the one shared table without locks (Hogwild!)
    W = states.shape[0]
    out = states.copy()
    for w in prange(W):
        if transposed:
            out[w] = _episodes_cf(
                values_, owner_, row_start_, entry_start_, successor_, cumulative_, letter_, aut_next_,
                entry_class_, next_t_, class_t_, starts_, skip_, forced_, direct_, learn_nature_, random_ties_,
                counterfactual_, first + w, last, W, steps_, alphas_, epsilons_, discs_, first, states[w], seen_,
            )
        else:
            out[w] = _episodes(
                values_, owner_, row_start_, entry_start_, successor_, cumulative_, letter_, aut_next_,
                entry_class_, next_t_, class_t_, starts_, skip_, forced_, direct_, learn_nature_, random_ties_,
                counterfactual_, first + w, last, W, steps_, alphas_, epsilons_, discs_, first, states[w], seen_,
            )
    return out


class _Arrays:
    """The environment's arrays in the dtypes the kernel is compiled for (cached per env)."""

    def __init__(self, env: ProductEnvironment, config: MinimaxQConfig) -> None:
        g = env.game
        i32 = np.int32  # int32 halves the footprint of the game arrays (about 10 % faster)
        self.owner = np.ascontiguousarray(g.owner, dtype=i32)
        self.row_start = np.ascontiguousarray(g.row_start, dtype=i32)
        self.entry_start = np.ascontiguousarray(g.entry_start, dtype=i32)
        self.successor = np.ascontiguousarray(g.successor, dtype=i32)
        self.cumulative = np.ascontiguousarray(env.cumulative, dtype=np.float64)
        self.letter = np.ascontiguousarray(g.letter, dtype=i32)
        self.aut_next = np.ascontiguousarray(env.aut_next, dtype=i32)
        self.entry_class = np.ascontiguousarray(env.entry_class, dtype=i32)
        # per-letter tables, contiguous over automaton states (the counterfactual replay)
        self.next_t = np.ascontiguousarray(self.aut_next.T)
        self.class_t = np.ascontiguousarray(self.entry_class.transpose(0, 2, 1))
        self.starts = np.ascontiguousarray(env.starts, dtype=i32)
        if config.skip_attacker:
            skip, forced = env.attacker_skip(config.attack_ap)
        else:
            skip = np.zeros((g.num_states, env.num_aut_states), dtype=bool)
            forced = np.full(g.num_states, -1, dtype=np.int64)
        self.skip = np.ascontiguousarray(skip, dtype=np.bool_)
        self.forced = np.ascontiguousarray(forced, dtype=i32)
        direct = env.direct_rows if config.direct_moves else np.zeros(g.num_choices, dtype=bool)
        self.direct = np.ascontiguousarray(direct, dtype=np.bool_)


def run_fast(
    env: ProductEnvironment,
    config: MinimaxQConfig,
    values: NDArray[np.float64],
    rng_state: int | Sequence[int],
    start_episode: int = 0,
    stop_episode: int | None = None,
    seen: NDArray[np.uint8] | None = None,
) -> int | list[int]:
    """The numba twin of :func:`secplan.learning.minimax_q.run_reference` (same signature, same result).

    With a sequence of W > 1 stream states (``config.threads`` workers, one stream each, e.g.
    spawned from the run's SeedSequence) the episodes are dealt round-robin to W threads
    (episode k to worker ``(k - start_episode) % W``) that update the one shared table without
    locks (Hogwild!, Niu et al. 2011): the same schedules and updates, but the interleaving of
    the workers' updates -- hence the table -- depends on thread timing and is not reproducible
    bit for bit. Returns the new state(s) in the form given. ``seen`` (uint8, one per game
    entry), if given, gets a 1 at every entry sampled (the graph the samples revealed).

    With ``config.counterfactual`` the kernel runs on a transposed copy of the table
    (automaton states last, so that the replay from every automaton state reads and writes
    contiguous memory) and copies it back: the same table as the reference loop, bit for bit.

    Examples
    --------
    >>> from secplan.learning.minimax_q import new_values, run_reference
    >>> from secplan.models.game import GameBuilder, Owner
    >>> from secplan.verify.automata.dra import DRA, Edge, inf_bit
    >>> b = GameBuilder(ap=["p"]); s = b.add_state(Owner.CONTROLLER); t = b.add_state(Owner.NATURE)
    >>> b.add_choice(s, "stay", {s: 1.0}, letter={"p"}); b.add_choice(s, "leave", {t: 0.5, s: 0.5}, letter=())
    >>> b.add_choice(t, "dead", {t: 1.0}, letter=())
    >>> dra = DRA(("p",), 0, 1, ((Edge(((1, 0),), 0, inf_bit(0)), Edge(((0, 1),), 0, 0)),))
    >>> env = ProductEnvironment.build(b.build(), dra); cfg = MinimaxQConfig(episodes=50, steps=64)
    >>> v1, v2 = new_values(env, cfg), new_values(env, cfg)
    >>> run_reference(env, cfg, v1, 3) == run_fast(env, cfg, v2, 3), np.array_equal(v1, v2)
    (True, True)
    """
    if env.game.num_entries >= 2**31 or env.game.num_choices >= 2**31:
        raise ValueError("the kernel's int32 arrays hold at most 2^31 - 1 choices and entries")
    key = (config.skip_attacker, config.attack_ap, config.direct_moves)
    cache = _ARRAYS.setdefault(env, {})
    if key not in cache:
        cache[key] = _Arrays(env, config)
    arr = cache[key]
    stop = config.episodes if stop_episode is None else stop_episode
    check_table(env, config, values)
    if not values.flags.c_contiguous:
        raise ValueError("values must be C-contiguous (it is updated in place)")
    if seen is None:
        seen = np.zeros(env.game.num_entries, dtype=np.uint8)
    elif seen.shape != (env.game.num_entries,) or seen.dtype != np.uint8 or not seen.flags.c_contiguous:
        raise ValueError(f"seen must be contiguous uint8 of shape ({env.game.num_entries},)")
    k0 = int(start_episode)
    alphas, epsilons, discs = config.schedule(k0, max(int(stop), k0))
    cf = bool(config.counterfactual)
    table = np.ascontiguousarray(values.transpose(0, 2, 1)) if cf else values
    common = (
        table, arr.owner, arr.row_start, arr.entry_start, arr.successor, arr.cumulative, arr.letter,
        arr.aut_next, arr.entry_class, arr.next_t, arr.class_t, arr.starts, arr.skip, arr.forced, arr.direct,
        env.nature_cycles, bool(config.random_ties), cf,
    )
    kernel = _episodes_cf if cf else _episodes
    T = int(config.steps)
    try:
        if isinstance(rng_state, (int, np.integer)):
            state = kernel(*common, k0, int(stop), 1, T, alphas, epsilons, discs, k0, np.uint64(rng_state), seen)
            return int(state)
        states = np.array([int(x) for x in rng_state], dtype=np.uint64)
        if states.size == 0:
            raise ValueError("rng_state: an empty sequence of stream states")
        if states.size == 1:
            states[0] = kernel(*common, k0, int(stop), 1, T, alphas, epsilons, discs, k0, states[0], seen)
        else:
            states = _episodes_parallel(*common, k0, int(stop), T, alphas, epsilons, discs, states, seen, cf)
        return [int(x) for x in states]
    finally:
        if cf:
            values[...] = table.transpose(0, 2, 1)
