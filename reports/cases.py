"""What a case study declares it reproduces: the paper's figure layout and the claims judged on it.

A grid declares the paper's case study it reproduces in ``CaseStudy.paper_case`` (the built-in
case studies do, and so may a grid spec: ``paper_case = "surveillance"``); :func:`paper_case`
reads that declaration, never the model's name. :data:`PAPER_CASE_REPORTS` holds, per case, the
automaton modes its figures show (:func:`panel_modes`) and the claims of
:mod:`secplan.reports.claims` judged on every strategy pair of an outcome (:func:`judge_claims`).
Any other model gets the initial mode and no claims.
"""

from __future__ import annotations

import types
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from secplan.models.grid import ANOMALY, GridWorld
from secplan.reports import claims as C
from secplan.reports.studies.pipeline import Outcome
from secplan.reports.plots.modes import (
    IntendedPath,
    grid_attack_effect,
    grid_attacker,
    grid_controller,
    grid_values,
    intended_path,
)

__all__ = ["PanelMode", "PaperCase", "PAPER_CASE_REPORTS", "paper_case", "panel_modes", "judge_claims",
           "cells_with", "b_to_c_path", "learned_nothing"]

Cell = tuple[int, int]


@dataclass(frozen=True)
class PanelMode:
    """An automaton mode of interest, found by following the automaton on ``word``."""

    key: str
    title: str
    word: tuple[frozenset[str], ...]


@dataclass(frozen=True)
class PaperCase:
    """One of the paper's case studies as a report shows it.

    Attributes
    ----------
    name : the key of ``CaseStudy.paper_case`` ("surveillance", "sequence")
    figure : the paper's figure whose layout the strategy figures follow ("fig1", "fig2")
    modes : the modes its figures show, from the grid world
    judge : the claims, from an outcome and the product state of every mode
    """

    name: str
    figure: str
    modes: Callable[[GridWorld], list[PanelMode]]
    judge: Callable[[Outcome, Mapping[str, int]], list[C.Claim]]


def cells_with(world: GridWorld, name: str) -> list[Cell]:
    """The cells that carry label ``name``, sorted."""
    return sorted(c for c, ls in world.labels.items() if name in ls)


def b_to_c_path(outcome: Outcome, controller) -> IntendedPath:
    """Surveillance: the controller's intended path from b to c, the automaton initial at b."""
    P, grid = outcome.problem.product, outcome.problem.model.grid
    b, c = cells_with(grid.world, "b")[0], cells_with(grid.world, "c")[0]
    return intended_path(P, grid.world, grid.layout, controller, b, int(P.dra.initial), c)


def _surveillance_modes(world: GridWorld) -> list[PanelMode]:
    b = world.label(cells_with(world, "b")[0])
    return [
        PanelMode("initial", "initial mode", ()),
        PanelMode("b_to_c", "from b to c, no anomaly", (b,)),
        PanelMode("b_to_c_anomaly", "from b to c, after one anomaly", (b | {ANOMALY},)),
    ]


def _sequence_modes(world: GridWorld) -> list[PanelMode]:
    b, c, d = (world.label(cells_with(world, x)[0]) for x in "bcd")
    return [
        PanelMode("initial", "initial mode", ()),
        PanelMode("d_to_e", "from d to e, no anomaly", (b, c, d)),
        PanelMode("d_to_e_anomaly", "from d to e, after an anomaly", (b, c, d | {ANOMALY})),
        PanelMode("d_to_e_alert", "from d to e, high alert (two anomalies)",
                  (b, c, d | {ANOMALY}, frozenset({ANOMALY}))),
    ]


def _surveillance_claims(outcome: Outcome, modes: Mapping[str, int]) -> list[C.Claim]:
    """Claims 1 and 2 (long path from b to c; the attacker quiet on its first cells) per pair."""
    P = outcome.problem.product
    world, layout = outcome.problem.model.grid.world, outcome.problem.model.grid.layout
    b, c = cells_with(world, "b")[0], cells_with(world, "c")[0]
    short_via = ((b[0] + c[0]) // 2, (b[1] + c[1]) // 2)
    shortest = abs(b[0] - c[0]) + abs(b[1] - c[1])
    out: list[C.Claim] = []
    for pair in outcome.pairs():
        path = b_to_c_path(outcome, pair.controller)
        out.append(C.check_long_path(path, short_via, shortest, pair.name))
        raw = C.attacker_acts_along(P, layout, path, pair.attacker)
        tv = outcome.tie_values(pair)
        acts = C.attacker_acts_along(P, layout, path, pair.attacker, tv) if tv is not None else raw
        out.append(C.check_attacker_quiet(path, acts, pair.name, deviations=raw))
    return out


def _sequence_claims(outcome: Outcome, modes: Mapping[str, int]) -> list[C.Claim]:
    """Claims 3 and 4 (the right part lower; the attacker in high alert near a or e) per pair."""
    P = outcome.problem.product
    world, layout = outcome.problem.model.grid.world, outcome.problem.model.grid.layout
    danger, goal = cells_with(world, "a"), cells_with(world, "e")
    pairs = outcome.pairs()
    out: list[C.Claim] = []
    for pair in pairs:
        for key in ("d_to_e", "initial"):
            v = grid_values(P, layout, pair.lower, modes[key])
            out.append(C.check_right_lower(v, pair.name, key.replace("_", " ")))
    for pair in pairs:
        q = modes["d_to_e_alert"]
        gc = grid_controller(P, layout, pair.controller, q)
        ga = grid_attacker(P, layout, gc, pair.attacker, q)
        tv = outcome.tie_values(pair)
        eff = grid_attack_effect(P, layout, gc, pair.attacker, tv, q) if tv is not None else None
        out.append(C.check_high_alert(world, gc, ga, danger, goal, pair.name, "high alert", effect=eff))
    return out


PAPER_CASE_REPORTS: Mapping[str, PaperCase] = types.MappingProxyType({
    "surveillance": PaperCase("surveillance", "fig1", _surveillance_modes, _surveillance_claims),
    "sequence": PaperCase("sequence", "fig2", _sequence_modes, _sequence_claims),
})
"""Per ``CaseStudy.paper_case`` key: the figure layout, the modes and the claims (read-only)."""


def paper_case(model) -> PaperCase | None:
    """The paper case a grid model declares (``model.case.paper_case``), or None."""
    if getattr(model, "grid", None) is None:
        return None
    key = getattr(getattr(model, "case", None), "paper_case", None)
    return PAPER_CASE_REPORTS[key] if key else None


def panel_modes(model) -> list[PanelMode]:
    """The automaton modes the figures show, as words to follow from the initial state.

    Surveillance (paper Fig. 1): on the way from b to c (b's letter read) with no anomaly, and
    after leaving b with an anomaly. Sequence (Fig. 2): on the way from d to e (b, c, d read)
    with no anomaly, after an anomaly at d, and in high-alert mode (a second consecutive
    anomaly). Any other grid: the initial mode only.
    """
    case = paper_case(model)
    return case.modes(model.grid.world) if case is not None else [PanelMode("initial", "initial mode", ())]


def learned_nothing(pair) -> bool:
    """A learned pair whose Q estimate is 0 everywhere: its strategies are the default choices,
    not something the learner found, so claims about them have no evidence."""
    est = pair.estimate
    return pair.name.startswith("learned") and est is not None and not np.any(np.nan_to_num(np.asarray(est)) != 0)


def judge_claims(outcome: Outcome, modes: Mapping[str, int]) -> list[C.Claim]:
    """The claims the model's declared paper case makes, judged on every pair (none otherwise).
    A claim about a learned pair that learned nothing (:func:`learned_nothing`) is not judged."""
    case = paper_case(outcome.problem.model)
    if case is None:
        return []
    empty = {p.name for p in outcome.learned if learned_nothing(p)}
    why = "the learner's Q estimate is 0 everywhere (it learned nothing), so its strategy is the default choice"
    return [c.unjudged(why) if c.strategy.split(", mode ")[0] in empty and c.holds is not None else c
            for c in case.judge(outcome, modes)]
