"""Minimax-Q hyperparameters and their schedules (the paper's defaults: docs/semantics.md §2.1).

Learning rate and exploration fall linearly per episode k, as in the reference implementation:
``alpha_k = max(alpha_start - k * alpha_decay, alpha_end)`` (0.5 to 0.05 with decay 2**-15), and
the same for epsilon; ``alpha_floor_at`` (a fraction of the episodes) sets the decay so that alpha
reaches ``alpha_end`` there (the same for epsilon). Discount annealing (optional) starts from
smaller discounts and raises them to the final ones over the first ``anneal_episodes`` episodes
(0: all of them): linearly (``anneal="linear"``, as the paper) or geometrically
(``anneal="geometric"``: log(1 - gamma) moves linearly, for each of the three discounts, so the
table stays contractive while 1 - gamma falls by orders of magnitude).

All schedules are computed here, vectorised over a range of episodes (:meth:`MinimaxQConfig.schedule`);
the reference loop and the numba kernel both read these arrays, so they see the same floats.

Presets (:meth:`MinimaxQConfig.preset`): ``paper`` is the paper's recipe (the defaults);
``certified`` the recipe that the quality benchmark
(``benchmarks/learner.py --quality``) certifies near-optimal: counterfactual updates, geometric
annealing of 1 - gamma from 1e-3 to 2e-6 over the whole run, alpha falling to 0.005, a snapshot
at 1 - gamma = 1e-5, the average of the table over the last quarter (Polyak-Ruppert) and the
loop-safe ``progress`` extraction (``secplan.learning.extraction.attractor``).

References
----------
Bozkurt, Wang, Pajic, ICRA 2021, Section V (gamma = 0.999, gamma_B = 0.99, gamma_C = 0.9,
2^19 episodes of 2^10 steps, alpha and epsilon from 0.5 to 0.05); Bozkurt et al.,
"Control Synthesis from Linear Temporal Logic Specifications using Model-Free Reinforcement
Learning", ICRA 2020 (discount annealing, several Rabin pairs); Even-Dar and Mansour, "Learning
Rates for Q-learning", JMLR 5, 2003 (convergence time polynomial in 1 / (1 - gamma): anneal rather
than start at a discount near 1, and let alpha fall); Hahn, Perez, Schewe, Somenzi, Trivedi,
Wojtczak, "Model-Free Reinforcement Learning for Stochastic Parity Games", CONCUR 2020 (optimal
strategies of the discounted surrogate are optimal below a game-dependent 1 - gamma).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from secplan.models.casestudies import PAPER_DISCOUNTS, PAPER_HYPERPARAMETERS
from secplan.models.spec import kind_name
from secplan.errors import InputError
from secplan.learning.sampler import Discounts

__all__ = ["MinimaxQConfig", "resolve_config", "linear_decay", "PRESETS", "ANNEALS", "EXTRACTIONS", "Option",
           "OPTIONS", "OPTIONS_BY_NAME", "OPTION_KINDS", "option_changes", "DEFAULT_PRESET"]

ANNEALS = ("linear", "geometric")
EXTRACTIONS = ("greedy", "snapshot", "lex", "progress")


def linear_decay(k: int, start: float, end: float, decay: float) -> float:
    """``max(start - k * decay, end)``: the paper's schedule for alpha and epsilon.

    Examples
    --------
    >>> linear_decay(0, 0.5, 0.05, 2**-15), linear_decay(2**14, 0.5, 0.05, 2**-15)
    (0.5, 0.05)
    >>> linear_decay(2**13, 0.5, 0.05, 2**-15)
    0.25
    """
    return max(start - k * decay, end)


@dataclass(frozen=True)
class MinimaxQConfig:
    """Everything that fixes a minimax-Q run besides the model and the seed.

    Examples
    --------
    >>> c = MinimaxQConfig()
    >>> c.episodes == 2**19, c.steps == 2**10, c.alpha(0), c.epsilon(10**6)
    (True, True, 0.5, 0.05)
    >>> a = MinimaxQConfig(anneal_from=Discounts(0.99, 0.9, 0.9), anneal_episodes=100)
    >>> round(a.discounts(50).gamma_B, 12), a.discounts(100).gamma_B
    (0.945, 0.99)
    """

    # the defaults are the paper's (models.casestudies.PAPER_HYPERPARAMETERS, written once there)
    episodes: int = PAPER_HYPERPARAMETERS.episodes
    """Number of episodes K."""
    steps: int = PAPER_HYPERPARAMETERS.steps
    """Time steps (lettered entries, i.e. rounds) per episode T."""
    final: Discounts = Discounts(*PAPER_DISCOUNTS)
    """gamma, gamma_B, gamma_C (Prop. 1)."""
    alpha_start: float = PAPER_HYPERPARAMETERS.alpha_start
    alpha_end: float = PAPER_HYPERPARAMETERS.alpha_end
    alpha_decay: float = PAPER_HYPERPARAMETERS.alpha_decay
    epsilon_start: float = PAPER_HYPERPARAMETERS.epsilon_start
    epsilon_end: float = PAPER_HYPERPARAMETERS.epsilon_end
    epsilon_decay: float = PAPER_HYPERPARAMETERS.epsilon_decay
    direct_moves: bool = True
    """Back up player choices that move silently and surely to a player state
    (``ProductEnvironment.direct_rows``; the grid controller's) with learning rate 1: their
    target is exact, so this is the paper's joint max-min table without its lag."""
    counterfactual: bool = False
    """Replay every game sample from every automaton state (not in the paper; see
    ``secplan.learning.minimax_q``)."""
    random_ties: bool = True
    """Break ties between greedy choices uniformly at random while learning (else: lowest index)."""
    anneal_from: Discounts | None = None
    """Discount annealing: the discounts at episode 0 (None: no annealing)."""
    anneal_episodes: int = 0
    """Episodes over which the discounts rise from ``anneal_from`` to ``final`` (0: all episodes)."""
    anneal: str = "linear"
    """``linear``: each discount moves linearly (Bozkurt et al. 2020); ``geometric``: each
    log(1 - discount) moves linearly (Even-Dar and Mansour 2003: the learning time grows with
    1 / (1 - gamma), so the table learns at small horizons first and keeps contracting)."""
    alpha_floor_at: float | None = None
    """If set, alpha falls linearly from ``alpha_start`` to ``alpha_end`` over this fraction of
    the episodes (it replaces ``alpha_decay``; Even-Dar and Mansour 2003: a rate that falls to a
    small floor; measured with ``benchmarks/learner.py --quality``, README "Learning")."""
    epsilon_floor_at: float | None = None
    """The same for epsilon (replaces ``epsilon_decay``)."""
    snapshots: tuple[float, ...] = ()
    """Values of 1 - gamma at which ``secplan.learning.run.learn`` keeps a copy of the table (the first
    episode whose annealed 1 - gamma is at or below the value; the end of the run if never):
    tie-breakers for the ``snapshot`` and ``lex`` extractions (``secplan.learning.extraction.lexicographic``)."""
    extract: str = "greedy"
    """How ``secplan.learning.run.learn`` turns the table into the controller it writes: ``greedy``
    (``secplan.learning.extraction.greedy``), ``snapshot`` (greedy of the first snapshot), ``lex`` (near-ties of
    the final table broken by the first snapshot, ``secplan.learning.extraction.lexicographic``) or ``progress``
    (loop-safe, no tuning: ``secplan.learning.extraction.attractor``)."""
    lex_tau: float = 0.005
    """Near-tie width of the ``lex`` extraction."""
    average_from: float | None = None
    """If set, ``secplan.learning.run.learn`` also keeps the running average of the table over the
    episodes after this fraction of the run (Polyak-Ruppert averaging: the noise of a constant
    small learning rate averages out), updated every ``average_every`` episodes; the
    ``snapshot``/``lex``/``progress`` extractions then read the average instead of the final
    table (``greedy`` always reads the final table). Polyak and Juditsky, SIAM J. Control Optim.
    30, 1992."""
    average_every: int = 32
    """Episodes between two updates of the average."""
    preset_name: str = ""
    """The preset this configuration was made from (informational, recorded in manifests)."""
    skip_attacker: bool = False
    """The paper's attacker-turn skipping where every attack completes the IDS."""
    attack_ap: str = "attack"
    """The proposition that marks an attack (for ``skip_attacker``)."""
    multi_pair: bool = False
    """Several Rabin pairs: the pair index joins the state (a lower bound, see ``minimax_q``)."""
    prune_marks: bool = False
    """Rewards and discounts from ``secplan.learning.sampler.prune_marks`` (same language, fewer C
    edges); build the environment with ``ProductEnvironment.build(game, dra, prune=True)``."""
    threads: int = 1
    """Worker threads of the kernel; above 1 they share the table without locks (not
    reproducible bit for bit, see ``secplan.learning.kernel.run_fast``)."""

    def __post_init__(self) -> None:
        if self.episodes < 0 or self.steps < 1:
            raise InputError(f"episodes ({self.episodes}) must be >= 0 and steps ({self.steps}) >= 1")
        for name in ("alpha_start", "alpha_end", "epsilon_start", "epsilon_end"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise InputError(f"{name} = {v!r} must lie in [0, 1]")
        if self.threads < 1:
            raise InputError(f"threads = {self.threads} must be at least 1")
        if self.anneal_episodes < 0:
            raise InputError(f"anneal_episodes = {self.anneal_episodes} must be >= 0 (0: all episodes)")
        if self.anneal_from is not None and self.anneal_episodes < 1 and self.episodes < 1:
            raise InputError("discount annealing needs anneal_episodes >= 1 or episodes >= 1")
        if self.anneal not in ANNEALS:
            raise InputError(f"anneal = {self.anneal!r}: one of {', '.join(ANNEALS)}")
        if self.anneal == "geometric" and self.anneal_from is not None:
            for name in ("gamma", "gamma_B", "gamma_C"):
                if getattr(self.anneal_from, name) >= 1.0 or getattr(self.final, name) >= 1.0:
                    raise InputError(f"geometric annealing needs {name} < 1 at both ends")
        for name in ("alpha_floor_at", "epsilon_floor_at"):
            v = getattr(self, name)
            if v is not None and not 0.0 < v <= 1.0:
                raise InputError(f"{name} = {v!r} must lie in (0, 1]")
        if any(not 0.0 < x < 1.0 for x in self.snapshots):
            raise InputError(f"snapshots = {self.snapshots!r}: values of 1 - gamma in (0, 1)")
        if self.extract not in EXTRACTIONS:
            raise InputError(f"extract = {self.extract!r}: one of {', '.join(EXTRACTIONS)}")
        if self.extract in ("snapshot", "lex") and not self.snapshots:
            raise InputError(f"extract = {self.extract!r} needs at least one snapshot")
        if self.average_from is not None and not 0.0 <= self.average_from < 1.0:
            raise InputError(f"average_from = {self.average_from!r} must lie in [0, 1)")
        if self.average_every < 1:
            raise InputError(f"average_every = {self.average_every} must be at least 1")
        if not self.lex_tau >= 0.0:
            raise InputError(f"lex_tau = {self.lex_tau!r} must be >= 0")

    # -- presets ------------------------------------------------------------------------------
    @staticmethod
    def preset(name: str, **changes: Any) -> MinimaxQConfig:
        """The configuration of preset ``name`` (``PRESETS``), with ``changes`` on top.

        ``paper`` is the paper's recipe, exactly the defaults (the same table, bit for bit);
        ``certified`` the near-optimal recipe (see the module docstring and ``PRESETS``).

        Examples
        --------
        >>> MinimaxQConfig.preset("paper") == MinimaxQConfig(preset_name="paper")
        True
        >>> c = MinimaxQConfig.preset("certified", episodes=100)
        >>> c.counterfactual, c.anneal, c.extract, c.episodes, c.anneal_episodes
        (True, 'geometric', 'progress', 100, 0)
        """
        if name not in PRESETS:
            raise InputError(f"unknown preset {name!r}: one of {', '.join(PRESETS)}")
        return MinimaxQConfig(**{**PRESETS[name], "preset_name": name, **changes})

    # -- schedules ------------------------------------------------------------------------------
    @property
    def alpha_decay_used(self) -> float:
        """The per-episode decay of alpha: ``alpha_decay``, or the one ``alpha_floor_at`` implies."""
        return _decay(self.alpha_start, self.alpha_end, self.alpha_decay, self.alpha_floor_at, self.episodes)

    @property
    def epsilon_decay_used(self) -> float:
        """The per-episode decay of epsilon (see :attr:`alpha_decay_used`)."""
        return _decay(self.epsilon_start, self.epsilon_end, self.epsilon_decay, self.epsilon_floor_at, self.episodes)

    @property
    def anneal_episodes_used(self) -> int:
        """Episodes of discount annealing (``anneal_episodes``, or all when it is 0)."""
        return self.anneal_episodes if self.anneal_episodes > 0 else self.episodes

    def schedule(self, k0: int, k1: int) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Alpha, epsilon and the discounts (gamma, gamma_B, gamma_C) of episodes ``k0 .. k1 - 1``.

        The one implementation of the schedules: the reference loop and the kernel read it.

        Returns
        -------
        alpha, epsilon : float64 (k1 - k0,)
        discounts : float64 (k1 - k0, 3)

        Examples
        --------
        >>> c = MinimaxQConfig(episodes=4, anneal_from=Discounts(0.9, 0.9, 0.9),
        ...                    final=Discounts(0.999, 0.999, 0.999), anneal="geometric")
        >>> a, e, d = c.schedule(0, 5)
        >>> float(a[0]), (1 - d[:, 0]).round(6).tolist()
        (0.5, [0.1, 0.031623, 0.01, 0.003162, 0.001])
        """
        k = np.arange(int(k0), int(k1), dtype=np.int64)
        alpha = np.maximum(self.alpha_start - k * self.alpha_decay_used, self.alpha_end)
        epsilon = np.maximum(self.epsilon_start - k * self.epsilon_decay_used, self.epsilon_end)
        f = np.array([self.final.gamma, self.final.gamma_B, self.final.gamma_C])
        disc = np.tile(f, (k.size, 1))
        a = self.anneal_from
        if a is not None:
            A = self.anneal_episodes_used
            on = k < A
            w = (k[on] / A)[:, None]
            g0 = np.array([a.gamma, a.gamma_B, a.gamma_C])
            if self.anneal == "linear":
                disc[on] = g0 + (f - g0) * w
            else:  # log(1 - g) linear in k
                l0, l1 = np.log1p(-g0), np.log1p(-f)
                disc[on] = -np.expm1(l0 + (l1 - l0) * w)
        return alpha, epsilon, disc

    def alpha(self, k: int) -> float:
        """Learning rate in episode k."""
        return float(self.schedule(k, k + 1)[0][0])

    def epsilon(self, k: int) -> float:
        """Exploration rate in episode k."""
        return float(self.schedule(k, k + 1)[1][0])

    def discounts(self, k: int) -> Discounts:
        """The discounts in episode k (annealed, or the final ones)."""
        if self.anneal_from is None or k >= self.anneal_episodes_used:
            return self.final
        d = self.schedule(k, k + 1)[2][0]
        return Discounts(float(d[0]), float(d[1]), float(d[2]))

    def snapshot_episodes(self) -> list[int]:
        """For each of ``snapshots``, the episode before which the table is copied: the first
        whose 1 - gamma is at or below the value, up to rounding (``episodes`` if none is).

        Examples
        --------
        >>> c = MinimaxQConfig(episodes=4, anneal_from=Discounts(0.9, 0.9, 0.9),
        ...                    final=Discounts(0.999, 0.999, 0.999), anneal="geometric",
        ...                    snapshots=(0.01, 1e-4))
        >>> c.snapshot_episodes()
        [2, 4]
        """
        if not self.snapshots:
            return []
        g = self.schedule(0, self.episodes)[2][:, 0]
        out = []
        for x in self.snapshots:
            hit = np.flatnonzero(1.0 - g <= x * (1.0 + 1e-9))  # a value the schedule meets exactly
            out.append(int(hit[0]) if hit.size else int(self.episodes))
        return out

    def replace(self, **changes: Any) -> MinimaxQConfig:
        return dataclasses.replace(self, **changes)

    def average_episodes(self) -> list[int]:
        """The episode counts after which the average is updated (empty without averaging):
        every ``average_every`` episodes after ``average_from * episodes``, and at the end.

        Examples
        --------
        >>> MinimaxQConfig(episodes=100, average_from=0.75, average_every=10).average_episodes()
        [85, 95, 100]
        """
        if self.average_from is None or self.episodes < 1:
            return []
        a0 = int(self.average_from * self.episodes)
        marks = list(range(a0 + self.average_every, self.episodes, self.average_every))
        return marks + [self.episodes]

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready description (for manifests): every field, resolved."""
        d = dataclasses.asdict(self)
        d["snapshots"] = list(self.snapshots)
        return d

    def resolved(self) -> dict[str, Any]:
        """:meth:`to_dict` plus the schedules' derived numbers (decays, annealing length,
        snapshot episodes): what a run's manifest records."""
        return {
            **self.to_dict(),
            "alpha_decay_used": self.alpha_decay_used,
            "epsilon_decay_used": self.epsilon_decay_used,
            "anneal_episodes_used": self.anneal_episodes_used if self.anneal_from is not None else 0,
            "snapshot_episodes": self.snapshot_episodes(),
        }

    @staticmethod
    def from_dict(d: dict[str, Any]) -> MinimaxQConfig:
        names = {f.name for f in dataclasses.fields(MinimaxQConfig)}
        d = {k: v for k, v in d.items() if k in names}
        d["final"] = Discounts(**d["final"])
        if d.get("anneal_from") is not None:
            d["anneal_from"] = Discounts(**d["anneal_from"])
        if "snapshots" in d:
            d["snapshots"] = tuple(float(x) for x in d["snapshots"])
        return MinimaxQConfig(**d)

    @staticmethod
    def from_hyperparameters(h: Any, **changes: Any) -> MinimaxQConfig:
        """From a ``secplan.models.casestudies.Hyperparameters`` (fields gamma, gamma_B, gamma_C,
        episodes, steps, and where present the alpha/epsilon schedule)."""
        kw: dict[str, Any] = {}
        if all(hasattr(h, n) for n in ("gamma", "gamma_B", "gamma_C")):
            kw["final"] = Discounts(float(h.gamma), float(h.gamma_B), float(h.gamma_C))
        for name in ("episodes", "steps"):
            if hasattr(h, name):
                kw[name] = int(getattr(h, name))
        for name in ("alpha_start", "alpha_end", "alpha_decay", "epsilon_start", "epsilon_end", "epsilon_decay"):
            if hasattr(h, name):
                kw[name] = float(getattr(h, name))
        kw.update(changes)
        return MinimaxQConfig(**kw)


def resolve_config(preset: str, hyper: Any = None, *, multi_pair: bool = False, **changes: Any) -> MinimaxQConfig:
    """The configuration of a learning run: the one resolver that ``secplan learn``, sweeps and
    ``secplan reproduce`` call.

    ``preset`` is a name of ``PRESETS``. ``paper`` starts from the model's hyperparameters
    ``hyper`` (a ``secplan.models.casestudies.Hyperparameters``; the paper's defaults when None), as the
    paper's recipe was before presets existed; every other preset from its own fields. The
    ``changes`` (fields of :class:`MinimaxQConfig`) go on top, and ``multi_pair`` says whether
    the product has several Rabin pairs. The ``paper`` preset does not anneal: given
    ``anneal_from`` it anneals over half the episodes unless ``anneal_episodes`` is given, and
    ``anneal_episodes`` without ``anneal_from`` is refused.

    Examples
    --------
    >>> resolve_config("paper") == MinimaxQConfig.preset("paper")
    True
    >>> c = resolve_config("paper", episodes=100, anneal_from=Discounts(0.9, 0.9, 0.9))
    >>> c.anneal_episodes, resolve_config("certified", episodes=100).anneal_episodes
    (50, 0)
    """
    if preset not in PRESETS:
        raise InputError(f"unknown preset {preset!r}: one of {', '.join(PRESETS)}")
    if preset != "paper":
        return MinimaxQConfig.preset(preset).replace(multi_pair=multi_pair, **changes)
    if "anneal_episodes" in changes and changes.get("anneal_from") is None:
        raise InputError("anneal_episodes: the paper preset does not anneal; give anneal_from "
                         "(the discounts annealing starts from)")
    base = (MinimaxQConfig.preset("paper") if hyper is None
            else MinimaxQConfig.from_hyperparameters(hyper, preset_name="paper"))
    if changes.get("anneal_from") is not None and "anneal_episodes" not in changes:
        changes["anneal_episodes"] = max(1, int(changes.get("episodes", base.episodes)) // 2)
    return base.replace(multi_pair=multi_pair, **changes)


def _decay(start: float, end: float, decay: float, floor_at: float | None, episodes: int) -> float:
    """Per-episode decay: ``decay``, or the one that reaches ``end`` at ``floor_at * episodes``."""
    if floor_at is None:
        return decay
    return (start - end) / max(floor_at * episodes, 1.0)


PRESETS: dict[str, dict[str, Any]] = {
    "paper": {},
    "certified": {
        "episodes": 2**15,
        "steps": 2**10,
        "final": Discounts(1.0 - 2e-6, 0.99, 0.9),
        "anneal_from": Discounts(*PAPER_DISCOUNTS),
        "anneal_episodes": 0,
        "anneal": "geometric",
        "alpha_start": 0.5,
        "alpha_end": 0.005,
        "alpha_floor_at": 0.75,
        "epsilon_start": 0.5,
        "epsilon_end": 0.05,
        "epsilon_floor_at": 0.45,
        "counterfactual": True,
        "snapshots": (1e-5,),
        "extract": "progress",
        "average_from": 0.75,
    },
}
"""Preset name -> the fields it sets (everything else keeps the paper's default)."""

DEFAULT_PRESET = "certified"
"""The preset of ``secplan learn`` and of a sweep cell that names none."""


# -- the options a user may set ---------------------------------------------------------------
INT64_MAX = 2**63 - 1
"""The largest integer option (the kernel counts in int64)."""

OPTION_KINDS = ("int", "float", "bool", "choice", "discounts", "floats")


@dataclass(frozen=True)
class Option:
    """One setting of a learning run that a user may give: ``secplan learn --NAME`` (dashes for
    underscores) and the key ``NAME`` of a sweep spec, with the same meaning.

    ``kind`` is one of ``OPTION_KINDS``: ``choice`` one of ``choices``, ``discounts`` three
    discounts (gamma, gamma_B, gamma_C) each strictly between 0 and 1 (Prop. 1), ``floats`` a
    list of numbers. ``field`` is the :class:`MinimaxQConfig` field it sets (default: ``name``);
    ``low`` the smallest value of an integer (the largest is 2^63-1); ``none``, for an option
    that can be switched off, what its value ``none`` (the field None) means.

    Examples
    --------
    >>> o = OPTIONS_BY_NAME["discounts"]
    >>> o.flag, o.target, o.check([0.9, 0.9, 0.5])
    ('--discounts', 'final', (0.9, 0.9, 0.5))
    >>> OPTIONS_BY_NAME["episodes"].check(0)
    Traceback (most recent call last):
    ...
    secplan.errors.InputError: must be an integer from 1 to 2^63-1
    """

    name: str
    kind: str
    help: str
    field: str = ""
    choices: tuple[str, ...] = ()
    low: int = 0
    none: str = ""
    metavar: str | None = None

    @property
    def target(self) -> str:
        """The :class:`MinimaxQConfig` field this option sets."""
        return self.field or self.name

    @property
    def flag(self) -> str:
        """The option of ``secplan learn``."""
        return "--" + self.name.replace("_", "-")

    def check(self, value: Any) -> Any:
        """``value`` (a TOML value, or what the command line parsed) as the option's type:
        int, float, bool, str, a tuple of three floats or of any number of floats, or None
        (``"none"`` where the option can be switched off).

        Raises
        ------
        ValueError
            Not a value of this option; the message says what is expected (the caller names
            where the value came from).
        """
        if self.none and value == "none":
            return None
        number = (int, float)
        if self.kind == "int":
            if isinstance(value, bool) or not isinstance(value, int):
                raise InputError(f"expected an integer, got {kind_name(value)}")
            if not self.low <= value <= INT64_MAX:
                raise InputError(f"must be an integer from {self.low} to 2^63-1")
            return int(value)
        if self.kind == "float":
            if isinstance(value, bool) or not isinstance(value, number):
                alt = ' or "none"' if self.none else ""
                raise InputError(f"expected a number{alt}, got {kind_name(value)}")
            return float(value)
        if self.kind == "bool":
            if not isinstance(value, bool):
                raise InputError(f"expected true or false, got {kind_name(value)}")
            return value
        if self.kind == "choice":
            if not isinstance(value, str) or value not in self.choices:
                raise InputError(f"expected one of {', '.join(self.choices)}, got {value!r}")
            return value
        numbers = (isinstance(value, (list, tuple))
                   and all(isinstance(x, number) and not isinstance(x, bool) for x in value))
        if self.kind == "discounts":
            if not numbers or len(value) != 3:
                alt = ' or "none"' if self.none else ""
                raise InputError(f"expected three discounts [gamma, gamma_B, gamma_C]{alt}, got {value!r}")
            if not all(0.0 < x < 1.0 for x in value):
                raise InputError("each discount must lie strictly between 0 and 1 (Prop. 1)")
            return tuple(float(x) for x in value)
        if not numbers:
            raise InputError(f"expected a list of numbers, got {value!r}")
        return tuple(float(x) for x in value)

    def defaults(self) -> str:
        """The option's value in each preset, for help texts: ``paper 2^19, certified 2^15``,
        or one value where the presets agree (``paper`` takes the model's hyperparameters;
        these are the paper's)."""
        shown = {name: _shown(getattr(MinimaxQConfig.preset(name), self.target)) for name in PRESETS}
        if len(set(shown.values())) == 1:
            return next(iter(shown.values()))
        return ", ".join(f"{name} {v}" for name, v in shown.items())


def _shown(v: Any) -> str:
    """A field's value as a help text writes it (2^19, 0.999,0.99,0.9, on/off, none)."""
    if isinstance(v, bool):
        return "on" if v else "off"
    if v is None or v == ():
        return "none"
    if isinstance(v, Discounts):
        return f"{v.gamma:g},{v.gamma_B:g},{v.gamma_C:g}"
    if isinstance(v, tuple):
        return ",".join(f"{x:g}" for x in v)
    if isinstance(v, (int, float)) and v > 0 and math.log2(v).is_integer() and abs(math.log2(v)) >= 10:
        return f"2^{int(math.log2(v))}"
    return f"{v:g}" if isinstance(v, float) else str(v)


_FRACTION = "FRACTION"
OPTIONS: tuple[Option, ...] = (
    Option("episodes", "int", "episodes", low=1),
    Option("steps", "int", "steps per episode", low=1),
    Option("skip_attacker", "bool", "skip the attacker's turn where every attack completes the IDS (the paper's option)"),
    Option("discounts", "discounts", "final gamma, gamma_B, gamma_C", field="final", metavar="G,GB,GC"),
    Option("anneal_from", "discounts", "discount annealing: start from these discounts", none="no annealing",
           metavar="G,GB,GC"),
    Option("anneal", "choice", "linear: each discount moves linearly (Bozkurt et al. 2020); geometric: "
           "log(1 - gamma) moves linearly (Even-Dar and Mansour 2003)", choices=ANNEALS),
    Option("anneal_episodes", "int", "episodes of discount annealing (0: all; the paper preset: half the episodes "
           "unless given)"),
    Option("alpha_start", "float", "initial learning rate"),
    Option("alpha_end", "float", "final learning rate"),
    Option("alpha_decay", "float", "learning-rate decay per episode"),
    Option("alpha_floor_at", "float", "alpha reaches its final value after this fraction of the episodes (replaces "
           "the decay)", metavar=_FRACTION),
    Option("epsilon_start", "float", "initial exploration rate"),
    Option("epsilon_end", "float", "final exploration rate"),
    Option("epsilon_decay", "float", "exploration decay per episode"),
    Option("epsilon_floor_at", "float", "epsilon reaches its final value after this fraction of the episodes (replaces "
           "the decay)", metavar=_FRACTION),
    Option("prune_marks", "bool", "drop acceptance marks that cannot matter (transient edges; C where B cannot recur)"),
    Option("counterfactual", "bool", "replay every sample from every automaton state (Toro Icarte et al. 2022)"),
    Option("direct_moves", "bool", "back up player choices that move silently and surely to a player state with "
           "learning rate 1"),
    Option("random_ties", "bool", "break ties between greedy choices uniformly at random while learning (else: "
           "the lowest index)"),
    Option("snapshots", "floats", "keep the table when the annealed 1 - gamma reaches these values", metavar="X,Y"),
    Option("extract", "choice", "the controller a run writes: greedy, snapshot (greedy of the first snapshot), lex "
           "(near-ties of the final table broken by the snapshot) or progress (loop-safe)", choices=EXTRACTIONS),
    Option("lex_tau", "float", "near-tie width of the lex extraction"),
    Option("average_from", "float", "extract from the running average of the table over the episodes after this "
           "fraction (Polyak-Ruppert averaging)", none="no averaging, extract from the final table",
           metavar=_FRACTION),
    Option("average_every", "int", "episodes between updates of the average", low=1),
)
"""The options of a learning run that ``secplan learn`` and sweep specs take (the same list)."""

OPTIONS_BY_NAME: dict[str, Option] = {o.name: o for o in OPTIONS}


def option_changes(values: Mapping[str, Any]) -> dict[str, Any]:
    """The :class:`MinimaxQConfig` fields that option values (option name -> a checked value,
    :meth:`Option.check`) set: what :func:`resolve_config` takes as ``changes``.

    Examples
    --------
    >>> option_changes({"discounts": (0.9, 0.9, 0.5), "average_from": None, "episodes": 8})
    {'final': Discounts(gamma=0.9, gamma_B=0.9, gamma_C=0.5), 'average_from': None, 'episodes': 8}
    """
    out: dict[str, Any] = {}
    for name, v in values.items():
        option = OPTIONS_BY_NAME[name]
        out[option.target] = Discounts(*v) if option.kind == "discounts" and v is not None else v
    return out
