"""``secplan reproduce``: the paper's case study end to end (solve, learn, evaluate, report).

The pipeline (:func:`reproduce`):

1. load the model and its objective phi_win = phi_ids | phi_task, translated to a DRA, and build
   the product game from every game state (``secplan.verify.problem.problem.load_problem``);
2. solve the product game exactly (strategy improvement with a certificate) and the discounted
   surrogate of Prop. 1 (values and greedy strategies);
3. learn with minimax-Q over several seeds (generators from one ``SeedSequence``), with
   checkpoints for the learning curve;
4. evaluate every controller strategy exactly (its certified worst-case value, the attacker's
   best response) and every attacker strategy (the controller's best response), and cross-check
   one evaluation with Storm;
5. draw the figures (:mod:`reports.plots`), judge the paper's claims (:mod:`reports.claims`) and
   write the report folder (:mod:`reports.render`): ``index.html``, ``index.md``,
   ``figures/*.png``, ``results.csv``, ``manifest.json``.

Steps 1-4 produce an :class:`Outcome` (plain arrays); :func:`build_report` turns any outcome into
a report, so the figures and the claims do not depend on how the numbers were obtained.

References
----------
Bozkurt, Wang, Pajic, "Secure Planning Against Stealthy Attacks via Model-Free Reinforcement
Learning", ICRA 2021, Section V, Figs. 1-2.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from secplan.learning import MinimaxQConfig
from secplan.learning.run import learn
from secplan.models.game import Owner
from secplan.models.grid import ANOMALY
from secplan.models.io import package_versions
from secplan.reports import claims as C
from secplan.reports.plots.curves import draw_learning_curve, draw_surrogate_vs_exact
from secplan.reports.plots.modes import (
    follow_word,
    grid_attack_effect,
    grid_attacker,
    grid_controller,
    grid_values,
    intended_path,
)
from secplan.reports.plots.strategy import draw_path, draw_strategy
from secplan.reports.plots.values import draw_difference, draw_values, light_cmap
from secplan.reports.render import Figure, Report, Section, Table, save_figure, write_report
from secplan.verify.automata.hoa import to_hoa
from secplan.verify.evaluation import CERTIFICATE_TOL, certify
from secplan.verify.problem.problem import load_problem
from secplan.verify.solvers import solve_game, solve_surrogate
from secplan.verify.storm import check_controller

__all__ = [
    "Budget",
    "BUDGETS",
    "PanelMode",
    "StrategyPair",
    "LearningCurve",
    "StormCheck",
    "Outcome",
    "ReproduceResult",
    "panel_modes",
    "build_report",
    "reproduce",
    "compute",
    "EXTREME_TOLERANCE",
]

EXTREME_TOLERANCE = 1e-9
"""A value within this distance of 0 or 1 is reported as exactly 0 or 1."""


@dataclass(frozen=True)
class Budget:
    """How much learning a run does.

    Attributes
    ----------
    name : "quick" or "paper"
    episodes, steps : minimax-Q episodes and steps (rounds) per episode
    seeds : number of learning runs
    checkpoints : learning-curve points per run (the last one is the end of learning)
    storm_timeout : seconds each Storm cross-check may take
    """

    name: str
    episodes: int
    steps: int
    seeds: int
    checkpoints: int
    storm_timeout: float = 30.0


BUDGETS: dict[str, Budget] = {
    # quick: the whole `reproduce surveillance` in well under 3 minutes on a 2-core machine
    "quick": Budget("quick", episodes=2**14, steps=2**9, seeds=3, checkpoints=8, storm_timeout=30.0),
    # the paper's budget (Section V): 2^19 episodes of 2^10 steps
    "paper": Budget("paper", episodes=2**19, steps=2**10, seeds=3, checkpoints=12, storm_timeout=120.0),
}


@dataclass(frozen=True)
class PanelMode:
    """An automaton mode of interest, found by following the automaton on ``word``."""

    key: str
    title: str
    word: tuple[frozenset[str], ...]


@dataclass(frozen=True, eq=False)
class StrategyPair:
    """Controller and attacker strategies (product arrays, local choice or -1) with their exact
    evaluations.

    Attributes
    ----------
    name : which strategies ("exact optimal", "surrogate greedy", "learned, seed 0", ...)
    controller, attacker : int64 (N,)
    lower : float (N,) certified value of the controller (worst case over all attackers)
    upper : float (N,) or None, value of the controller's best response to the attacker
    estimate : float (N,) or None, the method's own value estimate (surrogate values, Q values)
    response : int64 (N,) or None, the controller's best response to the attacker (attains upper)
    """

    name: str
    controller: NDArray[np.int64]
    attacker: NDArray[np.int64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64] | None = None
    estimate: NDArray[np.float64] | None = None
    response: NDArray[np.int64] | None = None


@dataclass(frozen=True, eq=False)
class LearningCurve:
    """Certified value of the greedy controller at checkpoints.

    ``certified`` and ``estimate`` (the learner's own V) are at the model's initial state,
    ``mean_certified`` and ``mean_estimate`` are means over the controller's game states with the
    automaton initial (every cell of a grid); all have shape (seeds, checkpoints)."""

    episodes: NDArray[np.int64]
    certified: NDArray[np.float64]
    estimate: NDArray[np.float64]
    mean_certified: NDArray[np.float64] | None = None
    mean_estimate: NDArray[np.float64] | None = None


@dataclass(frozen=True)
class StormCheck:
    """Storm's check of one evaluation: status "agrees", "disagrees", "skipped" or "failed"."""

    status: str
    detail: str
    max_difference: float | None = None


@dataclass(frozen=True, eq=False)
class Outcome:
    """Everything the numbers of a report come from.

    ``problem`` is a :class:`secplan.verify.problem.problem.Problem` (model, objective, product);
    ``exact`` holds the exact values in ``lower`` (= ``upper`` where certified).
    """

    problem: Any
    budget: Budget
    exact: StrategyPair
    exact_status: str
    certified: bool
    surrogate: StrategyPair | None
    learned: tuple[StrategyPair, ...]
    curve: LearningCurve | None
    storm: StormCheck
    seconds: dict[str, float]
    seeds: tuple[int, ...] = ()
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class ReproduceResult:
    """What :func:`reproduce` wrote."""

    status: str
    out: Path
    paths: dict[str, Path]
    claims: tuple[C.Claim, ...]
    outcome: Outcome
    seconds: float


# -- modes of interest ---------------------------------------------------------------------------
def _cells_with(world, name: str) -> list[tuple[int, int]]:
    return sorted(c for c, ls in world.labels.items() if name in ls)


def _case_kind(model) -> str | None:
    """"surveillance" or "sequence" when the model is that case study's grid (by name and labels)."""
    grid = getattr(model, "grid", None)
    if grid is None:
        return None
    names = set(grid.world.label_names)
    name = str(getattr(model, "name", ""))
    if name.startswith("surveillance") and {"b", "c", "d"} <= names:
        return "surveillance"
    if name.startswith("sequence") and {"a", "b", "c", "d", "e"} <= names:
        return "sequence"
    return None


def panel_modes(model) -> list[PanelMode]:
    """The automaton modes the figures show, as words to follow from the initial state.

    Surveillance (paper Fig. 1): on the way from b to c (b's letter read) with no anomaly, and
    after leaving b with an anomaly. Sequence (Fig. 2): on the way from d to e (b, c, d read)
    with no anomaly, after an anomaly at d, and in high-alert mode (a second consecutive
    anomaly). Any other grid: the initial mode only.
    """
    world = model.grid.world
    kind = _case_kind(model)
    lab = world.label
    if kind == "surveillance":
        b = lab(_cells_with(world, "b")[0])
        return [
            PanelMode("initial", "initial mode", ()),
            PanelMode("b_to_c", "from b to c, no anomaly", (b,)),
            PanelMode("b_to_c_anomaly", "from b to c, after one anomaly", (b | {ANOMALY},)),
        ]
    if kind == "sequence":
        b, c, d = (lab(_cells_with(world, x)[0]) for x in "bcd")
        return [
            PanelMode("initial", "initial mode", ()),
            PanelMode("d_to_e", "from d to e, no anomaly", (b, c, d)),
            PanelMode("d_to_e_anomaly", "from d to e, after an anomaly", (b, c, d | {ANOMALY})),
            PanelMode("d_to_e_alert", "from d to e, high alert (two anomalies)",
                      (b, c, d | {ANOMALY}, frozenset({ANOMALY}))),
        ]
    return [PanelMode("initial", "initial mode", ())]


# -- claims ---------------------------------------------------------------------------------------
def _judge_claims(outcome: Outcome, modes: dict[str, int]) -> list[C.Claim]:
    model = outcome.problem.model
    kind = _case_kind(model)
    if kind is None:
        return []
    P = outcome.problem.product
    world, layout = model.grid.world, model.grid.layout
    pairs = [outcome.exact] + ([outcome.surrogate] if outcome.surrogate else []) + list(outcome.learned)
    out: list[C.Claim] = []
    if kind == "surveillance":
        b, c = _cells_with(world, "b")[0], _cells_with(world, "c")[0]
        short_via = ((b[0] + c[0]) // 2, (b[1] + c[1]) // 2)
        shortest = abs(b[0] - c[0]) + abs(b[1] - c[1])
        q0 = int(P.dra.initial)
        for pair in pairs:
            path = intended_path(P, world, layout, pair.controller, b, q0, c)
            out.append(C.check_long_path(path, short_via, shortest, pair.name))
            raw = C.attacker_acts_along(P, layout, path, pair.attacker)
            acts = C.attacker_acts_along(P, layout, path, pair.attacker, _tie_values(outcome, pair)) \
                if _tie_values(outcome, pair) is not None else raw
            out.append(C.check_attacker_quiet(path, acts, pair.name, deviations=raw))
    else:
        danger, goal = _cells_with(world, "a"), _cells_with(world, "e")
        for pair in pairs:
            for key in ("d_to_e", "initial"):
                v = grid_values(P, layout, pair.lower, modes[key])
                out.append(C.check_right_lower(v, pair.name, key.replace("_", " ")))
        for pair in pairs:
            q = modes["d_to_e_alert"]
            gc = grid_controller(P, layout, pair.controller, q)
            ga = grid_attacker(P, layout, gc, pair.attacker, q)
            tv = _tie_values(outcome, pair)
            eff = grid_attack_effect(P, layout, gc, pair.attacker, tv, q) if tv is not None else None
            out.append(C.check_high_alert(world, gc, ga, danger, goal, pair.name, "high alert", effect=eff))
    return out


def _tie_values(outcome: Outcome, pair: StrategyPair) -> NDArray[np.float64] | None:
    """Values that decide whether an attacker's deviation matters: the exact game values for the
    exact optimal pair (its choice among equally good actions is the solver's, arbitrary); None
    (every deviation counts) for the other pairs."""
    return outcome.exact.lower if pair is outcome.exact else None


# -- figures --------------------------------------------------------------------------------------
def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _strategy_figure(outcome: Outcome, pair: StrategyPair, modes: list[PanelMode], qs: dict[str, int],
                     path_for: dict[str, Any], fname: Path, values: bool) -> None:
    """One panel per mode: arrows (controller black, attacker red where it deviates), on the
    value map of the pair's certified value (``values``) or on the labelled grid."""
    plt = _plt()
    P = outcome.problem.product
    world, layout = outcome.problem.model.grid.world, outcome.problem.model.grid.layout
    n = len(modes)
    fig, axes = plt.subplots(1, n, figsize=(4.8 * n, 3.9), squeeze=False, layout="constrained")
    for i, (ax, m) in enumerate(zip(axes[0], modes)):
        q = qs[m.key]
        gc = grid_controller(P, layout, pair.controller, q)
        ga = grid_attacker(P, layout, gc, pair.attacker, q)
        tv = _tie_values(outcome, pair)
        idle = grid_attack_effect(P, layout, gc, pair.attacker, tv, q) <= 1e-9 if tv is not None else None
        title = f"{m.title} (q={q})"
        if values:
            draw_values(ax, grid_values(P, layout, pair.lower, q), world=world, colorbar_label="certified value",
                        cmap=light_cmap())
            draw_strategy(ax, gc, ga, title=title, indifferent=idle)
        else:
            draw_strategy(ax, gc, ga, world=world, title=title, legend=i == n - 1, indifferent=idle)
        if m.key in path_for:
            draw_path(ax, path_for[m.key].cells)
    fig.suptitle(pair.name, fontsize=10)
    save_figure(fig, fname)


def _draw_all(outcome: Outcome, out: Path, modes: list[PanelMode], qs: dict[str, int]) -> list[Section]:
    """Write every figure under ``out/figures`` and return the report sections that show them."""
    plt = _plt()
    figdir = out / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    prob = outcome.problem
    model, P = prob.model, prob.product
    kind = _case_kind(model)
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
                b, c = _cells_with(world, "b")[0], _cells_with(world, "c")[0]
                paths["b_to_c"] = intended_path(P, world, layout, pair.controller, b, q0, c)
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
            fig, axes = plt.subplots(1, 3, figsize=(15, 3.9), layout="constrained")
            draw_values(axes[0], ex, title="exact game value", world=world, annotate=True)
            draw_values(axes[1], lc, title=f"learned controller, certified (mean of {len(outcome.learned)} seeds)",
                        world=world, annotate=True)
            draw_difference(axes[2], ex, lc, title="exact minus learned certified", annotate=True)
            save_figure(fig, figdir / "values_exact_vs_learned.png")
            figs.append(Figure("figures/values_exact_vs_learned.png", "Per cell, automaton in its initial state: the "
                               "exact game value, the certified (worst-case) value of the learned greedy controller, "
                               "and their difference (the learned controller's optimality gap)."))
        else:
            fig, ax = plt.subplots(figsize=(5.5, 4))
            draw_values(ax, ex, title="exact game value", world=world, annotate=True)
            save_figure(fig, figdir / "values_exact.png")
            figs.append(Figure("figures/values_exact.png", "Exact game value per cell (initial mode)."))
        sections.append(Section("Values per cell", (), (), tuple(figs)))

    figs = []
    if outcome.curve is not None and outcome.curve.episodes.size:
        cv = outcome.curve
        two = cv.mean_certified is not None
        fig, axes = plt.subplots(1, 2 if two else 1, figsize=(11 if two else 6, 3.8), squeeze=False,
                                 layout="constrained")
        draw_learning_curve(axes[0, 0], cv.episodes, cv.certified, exact=float(outcome.exact.lower[_init(prob)]),
                            estimate=cv.estimate, title="at the initial state")
        if two:
            g = prob.model.game
            cs = np.flatnonzero(np.asarray(g.owner) == Owner.CONTROLLER)
            n = P.index.table[cs, int(P.dra.initial)]
            exact_mean = float(np.mean(outcome.exact.lower[n[n >= 0]]))
            draw_learning_curve(axes[0, 1], cv.episodes, cv.mean_certified, exact=exact_mean, estimate=cv.mean_estimate,
                                title="mean over all starting states (cells), automaton initial",
                                ylabel="mean certified value")
        save_figure(fig, figdir / "learning_curve.png")
        figs.append(Figure("figures/learning_curve.png", "Certified worst-case value (exact evaluation) of the greedy "
                           "controller at each checkpoint, at the model's initial state and averaged over every "
                           "starting state (cell): mean over seeds with the min-max band; dashed: the exact game "
                           "value; dotted: the learner's own Q estimate."))
    if outcome.surrogate is not None and outcome.surrogate.estimate is not None:
        fig, ax = plt.subplots(figsize=(4.5, 4.2))
        draw_surrogate_vs_exact(ax, outcome.surrogate.estimate[ctrl_states], outcome.exact.lower[ctrl_states],
                                title="discounted surrogate vs exact value")
        save_figure(fig, figdir / "surrogate_vs_exact.png")
        figs.append(Figure("figures/surrogate_vs_exact.png", "Every controller product state: the value of the "
                           "discounted surrogate of Prop. 1 (what minimax-Q converges to) against the exact value."))
    paras = []
    runs = (outcome.extra.get("learning") or {}).get("runs")
    if runs:
        b = outcome.budget
        paras.append(f"Learning: {len(runs)} minimax-Q runs of {b.episodes} episodes x {b.steps} steps ({b.name} budget), "
                     f"seeds {', '.join(map(str, outcome.extra['learning']['seeds']))} (derived from one SeedSequence). "
                     f"Each run's checkpoint and greedy strategies are in {', '.join(runs)}; "
                     "`secplan evaluate MODEL --strategy DIR/runs/seed-0` re-checks one.")
    if figs or paras:
        sections.append(Section("Learning and the surrogate", tuple(paras), (), tuple(figs)))
    return sections


def _init(problem) -> int:
    return int(problem.product.index.encode(int(problem.model.game.initial[0]), int(problem.product.dra.initial)))


# -- value 0 / 1 ----------------------------------------------------------------------------------
def _upper(pair: StrategyPair) -> NDArray[np.float64]:
    return pair.upper if pair.upper is not None else pair.lower


def _round_stats(problem, lr: C.LongRun) -> dict[str, Any]:
    """Per-round long-run statistics of a chain: every round passes exactly one nature state
    (grid games), so the nature states' occupancy normalised to 1 is the fraction of rounds."""
    P, model = problem.product, problem.model
    nat = np.flatnonzero(np.asarray(P.owner) == Owner.NATURE)
    occ = lr.occupancy[nat]
    tot = float(occ.sum())
    out: dict[str, Any] = {"bottom_sccs": len(lr.bottom), "accepting": [bool(a) for a in lr.accepting],
                           "absorption": [float(x) for x in lr.absorption], "win_probability": lr.win_probability}
    if tot <= 0 or model.grid is None:
        return out
    w = occ / tot
    layout, world = model.grid.layout, model.grid.world
    gs = P.index.game_state[nat]
    attack = layout.attack_action[gs] != layout.control_action[gs]
    cells = layout.state_cell[gs]
    # anomaly probability of every nature state's round
    letters = P.game.letters
    es = np.asarray(P.entry_start)
    rows = np.asarray(P.row_start)[nat]
    anom = np.zeros(nat.size)
    for i, r in enumerate(rows):
        for e in range(es[r], es[r + 1]):
            l = int(P.letter[e])
            if l >= 0 and ANOMALY in letters[l]:
                anom[i] += float(P.probability[e])
    grid_occ = np.zeros(world.shape)
    grid_att = np.zeros(world.shape)
    np.add.at(grid_occ, (cells[:, 0], cells[:, 1]), w)
    np.add.at(grid_att, (cells[:, 0], cells[:, 1]), w * attack)
    out.update({"attack_rate": float(np.sum(w * attack)), "anomaly_rate": float(np.sum(w * anom)),
                "grid_occupancy": grid_occ, "grid_attacks": grid_att,
                "modes": sorted({int(q) for b in lr.bottom for q in P.index.aut_state[b]})})
    if "d" in world.label_names:
        outside = np.array(["d" not in world.label((int(r), int(c))) for r, c in cells])
        out["outside_d_rate"] = float(np.sum(w * outside))
    out["label_rates"] = {l: float(np.sum(w * np.array([l in world.label((int(r), int(c))) for r, c in cells])))
                          for l in world.label_names}
    return out


def _extreme_section(outcome: Outcome, out: Path, qs: dict[str, int], modes: list[PanelMode]) -> Section | None:
    """When the exact value at the initial state is 0 or 1: say so plainly and show why, with
    the winning player's optimal strategy against the other player's best response and the
    long run of the chain they leave."""
    prob = outcome.problem
    P, model = prob.product, prob.model
    i0 = _init(prob)
    v0 = float(outcome.exact.lower[i0])
    if EXTREME_TOLERANCE < v0 < 1 - EXTREME_TOLERANCE:
        return None
    which = 0 if v0 <= EXTREME_TOLERANCE else 1
    ex = outcome.exact
    ctrl = np.flatnonzero(P.owner == Owner.CONTROLLER)
    n_same = int(np.sum(np.abs(ex.lower[ctrl] - which) <= EXTREME_TOLERANCE))
    cells0 = None
    if model.grid is not None:
        g = grid_values(P, model.grid.layout, ex.lower, int(P.dra.initial))
        cells0 = (int(np.sum(np.abs(g - which) <= EXTREME_TOLERANCE)), int(np.sum(np.isfinite(g))))
    paras = [
        f"The exact game value at the initial state is {which}. "
        + ("No controller strategy satisfies phi_win with positive probability against every attacker: the "
           "attacker's optimal strategy makes every controller lose almost surely (the best any controller achieves "
           f"against it, its upper bound U, is {_upper(ex)[i0]:.3g} here)." if which == 0 else
           "The controller's optimal strategy satisfies phi_win almost surely against every attacker (its certified "
           f"lower bound L is {ex.lower[i0]:.3g} here).")
        + (f" {cells0[0]} of {cells0[1]} cells have value {which} with the automaton in its initial state;" if cells0 else "")
        + f" {n_same} of {ctrl.size} controller product states (cell x mode) have value {which}.",
    ]
    if which == 0:
        # the optimal attacker defeats every controller (U = 0); watch it against a controller that
        # tries: the surrogate-greedy one when there is one, else the best response to it
        if outcome.surrogate is not None:
            sigma, who = outcome.surrogate.controller, "the surrogate-greedy controller"
        elif ex.response is not None:
            sigma, who = ex.response, "the controller's best response to it"
        else:
            return Section(f"Why the exact value is {which}", tuple(paras))
        tau, who = ex.attacker, ("the optimal attacker", who)
    else:
        sigma, tau, who = ex.controller, ex.attacker, ("the optimal controller", "the attacker's strategy")
    lr = C.long_run(P, sigma, tau, i0)
    st = _round_stats(prob, lr)
    acc = sum(st["accepting"])
    paras.append(
        f"Under {who[0]} and {who[1]}, the play from the initial state ends in one of {st['bottom_sccs']} "
        f"bottom strongly connected components of the resulting Markov chain ({acc} of them accepting); "
        f"Pr(phi_win) = {st['win_probability']:.6f}, which recomputes the value from the chain."
        + (" No bottom component is accepting, so almost every run satisfies neither phi_ids (the intrusion "
           "detector never fires) nor phi_task." if acc == 0 else ""))
    if "attack_rate" in st:
        bits = [f"the attacker attacks in {st['attack_rate']:.1%} of the rounds",
                f"an anomaly occurs in {st['anomaly_rate']:.1%} of them"]
        if "outside_d_rate" in st:
            bits.append(f"the robot is outside the safe region d in {st['outside_d_rate']:.1%} of them")
        bits = [b.replace(" of the rounds", "").replace(" of them", "") for b in bits]
        rates = st.get("label_rates", {})
        if rates:
            bits.append("it is in a cell labelled " + ", ".join(f"{l} in {r:.2%}" for l, r in sorted(rates.items())))
        paras.append("In the long run " + ", ".join(bits) + f" of the rounds; the automaton modes of the bottom "
                     f"components are {', '.join(map(str, st['modes']))}.")
    if which == 0:
        paras.append("Because every controller is optimal in the worst case here, the route and behaviour claims below "
                     "are judged on the surrogate-greedy and the learned strategies as well as on the exact solver's; "
                     "each claim names the strategy it is about.")
    figs = []
    if model.grid is not None and "grid_occupancy" in st:
        world, layout = model.grid.world, model.grid.layout
        plt = _plt()
        shown = modes[:2]
        fig, axes = plt.subplots(1, 1 + len(shown), figsize=(4.8 * (1 + len(shown)), 3.9), squeeze=False,
                                 layout="constrained")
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
        save_figure(fig, out / "figures" / "why_value.png")
        figs.append(Figure("figures/why_value.png",
                           f"Why the value is {which}: left, the long-run fraction of rounds the robot spends in each "
                           f"cell under {who[0]} and {who[1]} (red discs: where attacks happen, area by rate); "
                           f"right, those strategies in the first modes (controller black, attacker red where it "
                           "deviates)."))
    return Section(f"Why the exact value is {which}", tuple(paras), (), tuple(figs))


# -- tables ---------------------------------------------------------------------------------------
def _headline(outcome: Outcome) -> Table:
    prob = outcome.problem
    P = prob.product
    i0 = _init(prob)
    ex = outcome.exact
    rows: list[tuple[Any, ...]] = [
        ("model", getattr(prob.model, "name", "")),
        ("objective phi_win", _objective_text(prob)),
        ("game states", prob.model.game.num_states),
        ("automaton states", P.dra.num_states),
        ("LTL translator", outcome.extra.get("backend", "own")),
        ("product states", P.num_states),
        ("exact game value at the initial state", float(ex.lower[i0])),
        ("exact: lower / upper bound", f"{ex.lower[i0]:.6f} / {(ex.upper if ex.upper is not None else ex.lower)[i0]:.6f}"),
        ("exact value certified (lower = upper everywhere)", bool(outcome.certified)),
        ("exact solver status", outcome.exact_status),
    ]
    if outcome.surrogate is not None:
        s = outcome.surrogate
        rows.append(("surrogate value (Prop. 1) at the initial state",
                     float(s.estimate[i0]) if s.estimate is not None else None))
        rows.append(("certified value of the surrogate-greedy controller", float(s.lower[i0])))
    if outcome.learned:
        cert = np.array([p.lower[i0] for p in outcome.learned])
        est = np.array([p.estimate[i0] if p.estimate is not None else np.nan for p in outcome.learned])
        rows.append((f"learned: certified value, mean (min, max) of {cert.size} seeds",
                     f"{cert.mean():.4f} ({cert.min():.4f}, {cert.max():.4f})"))
        rows.append(("learned: Q estimate at the initial state, mean", float(np.nanmean(est))))
        rows.append(("learned: optimality gap (exact - certified), mean", float(ex.lower[i0] - cert.mean())))
        b = outcome.budget
        rows.append(("learning budget", f"{b.name}: {len(outcome.learned)} seeds x {b.episodes} episodes x {b.steps} steps"))
    rows.append(("Storm cross-check", f"{outcome.storm.status}: {outcome.storm.detail}"))
    for k, v in outcome.seconds.items():
        rows.append((f"time: {k} (s)", round(float(v), 2)))
    return Table(("quantity", "value"), tuple(rows), ident="headline")


def _objective_text(problem) -> str:
    obj = problem.objective
    text = getattr(obj, "text", None)
    if text:
        return str(text)
    return f"automaton ({getattr(obj, 'origin', 'HOA')})"


def _results(outcome: Outcome) -> Table:
    """Per cell (grid) or per game state (otherwise), automaton in its initial state."""
    prob = outcome.problem
    P, model = prob.product, prob.model
    q0 = int(P.dra.initial)
    if model.grid is not None:
        world, layout = model.grid.world, model.grid.layout
        keys = [(f"{r}", f"{c}", ",".join(sorted(world.label((r, c))))) for r, c in world.cells()]
        states = [layout.controller_state(cell) for cell in world.cells()]
        head = ["row", "column", "labels"]
    else:
        game = model.game
        states = [s for s in range(game.num_states) if game.owner[s] == Owner.CONTROLLER] or list(range(game.num_states))
        keys = [(str(s), game.state_name(s)) for s in states]
        head = ["state", "name"]
    n = np.array([P.index.encode(s, q0) for s in states], dtype=np.int64)
    ok = n >= 0
    ns = np.where(ok, n, 0)

    def col(arr):
        if arr is None:
            return [None] * len(states)
        return [float(arr[j]) if k else None for j, k in zip(ns, ok)]

    cols = {"exact_value": col(outcome.exact.lower)}
    if outcome.exact.upper is not None:
        cols["exact_upper"] = col(outcome.exact.upper)
    if outcome.surrogate is not None:
        cols["surrogate_value"] = col(outcome.surrogate.estimate)
        cols["surrogate_greedy_certified"] = col(outcome.surrogate.lower)
    if outcome.learned:
        L = np.array([p.lower for p in outcome.learned])
        Q = np.array([p.estimate if p.estimate is not None else np.full(P.num_states, np.nan) for p in outcome.learned])
        with np.errstate(invalid="ignore"):
            qmean = np.where(np.all(np.isnan(Q), axis=0), np.nan, np.nansum(Q, axis=0) / np.maximum(1, np.sum(~np.isnan(Q), axis=0)))
        cols["learned_q_estimate"] = col(qmean)
        cols["learned_certified"] = col(L.mean(axis=0))
        cols["learned_certified_min"] = col(L.min(axis=0))
        cols["gap"] = col(outcome.exact.lower - L.mean(axis=0))
    rows = tuple(tuple(k) + tuple(c[i] for c in cols.values()) for i, k in enumerate(keys))
    return Table(tuple(head) + tuple(cols), rows, title="per cell, automaton in its initial state", ident="results")


def _claims_section(claims: Sequence[C.Claim]) -> Section:
    rows = tuple((c.statement, c.strategy, c.holds, c.detail) for c in claims)
    t = Table(("claim", "strategy", "holds", "numbers"), rows, ident="claims")
    paras = ("Every verdict is computed from the strategies and values of this run; the thresholds: "
             f"'first cells' = the first {C.FIRST_CELLS_FRACTION:.0%} of the path, 'most' = at least half, "
             f"'a few cells' = at most {C.FEW_CELLS_FRACTION:.0%} of the cells, 'next to' = at least "
             f"{C.NEAR_FRACTION:.0%} of the attacked cells within one cell of the danger zone or the goal. "
             "Paths follow the controller's intended moves with the automaton advanced on the cell letters.",)
    return Section("The paper's claims", paras, (t,))


# -- the report -----------------------------------------------------------------------------------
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
        claims = _judge_claims(outcome, qs)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    extreme = _extreme_section(outcome, out, qs, modes) if model.grid is not None else _extreme_section_plain(outcome)
    if extreme is not None:
        sections.append(extreme)
    if claims:
        sections.append(_claims_section(claims))
    sections += _draw_all(outcome, out, modes, qs)
    head = _headline(outcome)
    i0 = _init(prob)
    summary = [f"secplan reproduce of {getattr(model, 'name', 'the model')}: exact solution of the product game, "
               "minimax-Q learning, and exact (certified) evaluation of the learned strategies."]
    line = (f"Exact game value at the initial state: {float(outcome.exact.lower[i0]):.6f} "
            f"({'certified' if outcome.certified else 'not certified'}).")
    if outcome.learned:
        cert = np.array([p.lower[i0] for p in outcome.learned])
        line += f" Learned controllers ({cert.size} seeds) certify {cert.mean():.6f} on average there."
    if claims:
        by_key: dict[str, list[C.Claim]] = {}
        for c in claims:
            by_key.setdefault(c.key, []).append(c)
        line += " Paper claims: " + "; ".join(
            f"{k}: holds for {sum(c.holds is True for c in cs)} of {len(cs)} strategy checks" for k, cs in by_key.items()
        ) + " (details below)."
    summary.append(line)
    intro = tuple(summary)
    man = dict(manifest or {})
    man.setdefault("modes", {m.key: {"state": qs[m.key], "word": [sorted(l) for l in m.word]} for m in modes})
    man.setdefault("claims", [{"key": c.key, "strategy": c.strategy, "holds": c.holds, "numbers": c.numbers}
                              for c in claims])
    man.setdefault("headline", {str(k): v for k, v in head.rows})
    return Report(f"secplan reproduce: {getattr(model, 'name', '')}", head, tuple(sections), _results(outcome), man,
                  intro), claims


def _extreme_section_plain(outcome: Outcome) -> Section | None:
    v0 = float(outcome.exact.lower[_init(outcome.problem)])
    if EXTREME_TOLERANCE < v0 < 1 - EXTREME_TOLERANCE:
        return None
    which = 0 if v0 <= EXTREME_TOLERANCE else 1
    return Section(f"Why the exact value is {which}", (f"The exact game value at the initial state is {which}.",))


# -- computing an outcome --------------------------------------------------------------------------
def _seed_states(seed: int, n: int) -> list[int]:
    """``n`` independent 64-bit stream states from one SeedSequence (STYLE 8)."""
    return [int(c.generate_state(1, dtype=np.uint64)[0]) for c in np.random.SeedSequence(seed).spawn(n)]


def _solve_exact(problem, progress: Callable[[str], None] | None = None) -> tuple[StrategyPair, str, bool, float]:
    """The exact game solution (strategy improvement) with its L = U certificate, exactly as
    ``secplan solve`` computes it (same tolerance, no warm start)."""
    t0 = time.perf_counter()
    sol = solve_game(problem.product, tol=CERTIFICATE_TOL, progress=progress)
    pair = StrategyPair("exact optimal", np.asarray(sol.controller), np.asarray(sol.attacker),
                        np.asarray(sol.values), np.asarray(sol.upper), None, None)
    status = (f"{sol.status} ({sol.iterations} strategy evaluations, {sol.escapes} escapes; "
              f"{int(np.sum(sol.certified))} of {sol.certified.size} states certified, max gap {sol.max_gap:.2e})")
    return pair, status, bool(sol.status == "certified"), time.perf_counter() - t0


def _solve_surrogate(problem) -> tuple[StrategyPair, float]:
    h = problem.model.hyper
    t0 = time.perf_counter()
    s = solve_surrogate(problem.product, h.gamma, h.gamma_B, h.gamma_C)
    cert = certify(problem.product, s.controller, s.attacker)
    return (StrategyPair("surrogate greedy", s.controller, s.attacker, cert.lower, cert.upper, s.values,
                         cert.upper_eval.strategy),
            time.perf_counter() - t0)


def _learning_config(problem, budget: Budget):
    changes: dict[str, Any] = {"episodes": budget.episodes, "steps": budget.steps}
    if budget.name != "paper":
        # a short run: the schedules reach their floor halfway through (the paper's 2^-15 per
        # episode would leave alpha and epsilon near their start values)
        h = problem.model.hyper
        changes["alpha_decay"] = (h.alpha_start - h.alpha_end) / max(1.0, 0.5 * budget.episodes)
        changes["epsilon_decay"] = (h.epsilon_start - h.epsilon_end) / max(1.0, 0.5 * budget.episodes)
    return MinimaxQConfig.from_hyperparameters(problem.model.hyper, **changes)


def _learn(problem, budget: Budget, seeds: int, seed: int, runs_dir: Path | None,
           progress: Callable[[str], None] | None) -> tuple[tuple[StrategyPair, ...], LearningCurve, float, dict[str, Any]]:
    """``seeds`` runs of :func:`learning.run.learn` (each writes its run directory under
    ``runs_dir``, so ``secplan evaluate --strategy`` can read it), then the exact certificate of
    every learned pair."""
    import tempfile

    P = problem.product
    g0 = int(problem.model.game.initial[0])
    cfg = _learning_config(problem, budget)
    cell_state = problem.model.grid.layout.cell_state if problem.model.grid is not None else None
    text = getattr(problem.objective, "text", None)
    pairs, cert_curve, est_curve, run_seeds, marks = [], [], [], [], np.zeros(0, dtype=np.int64)
    mean_cert, mean_est = [], []
    ctrl_states = np.flatnonzero(np.asarray(problem.model.game.owner) == Owner.CONTROLLER)
    t0 = time.perf_counter()
    t_learn = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        base = runs_dir if runs_dir is not None else Path(tmp)
        for k, s in enumerate(_seed_states(seed, seeds)):
            s = int(s % 2**63)  # an int seed for learn's own SeedSequence, derived from ours
            res = learn(P, base / f"seed-{k}", cfg, seed=s, checkpoints=budget.checkpoints,
                        model=str(getattr(problem.model, "name", "")), formula=text, cell_state=cell_state)
            t_learn += res.seconds_learning
            marks = np.asarray(res.curve["episodes"], dtype=np.int64)
            cc = np.asarray(res.curve["certified"], dtype=float)[:, g0]
            ec = np.asarray(res.curve["estimate"], dtype=float)[:, g0]
            mean_cert.append(np.nanmean(np.asarray(res.curve["certified"], dtype=float)[:, ctrl_states], axis=1))
            mean_est.append(np.nanmean(np.asarray(res.curve["estimate"], dtype=float)[:, ctrl_states], axis=1))
            cert = certify(P, res.controller, res.attacker)
            pairs.append(StrategyPair(f"learned, seed {k}", res.controller, res.attacker, cert.lower, cert.upper,
                                      res.estimate, cert.upper_eval.strategy))
            cert_curve.append(cc)
            est_curve.append(ec)
            run_seeds.append(s)
            if progress:
                progress(f"learned, seed {k}: certified {cc[-1]:.4f}, Q estimate {ec[-1]:.4f} at the initial state "
                         f"({res.seconds_learning:.1f} s of minimax-Q)")
    curve = LearningCurve(marks, np.array(cert_curve), np.array(est_curve), np.array(mean_cert), np.array(mean_est))
    info = {"config": cfg.to_dict(), "seeds": run_seeds, "seconds_minimax_q": t_learn,
            "runs": [f"runs/seed-{k}" for k in range(seeds)] if runs_dir is not None else None}
    return tuple(pairs), curve, time.perf_counter() - t0, info


STORM_PRECISION = 1e-8
"""Absolute precision of Storm's interval iteration (sound; agreement is judged at 1e-6)."""
STORM_TIMEOUT = 60.0
"""Default seconds one Storm check may take (budgets set their own)."""


def _call_with_timeout(fn: Callable[..., Any], args: tuple[Any, ...], seconds: float) -> tuple[str, Any]:
    """Run ``fn(*args)`` in a forked child process; ``("ok", result)``, ``("error", message)``
    or ``("timeout", None)``. The child is killed on timeout (Storm's model checking cannot be
    interrupted from Python)."""
    import multiprocessing as mp

    try:
        ctx = mp.get_context("fork")
    except ValueError:  # pragma: no cover - no fork (not Linux): run inline
        try:
            return "ok", fn(*args)
        except Exception as exc:
            return "error", f"{type(exc).__name__}: {exc}"
    recv, send = ctx.Pipe(duplex=False)

    def child() -> None:
        try:
            send.send(("ok", fn(*args)))
        except BaseException as exc:  # reported to the parent
            send.send(("error", f"{type(exc).__name__}: {exc}"))

    proc = ctx.Process(target=child, daemon=True)
    proc.start()
    send.close()
    try:
        if recv.poll(seconds):
            return recv.recv()
        return "timeout", None
    except EOFError:
        return "error", f"the Storm process ended without a result (exit code {proc.exitcode})"
    finally:
        if proc.is_alive():
            proc.kill()
        proc.join(5)
        recv.close()


def _storm_values(product, controller, text, precision=STORM_PRECISION):
    r = check_controller(product, controller, text, precision=precision)
    return np.asarray(r.values), np.asarray(r.checked), float(r.check_seconds)


def _storm_check(problem, pairs: Sequence[StrategyPair], tol: float = 1e-6,
                 timeout: float = STORM_TIMEOUT) -> StormCheck:
    """Hand Storm the MDP induced by each controller with the original LTL formula and compare
    its Pmin with secplan's certified values at every state with the automaton initial. Each
    Storm call runs in a child process and gets ``timeout`` seconds."""
    text = getattr(problem.objective, "text", None)
    if not text:
        return StormCheck("skipped", "the objective is a HOA automaton, not a formula Storm can read")
    import importlib.util

    if importlib.util.find_spec("stormpy") is None:
        return StormCheck("skipped", "stormpy is not installed")
    worst, names, secs, states, notes = 0.0, [], 0.0, 0, []
    for pair in pairs:
        status, res = _call_with_timeout(_storm_values, (problem.product, pair.controller, text), timeout)
        if status == "timeout":
            notes.append(f"{pair.name}: Storm did not finish within {timeout:g} s")
            continue
        if status == "error":  # a cross-check: Storm's failure is reported, not fatal
            notes.append(f"{pair.name}: {res}")
            continue
        values, chk, t = res
        d = float(np.max(np.abs(values[chk] - np.asarray(pair.lower)[chk]))) if chk.any() else 0.0
        worst = max(worst, d)
        names.append(pair.name)
        secs += t
        states = int(chk.sum())
    if not names:
        timed_out = all("did not finish" in n for n in notes)
        return StormCheck("timed out" if timed_out else "failed", "; ".join(notes))
    status = "agrees" if worst <= tol else "disagrees"
    detail = (f"Storm's Pmin of phi_win on the MDP induced by the {' and the '.join(names)} "
              f"controller{'s' if len(names) > 1 else ''} vs secplan's certified values at {states} states "
              f"(automaton initial): max difference {worst:.2e} (Storm check {secs:.1f} s)")
    if notes:
        detail += "; not checked: " + "; ".join(notes)
    return StormCheck(status, detail, worst)


def compute(problem, budget: Budget, seeds: int | None = None, seed: int = 0,
            progress: Callable[[str], None] | None = None, runs_dir: str | Path | None = None) -> Outcome:
    """Solve, learn and evaluate: the numbers of a report. Learning runs are written under
    ``runs_dir`` (``seed-0``, ``seed-1``, ...) when given."""
    seeds = budget.seeds if seeds is None else int(seeds)
    if seeds < 0:
        raise ValueError(f"--seeds {seeds}: must be >= 0")
    secs: dict[str, float] = {}
    say = progress or (lambda m: None)
    exact, status, certified, secs["exact solve and certificate"] = _solve_exact(problem)
    say(f"exact: {status}")
    surrogate = None
    extra: dict[str, Any] = {}
    if problem.product.num_pairs == 1:
        surrogate, secs["surrogate solve and evaluation"] = _solve_surrogate(problem)
    learned: tuple[StrategyPair, ...] = ()
    curve = None
    if seeds > 0:
        learned, curve, secs["learning and evaluations"], extra["learning"] = _learn(
            problem, budget, seeds, seed, Path(runs_dir) if runs_dir is not None else None, progress)
    t1 = time.perf_counter()
    storm = _storm_check(problem, [exact] + ([surrogate] if surrogate else []) + list(learned[:1]),
                         timeout=budget.storm_timeout)
    secs["Storm cross-check"] = time.perf_counter() - t1
    return Outcome(problem, budget, exact, status, certified, surrogate, learned, curve, storm, secs,
                   tuple(range(seeds)), extra)


def reproduce(model: str, out: str | Path, ids: str = "paper", formula: str | None = None,
              controller: str | None = None, budget: str = "quick", seeds: int | None = None, seed: int = 0,
              backend: str = "own", progress: Callable[[str], None] | None = None) -> ReproduceResult:
    """Run the whole pipeline for ``model`` and write the report folder ``out``.

    Raises
    ------
    ValueError
        Unknown budget, a model or formula that cannot be loaded.
    """

    if budget not in BUDGETS:
        raise ValueError(f"budget {budget!r}: expected one of {', '.join(BUDGETS)}")
    t0 = time.perf_counter()
    out = Path(out)
    t1 = time.perf_counter()
    problem = load_problem(model, ids=ids, formula=formula, controller=controller, backend=backend)
    t_load = time.perf_counter() - t1
    outcome = compute(problem, BUDGETS[budget], seeds, seed, progress, runs_dir=out / "runs")
    outcome.seconds["model, translation and product"] = t_load
    outcome.seconds.update({k: outcome.seconds.pop(k) for k in list(outcome.seconds) if k != "model, translation and product"})
    t2 = time.perf_counter()
    manifest = _manifest(outcome, model, ids, formula, budget, seed)
    manifest["command"]["backend"] = backend
    outcome.extra["backend"] = backend
    report, claims = build_report(outcome, out, manifest)
    paths = write_report(out, report)
    total = time.perf_counter() - t0
    return ReproduceResult("written", out, paths, tuple(claims), outcome, total)


def _manifest(outcome: Outcome, model: str, ids: str, formula: str | None, budget: str, seed: int) -> dict[str, Any]:
    prob = outcome.problem
    versions = package_versions("secplan", "numpy", "scipy", "matplotlib", "numba", "stormpy", "spottl")
    try:
        hoa = to_hoa(prob.product.dra)
    except Exception:  # pragma: no cover - the manifest is best effort on the HOA text
        hoa = None
    i0 = _init(prob)
    return {
        "command": {"model": model, "ids": ids, "formula": formula, "budget": budget, "seed": seed},
        "formula": _objective_text(prob),
        "automaton_hoa": hoa,
        "sizes": prob.product.sizes(),
        "budget": dataclass_dict(outcome.budget),
        "seed_entropy": seed,
        "learning": outcome.extra.get("learning"),
        "exact": {"value": float(outcome.exact.lower[i0]), "status": outcome.exact_status,
                  "certified": outcome.certified},
        "storm": dataclass_dict(outcome.storm),
        "seconds": outcome.seconds,
        "versions": versions,
    }


def dataclass_dict(obj: Any) -> dict[str, Any]:
    import dataclasses

    return dataclasses.asdict(obj)
