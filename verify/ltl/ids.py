"""Intrusion-detection (IDS) formulas of the paper and the combined objective phi_win (docs/semantics.md §2.1, §3).

The attacker wins if it stays stealthy; the controller wins if the IDS catches the attacker
or the task is done: ``phi_win = phi_ids | phi_task``. The IDS is written with the propositions
``anomaly`` (u: the robot did not land where the controller's own action made most likely) and
``attack`` (m: the attacker changed the action), emitted once per round (docs/semantics.md §2).

Builders (our reading of the paper's eq. (5)-(7), see below):

* :func:`alarm` ``(windows=[m1, ..., mk])`` — eq. (5) and its nested form: the IDS raises an
  alarm when k + 1 anomalies occur, the (i+1)-th within ``m_i + 1`` steps after the i-th:
  ``F(u & X F<=m1 (u & X F<=m2 (u & ...)))``. ``m = 0`` counts *consecutive* anomalies.
* :func:`window_alarm` ``(W, K)`` — the window IDS of the analysis: more than K anomalies in
  some W consecutive steps (``window_alarm(W, 1)`` is equivalent to ``alarm([W - 2])``).
* :func:`detect` ``(n)`` — eq. (6): after the alarm, an attack happens within the next n + 1
  rounds: ``X F<=n attack``.
* :func:`combine` ``(alarm, detect)`` — eq. (7): the detection condition is attached at the
  anomaly that raises the alarm (the innermost one): ``F(u & X F<=m1 (u & ... & detect))``.
* :func:`after_detection` — the strengthening ``attack -> attack & X F attack``: an attack
  only counts as detected if the attacker attacks again later.
* :func:`win` ``(phi_ids, phi_task)`` = ``phi_ids | phi_task``.

``F<=k f`` includes the present step (``f | X f | ... | X^k f``, Spot's ``F[0..k]``), the
reading under which the paper's statements and the reference formulas agree (docs/semantics.md §3).
With m = 0 and n = 1, ``paper_ids()`` is the ``paper`` variant of docs/semantics.md §2.1,
``F(anomaly & X(anomaly & X F[0..1](attack & X F attack)))``.

Reading of the paper. We did not have the text of eq. (5)-(7) at hand; the builders are
reconstructed from docs/semantics.md §2.1: phi_ids(*) with m = 0 (consecutive anomalies counted) and n = 1,
which equals the reference implementation's sequence-task formula
``F(u & X u & ((X X m & X X X F m) | (X X X m & X X X X F m)))``. The reference surveillance
formula ``F(u & X u & (X X m | X X X m))`` is the same without :func:`after_detection`
(``ids_formula("reference", "surveillance")``). The tests check both equivalences with Spot
and with the lasso evaluator.

References
----------
Bozkurt, Wang, Pajic, *Secure Planning Against Stealthy Attacks via Model-Free Reinforcement
Learning*, ICRA 2021, Section III (eq. (5)-(8), phi_ids and phi_win).

Examples
--------
>>> from secplan.verify.ltl.printer import to_string
>>> to_string(alarm([0]))
'F(anomaly & X anomaly)'
>>> to_string(paper_ids())
'F(anomaly & X(anomaly & XF[0..1](attack & XF attack)))'
>>> to_string(alarm([1, 0]))
'F(anomaly & XF[0..1](anomaly & X anomaly))'
"""

from __future__ import annotations

from collections.abc import Sequence

from secplan.verify.ltl.ast import (
    FALSE, And, Atom, BoundedFinally, Finally, Formula, Next, NextN, Or, children, conj, disj,
    map_formula, with_children,
)

__all__ = ["ANOMALY", "ATTACK", "alarm", "window_alarm", "detect", "combine", "after_detection",
           "win", "paper_ids", "ids_formula", "IDS_VARIANTS", "MAX_WINDOW_PATTERNS"]

#: Largest number of anomaly patterns :func:`window_alarm` spells out.
MAX_WINDOW_PATTERNS = 10_000

ANOMALY = "anomaly"
ATTACK = "attack"
IDS_VARIANTS = ("paper", "reference")


def _within(m: int, g: Formula) -> Formula:
    """``F<=m g`` (``g`` itself for m = 0)."""
    return g if m == 0 else BoundedFinally(0, m, g)


def _check_count(value: object, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ValueError(f"{name} must be a non-negative integer, got {value!r}")
    return value


def alarm(windows: Sequence[int] = (0,), anomaly: str = ANOMALY) -> Formula:
    """The IDS alarm (eq. (5), nested for several windows).

    Parameters
    ----------
    windows : sequence of int
        ``[m1, ..., mk]``: k + 1 anomalies, each of the later ones within ``m_i + 1`` steps of
        the previous one. ``[0]`` is two consecutive anomalies; ``[]`` is a single anomaly.
    anomaly : str
        Name of the anomaly proposition.

    Returns
    -------
    Formula
        ``F(u & X F<=m1 (u & X F<=m2 (... u)))``.

    Examples
    --------
    >>> from secplan.verify.ltl.printer import to_string
    >>> to_string(alarm([2]))
    'F(anomaly & XF[0..2] anomaly)'
    """
    ws = [_check_count(m, "an alarm window") for m in windows]
    u = Atom(anomaly)
    body: Formula = u
    for m in reversed(ws):
        body = And((u, Next(_within(m, body))))
    return Finally(body)


def window_alarm(window: int, max_anomalies: int, anomaly: str = ANOMALY) -> Formula:
    """The alarm of a window IDS: more than K anomalies within some W consecutive steps.

    ``F( OR over position sets {0 = i_0 < i_1 < ... < i_K} within 0..W-1 of AND_j X^{i_j} u )``:
    the window starts at the first of its K + 1 anomalies. For K = 1 this is
    ``alarm([W - 2])`` (two anomalies at most W - 1 steps apart); it is the IDS whose false
    alarms :mod:`secplan.verify.ltl.ids_analysis` counts.

    Raises
    ------
    ValueError
        W < 1, K < 0, or more than :data:`MAX_WINDOW_PATTERNS` patterns.

    Examples
    --------
    >>> from secplan.verify.ltl.printer import to_string
    >>> to_string(window_alarm(3, 1))
    'F(anomaly & X anomaly | anomaly & X[2] anomaly)'
    """
    from itertools import combinations
    from math import comb

    if isinstance(window, bool) or not isinstance(window, int) or window < 1:
        raise ValueError(f"the window W must be an integer >= 1, got {window!r}")
    k = _check_count(max_anomalies, "the maximum number of anomalies K")
    if k + 1 > window:
        return FALSE  # more than K anomalies never fit in W steps
    count = comb(window - 1, k)
    if count > MAX_WINDOW_PATTERNS:
        raise ValueError(f"a window IDS with W = {window}, K = {k} has {count} anomaly patterns, "
                         f"over the limit of {MAX_WINDOW_PATTERNS}")
    u = Atom(anomaly)

    def at(i: int) -> Formula:
        return u if i == 0 else Next(u) if i == 1 else NextN(i, u)

    pats = [conj(*(at(i) for i in (0,) + rest)) for rest in combinations(range(1, window), k)]
    return Finally(disj(*pats))


def detect(n: int = 1, attack: str = ATTACK) -> Formula:
    """Detection after an alarm (eq. (6)): an attack within the next n + 1 rounds, ``X F<=n attack``.

    >>> from secplan.verify.ltl.printer import to_string
    >>> to_string(detect(1)), to_string(detect(0))
    ('XF[0..1] attack', 'X attack')
    """
    return Next(_within(_check_count(n, "the detection window n"), Atom(attack)))


def combine(alarm_formula: Formula, detect_formula: Formula) -> Formula:
    """phi_ids (eq. (7)): ``detect`` conjoined at the anomaly that raises the alarm.

    The alarm's last anomaly is the rightmost leaf of its syntax tree, reached through
    ``F``, ``X``, ``X[n]``, ``F[i..j]`` and the last operand of ``&`` (the shape
    :func:`alarm` builds); it becomes ``anomaly & detect``.

    Raises
    ------
    ValueError
        If the alarm does not have that shape.

    Examples
    --------
    >>> from secplan.verify.ltl.printer import to_string
    >>> to_string(combine(alarm([0]), detect(1)))
    'F(anomaly & X(anomaly & XF[0..1] attack))'
    """
    path: list[Formula] = []
    g = alarm_formula
    while not isinstance(g, Atom):
        if not isinstance(g, (Finally, Next, NextN, BoundedFinally, And)):
            raise ValueError(f"combine: the alarm must be built from F, X, F[i..j] and & down to its "
                             f"last anomaly; found a {type(g).__name__} node")
        path.append(g)
        g = g.args[-1] if isinstance(g, And) else g.arg
    new: Formula = And((g, detect_formula))
    for node in reversed(path):
        cs = children(node)
        new = with_children(node, cs[:-1] + (new,))
    return new


def after_detection(f: Formula, attack: str = ATTACK) -> Formula:
    """Replace every ``attack`` by ``attack & X F attack`` (the after-detection strengthening).

    >>> from secplan.verify.ltl.printer import to_string
    >>> to_string(after_detection(detect(0)))
    'X(attack & XF attack)'
    """
    m = Atom(attack)
    strong = And((m, Next(Finally(m))))

    def fn(g: Formula, cs: tuple[Formula, ...]) -> Formula:
        if g == m:
            return strong
        return g if cs == children(g) else with_children(g, cs)

    return map_formula(f, fn)


def win(phi_ids: Formula, phi_task: Formula) -> Formula:
    """The controller's objective phi_win = phi_ids | phi_task (eq. (8))."""
    return Or((phi_ids, phi_task))


def paper_ids(m: int = 0, n: int = 1, anomaly: str = ANOMALY, attack: str = ATTACK) -> Formula:
    """phi_ids(*) of the paper: ``combine(alarm([m]), after_detection(detect(n)))``."""
    return combine(alarm([m], anomaly), after_detection(detect(n, attack), attack))


def ids_formula(variant: str = "paper", case: str = "surveillance") -> Formula:
    """phi_ids by variant name (docs/semantics.md §2.1).

    Parameters
    ----------
    variant : {"paper", "reference"}
        ``"paper"``: :func:`paper_ids` with m = 0, n = 1. ``"reference"``: the reference
        implementation's formula for the case study, built with the same builders (for the
        surveillance case it lacks the after-detection clause; for the sequence case it is
        equivalent to the paper's).
    case : {"surveillance", "sequence"}

    Examples
    --------
    >>> from secplan.verify.ltl.printer import to_string
    >>> to_string(ids_formula("reference", "surveillance"))
    'F(anomaly & X(anomaly & XF[0..1] attack))'
    """
    if variant not in IDS_VARIANTS:
        raise ValueError(f"unknown IDS variant {variant!r}; expected one of {', '.join(IDS_VARIANTS)}")
    if case not in ("surveillance", "sequence"):
        raise ValueError(f"unknown case study {case!r}; expected 'surveillance' or 'sequence'")
    if variant == "reference" and case == "surveillance":
        return combine(alarm([0]), detect(1))
    return paper_ids()
