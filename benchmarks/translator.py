"""Benchmark of the own LTL -> DRA translator against Spot.

Prints, each on its own line:

* the eight case-study formulas (docs/semantics.md §2.1, §4): states and pairs of ours and Spot's DRA (both
  complete), and our time (median of 7 warm runs, wall clock and CPU time: on a shared machine
  the CPU time is the stable figure);
* on random formulas (``spot.randltl``, 3 and 4 atomic propositions, tree size up to 20):
  how many are language-equivalent to Spot (``spot.are_equivalent`` through HOA), the formulas
  we could not finish (with the reason), the median state ratio ours/Spot where the Δ2 fast path
  applies and overall, the share of one-pair results among fast-path formulas for which Spot
  finds a one-pair automaton, the median time ratio ours/Spot and our slowest formula.

Spot's automaton is :func:`secplan.verify.automata.spot.spot_translate` (reduced parity or generic,
whichever is smaller, completed); Spot's time is that of its own translation calls
(``translate(..., 'parity min odd', 'deterministic')``, ``reduce_parity`` and the generic
translation), without our HOA conversion.

Usage::

    python benchmarks/translator.py            # 1000 formulas with 3 APs + 1000 with 4 APs
    python benchmarks/translator.py --n 200    # quicker
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time


def _spot_time(spot, f) -> float:
    t = time.perf_counter()
    spot.reduce_parity(spot.translate(f, "parity min odd", "deterministic"))
    spot.translate(f, "generic", "deterministic")
    return time.perf_counter() - t


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=1000, help="random formulas per AP count (default 1000)")
    ap.add_argument("--seed", type=int, default=2021)
    ap.add_argument("--max-size", type=int, default=20)
    args = ap.parse_args(argv)

    try:
        import spot
    except ImportError:
        print("benchmarks/translator.py needs Spot (pip install spottl)", file=sys.stderr)
        return 2
    from secplan.verify.automata.hoa import to_hoa
    from secplan.verify.ltl import parse
    from secplan.verify.automata.spot import spot_translate
    from secplan.verify.automata.translator import fast_path_applies, translate_own

    ids1 = "F(anomaly & X anomaly & (X X attack | X X X attack))"
    ids2 = "F(anomaly & X(anomaly & X F<=1(attack & X F attack)))"
    task1 = "GF b & GF c & FG d"
    task2 = "F(b & F(c & F(d & F e))) & G !a"
    design = {task1: 2, task2: 6, ids1: 5, ids2: 6}
    cases = [("task1", task1), ("task2", task2), ("ids1", ids1), ("ids2", ids2),
             ("ids1|task1", f"({ids1}) | ({task1})"), ("ids1|task2", f"({ids1}) | ({task2})"),
             ("ids2|task1", f"({ids2}) | ({task1})"), ("ids2|task2", f"({ids2}) | ({task2})")]
    design.update({cases[4][1]: 9, cases[5][1]: 25, cases[6][1]: 11, cases[7][1]: 31})
    print("== case studies (complete automata) ==")
    worst_case_ms = worst_cpu_ms = 0.0
    for name, f in cases:
        translate_own(f)
        ts, cpu = [], []
        for _ in range(7):
            t, c = time.perf_counter(), time.process_time()
            a = translate_own(f)
            ts.append(time.perf_counter() - t)
            cpu.append(time.process_time() - c)
        b = spot_translate(f)
        ms = statistics.median(ts) * 1e3
        cpu_ms = statistics.median(cpu) * 1e3
        worst_case_ms = max(worst_case_ms, ms)
        worst_cpu_ms = max(worst_cpu_ms, cpu_ms)
        eq = spot.are_equivalent(spot.automaton(to_hoa(a)), spot.formula(f.replace("F<=1", "F[0..1]")))
        print(f"{name:11s} ours {a.num_states:3d} states {a.num_pairs} pair(s)  spot {b.num_states:3d} states "
              f"{b.num_pairs} pair(s)  expected {design[f]:3d}  equivalent {eq}  time {ms:6.2f} ms (CPU {cpu_ms:6.2f} ms)")
    print(f"case studies: slowest {worst_case_ms:.2f} ms wall, {worst_cpu_ms:.2f} ms CPU (target <= 20 ms; "
          "median of 7 warm runs)")

    print(f"== random formulas: randltl, tree size <= {args.max_size}, {args.n} per AP count, seed {args.seed} ==")
    total = equivalent = 0
    failures: list[tuple[str, str]] = []
    wrong: list[str] = []
    ratio_fast: list[float] = []
    ratio_all: list[float] = []
    one_pair_fast = one_pair_fast_ok = 0
    t_ours: list[float] = []
    t_spot: list[float] = []
    timed: list[str] = []
    slowest = (0.0, "")
    for k, aps in ((3, ["a", "b", "c"]), (4, ["a", "b", "c", "d"])):
        for f in spot.randltl(aps, n=args.n, seed=args.seed + k, tree_size=(1, args.max_size)):
            text = str(f)
            total += 1
            fast = fast_path_applies(parse(text))
            t = time.perf_counter()
            try:
                a = translate_own(text)
            except ValueError as exc:
                failures.append((text, str(exc)))
                continue
            dt = time.perf_counter() - t
            t_ours.append(dt)
            timed.append(text)
            t_spot.append(_spot_time(spot, f))
            if dt > slowest[0]:
                slowest = (dt, text)
            b = spot_translate(text)
            if a.num_pairs <= 14:
                ok = spot.are_equivalent(spot.automaton(to_hoa(a)), f)
            else:  # Spot cannot read more than 32 acceptance sets; check on Spot's side instead
                ok = None
            if ok:
                equivalent += 1
            elif ok is False:
                wrong.append(text)
            else:
                failures.append((text, f"{a.num_pairs} pairs: too many for Spot to check"))
            r = a.num_states / b.num_states
            ratio_all.append(r)
            if fast:
                ratio_fast.append(r)
                if b.num_pairs == 1:
                    one_pair_fast += 1
                    one_pair_fast_ok += a.num_pairs == 1
    print(f"formulas: {total}; language-equivalent to Spot: {equivalent}; wrong: {len(wrong)}; "
          f"not finished: {len(failures)}")
    for text in wrong:
        print(f"  WRONG: {text}")
    for text, why in failures:
        print(f"  not finished: {text}  ({why})")
    print(f"median states ratio ours/Spot, fast path ({len(ratio_fast)} formulas): "
          f"{statistics.median(ratio_fast):.3f} (target <= 1.0)")
    print(f"median states ratio ours/Spot, overall ({len(ratio_all)} formulas): "
          f"{statistics.median(ratio_all):.3f} (target <= 1.5)")
    print(f"mean states ratio: fast path {statistics.mean(ratio_fast):.3f}, overall {statistics.mean(ratio_all):.3f}; "
          f"larger than Spot: {sum(r > 1 for r in ratio_all)}, smaller: {sum(r < 1 for r in ratio_all)}")
    share = one_pair_fast_ok / one_pair_fast if one_pair_fast else float("nan")
    print(f"one pair on fast-path formulas where Spot has one pair: {one_pair_fast_ok}/{one_pair_fast} "
          f"= {100 * share:.2f}% (target >= 99%)")
    ratios = [o / s for o, s in zip(t_ours, t_spot)]
    print(f"median time: ours {1e3 * statistics.median(t_ours):.2f} ms, Spot {1e3 * statistics.median(t_spot):.2f} ms; "
          f"median per-formula ratio {statistics.median(ratios):.2f} (target <= 3)")
    over = sorted(((t, x) for t, x in zip(t_ours, timed)), reverse=True)
    print(f"slowest formula: {slowest[0]:.3f} s (target <= 2 s): {slowest[1]}")
    print(f"formulas over 2 s: {sum(t > 2 for t, _ in over)}; over 0.5 s: {sum(t > 0.5 for t, _ in over)}")
    for t, x in over[:5]:
        print(f"  {t:.3f} s  {x}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
