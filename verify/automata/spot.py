"""Optional Spot backend: LTL -> DRA through Spot's deterministic automata (docs/semantics.md §4).

Spot (PyPI ``spottl``, imported as ``spot``) is never a runtime requirement: it is imported
lazily, only here, and a missing Spot gives a :class:`SpotUnavailable` error. Two candidates are
built and the smaller Rabin-like one is kept (fewer states, then fewer pairs): the deterministic
parity automaton reduced to its minimal number of colours (``reduce_parity``; a one-pair DRA
whenever one exists), and Spot's ``generic`` deterministic automaton when its acceptance is
Rabin-like. Both are converted through HOA (:func:`secplan.verify.automata.hoa.from_hoa`), which completes them.

References
----------
Duret-Lutz et al., *From Spot 2.0 to Spot 2.10: What's New?*, CAV 2022; Spot's ``ltl2tgba -D -P``
and ``reduce_parity`` documentation; Carton and Maceiras, *Computing the Rabin index of a parity
automaton*, RAIRO 1999 (minimal parity index).
"""

from __future__ import annotations

from typing import Any

from secplan.errors import InputError, MissingDependency
from secplan.verify.automata.dra import DRA
from secplan.verify.automata.hoa import HoaError, from_hoa
from secplan.verify.ltl import parse, to_spot
from secplan.verify.ltl.parser import excerpt

__all__ = ["SpotUnavailable", "spot_module", "to_spot_syntax", "spot_translate"]


class SpotUnavailable(MissingDependency, RuntimeError):
    """Spot is not installed (``pip install spottl``): a missing optional dependency, not bad
    input and not a bug (the CLI reports it with exit code 2)."""


def spot_module() -> Any:
    """The ``spot`` module, imported on first use (``sys.modules`` caches it);
    :class:`SpotUnavailable` when missing."""
    try:
        import spot  # noqa: PLC0415 - the one place that imports Spot (docs/style.md §10)
    except ImportError as exc:
        raise SpotUnavailable("the Spot backend needs Spot: pip install spottl") from exc
    return spot


def to_spot_syntax(formula: Any) -> str:
    """Spot's text of a formula: a string is parsed with :func:`secplan.verify.ltl.parse` (so syntax
    errors name the column, and ``F<=k`` means ``F[0..k]``) and printed with
    :func:`secplan.verify.ltl.to_spot`, as is a secplan formula object.

    >>> to_spot_syntax("F<=1 a")
    'F[0..1] "a"'
    """
    f = parse(formula) if isinstance(formula, str) else formula
    return str(to_spot(f))


def _parse(text: str) -> Any:
    spot = spot_module()
    try:
        return spot.formula(text)
    except SyntaxError as exc:
        raise InputError(f"Spot cannot parse the formula {excerpt(text)}: {exc}") from exc


def _candidates(formula: Any) -> list[DRA]:
    """Spot's deterministic Rabin-like automata for ``formula``, smallest first."""
    spot = spot_module()
    f = _parse(to_spot_syntax(formula))
    out: list[DRA] = []
    dpa = spot.reduce_parity(spot.translate(f, "parity min odd", "deterministic"))
    out.append(from_hoa(dpa.to_str("hoa")))
    gen = spot.translate(f, "generic", "deterministic")
    try:
        out.append(from_hoa(gen.to_str("hoa")))
    except HoaError:
        pass  # generalized Rabin (several Inf in one clause): not a Rabin-like candidate
    out.sort(key=lambda a: (a.num_states, a.num_pairs))
    return out


def spot_translate(formula: Any) -> DRA:
    """Translate ``formula`` with Spot into a complete :class:`DRA`.

    Parameters
    ----------
    formula : str or secplan.verify.ltl formula
        Spot syntax (``F<=k`` is accepted and means ``F[0..k]``).

    Returns
    -------
    DRA
        The smaller of Spot's reduced parity automaton and its generic deterministic automaton
        (when Rabin-like), completed with a rejecting sink where needed.

    Raises
    ------
    SpotUnavailable
        Spot is not installed.
    ValueError
        Spot cannot parse the formula.

    Examples
    --------
    >>> a = spot_translate("GF b & GF c & FG d")  # doctest: +SKIP
    >>> a.num_states, a.num_pairs  # doctest: +SKIP
    (2, 1)
    """
    return _candidates(formula)[0]
