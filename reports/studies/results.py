"""The results table of a sweep: one row per task, with its gaps to the exact game value."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from secplan.learning.config import MinimaxQConfig
from secplan.learning.sampler import Discounts

from secplan.reports.studies.executor import TaskOutcome
from secplan.reports.studies.plan import SweepPlan

__all__ = ["RESULT_COLUMNS", "WALL_COLUMNS", "result_rows"]

RESULT_COLUMNS = ("task", "model", "ids", "preset")
"""The first columns of :func:`result_rows`; then the spec's options, then the result columns."""
WALL_COLUMNS = ("wall_s", "learn_s")
"""The wall-time columns (last): the only ones that differ between two runs of one sweep."""
_TAIL = ("seed_index", "seed", "status", "exact_at_initial", "exact_certified", "certified_at_initial",
         "gap_at_initial", "mean_gap", "max_gap", "greedy_at_initial", "estimate_at_initial", "error")


def _option_value(cfg: MinimaxQConfig, name: str) -> Any:
    if name == "discounts":
        v: Any = cfg.final
    else:
        v = getattr(cfg, name)
    if isinstance(v, Discounts):
        return f"{v.gamma!r};{v.gamma_B!r};{v.gamma_C!r}"
    if isinstance(v, tuple):
        return ";".join(repr(float(x)) for x in v)
    return v


def result_rows(plan: SweepPlan, outcomes: Sequence[TaskOutcome],
                exact: Mapping[str, Mapping[str, Any]]) -> tuple[tuple[str, ...], list[tuple[Any, ...]]]:
    """The results table: one row per task (spec order), columns :data:`RESULT_COLUMNS`, the
    spec's options (resolved values), ``seed_index``, ``seed``, ``status`` (ok or failed), the
    exact value and the certified value at the start, the gap there, the mean and max gap over
    cells (:func:`cell_states`), the greedy controller's certified value, the table's estimate,
    the error of a failed task, and :data:`WALL_COLUMNS`."""
    names = plan.spec.option_names
    columns = (*RESULT_COLUMNS, *names, *_TAIL, *WALL_COLUMNS)
    rows = []
    for o in outcomes:
        t, r = o.task, o.result or {}
        ex = exact.get(t.problem, {})
        e0 = ex.get("value_at_initial")
        c0 = r.get("certified_at_initial")
        gaps = None
        if o.result is not None and ex.get("cells") is not None:
            e = np.array([np.nan if x is None else x for x in ex["cells"]], dtype=float)
            c = np.array([np.nan if x is None else x for x in r["cells"]], dtype=float)
            if e.shape == c.shape and e.size:
                gaps = e - c
        err = o.error
        if err is None and "error" in ex:
            err = f"exact solve: {ex['error']}"
        rows.append((
            t.key, t.model.label or t.model.model, t.model.ids, t.preset,
            *(_option_value(t.config, n) for n in names),
            t.seed_index, t.seed, "ok" if o.result is not None else "failed",
            e0, ex.get("certified"), c0,
            None if e0 is None or c0 is None else float(e0) - float(c0),
            None if gaps is None else float(np.nanmean(gaps)), None if gaps is None else float(np.nanmax(gaps)),
            r.get("greedy_at_initial"), r.get("estimate_at_initial"), err,
            r.get("wall_s"), r.get("learn_s"),
        ))
    return columns, rows

