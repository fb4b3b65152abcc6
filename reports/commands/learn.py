"""``secplan learn MODEL [--ids ...] [--episodes K] [--steps T] [--seed S] [--resume]
[--checkpoints N] --out DIR``: minimax-Q on the model's product (DESIGN §8, §9).

Runs :func:`learning.run.learn` with the model's hyperparameters (the paper's by default) and
writes DIR: ``strategy.npz`` + ``manifest.json`` (what ``secplan evaluate --strategy DIR``
reads), ``checkpoint.npz`` + ``checkpoint.json`` (``--resume`` continues from them, with the
checkpoint's episodes and steps unless given), and the learning curve ``curve.npz`` +
``curve.json``. A tqdm progress bar (episodes, steps per second) goes to stderr; a summary to
stdout. ``--resume`` takes the checkpoint's seed and options unless they are given again
(a different seed or configuration is refused: exit code 2). An automaton with several Rabin pairs is learned with the pair index in the state (a
lower bound).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from secplan.learning import Discounts, MinimaxQConfig
from secplan.learning.run import learn
from secplan.reports.commands._common import problem_from_args
from secplan.reports.outputs import LEARN_RUN_FILES, prepare_output_dir
from secplan.reports.progress import phase

__all__ = ["run"]

INT64_MAX = 2**63 - 1


def _int_option(value: int | None, flag: str, low: int) -> None:
    """An integer option within [low, 2^63 - 1] (the kernel counts in int64)."""
    if value is not None and not low <= value <= INT64_MAX:
        raise ValueError(f"{flag} {value if abs(value) < 10**30 else f'{str(value)[:12]}...'}: "
                         f"must be an integer from {low} to 2^63-1")


def _stored_run(out: Path) -> tuple[dict, MinimaxQConfig]:
    """The manifest of the checkpoint in ``out`` and its configuration (``--resume``)."""
    mpath = out / "checkpoint.json"
    if not mpath.is_file():
        raise ValueError(f"--resume: {mpath} does not exist (nothing to resume)")
    try:
        stored = json.loads(mpath.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"--resume: {mpath} is not a secplan checkpoint (not JSON: {exc})") from None
    try:
        old = MinimaxQConfig.from_dict(stored["config"])
        int(stored["episode"]), int(stored.get("seed", 0))
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise ValueError(f"--resume: {mpath} is not a secplan checkpoint (truncated or corrupted: "
                         f"{type(exc).__name__} {exc})") from None
    return stored, old


def _triple(text: str | None, flag: str):
    if text is None:
        return None
    try:
        g = [float(x) for x in text.split(",")]
    except ValueError:
        g = []
    if len(g) != 3:
        raise ValueError(f"{flag} {text[:40]!r}: expected three comma-separated numbers G,GB,GC")
    if not all(0.0 < x < 1.0 for x in g):
        raise ValueError(f"{flag} {text!r}: each discount must lie strictly between 0 and 1 (Prop. 1)")
    return Discounts(*g)


def run(args: argparse.Namespace) -> int:
    _int_option(args.episodes, "--episodes", 1)
    _int_option(args.steps, "--steps", 1)
    _int_option(args.checkpoints, "--checkpoints", 1)
    _int_option(args.seed, "--seed", 0)
    _int_option(args.anneal_episodes, "--anneal-episodes", 1)
    if args.anneal_episodes is not None and args.anneal_from is None:
        raise ValueError("--anneal-episodes: needs --anneal-from G,GB,GC (the discounts annealing starts from)")
    out = prepare_output_dir(args.out, LEARN_RUN_FILES, force=bool(getattr(args, "force", False)),
                             resume=bool(args.resume), what="a learning run",
                             allow="--resume to continue it or --force to replace it")
    episodes, steps = args.episodes, args.steps
    stored = None
    if args.resume:
        stored, old = _stored_run(out)
        episodes = episodes if episodes is not None else old.episodes
        steps = steps if steps is not None else old.steps

    with phase("secplan learn: loading the model, translating, building the product"):
        problem = problem_from_args(args)
    P = problem.product
    model = problem.model
    changes = {}
    if episodes is not None:
        changes["episodes"] = episodes
    if steps is not None:
        changes["steps"] = steps
    disc = _triple(args.discounts, "--discounts")
    if disc is not None:
        changes["final"] = disc
    start = _triple(args.anneal_from, "--anneal-from")
    if start is not None:
        # the annealing length is part of the configuration: it is known (given, or half the
        # episodes) before the configuration is built and validated
        total = episodes if episodes is not None else model.hyper.episodes
        changes["anneal_from"] = start
        changes["anneal_episodes"] = args.anneal_episodes if args.anneal_episodes is not None else max(1, total // 2)
    cfg = MinimaxQConfig.from_hyperparameters(model.hyper, **changes)
    cfg = cfg.replace(skip_attacker=bool(args.skip_attacker), multi_pair=P.num_pairs > 1,
                      prune_marks=bool(args.prune_marks), counterfactual=bool(args.counterfactual))
    if stored is not None:
        # keep the stored options a resumed run was started with unless changed explicitly
        if (args.discounts is None and args.anneal_from is None and not args.skip_attacker
                and not args.prune_marks and not args.counterfactual):
            cfg = old.replace(episodes=cfg.episodes, steps=cfg.steps)
    seed = int(args.seed)
    if stored is not None and args.seed == 0 and int(stored.get("seed", 0)) != 0:
        seed = int(stored["seed"])

    from tqdm import tqdm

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
    cert = res.curve["certified"][-1][s0] if res.curve["certified"].shape[0] else float("nan")
    n0 = int(P.index.encode(s0, int(P.dra.initial)))
    print(f"strategy: {out} ({res.status}, {res.episode} episodes x {cfg.steps} steps, seed {seed})")
    rate = f"{ran['steps'] / ran['seconds']:,.0f} steps/s" if ran["seconds"] > 0 else "no steps"
    print(f"learning: {ran['seconds']:.1f} s in the kernel in this call, {rate} (the progress bar's rate; "
          f"{res.seconds_learning:.1f} s with any resumed part; wall {time.perf_counter() - t0:.1f} s with evaluations)")
    print(f"at the initial state: certified value of the learned controller {cert:.6f}, "
          f"Q estimate {float(res.estimate[n0]):.6f}")
    if P.num_pairs > 1:
        print(f"{P.num_pairs} Rabin pairs: strategies for pair {res.pair} (a lower bound)")
    return 0
