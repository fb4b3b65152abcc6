"""secplan's own LTL -> DRA translator (docs/semantics.md §4).

The construction (:mod:`secplan.verify.automata.translator.normalform`) works on hash-consed NNF formulas
(:mod:`~secplan.verify.automata.translator.formula`) whose automaton states are unfolded formulas modulo
propositional equivalence, kept as BDDs (:mod:`~secplan.verify.automata.translator.bdd`,
:mod:`~secplan.verify.automata.translator.afstate`); its components are breakpoint DCAs
(:mod:`~secplan.verify.automata.translator.breakpoint`) and round-robin DBAs (:mod:`~secplan.verify.automata.translator.roundrobin`).
The result is minimised by bisimulation (:mod:`secplan.verify.automata.minimise`).

References
----------
Esparza, Rubio, Sickert, *Efficient Normalization of Linear Temporal Logic*, J. ACM 2024;
Esparza, Křetínský, Sickert, *One Theorem to Rule Them All*, J. ACM 2020.
"""

from __future__ import annotations

import sys
from typing import Any

from secplan.verify.automata.dra import DRA
from secplan.verify.automata.minimise import minimise_tables
from secplan.verify.automata.translator.formula import Store, TranslationLimit, from_ast
from secplan.verify.automata.translator.normalform import Limits, build_tables, fast_path
from secplan.verify.ltl import atoms, parse

#: Python recursion limit while translating (formula depth ~ limit / 4: X[n] chains, F[0..k]).
_RECURSION_LIMIT = 6000

__all__ = ["translate_own", "fast_path_applies", "Limits", "TranslationLimit"]


def translate_own(formula: Any, *, max_states: int = Limits.max_states, minimize: bool = True, **limits: Any) -> DRA:
    """Translate an LTL formula (text or :mod:`secplan.verify.ltl` formula) into a complete DRA.

    Parameters
    ----------
    formula : str or secplan.verify.ltl.Formula
    max_states : int
        Most automaton states explored before :class:`TranslationLimit` is raised.
    minimize : bool
        Minimise by bisimulation (default True).
    **limits
        Other fields of :class:`Limits` (``max_clauses``, ``max_guesses``, ``max_pairs``, ``max_ap``).

    Raises
    ------
    secplan.verify.ltl.ParseError
        The text does not parse.
    TranslationLimit
        The formula exceeds a limit (a ``ValueError``).

    Examples
    --------
    >>> a = translate_own("GF b & GF c & FG d")
    >>> a.num_states, a.num_pairs
    (2, 1)
    """
    f = parse(formula) if isinstance(formula, str) else formula
    store = Store()
    phi = from_ast(store, f)
    aps = tuple(sorted(atoms(f)))
    old_limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(old_limit, _RECURSION_LIMIT))
    try:
        tables = build_tables(store, phi, aps, Limits(max_states=max_states, **limits))
        if minimize:
            tables = minimise_tables(*tables)
    except RecursionError:
        raise TranslationLimit(
            "formula nested too deeply for the translator (long X[n] or bounded-operator chains)"
        ) from None
    finally:
        sys.setrecursionlimit(old_limit)
    text = formula if isinstance(formula, str) else str(formula)
    return DRA.from_table(aps, *tables, name=text)


def fast_path_applies(formula: Any) -> bool:
    """Whether the Δ2 fast path translates ``formula`` (every clause of its disjunctive normal
    form is co-safety over safety or safety over co-safety), i.e. no Master-Theorem guessing.

    >>> fast_path_applies("GF b & GF c & FG d"), fast_path_applies("G(a -> (b U G c))")
    (True, False)
    """
    f = parse(formula) if isinstance(formula, str) else formula
    store = Store()
    return fast_path(store, from_ast(store, f))
