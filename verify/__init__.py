"""Logic, automata, product, exact solvers, strategy evaluation and the Storm bridge."""

from secplan.verify.automata.dra import DRA, AutomatonError, Edge, fin_bit, inf_bit
from secplan.verify.status import Result, Status, StatusError

__all__ = ["DRA", "AutomatonError", "Edge", "fin_bit", "inf_bit", "Result", "Status", "StatusError"]
