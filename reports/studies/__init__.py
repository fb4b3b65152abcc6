"""Studies: work beyond one learning run, built on learning and verify.

A sweep (``secplan sweep``) is a spec (:mod:`.spec`), a plan of tasks with their identities and
seeds (:mod:`.plan`), the functions a worker runs (:mod:`.worker`), the executor that runs them on
Dask (:mod:`.executor`) and a results table (:mod:`.results`). ``secplan reproduce`` computes its
outcome with :mod:`.pipeline`, whose seeds run through :mod:`.seeds` (in this process or on the
same executor).
"""

from secplan.reports.studies.executor import SweepProgress, TaskOutcome, run_tasks
from secplan.reports.studies.plan import (
    SCHEMA,
    LearnTask,
    SolveTask,
    SweepPlan,
    cell_seed,
    cell_states,
    config_for,
    make_learn_task,
    plan_digest,
    plan_document,
    plan_sweep,
    problem_digest,
    write_plan,
)
from secplan.reports.studies.results import RESULT_COLUMNS, WALL_COLUMNS, result_rows
from secplan.reports.studies.seeds import PresetRuns, learn_preset, run_seeds
from secplan.reports.studies.spec import OPTIONS, ModelRef, SweepSpec, config_changes, load_sweep_spec, loads_sweep_spec
from secplan.reports.studies.worker import finished, run_learn_task, run_solve_task, stored_solution

__all__ = [
    "SweepProgress", "TaskOutcome", "run_tasks",
    "SCHEMA", "LearnTask", "SolveTask", "SweepPlan", "cell_seed", "cell_states", "config_for", "make_learn_task",
    "plan_digest", "plan_document", "plan_sweep", "problem_digest", "write_plan",
    "RESULT_COLUMNS", "WALL_COLUMNS", "result_rows",
    "PresetRuns", "learn_preset", "run_seeds",
    "OPTIONS", "ModelRef", "SweepSpec", "config_changes", "load_sweep_spec", "loads_sweep_spec",
    "finished", "run_learn_task", "run_solve_task", "stored_solution",
]
