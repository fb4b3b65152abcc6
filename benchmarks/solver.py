"""Benchmark of the exact game solver and the discounted surrogate (issue 5), printing figures.

Figures (limits from the issue):
  1. both case studies with both IDS variants: every product state certified (L = U within
     1e-9), each solve at most 10 s; the value grid of each (automaton in its initial state);
  2. the paper's discounts (0.999, 0.99, 0.9): per cell, the gap between the exact value and the
     certified value L of the surrogate-greedy controller; and how close the surrogate's own
     values get to the exact ones as the discounts rise;
  3. discount annealing: the first discounts at which the surrogate's greedy strategies are
     certified optimal at every product state (or that the schedule ran out);
  4. a 30 x 30 grid with the sequence task (same letters and slip; each labelled cell of the
     7 x 9 case study becomes the block of cells it covers when scaled to 30 x 30, as in
     benchmarks/evaluation.py): solved and certified in at most 300 s, peak memory
     (``resource.getrusage``) at most 8 GB.

Run:  python benchmarks/solver.py [--skip-large] [--skip-anneal] [--cases surveillance sequence]
                                 [--ids paper reference] [--backend own|spot] [--storm]
Times are single wall-clock runs (``time.perf_counter``) on a shared machine.
"""

from __future__ import annotations

import argparse
import resource
import sys
import time

import numpy as np

TOL = 1e-9


def line(name: str, value: float, unit: str, limit: float | None = None) -> bool:
    ok = limit is None or value <= limit
    lim = "" if limit is None else f"  (limit {limit:g} {unit}: {'PASS' if ok else 'FAIL'})"
    print(f"{name:<62} {value:12.6g} {unit}{lim}")
    return ok


def grid_print(title: str, grid, fmt: str = "{:7.4f}") -> None:
    print(f"  {title}")
    for row in grid:
        print("    " + " ".join("    -  " if v is None else fmt.format(v) for v in row))


def problem(case: str, ids: str, backend: str = "own"):
    from secplan.verify.problem.problem import load_problem

    return load_problem(case, ids=ids, backend=backend)


def cell_grid(prob, values):
    from secplan.verify.problem.problem import cell_values

    return cell_values(prob, values)


def scaled_world(world, shape):
    from secplan.models.grid import GridWorld

    R, C = shape
    r0, c0 = world.shape
    labels = {}
    for (r, c), ls in world.labels.items():
        for rr in range(r * R // r0, (r + 1) * R // r0):
            for cc in range(c * C // c0, (c + 1) * C // c0):
                labels[(rr, cc)] = ls
    ir, ic = world.initial
    return GridWorld(shape, labels=labels, slip=world.slip, initial=(ir * R // r0, ic * C // c0))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", nargs="*", default=["surveillance", "sequence"])
    ap.add_argument("--skip-large", action="store_true")
    ap.add_argument("--skip-anneal", action="store_true")
    ap.add_argument("--backend", choices=["own", "spot"], default="own",
                    help="LTL translator for the case studies' DRAs (the surrogate depends on where the DRA puts its marks)")
    ap.add_argument("--ids", nargs="*", default=["paper", "reference"])
    ap.add_argument("--storm", action="store_true",
                    help="cross-check L and U of the optimal strategies with Storm (original LTL formula, induced MDPs)")
    args = ap.parse_args(argv)

    from secplan.verify.evaluation import evaluate_controller
    from secplan.verify.solvers import PAPER_DISCOUNTS, anneal, default_schedule, solve_game, solve_surrogate

    ok = True
    for case in args.cases:
        for ids in args.ids:
            print(f"\n== {case}, IDS {ids}, translator {args.backend} ==")
            prob = problem(case, ids, args.backend)
            P = prob.product
            print(f"  product: {P.num_states} states ({P.game.num_states} game x {P.dra.num_states} automaton), "
                  f"{P.num_entries} entries")
            t = time.perf_counter()
            sol = solve_game(P, tol=TOL)
            dt = time.perf_counter() - t
            ok &= line("1. solve (strategy improvement + certificate)", dt, "s", 10.0)
            ok &= line("   product states not certified (L != U within 1e-9)", float(np.sum(~sol.certified)), "states", 0)
            line("   max |U - L| over all product states", sol.max_gap, "")
            print(f"   status {sol.status}, {sol.iterations} evaluations, {sol.escapes} escape steps")
            n0 = int(P.index.encode(int(P.game.initial[0]), int(P.dra.initial)))
            line("   value at the initial state", float(sol.values[n0]), "")
            grid_print("value from every cell (automaton initial):", cell_grid(prob, sol.values))
            if args.storm:
                from secplan.verify.storm import check_attacker, check_controller

                t = time.perf_counter()
                sc = check_controller(P, sol.controller, prob.objective.text)
                sa = check_attacker(P, sol.attacker, prob.objective.text)
                m = sc.checked & sa.checked
                line("   Storm: max |Pmin(phi) vs optimal controller - L| (automaton initial)",
                     float(np.max(np.abs(sc.values[m] - sol.lower[m]))), "", 1e-8)
                line("   Storm: max |Pmax(phi) vs optimal attacker - U| (automaton initial)",
                     float(np.max(np.abs(sa.values[m] - sol.upper[m]))), "", 1e-8)
                print(f"   ({int(m.sum())} product states checked, {time.perf_counter() - t:.1f} s)")

            # 2. the surrogate at the paper's discounts: its greedy controller, judged exactly
            t = time.perf_counter()
            sur = solve_surrogate(P, *PAPER_DISCOUNTS)
            ts = time.perf_counter() - t
            low = evaluate_controller(P, sur.controller).values
            gaps = cell_grid(prob, sol.values - low)
            line("2. surrogate solve at (0.999, 0.99, 0.9)", ts, "s")
            line("   max over cells: value - L(surrogate-greedy controller)", max(max(v for v in r if v is not None) for r in gaps), "")
            line("   max over all product states: value - L(greedy)", float(np.max(sol.values - low)), "")
            grid_print("per cell: exact value - certified value of the surrogate-greedy controller:", gaps, "{:7.4f}")
            line("   max over cells |surrogate value - exact value| at the paper's discounts",
                 max(abs(a - b) for ra, rb in zip(cell_grid(prob, sur.values), cell_grid(prob, sol.values))
                     for a, b in zip(ra, rb) if a is not None), "")
            warm_c, warm_a = sur.controller, sur.attacker
            for kind in ("linear", "power"):
                wc, wa = warm_c, warm_a
                for disc in default_schedule(4, kind=kind)[1:]:
                    s2 = solve_surrogate(P, *disc, controller=wc, attacker=wa)
                    wc, wa = s2.controller, s2.attacker
                    d = max(abs(a - b) for ra, rb in zip(cell_grid(prob, s2.values), cell_grid(prob, sol.values))
                            for a, b in zip(ra, rb) if a is not None)
                    gaps_txt = ", ".join(f"{1 - g:.0e}" for g in disc)
                    line(f"   {kind}: max over cells |surrogate - exact|, 1-gammas ({gaps_txt})", d, "")

            # 3. annealing
            if not args.skip_anneal:
                t = time.perf_counter()
                res = anneal(P, exact=sol.values, tol=TOL)
                ta = time.perf_counter() - t
                for st in res.steps:
                    print(f"   anneal ({st.gamma:.8g}, {st.gamma_b:.8g}, {st.gamma_c:.8g}): certified "
                          f"{st.certified_fraction:7.2%} of product states, max gap {st.max_gap:.3g}, "
                          f"max regret {st.max_regret:.3g}, {st.seconds:.1f} s")
                where = "none (schedule exhausted)" if res.certified_at is None else str(tuple(round(g, 10) for g in res.certified_at))
                print(f"3. annealing: greedy strategies certified optimal everywhere at: {where} ({ta:.1f} s)")

    if not args.skip_large:
        from secplan.models.casestudies import case_study
        from secplan.models.grid import compile_grid
        from secplan.verify.problem.product import build_product
        from secplan.verify.automata.translate import translate

        print("\n== 30 x 30 sequence task (scaled labels), IDS paper ==")
        cs = case_study("sequence")
        t0 = time.perf_counter()
        dra = translate(f"({cs.phi_ids['paper']}) | ({cs.phi_task})", backend="own")
        gg = compile_grid(scaled_world(cs.world, (30, 30)))
        P = build_product(gg.game, dra, initial=np.arange(gg.game.num_states))
        tb = time.perf_counter() - t0
        print(f"  product: {P.num_states} states ({gg.game.num_states} game x {dra.num_states} automaton), "
              f"{P.num_entries} entries, built in {tb:.1f} s")
        t = time.perf_counter()
        sol = solve_game(P, tol=TOL)
        dt = time.perf_counter() - t
        ok &= line("4. 30 x 30: solve + certificate", dt, "s", 300.0)
        ok &= line("   product states not certified", float(np.sum(~sol.certified)), "states", 0)
        line("   max |U - L|", sol.max_gap, "")
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024**2  # KiB -> GiB on Linux
        ok &= line("   peak memory of this process", peak, "GB", 8.0)
        q0 = int(dra.initial)
        lay = gg.layout
        vals = [[float(sol.values[P.index.encode(int(lay.cell_state[r, c]), q0)]) for c in range(30)] for r in range(30)]
        v = np.array(vals)
        print(f"  value from the cells (automaton initial): min {v.min():.4f}, mean {v.mean():.4f}, max {v.max():.4f}; "
              f"initial cell {gg.world.initial}: {vals[gg.world.initial[0]][gg.world.initial[1]]:.4f}")
    print("\nALL PASS" if ok else "\nSOME FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
