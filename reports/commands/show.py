"""``secplan show MODEL``: a summary of the model and, for grids, a picture of its cells."""

from __future__ import annotations

import argparse
import io
import re
from pathlib import Path

import numpy as np

from secplan.files import write_atomic
from secplan.models.model import load_model
from secplan.reports.commands._common import add_max_states, add_model, add_output, ids_option, max_states_option, print_json
from secplan.verify.problem.problem import DEFAULT_MAX_STATES
from secplan.reports.outputs import check_writable
from secplan.reports.plots.grid import draw_grid

__all__ = ["add_arguments", "run", "summary_lines", "summary_json", "render_grid_png"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_model(p)
    p.add_argument("--out", metavar="PNG", default=None, help="where to write the grid picture (default: MODEL.png here)")
    add_max_states(p)
    add_output(p)



def _first(names, k: int = 5) -> str:
    names = list(names)
    more = f", ... ({len(names)} in all)" if len(names) > k else ""
    return ", ".join(names[:k]) + more


def summary_lines(model) -> list[str]:
    """The lines ``show`` prints for a :class:`secplan.models.model.Model`."""

    g = model.game
    c = g.counts()
    names = g.player_names
    out = [
        f"model: {model.name} ({model.kind}: {model.source})",
        f"states: {c['states']} (controller {c['controller']}, attacker {c['attacker']}, nature {c['nature']})",
        f"choices: {c['choices']}",
        f"entries: {c['entries']}",
        f"atomic propositions: {', '.join(g.ap) if g.ap else '(none)'}",
        f"initial states: {_first(g.state_name(int(s)) for s in np.atleast_1d(model.initial))}",
    ]
    if model.players:
        roles = f"controller: {names[0]}" + (f", attacker: {names[1]}" if len(model.players) > 1 else "")
        out.append(f"players: {', '.join(model.players)} ({roles})")
    if model.grid is not None:
        w = model.grid.world
        out.append(f"grid: {w.shape[0]} x {w.shape[1]}, slip {w.slip:g}, initial cell {w.initial}")
        free = w.cells()
        for lab in w.label_names:
            cells = [x for x in free if lab in w.label(x)]
            shown = ", ".join(str(x) for x in cells) if len(cells) <= 6 else f"{len(cells)} cells"
            out.append(f"  label {lab}: {shown}")
        if w.obstacles:
            out.append(f"  obstacles: {', '.join(str(x) for x in sorted(w.obstacles))}")
        if w.absorbing:
            out.append(f"  absorbing: {', '.join(str(x) for x in sorted(w.absorbing))}")
    if model.phi_task is not None:
        out.append(f"phi_task: {model.phi_task}")
    if model.phi_ids is not None:
        out.append(f"phi_ids ({model.ids}): {model.phi_ids}")
    if model.formula is not None:
        out.append(f"formula: {model.formula}")
    else:
        out.append("formula: (none; give one with --formula)")
    return out


def summary_json(model) -> dict:
    """The JSON object of ``show --json`` (docs/cli.md §3): what :func:`summary_lines` says."""
    g = model.game
    c = g.counts()
    out: dict = {
        "model": model.name, "kind": model.kind, "source": str(model.source),
        "states": int(c["states"]), "controller_states": int(c["controller"]),
        "attacker_states": int(c["attacker"]), "nature_states": int(c["nature"]),
        "choices": int(c["choices"]), "entries": int(c["entries"]), "ap": list(g.ap),
        "initial_states": [g.state_name(int(s)) for s in np.atleast_1d(model.initial)],
        "players": list(model.players) if model.players else None,
        "controller": g.player_names[0] if model.players else None,
        "attacker": g.player_names[1] if model.players and len(model.players) > 1 else None,
        "grid": None,
        "phi_task": model.phi_task, "phi_ids": model.phi_ids, "ids": model.ids if model.phi_ids is not None else None,
        "formula": model.formula, "picture": None,
    }
    if model.grid is not None:
        w = model.grid.world
        free = w.cells()
        out["grid"] = {
            "rows": int(w.shape[0]), "columns": int(w.shape[1]), "slip": float(w.slip),
            "initial_cell": list(w.initial),
            "labels": {lab: [list(x) for x in free if lab in w.label(x)] for lab in w.label_names},
            "obstacles": [list(x) for x in sorted(w.obstacles)],
            "absorbing": [list(x) for x in sorted(w.absorbing)],
        }
    return out


def render_grid_png(world, title: str | None = None) -> bytes:
    """The PNG bytes of :func:`secplan.reports.plots.grid.draw_grid` for ``world``."""
    from matplotlib.figure import Figure  # not pyplot: the caller's backend is left alone

    rows, cols = world.shape
    fig = Figure(figsize=(0.55 * cols + 2.2, 0.55 * rows + 0.9), dpi=120)
    ax = fig.add_subplot(1, 1, 1)
    draw_grid(ax, world, title=title)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", bbox_inches="tight")
    return buf.getvalue()


def run(args: argparse.Namespace) -> int:
    if args.out:
        check_writable(args.out, folder=False)
    limit = max_states_option(args)
    model = load_model(args.model, ids=ids_option(args), controller=args.controller,
                       max_states=DEFAULT_MAX_STATES if limit is None else limit)
    if not args.json:
        for line in summary_lines(model):
            print(line)
    picture = None
    if model.grid is not None:
        picture = Path(args.out) if args.out else check_writable(re.sub(r"[^A-Za-z0-9_.-]", "_", model.name) + ".png",
                                                                 option="the picture", folder=False)
        write_atomic(picture, render_grid_png(model.grid.world, title=model.name))
        if not args.json:
            print(f"picture: {picture}")
    if args.json:
        print_json({**summary_json(model), "picture": None if picture is None else str(picture)})
    return 0
