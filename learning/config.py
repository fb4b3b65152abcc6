"""Minimax-Q hyperparameters and their schedules (DESIGN §3, the paper's defaults).

Learning rate and exploration fall linearly per episode k, as in the reference implementation:
``alpha_k = max(alpha_start - k * alpha_decay, alpha_end)`` (0.5 to 0.05 with decay 2**-15), and
the same for epsilon. Discount annealing (optional) starts from smaller discounts and raises them
linearly to the final ones over the first ``anneal_episodes`` episodes; the paper reports that
this speeds up learning with discounts close to 1.

References
----------
Bozkurt, Wang, Pajic, ICRA 2021, Section V (gamma = 0.999, gamma_B = 0.99, gamma_C = 0.9,
2^19 episodes of 2^10 steps, alpha and epsilon from 0.5 to 0.05); Bozkurt et al.,
"Control Synthesis from Linear Temporal Logic Specifications using Model-Free Reinforcement
Learning", ICRA 2020 (discount annealing, several Rabin pairs).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from secplan.learning.environment import Discounts

__all__ = ["MinimaxQConfig", "linear_decay"]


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

    episodes: int = 2**19
    """Number of episodes K."""
    steps: int = 2**10
    """Time steps (lettered entries, i.e. rounds) per episode T."""
    final: Discounts = Discounts(0.999, 0.99, 0.9)
    """gamma, gamma_B, gamma_C (Prop. 1)."""
    alpha_start: float = 0.5
    alpha_end: float = 0.05
    alpha_decay: float = 2.0**-15
    epsilon_start: float = 0.5
    epsilon_end: float = 0.05
    epsilon_decay: float = 2.0**-15
    direct_moves: bool = True
    """Back up player choices that move silently and surely to a player state
    (``ProductEnvironment.direct_rows``; the grid controller's) with learning rate 1: their
    target is exact, so this is the paper's joint max-min table without its lag."""
    counterfactual: bool = False
    """Replay every game sample from every automaton state (not in the paper; see
    ``learning.minimax_q``)."""
    random_ties: bool = True
    """Break ties between greedy choices uniformly at random while learning (else: lowest index)."""
    anneal_from: Discounts | None = None
    """Discount annealing: the discounts at episode 0 (None: no annealing)."""
    anneal_episodes: int = 0
    """Episodes over which the discounts rise linearly from ``anneal_from`` to ``final``."""
    skip_attacker: bool = False
    """The paper's attacker-turn skipping where every attack completes the IDS."""
    attack_ap: str = "attack"
    """The proposition that marks an attack (for ``skip_attacker``)."""
    multi_pair: bool = False
    """Several Rabin pairs: the pair index joins the state (a lower bound, see ``minimax_q``)."""
    prune_marks: bool = False
    """Rewards and discounts from ``learning.environment.prune_marks`` (same language, fewer C
    edges); build the environment with ``ProductEnvironment.build(game, dra, prune=True)``."""
    threads: int = 1
    """Worker threads of the kernel; above 1 they share the table without locks (not
    reproducible bit for bit, see ``learning.kernel.run_fast``)."""

    def __post_init__(self) -> None:
        if self.episodes < 0 or self.steps < 1:
            raise ValueError(f"episodes ({self.episodes}) must be >= 0 and steps ({self.steps}) >= 1")
        for name in ("alpha_start", "alpha_end", "epsilon_start", "epsilon_end"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"{name} = {v!r} must lie in [0, 1]")
        if self.threads < 1:
            raise ValueError(f"threads = {self.threads} must be at least 1")
        if self.anneal_from is not None and self.anneal_episodes < 1:
            raise ValueError("discount annealing needs anneal_episodes >= 1")

    def alpha(self, k: int) -> float:
        """Learning rate in episode k."""
        return linear_decay(k, self.alpha_start, self.alpha_end, self.alpha_decay)

    def epsilon(self, k: int) -> float:
        """Exploration rate in episode k."""
        return linear_decay(k, self.epsilon_start, self.epsilon_end, self.epsilon_decay)

    def discounts(self, k: int) -> Discounts:
        """The discounts in episode k (annealed, or the final ones)."""
        a = self.anneal_from
        if a is None or k >= self.anneal_episodes:
            return self.final
        w = k / self.anneal_episodes
        f = self.final
        return Discounts(
            a.gamma + (f.gamma - a.gamma) * w,
            a.gamma_B + (f.gamma_B - a.gamma_B) * w,
            a.gamma_C + (f.gamma_C - a.gamma_C) * w,
        )

    def replace(self, **changes: Any) -> MinimaxQConfig:
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready description (for manifests)."""
        d = dataclasses.asdict(self)
        return d

    @staticmethod
    def from_dict(d: dict[str, Any]) -> MinimaxQConfig:
        d = dict(d)
        d["final"] = Discounts(**d["final"])
        if d.get("anneal_from") is not None:
            d["anneal_from"] = Discounts(**d["anneal_from"])
        return MinimaxQConfig(**d)

    @staticmethod
    def from_hyperparameters(h: Any, **changes: Any) -> MinimaxQConfig:
        """From a ``models.casestudies.Hyperparameters`` (fields gamma, gamma_B, gamma_C,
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
