"""Grid worlds with an actuation attacker, compiled into turn-based stochastic games (docs/semantics.md §2).

One round: the controller at cell x picks an action a; the attacker sees a and picks a'
(a' = a means no attack); nature moves the robot according to a' (intended direction with
probability 1 - slip, each perpendicular direction slip/2, never backwards; a move off the grid
or into an obstacle stays in x and the masses merge). The round's letter sits on the nature move
x -> x':  ``L(x) ∪ {attack if a' != a} ∪ {anomaly if x' != expected(x, a)}``. Controller and
attacker moves are silent.

State layout (the only place that knows it is :class:`GridLayout`): with C the number of
non-obstacle cells in row-major order, controller states are ``0..C-1`` (cell i), attacker
states ``C + 4 i + a`` (cell i, controller action a), nature states ``5 C + 16 i + 4 a + a'``.
The local choice k of a controller or attacker state is action ``ACTIONS[k]``.

References
----------
Bozkurt, Wang, Pajic, ICRA 2021, Section V (the grid, slip 0.2, the letters).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from secplan.models.game import SILENT, Game, GameValidationError, Owner, validate

__all__ = [
    "ACTIONS",
    "ATTACK",
    "ANOMALY",
    "CellKind",
    "GridWorld",
    "GridLayout",
    "GridGame",
    "compile_grid",
    "move_distribution",
    "expected_cell",
]

ACTIONS: tuple[str, ...] = ("N", "S", "E", "W")
"""Actions in choice order; N is row - 1."""
DELTA = np.array([(-1, 0), (1, 0), (0, 1), (0, -1)], dtype=np.int64)
PERPENDICULAR = ((2, 3), (2, 3), (0, 1), (0, 1))
ATTACK = "attack"
ANOMALY = "anomaly"


class CellKind:
    """Cell kinds of a grid (plain ints in the ``kinds`` array)."""

    FREE = 0
    OBSTACLE = 1
    ABSORBING = 2


Cell = tuple[int, int]


@dataclass(frozen=True, eq=False)
class GridWorld:
    """An immutable grid description.

    Parameters
    ----------
    shape : (rows, columns)
    labels : mapping cell -> set of label names (cells not named are unlabelled)
    obstacles, absorbing : cells of those kinds
    slip : total probability of slipping to one of the two perpendicular directions
    initial : the initial cell

    Examples
    --------
    >>> w = GridWorld((2, 2), labels={(0, 1): {"g"}})
    >>> move_distribution(w, (0, 0), "N")
    {(0, 0): 0.9, (0, 1): 0.1}
    """

    shape: tuple[int, int]
    labels: Mapping[Cell, frozenset[str]] = field(default_factory=dict)
    obstacles: frozenset[Cell] = frozenset()
    absorbing: frozenset[Cell] = frozenset()
    slip: float = 0.2
    initial: Cell = (0, 0)

    def __post_init__(self) -> None:
        rows, cols = self.shape
        if int(rows) != rows or int(cols) != cols or rows < 1 or cols < 1:
            raise GameValidationError(f"grid shape {self.shape} must be two positive integers")
        object.__setattr__(self, "shape", (int(rows), int(cols)))
        object.__setattr__(self, "labels", {tuple(map(int, c)): frozenset(v) for c, v in dict(self.labels).items()})
        object.__setattr__(self, "obstacles", frozenset(tuple(map(int, c)) for c in self.obstacles))
        object.__setattr__(self, "absorbing", frozenset(tuple(map(int, c)) for c in self.absorbing))
        object.__setattr__(self, "initial", tuple(map(int, self.initial)))
        if not (0.0 <= self.slip <= 1.0) or not np.isfinite(self.slip):
            raise GameValidationError(f"slip {self.slip!r} must lie in [0, 1]")
        for what, cells in (("label", self.labels), ("obstacle", self.obstacles), ("absorbing", self.absorbing)):
            for c in cells:
                if not self.inside(c):
                    raise GameValidationError(f"{what} cell {c} lies outside the {rows} x {cols} grid")
        both = self.obstacles & self.absorbing
        if both:
            raise GameValidationError(f"cell {min(both)} is both an obstacle and absorbing")
        for c in self.labels:
            if c in self.obstacles:
                raise GameValidationError(f"cell {c} is an obstacle and cannot carry labels")
        if not self.inside(self.initial):
            raise GameValidationError(f"initial cell {self.initial} lies outside the {rows} x {cols} grid")
        if self.initial in self.obstacles:
            raise GameValidationError(f"initial cell {self.initial} is an obstacle")
        for c, ls in self.labels.items():
            for l in ls:
                if l in (ATTACK, ANOMALY):
                    raise GameValidationError(f"cell {c}: label {l!r} is reserved for the round letter")

    def scaled(self, shape: tuple[int, int]) -> GridWorld:
        """The same world on a ``shape`` grid: cell (r, c) becomes the block of cells it covers
        when the grid is stretched to ``shape`` (its labels, obstacle or absorbing kind on every
        cell of the block; when shrinking, later cells overwrite earlier ones), the initial cell
        the first cell of its block. How the benchmarks grow the case studies to 30 x 30 and
        beyond.

        Examples
        --------
        >>> w = GridWorld((2, 2), labels={(0, 1): {"g"}}, initial=(1, 0)).scaled((4, 4))
        >>> sorted(w.labels), w.initial
        ([(0, 2), (0, 3), (1, 2), (1, 3)], (2, 0))
        """
        R, C = (int(v) for v in shape)
        r0, c0 = self.shape

        def block(cell: Cell) -> list[Cell]:
            r, c = cell
            return [(rr, cc) for rr in range(r * R // r0, (r + 1) * R // r0)
                    for cc in range(c * C // c0, (c + 1) * C // c0)]

        labels = {b: ls for cell, ls in self.labels.items() for b in block(cell)}
        ir, ic = self.initial
        return GridWorld((R, C), labels=labels, obstacles=frozenset(b for c in self.obstacles for b in block(c)),
                         absorbing=frozenset(b for c in self.absorbing for b in block(c)), slip=self.slip,
                         initial=(ir * R // r0, ic * C // c0))

    def _key(self) -> tuple:
        labels = tuple(sorted((c, tuple(sorted(v))) for c, v in self.labels.items() if v))
        return (self.shape, labels, tuple(sorted(self.obstacles)), tuple(sorted(self.absorbing)), self.slip, self.initial)

    def __eq__(self, other: object) -> bool:
        """Worlds are equal when they describe the same grid (unlabelled cells and cells with an
        empty label set are the same)."""
        if not isinstance(other, GridWorld):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def inside(self, cell: Cell) -> bool:
        return 0 <= cell[0] < self.shape[0] and 0 <= cell[1] < self.shape[1]

    def kind(self, cell: Cell) -> int:
        if cell in self.obstacles:
            return CellKind.OBSTACLE
        if cell in self.absorbing:
            return CellKind.ABSORBING
        return CellKind.FREE

    @property
    def label_names(self) -> tuple[str, ...]:
        return tuple(sorted({l for ls in self.labels.values() for l in ls}))

    def label(self, cell: Cell) -> frozenset[str]:
        return self.labels.get(cell, frozenset())

    def cells(self) -> list[Cell]:
        """Non-obstacle cells in row-major order (the controller states' order)."""
        return [(r, c) for r in range(self.shape[0]) for c in range(self.shape[1]) if (r, c) not in self.obstacles]


def _neighbour(world: GridWorld, cell: Cell, a: int) -> Cell:
    n = (cell[0] + int(DELTA[a, 0]), cell[1] + int(DELTA[a, 1]))
    return n if world.inside(n) and n not in world.obstacles else cell


def expected_cell(world: GridWorld, cell: Cell, action: str) -> Cell:
    """The most likely cell under the controller's own action: the intended neighbour, or
    ``cell`` itself when that move is blocked (or the cell is absorbing)."""
    if cell in world.absorbing:
        return cell
    return _neighbour(world, cell, ACTIONS.index(action))


def move_distribution(world: GridWorld, cell: Cell, action: str) -> dict[Cell, float]:
    """Where the robot goes from ``cell`` when the executed action is ``action``.

    Examples
    --------
    >>> w = GridWorld((3, 3))
    >>> sorted(move_distribution(w, (1, 1), "N").items())
    [((0, 1), 0.8), ((1, 0), 0.1), ((1, 2), 0.1)]
    """
    if cell in world.absorbing:
        return {cell: 1.0}
    a = ACTIONS.index(action)
    out: dict[Cell, float] = {}
    for b, p in ((a, 1.0 - world.slip), (PERPENDICULAR[a][0], world.slip / 2), (PERPENDICULAR[a][1], world.slip / 2)):
        if p > 0:
            n = _neighbour(world, cell, b)
            out[n] = out.get(n, 0.0) + p
    return out


@dataclass(frozen=True, eq=False)
class GridLayout:
    """Maps between game states and grid geometry.

    Attributes
    ----------
    shape : (rows, columns)
    cell_state : int64 (rows, columns)
        Controller state of every cell, -1 for obstacles.
    state_cell : int64 (S, 2)
        Cell (row, column) of every game state.
    control_action : int64 (S,)
        Controller action index of attacker and nature states; -1 at controller states.
    attack_action : int64 (S,)
        Attacker action index of nature states; -1 elsewhere.
    """

    shape: tuple[int, int]
    cell_state: NDArray[np.int64]
    state_cell: NDArray[np.int64]
    control_action: NDArray[np.int64]
    attack_action: NDArray[np.int64]

    @property
    def num_cells(self) -> int:
        return int(np.sum(self.cell_state >= 0))

    def controller_state(self, cell: Cell) -> int:
        r, c = int(cell[0]), int(cell[1])
        if not (0 <= r < self.shape[0] and 0 <= c < self.shape[1]):
            raise ValueError(f"cell {cell} lies outside the {self.shape[0]} x {self.shape[1]} grid")
        s = int(self.cell_state[r, c])
        if s < 0:
            raise ValueError(f"cell {cell} is an obstacle")
        return s

    def attacker_state(self, cell: Cell, action: str | int) -> int:
        a = ACTIONS.index(action) if isinstance(action, str) else int(action)
        return self.num_cells + 4 * self.controller_state(cell) + a

    def nature_state(self, cell: Cell, action: str | int, attack: str | int) -> int:
        a = ACTIONS.index(action) if isinstance(action, str) else int(action)
        b = ACTIONS.index(attack) if isinstance(attack, str) else int(attack)
        return 5 * self.num_cells + 16 * self.controller_state(cell) + 4 * a + b

    def cell_of(self, state: int) -> Cell:
        r, c = self.state_cell[state]
        return int(r), int(c)


@dataclass(frozen=True, eq=False)
class GridGame:
    """A compiled grid: the world, its game and the layout between them."""

    world: GridWorld
    game: Game
    layout: GridLayout


def compile_grid(world: GridWorld) -> GridGame:
    """Compile a grid world into the turn-based game of docs/semantics.md §2.

    Examples
    --------
    >>> gg = compile_grid(GridWorld((7, 9)))
    >>> c = gg.game.counts(); c["controller"], c["attacker"], c["nature"]
    (63, 252, 1008)
    """
    cells = world.cells()
    C = len(cells)
    index = {c: i for i, c in enumerate(cells)}
    S = 21 * C
    owner = np.empty(S, dtype=np.int8)
    owner[:C] = Owner.CONTROLLER
    owner[C : 5 * C] = Owner.ATTACKER
    owner[5 * C :] = Owner.NATURE
    # rows: C*4 controller choices, 4C*4 attacker choices, 16C nature choices
    row_start = np.concatenate(
        [np.arange(0, 4 * C, 4), 4 * C + np.arange(0, 16 * C, 4), 20 * C + np.arange(0, 16 * C + 1)]
    ).astype(np.int64)
    ap = tuple(world.label_names) + (ATTACK, ANOMALY)
    letters: dict[frozenset[str], int] = {}
    succ: list[int] = []
    prob: list[float] = []
    let: list[int] = []
    entry_start = [0]
    action = []
    # controller choices: a -> attacker state (i, a)
    for i in range(C):
        for a in range(4):
            succ.append(C + 4 * i + a); prob.append(1.0); let.append(SILENT); entry_start.append(len(succ))
            action.append(a)
    # attacker choices: a' -> nature state (i, a, a')
    for i in range(C):
        for a in range(4):
            for b in range(4):
                succ.append(5 * C + 16 * i + 4 * a + b); prob.append(1.0); let.append(SILENT); entry_start.append(len(succ))
                action.append(b)
    # nature: move by a', letter L(x) ∪ {attack} ∪ {anomaly}
    for i, x in enumerate(cells):
        lx = world.label(x)
        for a in range(4):
            exp = expected_cell(world, x, ACTIONS[a])
            for b in range(4):
                for y, p in sorted(move_distribution(world, x, ACTIONS[b]).items()):
                    l = set(lx)
                    if b != a:
                        l.add(ATTACK)
                    if y != exp:
                        l.add(ANOMALY)
                    succ.append(index[y]); prob.append(p); let.append(letters.setdefault(frozenset(l), len(letters)))
                entry_start.append(len(succ))
                action.append(4)
    state_cell = np.empty((S, 2), dtype=np.int64)
    cell_arr = np.asarray(cells, dtype=np.int64).reshape(C, 2)
    state_cell[:C] = cell_arr
    state_cell[C : 5 * C] = np.repeat(cell_arr, 4, axis=0)
    state_cell[5 * C :] = np.repeat(cell_arr, 16, axis=0)
    control_action = np.full(S, -1, dtype=np.int64)
    control_action[C : 5 * C] = np.tile(np.arange(4), C)
    control_action[5 * C :] = np.tile(np.repeat(np.arange(4), 4), C)
    attack_action = np.full(S, -1, dtype=np.int64)
    attack_action[5 * C :] = np.tile(np.arange(4), 4 * C)
    cell_state = np.full(world.shape, -1, dtype=np.int64)
    for i, c in enumerate(cells):
        cell_state[c] = i
    names = tuple(
        [f"cell {c}" for c in cells]
        + [f"cell {c}, controller {ACTIONS[a]}" for c in cells for a in range(4)]
        + [f"cell {c}, controller {ACTIONS[a]}, attacker {ACTIONS[b]}" for c in cells for a in range(4) for b in range(4)]
    )
    game = Game(
        owner=owner,
        row_start=row_start,
        action=np.asarray(action, dtype=np.int32),
        entry_start=np.asarray(entry_start, dtype=np.int64),
        successor=np.asarray(succ, dtype=np.int64),
        probability=np.asarray(prob, dtype=np.float64),
        letter=np.asarray(let, dtype=np.int32),
        letters=tuple(letters),
        ap=ap,
        action_names=ACTIONS + ("move",),
        initial=np.asarray([index[world.initial]], dtype=np.int64),
        state_names=names,
    )
    validate(game)
    layout = GridLayout(world.shape, cell_state, state_cell, control_action, attack_action)
    for arr in (cell_state, state_cell, control_action, attack_action):
        arr.setflags(write=False)
    return GridGame(world, game, layout)
