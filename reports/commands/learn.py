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

__all__ = ["run"]


def _triple(text: str | None, flag: str):
    if text is None:
        return None
    try:
        g = [float(x) for x in text.split(",")]
    except ValueError:
        g = []
    if len(g) != 3:
        raise ValueError(f"{flag} {text!r}: expected three comma-separated numbers G,GB,GC")
    return Discounts(*g)


def run(args: argparse.Namespace) -> int:
    if args.episodes is not None and args.episodes < 1:
        raise ValueError(f"--episodes {args.episodes}: must be at least 1")
    if args.steps is not None and args.steps < 1:
        raise ValueError(f"--steps {args.steps}: must be at least 1")
    if args.checkpoints < 1:
        raise ValueError(f"--checkpoints {args.checkpoints}: must be at least 1")
    out = Path(args.out)
    episodes, steps = args.episodes, args.steps
    stored = None
    if args.resume:
        mpath = out / "checkpoint.json"
        if not mpath.is_file():
            raise ValueError(f"--resume: {mpath} does not exist (nothing to resume)")
        stored = json.loads(mpath.read_text())
        episodes = episodes if episodes is not None else int(stored["config"]["episodes"])
        steps = steps if steps is not None else int(stored["config"]["steps"])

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
        changes["anneal_from"] = start
    cfg = MinimaxQConfig.from_hyperparameters(model.hyper, **changes)
    if start is not None:
        cfg = cfg.replace(anneal_episodes=args.anneal_episodes or max(1, cfg.episodes // 2))
    cfg = cfg.replace(skip_attacker=bool(args.skip_attacker), multi_pair=P.num_pairs > 1,
                      prune_marks=bool(args.prune_marks), counterfactual=bool(args.counterfactual))
    if stored is not None:
        # keep the stored options a resumed run was started with unless changed explicitly
        old = MinimaxQConfig.from_dict(stored["config"])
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

    def progress(done: int, total: int, steps_done: int, seconds: float) -> None:
        bar.update(done - bar.n)
        if seconds > 0:
            bar.set_postfix_str(f"{steps_done / seconds / 1e6:.1f}M steps/s", refresh=False)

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
    print(f"learning: {res.seconds_learning:.1f} s in the kernel, "
          f"{res.episode * cfg.steps / max(res.seconds_learning, 1e-9):,.0f} steps/s "
          f"(this run and any resumed part; wall {time.perf_counter() - t0:.1f} s with evaluations)")
    print(f"at the initial state: certified value of the learned controller {cert:.6f}, "
          f"Q estimate {float(res.estimate[n0]):.6f}")
    if P.num_pairs > 1:
        print(f"{P.num_pairs} Rabin pairs: strategies for pair {res.pair} (a lower bound)")
    return 0
