"""Scaling of ``secplan sweep`` (``reports.studies.run_tasks`` on a Dask ``LocalCluster``): the same
16 learning tasks (surveillance, paper preset, 16 seeds, about 5 s each) on 1 worker and on 2
workers, side by side in one run; then the scheduler's own overhead per task.

Printed: for each worker count the makespan (first submission to last result, cluster start
and worker warm-up excluded), the sum and mean of the tasks' own wall times, the speed-up of 2
workers over 1, and two overhead figures: per task of the sweep, ``(makespan x workers - sum of
task walls) / tasks`` (scheduling, transfers, result files, idle tail), and per no-op task
(1000 trivial tasks through the same client: the scheduler alone); and the CPU time of the
worker processes during their tasks as a share of the tasks' wall time (below 100 %: a worker
waited for a core, the machine was loaded). Both sweeps must give the same results table (wall
columns aside); the script checks it.

Usage::

    python benchmarks/sweep.py                 # 16 tasks of 2^15 episodes x 2^10 steps
    python benchmarks/sweep.py --episodes 4096 --tasks 8   # a quicker look

The issue asks for a speed-up of at least 1.7 with 2 workers and an overhead under 50 ms per
task on a 2-core machine; on a machine shared with other jobs the speed-up is lower.
"""

from __future__ import annotations

import argparse
import logging
import os
import tempfile
import time

from dask.distributed import Client, LocalCluster

from secplan.reports.studies import loads_sweep_spec, plan_sweep, result_rows, run_solve_task, run_tasks
from secplan.reports.studies import WALL_COLUMNS


def _noop(i: int) -> int:
    return i


def _warm(model: str) -> float:
    """Load the problem and compile/load the kernel once in this worker process."""
    from secplan.learning.config import MinimaxQConfig
    from secplan.learning.run import learn
    from secplan.verify.problem.problem import load_problem

    t = time.perf_counter()
    p = load_problem(model)
    with tempfile.TemporaryDirectory() as d:
        learn(p.product, d, MinimaxQConfig(episodes=8, steps=64), seed=0, checkpoints=1, evaluate=False)
    return time.perf_counter() - t


def sweep_once(workers: int, text: str, out: str, noop: int) -> dict:
    plan = plan_sweep(loads_sweep_spec(text), out)
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        client.run(_warm, "surveillance")
        for s in plan.solves:  # the exact value: solved before the clock starts (shared, not scaled)
            client.submit(run_solve_task, s, pure=False).result()
        t0 = time.perf_counter()
        outcomes, exact = run_tasks(plan.tasks, solves=plan.solves, client=client)
        makespan = time.perf_counter() - t0
        t1 = time.perf_counter()
        futures = client.map(_noop, range(noop), pure=False)
        client.gather(futures)
        noop_s = (time.perf_counter() - t1) / max(noop, 1)
    walls = [o.result["wall_s"] for o in outcomes if o.result is not None]
    cpu = [o.result.get("cpu_s", float("nan")) for o in outcomes if o.result is not None]
    cols, rows = result_rows(plan, outcomes, exact)
    k = len(cols) - len(WALL_COLUMNS)
    return {"workers": workers, "makespan": makespan, "sum": sum(walls), "mean": sum(walls) / max(len(walls), 1),
            "n": len(walls), "failed": len(outcomes) - len(walls), "noop": noop_s,
            "overhead": (makespan * workers - sum(walls)) / max(len(walls), 1),
            "cpu_share": sum(cpu) / max(sum(walls), 1e-9),
            "table": [r[:k] for r in rows]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tasks", type=int, default=16)
    ap.add_argument("--episodes", type=int, default=2**15)
    ap.add_argument("--steps", type=int, default=2**10)
    ap.add_argument("--noop", type=int, default=1000, help="trivial tasks for the scheduler's own overhead")
    args = ap.parse_args()
    text = (f'seeds = {args.tasks}\ncheckpoints = 1\nmodels = ["surveillance"]\n[grid]\npreset = "paper"\n'
            f"episodes = {args.episodes}\nsteps = {args.steps}\n")
    load = os.getloadavg()
    print(f"benchmarks/sweep.py: {args.tasks} tasks (surveillance, paper preset, {args.episodes} episodes x "
          f"{args.steps} steps, one seed each), {os.cpu_count()} cores, load average before "
          f"{load[0]:.1f} {load[1]:.1f} {load[2]:.1f}")
    res = []
    with tempfile.TemporaryDirectory() as d:
        for w in (1, 2):
            r = sweep_once(w, text, os.path.join(d, f"w{w}"), args.noop)
            res.append(r)
            print(f"{w} worker{'s' if w > 1 else ' '}: makespan {r['makespan']:6.1f} s; tasks {r['n']} ok, "
                  f"{r['failed']} failed; task wall mean {r['mean']:.2f} s, sum {r['sum']:.1f} s, CPU "
                  f"{100 * r['cpu_share']:.0f} % of it; overhead per task "
                  f"{1000 * r['overhead']:.0f} ms (sweep, with the idle tail), {1000 * r['noop']:.1f} ms (no-op tasks)")
    one, two = res
    print(f"speed-up 2 workers over 1: {one['makespan'] / two['makespan']:.2f} "
          f"(per-task wall 2 vs 1 worker: {two['mean'] / one['mean']:.2f}x; >1 means the two workers slowed "
          f"each other or the machine was loaded)")
    print(f"results tables identical (wall columns aside): {one['table'] == two['table']}")
    print("CPU % of task wall below 100: the workers waited for a core (other jobs on the machine); the "
          "speed-up on a quiet machine is then higher than measured here")
    load = os.getloadavg()
    print(f"load average after {load[0]:.1f} {load[1]:.1f} {load[2]:.1f}")


if __name__ == "__main__":
    main()
