"""Benchmark of product construction and exact strategy evaluation, printing figures.

Figures (limits from the issue):
  1. building the surveillance product (every cell a start): at most 1 s;
  2. evaluating one strategy on it, both bounds (``certify``: L, the attacker's best response,
     U against it): at most 1 s;
  3. a 30 x 30 grid with the sequence task (same letters and slip 0.2; each labelled cell of the
     7 x 9 case study becomes the block of cells it covers when scaled to 30 x 30): product built
     and one strategy evaluated in at most 60 s, peak memory (``resource.getrusage``) at most 4 GB;
  4. our evaluation against Storm's check of the same induced MDP (the part reachable from the
     states with the automaton initial, under the fixed strategy): the ratio of medians, at most 1.

Run:  python benchmarks/evaluation.py [--runs 5] [--skip-storm] [--skip-large]
Times are medians over ``--runs`` runs (wall clock, ``time.perf_counter``).
"""

from __future__ import annotations

import argparse
import resource
import statistics
import sys
import time

import numpy as np


def median_time(fn, runs: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(runs):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def line(name: str, value: float, unit: str, limit: float | None = None) -> bool:
    ok = limit is None or value <= limit
    lim = "" if limit is None else f"  (limit {limit:g} {unit}: {'PASS' if ok else 'FAIL'})"
    print(f"{name:<58} {value:10.4f} {unit}{lim}")
    return ok


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--skip-storm", action="store_true")
    ap.add_argument("--skip-large", action="store_true")
    args = ap.parse_args(argv)

    from secplan.models.game import Owner
    from secplan.models.grid import compile_grid
    from secplan.models.model import load_model
    from secplan.verify.evaluation import certify, evaluate_attacker, evaluate_controller
    from secplan.verify.problem.product import build_product
    from secplan.verify.problem.strategy_io import greedy_from_values
    from secplan.verify.automata.translate import translate

    ok = True
    print(f"python {sys.version.split()[0]}, numpy {np.__version__}; medians of {args.runs} runs")
    # -- 1, 2: surveillance ---------------------------------------------------------------------
    m = load_model("surveillance")
    t_tr, dra = median_time(lambda: translate(m.formula, backend="own"), 1)
    starts = np.arange(m.game.num_states)
    t_prod, P = median_time(lambda: build_product(m.game, dra, initial=starts), args.runs)
    print(f"surveillance: {P.sizes()}; translation {t_tr:.3f} s")
    ok &= line("1. surveillance product build", t_prod, "s", 1.0)
    north = np.where(P.owner == Owner.CONTROLLER, 0, -1)
    t_cert, cert = median_time(lambda: certify(P, north), args.runs)
    ok &= line("2. surveillance certify(always North): L and U", t_cert, "s", 1.0)
    up = evaluate_attacker(P, cert.attacker)
    greedy, _ = greedy_from_values(P, 0.5 * (cert.lower + up.values))
    t_cert2, _ = median_time(lambda: certify(P, greedy), args.runs)
    line("   surveillance certify(greedy controller): L and U", t_cert2, "s", 1.0)

    # -- 4: against Storm -------------------------------------------------------------------------
    if not args.skip_storm:
        from secplan.verify.storm import check_controller

        for name in ("surveillance", "sequence"):
            mm = load_model(name)
            d = translate(mm.formula, backend="own")
            PP = build_product(mm.game, d, initial=np.arange(mm.game.num_states))
            q0 = PP.index.aut_state == d.initial
            nn = np.where(PP.owner == Owner.CONTROLLER, 0, -1)
            low = evaluate_controller(PP, nn)
            gc, _ = greedy_from_values(PP, 0.5 * (low.values + evaluate_attacker(PP, low.strategy).values))
            for sname, sigma in (("always North", nn), ("greedy", gc)):
                t_ours, ev = median_time(lambda: evaluate_controller(PP, sigma, states=q0), args.runs)
                t_full, full = median_time(lambda: evaluate_controller(PP, sigma), args.runs)
                checks = [check_controller(PP, sigma, mm.formula) for _ in range(args.runs)]
                t_storm = statistics.median(c.check_seconds for c in checks)
                st = checks[0]
                diff = float(np.nanmax(np.abs(st.values - full.values)[st.checked]))
                print(f"{name}, {sname}: Storm MDP {st.storm_states} states / {st.storm_choices} choices; "
                      f"ours on {int(np.isfinite(ev.values).sum())} product states; max |ours - Storm| = {diff:.2e}")
                line(f"   ours (L, same induced part) {name}/{sname}", t_ours, "s")
                line(f"   ours (L, whole product) {name}/{sname}", t_full, "s")
                line(f"   Storm Pmin check {name}/{sname}", t_storm, "s")
                ok &= line(f"4. ratio ours / Storm {name}/{sname}", t_ours / t_storm, "x", 1.0)

    # -- 3: 30 x 30 sequence ------------------------------------------------------------------------
    if not args.skip_large:
        seq = load_model("sequence")
        t0 = time.perf_counter()
        gg = compile_grid(seq.grid.world.scaled((30, 30)))
        d = translate(seq.formula, backend="own")
        t1 = time.perf_counter()
        big = build_product(gg.game, d, initial=np.arange(gg.game.num_states))
        t2 = time.perf_counter()
        sigma = np.where(big.owner == Owner.CONTROLLER, 2, -1)  # always East
        cert = certify(big, sigma)
        t3 = time.perf_counter()
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20  # KiB -> GiB
        print(f"30 x 30 sequence: {big.sizes()}; grid + translation {t1 - t0:.2f} s, product {t2 - t1:.2f} s, "
              f"certify(always East) {t3 - t2:.2f} s (L {cert.lower_eval.seconds:.2f} s, U {cert.upper_eval.seconds:.2f} s, "
              f"status {cert.status})")
        ok &= line("3. 30 x 30 sequence: product + one strategy (L and U)", t3 - t1, "s", 60.0)
        ok &= line("3. peak memory (ru_maxrss)", rss, "GiB", 4.0)
        if not args.skip_storm:
            from secplan.verify.storm import check_controller

            q0 = big.index.aut_state == d.initial
            t_ours, ev = median_time(lambda: evaluate_controller(big, sigma, states=q0), args.runs)
            checks = [check_controller(big, sigma, seq.formula) for _ in range(max(1, min(args.runs, 3)))]
            t_storm = statistics.median(c.check_seconds for c in checks)
            st = checks[0]
            diff = float(np.nanmax(np.abs(st.values - ev.values)[st.checked]))
            print(f"30 x 30 sequence, always East: Storm MDP {st.storm_states} states (built in "
                  f"{st.build_seconds:.1f} s); ours on {int(np.isfinite(ev.values).sum())} product states; "
                  f"max |ours - Storm| = {diff:.2e}")
            line("   ours (L, same induced part) 30 x 30", t_ours, "s")
            line("   Storm Pmin check 30 x 30", t_storm, "s")
            ok &= line("4. ratio ours / Storm 30 x 30 sequence/always East", t_ours / t_storm, "x", 1.0)
    print("all figures within their limits" if ok else "SOME FIGURES EXCEED THEIR LIMITS")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
