"""The sweep spec: a TOML file naming models, IDS variants, presets, option grids and seeds.

A *sweep spec* (TOML, read by :func:`load_sweep_spec`; every error names the file, the key and
its line, like the grid specs of :mod:`secplan.models.spec`) names models, IDS variants, presets, option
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

Option keys (every other key is an error) are the options of ``secplan learn``, one list for
both (:data:`secplan.learning.config.OPTIONS`): ``episodes``, ``steps``, ``discounts`` and
``anneal_from`` ([g, gB, gC]; ``anneal_from = "none"``: no annealing), ``anneal``,
``anneal_episodes``, ``alpha_start``, ``alpha_end``, ``alpha_decay``, ``alpha_floor_at``, the
same four for ``epsilon``, ``counterfactual``, ``skip_attacker``, ``prune_marks``,
``direct_moves``, ``random_ties``, ``snapshots`` (a list of 1 - gamma), ``extract``,
``lex_tau``, ``average_from`` (``"none"``: no averaging) and ``average_every``. A cell's
configuration is :func:`secplan.learning.config.resolve_config` of its preset and options, exactly as
``secplan learn`` resolves it (``paper`` starts from the model's hyperparameters).

The sweep is models x IDS variants x configurations x seeds; :mod:`secplan.reports.studies.plan`
turns a spec into tasks, :mod:`secplan.reports.studies.executor` runs them.

References
----------
TOML v1.0.0.
"""

from __future__ import annotations

import itertools
import os
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from secplan.errors import InputError
from secplan.models.casestudies import IDS_VARIANTS
from secplan.models.spec import SpecContext, SpecError, kind_name
from secplan.verify.automata.translate import BACKENDS
from secplan.verify.problem.problem import Problem, load_problem

from secplan.learning.config import OPTIONS as CONFIG_OPTIONS
from secplan.learning.config import DEFAULT_PRESET, PRESETS, Option, option_changes, resolve_config

__all__ = ["OPTIONS", "ModelRef", "SweepSpec", "config_changes", "load_sweep_spec", "loads_sweep_spec"]

OPTIONS: dict[str, Option] = {o.name: o for o in CONFIG_OPTIONS}
"""Option key -> the option (``secplan.learning.config.OPTIONS``, the list ``secplan learn`` takes)."""
_TOP_KEYS = {"name", "description", "seed", "seeds", "checkpoints", "models", "grid", "cells"}
_MODEL_KEYS = {"model", "ids", "formula", "controller", "backend"}
Cell = tuple[str, tuple[tuple[str, Any], ...], str]
"""A configuration of a sweep: (preset, options as sorted (key, value) pairs, spec key)."""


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
        return SpecContext(self.file, lines=self.lines).error(key, message)


def _option(ctx: SpecContext, key: str, name: str, v: Any) -> Any:
    """A validated option value (TOML value -> the config's type, ``Option.check``)."""
    try:
        return OPTIONS[name].check(v)
    except ValueError as exc:
        raise ctx.error(key, str(exc)) from None


def _is_value_list(name: str, v: Any) -> bool:
    """Whether a [grid] value is a list of values (not one list-valued option)."""
    if not isinstance(v, list):
        return False
    if name in OPTIONS and OPTIONS[name].kind in ("discounts", "floats"):
        return bool(v) and all(isinstance(x, (list, str)) for x in v)
    return True


def config_changes(options: Sequence[tuple[str, Any]]) -> dict[str, Any]:
    """The ``MinimaxQConfig`` fields that spec options set (``secplan.learning.config.option_changes``)."""
    return option_changes(dict(options))


def _check_cell(ctx: SpecContext, key: str, preset: str, opts: tuple[tuple[str, Any], ...]) -> None:
    try:
        resolve_config(preset, **config_changes(opts))
    except (InputError, TypeError) as exc:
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
    ctx = SpecContext(file, text)
    for k in doc:
        if k not in _TOP_KEYS:
            raise ctx.error(k, f"unknown key {k!r}; allowed: {', '.join(sorted(_TOP_KEYS))}")

    def text_key(k: str, default: str) -> str:
        v = doc.get(k, default)
        if not isinstance(v, str):
            raise ctx.error(k, f"expected a string, got {kind_name(v)}")
        return v

    name, description = text_key("name", default_name), text_key("description", "")
    root = doc.get("seed", 0)
    if isinstance(root, bool) or not isinstance(root, int) or root < 0:
        raise ctx.error("seed", f"expected an integer >= 0, got {root!r}")
    checkpoints = doc.get("checkpoints", 2)
    if isinstance(checkpoints, bool) or not isinstance(checkpoints, int) or checkpoints < 1:
        raise ctx.error("checkpoints", f"expected an integer >= 1, got {checkpoints!r}")
    seeds = _parse_seeds(ctx, doc)
    models = _parse_models(ctx, doc, Path(base) if base is not None else Path.cwd())
    cells = _parse_cells(ctx, doc)
    return SweepSpec(name, file, tuple(models), tuple(dict.fromkeys(cells)), seeds, int(root), int(checkpoints),
                     description, ctx.lines)


def _parse_seeds(ctx: SpecContext, doc: Mapping[str, Any]) -> tuple[int, ...]:
    """``seeds``: a count or a list of child indices."""
    if "seeds" not in doc:
        raise ctx.error("seeds", "required: a count (seeds = 3) or a list of seed indices (seeds = [0, 4])")
    sv = doc["seeds"]
    if isinstance(sv, int) and not isinstance(sv, bool):
        if sv < 1:
            raise ctx.error("seeds", f"a count must be at least 1, got {sv}")
        return tuple(range(sv))
    if isinstance(sv, list) and sv:
        for i, x in enumerate(sv):
            if isinstance(x, bool) or not isinstance(x, int) or x < 0:
                raise ctx.error(f"seeds[{i}]", f"a seed index is an integer >= 0, got {x!r}")
        if len(set(sv)) != len(sv):
            raise ctx.error("seeds", f"repeated seed index in {sv}")
        return tuple(int(x) for x in sv)
    raise ctx.error("seeds", f"expected a count or a non-empty list of seed indices, got {sv!r}")


def _parse_models(ctx: SpecContext, doc: Mapping[str, Any], here: Path) -> list[ModelRef]:
    """``models``: names or files (relative to ``here``) or tables, one :class:`ModelRef` per
    IDS variant."""
    mv = doc.get("models")
    if not isinstance(mv, list) or not mv:
        raise ctx.error("models", "required: a non-empty list of models (names or spec files, or [[models]] tables)")
    models: list[ModelRef] = []
    for i, m in enumerate(mv):
        key = f"models[{i}]"
        if isinstance(m, str):
            m = {"model": m}
        if not isinstance(m, dict):
            raise ctx.error(key, f"expected a model name or a table, got {kind_name(m)}")
        for k in m:
            if k not in _MODEL_KEYS:
                raise ctx.error(f"{key}.{k}", f"unknown key {k!r}; allowed: {', '.join(sorted(_MODEL_KEYS))}")
        label = m.get("model")
        if not isinstance(label, str) or not label:
            raise ctx.error(f"{key}.model" if "model" in m else key, "expected the model: a case-study name or a file")
        where = here / label
        model = str(where.resolve()) if (where.suffix in (".toml", ".prism", ".smg") or where.exists()) else label
        ids = m.get("ids", IDS_VARIANTS[0])
        ids_list = [ids] if isinstance(ids, str) else ids
        if not isinstance(ids_list, list) or not ids_list or any(x not in IDS_VARIANTS for x in ids_list):
            raise ctx.error(f"{key}.ids", f"expected {', '.join(IDS_VARIANTS)} or a list of them, got {ids!r}")
        for k in ("formula", "controller"):
            if k in m and not isinstance(m[k], str):
                raise ctx.error(f"{key}.{k}", f"expected a string, got {kind_name(m[k])}")
        backend = m.get("backend", BACKENDS[0])
        if backend not in BACKENDS:
            raise ctx.error(f"{key}.backend", f"expected {' or '.join(BACKENDS)}, got {backend!r}")
        for x in dict.fromkeys(ids_list):
            models.append(ModelRef(model, x, m.get("formula"), m.get("controller"), label, key, backend))
    return models


def _parse_cells(ctx: SpecContext, doc: Mapping[str, Any]) -> list[Cell]:
    """The configurations: the ``[grid]``'s cross product, then the explicit ``[[cells]]``."""
    cells: list[Cell] = []
    grid = doc.get("grid")
    listed = doc.get("cells")
    if grid is None and listed is None:
        grid = {}
    if grid is not None:
        if not isinstance(grid, dict):
            raise ctx.error("grid", f"expected a table, got {kind_name(grid)}")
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
                    _preset(ctx, kk, x)
                axes.append((k, list(vals)))
            else:
                axes.append((k, [_option(ctx, kk, k, x) for x, kk in zip(vals, keys)]))
        for combo in itertools.product(*(vals for _, vals in axes)):
            d = dict(zip((k for k, _ in axes), combo))
            preset = d.pop("preset", DEFAULT_PRESET)
            opts = tuple(sorted(d.items()))
            _check_cell(ctx, "grid", preset, opts)
            cells.append((preset, opts, "grid"))
    if listed is not None:
        if not isinstance(listed, list) or not all(isinstance(c, dict) for c in listed):
            raise ctx.error("cells", "expected [[cells]] tables")
        for i, c in enumerate(listed):
            key = f"cells[{i}]"
            preset = _preset(ctx, f"{key}.preset", c.get("preset", DEFAULT_PRESET))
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
    return cells


def _preset(ctx: SpecContext, key: str, v: Any) -> str:
    if not isinstance(v, str) or v not in PRESETS:
        raise ctx.error(key, f"unknown preset {v!r}: one of {', '.join(PRESETS)}")
    return v
