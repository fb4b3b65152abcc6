"""Cross-check strategy evaluations with Storm: the MDP induced by a fixed strategy, checked
with the ORIGINAL LTL formula (the only module that imports stormpy for checking).

Letters live on game entries, not on states, and silent entries must not advance the formula's
time (DESIGN §3: LTL's X steps from round to round). So the Storm model is built over
**post-letter** nodes ``(n, l)``: product state ``n`` entered by a lettered entry with letter
``l``, labelled with the propositions of ``l``. A Storm choice at ``(n, l)`` is one *composite
decision* of the deciding player along the silent fragment that starts at ``n``: the fixed
player's moves follow its strategy, nature's silent branches are composed, and every
combination of the deciding player's choices at the fragment's decision nodes (one per node of
the fragment's tree unfolding, so a choice may depend on the silent outcomes before it) is one
Storm choice leading to the distribution over the next lettered entries. For the grid games
(controller silent -> attacker silent -> nature lettered) a fragment has one decision, so the
Storm choices are exactly the attacker's actions. Silent fragments are finite trees because the
game has no silent cycle; more than ``max_options`` composite decisions in one fragment raise
:class:`StormBridgeError` instead of building a huge model.

Equivalence: a run of the product under the fixed strategy emits the word l1 l2 ... of its
lettered entries, and the product's automaton reads exactly those letters; the Storm run from
the pre-state of ``n0`` visits ``(n1, l1) (n2, l2) ...`` whose labels are that word. Schedulers
of the two models correspond (a composite decision is a scheduler on one fragment), so
``P_opt[X phi]`` at the unlabelled pre-state of ``n0`` equals the optimum of ``phi`` from
``n0`` -- comparable with our value at product states whose automaton state is the initial one.

Storm settings: the sound environment with interval iteration and an
absolute precision; ``Pmin`` on the LTL formula (never ``Pmin`` with ``HOA:``, which silently
maximises); no LTL scheduler extraction (it crashes on some models); the formula printed fully
parenthesised (Storm's parser binds X, F, G weaker than &).

References
----------
Hensel, Junges, Katoen, Quatmann, Volk, "The probabilistic model checker Storm", STTT 2022;
stormpy 2.0 (``SparseMatrixBuilder``, ``SparseMdp``, ``model_checking``).
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from secplan.models.game import SILENT, Owner
from secplan.models.sparse import SparseLayout
from secplan.verify.ltl import parse, to_storm
from secplan.verify.problem.product import Product
from secplan.verify.problem.strategies import validate_strategy
from secplan.verify.status import Result, Status

__all__ = [
    "StormBridgeError",
    "InducedMDP",
    "StormCheck",
    "induced_mdp",
    "to_stormpy",
    "rabin_formula",
    "storm_formula",
    "storm_check",
    "check_controller",
    "check_attacker",
]


class StormBridgeError(ValueError):
    """The induced MDP cannot be handed to Storm faithfully (or Storm refused it)."""


@dataclass(frozen=True, eq=False)
class InducedMDP(SparseLayout):
    """The post-letter MDP of a fixed strategy, as plain arrays (Storm's layout).

    Attributes
    ----------
    row_start, entry_start, successor, probability : the sparse MDP (columns sorted per row)
    node_state : int64 (M,)
        Product state of every Storm state.
    node_letter : int64 (M,)
        Letter index (into ``game.letters``) of every Storm state; -1 for the pre-states.
    pre_state : int64 (N,)
        The Storm pre-state of every checked product state, -1 elsewhere.
    labels : dict str -> bool (M,)
    """

    row_start: NDArray[np.int64]
    entry_start: NDArray[np.int64]
    successor: NDArray[np.int64]
    probability: NDArray[np.float64]
    node_state: NDArray[np.int64]
    node_letter: NDArray[np.int64]
    pre_state: NDArray[np.int64]
    labels: dict[str, NDArray[np.bool_]]


@dataclass(frozen=True, eq=False)
class StormCheck(Result):
    """Storm's values at the checked product states.

    Attributes
    ----------
    status : Status.OK
    values : float64 (N,)  Storm's P_opt[X phi] at the pre-state of every checked state, NaN elsewhere
    checked : bool (N,)
    formula : str  the property text given to Storm
    storm_states, storm_choices, storm_transitions : int
    build_seconds : float  building the induced MDP and the Storm model
    check_seconds : float  Storm's model checking call only
    seconds : float  both
    """

    values: NDArray[np.float64]
    checked: NDArray[np.bool_]
    formula: str
    storm_states: int
    storm_choices: int
    storm_transitions: int
    build_seconds: float
    check_seconds: float


def _default_states(product: Product) -> NDArray[np.bool_]:
    return product.index.aut_state == product.dra.initial


@dataclass(frozen=True)
class _NodeKey:
    """A post-letter node of the induced MDP as one int: the product state entered, the letter
    of the entry (of ``letters`` many) and, with mark labels, its marks (of ``marks`` many)."""

    letters: int
    marks: int

    def pack(self, state: int, letter: int, marks: int = 0) -> int:
        return (state * self.letters + letter) * self.marks + marks

    def unpack(self, key: int) -> tuple[int, int, int]:
        """(state, letter, marks) of a key."""
        rest, marks = divmod(key, self.marks)
        state, letter = divmod(rest, self.letters)
        return state, letter, marks


_Options = list[tuple[tuple[int, ...], tuple[float, ...]]]  # per decision: (node keys, probabilities)


class _Decisions:
    """The decisions of the deciding player from every product state, through silent fragments:
    per state a list of distributions over post-letter node keys (deduplicated, memoised)."""

    def __init__(self, product: Product, strat: NDArray[np.int64], fixed: Owner, key: _NodeKey,
                 mark_labels: bool, max_options: int) -> None:
        self.fixed = fixed
        self.decider = Owner.ATTACKER if fixed == Owner.CONTROLLER else Owner.CONTROLLER
        self.strat, self.key, self.mark_labels, self.max_options = strat, key, mark_labels, max_options
        self.letter = product.letter.astype(np.int64)
        self.mk = product.marks.astype(np.int64)
        self.owner = product.owner
        self.rs, self.es = product.row_start, product.entry_start
        self.succ, self.prob = product.successor, product.probability
        self.memo: dict[int, _Options] = {}

    def row_options(self, r: int) -> list[dict[int, float]]:
        """The distributions over node keys that row ``r`` can lead to (one per combination of
        decisions in the silent fragments it enters)."""
        base: dict[int, float] = {}
        kids: list[tuple[float, _Options]] = []
        for e in range(int(self.es[r]), int(self.es[r + 1])):
            p = float(self.prob[e])
            if p <= 0:
                continue
            t = int(self.succ[e])
            if self.letter[e] == SILENT:
                kids.append((p, self.options(t)))
            else:
                key = self.key.pack(t, int(self.letter[e]), int(self.mk[e]) if self.mark_labels else 0)
                base[key] = base.get(key, 0.0) + p
        if not kids:
            return [base]
        count = 1
        for _, opts in kids:
            count *= len(opts)
        if count > self.max_options:
            raise StormBridgeError(f"a silent fragment at product state {int(np.searchsorted(self.rs, r, side='right') - 1)} "
                                   f"has more than {self.max_options} composite decisions")
        out = []
        for combo in itertools.product(*[opts for _, opts in kids]):
            d = dict(base)
            for (p, _), (keys, ps) in zip(kids, combo):
                for k, q in zip(keys, ps):
                    d[k] = d.get(k, 0.0) + p * q
            out.append(d)
        return out

    def options(self, m: int) -> _Options:
        """The distinct decisions at product state ``m``: all rows of the decider, the fixed
        player's chosen row, nature's row."""
        got = self.memo.get(m)
        if got is not None:
            return got
        lo = int(self.rs[m])
        if self.owner[m] == self.decider:
            rows = range(lo, int(self.rs[m + 1]))
        elif self.owner[m] == self.fixed:
            rows = [lo + int(self.strat[m])]
        else:
            rows = [lo]
        res: _Options = []
        seen = set()
        for r in rows:
            for d in self.row_options(r):
                keys = tuple(sorted(d))
                item = (keys, tuple(d[k] for k in keys))
                if item not in seen:
                    seen.add(item)
                    res.append(item)
        if len(res) > self.max_options:
            raise StormBridgeError(f"product state {m} has more than {self.max_options} composite decisions")
        self.memo[m] = res
        return res


def _explore(pre: NDArray[np.int64], decisions: _Decisions, key: _NodeKey):
    """Storm's states in order: the pre-states of the checked states, then the post-letter nodes
    in BFS order; returns the sparse arrays and (state, letter, marks) of every node."""
    node_id: dict[int, int] = {}
    node_state = [int(n) for n in pre]
    node_letter = [-1] * pre.size
    node_marks = [0] * pre.size
    queue: list[int] = []  # product state of every post-letter node, in order
    rows_start = [0]
    ent_start = [0]
    cols: list[int] = []
    vals: list[float] = []

    def node(k: int) -> int:
        i = node_id.get(k)
        if i is None:
            i = len(node_state)
            node_id[k] = i
            state, letter, marks = key.unpack(k)
            node_state.append(state)
            node_letter.append(letter)
            node_marks.append(marks)
            queue.append(state)
        return i

    def emit(m: int) -> None:
        for keys, ps in decisions.options(m):
            ids = [node(k) for k in keys]
            order = np.argsort(ids, kind="stable")
            acc: dict[int, float] = {}
            for j in order:
                acc[ids[j]] = acc.get(ids[j], 0.0) + ps[j]
            for c, v in acc.items():
                cols.append(c)
                vals.append(v)
            ent_start.append(len(cols))
        rows_start.append(len(ent_start) - 1)

    for n in pre:
        emit(int(n))
    qi = 0
    while qi < len(queue):
        emit(queue[qi])
        qi += 1
    return rows_start, ent_start, cols, vals, node_state, node_letter, node_marks


def _node_labels(product: Product, nl: NDArray[np.int64], nm: NDArray[np.int64] | None) -> dict[str, NDArray[np.bool_]]:
    """The propositions of every node's letter, and with marks ``nm`` the labels C0, B0, ..."""
    labels: dict[str, NDArray[np.bool_]] = {}
    letters = product.game.letters
    for a in dict.fromkeys(tuple(product.game.ap) + tuple(product.dra.ap)):
        has = np.array([a in l for l in letters] + [False], dtype=bool)  # index -1 -> False
        labels[a] = has[nl]
    if nm is not None:
        for i in range(product.num_pairs):
            for name, bit in ((f"C{i}", 2 * i), (f"B{i}", 2 * i + 1)):
                if name in labels:
                    raise StormBridgeError(f"proposition {name!r} clashes with the mark labels")
                labels[name] = ((nm >> bit) & 1).astype(bool) & (nl >= 0)
    return labels


def induced_mdp(
    product: Product,
    strategy: ArrayLike,
    fixed: Owner | int,
    states: NDArray[np.bool_] | None = None,
    max_options: int = 256,
    mark_labels: bool = False,
) -> InducedMDP:
    """The post-letter MDP of ``product`` with ``fixed``'s strategy applied; the other player
    decides. ``states`` (N,) bool: the product states to check (default: those with the
    automaton in its initial state); each gets an unlabelled pre-state.

    With ``mark_labels`` the nodes are also keyed by the acceptance marks of the entering
    product entry and labelled ``C0, B0, C1, ...``, so that the product's own Rabin condition can
    be checked by Storm as the LTL formula :func:`rabin_formula` (used for several pairs, where
    no original formula is at hand)."""
    fixed = Owner(int(fixed))
    if fixed == Owner.NATURE:
        raise ValueError("fixed must be the controller or the attacker")
    strat = validate_strategy(product, strategy, fixed)
    N = product.num_states
    if states is None:
        chk = np.ones(N, dtype=bool) if mark_labels else _default_states(product)
    else:
        chk = np.asarray(states, dtype=bool)
    if chk.shape != (N,):
        raise ValueError(f"states must be a boolean array over the {N} product states")
    key = _NodeKey(len(product.game.letters), (1 << (2 * product.num_pairs)) if mark_labels else 1)
    decisions = _Decisions(product, strat, fixed, key, mark_labels, max_options)
    pre = np.flatnonzero(chk)
    rows_start, ent_start, cols, vals, node_state, node_letter, node_marks = _explore(pre, decisions, key)
    nl = np.asarray(node_letter, dtype=np.int64)
    labels = _node_labels(product, nl, np.asarray(node_marks, dtype=np.int64) if mark_labels else None)
    pre_state = np.full(N, -1, dtype=np.int64)
    pre_state[pre] = np.arange(pre.size, dtype=np.int64)
    return InducedMDP(
        np.asarray(rows_start, dtype=np.int64),
        np.asarray(ent_start, dtype=np.int64),
        np.asarray(cols, dtype=np.int64),
        np.asarray(vals, dtype=np.float64),
        np.asarray(node_state, dtype=np.int64),
        nl,
        pre_state,
        labels,
    )


def to_stormpy(mdp: InducedMDP) -> Any:
    """A ``stormpy.SparseMdp`` of ``mdp`` (bulk ``SparseMatrixBuilder``); pre-states are ``init``."""
    import stormpy
    from stormpy.datastructures import BitVector, SparseMatrixBuilder
    from stormpy.models import SparseModelComponents, StateLabeling

    M = mdp.num_states
    b = SparseMatrixBuilder[float](
        rows=0, columns=0, entries=0, force_dimensions=False, has_custom_row_grouping=True, row_groups=M
    )
    rows = mdp.entry_choice
    b.add_next_values(rows.tolist(), mdp.successor.tolist(), mdp.probability.tolist(), mdp.row_start[:-1].tolist())
    lab = StateLabeling(M)
    if "init" in mdp.labels:
        raise StormBridgeError("an atomic proposition is named 'init', which Storm reserves for initial states")
    lab.add_label("init")
    lab.set_states("init", BitVector(M, [int(i) for i in np.flatnonzero(mdp.node_letter < 0)]))
    for name, mask in mdp.labels.items():
        lab.add_label(name)
        lab.set_states(name, BitVector(M, [int(i) for i in np.flatnonzero(mask)]))
    comp = SparseModelComponents[float](transition_matrix=b.build(), state_labeling=lab)
    return stormpy.models.SparseMdp[float](comp)


#: Storm's min-max methods that :func:`storm_check` offers
MINMAX_METHODS = ("interval", "lp")


def _environment(precision: float, minmax: str = "interval") -> Any:
    import stormpy
    from stormpy import environments as E

    if minmax not in MINMAX_METHODS:
        raise ValueError(f"minmax must be one of {MINMAX_METHODS}, not {minmax!r}")
    if minmax == "lp":  # no bounds, but it finishes where the iterations stall (notes/storm.md)
        env = E.Environment()
        env.solver().min_max().method = E.MinMaxMethod.LINEAR_PROGRAMMING
        return env
    env = E.sound()
    mm = env.solver().min_max()
    mm.method = E.MinMaxMethod.INTERVAL_ITERATION
    mm.precision = stormpy.Rational(repr(float(precision)))
    mm.relative_termination_criterion = False
    return env


def rabin_formula(num_pairs: int) -> str:
    """The transition-based Rabin condition over the mark labels of :func:`induced_mdp`
    (``mark_labels=True``), in secplan syntax.

    >>> rabin_formula(2)
    '(FG !C0 & GF B0) | (FG !C1 & GF B1)'
    """
    if num_pairs == 0:
        return "false"
    return " | ".join(f"(FG !C{i} & GF B{i})" for i in range(num_pairs))


def storm_formula(formula: str) -> str:
    """``formula`` (secplan syntax) printed for Storm's parser, fully parenthesised."""
    return to_storm(parse(formula))


def storm_check(
    product: Product,
    strategy: ArrayLike,
    fixed: Owner | int,
    formula: str | None,
    states: NDArray[np.bool_] | None = None,
    precision: float = 1e-10,
    mark_labels: bool = False,
    minmax: str = "interval",
) -> StormCheck:
    """Storm's optimum of ``formula`` for the non-fixed player (Pmin for the attacker, Pmax for
    the controller) at the checked product states (default: automaton in its initial state).

    ``minmax``: Storm's min-max method, "interval" (sound interval iteration to absolute
    ``precision``, the default) or "lp" (Storm's linear program: no error bound, but it
    finishes on induced MDPs where the iterations stall, e.g. the task sequence's exact
    strategies).

    ``formula=None`` checks the product's own Rabin condition through mark labels
    (:func:`rabin_formula`); then every product state can be checked, whatever its automaton
    state."""
    import stormpy

    t0 = time.perf_counter()
    fixed = Owner(int(fixed))
    if formula is None:
        mark_labels = True
        formula = rabin_formula(product.num_pairs)
    mdp = induced_mdp(product, strategy, fixed, states, mark_labels=mark_labels)
    model = to_stormpy(mdp)
    opt = "Pmin" if fixed == Owner.CONTROLLER else "Pmax"
    text = f"{opt}=? [X ({storm_formula(formula)})]"
    props = stormpy.parse_properties(text)
    env = _environment(precision, minmax)
    t1 = time.perf_counter()
    res = stormpy.model_checking(model, props[0], environment=env)
    t2 = time.perf_counter()
    if res is None:
        raise StormBridgeError(f"Storm returned no result for {text}")
    vec = np.asarray(res.get_value_vector(), dtype=np.float64)
    values = np.full(product.num_states, np.nan)
    chk = mdp.pre_state >= 0
    values[chk] = vec[mdp.pre_state[chk]]
    values.setflags(write=False)
    return StormCheck(Status.OK, values, chk, text, mdp.num_states, mdp.num_choices, mdp.num_entries, t1 - t0, t2 - t1,
                      seconds=t2 - t0)


def check_controller(product: Product, controller: ArrayLike, formula: str | None, **kw: Any) -> StormCheck:
    """Storm's ``Pmin`` of ``formula`` against a fixed controller strategy (compare with
    :func:`verify.evaluation.evaluate_controller`)."""
    return storm_check(product, controller, Owner.CONTROLLER, formula, **kw)


def check_attacker(product: Product, attacker: ArrayLike, formula: str | None, **kw: Any) -> StormCheck:
    """Storm's ``Pmax`` of ``formula`` against a fixed attacker strategy (compare with
    :func:`verify.evaluation.evaluate_attacker`)."""
    return storm_check(product, attacker, Owner.ATTACKER, formula, **kw)
