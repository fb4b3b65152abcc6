"""Gymnasium ids for secplan's environments, drawn with the plotting code of :mod:`secplan.reports.plots`.

Importing this module registers (``gymnasium.register``):

==============================  ================================================================
id                              environment
==============================  ================================================================
``secplan/Surveillance-v0``     the surveillance case study, controller against a fixed attacker
``secplan/Sequence-v0``         the task-sequence case study, likewise
``secplan/Controller-v0``       any MODEL: ``gymnasium.make("secplan/Controller-v0",
                                model="examples/robot_intruder.smg", formula='F "goal"')``
==============================  ================================================================

Keyword arguments of ``gymnasium.make`` go to :func:`make_env`: ``attacker`` (``"none"``, the
default, ``"optimal"`` or a strategy directory), ``ids``, ``formula``, ``controller``,
``max_steps``, ``start``, ``discounts``, ``render_mode``. Without importing this module first,
``gymnasium.make("secplan.reports.envs:secplan/Surveillance-v0")`` imports it.

The environments live in ``learning`` (:mod:`secplan.learning.envs`), which may not import ``reports``;
they take a drawing callable, and :func:`render_state` -- the grid of
:func:`secplan.reports.plots.draw_grid` with the robot, the automaton state and the pending actions --
is the one this module hands them. This is why the registration lives here, at the top layer.
"""

from __future__ import annotations

import os
from typing import Any

import gymnasium
import numpy as np
from numpy.typing import NDArray

from secplan.learning.envs.aec import ProductGameEnv
from secplan.learning.envs.controller import ControllerEnv, make_controller_env
from secplan.learning.envs.observation import ObservationLayout
from secplan.models.game import Owner
from secplan.reports.plots.grid import draw_grid
from secplan.reports.plots.strategy import draw_arrows
from secplan.verify.problem.problem import load_problem

__all__ = ["ENV_IDS", "render_state", "make_env", "make_game_env", "register_envs"]

ENV_IDS = {"secplan/Surveillance-v0": "surveillance", "secplan/Sequence-v0": "sequence", "secplan/Controller-v0": None}


def render_state(layout: ObservationLayout, n: int) -> NDArray[np.uint8]:
    """An RGB picture (H, W, 3) of product state ``n``: the grid with the robot (a dot), the
    controller's pending action (black arrow) and the automaton state in the title; a text
    panel for models that are not grids.

    Examples
    --------
    >>> from secplan.verify.problem.problem import load_problem
    >>> obs = ObservationLayout.of(load_problem("surveillance"))
    >>> img = render_state(obs, 0)
    >>> img.dtype, img.ndim, img.shape[2]
    (dtype('uint8'), 3, 3)
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    P = layout.product
    s, q = P.index.decode(int(n))
    fig = Figure(figsize=(4.5, 3.6), dpi=80)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    owner = Owner(int(P.owner[n])).name.lower()
    world = layout.cells
    if layout.grid is not None and world is not None:  # (a grid has its layout)
        draw_grid(ax, layout.grid.world, title=f"automaton state {q}, {owner} to move", legend=False)
        r, c = world.cell_of(s)
        ax.plot([c], [r], "o", color="#1f4e9c", markersize=9, zorder=3)
        a = int(world.control_action[s])
        if a >= 0:
            acts = np.full(world.shape, -1, dtype=np.int64)
            acts[r, c] = a
            draw_arrows(ax, acts, pivot="tail")
    else:
        ax.axis("off")
        ax.text(0.5, 0.5, f"{P.game.state_name(s)}\nautomaton state {q}\n{owner} to move",
                ha="center", va="center", fontsize=11)
    canvas.draw()
    img = np.asarray(canvas.buffer_rgba())[..., :3].copy()
    return img


def make_env(model: str | os.PathLike[str] | None = None, attacker: str | os.PathLike[str] = "none",
             render_mode: str | None = None, **kwargs: Any) -> ControllerEnv:
    """The Gymnasium controller environment of MODEL against ``attacker``, drawable as
    ``rgb_array`` (:func:`render_state`); ``kwargs`` as in
    :func:`secplan.learning.envs.controller.make_controller_env`.

    Examples
    --------
    >>> env = make_env("surveillance", render_mode="rgb_array", start="initial")
    >>> obs, info = env.reset(seed=0)
    >>> obs.tolist(), env.render().shape[2]
    ([2, 3, 0], 3)
    """
    if model is None:
        raise ValueError("secplan/Controller-v0 needs model=MODEL (a case study, a grid spec or a PRISM-games file)")
    env = make_controller_env(model, attacker, render_mode=render_mode,
                              renderer=render_state if render_mode is not None else None, **kwargs)
    return env


def make_game_env(model: str | os.PathLike[str], *, ids: str = "paper", formula: str | None = None,
                  controller: str | None = None, render_mode: str | None = None, **kwargs: Any) -> ProductGameEnv:
    """The PettingZoo AEC environment of MODEL, drawable as ``rgb_array``."""
    problem = load_problem(model, ids=ids, formula=formula, controller=controller)
    env = ProductGameEnv(problem, render_mode=render_mode,
                         renderer=render_state if render_mode is not None else None, **kwargs)
    return env


def _entry(model: str | None):
    def make(**kwargs: Any) -> ControllerEnv:
        if model is not None:
            kwargs.setdefault("model", model)
        return make_env(**kwargs)

    return make


def register_envs() -> None:
    """Register :data:`ENV_IDS` with Gymnasium (idempotent)."""
    for env_id, model in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=_entry(model), disable_env_checker=False)


register_envs()
