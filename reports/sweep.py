"""The report of a sweep (``secplan sweep``): ``results.csv`` (one row per task, full precision),
``index.html`` and ``index.md`` with the existing renderer (:mod:`secplan.reports.render`), ``manifest.json``
and ``figures/``.

Figures: the certified value at the start against the budget (episodes x steps) per preset and
option variant, with a min-max band over seeds and the exact game value as a reference line
(one panel per model); the distribution of the mean gap over cells; the wall time per run.
The executor and the tasks are :mod:`secplan.reports.studies`; this module only reads their outcomes.
"""

from __future__ import annotations

import os
from collections import defaultdict
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from secplan.reports.studies import SweepPlan, TaskOutcome, plan_document, result_rows
from secplan.files import package_versions
from secplan.reports.plots.sweep import draw_gap_distribution, draw_time_per_run, draw_value_vs_budget
from secplan.reports.render import Figure, Report, Section, Table, agg_figure, save_figure, write_report

__all__ = ["variant_label", "build_sweep_report", "write_sweep_report", "summary_rows", "SUMMARY_COLUMNS"]

SUMMARY_COLUMNS = ("model", "variant", "episodes x steps", "ran", "skipped", "failed", "exact",
                   "certified median", "certified min", "certified max", "mean gap median", "wall s median")


def variant_label(outcome: TaskOutcome) -> str:
    """The preset with the options that are not the budget: ``certified`` or
    ``certified, counterfactual=False``."""
    t = outcome.task
    extra = [f"{k}={v}" for k, v in t.options if k not in ("episodes", "steps")]
    return ", ".join([t.preset or "custom", *extra])


def _budget(o: TaskOutcome) -> int:
    return int(o.task.config.episodes) * int(o.task.config.steps)


def _budget_text(o: TaskOutcome) -> str:
    """``1024 x 1024``: episodes x steps."""
    return f"{o.task.config.episodes} x {o.task.config.steps}"


def _value(r: Mapping[str, Any] | None, key: str) -> float:
    v = None if r is None else r.get(key)
    return float("nan") if v is None else float(v)


def _mean_gap(o: TaskOutcome, exact: Mapping[str, Mapping[str, Any]]) -> float:
    ex = exact.get(o.task.problem, {})
    if o.result is None or ex.get("cells") is None:
        return float("nan")
    e = np.array([np.nan if x is None else x for x in ex["cells"]], dtype=float)
    c = np.array([np.nan if x is None else x for x in o.result["cells"]], dtype=float)
    return float(np.nanmean(e - c)) if e.shape == c.shape and e.size else float("nan")


def summary_rows(outcomes: Sequence[TaskOutcome], exact: Mapping[str, Mapping[str, Any]]) -> list[tuple[Any, ...]]:
    """One row per (model, variant, budget): outcome counts, the exact value, the certified
    value at the start over seeds (median, min, max), the median mean gap and wall time."""
    groups: dict[tuple[str, str, str], list[TaskOutcome]] = defaultdict(list)
    for o in outcomes:
        groups[(o.task.model.name, variant_label(o), _budget_text(o))].append(o)
    rows = []
    for (model, variant, budget), os_ in groups.items():
        cert = np.array([_value(o.result, "certified_at_initial") for o in os_])
        gaps = np.array([_mean_gap(o, exact) for o in os_])
        wall = np.array([_value(o.result, "wall_s") for o in os_])
        ok = np.isfinite(cert)

        def stat(f, a):
            a = a[np.isfinite(a)]
            return float(f(a)) if a.size else None

        rows.append((model, variant, budget, sum(o.outcome == "ran" for o in os_),
                     sum(o.outcome == "skipped" for o in os_), sum(o.outcome == "failed" for o in os_),
                     exact.get(os_[0].task.problem, {}).get("value_at_initial"),
                     stat(np.median, cert) if ok.any() else None, stat(np.min, cert), stat(np.max, cert),
                     stat(np.median, gaps), stat(np.median, wall)))
    return rows


def build_sweep_report(plan: SweepPlan, outcomes: Sequence[TaskOutcome], exact: Mapping[str, Mapping[str, Any]],
                       out: str | os.PathLike[str], *, seconds: float | None = None,
                       workers: str = "") -> Report:
    """The :class:`secplan.reports.render.Report` of a finished sweep; draws its figures into
    ``out/figures``."""
    out = Path(out)
    spec = plan.spec
    columns, rows = result_rows(plan, outcomes, exact)
    n = {k: sum(o.outcome == k for o in outcomes) for k in ("ran", "skipped", "failed")}
    models = list(dict.fromkeys(o.task.model.name for o in outcomes))
    headline = Table(("quantity", "value"), (
        ("tasks (models x IDS variants x configurations x seeds)", len(outcomes)),
        ("ran / skipped (finished before) / failed", f"{n['ran']} / {n['skipped']} / {n['failed']}"),
        ("models", ", ".join(models)),
        ("seeds per cell", len(spec.seeds)),
        ("workers", workers or "-"),
        ("wall seconds of this sweep", None if seconds is None else round(float(seconds), 1)),
    ))
    sections: list[Section] = []

    # certified value against budget, one panel per model
    fig_dir = out / "figures"
    figs = []
    if outcomes:
        fig, axes = agg_figure(1, len(models), figsize=(5.2 * len(models), 3.8), squeeze=False)
        for ax, model in zip(axes[0], models):
            mine = [o for o in outcomes if o.task.model.name == model]
            series = {}
            for v in dict.fromkeys(variant_label(o) for o in mine):
                os_ = [o for o in mine if variant_label(o) == v]
                budgets = sorted({_budget(o) for o in os_})
                seeds = sorted({o.task.seed_index for o in os_})
                vals = np.full((len(seeds), len(budgets)), np.nan)
                for o in os_:
                    vals[seeds.index(o.task.seed_index), budgets.index(_budget(o))] = _value(o.result, "certified_at_initial")
                series[v] = (budgets, vals)
            e0 = exact.get(mine[0].task.problem, {}).get("value_at_initial")
            draw_value_vs_budget(ax, series, exact=e0, title=model)
        save_figure(fig, fig_dir / "value_vs_budget.png")
        figs.append(Figure("figures/value_vs_budget.png",
                           "Certified worst-case value of the learned controller at the start against the budget "
                           "(episodes x steps): mean over seeds, min-max band; dashed: the exact game value."))

        fig, ax = agg_figure(figsize=(max(5.0, 1.2 * len({(o.task.model.name, variant_label(o), _budget(o))
                                                           for o in outcomes})), 3.8))
        samples: dict[str, list[float]] = defaultdict(list)
        for o in outcomes:
            label = f"{variant_label(o)}, {_budget_text(o)}"
            samples[f"{o.task.model.name}: {label}" if len(models) > 1 else label].append(_mean_gap(o, exact))
        draw_gap_distribution(ax, samples, title="gap to the exact value, per run"
                              + ("" if len(models) > 1 else f" ({models[0]})"))
        save_figure(fig, fig_dir / "gaps.png")
        figs.append(Figure("figures/gaps.png", "Distribution over seeds of the mean gap over cells "
                                               "(exact value minus certified value of the learned controller)."))

        fig, ax = agg_figure(figsize=(5.2, 3.8))
        times: dict[str, tuple[list[int], list[float]]] = {}
        for o in outcomes:
            if o.result is None:
                continue
            b, w = times.setdefault(f"{o.task.model.name}: {variant_label(o)}", ([], []))
            b.append(_budget(o))
            w.append(_value(o.result, "wall_s"))
        draw_time_per_run(ax, times, title="time per run")
        save_figure(fig, fig_dir / "time_per_run.png")
        figs.append(Figure("figures/time_per_run.png", "Wall seconds of each run (learning and the exact "
                                                       "certificates), as measured when it ran."))

    summary = Table(SUMMARY_COLUMNS, tuple(summary_rows(outcomes, exact)), title="per cell, over seeds")
    sections.append(Section("Certified value against budget", (
        "Every run's controller is certified exactly (L of the controller, the attacker's best response); "
        "the exact game value of each model is solved once and shared by its runs. The gap is the exact value "
        "minus the certified value; the mean gap is over the cells of a grid (every controller state "
        "otherwise).",), (summary,), tuple(figs[:1])))
    sections.append(Section("Gaps and time", (), (), tuple(figs[1:])))
    exact_rows = tuple((s.model.name, exact.get(s.problem, {}).get("value_at_initial"),
                        exact.get(s.problem, {}).get("status", exact.get(s.problem, {}).get("error")),
                        exact.get(s.problem, {}).get("seconds")) for s in plan.solves)
    sections.append(Section("Exact values", (), (Table(("model", "value at the start", "solver status", "seconds"),
                                                       exact_rows),)))
    failed = [o for o in outcomes if o.outcome == "failed"]
    if failed:
        sections.append(Section("Failures", ("A failing task does not stop the others.",), (Table(
            ("task", "model", "variant", "episodes x steps", "seed index", "error"),
            tuple((o.task.key, o.task.model.name, variant_label(o), _budget_text(o), o.task.seed_index, o.error)
                  for o in failed)),)))
    intro: tuple[str, ...] = (f"Sweep {spec.name!r} from {spec.file}: {len(outcomes)} tasks. Each run directory "
             f"runs/<task> holds the strategy files that `secplan evaluate MODEL --strategy DIR` reads.",)
    if spec.description:
        intro = (spec.description, *intro)
    manifest = {"kind": "sweep", "plan": plan_document(plan), "seconds": seconds, "workers": workers,
                "versions": package_versions("numpy", "scipy", "numba", "dask", "distributed")}
    return Report(f"secplan sweep: {spec.name}", headline, tuple(sections),
                  Table(columns, tuple(rows), title="results", ident="results"), manifest, intro)


def write_sweep_report(plan: SweepPlan, outcomes: Sequence[TaskOutcome], exact: Mapping[str, Mapping[str, Any]],
                       out: str | os.PathLike[str], **kw: Any) -> dict[str, Path]:
    """Build the report and write it (``results.csv``, ``index.html``, ``index.md``,
    ``manifest.json``, figures); return the paths by name."""
    report = build_sweep_report(plan, outcomes, exact, out, **kw)
    return write_report(out, report)
