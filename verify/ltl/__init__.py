"""Linear temporal logic: syntax tree, parser, printers, normal forms, the lasso evaluator, IDS formulas.

The public verbs are re-exported here: :func:`parse`, :func:`to_string`, :func:`to_spot`,
:func:`to_storm`, :func:`nnf`, :func:`simplify`, :func:`holds` (the lasso evaluator), the IDS
builders of :mod:`secplan.verify.ltl.ids`, and the node classes of :mod:`secplan.verify.ltl.ast`. The window-IDS
analysis (:mod:`secplan.verify.ltl.ids_analysis`, which needs scipy) is imported on its own.
"""

from secplan.verify.ltl.ast import (
    FALSE, TRUE, And, Atom, BoundedFinally, BoundedGlobally, Equiv, FalseF, Finally, Formula,
    FormulaError, FormulaLimitError, Globally, Implies, Next, NextN, Not, Or, Release,
    StrongRelease, TrueF, Until, WeakUntil, Xor, atoms, conj, disj, expand_bounded, size,
)
from secplan.verify.ltl.ids import after_detection, alarm, combine, detect, ids_formula, paper_ids, win
from secplan.verify.ltl.lasso import evaluate, holds
from secplan.verify.ltl.nnf import nnf
from secplan.verify.ltl.parser import ParseError, parse
from secplan.verify.ltl.printer import to_spot, to_storm, to_string
from secplan.verify.ltl.simplify import simplify

__all__ = [
    "FALSE", "TRUE", "And", "Atom", "BoundedFinally", "BoundedGlobally", "Equiv", "FalseF",
    "Finally", "Formula", "FormulaError", "FormulaLimitError", "Globally", "Implies", "Next",
    "NextN", "Not", "Or", "Release", "StrongRelease", "TrueF", "Until", "WeakUntil", "Xor",
    "atoms", "conj", "disj", "expand_bounded", "size", "ParseError", "parse", "to_spot",
    "to_storm", "to_string", "nnf", "simplify", "holds", "evaluate", "alarm", "detect", "combine",
    "after_detection", "win", "paper_ids", "ids_formula",
]
