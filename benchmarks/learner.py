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

Usage::

    python benchmarks/learner.py                 # surveillance, 5 repeats
    python benchmarks/learner.py --full          # and the full paper budget
    python benchmarks/learner.py --case sequence --start-episode 100000
"""

from __future__ import annotations

import argparse
import statistics
import time


def _problem(case: str):
    from reports.commands._common import load_problem

    ns = argparse.Namespace(model=case, ids="paper", controller=None, formula=None, automaton=None)
    return load_problem(ns)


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
    args = ap.parse_args(argv)

    import numpy as np

    from learning import MinimaxQConfig, ProductEnvironment, new_values, run_fast, run_reference, stream_state

    prob = _problem(args.case)
    P = prob.product
    env = ProductEnvironment.build(P.game, P.dra)
    cfg = MinimaxQConfig.from_hyperparameters(prob.model.hyper, skip_attacker=args.skip_attacker)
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


if __name__ == "__main__":
    raise SystemExit(main())
