"""MODEL arguments of the CLI (docs/cli.md §1): a case-study name, a grid spec or a PRISM-games file.

:func:`load_model` turns any of them into one :class:`Model`: the game, the grid it came from
(if any), the formulas and where they were written, the learning parameters and the initial
state(s). For grid models the controller's objective is phi_win = ``(phi_ids) | (phi_task)``
with the chosen phi_ids variant; a PRISM file carries no objective (``formula`` is ``None``;
the caller supplies one).

LTL is not parsed here (``models`` does not import ``verify``): the formula parser checks the
atoms against ``game.ap`` and cites ``Model.formula_origin`` in its messages.

References
----------
Bozkurt, Wang, Pajic, ICRA 2021, eq. (7) (phi_win = phi_ids | phi_task).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from secplan.errors import InputError
from secplan.models.casestudies import CASE_STUDIES, IDS_VARIANTS, CaseStudy, Hyperparameters
from secplan.models.game import Game
from secplan.models.grid import GridGame, compile_grid
from secplan.models.prism import load_prism
from secplan.models.spec import load_spec

__all__ = ["Model", "ModelError", "load_model", "model_from_case", "win_formula"]

GRID_SUFFIXES = (".toml",)
PRISM_SUFFIXES = (".prism", ".smg", ".nm")


class ModelError(InputError):
    """A MODEL argument names nothing secplan can load."""


@dataclass(frozen=True, eq=False)
class Model:
    """A loaded model.

    Attributes
    ----------
    name : case-study name, spec ``name`` or the PRISM file's stem
    kind : ``"case study"``, ``"grid spec"`` or ``"prism"``
    source : the MODEL argument as given
    game : the game
    grid : the compiled grid (world, game, layout) for grid models, else ``None``
    phi_task : the task formula (grid models), else ``None``
    phi_ids : the chosen phi_ids formula (grid models with one), else ``None``
    ids : the chosen phi_ids variant (``"paper"`` or ``"reference"``)
    formula : the controller's objective, ``(phi_ids) | (phi_task)`` for grids (``phi_task``
        alone when the spec has no IDS formula); ``None`` for PRISM models
    formula_origin : where ``formula`` was written, for error messages, e.g.
        ``"examples/sequence.toml line 22 (formulas.ids.paper) | line 19 (formulas.task)"``
    hyper : learning parameters
    initial : int64 array of initial game state(s)
    case : the :class:`CaseStudy` of grid models, else ``None``
    players : declared PRISM players (empty for grids)
    """

    name: str
    kind: str
    source: str
    game: Game
    grid: GridGame | None
    phi_task: str | None
    phi_ids: str | None
    ids: str
    formula: str | None
    formula_origin: str
    hyper: Hyperparameters = Hyperparameters()
    initial: NDArray[np.int64] = field(default_factory=lambda: np.zeros(1, dtype=np.int64))
    case: CaseStudy | None = None
    players: tuple[str, ...] = ()


def win_formula(phi_ids: str | None, phi_task: str) -> str:
    """phi_win = ``(phi_ids) | (phi_task)``, or ``phi_task`` without an IDS formula.

    Examples
    --------
    >>> win_formula("F(u & X u)", "GF b")
    '(F(u & X u)) | (GF b)'
    """
    return f"({phi_ids}) | ({phi_task})" if phi_ids else phi_task


def _join_origins(a: str, b: str) -> str:
    """``"f line 3 (x) | f line 5 (y)"`` -> ``"f line 3 (x) | line 5 (y)"`` when both share the file."""
    head = a.split(" line ", 1)[0]
    if " line " in a and b.startswith(head + " line "):
        return f"{a} | {b[len(head) + 1:]}"
    return f"{a} | {b}"


def model_from_case(case: CaseStudy, ids: str = "paper", kind: str = "case study", source: str | None = None) -> Model:
    """The :class:`Model` of a case study (or grid spec) with the ``ids`` variant of phi_ids.

    Examples
    --------
    >>> from secplan.models.casestudies import case_study
    >>> m = model_from_case(case_study("sequence"), ids="reference")
    >>> m.formula.endswith("| (F(b & F(c & F(d & F e))) & G !a)"), m.game.counts()["controller"]
    (True, 63)
    """
    if ids not in IDS_VARIANTS:
        raise ModelError(f"unknown phi_ids variant {ids!r}; known: {', '.join(IDS_VARIANTS)}")
    phi_ids = None
    if case.phi_ids:
        if ids not in case.phi_ids:
            raise ModelError(f"{source or case.name}: no phi_ids variant {ids!r} (has {', '.join(case.phi_ids)})")
        phi_ids = case.phi_ids[ids]
    grid = compile_grid(case.world)
    task_origin = case.origins.get("task", f"{case.name} (phi_task)")
    if phi_ids is not None:
        origin = _join_origins(case.origins.get(f"ids.{ids}", f"{case.name} (phi_ids {ids})"), task_origin)
    else:
        origin = task_origin
    return Model(
        name=case.name,
        kind=kind,
        source=source or case.name,
        game=grid.game,
        grid=grid,
        phi_task=case.phi_task,
        phi_ids=phi_ids,
        ids=ids,
        formula=win_formula(phi_ids, case.phi_task),
        formula_origin=origin,
        hyper=case.hyper,
        initial=grid.game.initial,
        case=case,
    )


def load_model(spec: str, ids: str = "paper", controller: str | None = None, max_states: int | None = None) -> Model:
    """Load a MODEL: a case-study name, a ``.toml`` grid spec or a ``.prism``/``.smg`` file.

    Parameters
    ----------
    spec : the MODEL argument
    ids : phi_ids variant of grid models (``"paper"`` or ``"reference"``)
    controller : PRISM models: the player that is the controller (default: the first declared)
    max_states : PRISM models: refuse one with more states (``None``: no limit; see
        :func:`~secplan.models.prism.load_prism`)

    Raises
    ------
    ModelError
        An unknown name (the message lists the case studies), a missing file, an unsupported
        file type, ``controller`` for a grid model, an unknown ``ids`` variant.
    secplan.models.spec.SpecError, secplan.models.prism.PrismError
        For bad files (both are ``ValueError``).

    Examples
    --------
    >>> m = load_model("surveillance")
    >>> m.kind, m.grid.world.initial, m.game.counts()["nature"], m.formula_origin
    ('case study', (2, 3), 1008, "case study 'surveillance' (phi_ids, variant 'paper') | case study 'surveillance' (phi_task)")
    """
    if ids not in IDS_VARIANTS:
        raise ModelError(f"unknown phi_ids variant {ids!r}; known: {', '.join(IDS_VARIANTS)}")
    suffix = Path(spec).suffix.lower()
    if spec in CASE_STUDIES:  # a name wins over a file of the same name (which would have no suffix)
        _no_controller(spec, controller)
        return model_from_case(CASE_STUDIES[spec], ids)
    if suffix in GRID_SUFFIXES or suffix in PRISM_SUFFIXES:
        if not os.path.exists(spec):
            raise ModelError(f"{spec}: no such file")
        if os.path.isdir(spec):
            raise ModelError(f"{spec}: is a folder, not a model file")
    if suffix in GRID_SUFFIXES:
        _no_controller(spec, controller)
        return model_from_case(load_spec(spec), ids, kind="grid spec", source=spec)
    if suffix in PRISM_SUFFIXES:
        pg = load_prism(spec, controller=controller, max_states=max_states)
        return Model(
            name=Path(spec).stem,
            kind="prism",
            source=spec,
            game=pg.game,
            grid=None,
            phi_task=None,
            phi_ids=None,
            ids=ids,
            formula=None,
            formula_origin=spec,
            initial=pg.game.initial,
            players=pg.players,
        )
    known = ", ".join(sorted(CASE_STUDIES))
    if os.path.exists(spec):
        raise ModelError(
            f"{spec}: unsupported model file type {suffix or '(none)'!r}; use a grid spec (.toml) or a PRISM-games file "
            f"({', '.join(PRISM_SUFFIXES)})"
        )
    raise ModelError(
        f"unknown model {spec!r}: not a case study (known: {known}) and not a grid spec (.toml) or PRISM-games file "
        f"({', '.join(PRISM_SUFFIXES)})"
    )


def _no_controller(spec: str, controller: str | None) -> None:
    if controller is not None:
        raise ModelError(f"{spec}: --controller applies to PRISM-games models only (grid models have a fixed controller)")
