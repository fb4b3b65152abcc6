"""Benchmark of minimax-Q: the plain reference loop against the numba kernel (issue 6).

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

With ``--quality`` it instead learns ``--seeds`` runs with :func:`learning.run.learn` (the
paper's hyperparameters and budget unless changed) and compares, per cell, the exact game value
(``verify.solvers.solve_game``, automaton in its initial state) with the certified value of the
learned greedy controller (``verify.evaluation.evaluate_controller``): the gap per cell at the
end, and the smallest learning-curve budget (checkpoint) at which the certified value at the
case study's initial cell is within 0.01 of the game value. ``--json-out`` saves the numbers.

Usage::

    python benchmarks/learner.py                 # surveillance, 5 repeats
    python benchmarks/learner.py --full          # and the full paper budget
    python benchmarks/learner.py --case sequence --start-episode 100000
    python benchmarks/learner.py --quality --case sequence --seeds 5 --checkpoints 8
    python benchmarks/learner.py --quality --case sequence --prune-marks \
        --anneal-from 0.999,0.99,0.9 --discounts 0.9999,0.999,0.99
"""

from __future__ import annotations

import argparse
import statistics
import time


def _problem(case: str):
    from secplan.verify.problem.problem import load_problem

    return load_problem(case)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--case", default="surveillance")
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
    ap.add_argument("--checkpoints", type=int, default=8)
    ap.add_argument("--episodes", type=int, default=None, help="--quality: episodes (default: the paper's)")
    ap.add_argument("--discounts", default=None, metavar="G,GB,GC", help="--quality: final discounts")
    ap.add_argument("--anneal-from", default=None, metavar="G,GB,GC", help="--quality: discount annealing start")
    ap.add_argument("--anneal-episodes", type=int, default=None, help="--quality: default half the episodes")
    ap.add_argument("--prune-marks", action="store_true")
    ap.add_argument("--counterfactual", action="store_true", help="counterfactual automaton updates")
    ap.add_argument("--json-out", default=None, metavar="FILE")
    args = ap.parse_args(argv)
    if args.quality:
        return quality(args)

    import numpy as np

    from secplan.learning import MinimaxQConfig, ProductEnvironment, new_values, run_fast, run_reference, stream_state

    prob = _problem(args.case)
    P = prob.product
    env = ProductEnvironment.build(P.game, P.dra)
    cfg = MinimaxQConfig.from_hyperparameters(prob.model.hyper, skip_attacker=args.skip_attacker,
                                              counterfactual=args.counterfactual)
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

    def timed(fn, n):
        v = new_values(env, cfg)
        t, c = time.perf_counter(), time.process_time()
        fn(v)
        return n * T / (time.perf_counter() - t), n * T / max(time.process_time() - c, 1e-9)

    ref, fast, ratio, ref_cpu, fast_cpu, ratio_cpu = [], [], [], [], [], []
    for _ in range(args.repeats):
        r, rc = timed(lambda v: run_reference(env, cfg, v, state, k0, k0 + args.ref_episodes), args.ref_episodes)
        f, fc = timed(lambda v: run_fast(env, cfg, v, fstate, k0, k0 + args.fast_episodes), args.fast_episodes)
        ref.append(r)
        fast.append(f)
        ratio.append(f / r)
        ref_cpu.append(rc)
        fast_cpu.append(fc)
        ratio_cpu.append(fc / rc)
    med = statistics.median
    print(f"reference loop: median {med(ref):,.0f} steps/s wall, {med(ref_cpu):,.0f} steps per CPU second "
          f"over {args.repeats} repeats (wall min {min(ref):,.0f}, max {max(ref):,.0f}; {args.ref_episodes} x {T} steps each)")
    print(f"numba kernel:   median {med(fast):,.0f} steps/s wall, {med(fast_cpu):,.0f} steps per CPU second "
          f"over {args.repeats} repeats (wall min {min(fast):,.0f}, max {max(fast):,.0f}; {args.fast_episodes} x {T} steps each, "
          f"{args.threads} thread{'s' if args.threads > 1 else ''})")
    print(f"ratio kernel/reference: median {med(ratio):,.0f} wall (min {min(ratio):,.0f}, max {max(ratio):,.0f}), "
          f"{med(ratio_cpu):,.0f} CPU")
    if args.full:
        v = new_values(env, cfg)
        t, c = time.perf_counter(), time.process_time()
        run_fast(env, cfg, v, fstate, 0, cfg.episodes)
        dt, dc = time.perf_counter() - t, time.process_time() - c
        print(f"full paper budget ({cfg.episodes} episodes x {T} steps = {cfg.episodes * T:,} steps): "
              f"{dt:.1f} s wall ({cfg.episodes * T / dt:,.0f} steps/s), {dc:.1f} CPU seconds")
    return 0


def quality(args: argparse.Namespace) -> int:
    import json
    import tempfile

    import numpy as np

    from secplan.learning import Discounts, MinimaxQConfig
    from secplan.learning.run import learn
    from secplan.verify.solvers import solve_game

    def triple(text):
        return None if text is None else Discounts(*[float(x) for x in text.split(",")])

    prob = _problem(args.case)
    P, model = prob.product, prob.model
    lay = model.grid.layout
    changes = {"skip_attacker": args.skip_attacker, "prune_marks": args.prune_marks,
               "counterfactual": args.counterfactual}
    if args.episodes is not None:
        changes["episodes"] = args.episodes
    if args.discounts is not None:
        changes["final"] = triple(args.discounts)
    cfg = MinimaxQConfig.from_hyperparameters(model.hyper, **changes)
    if args.anneal_from is not None:
        cfg = cfg.replace(anneal_from=triple(args.anneal_from), anneal_episodes=args.anneal_episodes or cfg.episodes // 2)
    t = time.perf_counter()
    sol = solve_game(P)
    q0 = P.dra.initial
    cells = lay.cell_state  # rows x columns of controller states
    exact = np.asarray(sol.values)[P.index.table[cells, q0]]
    s0 = int(model.game.initial[0])
    r0, c0 = (int(x) for x in lay.state_cell[s0])
    e0 = float(exact[r0, c0])
    print(f"case {args.case}: exact game value at the initial cell {(r0, c0)}: {e0:.6f} "
          f"(solver status {sol.status}, {time.perf_counter() - t:.1f} s); cell values min {exact.min():.4f} max {exact.max():.4f}")
    print(f"config: {json.dumps(cfg.to_dict())}")
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(args.seeds):
            t = time.perf_counter()
            res = learn(P, f"{tmp}/{seed}", cfg, seed=seed, checkpoints=args.checkpoints,
                        model=model.name, formula=prob.objective.text, cell_state=cells)
            cert = res.curve["certified"]  # (K, S)
            final = cert[-1][cells]
            gap = exact - final
            within = [int(k) for k, row in zip(res.curve["episodes"], cert) if abs(e0 - row[s0]) <= 0.01]
            run = {
                "seed": seed,
                "certified_at_initial": float(final[r0, c0]),
                "estimate_at_initial": float(res.curve["estimate"][-1][s0]),
                "gap_at_initial": float(gap[r0, c0]),
                "max_gap": float(gap.max()),
                "mean_gap": float(gap.mean()),
                "min_gap": float(gap.min()),
                "curve_episodes": res.curve["episodes"].tolist(),
                "curve_certified_at_initial": cert[:, s0].tolist(),
                "first_budget_within_0.01": within[0] if within else None,
                "gap_per_cell": gap.tolist(),
                "seconds_learning": res.seconds_learning,
                "seconds_total": time.perf_counter() - t,
            }
            runs.append(run)
            print(f"seed {seed}: certified at initial {run['certified_at_initial']:.6f} (Q estimate "
                  f"{run['estimate_at_initial']:.6f}), gap at initial {run['gap_at_initial']:.6f}, gap per cell max "
                  f"{run['max_gap']:.6f} mean {run['mean_gap']:.6f}; within 0.01 at initial from episode "
                  f"{run['first_budget_within_0.01']}; curve {[round(x, 4) for x in run['curve_certified_at_initial']]}; "
                  f"learning {run['seconds_learning']:.1f} s, total {run['seconds_total']:.1f} s", flush=True)
    med = statistics.median
    print(f"over {len(runs)} seeds: median certified at initial {med([r['certified_at_initial'] for r in runs]):.6f}, "
          f"median max gap per cell {med([r['max_gap'] for r in runs]):.6f}, median mean gap {med([r['mean_gap'] for r in runs]):.6f}; "
          f"seeds within 0.01 at the end: {sum(abs(r['gap_at_initial']) <= 0.01 for r in runs)}")
    if args.json_out:
        with open(args.json_out, "w") as fh:
            json.dump({"case": args.case, "exact_at_initial": e0, "exact_cells": exact.tolist(),
                       "config": cfg.to_dict(), "runs": runs}, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
