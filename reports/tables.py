"""The report's text: tables (headline, per-cell results, claims) and the sections in words
(why the exact value is 0 or 1, with the long-run statistics of the chain that explains it).

Everything here reads an :class:`secplan.reports.studies.pipeline.Outcome`; :mod:`secplan.reports.render` turns the
tables and sections into HTML, Markdown and CSV.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from secplan.models.game import Owner
from secplan.models.grid import ANOMALY
from secplan.reports import claims as C
from secplan.reports.cases import PanelMode
from secplan.reports.figures import draw_why_value
from secplan.reports.studies.pipeline import Outcome, StrategyPair, initial_state
from secplan.reports.plots.modes import grid_values
from secplan.reports.render import Section, Table

__all__ = ["EXTREME_TOLERANCE", "round_stats", "extreme_section", "extreme_section_plain", "headline",
           "objective_text", "results", "claims_section"]

EXTREME_TOLERANCE = 1e-9
"""A value within this distance of 0 or 1 is reported as exactly 0 or 1."""


def _upper(pair: StrategyPair) -> NDArray[np.float64]:
    return pair.upper if pair.upper is not None else pair.lower


def round_stats(problem, lr: C.LongRun) -> dict[str, Any]:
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
    letter = P.letter  # derived from base_row on every access: once
    for i, r in enumerate(rows):
        for e in range(es[r], es[r + 1]):
            l = int(letter[e])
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


def extreme_section(outcome: Outcome, out: Path, qs: Mapping[str, int], modes: list[PanelMode]) -> Section | None:
    """When the exact value at the initial state is 0 or 1: say so plainly and show why, with
    the winning player's optimal strategy against the other player's best response and the
    long run of the chain they leave."""
    prob = outcome.problem
    P, model = prob.product, prob.model
    i0 = initial_state(prob)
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
            sigma, against = outcome.surrogate.controller, "the surrogate-greedy controller"
        elif ex.response is not None:
            sigma, against = ex.response, "the controller's best response to it"
        else:
            return Section(f"Why the exact value is {which}", tuple(paras))
        tau, who = ex.attacker, ("the optimal attacker", against)
    else:
        sigma, tau, who = ex.controller, ex.attacker, ("the optimal controller", "the attacker's strategy")
    lr = C.long_run(P, sigma, tau, i0)
    st = round_stats(prob, lr)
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
    figs = draw_why_value(outcome, out, st, sigma, tau, who, which, modes, qs) if model.grid is not None and "grid_occupancy" in st else []
    return Section(f"Why the exact value is {which}", tuple(paras), (), tuple(figs))



def extreme_section_plain(outcome: Outcome) -> Section | None:
    v0 = float(outcome.exact.lower[initial_state(outcome.problem)])
    if EXTREME_TOLERANCE < v0 < 1 - EXTREME_TOLERANCE:
        return None
    which = 0 if v0 <= EXTREME_TOLERANCE else 1
    return Section(f"Why the exact value is {which}", (f"The exact game value at the initial state is {which}.",))


def headline(outcome: Outcome) -> Table:
    prob = outcome.problem
    P = prob.product
    i0 = initial_state(prob)
    ex = outcome.exact
    rows: list[tuple[Any, ...]] = [
        ("model", getattr(prob.model, "name", "")),
        ("objective phi_win", objective_text(prob)),
        ("game states", prob.model.game.num_states),
        ("automaton states", P.dra.num_states),
        ("LTL translator", outcome.backend),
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
        rows.append((f"learned (certified preset): certified value, mean (min, max) of {cert.size} seeds",
                     f"{cert.mean():.4f} ({cert.min():.4f}, {cert.max():.4f})"))
        rows.append(("learned (certified preset): Q estimate at the initial state, mean", float(np.nanmean(est))))
        rows.append(("learned (certified preset): optimality gap (exact - certified), mean", float(ex.lower[i0] - cert.mean())))
    if outcome.paper_recipe:
        pr = np.array([p.lower[i0] for p in outcome.paper_recipe])
        rows.append((f"paper recipe (paper preset): certified value, mean (min, max) of {pr.size} seeds",
                     f"{pr.mean():.4f} ({pr.min():.4f}, {pr.max():.4f})"))
        rows.append(("paper recipe (paper preset): optimality gap (exact - certified), mean", float(ex.lower[i0] - pr.mean())))
    if outcome.presets:
        b = outcome.budget
        rows.append(("learning budget", f"{b.name}: {len(outcome.learned)} seeds per preset; "
                     + ", ".join(f"{r.preset} {r.config['episodes']} episodes x {r.config['steps']} steps"
                                 for r in outcome.presets)))
    rows.append(("Storm cross-check", outcome.storm.summary()))
    if outcome.storm.status in ("agrees", "disagrees"):
        rows.append(("Storm cross-check, details", outcome.storm.detail))
    for k, v in outcome.seconds.items():
        rows.append((f"time: {k} (s)", round(float(v), 2)))
    return Table(("quantity", "value"), tuple(rows), ident="headline")


def objective_text(problem) -> str:
    obj = problem.objective
    text = getattr(obj, "text", None)
    if text:
        return str(text)
    return f"automaton ({getattr(obj, 'origin', 'HOA')})"


def results(outcome: Outcome) -> Table:
    """Per cell (grid) or per game state (otherwise), automaton in its initial state. The
    ``learned_*`` columns are the learned controllers (the ``certified`` preset, mean and minimum
    over the seeds), ``paper_recipe_certified`` the paper preset's (mean over the seeds)."""
    prob = outcome.problem
    P, model = prob.product, prob.model
    q0 = int(P.dra.initial)
    keys: list[tuple[str, ...]]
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
    if outcome.paper_recipe:  # the paper's recipe beside the learned (certified preset) controllers
        cols["paper_recipe_certified"] = col(np.array([p.lower for p in outcome.paper_recipe]).mean(axis=0))
    rows = tuple(tuple(k) + tuple(c[i] for c in cols.values()) for i, k in enumerate(keys))
    return Table(tuple(head) + tuple(cols), rows, title="per cell, automaton in its initial state", ident="results")


def claims_section(claims: Sequence[C.Claim]) -> Section:
    rows = tuple((c.statement, c.strategy, c.holds, c.detail) for c in claims)
    t = Table(("claim", "strategy", "holds", "numbers"), rows, ident="claims")
    paras = ("Every verdict is computed from the strategies and values of this run; the thresholds: "
             f"'first cells' = the first {C.FIRST_CELLS_FRACTION:.0%} of the path, 'most' = at least half, "
             f"'a few cells' = at most {C.FEW_CELLS_FRACTION:.0%} of the cells, 'next to' = at least "
             f"{C.NEAR_FRACTION:.0%} of the attacked cells within one cell of the danger zone or the goal. "
             "Paths follow the controller's intended moves with the automaton advanced on the cell letters.",)
    return Section("The paper's claims", paras, (t,))


def presets_table(outcome: Outcome) -> Table:
    """The learning presets side by side: per preset its budget and extraction, the exact
    worst-case value at the initial state of each seed's extracted controller, their median and
    the median gap to the game value (when the solver certified it)."""
    i0 = initial_state(outcome.problem)
    exact = float(outcome.exact.lower[i0]) if outcome.certified else None
    n = max((r.worst_case.size for r in outcome.presets), default=0)
    rows = []
    for r in outcome.presets:
        vals = [float(v) for v in r.worst_case] + [None] * (n - r.worst_case.size)
        med = float(np.median(r.worst_case)) if r.worst_case.size else None
        gap = None if exact is None or med is None else exact - med
        rows.append((r.preset, f"{r.config['episodes']} x {r.config['steps']}", r.extraction, *vals, med, exact, gap))
    return Table(("preset", "episodes x steps", "extraction", *(f"seed {k}" for k in range(n)), "median",
                  "game value", "median gap"), tuple(rows), "Exact worst-case value at the initial state, by preset",
                 "presets")
