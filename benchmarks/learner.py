"""Benchmark of minimax-Q: the plain reference loop against the numba kernel.

Runs :func:`learning.run_reference` and :func:`learning.run_fast` side by side (interleaved,
``--repeats`` times, each on its own fresh table, both from the same episode index so both see
the same epsilon) on a case study's product and prints, each on its own line: the product's
sizes, the value table's memory for both case studies, the median steps per second of each
implementation (one step = one round = one lettered entry) per wall-clock second and per
CPU second of this process (``time.process_time``; on a shared machine the second is the
implementation's own speed, the first what it got), the median of the per-repeat ratios, and
with ``--full`` the wall time of the paper's whole budget (2^19 episodes of 2^10
steps) with the kernel. The kernel's compilation is cached (``cache=True``) and warmed up
before timing.

The counterfactual kernel (``counterfactual=True``: every sample replayed from every automaton
state) is timed in the same repeats, interleaved, and its rate printed as a fraction of the plain
kernel's.

With ``--quality`` it instead learns ``--seeds`` runs with :func:`learning.run.learn` and
``--preset`` (``certified`` by default; ``paper``: the model's hyperparameters) and compares, per
cell, the exact game value (``verify.solvers.solve_game``, automaton in its initial state) with
the certified value (``verify.evaluation.evaluate_controller``) of each extracted controller
(greedy, snapshot, lex, progress; see ``secplan.learning.extraction.extract_controller``): per seed the value at
the initial cell, its gap, the mean gap over all cells, the wall time and the steps; then the
medians. ``--json-out`` saves the numbers.

Usage::

    python benchmarks/learner.py                 # surveillance, 5 repeats
    python benchmarks/learner.py --full          # and the full paper budget
    python benchmarks/learner.py --case sequence --start-episode 100000
    python benchmarks/learner.py --quality --case sequence --preset certified --seeds 5
    python benchmarks/learner.py --quality --case sequence --ids reference --preset certified --seeds 5
    python benchmarks/learner.py --quality --case examples/warehouse.toml --preset certified --seeds 5
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time

import numpy as np

from secplan.learning import (Discounts, MinimaxQConfig, ProductEnvironment, learn, new_values, run_fast,
                              run_reference, stream_state)
from secplan.verify.problem.problem import load_problem
from secplan.verify.solvers import solve_game


def _problem(case: str, ids: str = "paper"):
    return load_problem(case, ids=ids)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--case", default="surveillance", help="a case study or a grid spec (.toml)")
    ap.add_argument("--ids", choices=["paper", "reference"], default="paper")
    ap.add_argument("--preset", choices=["paper", "certified"], default="certified", help="--quality: the preset")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--ref-episodes", type=int, default=4, help="reference-loop episodes per repeat")
    ap.add_argument("--fast-episodes", type=int, default=4096, help="kernel episodes per repeat")
    ap.add_argument("--start-episode", type=int, default=0,
                    help="episode index to time from (alpha/epsilon follow the schedule there)")
    ap.add_argument("--skip-attacker", action="store_true")
    ap.add_argument("--full", action="store_true", help="also time the paper's full budget with the kernel")
    ap.add_argument("--threads", type=int, default=1,
                    help="kernel worker threads for the timings (Hogwild!, see learning.kernel)")
    ap.add_argument("--quality", action="store_true", help="learning quality against the exact game values")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--checkpoints", type=int, default=1, help="--quality: learning-curve points per seed")
    ap.add_argument("--episodes", type=int, default=None, help="--quality: episodes (default: the preset's)")
    ap.add_argument("--discounts", default=None, metavar="G,GB,GC", help="--quality: final discounts")
    ap.add_argument("--anneal-from", default=None, metavar="G,GB,GC", help="--quality: discount annealing start")
    ap.add_argument("--anneal-episodes", type=int, default=None, help="--quality: default half the episodes")
    ap.add_argument("--prune-marks", action="store_true")
    ap.add_argument("--counterfactual", action="store_true",
                    help="counterfactual automaton updates (timings: the counterfactual kernel is always timed too)")
    ap.add_argument("--json-out", default=None, metavar="FILE")
    args = ap.parse_args(argv)
    if args.quality:
        return quality(args)

    prob = _problem(args.case, args.ids)
    P = prob.product
    env = ProductEnvironment.build(P.game, P.dra)
    cfg = MinimaxQConfig.from_hyperparameters(prob.model.hyper, skip_attacker=args.skip_attacker,
                                              counterfactual=args.counterfactual)
    cf_cfg = cfg.replace(counterfactual=True)
    print(f"case {args.case}: game states {P.game.num_states}, game choices {P.game.num_choices}, "
          f"automaton states {P.dra.num_states}, product states {P.num_states}")
    for case in ("surveillance", "sequence"):
        p = prob if case == args.case else _problem(case)
        e = ProductEnvironment.build(p.product.game, p.product.dra)
        print(f"value table {case}: shape {new_values(e, cfg).shape}, {new_values(e, cfg).nbytes / 2**20:.2f} MiB")

    T = cfg.steps
    k0 = args.start_episode
    state = stream_state(np.random.SeedSequence(0))
    fstate = state if args.threads == 1 else [stream_state(c) for c in np.random.SeedSequence(0).spawn(args.threads)]
    run_fast(env, cfg, new_values(env, cfg), fstate, k0, k0 + 1)  # warm-up (loads the cached compilation)
    run_fast(env, cf_cfg, new_values(env, cf_cfg), fstate, k0, k0 + 1)

    def timed(fn, n):
        v = new_values(env, cfg)
        t, c = time.perf_counter(), time.process_time()
        fn(v)
        return n * T / (time.perf_counter() - t), n * T / max(time.process_time() - c, 1e-9)

    ref, fast, ratio, ref_cpu, fast_cpu, ratio_cpu = [], [], [], [], [], []
    cf, cf_cpu, cf_ratio, cf_ratio_cpu = [], [], [], []
    cf_episodes = max(1, args.fast_episodes // 4)
    for _ in range(args.repeats):
        r, rc = timed(lambda v: run_reference(env, cfg, v, state, k0, k0 + args.ref_episodes), args.ref_episodes)
        f, fc = timed(lambda v: run_fast(env, cfg, v, fstate, k0, k0 + args.fast_episodes), args.fast_episodes)
        ref.append(r)
        fast.append(f)
        ratio.append(f / r)
        ref_cpu.append(rc)
        fast_cpu.append(fc)
        ratio_cpu.append(fc / rc)
        g, gc = timed(lambda v: run_fast(env, cf_cfg, v, fstate, k0, k0 + cf_episodes), cf_episodes)
        cf.append(g)
        cf_cpu.append(gc)
        cf_ratio.append(g / f)
        cf_ratio_cpu.append(gc / fc)
    med = statistics.median
    print(f"reference loop: median {med(ref):,.0f} steps/s wall, {med(ref_cpu):,.0f} steps per CPU second "
          f"over {args.repeats} repeats (wall min {min(ref):,.0f}, max {max(ref):,.0f}; {args.ref_episodes} x {T} steps each)")
    print(f"numba kernel:   median {med(fast):,.0f} steps/s wall, {med(fast_cpu):,.0f} steps per CPU second "
          f"over {args.repeats} repeats (wall min {min(fast):,.0f}, max {max(fast):,.0f}; {args.fast_episodes} x {T} steps each, "
          f"{args.threads} thread{'s' if args.threads > 1 else ''})")
    print(f"ratio kernel/reference: median {med(ratio):,.0f} wall (min {min(ratio):,.0f}, max {max(ratio):,.0f}), "
          f"{med(ratio_cpu):,.0f} CPU")
    print(f"counterfactual kernel: median {med(cf):,.0f} steps/s wall, {med(cf_cpu):,.0f} steps per CPU second "
          f"(wall min {min(cf):,.0f}, max {max(cf):,.0f}; {cf_episodes} x {T} steps each, interleaved with the above)")
    print(f"ratio counterfactual/plain kernel: median 1/{1 / med(cf_ratio):.1f} wall, 1/{1 / med(cf_ratio_cpu):.1f} CPU "
          f"(per repeat, min 1/{1 / min(cf_ratio):.1f}, max 1/{1 / max(cf_ratio):.1f} wall)")
    if args.full:
        v = new_values(env, cfg)
        t, c = time.perf_counter(), time.process_time()
        run_fast(env, cfg, v, fstate, 0, cfg.episodes)
        dt, dc = time.perf_counter() - t, time.process_time() - c
        print(f"full paper budget ({cfg.episodes} episodes x {T} steps = {cfg.episodes * T:,} steps): "
              f"{dt:.1f} s wall ({cfg.episodes * T / dt:,.0f} steps/s), {dc:.1f} CPU seconds")
    return 0


def quality(args: argparse.Namespace) -> int:
    def triple(text):
        return None if text is None else Discounts(*[float(x) for x in text.split(",")])

    prob = _problem(args.case, args.ids)
    P, model = prob.product, prob.model
    lay = model.grid.layout
    changes = {}
    for name in ("skip_attacker", "prune_marks", "counterfactual"):
        if getattr(args, name):
            changes[name] = True
    if args.episodes is not None:
        changes["episodes"] = args.episodes
    if args.discounts is not None:
        changes["final"] = triple(args.discounts)
    if args.anneal_from is not None:
        changes["anneal_from"] = triple(args.anneal_from)
        if args.anneal_episodes is not None:
            changes["anneal_episodes"] = args.anneal_episodes
    if args.preset == "paper":
        cfg = MinimaxQConfig.from_hyperparameters(model.hyper, preset_name="paper", **changes)
        if args.anneal_from is not None and args.anneal_episodes is None:
            cfg = cfg.replace(anneal_episodes=cfg.episodes // 2)
    else:
        cfg = MinimaxQConfig.preset(args.preset, **changes)
    extractions = ("greedy", "snapshot", "lex", "progress") if cfg.snapshots else ("greedy", "progress")
    t = time.perf_counter()
    sol = solve_game(P)
    q0 = P.dra.initial
    cells = lay.cell_state  # rows x columns of controller states (-1: obstacle)
    ok = cells >= 0
    exact_all = np.asarray(sol.values)[P.index.table[:, q0]]  # per game state
    exact = exact_all[cells[ok]]
    s0 = int(model.game.initial[0])
    r0, c0 = (int(x) for x in lay.state_cell[s0])
    e0 = float(exact_all[s0])
    print(f"case {args.case} (ids {args.ids}): exact game value at the initial cell {(r0, c0)}: {e0:.6f} "
          f"(solver status {sol.status}, {time.perf_counter() - t:.1f} s); cell values min {exact.min():.4f} "
          f"max {exact.max():.4f} mean {exact.mean():.4f}")
    print(f"preset {args.preset}: {json.dumps(cfg.resolved())}")
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(args.seeds):
            t = time.perf_counter()
            res = learn(P, f"{tmp}/{seed}", cfg, seed=seed, checkpoints=args.checkpoints,
                        model=model.name, formula=prob.objective.text, cell_state=cells, extractions=extractions)
            wall = time.perf_counter() - t
            run = {"seed": seed, "seconds_learning": res.seconds_learning, "seconds_wall": wall,
                   "steps": int(res.episode) * cfg.steps, "extractions": {}}
            parts = []
            for name in extractions:
                cert = res.worst_case[name]
                gap = exact - cert[cells[ok]]
                run["extractions"][name] = {
                    "certified_at_initial": float(cert[s0]), "gap_at_initial": float(e0 - cert[s0]),
                    "mean_gap": float(gap.mean()), "max_gap": float(gap.max()), "gap_per_cell": gap.tolist(),
                }
                parts.append(f"{name} {cert[s0]:.4f} (gap {e0 - cert[s0]:.4f}, mean gap {gap.mean():.4f})")
            run["curve_certified_at_initial"] = res.curve["worst_case"][:, s0].tolist()
            runs.append(run)
            print(f"seed {seed}: certified at {(r0, c0)}: " + ", ".join(parts)
                  + f"; wall {wall:.1f} s (learning {res.seconds_learning:.1f} s), {run['steps']:,} steps", flush=True)
    med = statistics.median
    for name in extractions:
        g = [r["extractions"][name]["gap_at_initial"] for r in runs]
        m = [r["extractions"][name]["mean_gap"] for r in runs]
        print(f"{name:8s} over {len(runs)} seeds: gap at {(r0, c0)} median {med(g):.4f} max {max(g):.4f}; "
              f"mean gap over cells median {med(m):.4f} max {max(m):.4f}; seeds within 0.01: "
              f"{sum(x <= 0.01 for x in g)}, within 0.03: {sum(x <= 0.03 for x in g)}")
    print(f"wall per seed: median {med([r['seconds_wall'] for r in runs]):.1f} s, max "
          f"{max(r['seconds_wall'] for r in runs):.1f} s")
    if args.json_out:
        with open(args.json_out, "w") as fh:
            json.dump({"case": args.case, "ids": args.ids, "preset": args.preset, "exact_at_initial": e0,
                       "exact_cells": exact.tolist(), "config": cfg.resolved(), "runs": runs}, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
