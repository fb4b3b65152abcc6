"""How a computation ended: the :class:`Status` of every solver and evaluation result, and the
:class:`Result` base that all of them derive from.

``Status`` is a :class:`enum.StrEnum`, so a status prints (``str``), formats and serialises to
JSON as its plain string (``"certified"``, ``"optimal"``, ...); comparisons with those strings
still hold. Its ``repr`` is the enum's (``<Status.OK: 'ok'>``), so debugging output shows that
it is a member. Code in the library compares with the members.

Examples
--------
>>> import json
>>> Status.CERTIFIED == "certified", str(Status.NOT_CONVERGED), json.dumps({"status": Status.GAP})
(True, 'not_converged', '{"status": "gap"}')
>>> f"{Status.OPTIMAL}", Status("solved") is Status.SOLVED, [Status.OK]
('optimal', True, [<Status.OK: 'ok'>])
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Self

from secplan.errors import SecplanError

__all__ = ["Status", "Result", "StatusError"]


class Status(enum.StrEnum):
    """The statuses of the library's results (values are the strings printed and stored)."""

    OPTIMAL = "optimal"
    """Exact (up to the linear-solve precision): an evaluation or a solve that converged."""
    CERTIFIED = "certified"
    """L = U within the tolerance at every state that was evaluated."""
    GAP = "gap"
    """Both bounds exact, but L < U somewhere."""
    MEMORY = "memory"
    """Several Rabin pairs: values certified on the parity product, but the memoryless
    projection of the controller falls short somewhere."""
    NOT_CONVERGED = "not_converged"
    """An iteration limit was reached: values are not exact."""
    NOT_CERTIFIED = "not_certified"
    """Annealing: the schedule ran out before a step was certified."""
    SOLVER_ERROR = "solver_error"
    """A linear solve failed (a singular policy evaluation); values are NaN."""
    SOLVED = "solved"
    """A qualitative (almost-sure) solve, which has no failure mode."""
    OK = "ok"
    """An exact analysis without failure mode (end components, acceptance, Storm checks)."""
    NEVER = "never"
    """IDS analysis: no alarm is possible."""


#: statuses whose values are exact (the values may be read as they are)
EXACT = frozenset({Status.OPTIMAL, Status.CERTIFIED, Status.GAP, Status.MEMORY, Status.SOLVED, Status.OK})


class StatusError(SecplanError, RuntimeError):
    """A result was asked for values that its status does not vouch for (it did not converge, or
    was not certified): neither bad input nor, by itself, a bug (the CLI exits with code 1)."""


@dataclass(frozen=True, eq=False)
class Result:
    """Base of every result: how the computation ended and how long it took.

    ``seconds`` is keyword-only (each result keeps its own fields' positional order after
    ``status``) and is not compared.
    """

    status: Status
    seconds: float = field(kw_only=True, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "status", Status(self.status))

    @property
    def exact(self) -> bool:
        """Whether the values may be read as exact (status optimal, certified, gap, memory, solved or ok)."""
        return self.status in EXACT

    def require(self, *accepted: Status) -> Self:
        """This result if its status is one of ``accepted`` (default: an exact status), else
        :class:`StatusError` naming the status."""
        ok = self.status in accepted if accepted else self.exact
        if not ok:
            want = ", ".join(accepted) if accepted else "an exact status"
            raise StatusError(f"{type(self).__name__} has status {self.status!s}, expected {want}")
        return self
