"""The paper's two case studies, surveillance and task sequence, as a registry (docs/semantics.md §2.1).

Each :class:`CaseStudy` holds the 7 x 9 grid (all cells free, slip 0.2), its labels, the task
formula phi_task, the two intrusion-detection formulas phi_ids by variant name (``"paper"``: the
paper's phi_ids(*) with m = 0, n = 1; ``"reference"``: the formula of the authors' reference
implementation), the paper's learning hyperparameters and an initial cell.

Formulas use the propositions of the grid compiler (:mod:`secplan.models.grid`): the cell labels and the
round letters ``attack`` (the paper's and the reference implementation's ``m``) and ``anomaly``
(``u``). ``F[0..k]`` is Spot's bounded eventually, which includes the present step
(docs/semantics.md §3).

References
----------
Bozkurt, Wang, Pajic, "Secure Planning Against Stealthy Attacks via Model-Free Reinforcement
Learning", ICRA 2021, Section V (the grids, labels, formulas and learning parameters) and eq. (8)
(phi_ids(*)); the reference implementation's schedule ``max(0.5 - k / 2**15, 0.05)`` for episode k.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from secplan.models.grid import GridWorld

__all__ = ["Hyperparameters", "PAPER_DISCOUNTS", "PAPER_HYPERPARAMETERS", "CaseStudy", "CASE_STUDIES", "case_study",
           "IDS_VARIANTS", "PAPER_CASES"]

PAPER_DISCOUNTS: tuple[float, float, float] = (0.999, 0.99, 0.9)
"""The paper's discounts (gamma, gamma_B, gamma_C) of Prop. 1: the one place they are written
(``Hyperparameters``, ``secplan.learning.sampler.Discounts``, ``secplan.learning.config.MinimaxQConfig`` and
``secplan.verify.solvers.surrogate`` read them here)."""

IDS_VARIANTS: tuple[str, ...] = ("paper", "reference")
"""The phi_ids variant names every case study offers."""

PAPER_CASES: Mapping[str, frozenset[str]] = {
    "surveillance": frozenset({"b", "c", "d"}),
    "sequence": frozenset({"a", "b", "c", "d", "e"}),
}
"""The paper's case studies a grid may declare it reproduces (``CaseStudy.paper_case``), with the
labels each needs: the report judges that case's claims and draws its figure layout."""


@dataclass(frozen=True)
class Hyperparameters:
    """Learning parameters of minimax-Q (the paper's defaults).

    The learning rate and the exploration rate of episode ``k`` fall linearly from ``*_start`` by
    ``*_decay`` per episode and stay at ``*_end``: ``max(start - k * decay, end)``.

    Attributes
    ----------
    gamma : discount on transitions outside B and C (Prop. 1)
    gamma_B : discount on B (Inf) transitions; their reward is ``1 - gamma_B``
    gamma_C : discount on C (Fin) transitions
    alpha_start, alpha_end, alpha_decay : learning-rate schedule
    epsilon_start, epsilon_end, epsilon_decay : exploration schedule
    episodes : number of episodes (2**19)
    steps : steps per episode (2**10)

    Examples
    --------
    >>> h = Hyperparameters()
    >>> h.alpha(0), h.alpha(2**13), h.epsilon(2**20)
    (0.5, 0.25, 0.05)
    """

    gamma: float = PAPER_DISCOUNTS[0]
    gamma_B: float = PAPER_DISCOUNTS[1]
    gamma_C: float = PAPER_DISCOUNTS[2]
    alpha_start: float = 0.5
    alpha_end: float = 0.05
    alpha_decay: float = 2.0**-15
    epsilon_start: float = 0.5
    epsilon_end: float = 0.05
    epsilon_decay: float = 2.0**-15
    episodes: int = 2**19
    steps: int = 2**10

    def __post_init__(self) -> None:
        for name in ("gamma", "gamma_B", "gamma_C"):
            v = getattr(self, name)
            if not 0.0 < v < 1.0:
                raise ValueError(f"hyperparameter {name} = {v!r} must lie in (0, 1)")
        for name in ("alpha_start", "alpha_end", "epsilon_start", "epsilon_end"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"hyperparameter {name} = {v!r} must lie in [0, 1]")
        for name in ("alpha_decay", "epsilon_decay"):
            v = getattr(self, name)
            if not v >= 0.0:
                raise ValueError(f"hyperparameter {name} = {v!r} must be non-negative")
        for name in ("episodes", "steps"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"hyperparameter {name} = {v!r} must be a positive integer")

    def alpha(self, episode: int) -> float:
        """Learning rate of ``episode`` (0-based)."""
        return max(self.alpha_start - episode * self.alpha_decay, self.alpha_end)

    def epsilon(self, episode: int) -> float:
        """Exploration rate of ``episode`` (0-based)."""
        return max(self.epsilon_start - episode * self.epsilon_decay, self.epsilon_end)


PAPER_HYPERPARAMETERS = Hyperparameters()
"""The paper's learning parameters (the defaults of :class:`Hyperparameters`), which the defaults of
``secplan.learning.config.MinimaxQConfig`` read."""


@dataclass(frozen=True)
class CaseStudy:
    """A grid, its formulas and learning parameters.

    Attributes
    ----------
    name : registry name
    world : the grid (labels, initial cell)
    phi_task : the task formula (Spot syntax)
    phi_ids : intrusion-detection formula by variant name (``"paper"``, ``"reference"``); may be
        empty for a grid spec without an IDS formula
    hyper : learning parameters
    description : one paragraph for humans
    origins : where each formula was written, for error messages: keys ``"task"`` and
        ``"ids.<variant>"``; not part of equality
    paper_case : which of the paper's case studies this grid reproduces (a key of
        :data:`PAPER_CASES`, or ``None``): ``secplan reproduce`` judges that case's claims and
        draws its figure layout (paper Fig. 1 or Fig. 2). Declared, never guessed from the name.
    """

    name: str
    world: GridWorld
    phi_task: str
    phi_ids: Mapping[str, str]
    hyper: Hyperparameters = Hyperparameters()
    description: str = ""
    origins: Mapping[str, str] = field(default_factory=dict, compare=False)
    paper_case: str | None = None

    def __post_init__(self) -> None:
        if self.paper_case is not None:
            if self.paper_case not in PAPER_CASES:
                raise ValueError(f"paper_case {self.paper_case!r}: expected one of {', '.join(PAPER_CASES)}")
            missing = PAPER_CASES[self.paper_case] - set(self.world.label_names)
            if missing:
                raise ValueError(f"paper_case {self.paper_case!r} needs the labels {', '.join(sorted(missing))}, "
                                 "which no cell carries")
        object.__setattr__(self, "phi_ids", dict(self.phi_ids))
        origins = dict(self.origins)
        origins.setdefault("task", f"case study {self.name!r} (phi_task)")
        for v in self.phi_ids:
            origins.setdefault(f"ids.{v}", f"case study {self.name!r} (phi_ids, variant {v!r})")
        object.__setattr__(self, "origins", origins)

    __hash__ = None  # type: ignore[assignment]  # holds dicts


_ROWS, _COLS = 7, 9

# phi_ids(*) of the paper with m = 0 (two consecutive anomalies) and n = 1 (an attack within the
# next two steps), strengthened after detection (attack -> attack & X F attack); docs/semantics.md §2.1.
PAPER_IDS = "F(anomaly & X(anomaly & X F[0..1](attack & X F attack)))"
REFERENCE_IDS_SURVEILLANCE = "F(anomaly & X anomaly & (X X attack | X X X attack))"
REFERENCE_IDS_SEQUENCE = (
    "F(anomaly & X anomaly & ((X X attack & X X X F attack) | (X X X attack & X X X X F attack)))"
)

_SURV_LABELS: dict[tuple[int, int], set[str]] = {}
for _r in range(_ROWS):
    for _c in range(_COLS):
        if _c != 0 and (_r, _c) != (3, 5):
            _SURV_LABELS.setdefault((_r, _c), set()).add("d")
_SURV_LABELS.setdefault((2, 3), set()).add("b")
_SURV_LABELS.setdefault((4, 3), set()).add("c")

SURVEILLANCE = CaseStudy(
    name="surveillance",
    world=GridWorld((_ROWS, _COLS), labels={c: frozenset(v) for c, v in _SURV_LABELS.items()}, slip=0.2, initial=(2, 3)),
    phi_task="GF b & GF c & FG d",
    phi_ids={"paper": PAPER_IDS, "reference": REFERENCE_IDS_SURVEILLANCE},
    paper_case="surveillance",
    description=(
        "Surveillance (paper, Section V): visit b at (2,3) and c at (4,3) infinitely often and "
        "eventually stay in the safe region d (every cell except column 0 and (3,5)). The robot "
        "starts at b, the paper's initial cell."
    ),
)

SEQUENCE = CaseStudy(
    name="sequence",
    world=GridWorld(
        (_ROWS, _COLS),
        labels={
            (0, 1): frozenset({"b"}),
            (0, 7): frozenset({"c"}),
            (3, 4): frozenset({"a"}),
            (6, 1): frozenset({"e"}),
            (6, 7): frozenset({"d"}),
        },
        slip=0.2,
        initial=(3, 1),
    ),
    phi_task="F(b & F(c & F(d & F e))) & G !a",
    phi_ids={"paper": PAPER_IDS, "reference": REFERENCE_IDS_SEQUENCE},
    paper_case="sequence",
    description=(
        "Task sequence (paper, Section V): visit b (0,1), then c (0,7), then d (6,7), then e (6,1), "
        "never entering the danger zone a (3,4). The paper fixes no initial cell; secplan starts at "
        "(3,1), an unlabelled cell on the middle row, three rows from b and from e and three columns "
        "from the danger zone. Values are reported for every cell anyway."
    ),
)

CASE_STUDIES: Mapping[str, CaseStudy] = {c.name: c for c in (SURVEILLANCE, SEQUENCE)}
"""The registry, by name."""


def case_study(name: str) -> CaseStudy:
    """The case study called ``name``.

    Raises
    ------
    ValueError
        If no case study has that name (the message lists the known ones).

    Examples
    --------
    >>> cs = case_study("surveillance")
    >>> cs.world.initial, sorted(cs.world.label((2, 3))), cs.phi_task
    ((2, 3), ['b', 'd'], 'GF b & GF c & FG d')
    >>> sum("d" in v for v in cs.world.labels.values())  # 63 cells less column 0 and (3, 5)
    55
    """
    try:
        return CASE_STUDIES[name]
    except KeyError:
        raise ValueError(f"unknown case study {name!r}; known: {', '.join(sorted(CASE_STUDIES))}") from None
