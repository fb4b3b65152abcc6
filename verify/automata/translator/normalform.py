"""LTL -> DRA: the normal-form construction with a Δ2 fast path and a Master-Theorem fallback.

1. The formula (NNF, :mod:`secplan.verify.automata.translator.formula`) is put in disjunctive normal form over
   its *elements* (maximal subformulas that are not ``&``/``|``).
2. Clauses whose elements are all co-safety are joined into one co-safety formula D, run as a
   DFA whose accepting sink (tt) is merged into one accepting state ⊤ of the whole product: so
   ``co-safety | one-pair formula`` keeps one pair.
3. Clauses whose elements are all Σ2 or Π2 (the Δ2 fast path; every case-study formula) are
   split as σ ∧ π (σ: the Σ2 elements, π: the Π2 elements that are not Σ2) and grouped by π;
   a group gives one Rabin pair ``Fin(DCA(∨σ)) & Inf(DBA(π))``. The DCA is the breakpoint
   construction (:mod:`secplan.verify.automata.translator.breakpoint`); the DBA is a round robin
   (:mod:`secplan.verify.automata.translator.roundrobin`) when π is a conjunction of ``GF`` (co-safety), else
   the complement of the DCA of ¬π. Clauses with σ = tt are joined into one Π2 disjunction.
4. The remaining clauses (not Δ2) are split into their Σ2 elements σ and the rest ν and
   grouped by ν (σs ORed); ν is translated with the Master Theorem, each pair also requiring
   the DCA of σ: for every guess (X, Y) of the μ-subformulas under a ν-operator and the
   ν-subformulas under a μ-operator, one pair ``Fin(DCA_1 ∪ DCA_3) & Inf(DBA_2)`` for the
   three conditions (1) eventually af(ν, w)[X]ν holds, (2) GF ψ[Y]μ for ψ ∈ X, (3) FG ψ[X]ν
   for ψ ∈ Y.
5. All components run in one product, explored from the initial state; states where D is at
   tt, or where some pair can no longer be rejected, are merged into ⊤; states where nothing
   can accept any more are merged into ⊥. The result is minimised by bisimulation
   (:func:`secplan.verify.automata.minimise.minimise`), after dropping marks between SCCs and useless pairs.

References
----------
Esparza, Rubio, Sickert, *Efficient Normalization of Linear Temporal Logic*, J. ACM 2024, and
Sickert, Esparza, LICS 2020 (Δ2 normal form; the normal-form DRA of Owl's
``NormalformDRAConstruction``); Esparza, Křetínský, Sickert, *One Theorem to Rule Them All*,
J. ACM 2020, Theorem 14 (Master Theorem) and Section 6 (its DRA).
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from secplan.verify.automata.dra import DRA, fin_bit, inf_bit
from secplan.verify.automata.minimise import graph_scc, minimise_tables
from secplan.verify.automata.translator.afstate import AfSpace
from secplan.verify.automata.translator.breakpoint import BreakpointDCA
from secplan.verify.automata.translator.formula import AND, OR, F, G, Store, TranslationLimit
from secplan.verify.automata.translator.interned import InternedAutomaton
from secplan.verify.automata.translator.roundrobin import RoundRobinDBA

__all__ = ["build_dra", "build_tables", "fast_path", "Limits"]


@dataclass(frozen=True)
class Limits:
    """Limits of the construction; exceeding one raises :class:`TranslationLimit`."""

    max_states: int = 20_000
    """Most product states explored."""
    max_clauses: int = 256
    """Most DNF clauses."""
    max_guesses: int = 256
    """Most Master-Theorem guesses (X, Y) tried."""
    max_pairs: int = 31
    """Most Rabin pairs (HOA and the DRA class allow 31)."""
    max_ap: int = 16
    """Most atomic propositions (letters are enumerated: 2^k per state)."""
    max_seconds: float = 60.0
    """Most seconds spent exploring the product."""


# ---------------------------------------------------------------------------------------------
# components: uniform interface initial() / table(i) -> (dst, marks) / universal(i) / dead(i)
# ---------------------------------------------------------------------------------------------
class _DFA(InternedAutomaton):
    """The co-safety disjunct D: af-states; tt is the accepting sink, ff the rejecting one."""

    def __init__(self, space: AfSpace, formula: int) -> None:
        super().__init__()
        self.space = space
        self.init = self._id(space.of_formula(formula))

    def _row(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        succ = self.space.successors(self.states[i])
        ids = np.array([self._id(q) for q in succ.tolist()], dtype=np.int64)
        return ids, np.zeros(succ.shape[0], dtype=np.int64)

    def universal(self, i: int) -> bool:
        return self.states[i] == 1

    def dead(self, i: int) -> bool:
        return self.states[i] == 0


class _Complement:
    """The DBA of a Π2 formula π: the breakpoint DCA of ¬π with its marks read as Inf."""

    def __init__(self, dca: BreakpointDCA) -> None:
        self.dca = dca

    def initial(self) -> int:
        return self.dca.initial()

    def table(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        return self.dca.table(i)

    def universal(self, i: int) -> bool:
        return self.dca.dead(i)

    def dead(self, i: int) -> bool:
        return self.dca.universal(i)


class _TableDRA:
    """A prebuilt DRA as a component (its marks as in :mod:`secplan.verify.automata.dra`); a state is dead
    when no accepting cycle of any of its pairs is reachable from it (then every pair that reads
    this component is treated as dead there, which is exact for the pairs it accepts with)."""

    def __init__(self, dst: np.ndarray, marks: np.ndarray, initial: int) -> None:
        self.dst, self.marks, self.init = dst, marks, initial
        n, L = dst.shape
        src = np.repeat(np.arange(n), L)
        d, m = dst.ravel(), marks.ravel()
        alive = np.zeros(n, dtype=bool)
        for i in range(max(1, int(m.max()).bit_length() // 2 + 1)):
            ok = (m & fin_bit(i)) == 0
            comp = graph_scc(n, src[ok], d[ok])
            good_edge = ok & ((m & inf_bit(i)) != 0) & (comp[src] == comp[d])
            alive[src[good_edge]] = True
        # backwards closure: states that reach an accepting cycle
        changed = True
        while changed:
            nxt = alive | alive[dst].any(axis=1)
            changed = bool((nxt != alive).any())
            alive = nxt
        self.alive = alive

    def initial(self) -> int:
        return self.init

    def table(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        return self.dst[i], self.marks[i]

    def universal(self, i: int) -> bool:
        return False

    def dead(self, i: int) -> bool:
        return not self.alive[i]


@dataclass
class _Pair:
    fins: list[int] = field(default_factory=list)  # component indices (marks mean C)
    infs: list[int] = field(default_factory=list)  # component indices (marks mean B); [] = Inf(true)
    rabin: list[int] = field(default_factory=list)  # a prebuilt DRA: its pair ``sub`` (bits 2 sub, 2 sub + 1)
    sub: int = 0


# ---------------------------------------------------------------------------------------------
# DNF over elements
# ---------------------------------------------------------------------------------------------
def _dnf(s: Store, n: int, limit: int) -> list[frozenset[int]]:
    k = s.kind[n]
    if n == s.tt:
        return [frozenset()]
    if n == s.ff:
        return []
    if k == OR:
        out: list[frozenset[int]] = []
        for c in s.data[n]:
            out.extend(_dnf(s, c, limit))
            if len(out) > limit:
                raise TranslationLimit(f"more than {limit} clauses in the disjunctive normal form")
        return _absorb(out)
    if k == AND:
        acc: list[frozenset[int]] = [frozenset()]
        for c in s.data[n]:
            acc = _absorb([a | b for a in acc for b in _dnf(s, c, limit)])
            if len(acc) > limit:
                raise TranslationLimit(f"more than {limit} clauses in the disjunctive normal form")
        return acc
    return [frozenset([n])]


def _absorb(cl: list[frozenset[int]]) -> list[frozenset[int]]:
    uniq = sorted(set(cl), key=len)
    out: list[frozenset[int]] = []
    for c in uniq:
        if not any(o <= c for o in out):
            out.append(c)
    return out


def _is_gf_cosafety(s: Store, n: int) -> bool:
    return s.kind[n] == G and s.kind[s.data[n]] == F and s.is_cosafety(s.data[s.data[n]])


# ---------------------------------------------------------------------------------------------
# the construction
# ---------------------------------------------------------------------------------------------
def _dropped_before(keep: list[int], i: int) -> set[int]:
    """Clauses before ``i`` that were dropped (they cannot justify dropping another one)."""
    return set(range(i)) - set(keep)


def fast_path(s: Store, phi: int, limits: Limits = Limits()) -> bool:
    """Whether every DNF clause of ``phi`` is Δ2 (all elements Σ2 or Π2): no Master Theorem."""
    try:
        clauses = _dnf(s, phi, limits.max_clauses)
    except TranslationLimit:
        return False
    return all(all(s.is_sigma2(e) or s.is_pi2(e) for e in cl) for cl in clauses)


def build_dra(s: Store, phi: int, aps: tuple[str, ...], limits: Limits = Limits()) -> DRA:
    """Translate the NNF formula ``phi`` of ``s`` over ``aps`` into a (not yet minimised) DRA."""
    return DRA.from_table(aps, *build_tables(s, phi, aps, limits))


def build_tables(s: Store, phi: int, aps: tuple[str, ...], limits: Limits = Limits()
                 ) -> tuple[np.ndarray, np.ndarray, int, int]:
    """:func:`build_dra` as tables ``(dst, marks, initial, num_pairs)`` over letter codes."""
    if len(aps) > limits.max_ap:
        raise TranslationLimit(f"{len(aps)} atomic propositions: at most {limits.max_ap} are supported")
    space = AfSpace(s, aps)
    n_codes = 1 << len(aps)
    q0 = space.unfold(phi)
    if q0 < 2:  # propositionally true or false already: one state
        marks = inf_bit(0) if q0 == 1 else 0
        return np.zeros((1, n_codes), dtype=np.int64), np.full((1, n_codes), marks, dtype=np.int64), 0, int(q0)
    comps: list[Any] = []
    pairs: list[_Pair] = []
    dfa: int | None = None

    try:
        clauses = _dnf(s, phi, limits.max_clauses)
    except TranslationLimit:
        # too many clauses: the whole formula is one clause (one element) of its class
        clauses = [frozenset([phi])]
    if 1 < len(clauses) <= 32:
        # drop a clause whose unfolding propositionally implies another clause's (then the
        # clause implies the other one: G b | F b is F b); the components cannot see this
        b = space.bdd
        us = [space.unfold(s.conj(cl)) for cl in clauses]
        keep: list[int] = []
        for i, ui in enumerate(us):
            implied = any(j != i and b.AND(ui, b.NOT(us[j])) == 0 and (us[i] != us[j] or j < i)
                          for j in range(len(us)) if j not in _dropped_before(keep, i))
            if not implied:
                keep.append(i)
        clauses = [clauses[i] for i in keep]
    cosafe: list[int] = []
    groups: dict[frozenset[int], list[int]] = {}
    pi_only: list[int] = []
    rest_groups: dict[frozenset[int], list[int]] = {}
    for cl in clauses:
        if all(s.is_cosafety(e) for e in cl):
            cosafe.append(s.conj(cl))
        elif all(s.is_sigma2(e) or s.is_pi2(e) for e in cl):
            sig = frozenset(e for e in cl if s.is_sigma2(e))
            pi = frozenset(cl - sig)
            if not sig:
                pi_only.append(s.conj(pi))
            else:
                groups.setdefault(pi, []).append(s.conj(sig))
        else:
            sig = frozenset(e for e in cl if s.is_sigma2(e))
            rest_groups.setdefault(frozenset(cl - sig), []).append(s.conj(sig))

    if cosafe:
        comps.append(_DFA(space, s.disj(cosafe)))
        dfa = 0

    def add(c: Any) -> int:
        comps.append(c)
        return len(comps) - 1

    def dba(pi: list[int]) -> int:
        if all(_is_gf_cosafety(s, e) for e in pi):
            return add(RoundRobinDBA(space, [s.data[s.data[e]] for e in pi]))
        neg = s.negate(s.conj(pi))
        return add(_Complement(BreakpointDCA(space, neg)))

    for pi, sigmas in groups.items():
        p = _Pair(fins=[add(BreakpointDCA(space, s.disj(sigmas)))])
        if pi:
            p.infs.append(dba(sorted(pi)))
        pairs.append(p)
    if pi_only:
        if len(pi_only) == 1:
            elems = sorted(s.data[pi_only[0]]) if s.kind[pi_only[0]] == AND else [pi_only[0]]
            pairs.append(_Pair(infs=[dba(elems)]))
        else:
            pairs.append(_Pair(infs=[add(_Complement(BreakpointDCA(space, s.negate(s.disj(pi_only)))))]))
    for others, sigmas in rest_groups.items():
        sigma = s.disj(sigmas)
        pairs.extend(_master_pairs(s, space, s.conj(others), add, comps.__getitem__, limits,
                                   None if sigma == s.tt else sigma))
        if len(pairs) > limits.max_pairs:
            raise TranslationLimit(f"{len(pairs)} Rabin pairs needed (at most {limits.max_pairs})")
    if len(pairs) > limits.max_pairs:
        raise TranslationLimit(f"{len(pairs)} Rabin pairs needed (at most {limits.max_pairs})")
    return _explore(space, comps, pairs, dfa, aps, limits)


def _master_pairs(s: Store, space: AfSpace, nu: int, add: Any, comps_of: Any, limits: Limits,
                  sigma: int | None = None) -> list[_Pair]:
    """Master-Theorem pairs of ``nu`` (each conjoined with the Σ2 formula ``sigma`` if given).

    Guesses: X ⊆ μ-subformulas under a ν-operator, Y ⊆ ν-subformulas under a μ-operator. A
    μ-formula ψ and its dual ¬ψ are *tied*: on every word exactly one of GF ψ and FG ¬ψ holds,
    so the canonical guess (X = {ψ : GF ψ}, Y = {ψ : FG ψ}), which the Master Theorem needs for
    completeness, has ψ ∈ X iff ¬ψ ∉ Y; one bit decides both."""
    mus, nus = s.fixpoints_in_scope(nu)
    nu_set = set(nus)
    tied = [(m, s.negate(m)) for m in mus if s.negate(m) in nu_set]
    tied_nu = {d for _, d in tied}
    free_mu = [m for m in mus if s.negate(m) not in nu_set]
    free_nu = [d for d in nus if d not in tied_nu]
    nbits = len(tied) + len(free_mu) + len(free_nu)
    if (1 << nbits) > limits.max_guesses:
        raise TranslationLimit(
            f"the formula alternates too much: {nbits} fixpoint subformulas to guess "
            f"({1 << nbits} guesses, at most {limits.max_guesses})"
        )
    sigma_comp: int | None = None
    built: list[tuple[np.ndarray, np.ndarray, int, int]] = []
    seen_aut: set[bytes] = set()
    seen: set[tuple[Any, ...]] = set()
    for bits in itertools.product((0, 1), repeat=nbits):
        bt, bm, bn = bits[:len(tied)], bits[len(tied):len(tied) + len(free_mu)], bits[len(tied) + len(free_mu):]
        xs = frozenset([m for (m, _), b in zip(tied, bt) if b] + [m for m, b in zip(free_mu, bm) if b])
        ys = frozenset([d for (_, d), b in zip(tied, bt) if not b] + [d for d, b in zip(free_nu, bn) if b])
        gf = [s.mu_rewrite(p, ys) for p in sorted(xs)]
        if s.ff in gf:
            continue
        gf = sorted({g for g in gf if g != s.tt})
        fg = s.conj(s.nu_rewrite(p, xs) for p in ys)
        if fg == s.ff:
            continue
        # condition (1) only depends on xs through the rewritten obligations of af(nu)
        key = (xs, tuple(gf), fg)
        if key in seen:
            continue
        seen.add(key)
        proj = (lambda xs_: (lambda p: s.nu_rewrite(p, xs_)))(xs)
        p = _Pair(fins=[add(BreakpointDCA(space, nu, proj=proj, sigma2=False))])
        if fg != s.tt:
            p.fins.append(add(BreakpointDCA(space, s.mk(F, s.mk(G, fg)))))
        if sigma is not None:
            if sigma_comp is None:
                sigma_comp = add(BreakpointDCA(space, sigma))
            p.fins.append(sigma_comp)
        if gf:
            p.infs.append(add(RoundRobinDBA(space, gf)))
        # build the pair's own automaton, minimised; drop it when its language is empty
        local = _Pair(fins=list(range(len(p.fins))), infs=list(range(len(p.fins), len(p.fins) + len(p.infs))))
        tables = _explore(space, [comps_of(c) for c in p.fins + p.infs], [local], None, space.aps, limits)
        dst, mk, init, npairs = minimise_tables(*tables)
        if npairs == 0:
            continue
        canon = _canonical(dst, mk, init)
        if canon[2] not in seen_aut:
            seen_aut.add(canon[2])
            built.append((canon[0], canon[1], 0, npairs))
    if not built:
        return []
    # drop pair automata whose language is contained in another one's (exact for one pair)
    if len(built) <= 40:
        built.sort(key=lambda t: t[0].shape[0])
        keep: list[int] = []
        for i in range(len(built)):
            if not any(_included(built[i], built[j], limits) for j in range(len(built))
                       if j != i and (j in keep or j > i)):
                keep.append(i)
        built = [built[i] for i in keep]
    # fold the pairs into one automaton, minimising after each product: pairs alive in
    # disjoint SCCs merge and subsumed pairs go, which keeps the count low
    acc = built[0]
    for nxt in built[1:]:
        if acc[3] + nxt[3] > limits.max_pairs:
            raise TranslationLimit(f"more than {limits.max_pairs} Rabin pairs needed")
        acc = minimise_tables(*_product_tables(acc, nxt, limits))
    c = add(_TableDRA(*acc[:3]))
    return [_Pair(rabin=[c], sub=i) for i in range(acc[3])]


def _included(a: tuple[np.ndarray, np.ndarray, int, int], b: tuple[np.ndarray, np.ndarray, int, int],
              limits: Limits) -> bool:
    """L(a) ⊆ L(b) for one-pair DRAs a = Fin(Ca) & Inf(Ba), b = Fin(Cb) & Inf(Bb): a run of the
    product accepted by a and rejected by b ends in an SCC that has a cycle avoiding Ca through
    Ba and through Cb, or a cycle avoiding Ca and Bb through Ba."""
    if a[3] != 1 or b[3] != 1:
        return False
    dst, marks, _, _ = _product_tables(a, b, limits)
    n, L = dst.shape
    src = np.repeat(np.arange(n), L)
    d, m = dst.ravel(), marks.ravel()
    ca, ba, cb, bb = (m & 1) != 0, (m & 2) != 0, (m & 4) != 0, (m & 8) != 0
    for allowed, need in ((~ca, [ba, cb]), (~ca & ~bb, [ba])):
        comp = graph_scc(n, src[allowed], d[allowed])
        internal = allowed & (comp[src] == comp[d])
        sccs = None
        for flag in need:
            here = set(comp[src[internal & flag]].tolist())
            sccs = here if sccs is None else sccs & here
        if sccs:
            return False
    return True


def _canonical(dst: np.ndarray, marks: np.ndarray, initial: int) -> tuple[np.ndarray, np.ndarray, bytes]:
    """Tables renumbered in breadth-first order from the initial state, with a key that is
    equal for isomorphic automata."""
    order = [initial]
    new = {initial: 0}
    rows = dst.tolist()
    i = 0
    while i < len(order):
        for x in rows[order[i]]:
            if x not in new:
                new[x] = len(order)
                order.append(x)
        i += 1
    ren = np.full(dst.shape[0], -1, dtype=np.int64)
    ren[order] = np.arange(len(order))
    d = ren[dst[order]]
    m = marks[order]
    return d, m, d.tobytes() + b"|" + m.tobytes()


def _product_tables(a: tuple[np.ndarray, np.ndarray, int, int], b: tuple[np.ndarray, np.ndarray, int, int],
                    limits: Limits) -> tuple[np.ndarray, np.ndarray, int, int]:
    """Reachable product of two DRA tables; the pairs of ``b`` follow those of ``a``."""
    da, ma, ia, pa = a
    db, mb, ib, pb = b
    shift = 2 * pa
    index = {(ia, ib): 0}
    order = [(ia, ib)]
    rows_d: list[list[int]] = []
    rows_m: list[np.ndarray] = []
    i = 0
    while i < len(order):
        qa, qb = order[i]
        i += 1
        row = []
        for key in zip(da[qa].tolist(), db[qb].tolist()):
            j = index.get(key)
            if j is None:
                j = len(order)
                if j >= limits.max_states:
                    raise TranslationLimit(f"more than {limits.max_states} automaton states")
                index[key] = j
                order.append(key)
            row.append(j)
        rows_d.append(row)
        rows_m.append(ma[qa] | (mb[qb] << shift))
    return np.array(rows_d, dtype=np.int64), np.stack(rows_m), 0, pa + pb


def _explore(space: AfSpace, comps: list[Any], pairs: list[_Pair], dfa: int | None,
             aps: tuple[str, ...], limits: Limits) -> tuple[np.ndarray, np.ndarray, int, int]:
    # only the components some pair (or the DFA) reads take part in the product
    used = sorted({c for p in pairs for c in p.fins + p.infs + p.rabin} | ({dfa} if dfa is not None else set()))
    where = {c: j for j, c in enumerate(used)}
    comps = [comps[c] for c in used]
    pairs = [_Pair([where[c] for c in p.fins], [where[c] for c in p.infs], [where[c] for c in p.rabin], p.sub)
             for p in pairs]
    dfa = where[dfa] if dfa is not None else None
    k = len(aps)
    n_codes = 1 << k
    npairs = max(len(pairs), 1 if dfa is not None else 0)
    TOP, BOT = ("top",), ("bot",)
    top_marks = sum(inf_bit(i) for i in range(npairs)) if npairs else 0
    bot_marks = sum(fin_bit(i) for i in range(npairs))

    pair_comps = [p.fins + p.infs + p.rabin for p in pairs]
    comp_pairs: list[list[int]] = [[] for _ in comps]
    for j, cs in enumerate(pair_comps):
        for c in cs:
            comp_pairs[c].append(j)

    cls_memo: dict[tuple[int, ...], Any] = {}

    def classify(t: tuple[int, ...]) -> tuple[int, ...] | tuple[str]:
        r = cls_memo.get(t)
        if r is None:
            r = cls_memo[t] = _classify(t)
        return r

    def _classify(t: tuple[int, ...]) -> tuple[int, ...] | tuple[str]:
        """⊤, ⊥, or the tuple with the components of dead pairs frozen (-1), so that they stop
        multiplying states."""
        if dfa is not None and t[dfa] >= 0 and comps[dfa].universal(t[dfa]):
            return TOP
        alive = dfa is not None and t[dfa] >= 0 and not comps[dfa].dead(t[dfa])
        dead = []
        for cs in pair_comps:
            d = any(t[c] < 0 or comps[c].dead(t[c]) for c in cs)
            dead.append(d)
            if d:
                continue
            alive = True
            if all(comps[c].universal(t[c]) for c in cs):
                return TOP
        if not alive:
            return BOT
        if any(dead):
            t = tuple(-1 if (x >= 0 and c != dfa and comp_pairs[c] and all(dead[j] for j in comp_pairs[c]))
                      else x for c, x in enumerate(t))
        return t

    index: dict[Any, int] = {}
    order: list[Any] = []

    def sid(t: Any) -> int:
        i = index.get(t)
        if i is None:
            i = len(order)
            if i >= limits.max_states:
                raise TranslationLimit(f"more than {limits.max_states} automaton states")
            index[t] = i
            order.append(t)
        return i

    frozen = (np.full(n_codes, -1, dtype=np.int64), np.zeros(n_codes, dtype=np.int64))
    sid(classify(tuple(c.initial() for c in comps)))
    deadline = time.monotonic() + limits.max_seconds
    rows: list[tuple[np.ndarray, np.ndarray]] = []
    i = 0
    while i < len(order):
        t = order[i]
        i += 1
        if i % 64 == 0 and time.monotonic() > deadline:
            raise TranslationLimit(f"translation took more than {limits.max_seconds:g} s ({i} states so far)")
        if t is TOP or t is BOT:
            rows.append((np.full(n_codes, index[t], dtype=np.int64),
                         np.full(n_codes, top_marks if t is TOP else bot_marks, dtype=np.int64)))
            continue
        tabs = [c.table(x) if x >= 0 else frozen for c, x in zip(comps, t)]
        succ = np.stack([d for d, _ in tabs], axis=0)  # (ncomp, codes)
        marks = np.zeros(n_codes, dtype=np.int64)
        for j, p in enumerate(pairs):
            if any(t[c] < 0 for c in pair_comps[j]):
                marks |= fin_bit(j)  # a dead pair
                continue
            fin = np.zeros(n_codes, dtype=bool)
            for c in p.fins:
                fin |= tabs[c][1] != 0
            inf = np.ones(n_codes, dtype=bool)
            for c in p.infs:
                inf &= tabs[c][1] != 0
            for c in p.rabin:
                fin |= (tabs[c][1] & fin_bit(p.sub)) != 0
                inf &= (tabs[c][1] & inf_bit(p.sub)) != 0
            if len(p.infs) + len(p.rabin) > 1:  # pragma: no cover - one Büchi component per pair
                raise AssertionError("several Büchi components in one pair")
            marks |= np.where(fin, fin_bit(j), 0) | np.where(inf, inf_bit(j), 0)
        if dfa is not None and not pairs:
            marks[:] = 0
        if len(comps) <= 3 and int(succ.max(initial=0)) < (1 << 20) - 1:
            # one int64 key per letter: unique successor tuples in one numpy call
            key = succ[0] + 1
            for j in range(1, len(comps)):
                key |= (succ[j] + 1) << (20 * j)
            uniq, first, inv = np.unique(key, return_index=True, return_inverse=True)
            ids = np.array([sid(classify(tuple(col))) for col in succ[:, first].T.tolist()], dtype=np.int64)
            rows.append((ids[inv.ravel()], marks))
            continue
        seen: dict[tuple[int, ...], int] = {}
        row = []
        for col in zip(*succ.tolist()):
            target = seen.get(col)
            if target is None:
                target = sid(classify(col))
                seen[col] = target
            row.append(target)
        rows.append((np.array(row, dtype=np.int64), marks))
    dst = np.stack([d for d, _ in rows])
    mk = np.stack([m for _, m in rows])
    return dst, mk, 0, npairs
