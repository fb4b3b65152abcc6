"""Linear temporal logic: syntax tree, parser, printers, normal forms, the lasso evaluator, IDS formulas.

The public verbs are re-exported here: :func:`parse`, :func:`to_string`, :func:`to_spot`,
:func:`to_storm`, and the node classes of :mod:`verify.ltl.ast`.
"""

from .ast import (
    FALSE, TRUE, And, Atom, BoundedFinally, BoundedGlobally, Equiv, FalseF, Finally, Formula,
    FormulaError, FormulaLimitError, Globally, Implies, Next, NextN, Not, Or, Release,
    StrongRelease, TrueF, Until, WeakUntil, Xor, atoms, conj, disj, expand_bounded, size,
)
from .parser import ParseError, parse
from .printer import to_spot, to_storm, to_string

__all__ = [
    "FALSE", "TRUE", "And", "Atom", "BoundedFinally", "BoundedGlobally", "Equiv", "FalseF",
    "Finally", "Formula", "FormulaError", "FormulaLimitError", "Globally", "Implies", "Next",
    "NextN", "Not", "Or", "Release", "StrongRelease", "TrueF", "Until", "WeakUntil", "Xor",
    "atoms", "conj", "disj", "expand_bounded", "size", "ParseError", "parse", "to_spot",
    "to_storm", "to_string",
]
