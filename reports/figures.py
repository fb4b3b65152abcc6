"""The report's figures: strategies by automaton mode, value maps, learning curve, surrogate vs
exact, and the value-0/1 explanation. Each function draws PNGs under ``out/figures`` and returns
the :class:`secplan.reports.render.Figure` (or section) entries that show them; the layout of the
strategy figures follows the paper case the model declares (:mod:`secplan.reports.cases`).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from secplan.models.game import Owner
from secplan.verify.evaluation import CERTIFICATE_TOL
from secplan.reports.cases import PanelMode, b_to_c_path, paper_case
from secplan.reports.studies.pipeline import Outcome, StrategyPair, initial_state
from secplan.reports.plots.curves import draw_learning_curve, draw_preset_curves, draw_surrogate_vs_exact
from secplan.reports.plots.modes import grid_attack_effect, grid_attacker, grid_controller, grid_values
from secplan.reports.plots.strategy import arrow_legend, draw_path, draw_strategy
from secplan.reports.plots.values import draw_difference, draw_values, light_cmap
from secplan.reports.render import Figure, Section, agg_figure, save_figure

__all__ = ["draw_figures", "draw_why_value"]


PANEL_SIZE = (5.4, 4.6)
"""Inches per panel; at most two panels side by side, so a figure is never wider than the
report's page (``secplan.reports.plots.values.PAGE_WIDTH_IN``) and its text is shown at its own size."""


def panels(n: int, size: tuple[float, float] = PANEL_SIZE):
    """A figure (:func:`secplan.reports.render.agg_figure`: pyplot is left alone) with ``n`` panels, two
    per row; returns ``(fig, axes)`` (a list of ``n`` axes)."""
    cols = min(n, 2)
    rows = (n + cols - 1) // cols
    fig, grid = agg_figure(rows, cols, figsize=(size[0] * cols, size[1] * rows), squeeze=False,
                           layout="constrained")
    axes = list(grid.ravel())
    for ax in axes[n:]:
        ax.set_visible(False)
    return fig, axes[:n]


def _strategy_figure(outcome: Outcome, pair: StrategyPair, modes: list[PanelMode], qs: Mapping[str, int],
                     path_for: dict[str, Any], fname: Path, values: bool) -> None:
    """One panel per mode: arrows (controller black, attacker red where it deviates), on the
    value map of the pair's certified value (``values``) or on the labelled grid."""
    P = outcome.problem.product
    world, layout = outcome.problem.model.grid.world, outcome.problem.model.grid.layout
    n = len(modes)
    fig, axes = panels(n)
    for i, (ax, m) in enumerate(zip(axes, modes)):
        q = qs[m.key]
        gc = grid_controller(P, layout, pair.controller, q)
        ga = grid_attacker(P, layout, gc, pair.attacker, q)
        tv = outcome.tie_values(pair)
        idle = grid_attack_effect(P, layout, gc, pair.attacker, tv, q) <= CERTIFICATE_TOL if tv is not None else None
        title = f"{m.title} (q={q})"
        if values:
            draw_values(ax, grid_values(P, layout, pair.lower, q), world=world, colorbar_label="certified value",
                        cmap=light_cmap())
            draw_strategy(ax, gc, ga, title=title, indifferent=idle)
        else:
            draw_strategy(ax, gc, ga, world=world, title=title, legend=i == n - 1, indifferent=idle)
        if m.key in path_for:
            draw_path(ax, path_for[m.key].cells)
        arrow_legend(ax, indifferent=idle is not None and bool(np.any(idle)), path=m.key in path_for)
    fig.suptitle(pair.name, fontsize=11)
    save_figure(fig, fname)


def draw_figures(outcome: Outcome, out: Path, modes: list[PanelMode], qs: Mapping[str, int]) -> list[Section]:
    """Write every figure under ``out/figures`` and return the report sections that show them."""
    figdir = out / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    prob = outcome.problem
    model, P = prob.model, prob.product
    case = paper_case(model)
    kind = case.name if case is not None else None
    pairs = [outcome.exact] + ([outcome.surrogate] if outcome.surrogate else []) + list(outcome.learned[:1])
    sections: list[Section] = []
    ctrl_states = np.flatnonzero(P.owner == Owner.CONTROLLER)

    if model.grid is not None:
        world, layout = model.grid.world, model.grid.layout
        q0 = qs["initial"]
        # strategies per mode, one figure per strategy pair
        figs = []
        for i, pair in enumerate(pairs):
            slug = ["exact", "surrogate", "learned"][min(i, 2)] if outcome.surrogate else ["exact", "learned"][min(i, 1)]
            paths = {}
            if kind == "surveillance":
                paths["b_to_c"] = b_to_c_path(outcome, pair.controller)
                shown = [m for m in modes if m.key != "initial"]
                shown = [PanelMode("b_to_c_path", "from b to c: controller and its intended path", shown[0].word)] + shown
                qs_local = dict(qs, b_to_c_path=qs["b_to_c"])
                paths = {"b_to_c_path": paths["b_to_c"]}
                f = figdir / f"fig1_{slug}.png"
                _strategy_figure(outcome, pair, shown, qs_local, paths, f, values=False)
                figs.append(Figure(f"figures/{f.name}", f"Paper Fig. 1 layout, {pair.name}: the controller (black) "
                                   "with its intended path from b to c, then controller and attacker (red, where it "
                                   "deviates) before any anomaly and after one anomaly. Cells coloured by label."))
            elif kind == "sequence":
                shown = [m for m in modes if m.key != "initial"]
                f = figdir / f"fig2_{slug}.png"
                _strategy_figure(outcome, pair, shown, qs, paths, f, values=True)
                figs.append(Figure(f"figures/{f.name}", f"Paper Fig. 2 layout, {pair.name}: certified satisfaction "
                                   "probability per cell with the controller's strategy (black) and the attacker's "
                                   "deviations (red) when going from d to e with no anomaly, after an anomaly, and in "
                                   "high-alert mode."))
            else:
                f = figdir / f"strategy_{slug}.png"
                _strategy_figure(outcome, pair, modes, qs, paths, f, values=True)
                figs.append(Figure(f"figures/{f.name}", f"{pair.name}: certified value per cell with the controller's "
                                   "strategy (black) and the attacker's deviations (red), initial mode."))
        sections.append(Section("Strategies by automaton mode", (
            "Modes are automaton states found by following the automaton on letters from its initial state: "
            + "; ".join(f"{m.title}: q={qs[m.key]} after the word "
                        f"{' '.join('{' + ','.join(sorted(l)) + '}' for l in m.word) or '(empty)'}" for m in modes) + ".",
            "Black arrows: the controller's action; red arrows: the attacker's executed action where it differs from "
            "the controller's (no red arrow: no attack). For the exact optimal pair, pale red arrows are deviations that "
            "do not change the game value (the solver's arbitrary choice among equally good actions).",
        ), (), tuple(figs)))

        # exact vs learned value maps and their difference (initial mode)
        ex = grid_values(P, layout, outcome.exact.lower, q0)
        figs = []
        if outcome.learned:
            lc = np.nanmean([grid_values(P, layout, p.lower, q0) for p in outcome.learned], axis=0)
            fig, axes = panels(3)
            draw_values(axes[0], ex, title="exact game value", world=world, annotate=True)
            draw_values(axes[1], lc, title=f"learned (certified preset), certified (mean of {len(outcome.learned)} seeds)",
                        world=world, annotate=True)
            draw_difference(axes[2], ex, lc, title="exact minus learned certified", annotate=True)
            save_figure(fig, figdir / "values_exact_vs_learned.png")
            figs.append(Figure("figures/values_exact_vs_learned.png", "Per cell, automaton in its initial state: the "
                               "exact game value, the certified (worst-case) value of the learned controller (the certified "
                               "preset's extracted controller, mean over the seeds), and their difference (the learned "
                               "controller's optimality gap)."))
        else:
            fig, ax = agg_figure(figsize=PANEL_SIZE, layout="constrained")
            draw_values(ax, ex, title="exact game value", world=world, annotate=True)
            save_figure(fig, figdir / "values_exact.png")
            figs.append(Figure("figures/values_exact.png", "Exact game value per cell (initial mode)."))
        sections.append(Section("Values per cell", (), (), tuple(figs)))

    figs = []
    if outcome.curve is not None and outcome.curve.episodes.size:
        cv = outcome.curve
        two = cv.mean_worst_case is not None
        fig, axes = agg_figure(1, 2 if two else 1, figsize=(10.5 if two else 6, 4.2), squeeze=False,
                               layout="constrained")
        draw_learning_curve(axes[0, 0], cv.episodes, cv.worst_case, exact=float(outcome.exact.lower[initial_state(prob)]),
                            estimate=cv.estimate, title="at the initial state")
        if cv.mean_worst_case is not None:  # (two)
            g = prob.model.game
            cs = np.flatnonzero(np.asarray(g.owner) == Owner.CONTROLLER)
            n = P.index.table[cs, int(P.dra.initial)]
            exact_mean = float(np.mean(outcome.exact.lower[n[n >= 0]]))
            draw_learning_curve(axes[0, 1], cv.episodes, cv.mean_worst_case, exact=exact_mean, estimate=cv.mean_estimate,
                                title="mean over all starting states (cells), automaton initial",
                                ylabel="mean certified value")
        save_figure(fig, figdir / "learning_curve.png")
        figs.append(Figure("figures/learning_curve.png", "Certified worst-case value (exact evaluation) of the learned "
                           "controller (certified preset, its extracted controller) at each checkpoint, at the model's initial state and averaged over every "
                           "starting state (cell): mean over seeds with the min-max band; dashed: the exact game "
                           "value; dotted: the learner's own Q estimate."))
    if outcome.surrogate is not None and outcome.surrogate.estimate is not None:
        fig, ax = agg_figure(figsize=(4.5, 4.2))
        draw_surrogate_vs_exact(ax, outcome.surrogate.estimate[ctrl_states], outcome.exact.lower[ctrl_states],
                                title="discounted surrogate vs exact value")
        save_figure(fig, figdir / "surrogate_vs_exact.png")
        figs.append(Figure("figures/surrogate_vs_exact.png", "Every controller product state: the value of the "
                           "discounted surrogate of Prop. 1 (what minimax-Q converges to) against the exact value."))
    paras = []
    info = outcome.extra.get("learning") or {}
    runs = info.get("runs")
    if runs:
        b, cfg = outcome.budget, info["config"]
        paper = info.get("paper_recipe") or {}
        paras.append(f"Learning: {len(runs)} minimax-Q runs with the certified preset (the learned controllers) of "
                     f"{cfg['episodes']} episodes x {cfg['steps']} steps ({b.name} budget), "
                     f"seeds {', '.join(map(str, info['seeds']))} (derived from one SeedSequence). "
                     f"Each run's checkpoint and strategies are in {', '.join(runs)}; "
                     f"`secplan evaluate MODEL --strategy DIR/{runs[0]}` re-checks one."
                     + (f" The paper recipe's runs (paper preset, greedy extraction) are in {', '.join(paper['runs'])}."
                        if paper.get("runs") else ""))
    if figs or paras:
        sections.append(Section("Learning and the surrogate", tuple(paras), (), tuple(figs)))
    return sections


def draw_presets_figure(outcome: Outcome, figdir: Path) -> Figure:
    """Each learning preset's curve of the exact worst-case value at the initial state of its
    extracted controller, with the exact game value (``figures/learning_curves_presets.png``)."""
    exact = float(outcome.exact.lower[initial_state(outcome.problem)])
    fig, ax = agg_figure(figsize=(7, 3.8), layout="constrained")
    draw_preset_curves(ax, [(r.preset, r.curve_episodes, r.curve_worst_case) for r in outcome.presets], exact=exact)
    save_figure(fig, figdir / "learning_curves_presets.png")
    return Figure("figures/learning_curves_presets.png",
                  "Exact worst-case value at the initial state of each preset's extracted controller at every "
                  "checkpoint: median over seeds with the min-max band; dashed: the exact game value.")

def draw_why_value(outcome: Outcome, out: Path, stats: dict[str, Any], sigma, tau, who: tuple[str, str],
                   which: int, modes: list[PanelMode], qs: Mapping[str, int]) -> list[Figure]:
    """The figure of the value-0/1 section: the long-run occupancy of the chain that ``sigma``
    (controller) and ``tau`` (attacker) leave (``stats`` from :func:`secplan.reports.tables.round_stats`),
    and those strategies in the first modes."""
    prob = outcome.problem
    P, model = prob.product, prob.model
    st = stats
    figs = []
    if model.grid is not None and "grid_occupancy" in st:
        world, layout = model.grid.world, model.grid.layout
        shown = modes[:2]
        fig, flat = panels(1 + len(shown))
        axes = np.array([flat], dtype=object)
        occ = st["grid_occupancy"]
        draw_values(axes[0, 0], np.where(np.asarray([[world.kind((r, c)) != 1 for c in range(world.shape[1])]
                                                        for r in range(world.shape[0])]), occ, np.nan),
                    vmin=0.0, vmax=max(float(occ.max()), 1e-12), cmap=light_cmap("Greys", 0.8),
                    colorbar_label="fraction of rounds", world=world,
                    title="long run: where the robot is (red: attack rate)")
        att = st["grid_attacks"]
        rr, cc = np.nonzero(att > 1e-6)
        if rr.size:
            axes[0, 0].scatter(cc, rr, s=600 * att[rr, cc] / max(float(att.max()), 1e-12) + 10, color="red",
                               alpha=0.7, zorder=5)
        for i, m in enumerate(shown):
            ax = axes[0, 1 + i]
            q = qs[m.key]
            gc = grid_controller(P, layout, sigma, q)
            ga = grid_attacker(P, layout, gc, tau, q)
            draw_strategy(ax, gc, ga, world=world, title=f"{m.title} (q={q})", legend=i == len(shown) - 1)
            arrow_legend(ax)
        save_figure(fig, out / "figures" / "why_value.png")
        figs.append(Figure("figures/why_value.png",
                           f"Why the value is {which}: left, the long-run fraction of rounds the robot spends in each "
                           f"cell under {who[0]} and {who[1]} (red discs: where attacks happen, area by rate); "
                           f"right, those strategies in the first modes (controller black, attacker red where it "
                           "deviates)."))
    return figs
