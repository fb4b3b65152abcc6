"""``secplan learn MODEL [--preset paper|certified] [options] --out DIR``: minimax-Q on the
model's product (DESIGN §8, §9).

Runs :func:`learning.run.learn` with a preset (``MinimaxQConfig.preset``): ``certified`` (the
default) is the recipe that the quality benchmark certifies near-optimal, ``paper`` the paper's
recipe with the model's hyperparameters, exactly as before presets existed. Every option below
overrides one field of the preset; the run's manifests record the fully resolved configuration
(``MinimaxQConfig.resolved``). Writes DIR: ``strategy.npz`` + ``manifest.json`` (the extracted
controller, what ``secplan evaluate --strategy DIR`` reads), ``greedy/`` (the plain greedy
strategies, also readable by ``evaluate``), ``snapshots.npz``, ``checkpoint.npz`` +
``checkpoint.json`` (``--resume`` continues from them with the stored configuration, the
options given again applied on top), and the learning curve ``curve.npz`` + ``curve.json``. A
tqdm progress bar (episodes, steps per second) goes to stderr; a summary to stdout. ``--resume``
takes the checkpoint's seed unless one is given (a different seed or configuration is refused:
exit code 2). An automaton with several Rabin pairs is learned with the pair index in the state
(a lower bound).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from tqdm import tqdm

from secplan.errors import InputError
from secplan.learning.config import MinimaxQConfig
from secplan.learning.sampler import Discounts
from secplan.learning.run import learn
from secplan.reports.commands._common import problem_from_args
from secplan.reports.outputs import LEARN_RUN_FILES, prepare_output_dir
from secplan.reports.progress import phase

__all__ = ["run", "config_from_args"]

_FLOATS = ("alpha_start", "alpha_end", "alpha_decay", "alpha_floor_at", "epsilon_start", "epsilon_end",
           "epsilon_decay", "epsilon_floor_at", "lex_tau", "average_from")
_FLAGS = ("skip_attacker", "prune_marks", "counterfactual")


INT64_MAX = 2**63 - 1


def _int_option(value: int | None, flag: str, low: int) -> None:
    """An integer option within [low, 2^63 - 1] (the kernel counts in int64)."""
    if value is not None and not low <= value <= INT64_MAX:
        raise InputError(f"{flag} {value if abs(value) < 10**30 else f'{str(value)[:12]}...'}: "
                         f"must be an integer from {low} to 2^63-1")


def _stored_run(out: Path) -> tuple[dict, MinimaxQConfig]:
    """The manifest of the checkpoint in ``out`` and its configuration (``--resume``)."""
    mpath = out / "checkpoint.json"
    if not mpath.is_file():
        raise InputError(f"--resume: {mpath} does not exist (nothing to resume)")
    try:
        stored = json.loads(mpath.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"--resume: {mpath} is not a secplan checkpoint (not JSON: {exc})") from None
    try:
        old = MinimaxQConfig.from_dict(stored["config"])
        int(stored["episode"]), int(stored.get("seed", 0))
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise InputError(f"--resume: {mpath} is not a secplan checkpoint (truncated or corrupted: "
                         f"{type(exc).__name__} {exc})") from None
    return stored, old


def _triple(text: str | None, flag: str) -> Discounts | None:
    if text is None:
        return None
    try:
        g = [float(x) for x in text.split(",")]
    except ValueError:
        g = []
    if len(g) != 3:
        raise InputError(f"{flag} {text[:40]!r}: expected three comma-separated numbers G,GB,GC")
    if not all(0.0 < x < 1.0 for x in g):
        raise InputError(f"{flag} {text!r}: each discount must lie strictly between 0 and 1 (Prop. 1)")
    return Discounts(*g)


def _snapshots(text: str | None) -> tuple[float, ...] | None:
    if text is None:
        return None
    if text.strip() in ("", "none"):
        return ()
    try:
        return tuple(float(x) for x in text.split(","))
    except ValueError:
        raise InputError(f"--snapshots {text!r}: expected comma-separated values of 1 - gamma") from None


def config_from_args(args: argparse.Namespace, model_hyper: Any, stored: dict[str, Any] | None = None,
                     multi_pair: bool = False) -> MinimaxQConfig:
    """The configuration of ``secplan learn``: the stored one when resuming, else the preset
    (``paper``: the model's hyperparameters), then every option given on top."""
    changes: dict[str, Any] = {}
    for name in ("episodes", "steps", "anneal_episodes", "anneal", "extract", "average_every"):
        if getattr(args, name) is not None:
            changes[name] = getattr(args, name)
    for name in _FLOATS:
        if getattr(args, name) is not None:
            changes[name] = float(getattr(args, name))
    for name in _FLAGS:
        if getattr(args, name) is not None:
            changes[name] = bool(getattr(args, name))
    disc = _triple(args.discounts, "--discounts")
    if disc is not None:
        changes["final"] = disc
    start = _triple(args.anneal_from, "--anneal-from")
    if start is not None:
        changes["anneal_from"] = start
    if args.no_average:
        changes["average_from"] = None
    snaps = _snapshots(args.snapshots)
    if snaps is not None:
        changes["snapshots"] = snaps
    if stored is not None:
        return MinimaxQConfig.from_dict(stored).replace(**changes)
    preset = args.preset
    if preset == "paper" and args.anneal_episodes is not None and start is None:
        raise InputError("--anneal-episodes: the paper preset does not anneal; give --anneal-from G,GB,GC "
                         "(the discounts annealing starts from)")
    if preset == "paper":
        # exactly the configuration before presets: the model's hyperparameters
        cfg = MinimaxQConfig.from_hyperparameters(model_hyper, preset_name="paper")
        if start is not None and args.anneal_episodes is None:
            changes["anneal_episodes"] = max(1, changes.get("episodes", cfg.episodes) // 2)
    else:
        cfg = MinimaxQConfig.preset(preset)
    return cfg.replace(multi_pair=multi_pair, **changes)


def run(args: argparse.Namespace) -> int:
    _int_option(args.episodes, "--episodes", 1)
    _int_option(args.steps, "--steps", 1)
    _int_option(args.checkpoints, "--checkpoints", 1)
    _int_option(args.seed, "--seed", 0)
    _int_option(args.anneal_episodes, "--anneal-episodes", 0)
    out = prepare_output_dir(args.out, LEARN_RUN_FILES, force=bool(getattr(args, "force", False)),
                             resume=bool(args.resume), what="a learning run",
                             allow="--resume to continue it or --force to replace it")
    stored = _stored_run(out)[0] if args.resume else None

    with phase("secplan learn: loading the model, translating, building the product"):
        problem = problem_from_args(args)
    P = problem.product
    model = problem.model
    cfg = config_from_args(args, model.hyper, stored["config"] if stored is not None else None,
                           multi_pair=P.num_pairs > 1)
    seed = int(args.seed) if args.seed is not None else (int(stored.get("seed", 0)) if stored is not None else 0)

    done0 = int(stored["episode"]) if stored is not None else 0
    bar = tqdm(total=cfg.episodes, initial=done0, unit="ep", desc="minimax-Q", file=sys.stderr,
               dynamic_ncols=True, mininterval=0.5)

    # the bar and the summary show the same rate: kernel steps over kernel seconds of this call
    ran = {"steps": 0, "seconds": 0.0}

    def progress(done: int, total: int, steps_done: int, seconds: float) -> None:
        ran["steps"] += steps_done
        ran["seconds"] += seconds
        bar.update(done - bar.n)
        if ran["seconds"] > 0:
            bar.set_postfix_str(f"{ran['steps'] / ran['seconds'] / 1e6:.1f}M steps/s", refresh=False)

    t0 = time.perf_counter()
    try:
        res = learn(
            P, out, cfg, seed=seed, checkpoints=args.checkpoints, resume=bool(args.resume),
            model=model.name, formula=problem.objective.text,
            cell_state=model.grid.layout.cell_state if model.grid is not None else None,
            progress=progress,
        )
    finally:
        bar.close()
    s0 = int(model.game.initial[0])
    n0 = int(P.index.encode(s0, int(P.dra.initial)))
    print(f"strategy: {out} ({res.status}, {res.episode} episodes x {cfg.steps} steps, seed {seed}, "
          f"preset {cfg.preset_name or 'custom'}, extraction {cfg.extract})")
    rate = f"{ran['steps'] / ran['seconds']:,.0f} steps/s" if ran["seconds"] > 0 else "no steps"
    print(f"learning: {ran['seconds']:.1f} s in the kernel in this call, {rate} (the progress bar's rate; "
          f"{res.seconds_learning:.1f} s with any resumed part; wall {time.perf_counter() - t0:.1f} s with evaluations)")
    for name, cert in res.certified.items():
        where = out if name == cfg.extract else out / "greedy"
        print(f"at the initial state: certified value of the {name} controller {cert[s0]:.6f} ({where})")
    print(f"at the initial state: Q estimate {float(res.estimate[n0]):.6f}")
    if P.num_pairs > 1:
        print(f"{P.num_pairs} Rabin pairs: strategies for pair {res.pair} (a lower bound)")
    return 0
