"""Turn-based stochastic games in Storm's sparse layout (docs/semantics.md §1).

A game has states owned by the controller, the attacker or nature. State ``s`` owns the
contiguous block of choices (rows) ``row_start[s]:row_start[s+1]``; choice ``r`` has an action
name and a distribution over successors stored as CSR entries ``entry_start[r]:entry_start[r+1]``.
Every entry carries a letter (an index into :attr:`Game.letters`, a table of frozensets of
atomic propositions) or is silent (letter index ``SILENT`` = -1). Nature states have exactly
one choice.

Games are immutable: build them with :class:`GameBuilder`, which validates on :meth:`build`.

References
----------
Storm's sparse models (row groups, ``state_player_indications``); Bozkurt, Wang, Pajic,
"Secure Planning Against Stealthy Attacks via Model-Free Reinforcement Learning", ICRA 2021,
Definition 1 (the state-labelled special case).
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from secplan.errors import InputError
from secplan.models.sparse import SparseLayout

__all__ = [
    "Owner",
    "SILENT",
    "Game",
    "GameBuilder",
    "GameValidationError",
    "step",
]

SILENT = -1
"""Letter index of a silent entry: the automaton does not advance on it."""

PROBABILITY_TOLERANCE = 1e-9


class Owner(enum.IntEnum):
    """Who picks the choice at a state."""

    CONTROLLER = 0
    ATTACKER = 1
    NATURE = 2


class GameValidationError(InputError):
    """A game violates one of the rules of docs/semantics.md §1; the message names the state (and choice)."""


@dataclass(frozen=True, eq=False)
class Game(SparseLayout):
    """An immutable turn-based stochastic game (see the module docstring for the layout).

    Attributes
    ----------
    owner : int8 array (S,)
        :class:`Owner` of every state.
    row_start : int64 array (S+1,)
        Choices of state ``s`` are rows ``row_start[s]:row_start[s+1]``.
    action : int32 array (R,)
        Action of every choice, an index into ``action_names``.
    entry_start : int64 array (R+1,)
        Entries of choice ``r`` are ``entry_start[r]:entry_start[r+1]``.
    successor : int64 array (E,)
        Successor state of every entry.
    probability : float64 array (E,)
        Probability of every entry.
    letter : int32 array (E,)
        Letter of every entry, an index into ``letters``, or ``SILENT``.
    letters : tuple of frozenset of str
        The distinct letters.
    ap : tuple of str
        Atomic-proposition names (every letter is a subset).
    action_names : tuple of str
    initial : int64 array
        Initial state(s).
    player_names : tuple of str
        Display names of controller, attacker and nature.
    state_names : tuple of str or None
        Optional display names of the states.
    """

    owner: NDArray[np.int8]
    row_start: NDArray[np.int64]
    action: NDArray[np.int32]
    entry_start: NDArray[np.int64]
    successor: NDArray[np.int64]
    probability: NDArray[np.float64]
    letter: NDArray[np.int32]
    letters: tuple[frozenset[str], ...]
    ap: tuple[str, ...]
    action_names: tuple[str, ...]
    initial: NDArray[np.int64]
    player_names: tuple[str, str, str] = ("controller", "attacker", "nature")
    state_names: tuple[str, ...] | None = None
    _choice_state: NDArray[np.int64] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("owner", "row_start", "action", "entry_start", "successor", "probability", "letter", "initial"):
            arr = getattr(self, name)
            arr.setflags(write=False)
        cs = np.repeat(np.arange(self.num_states, dtype=np.int64), np.diff(self.row_start))
        cs.setflags(write=False)
        object.__setattr__(self, "_choice_state", cs)

    # -- sizes -----------------------------------------------------------------
    @property
    def num_states(self) -> int:
        return int(self.owner.shape[0])

    @property
    def choice_state(self) -> NDArray[np.int64]:
        """The state that owns every choice (R,) (cached)."""
        return self._choice_state

    @property
    def num_choices_of(self) -> NDArray[np.int64]:
        """Number of choices of every state (S,)."""
        return np.diff(self.row_start)

    def choices(self, state: int) -> range:
        """The rows of ``state``."""
        return range(int(self.row_start[state]), int(self.row_start[state + 1]))

    def entries(self, choice: int) -> range:
        """The entries of ``choice``."""
        return range(int(self.entry_start[choice]), int(self.entry_start[choice + 1]))

    def letter_of(self, entry: int) -> frozenset[str] | None:
        """The letter of an entry, or ``None`` if it is silent."""
        k = int(self.letter[entry])
        return None if k == SILENT else self.letters[k]

    def state_name(self, state: int) -> str:
        return self.state_names[state] if self.state_names is not None else f"state {state}"

    def counts(self) -> dict[str, int]:
        """Sizes by owner, for summaries."""
        return {
            "states": self.num_states,
            "controller": int(np.sum(self.owner == Owner.CONTROLLER)),
            "attacker": int(np.sum(self.owner == Owner.ATTACKER)),
            "nature": int(np.sum(self.owner == Owner.NATURE)),
            "choices": self.num_choices,
            "entries": self.num_entries,
        }

    def digest(self) -> str:
        """A SHA-256 of the game's structure (for manifests)."""
        h = hashlib.sha256()
        for name in ("owner", "row_start", "action", "entry_start", "successor", "probability", "letter", "initial"):
            h.update(np.ascontiguousarray(getattr(self, name)).tobytes())
        h.update(repr((self.letters and [sorted(l) for l in self.letters], self.ap, self.action_names)).encode())
        return h.hexdigest()

    def replace(self, **changes: Any) -> Game:
        """A copy with some fields replaced (validated again)."""
        g = dataclasses.replace(self, **changes)
        validate(g)
        return g


def validate(game: Game) -> None:
    """Check the rules of docs/semantics.md §1; raise :class:`GameValidationError` naming the state."""
    S, R, E = game.num_states, game.num_choices, game.num_entries
    name = game.state_name
    if game.row_start.shape != (S + 1,) or game.row_start[0] != 0:
        raise GameValidationError("row_start must have one entry per state plus one, starting at 0")
    if game.entry_start.shape != (R + 1,) or game.entry_start[0] != 0:
        raise GameValidationError("entry_start must have one entry per choice plus one, starting at 0")
    for arr, what in ((game.successor, "successor"), (game.probability, "probability"), (game.letter, "letter")):
        if arr.shape != (E,):
            raise GameValidationError(f"{what} must have one entry per (choice, successor) pair")
    if game.state_names is not None and len(game.state_names) != S:
        raise GameValidationError(f"state_names has {len(game.state_names)} names for {S} states")
    if len(game.player_names) != 3:
        raise GameValidationError(f"player_names must name controller, attacker and nature, not {game.player_names!r}")
    if game.action.shape != (R,):
        raise GameValidationError("action must have one entry per choice")
    if np.any(game.owner < 0) or np.any(game.owner > 2):
        bad = int(np.flatnonzero((game.owner < 0) | (game.owner > 2))[0])
        raise GameValidationError(f"{name(bad)}: owner {int(game.owner[bad])} is not controller, attacker or nature")
    nchoice = np.diff(game.row_start)
    if np.any(nchoice < 0):
        raise GameValidationError("row_start must be non-decreasing")
    if np.any(nchoice == 0):
        bad = int(np.flatnonzero(nchoice == 0)[0])
        raise GameValidationError(f"{name(bad)} has no choices")
    nat = (game.owner == Owner.NATURE) & (nchoice != 1)
    if np.any(nat):
        bad = int(np.flatnonzero(nat)[0])
        raise GameValidationError(f"{name(bad)} is a nature state with {int(nchoice[bad])} choices (must have exactly one)")
    nentry = np.diff(game.entry_start)
    cs = game.choice_state
    if np.any(nentry <= 0):
        bad = int(np.flatnonzero(nentry <= 0)[0])
        raise GameValidationError(f"{name(int(cs[bad]))}, choice {_choice_label(game, bad)}: empty distribution")
    ec = game.entry_choice
    p = game.probability
    badp = ~np.isfinite(p) | (p < 0)
    if np.any(badp):
        e = int(np.flatnonzero(badp)[0])
        r = int(ec[e])
        raise GameValidationError(
            f"{name(int(cs[r]))}, choice {_choice_label(game, r)}: probability {float(p[e])!r} is negative or NaN"
        )
    badsucc = (game.successor < 0) | (game.successor >= S)
    if np.any(badsucc):
        e = int(np.flatnonzero(badsucc)[0])
        r = int(ec[e])
        raise GameValidationError(
            f"{name(int(cs[r]))}, choice {_choice_label(game, r)}: successor {int(game.successor[e])} is out of range 0..{S - 1}"
        )
    sums = np.add.reduceat(p, game.entry_start[:-1]) if E else np.zeros(R)
    badsum = np.abs(sums - 1.0) > PROBABILITY_TOLERANCE
    if np.any(badsum):
        r = int(np.flatnonzero(badsum)[0])
        raise GameValidationError(
            f"{name(int(cs[r]))}, choice {_choice_label(game, r)}: probabilities sum to {float(sums[r])!r}, not 1"
        )
    badletter = (game.letter < SILENT) | (game.letter >= len(game.letters))
    if np.any(badletter):
        e = int(np.flatnonzero(badletter)[0])
        raise GameValidationError(f"{name(int(cs[int(ec[e])]))}: letter index {int(game.letter[e])} out of range")
    apset = set(game.ap)
    for k, l in enumerate(game.letters):
        extra = set(l) - apset
        if extra:
            raise GameValidationError(f"letter {sorted(l)} uses propositions {sorted(extra)} not in ap {list(game.ap)}")
    if np.any((game.action < 0) | (game.action >= len(game.action_names))):
        raise GameValidationError("action index out of range")
    if game.initial.size == 0:
        raise GameValidationError("the game has no initial state")
    if np.any((game.initial < 0) | (game.initial >= S)):
        raise GameValidationError(f"initial state {game.initial.tolist()} out of range 0..{S - 1}")
    _check_silent_cycles(game)


def _choice_label(game: Game, row: int) -> str:
    return f"{row - int(game.row_start[game.choice_state[row]])} ({game.action_names[int(game.action[row])]!r})"


def _check_silent_cycles(game: Game) -> None:
    """Reject a cycle made only of silent entries (the automaton would never advance)."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    silent = (game.letter == SILENT) & (game.probability > 0)
    if not np.any(silent):
        return
    src = game.choice_state[game.entry_choice[silent]]
    dst = game.successor[silent]
    S = game.num_states
    self_loop = src == dst
    if np.any(self_loop):
        s = int(src[self_loop][0])
        raise GameValidationError(f"{game.state_name(s)} has a silent self-loop: a cycle of silent entries")
    g = csr_matrix((np.ones(src.size), (src, dst)), shape=(S, S))
    ncomp, labels = connected_components(g, directed=True, connection="strong")
    if ncomp < S:
        sizes = np.bincount(labels, minlength=ncomp)
        s = int(np.flatnonzero(sizes[labels] > 1)[0])
        raise GameValidationError(f"{game.state_name(s)} lies on a cycle made only of silent entries")


class GameBuilder:
    """Build a :class:`Game` state by state.

    Examples
    --------
    >>> b = GameBuilder(ap=["goal"])
    >>> s0 = b.add_state(Owner.CONTROLLER, "start")
    >>> s1 = b.add_state(Owner.NATURE, "coin")
    >>> s2 = b.add_state(Owner.NATURE, "goal")
    >>> b.add_choice(s0, "flip", {s1: 1.0})            # silent by default
    >>> b.add_choice(s1, "toss", {s0: 0.5, s2: 0.5}, letter=frozenset())
    >>> b.add_choice(s2, "stay", {s2: 1.0}, letter={"goal"})
    >>> g = b.build(initial=s0)
    >>> g.counts()["states"], g.num_choices, g.num_entries
    (3, 3, 4)
    """

    def __init__(self, ap: Iterable[str] = ()) -> None:
        self._ap: list[str] = list(dict.fromkeys(ap))
        self._owner: list[int] = []
        self._names: list[str] = []
        self._choices: list[list[tuple[str, list[tuple[int, float, frozenset[str] | None]]]]] = []

    def add_state(self, owner: Owner | int, name: str | None = None) -> int:
        """Add a state; return its index."""
        self._owner.append(int(owner))
        self._names.append(name if name is not None else f"state {len(self._names)}")
        self._choices.append([])
        return len(self._owner) - 1

    def add_choice(
        self,
        state: int,
        action: str,
        distribution: Mapping[int, float] | Sequence[tuple[int, float]] | Sequence[tuple[int, float, Iterable[str] | None]],
        letter: Iterable[str] | None = None,
    ) -> None:
        """Add a choice to ``state``.

        ``distribution`` maps successors to probabilities; all its entries get ``letter``
        (``None``: silent). For a letter per entry pass triples ``(successor, prob, letter)``.
        """
        if not 0 <= state < len(self._owner):
            raise GameValidationError(f"add_choice: state {state} does not exist")
        items: list[tuple[int, float] | tuple[int, float, Iterable[str] | None]] = (
            list(distribution.items()) if isinstance(distribution, Mapping) else list(distribution))
        entries = []
        for item in items:
            if len(item) == 3:
                t, p, l = item
            else:
                (t, p), l = item, letter
            lf = None if l is None else frozenset(l)
            if lf is not None:
                for a in sorted(lf):
                    if a not in self._ap:
                        self._ap.append(a)
            entries.append((int(t), float(p), lf))
        self._choices[state].append((action, entries))

    def build(self, initial: int | Iterable[int] = 0, player_names: tuple[str, str, str] | None = None) -> Game:
        """Validate and freeze."""
        S = len(self._owner)
        letters: dict[frozenset[str], int] = {}
        actions: dict[str, int] = {}
        row_start = [0]
        entry_start = [0]
        act, succ, prob, let = [], [], [], []
        for s in range(S):
            for a, entries in self._choices[s]:
                act.append(actions.setdefault(a, len(actions)))
                for t, p, l in entries:
                    succ.append(t)
                    prob.append(p)
                    let.append(SILENT if l is None else letters.setdefault(l, len(letters)))
                entry_start.append(len(succ))
            row_start.append(len(act))
        init = np.atleast_1d(np.asarray(initial if isinstance(initial, (int, np.integer)) else list(initial), dtype=np.int64))
        g = Game(
            owner=np.asarray(self._owner, dtype=np.int8),
            row_start=np.asarray(row_start, dtype=np.int64),
            action=np.asarray(act, dtype=np.int32),
            entry_start=np.asarray(entry_start, dtype=np.int64),
            successor=np.asarray(succ, dtype=np.int64),
            probability=np.asarray(prob, dtype=np.float64),
            letter=np.asarray(let, dtype=np.int32),
            letters=tuple(letters),
            ap=tuple(self._ap),
            action_names=tuple(actions),
            initial=init,
            player_names=player_names or ("controller", "attacker", "nature"),
            state_names=tuple(self._names),
        )
        validate(g)
        return g


def step(game: Game, state: int, choice: int, rng: np.random.Generator) -> tuple[int, frozenset[str] | None]:
    """Draw a successor of ``state`` under its local ``choice`` and the entry's letter.

    ``choice`` is the local index 0..k-1 among the state's choices. Returns
    ``(successor, letter)`` with ``letter`` ``None`` for a silent entry.

    Examples
    --------
    >>> b = GameBuilder()
    >>> s = b.add_state(Owner.NATURE); t = b.add_state(Owner.NATURE)
    >>> b.add_choice(s, "go", {t: 1.0}, letter={"p"}); b.add_choice(t, "go", {s: 1.0}, letter=())
    >>> step(b.build(), 0, 0, np.random.default_rng(0))
    (1, frozenset({'p'}))
    """
    k = int(game.row_start[state + 1] - game.row_start[state])
    if not 0 <= choice < k:
        raise ValueError(f"{game.state_name(state)} has {k} choices; choice {choice} does not exist")
    row = int(game.row_start[state]) + choice
    lo, hi = int(game.entry_start[row]), int(game.entry_start[row + 1])
    cum = np.cumsum(game.probability[lo:hi])
    e = lo + min(int(np.searchsorted(cum, rng.random() * cum[-1], side="right")), hi - lo - 1)
    return int(game.successor[e]), game.letter_of(e)
