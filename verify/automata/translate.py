"""The LTL -> DRA entry point: ``translate(formula, backend)`` (docs/semantics.md §3-§4).

``backend="own"`` is secplan's translator (:mod:`secplan.verify.automata.translator`); ``backend="spot"`` uses Spot
when it is installed (:mod:`secplan.verify.automata.spot`). Both return a complete, deterministic,
transition-based Rabin automaton over the formula's atomic propositions.

References
----------
Esparza, Rubio, Sickert, *Efficient Normalization of Linear Temporal Logic*, J. ACM 2024
(normal-form DRA construction); Spot's ``ltl2tgba -D -P``.
"""

from __future__ import annotations

from typing import Any

from secplan.errors import InputError
from secplan.verify.automata.dra import DRA
from secplan.verify.automata.spot import spot_translate
from secplan.verify.automata.translator import translate_own
from secplan.verify.ltl.parser import DEFAULT_MAX_LENGTH, DEFAULT_MAX_NESTING, nesting_depth, parse

__all__ = ["translate", "BACKENDS", "TranslationError"]

BACKENDS = ("own", "spot")


class TranslationError(InputError):
    """A formula cannot be translated within the configured limits."""


def translate(formula: Any, backend: str = "own", **options: Any) -> DRA:
    """Translate an LTL formula into a deterministic Rabin automaton.

    Parameters
    ----------
    formula : str or secplan.verify.ltl formula
        An LTL formula in secplan's (Spot-compatible) syntax, or an already parsed formula.
    backend : {"own", "spot"}
        ``"own"``: secplan's translator; ``"spot"``: Spot (optional dependency).
    **options
        Passed to the own translator (e.g. ``max_states``).

    Returns
    -------
    DRA
        Complete and deterministic; one Rabin pair whenever the formula's structure allows it.

    Raises
    ------
    ValueError
        Unknown backend, a formula that does not parse, or one too large for the limits.
    secplan.verify.automata.spot.SpotUnavailable
        ``backend="spot"`` without Spot installed.
    """
    if backend not in BACKENDS:
        raise ValueError(f"unknown translator backend {backend!r}; choose one of {', '.join(BACKENDS)}")
    # both translators (and Spot behind them) recurse on the syntax tree: bound it first
    if isinstance(formula, str):
        formula = parse(formula, max_nesting=DEFAULT_MAX_NESTING, max_length=DEFAULT_MAX_LENGTH)
    elif nesting_depth(formula) > DEFAULT_MAX_NESTING:
        raise TranslationError(f"the formula nests {nesting_depth(formula)} operators deep; the translators "
                               f"accept at most {DEFAULT_MAX_NESTING}")
    if backend == "spot":
        return spot_translate(formula)
    if backend == "own":
        return translate_own(formula, **options)
    raise ValueError(f"unknown translator backend {backend!r}; choose one of {', '.join(BACKENDS)}")
