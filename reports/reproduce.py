"""``secplan reproduce``: the paper's case study end to end (solve, learn, evaluate, report).

The report is built in four parts, one module each:

* :mod:`secplan.reports.studies.pipeline` computes the :class:`Outcome` (exact solve, surrogate, minimax-Q runs,
  exact evaluations, Storm cross-check), plain frozen arrays;
* :mod:`secplan.reports.cases` and :mod:`secplan.reports.claims`: the claims a model's declared paper case makes
  (``CaseStudy.paper_case``), judged on the outcome;
* :mod:`secplan.reports.figures`: the PNGs under ``figures/``;
* :mod:`secplan.reports.tables` and :mod:`secplan.reports.render`: the tables and words, and the files
  ``index.html``, ``index.md``, ``results.csv``, ``manifest.json``.

This module joins them: :func:`reproduce` loads the problem, computes the outcome and writes the
report; :func:`build_report` turns any outcome into a report, so the figures and the claims do
not depend on how the numbers were obtained.

References
----------
Bozkurt, Wang, Pajic, "Secure Planning Against Stealthy Attacks via Model-Free Reinforcement
Learning", ICRA 2021, Section V, Figs. 1-2.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from secplan.errors import InputError
from secplan.reports.studies import ModelRef
from secplan.files import package_versions
from secplan.reports import claims as C
from secplan.reports.cases import PanelMode, judge_claims, panel_modes
from secplan.reports.figures import draw_figures, draw_presets_figure
from secplan.reports.outputs import REPORT_FILES, prepare_output_dir
from secplan.reports.studies.pipeline import (
    BUDGETS,
    Budget,
    LearningCurve,
    Outcome,
    StormVerdict,
    StrategyPair,
    compute,
    initial_state,
)
from secplan.reports.plots.modes import follow_word
from secplan.reports.render import Report, Section, write_report
from secplan.reports.tables import (
    EXTREME_TOLERANCE,
    claims_section,
    extreme_section,
    extreme_section_plain,
    headline,
    objective_text,
    presets_table,
    results,
)
from secplan.verify.automata.hoa import to_hoa
from secplan.verify.problem.problem import load_problem

__all__ = [
    "Budget",
    "BUDGETS",
    "PanelMode",
    "StrategyPair",
    "LearningCurve",
    "StormVerdict",
    "Outcome",
    "ReproduceResult",
    "panel_modes",
    "build_report",
    "reproduce",
    "compute",
    "EXTREME_TOLERANCE",
]


MAX_SEEDS = 1000
"""Most learning runs one report may hold (``--seeds``), checked before anything runs."""


@dataclass(frozen=True, eq=False)
class ReproduceResult:
    """What :func:`reproduce` wrote."""

    status: str
    out: Path
    paths: dict[str, Path]
    claims: tuple[C.Claim, ...]
    outcome: Outcome
    seconds: float


def build_report(outcome: Outcome, out: str | Path, manifest: dict[str, Any] | None = None) -> tuple[Report, list[C.Claim]]:
    """Draw the figures into ``out/figures``, judge the claims and assemble the :class:`Report`
    (nothing else is written)."""
    out = Path(out)
    prob = outcome.problem
    model = prob.model
    sections: list[Section] = []
    claims: list[C.Claim] = []
    qs: dict[str, int] = {}
    modes: list[PanelMode] = []
    if model.grid is not None:
        modes = panel_modes(model)
        qs = {m.key: follow_word(prob.product.dra, m.word) for m in modes}
        claims = judge_claims(outcome, qs)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    extreme = extreme_section(outcome, out, qs, modes) if model.grid is not None else extreme_section_plain(outcome)
    if extreme is not None:
        sections.append(extreme)
    if claims:
        sections.append(claims_section(claims))
    sections += draw_figures(outcome, out, modes, qs)
    if outcome.presets:
        i0 = initial_state(prob)
        word = "exact" if outcome.certified else "not certified"
        sections.append(Section(
            "Learning presets side by side",
            (f"Each preset learned {outcome.presets[0].worst_case.size} seeds; every number is the exact worst-case "
             f"value (L of the extracted controller against every attacker) at the initial state, next to the game "
             f"value {float(outcome.exact.lower[i0]):.6f} ({word}). paper: the paper's recipe "
             "(its discounts, greedy extraction; below the paper's budget alpha and epsilon reach their floor halfway "
             "through the run, so it is the paper preset with rescaled decays), shown as \"paper recipe\"; certified: "
             "counterfactual updates, geometric discount annealing, a falling learning rate, "
             "an averaged table and the loop-safe progress extraction (the default of secplan learn): the "
             "controllers this report calls \"learned\".",),
            (presets_table(outcome),), (draw_presets_figure(outcome, out / "figures"),)))
    head = headline(outcome)
    i0 = initial_state(prob)
    summary = [f"secplan reproduce of {getattr(model, 'name', 'the model')}: exact solution of the product game, "
               "minimax-Q learning (learned: the certified preset, the default of secplan learn; beside it the paper "
               "recipe), and exact (certified) evaluation of the learned strategies."]
    line = (f"Exact game value at the initial state: {float(outcome.exact.lower[i0]):.6f} "
            f"({'exact: L = U' if outcome.certified else 'NOT exact: the solver did not reach L = U'}).")
    for r in sorted(outcome.presets, key=lambda r: r.preset != "certified"):
        who = "Learned (certified preset" if r.preset == "certified" else f"Paper recipe ({r.preset} preset"
        line += (f" {who}, {r.worst_case.size} seeds, {r.config['episodes']} x "
                 f"{r.config['steps']}): exact worst-case value {float(np.median(r.worst_case)):.6f} (median) there.")
    line += f" Storm cross-check: {outcome.storm.summary()}."
    if claims:
        by_key: dict[str, list[C.Claim]] = {}
        for c in claims:
            by_key.setdefault(c.key, []).append(c)
        line += " Paper claims: " + "; ".join(f"{k}: {_tally(cs)}" for k, cs in by_key.items()) + " (details below)."
    summary.append(line)
    intro = tuple(summary)
    man = dict(manifest or {})
    man.setdefault("modes", {m.key: {"state": qs[m.key], "word": [sorted(l) for l in m.word]} for m in modes})
    man.setdefault("claims", [{"key": c.key, "strategy": c.strategy, "holds": c.holds, "verdict": c.verdict(),
                               "numbers": c.numbers} for c in claims])
    man.setdefault("headline", {str(k): v for k, v in head.rows})
    return Report(f"secplan reproduce: {getattr(model, 'name', '')}", head, tuple(sections), results(outcome), man,
                  intro), claims


def _tally(claims: list[C.Claim]) -> str:
    """"holds for 2, does not hold for 1, not judged for 2 of 5 strategy checks"."""
    parts = [f"{v} for {n}" for v, n in (("holds", sum(c.holds is True for c in claims)),
                                          ("does not hold", sum(c.holds is False for c in claims)),
                                          ("not judged", sum(c.holds is None for c in claims))) if n]
    return ", ".join(parts) + f" of {len(claims)} strategy checks"


def reproduce(model: str, out: str | Path, ids: str = "paper", formula: str | None = None,
              controller: str | None = None, budget: str = "quick", seeds: int | None = None, seed: int = 0,
              backend: str = "own", progress: Callable[[str], None] | None = None,
              force: bool = False, max_states: int | None = None, storm: bool = True,
              storm_timeout: float | None = None) -> ReproduceResult:
    """Run the whole pipeline for ``model`` and write the report folder ``out``.

    ``out`` is checked first: a folder that holds another report is refused unless ``force``
    (the old report's files are then removed, so the folder never mixes two runs). ``storm``
    False skips the Storm cross-check (every strategy is then listed as not checked);
    ``storm_timeout`` replaces the budget's seconds per Storm check.

    Raises
    ------
    ValueError
        Unknown budget, a model or formula that cannot be loaded, ``out`` not usable.
    """

    if budget not in BUDGETS:
        raise InputError(f"budget {budget!r}: expected one of {', '.join(BUDGETS)}")
    if seeds is not None and not 0 <= seeds <= MAX_SEEDS:
        raise InputError(f"--seeds {seeds if abs(seeds) < 10**30 else str(seeds)[:12] + '...'}: "
                         f"must be an integer from 0 to {MAX_SEEDS}")
    if storm_timeout is not None and not 0 < storm_timeout < float("inf"):
        raise InputError(f"--storm-timeout {storm_timeout:g}: must be a positive number of seconds")
    plan = BUDGETS[budget] if storm_timeout is None else dataclasses.replace(BUDGETS[budget], storm_timeout=storm_timeout)
    t0 = time.perf_counter()
    out = prepare_output_dir(out, REPORT_FILES, force=force, what="a report")
    if formula is None and str(model).endswith((".prism", ".smg")):  # reproduce has no --automaton
        raise InputError(f"{model}: a PRISM-games model has no objective formula; give one with --formula")
    say = progress or (lambda m: None)
    say(f"loading {model}, translating the objective, building the product")
    problem = load_problem(model, ids=ids, formula=formula, controller=controller, backend=backend,
                           max_states=max_states)
    t_load = time.perf_counter() - t0
    say(f"product: {problem.product.num_states} states; solving it exactly")
    # a worker of the Dask executor loads the model again: a file by its absolute path
    ref = ModelRef(str(Path(model).resolve()) if Path(model).exists() else str(model), ids=ids, formula=formula,
                   controller=controller, label=str(model), backend=backend)
    outcome = compute(problem, plan, seeds, seed, progress, runs_dir=out / "runs",
                      seconds={"model, translation and product": t_load}, backend=backend, model_ref=ref,
                      storm=storm)
    manifest = _manifest(outcome, model, ids, formula, budget, seed)
    report, claims = build_report(outcome, out, manifest)
    paths = write_report(out, report)
    total = time.perf_counter() - t0
    return ReproduceResult("written", out, paths, tuple(claims), outcome, total)


def _manifest(outcome: Outcome, model: str, ids: str, formula: str | None, budget: str, seed: int) -> dict[str, Any]:
    prob = outcome.problem
    versions = package_versions("secplan", "numpy", "scipy", "matplotlib", "numba", "stormpy", "spottl")
    i0 = initial_state(prob)
    return {
        "command": {"model": model, "ids": ids, "formula": formula, "budget": budget, "seed": seed,
                    "backend": outcome.backend},
        "formula": objective_text(prob),
        "automaton_hoa": to_hoa(prob.product.dra),
        "sizes": prob.product.sizes(),
        "budget": dataclass_dict(outcome.budget),
        "seed_entropy": seed,
        "learning": outcome.extra.get("learning"),
        "exact": {"value": float(outcome.exact.lower[i0]), "status": outcome.exact_status,
                  "certified": outcome.certified},
        "storm": dict(dataclass_dict(outcome.storm), summary=outcome.storm.summary()),
        "seconds": outcome.seconds,
        "versions": versions,
    }


def dataclass_dict(obj: Any) -> dict[str, Any]:
    return dataclasses.asdict(obj)
