"""The product of a game and a DRA as a sampling environment, built on the fly (docs/semantics.md §8).

The learner never sees a probability: it only calls :meth:`ProductEnvironment.step`, which draws
a successor entry of the chosen game choice, advances the automaton on the entry's letter (a
silent entry leaves it where it is) and returns the transition's reward and discount from the
automaton edge's acceptance marks (Prop. 1 of Bozkurt et al.):

======================  ==============  ============
entry                   reward          discount
======================  ==============  ============
silent                  0               1
lettered, in C_i        0               gamma_C
lettered, in B_i only   1 - gamma_B     gamma_B
lettered, otherwise     0               gamma
======================  ==============  ============

An entry in both C_i and B_i counts as C_i (taking it out of B_i does not change the pair's
language). One *time step* of an episode is one lettered entry, i.e. one round of the grid game
(controller move, attacker move, nature move); silent entries are not time steps.

Nothing is built in advance except the automaton table ``dra.tabulate(game.letters)`` and the
per-row cumulative probabilities that the sampler inverts; product states are pairs
``(game state, automaton state)`` visited as the samples arrive.

References
----------
Bozkurt, Wang, Pajic, "Secure Planning Against Stealthy Attacks via Model-Free Reinforcement
Learning", ICRA 2021, Definition 3 (product game) and Proposition 1 (rewards and discounts).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from secplan.models.casestudies import PAPER_DISCOUNTS
from secplan.models.game import SILENT, Game, Owner
from secplan.verify.automata.dra import DRA, fin_bit, inf_bit
from secplan.verify.automata.minimise import clear_dead_marks_tables

__all__ = [
    "prune_marks",
    "PLAIN",
    "IN_B",
    "IN_C",
    "Discounts",
    "Transition",
    "ProductEnvironment",
    "UniformSource",
]

PLAIN, IN_B, IN_C = 0, 1, 2
"""Classes of a lettered entry for one Rabin pair (index into :meth:`Discounts.tables`)."""


def prune_marks(dst: NDArray[np.int64], marks: NDArray[np.int64], num_pairs: int) -> NDArray[np.int64]:
    """Acceptance marks that matter, on an automaton table ``(dst, marks)`` of shape (Q, L).

    Drops (a) every mark on an edge between two different strongly connected components of the
    automaton graph (such an edge occurs at most once in a run) and (b) the marks of pair i inside
    a component where pair i accepts no cycle (a run that stays there fails pair i anyway); this
    is :func:`secplan.verify.automata.minimise.clear_dead_marks_tables` on the table restricted to the game's
    letters (our own translator already applies it to the full alphabet). Neither changes
    which runs are accepted -- the edges a run takes infinitely often lie in one component -- but
    fewer C edges mean fewer factors gamma_C in the surrogate of Prop. 1, whose values and
    greedy strategies then come much closer to the true ones (measured on the task-sequence case
    study: see ``benchmarks/learner.py --quality``).

    Examples
    --------
    Two states; the edge 0 -> 1 carries C and is transient; 1 loops with B:

    >>> dst = np.array([[1], [1]]); marks = np.array([[1], [2]])
    >>> prune_marks(dst, marks, 1).tolist()
    [[0], [2]]
    """
    Q, L = dst.shape
    if Q == 0 or L == 0:
        return np.array(marks, dtype=np.int64, copy=True)
    return clear_dead_marks_tables(np.asarray(dst), np.asarray(marks, dtype=np.int64), 0, num_pairs)[1]


class UniformSource(Protocol):
    """Anything with ``random() -> float`` in [0, 1): a numpy Generator or a SplitMix64."""

    def random(self) -> float: ...


@dataclass(frozen=True)
class Discounts:
    """The three discount factors of Prop. 1.

    Examples
    --------
    >>> Discounts(0.999, 0.99, 0.9).tables()
    ([0.0, 0.010000000000000009, 0.0], [0.999, 0.99, 0.9])
    """

    gamma: float = PAPER_DISCOUNTS[0]
    gamma_B: float = PAPER_DISCOUNTS[1]
    gamma_C: float = PAPER_DISCOUNTS[2]

    def __post_init__(self) -> None:
        for name in ("gamma", "gamma_B", "gamma_C"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"discount {name} = {v!r} must lie in [0, 1]")

    def tables(self) -> tuple[list[float], list[float]]:
        """Reward and discount of the classes ``PLAIN, IN_B, IN_C`` (Prop. 1, R and Gamma)."""
        return [0.0, 1.0 - self.gamma_B, 0.0], [self.gamma, self.gamma_B, self.gamma_C]


@dataclass(frozen=True)
class Transition:
    """One sampled entry: where it went and what it paid."""

    state: int
    aut_state: int
    reward: float
    discount: float
    lettered: bool


@dataclass(frozen=True, eq=False)
class ProductEnvironment:
    """Sampling access to the product of ``game`` and ``dra``.

    Attributes
    ----------
    game, dra : the factors
    cumulative : float64 (E,)
        Cumulative probability of every entry within its choice (the sampler inverts it).
    aut_next : int64 (Q, L)
        ``dra.tabulate(game.letters)[0]``: automaton successor on every game letter.
    entry_class : int8 (P, Q, L)
        ``PLAIN``, ``IN_B`` or ``IN_C`` of automaton state q reading letter l, for pair p.
        An automaton with no pairs is treated as one pair with empty C and B (nothing is won).
    starts : int64
        The controller states, from which :meth:`reset` draws.

    Examples
    --------
    A coin that lands on ``p`` or not, and the one-state automaton of ``GF p``:

    >>> from secplan.models.game import GameBuilder
    >>> from secplan.verify.automata.dra import Edge
    >>> b = GameBuilder(ap=["p"]); s = b.add_state(Owner.CONTROLLER); t = b.add_state(Owner.NATURE)
    >>> b.add_choice(s, "flip", {t: 1.0})
    >>> b.add_choice(t, "land", [(s, 0.5, {"p"}), (s, 0.5, ())])
    >>> dra = DRA(("p",), 0, 1, ((Edge(((1, 0),), 0, inf_bit(0)), Edge(((0, 1),), 0, 0)),))
    >>> env = ProductEnvironment.build(b.build(), dra)
    >>> env.step(0, 0, 0, np.random.default_rng(0))   # silent: reward 0, discount 1
    Transition(state=1, aut_state=0, reward=0.0, discount=1.0, lettered=False)
    >>> sorted({env.step(1, 0, 0, np.random.default_rng(i)).reward for i in range(20)})
    [0.0, 0.010000000000000009]
    """

    game: Game
    dra: DRA
    cumulative: NDArray[np.float64]
    aut_next: NDArray[np.int64]
    entry_class: NDArray[np.int8]
    starts: NDArray[np.int64]
    pruned: bool = False
    """Whether the rewards come from :func:`prune_marks`."""

    @staticmethod
    def build(game: Game, dra: DRA, prune: bool = False) -> ProductEnvironment:
        """Tabulate the automaton on the game's letters and the sampler's cumulative sums.

        With ``prune`` the rewards and discounts come from :func:`prune_marks` (same accepted
        runs, a closer surrogate); by default from the automaton's own marks, exactly as the
        product (``secplan.verify.problem.product``) and the model-based surrogate solver read them.
        """
        dst, marks = dra.tabulate(game.letters)
        if prune:
            marks = prune_marks(dst, marks, dra.num_pairs)
        Q, L = dra.num_states, len(game.letters)
        P = max(dra.num_pairs, 1)
        cls = np.zeros((P, Q, L), dtype=np.int8)
        for p in range(dra.num_pairs):
            in_c = (marks & fin_bit(p)) != 0
            in_b = (marks & inf_bit(p)) != 0
            cls[p][in_b] = IN_B
            cls[p][in_c] = IN_C  # C wins over B
        # cumulative probabilities within each row
        cum = np.cumsum(game.probability)
        first = game.entry_start[:-1]
        offset = np.repeat(np.concatenate([[0.0], cum])[first], np.diff(game.entry_start))
        cumulative = cum - offset
        starts = np.flatnonzero(game.owner == Owner.CONTROLLER).astype(np.int64)
        if starts.size == 0:
            raise ValueError("the game has no controller state to start an episode from")
        for a in (cumulative, dst, cls, starts):
            a.setflags(write=False)
        return ProductEnvironment(game, dra, cumulative, dst, cls, starts, bool(prune))

    # -- sizes -----------------------------------------------------------------
    @property
    def num_pairs(self) -> int:
        """Number of pairs the learner distinguishes (at least 1)."""
        return int(self.entry_class.shape[0])

    @property
    def num_aut_states(self) -> int:
        return self.dra.num_states

    # -- sampling ----------------------------------------------------------------
    def reset(self, rng: UniformSource, start: tuple[int, int] | None = None) -> tuple[int, int]:
        """A start ``(game state, automaton state)``: ``start`` if given, else a uniformly random
        controller state (a random cell, for grids) and a uniformly random automaton state, as
        the paper's episodes start."""
        if start is not None:
            s, q = int(start[0]), int(start[1])
            if not 0 <= s < self.game.num_states or not 0 <= q < self.dra.num_states:
                raise ValueError(f"start {start} is not a (game state, automaton state) pair")
            return s, q
        s = int(self.starts[int(rng.random() * self.starts.size)])
        q = int(rng.random() * self.dra.num_states)
        return s, q

    def sample_entry(self, row: int, rng: UniformSource) -> int:
        """Draw an entry of game choice ``row`` (inverse of the cumulative sums; a Dirac choice
        draws nothing)."""
        lo, hi = int(self.game.entry_start[row]), int(self.game.entry_start[row + 1])
        e = lo
        if hi - lo > 1:
            u = rng.random() * self.cumulative[hi - 1]
            while e < hi - 1 and u >= self.cumulative[e]:
                e += 1
        return e

    def step(
        self,
        state: int,
        aut_state: int,
        choice: int,
        rng: UniformSource,
        discounts: Discounts = Discounts(),
        pair: int = 0,
    ) -> Transition:
        """Take local ``choice`` at product state ``(state, aut_state)`` (0 at nature states),
        draw the entry, advance the automaton and return the transition (see the module table)."""
        k = int(self.game.row_start[state + 1] - self.game.row_start[state])
        if not 0 <= choice < k:
            raise ValueError(f"{self.game.state_name(state)} has {k} choices; choice {choice} does not exist")
        e = self.sample_entry(int(self.game.row_start[state]) + choice, rng)
        nxt = int(self.game.successor[e])
        letter = int(self.game.letter[e])
        if letter == SILENT:
            return Transition(nxt, aut_state, 0.0, 1.0, False)
        c = int(self.entry_class[pair, aut_state, letter])
        rewards, discs = discounts.tables()
        return Transition(nxt, int(self.aut_next[aut_state, letter]), rewards[c], discs[c], True)

    @cached_property
    def direct_rows(self) -> NDArray[np.bool_]:
        """Player choices that move silently and surely to another player state (the grid
        controller's choices, which lead to the attacker's state): their backup target
        V(next, q) involves no sampling, so the learners may take it with learning rate 1."""
        g = self.game
        one = np.diff(g.entry_start) == 1
        first = g.entry_start[:-1]
        nxt = g.successor[first]
        out = (
            one
            & (g.letter[first] == SILENT)
            & (g.owner[g.choice_state] != Owner.NATURE)
            & (g.owner[nxt] != Owner.NATURE)
        )
        out.setflags(write=False)
        return out

    @cached_property
    def nature_cycles(self) -> bool:
        """Whether nature states can move among themselves forever (a cycle of nature states
        through entries of positive probability), so that a sampled walk may never return to a
        player state."""
        from scipy.sparse import csr_matrix
        from scipy.sparse.csgraph import connected_components

        g = self.game
        nat = g.owner == Owner.NATURE
        src = g.choice_state[g.entry_choice]
        keep = nat[src] & nat[g.successor] & (g.probability > 0)
        if not np.any(keep):
            return False
        if np.any(src[keep] == g.successor[keep]):
            return True
        S = g.num_states
        m = csr_matrix((np.ones(int(keep.sum())), (src[keep], g.successor[keep])), shape=(S, S))
        n, labels = connected_components(m, directed=True, connection="strong")
        return bool(np.any(np.bincount(labels, minlength=n) > 1))

    # -- the paper's attacker-turn skipping --------------------------------------
    @cached_property
    def accepting_sinks(self) -> NDArray[np.bool_]:
        """Automaton states from which every game letter loops back with a B-only mark of one
        pair: once there, every run is accepted (value 1)."""
        Q = self.dra.num_states
        loops = np.all(self.aut_next == np.arange(Q)[:, None], axis=1)
        sink = np.zeros(Q, dtype=bool)
        for p in range(self.num_pairs):
            sink |= loops & np.all(self.entry_class[p] == IN_B, axis=1)
        if self.dra.num_pairs == 0:
            sink[:] = False
        return sink

    def attacker_skip(self, attack: str = "attack") -> tuple[NDArray[np.bool_], NDArray[np.int64]]:
        """Where the paper skips the attacker's turn, and which choice it then plays.

        At attacker state s with the automaton in q the turn is skipped when some choice of s
        produces no letter with ``attack`` (the first such choice is the *forced* one: "no
        attack") and every other choice is a sure win for the controller: every first letter it
        can produce (following silent entries through nature states) takes q to an accepting
        sink. For the grid: every letter ``L(x) ∪ {attack}`` (with or without ``anomaly``) an
        attack can produce completes the IDS. Removing sure wins of the controller from the
        attacker's options does not change any value.

        Returns
        -------
        skip : bool (S, Q)
        forced : int64 (S,)
            Local index of the no-attack choice of every attacker state (-1 where none).
        """
        cache = self.__dict__.setdefault("_skip_cache", {})
        if attack not in cache:
            cache[attack] = self._attacker_skip(attack)
        return cache[attack]

    def _attacker_skip(self, attack: str) -> tuple[NDArray[np.bool_], NDArray[np.int64]]:
        g = self.game
        S, Q = g.num_states, self.dra.num_states
        skip = np.zeros((S, Q), dtype=bool)
        forced = np.full(S, -1, dtype=np.int64)
        if attack not in g.ap:
            return skip, forced
        has_attack = np.array([attack in l for l in g.letters], dtype=bool)
        sinks = self.accepting_sinks

        def first_letters(row: int, depth: int = 0) -> set[int] | None:
            """Letters of the first lettered entries after ``row``; None if a player state can
            be reached silently (the round is not over)."""
            out: set[int] = set()
            for e in g.entries(row):
                if g.probability[e] <= 0:
                    continue
                l = int(g.letter[e])
                if l != SILENT:
                    out.add(l)
                    continue
                t = int(g.successor[e])
                if g.owner[t] != Owner.NATURE or depth > S:
                    return None
                sub = first_letters(int(g.row_start[t]), depth + 1)
                if sub is None:
                    return None
                out |= sub
            return out

        for s in np.flatnonzero(g.owner == Owner.ATTACKER):
            rows = list(g.choices(int(s)))
            letters = [first_letters(r) for r in rows]
            no_attack = [k for k, ls in enumerate(letters) if ls is not None and not any(has_attack[l] for l in ls)]
            if not no_attack:
                continue
            f = no_attack[0]
            forced[s] = f
            others = [ls for k, ls in enumerate(letters) if k != f]
            for q in range(Q):
                skip[s, q] = all(ls is not None and all(sinks[self.aut_next[q, l]] for l in ls) for ls in others)
        skip.setflags(write=False)
        forced.setflags(write=False)
        return skip, forced
