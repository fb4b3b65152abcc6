"""Studies beyond one run: a sweep of learning tasks, run on Dask (``dask.distributed``).

A *sweep spec* (TOML, read by :func:`load_sweep_spec`; every error names the file, the key and
its line, like the grid specs of :mod:`models.spec`) names models, IDS variants, presets, option
grids and seeds::

    name = "presets-by-budget"        # optional; default: the file name
    seed = 0                          # optional: root entropy of every cell's SeedSequence (0)
    seeds = 3                         # per cell: a count (children 0, 1, 2) or a list of children
    checkpoints = 2                   # optional: learning-curve points per run (2)

    models = ["surveillance", "warehouse.toml"]   # case studies or spec files (relative to
                                                  # this file), or tables:
    # [[models]]
    # model = "sequence"
    # ids = ["paper", "reference"]    # a string or a list (default "paper")
    # formula = "..."                 # optional; controller = "..." for PRISM-games files;
    # backend = "spot"                # optional: the LTL translator (default "own")

    [grid]                            # the cross product: every key a value or a list
    preset = ["paper", "certified"]   # default "certified"
    episodes = [512, 2048]
    steps = 512

    # and/or explicit configurations (scalars only), after the grid's:
    # [[cells]]
    # preset = "certified"
    # episodes = 4096
    # counterfactual = false

Option keys (every other key is an error) are the fields of
:class:`learning.config.MinimaxQConfig` that ``secplan learn`` exposes: ``episodes``, ``steps``,
``discounts`` and ``anneal_from`` ([g, gB, gC]; ``anneal_from = "none"``: no annealing),
``anneal``, ``anneal_episodes``, ``alpha_start``, ``alpha_end``, ``alpha_decay``,
``alpha_floor_at``, the same four for ``epsilon``, ``counterfactual``, ``skip_attacker``,
``prune_marks``, ``direct_moves``, ``random_ties``, ``snapshots`` (a list of 1 - gamma),
``extract`` and ``lex_tau``. The ``paper`` preset starts from the model's hyperparameters,
exactly as ``secplan learn --preset paper`` does.

The sweep is models x IDS variants x configurations x seeds. A **cell** is one (model, variant,
configuration); its seeds are children of one ``SeedSequence`` whose entropy is the root seed and
the cell's digest, so a task's seed -- and its result -- depends neither on the worker that runs
it nor on the order. ``seeds = 3`` takes children 0, 1, 2 and ``seeds = [3, 4]`` children 3 and
4, so a study can grow without rerunning what it has.

Each **task** learns (:func:`learning.run.learn`) and certifies its controllers exactly. Its
identity is the SHA-256 of its resolved configuration (:attr:`LearnTask.digest`: the product's
digest and the objective, ``MinimaxQConfig.resolved()``, the seed and the checkpoints); its run
directory ``OUT/runs/<digest[:16]>`` holds the usual strategy files (``secplan evaluate
--strategy`` reads it) and, written last and atomically, ``result.json``. The exact game value of
each model is solved once (:func:`solve_problem`, ``OUT/exact/<digest[:16]>.json``) and shared
by its tasks.

**Resume and faults** (:func:`run_tasks`): a task whose ``result.json`` exists with its digest
is skipped and its result read from disk; an unfinished one restarts from its last checkpoint
(``learn(resume=True)``, the same table as an uninterrupted run) or from scratch. A worker that
dies mid-task is retried by the Dask scheduler (``distributed.scheduler.allowed-failures``);
every file is written atomically, so a dead task leaves nothing half-written. A failing task
does not stop the others: its outcome is ``failed`` with the error.

This module lives in ``learning`` (it needs verify and learning, never the reports); the report
of a sweep is ``reports.sweep``, the command ``secplan sweep`` (``reports.commands.sweep``).

References
----------
Dask distributed (https://distributed.dask.org): ``LocalCluster``, ``Client.submit``, worker
failure handling; NumPy ``SeedSequence`` (spawn keys); TOML v1.0.0.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import logging
import math
import os
import time
import tomllib
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from dask.distributed import Client, LocalCluster, wait

from secplan import __version__
from secplan.models.game import Owner
from secplan.models.io import write_atomic
from secplan.models.spec import SpecError, key_lines
from secplan.verify.problem.problem import Problem, load_problem
from secplan.verify.solvers import solve_game

from secplan.learning.checkpoint import CheckpointError
from secplan.learning.config import ANNEALS, EXTRACTIONS, PRESETS, MinimaxQConfig
from secplan.learning.environment import Discounts
from secplan.learning.run import LearningResult, learn

__all__ = [
    "SweepSpec",
    "ModelRef",
    "LearnTask",
    "SolveTask",
    "SweepPlan",
    "TaskOutcome",
    "SweepProgress",
    "OPTIONS",
    "RESULT_COLUMNS",
    "WALL_COLUMNS",
    "load_sweep_spec",
    "loads_sweep_spec",
    "plan_sweep",
    "make_learn_task",
    "cell_states",
    "problem_digest",
    "cell_seed",
    "run_learn_task",
    "solve_problem",
    "run_tasks",
    "result_rows",
    "config_changes",
    "config_for",
    "finished",
    "plan_document",
    "write_plan",
]

SCHEMA = 1

# option key -> kind: int, float, bool, str, triple (three discounts), floats (a list)
OPTIONS: dict[str, str] = {
    "episodes": "int", "steps": "int", "discounts": "triple", "anneal_from": "triple", "anneal": "str",
    "anneal_episodes": "int", "alpha_start": "float", "alpha_end": "float", "alpha_decay": "float",
    "alpha_floor_at": "float", "epsilon_start": "float", "epsilon_end": "float", "epsilon_decay": "float",
    "epsilon_floor_at": "float", "counterfactual": "bool", "skip_attacker": "bool", "prune_marks": "bool",
    "direct_moves": "bool", "random_ties": "bool", "snapshots": "floats", "extract": "str", "lex_tau": "float",
}
_CHOICES = {"anneal": ANNEALS, "extract": EXTRACTIONS}
_TOP_KEYS = {"name", "description", "seed", "seeds", "checkpoints", "models", "grid", "cells"}
_MODEL_KEYS = {"model", "ids", "formula", "controller", "backend"}
_IDS = ("paper", "reference")


# -- the spec ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ModelRef:
    """One model of a sweep, as a worker loads it (``load_problem(model, ids=..., ...)``).

    ``model`` is a case-study name or an absolute path; ``label`` is how the spec wrote it;
    ``key`` the spec key it came from (for error messages)."""

    model: str
    ids: str = "paper"
    formula: str | None = None
    controller: str | None = None
    label: str = ""
    key: str = ""
    backend: str = "own"
    """The LTL translator (``own`` or ``spot``)."""

    def load(self) -> Problem:
        return load_problem(self.model, ids=self.ids, controller=self.controller, formula=self.formula,
                            backend=self.backend)

    @property
    def name(self) -> str:
        """``label`` with the IDS variant (``surveillance (ids paper)``)."""
        return f"{self.label or self.model} (ids {self.ids})"


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep spec (see the module docstring).

    ``cells`` are the configurations: (preset, options as sorted (key, value) pairs, spec key)."""

    name: str
    file: str
    models: tuple[ModelRef, ...]
    cells: tuple[tuple[str, tuple[tuple[str, Any], ...], str], ...]
    seeds: tuple[int, ...]
    seed: int = 0
    checkpoints: int = 2
    description: str = ""
    lines: Mapping[str, int] = field(default_factory=dict, compare=False, repr=False)

    @property
    def option_names(self) -> tuple[str, ...]:
        """The option keys the spec sets anywhere (``episodes`` and ``steps`` always first)."""
        named = {k for _, opts, _ in self.cells for k, _ in opts}
        return ("episodes", "steps", *sorted(named - {"episodes", "steps"}))

    def error(self, key: str, message: str) -> SpecError:
        k = key
        while k and k not in self.lines:
            cut = max(k.rfind("."), k.rfind("["))
            k = k[:cut] if cut > 0 else ""
        return SpecError(self.file, key, self.lines.get(k) if k else None, message)


class _Ctx:
    def __init__(self, file: str, text: str) -> None:
        self.file = file
        self.spec = SweepSpec("", file, (), (), (), lines=key_lines(text))

    def error(self, key: str, message: str) -> SpecError:
        return self.spec.error(key, message)


def _kind(v: object) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string", list: "a list",
            dict: "a table"}.get(type(v), type(v).__name__)


def _option(ctx: _Ctx, key: str, name: str, v: Any) -> Any:
    """A validated option value (TOML value -> the config's type)."""
    kind = OPTIONS[name]
    if kind == "int":
        if isinstance(v, bool) or not isinstance(v, int):
            raise ctx.error(key, f"expected an integer, got {_kind(v)}")
        if v < (1 if name in ("episodes", "steps") else 0):
            raise ctx.error(key, f"{v} must be at least {1 if name in ('episodes', 'steps') else 0}")
        return int(v)
    if kind == "float":
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ctx.error(key, f"expected a number, got {_kind(v)}")
        return float(v)
    if kind == "bool":
        if not isinstance(v, bool):
            raise ctx.error(key, f"expected true or false, got {_kind(v)}")
        return v
    if kind == "str":
        if not isinstance(v, str) or v not in _CHOICES[name]:
            raise ctx.error(key, f"expected one of {', '.join(_CHOICES[name])}, got {v!r}")
        return v
    if kind == "triple":
        if name == "anneal_from" and v == "none":
            return None
        if (not isinstance(v, list) or len(v) != 3
                or any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in v)):
            alt = ' or "none"' if name == "anneal_from" else ""
            raise ctx.error(key, f"expected three discounts [gamma, gamma_B, gamma_C]{alt}, got {v!r}")
        return tuple(float(x) for x in v)
    # floats
    if not isinstance(v, list) or any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in v):
        raise ctx.error(key, f"expected a list of numbers, got {v!r}")
    return tuple(float(x) for x in v)


def _is_value_list(name: str, v: Any) -> bool:
    """Whether a [grid] value is a list of values (not one list-valued option)."""
    kind = OPTIONS.get(name, "")
    if not isinstance(v, list):
        return False
    if kind in ("triple", "floats"):
        return bool(v) and all(isinstance(x, (list, str)) for x in v)
    return True


def config_changes(options: Sequence[tuple[str, Any]]) -> dict[str, Any]:
    """The ``MinimaxQConfig`` fields that spec options set."""
    out: dict[str, Any] = {}
    for k, v in options:
        if k == "discounts":
            out["final"] = Discounts(*v)
        elif k == "anneal_from":
            out["anneal_from"] = None if v is None else Discounts(*v)
        else:
            out[k] = v
    return out


def _check_cell(ctx: _Ctx, key: str, preset: str, opts: tuple[tuple[str, Any], ...]) -> None:
    try:
        MinimaxQConfig.preset(preset, **config_changes(opts))
    except (ValueError, TypeError) as exc:
        raise ctx.error(key, f"configuration {preset} {dict(opts)}: {exc}") from None


def load_sweep_spec(path: str | os.PathLike[str]) -> SweepSpec:
    """Read a sweep spec file (see the module docstring).

    Raises
    ------
    SpecError
        A malformed spec: the message names the file, the key and its line.
    OSError
        The file cannot be read.
    """
    p = Path(path)
    return loads_sweep_spec(p.read_text(), file=str(p), base=p.resolve().parent, default_name=p.stem)


def loads_sweep_spec(text: str, file: str = "<sweep>", base: str | os.PathLike[str] | None = None,
                     default_name: str = "sweep") -> SweepSpec:
    """Parse sweep-spec text; model files are resolved relative to ``base`` (default: here).

    Examples
    --------
    >>> s = loads_sweep_spec('models = ["surveillance"]\\nseeds = 2\\n[grid]\\npreset = ["paper", "certified"]\\nepisodes = [64, 128]\\n')
    >>> len(s.cells), s.seeds, s.cells[0][:2]
    (4, (0, 1), ('paper', (('episodes', 64),)))
    >>> loads_sweep_spec('models = ["surveillance"]\\nseeds = 1\\n[grid]\\nepisodes = [64, "x"]\\n')
    Traceback (most recent call last):
    ...
    secplan.models.spec.SpecError: <sweep> line 4 (grid.episodes[1]): expected an integer, got a string
    """
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(file, None, None, f"TOML syntax: {exc}") from None
    ctx = _Ctx(file, text)
    here = Path(base) if base is not None else Path.cwd()
    for k in doc:
        if k not in _TOP_KEYS:
            raise ctx.error(k, f"unknown key {k!r}; allowed: {', '.join(sorted(_TOP_KEYS))}")

    def text_key(k: str, default: str) -> str:
        v = doc.get(k, default)
        if not isinstance(v, str):
            raise ctx.error(k, f"expected a string, got {_kind(v)}")
        return v

    name, description = text_key("name", default_name), text_key("description", "")
    root = doc.get("seed", 0)
    if isinstance(root, bool) or not isinstance(root, int) or root < 0:
        raise ctx.error("seed", f"expected an integer >= 0, got {root!r}")
    checkpoints = doc.get("checkpoints", 2)
    if isinstance(checkpoints, bool) or not isinstance(checkpoints, int) or checkpoints < 1:
        raise ctx.error("checkpoints", f"expected an integer >= 1, got {checkpoints!r}")

    # seeds: a count or a list of child indices
    if "seeds" not in doc:
        raise ctx.error("seeds", "required: a count (seeds = 3) or a list of seed indices (seeds = [0, 4])")
    sv = doc["seeds"]
    if isinstance(sv, int) and not isinstance(sv, bool):
        if sv < 1:
            raise ctx.error("seeds", f"a count must be at least 1, got {sv}")
        seeds = tuple(range(sv))
    elif isinstance(sv, list) and sv:
        for i, x in enumerate(sv):
            if isinstance(x, bool) or not isinstance(x, int) or x < 0:
                raise ctx.error(f"seeds[{i}]", f"a seed index is an integer >= 0, got {x!r}")
        if len(set(sv)) != len(sv):
            raise ctx.error("seeds", f"repeated seed index in {sv}")
        seeds = tuple(int(x) for x in sv)
    else:
        raise ctx.error("seeds", f"expected a count or a non-empty list of seed indices, got {sv!r}")

    # models
    mv = doc.get("models")
    if not isinstance(mv, list) or not mv:
        raise ctx.error("models", "required: a non-empty list of models (names or spec files, or [[models]] tables)")
    models: list[ModelRef] = []
    for i, m in enumerate(mv):
        key = f"models[{i}]"
        if isinstance(m, str):
            m = {"model": m}
        if not isinstance(m, dict):
            raise ctx.error(key, f"expected a model name or a table, got {_kind(m)}")
        for k in m:
            if k not in _MODEL_KEYS:
                raise ctx.error(f"{key}.{k}", f"unknown key {k!r}; allowed: {', '.join(sorted(_MODEL_KEYS))}")
        label = m.get("model")
        if not isinstance(label, str) or not label:
            raise ctx.error(f"{key}.model" if "model" in m else key, "expected the model: a case-study name or a file")
        where = here / label
        model = str(where.resolve()) if (where.suffix in (".toml", ".prism", ".smg") or where.exists()) else label
        ids = m.get("ids", "paper")
        ids_list = [ids] if isinstance(ids, str) else ids
        if not isinstance(ids_list, list) or not ids_list or any(x not in _IDS for x in ids_list):
            raise ctx.error(f"{key}.ids", f"expected paper, reference or a list of them, got {ids!r}")
        for k in ("formula", "controller"):
            if k in m and not isinstance(m[k], str):
                raise ctx.error(f"{key}.{k}", f"expected a string, got {_kind(m[k])}")
        backend = m.get("backend", "own")
        if backend not in ("own", "spot"):
            raise ctx.error(f"{key}.backend", f"expected own or spot, got {backend!r}")
        for x in dict.fromkeys(ids_list):
            models.append(ModelRef(model, x, m.get("formula"), m.get("controller"), label, key, backend))

    # configurations: the grid's cross product, then explicit cells
    cells: list[tuple[str, tuple[tuple[str, Any], ...], str]] = []
    grid = doc.get("grid")
    listed = doc.get("cells")
    if grid is None and listed is None:
        grid = {}
    if grid is not None:
        if not isinstance(grid, dict):
            raise ctx.error("grid", f"expected a table, got {_kind(grid)}")
        axes: list[tuple[str, list[Any]]] = []
        for k, v in grid.items():
            if k != "preset" and k not in OPTIONS:
                raise ctx.error(f"grid.{k}", f"unknown option {k!r}; allowed: preset, {', '.join(OPTIONS)}")
            vals = v if _is_value_list(k, v) else [v]
            keys = [f"grid.{k}[{j}]" for j in range(len(vals))] if _is_value_list(k, v) else [f"grid.{k}"]
            if not vals:
                raise ctx.error(f"grid.{k}", "an empty list of values")
            if k == "preset":
                for x, kk in zip(vals, keys):
                    if x not in PRESETS:
                        raise ctx.error(kk, f"unknown preset {x!r}: one of {', '.join(PRESETS)}")
                axes.append((k, list(vals)))
            else:
                axes.append((k, [_option(ctx, kk, k, x) for x, kk in zip(vals, keys)]))
        for combo in itertools.product(*(vals for _, vals in axes)):
            d = dict(zip((k for k, _ in axes), combo))
            preset = d.pop("preset", "certified")
            opts = tuple(sorted(d.items()))
            _check_cell(ctx, "grid", preset, opts)
            cells.append((preset, opts, "grid"))
    if listed is not None:
        if not isinstance(listed, list) or not all(isinstance(c, dict) for c in listed):
            raise ctx.error("cells", "expected [[cells]] tables")
        for i, c in enumerate(listed):
            key = f"cells[{i}]"
            preset = c.get("preset", "certified")
            if preset not in PRESETS:
                raise ctx.error(f"{key}.preset", f"unknown preset {preset!r}: one of {', '.join(PRESETS)}")
            d = {}
            for k, v in c.items():
                if k == "preset":
                    continue
                if k not in OPTIONS:
                    raise ctx.error(f"{key}.{k}", f"unknown option {k!r}; allowed: preset, {', '.join(OPTIONS)}")
                d[k] = _option(ctx, f"{key}.{k}", k, v)
            opts = tuple(sorted(d.items()))
            _check_cell(ctx, key, preset, opts)
            cells.append((preset, opts, key))
    return SweepSpec(name, file, tuple(models), tuple(dict.fromkeys(cells)), seeds, int(root), int(checkpoints),
                     description, ctx.spec.lines)


# -- tasks --------------------------------------------------------------------------------------
def _sha(obj: Any) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def problem_digest(problem: Problem) -> str:
    """SHA-256 of what a problem's learning depends on: the product (game, automaton, numbering)
    and the objective's text."""
    return _sha({"product": problem.product.digest(), "objective": problem.objective.text})


def cell_seed(root: int, cell_digest: str, index: int) -> int:
    """The learning seed of child ``index`` of a cell's ``SeedSequence`` (entropy: the root seed
    and the cell's digest): the same for every worker and order.

    Examples
    --------
    >>> a = [cell_seed(0, "ab" * 32, k) for k in range(3)]
    >>> a[2] == cell_seed(0, "ab" * 32, 2) != cell_seed(1, "ab" * 32, 2), len(set(a))
    (True, 3)
    """
    ss = np.random.SeedSequence([int(root), int(cell_digest[:16], 16)], spawn_key=(int(index),))
    return int(ss.generate_state(2, dtype=np.uint64)[0] % np.uint64(2**63))


def cell_states(problem: Problem) -> NDArray[np.int64]:
    """The game states a sweep's gaps are averaged over: the controller state of every grid cell
    (row by row, obstacles left out), or every controller state of a model that is not a grid."""
    grid = problem.model.grid
    if grid is not None:
        cs = np.asarray(grid.layout.cell_state, dtype=np.int64)
        return cs[cs >= 0]
    return np.flatnonzero(np.asarray(problem.model.game.owner) == Owner.CONTROLLER).astype(np.int64)


@dataclass(frozen=True)
class SolveTask:
    """The exact game of one model, solved once per sweep and shared by its tasks."""

    model: ModelRef
    problem: str  # problem_digest
    path: str  # OUT/exact/<digest[:16]>.json


@dataclass(frozen=True)
class LearnTask:
    """One learning run and its certificate: everything a worker needs, picklable."""

    digest: str
    model: ModelRef
    problem: str  # problem_digest
    preset: str
    options: tuple[tuple[str, Any], ...]
    config: MinimaxQConfig
    seed_index: int
    seed: int
    checkpoints: int
    run_dir: str
    full: bool = False
    """Return the whole :class:`learning.run.LearningResult` (tables, controllers, curve) in
    :attr:`TaskOutcome.learning`; such a task always runs (that result is not kept on disk)."""

    @property
    def key(self) -> str:
        return self.digest[:16]


def config_for(problem: Problem, preset: str, options: Sequence[tuple[str, Any]]) -> MinimaxQConfig:
    """The resolved configuration of a cell, as ``secplan learn`` resolves it: ``paper`` from
    the model's hyperparameters, ``certified`` from its preset; the options on top."""
    changes = config_changes(options)
    if preset == "paper":
        base = MinimaxQConfig.from_hyperparameters(problem.model.hyper, preset_name="paper")
    else:
        base = MinimaxQConfig.preset(preset)
    return base.replace(multi_pair=problem.product.num_pairs > 1, **changes)


def make_learn_task(model: ModelRef, problem: Problem, config: MinimaxQConfig, seed: int, runs_dir: str | os.PathLike[str],
                    *, checkpoints: int = 2, seed_index: int = 0, preset: str = "",
                    options: Sequence[tuple[str, Any]] = (), digest: str | None = None,
                    run_dir: str | os.PathLike[str] | None = None, full: bool = False) -> LearnTask:
    """One learning task (for :func:`run_tasks`), its run directory ``runs_dir/<digest[:16]>``
    (or ``run_dir``); ``full``: return the whole ``LearningResult`` too.

    ``secplan reproduce`` and library users build their seeds' tasks with this, e.g.::

        ref = ModelRef("sequence", ids="paper")
        tasks = [make_learn_task(ref, problem, cfg, s, out, run_dir=out / f"seed-{k}", full=True)
                 for k, s in enumerate(seeds)]
        outcomes, _ = run_tasks(tasks, workers=2)        # or client=..., scheduler=..., inline=True
        results = [o.learning for o in outcomes]         # LearningResult, as learn() returns it
    """
    pd = digest or problem_digest(problem)
    d = _sha({"schema": SCHEMA, "problem": pd, "config": config.resolved(), "seed": int(seed),
              "checkpoints": int(checkpoints)})
    return LearnTask(d, model, pd, preset or config.preset_name, tuple(options), config, int(seed_index), int(seed),
                     int(checkpoints), str(Path(run_dir) if run_dir is not None else Path(runs_dir) / d[:16]), full)


@dataclass(frozen=True)
class SweepPlan:
    """The tasks of a sweep (in spec order) and the exact solves they share."""

    spec: SweepSpec
    tasks: tuple[LearnTask, ...]
    solves: tuple[SolveTask, ...]
    out: str


def plan_sweep(spec: SweepSpec, out: str | os.PathLike[str]) -> SweepPlan:
    """Load every model here (cheap: the product, not its solution), resolve every cell's
    configuration and seeds, and name every task.

    Raises
    ------
    SpecError
        A model that does not load, or a configuration the model rejects (file, key, line).
    """
    out = Path(out).resolve()
    tasks: list[LearnTask] = []
    solves: dict[str, SolveTask] = {}
    for ref in spec.models:
        try:
            problem = ref.load()
        except (ValueError, OSError) as exc:
            raise spec.error(ref.key, f"model {ref.label!r} (ids {ref.ids}): {exc}") from None
        pd = problem_digest(problem)
        solves.setdefault(pd, SolveTask(ref, pd, str(out / "exact" / f"{pd[:16]}.json")))
        for preset, opts, key in spec.cells:
            try:
                cfg = config_for(problem, preset, opts)
            except (ValueError, TypeError) as exc:
                raise spec.error(key, f"configuration {preset} {dict(opts)} for {ref.name}: {exc}") from None
            cell = _sha({"schema": SCHEMA, "problem": pd, "config": cfg.resolved(), "checkpoints": spec.checkpoints})
            for k in spec.seeds:
                tasks.append(make_learn_task(ref, problem, cfg, cell_seed(spec.seed, cell, k), out / "runs",
                                             checkpoints=spec.checkpoints, seed_index=k, preset=preset, options=opts,
                                             digest=pd))
    first: dict[str, LearnTask] = {}
    for t in tasks:  # the same computation listed twice (e.g. two files with one content) runs once
        first.setdefault(t.digest, t)
    unique = tuple(first.values())
    return SweepPlan(spec, unique, tuple(solves.values()), str(out))


# -- what a worker runs ---------------------------------------------------------------------------
_PROBLEMS: dict[tuple[Any, ...], tuple[Problem, str]] = {}


def _problem(ref: ModelRef, digest: str) -> Problem:
    """The problem of ``ref``, loaded once per worker process (a few are kept), checked against
    the digest the sweep was planned with."""
    k = (ref.model, ref.ids, ref.formula, ref.controller, ref.backend)
    if k in _PROBLEMS and _PROBLEMS[k][1] != digest:
        del _PROBLEMS[k]  # the file may have changed: load it again
    if k not in _PROBLEMS:
        if len(_PROBLEMS) >= 4:
            _PROBLEMS.pop(next(iter(_PROBLEMS)))
        p = ref.load()
        _PROBLEMS[k] = (p, problem_digest(p))
    p, d = _PROBLEMS[k]
    if d != digest:
        raise ValueError(f"model {ref.label or ref.model!r} changed since the sweep was planned "
                         f"(problem digest {d[:16]}, expected {digest[:16]})")
    return p


def _num(x: float) -> float | None:
    return float(x) if math.isfinite(float(x)) else None


def _read_json(path: Path) -> dict[str, Any] | None:
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return doc if isinstance(doc, dict) else None


def solve_problem(task: SolveTask) -> dict[str, Any]:
    """Solve a model's game exactly (``solve_game``, L = U certificate) and write
    ``task.path``; read it instead when it is there. Returns the document: ``status``,
    ``certified``, ``value_at_initial``, ``cells`` (values at :func:`cell_states`), ``seconds``."""
    path = Path(task.path)
    doc = _read_json(path)
    if doc is not None and doc.get("problem") == task.problem and doc.get("schema") == SCHEMA:
        return doc
    problem = _problem(task.model, task.problem)
    t0 = time.perf_counter()
    sol = solve_game(problem.product)
    q0s = problem.product.index.table[:, problem.product.dra.initial].astype(np.int64)
    s0 = int(problem.model.game.initial[0])
    certified = bool(sol.status == "certified")
    doc = {
        "schema": SCHEMA, "problem": task.problem, "model": task.model.name, "status": str(sol.status),
        "certified": certified, "max_gap": float(sol.max_gap),
        "value_at_initial": _num(sol.values[q0s[s0]]),
        "cells": [_num(x) for x in np.asarray(sol.values)[q0s[cell_states(problem)]]],
        "seconds": time.perf_counter() - t0,
    }
    write_atomic(path, json.dumps(doc) + "\n")
    return doc


def run_learn_task(task: LearnTask) -> dict[str, Any] | tuple[dict[str, Any], LearningResult]:
    """Learn, certify, write ``result.json`` (last, atomically) and return it (with the
    ``LearningResult`` for a ``full`` task).

    An unfinished run directory (a checkpoint, no result) is resumed from its checkpoint; one
    whose checkpoint does not fit is started again."""
    run = Path(task.run_dir)
    problem = _problem(task.model, task.problem)
    t0, c0 = time.perf_counter(), time.process_time()
    kw: dict[str, Any] = dict(
        checkpoints=task.checkpoints, model=problem.model.name, formula=problem.objective.text,
        cell_state=problem.model.grid.layout.cell_state if problem.model.grid is not None else None,
    )
    resumed = (run / "checkpoint.json").is_file()
    try:
        res = learn(problem.product, run, task.config, seed=task.seed, resume=resumed, **kw)
    except CheckpointError:
        resumed = False  # a checkpoint of another configuration: start again (learn overwrites every file)
        for name in ("checkpoint.json", "checkpoint.npz"):
            (run / name).unlink(missing_ok=True)
        res = learn(problem.product, run, task.config, seed=task.seed, **kw)
    cfg = task.config
    s0 = int(problem.model.game.initial[0])
    n0 = int(problem.product.index.encode(s0, int(problem.product.dra.initial)))
    cert = res.certified[cfg.extract]
    doc = {
        "schema": SCHEMA, "digest": task.digest, "status": res.status, "model": task.model.name,
        "preset": task.preset, "seed_index": task.seed_index, "seed": task.seed,
        "episodes": int(res.episode), "steps": int(cfg.steps), "extraction": cfg.extract,
        "certified_at_initial": _num(cert[s0]),
        "greedy_at_initial": _num(res.certified["greedy"][s0]),
        "estimate_at_initial": _num(res.estimate[n0]),
        "cells": [_num(x) for x in cert[cell_states(problem)]],
        "rabin_pair": int(res.pair), "resumed": resumed,
        "learn_s": float(res.seconds_learning), "wall_s": time.perf_counter() - t0,
        "cpu_s": time.process_time() - c0,  # of the worker process: below wall_s when it waited for a core
        "config": cfg.resolved(), "secplan": __version__,
    }
    write_atomic(run / "result.json", json.dumps(doc) + "\n")
    return (doc, res) if task.full else doc


def finished(task: LearnTask) -> dict[str, Any] | None:
    """The stored result of a finished task (``result.json`` with its digest), else None."""
    doc = _read_json(Path(task.run_dir) / "result.json")
    if not task.full and doc is not None and doc.get("digest") == task.digest and doc.get("schema") == SCHEMA:
        return doc
    return None


# -- the executor ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class TaskOutcome:
    """What became of one task: ``ran``, ``skipped`` (finished before) or ``failed``."""

    task: LearnTask
    outcome: str
    result: dict[str, Any] | None = None
    error: str | None = None
    learning: LearningResult | None = None
    """The whole learning result, for tasks made with ``full=True``."""


@dataclass(frozen=True)
class SweepProgress:
    """A progress report of :func:`run_tasks` (the command prints it; the core never prints)."""

    total: int
    done: int  # ran + skipped
    skipped: int
    failed: int
    running: int
    elapsed: float
    left: float | None  # estimated seconds left (None: no estimate yet)


def _error_text(exc: BaseException | None) -> str:
    if exc is None:
        return "unknown error"
    msg = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {msg[0] if msg else ''}".rstrip(": ")


def run_tasks(
    tasks: Sequence[LearnTask],
    *,
    solves: Sequence[SolveTask] = (),
    client: Client | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: Callable[[SweepProgress], None] | None = None,
    interval: float = 1.0,
    inline: bool = False,
) -> tuple[list[TaskOutcome], dict[str, dict[str, Any]]]:
    """Run learning tasks (and exact solves) on Dask; return the tasks' outcomes in the order
    given and the solves' documents (or ``{"error": ...}``) by problem digest.

    Finished tasks (:func:`finished`) are skipped; the others are submitted with their digest
    as key. Without ``client`` or ``scheduler`` a ``LocalCluster`` is started with ``workers``
    single-threaded worker processes (default: one per core) and closed at the end.
    ``progress`` is called about every ``interval`` seconds and when a task ends. ``inline``
    runs the same task functions one after the other in this process, without Dask (the same
    results; for small studies and debugging). A script that starts a local cluster this way
    needs the usual ``if __name__ == "__main__":`` guard (Dask starts its workers by spawning).
    """
    t0 = time.perf_counter()
    outcomes: dict[str, TaskOutcome] = {}
    todo: dict[str, LearnTask] = {}
    for t in tasks:
        doc = finished(t)
        if doc is not None:
            outcomes[t.digest] = TaskOutcome(t, "skipped", doc)
        else:
            todo.setdefault(t.digest, t)
    exact: dict[str, dict[str, Any]] = {}
    solve_todo = []
    for s in solves:
        doc = _read_json(Path(s.path))
        if doc is not None and doc.get("problem") == s.problem and doc.get("schema") == SCHEMA:
            exact[s.problem] = doc
        else:
            solve_todo.append(s)
    total = len({t.digest for t in tasks})
    skipped = sum(o.outcome == "skipped" for o in outcomes.values())

    def report(running: int) -> None:
        if progress is None:
            return
        ran = [o for o in outcomes.values() if o.outcome != "skipped"]
        done = sum(o.outcome != "failed" for o in outcomes.values())
        failed = len(outcomes) - done
        left = None
        if ran:
            left = (time.perf_counter() - t0) / len(ran) * (total - len(outcomes))
        progress(SweepProgress(total, done, skipped, failed, running, time.perf_counter() - t0, left))

    report(0)
    if inline:
        for kind, item in [*(("solve", s) for s in solve_todo), *(("learn", t) for t in todo.values())]:
            try:
                value, err = (solve_problem(item) if kind == "solve" else run_learn_task(item)), None
            except Exception as exc:  # one failing task does not stop the others
                value, err = None, _error_text(exc)
            _record(kind, item, value, err, outcomes, exact)
            report(0)
    elif todo or solve_todo:
        own: list[Any] = []
        try:
            if client is None:
                if scheduler is not None:
                    client = Client(scheduler)
                else:
                    with warnings.catch_warnings():  # no dashboard; its HTTP port may be taken: harmless
                        warnings.filterwarnings("ignore", "Port .* is already in use", UserWarning)
                        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                                               processes=True, dashboard_address=None,
                                               silence_logs=logging.CRITICAL)
                    own.append(cluster)
                    client = Client(cluster)
                own.insert(0, client)
            _execute(client, list(todo.values()), solve_todo, outcomes, exact, report, interval)
        finally:
            for x in own:
                x.close()
    report(0)
    return [outcomes[t.digest] for t in tasks], exact


def _record(kind: str, item: Any, value: Any, err: str | None, outcomes: dict[str, TaskOutcome],
            exact: dict[str, dict[str, Any]]) -> None:
    if kind == "solve":
        exact[item.problem] = value if value is not None else {"error": err}
        return
    learning = None
    if isinstance(value, tuple):
        value, learning = value
    outcomes[item.digest] = TaskOutcome(item, "ran" if err is None else "failed", value, err, learning)


def _execute(client: Client, todo: list[LearnTask], solve_todo: list[SolveTask], outcomes: dict[str, TaskOutcome],
             exact: dict[str, dict[str, Any]], report: Callable[[int], None], interval: float) -> None:
    futures: dict[Any, tuple[str, Any]] = {}
    for s in solve_todo:
        f = client.submit(solve_problem, s, key=f"solve-{s.problem[:16]}", pure=False, priority=10)
        futures[f] = ("solve", s)
    for t in todo:
        f = client.submit(run_learn_task, t, key=f"learn-{t.key}", pure=False)
        futures[f] = ("learn", t)
    keys = {f.key for f, (kind, _) in futures.items() if kind == "learn"}
    pending = set(futures)
    last = 0.0
    while pending:
        try:
            done, pending = wait(pending, timeout=interval, return_when="FIRST_COMPLETED")
        except TimeoutError:
            done = set()
        for f in done:
            kind, item = futures[f]
            if f.status == "finished":
                value, err = f.result(), None
            else:
                value, err = None, _error_text(f.exception() if f.status == "error" else None)
            f.release()
            _record(kind, item, value, err, outcomes, exact)
        now = time.perf_counter()
        if done or now - last >= interval:
            last = now
            try:
                threads = sum(client.nthreads().values())
                # tasks on a worker, up to one per thread (the rest wait in the worker's queue)
                running = min(threads, sum(len(set(v) & keys) for v in client.processing().values()))
            except Exception:  # pragma: no cover - the scheduler went away; the futures say so
                running = 0
            report(min(running, len(pending)))


# -- the results table ------------------------------------------------------------------------------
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


def plan_document(plan: SweepPlan) -> dict[str, Any]:
    """A JSON description of a plan (``OUT/plan.json``): every task's digest, model, preset,
    options, seed and run directory."""
    return {
        "schema": SCHEMA, "name": plan.spec.name, "spec": plan.spec.file, "seed": plan.spec.seed,
        "seeds": list(plan.spec.seeds), "checkpoints": plan.spec.checkpoints,
        "tasks": [{"digest": t.digest, "model": t.model.name, "preset": t.preset,
                   "options": {k: v for k, v in t.options}, "seed_index": t.seed_index, "seed": t.seed,
                   "run_dir": os.path.relpath(t.run_dir, plan.out), "config": t.config.to_dict()}
                  for t in plan.tasks],
        "exact": [{"problem": s.problem, "model": s.model.name, "path": os.path.relpath(s.path, plan.out)}
                  for s in plan.solves],
    }


def write_plan(plan: SweepPlan) -> Path:
    """Write ``OUT/plan.json`` (atomically) and return its path."""
    p = Path(plan.out) / "plan.json"
    write_atomic(p, json.dumps(plan_document(plan), indent=1, default=str) + "\n")
    return p

