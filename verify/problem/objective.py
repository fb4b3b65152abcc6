"""The controller's objective of a model: a formula (parsed, checked, translated) or a HOA automaton.

:func:`resolve_objective` is what every model-based subcommand calls: it takes the model's own
phi_win (or a ``--formula`` / ``--automaton`` given on the command line), parses it, checks that
every atomic proposition is one the model emits, and produces the deterministic Rabin automaton
(docs/semantics.md §3-§4). Error messages cite where the formula was written (``Model.formula_origin``,
or ``--formula``) and the column of a parse error.

References
----------
Bozkurt, Wang, Pajic, ICRA 2021, Section III (phi_win and its DRA).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from secplan.errors import InputError
from secplan.verify.automata.dra import DRA
from secplan.verify.automata.hoa import load_hoa
from secplan.verify.automata.translate import translate
from secplan.verify.ltl.ast import Formula, atoms
from secplan.verify.ltl.parser import DEFAULT_MAX_LENGTH, DEFAULT_MAX_NESTING, ParseError, parse

__all__ = ["Objective", "ObjectiveError", "resolve_objective", "parse_for_model"]


class ObjectiveError(InputError):
    """No usable objective: a formula that does not parse, an unknown label, nothing given."""


@dataclass(frozen=True, eq=False)
class Objective:
    """A resolved objective.

    Attributes
    ----------
    text : str or None
        The formula text; ``None`` when the objective is a HOA automaton.
    formula : Formula or None
        The parsed formula; ``None`` for a HOA automaton.
    dra : DRA
        The deterministic Rabin automaton of the objective.
    origin : str
        Where it came from: the model's formula origin, ``"--formula"`` or
        ``"automaton file PATH"``.
    """

    text: str | None
    formula: Formula | None
    dra: DRA
    origin: str


def _propositions(model: Any) -> tuple[str, ...]:
    return tuple(model.game.ap)


def _check_labels(names: frozenset[str] | set[str], props: tuple[str, ...], what: str) -> None:
    unknown = sorted(set(names) - set(props))
    if unknown:
        listed = ", ".join(props) if props else "(none)"
        raise ObjectiveError(f"unknown label {unknown[0]!r} in {what}; the model's propositions are {listed}")


def parse_for_model(model: Any, text: str, origin: str) -> Formula:
    """Parse ``text`` and check its propositions against ``model.game.ap``.

    Raises
    ------
    ObjectiveError
        ``"formula (<origin>): column C: expected ..."`` for a parse error;
        ``"unknown label 'x' in formula (<origin>); the model's propositions are ..."``.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> m = SimpleNamespace(game=SimpleNamespace(ap=("a", "b")))
    >>> parse_for_model(m, "F a & G b", "--formula") is not None
    True
    >>> parse_for_model(m, "F c", "--formula")
    Traceback (most recent call last):
    ...
    secplan.verify.problem.objective.ObjectiveError: unknown label 'c' in formula (--formula); the model's propositions are a, b
    """
    try:
        # the translators' limits, checked here so the message names where the formula came from
        f = parse(text, max_nesting=DEFAULT_MAX_NESTING, max_length=DEFAULT_MAX_LENGTH)
    except ParseError as exc:
        raise ObjectiveError(f"formula ({origin}): {exc}") from exc
    _check_labels(atoms(f), _propositions(model), f"formula ({origin})")
    return f


def resolve_objective(model: Any, formula: str | None = None, automaton_path: str | None = None,
                      backend: str = "own") -> Objective:
    """The objective of ``model``: ``formula`` if given, else ``automaton_path``, else the model's own.

    Parameters
    ----------
    model : secplan.models.model.Model
        Uses ``model.game.ap``, ``model.formula`` (text or ``None``) and ``model.formula_origin``.
    formula : str, optional
        An LTL formula (the CLI's ``--formula``); overrides the model's.
    automaton_path : str, optional
        A HOA v1 file (the CLI's ``--automaton``), read with :func:`secplan.verify.automata.hoa.load_hoa`.
    backend : {"own", "spot"}
        Translator backend, passed to :func:`secplan.verify.automata.translate.translate`.

    Returns
    -------
    Objective

    Raises
    ------
    ObjectiveError
        Both ``formula`` and ``automaton_path`` given; no formula anywhere (a PRISM model without
        ``--formula``); a parse error (the message has the origin and the column); a proposition
        that the model does not have.
    ValueError, OSError
        From the translator or the HOA reader (bad backend, formula too large, bad file).
    """
    if formula is not None and automaton_path is not None:
        raise ObjectiveError("give either a formula or an automaton file, not both")
    if automaton_path is not None:
        dra = load_hoa(automaton_path)
        origin = f"automaton file {automaton_path}"
        _check_labels(frozenset(dra.ap), _propositions(model), f"automaton ({automaton_path})")
        return Objective(None, None, dra, origin)
    text: str | None
    if formula is not None:
        text, origin = formula, "--formula"
    else:
        text = getattr(model, "formula", None)
        origin = getattr(model, "formula_origin", "") or "the model"
        if not text:
            name = getattr(model, "name", None) or getattr(model, "source", "the model")
            raise ObjectiveError(f"model {name!r} has no objective formula; give one with --formula "
                                 "or an automaton with --automaton")
    f = parse_for_model(model, text, origin)

    dra = translate(text, backend=backend)
    return Objective(text, f, dra, origin)
