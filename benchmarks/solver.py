"""Benchmark of the exact game solver and the discounted surrogate, printing figures.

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

Scale mode: ``python benchmarks/solver.py --scale [--sizes 7x9 30x30 60x60 100x100]
[--grids sequence surveillance] [--no-storm] [--storm-method auto|interval|lp] [--interval-timeout S]
[--timeout S] [--storm-timeout S] [--memory GB] [--repeat K] [--json PATH]``.
For each grid (the case study's letters, slip and formula ``(phi_ids['paper']) | (phi_task)``, the
world scaled with ``GridWorld.scaled``, every game state a start, as in figure 4) and size, a fresh
subprocess builds the product, solves it (``solve_game``), evaluates the optimal controller
(``evaluate_controller``: on the whole product, and on the part Storm checks: the states with the
automaton initial) and builds the MDP that controller induces (``verify.storm.induced_mdp``);
its peak RSS (``ru_maxrss``) is read after the evaluations, before the induced MDP. A second
fresh subprocess loads that MDP from a .npz, builds the stormpy model and checks ``Pmin`` of the
formula (sound interval iteration, absolute 1e-10; with ``--storm-method auto``, the default, a
check that takes longer than ``--interval-timeout`` is redone with Storm's LP in a fresh process,
as the sequence controllers need, docs/semantics.md §9): Storm's build time, check time and peak
RSS are its own. Printed: product states, build/solve times, certificate status (and method where the
solution names one), peak RSS and bytes per product state, the evaluation times, Storm's times
and memory, Storm check / secplan evaluation, and max |Storm - L| over the checked states
(at most 1e-8). Also the peak RSS of bare processes with the same imports (subtract it), and
where the memory goes: the RSS after loading the compiled kernels (a fixed cost per process), the
product's and the game's numpy arrays, and the peak's bytes per state above that fixed cost.
``--timeout`` applies to each subprocess; a size that times out or runs out of memory (``--memory``:
address-space limit per subprocess) is reported in the table. Medians over ``--repeat`` runs.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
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
    sc = ap.add_argument_group("scale mode (--scale)")
    sc.add_argument("--scale", action="store_true", help="the scaling table instead of the figures (see above)")
    sc.add_argument("--sizes", nargs="+", default=list(SCALE_SIZES), metavar="RxC")
    sc.add_argument("--grids", nargs="+", default=list(SCALE_GRIDS), choices=list(SCALE_GRIDS))
    sc.add_argument("--no-storm", action="store_true", help="skip Storm's check")
    sc.add_argument("--storm-method", choices=["auto", "interval", "lp"], default="auto",
                    help="Storm's min-max method: sound interval iteration (absolute 1e-10), Storm's linear "
                         "program, or auto (default): interval for --interval-timeout s, then LP in a fresh process")
    sc.add_argument("--interval-timeout", type=float, default=60.0, help="auto: seconds for interval iteration (60)")
    sc.add_argument("--storm-timeout", type=float, help="seconds per Storm subprocess (default: --timeout)")
    sc.add_argument("--timeout", type=float, default=1800.0, help="seconds per subprocess (default 1800)")
    sc.add_argument("--memory", type=float, default=16.0, help="address-space limit per subprocess in GB (default 16)")
    sc.add_argument("--repeat", type=int, default=1, help="runs per size; medians are printed")
    sc.add_argument("--json", metavar="PATH", help="write the table as JSON (atomically)")
    tm = ap.add_argument_group("solve times of the case studies (--solve-times)")
    tm.add_argument("--solve-times", action="store_true",
                    help="median solve times of both case studies after loading the kernels, optionally side by "
                         "side with another checkout (--compare-python/--compare-path), runs interleaved")
    tm.add_argument("--rounds", type=int, default=3, help="--solve-times: processes per interpreter (3)")
    tm.add_argument("--compare-python", metavar="PYTHON", help="--solve-times: the other checkout's interpreter")
    tm.add_argument("--compare-path", metavar="DIR", help="--solve-times: PYTHONPATH for the other interpreter")
    ap.add_argument("--times-one", action="store_true", help=argparse.SUPPRESS)  # solve times, in this process
    ap.add_argument("--one", nargs=3, help=argparse.SUPPRESS)  # GRID RxC DIR: one size, in this process
    ap.add_argument("--storm-one", nargs=3, help=argparse.SUPPRESS)  # NPZ OUT METHOD: Storm's check, in this process
    ap.add_argument("--baseline", choices=["secplan", "storm"], help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one:
        _limit_memory(args.memory)
        return scale_one(*args.one)
    if args.storm_one:
        _limit_memory(args.memory)
        return storm_one(*args.storm_one)
    if args.baseline:
        return baseline_one(args.baseline)
    if args.scale:
        return scale_main(args)
    if args.times_one:
        return times_one()
    if args.solve_times:
        return solve_times(args)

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
        gg = compile_grid(cs.world.scaled((30, 30)))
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


# ---------------------------------------------------------------------------------------------
# scale mode

SCALE_SIZES = ("7x9", "30x30", "60x60", "100x100")
SCALE_GRIDS = ("sequence", "surveillance")
STORM_PRECISION = 1e-10
AGREE = 1e-8  # max |Storm - L| allowed


def _arrays_mb(*objs) -> float:
    """MiB of the numpy arrays held directly by these objects' fields (views counted once, at their base)."""
    import dataclasses

    bases = {}
    for obj in objs:
        for f in dataclasses.fields(obj):
            a = getattr(obj, f.name)
            if isinstance(a, np.ndarray):
                while isinstance(a.base, np.ndarray):
                    a = a.base
                bases[id(a)] = a.nbytes
    return sum(bases.values()) / 2**20


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KiB -> MiB on Linux


def _write_json(path: str, data) -> None:
    """Write ``data`` as JSON atomically (a temporary file in the same folder, then os.replace)."""
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix=".json")
    umask = os.umask(0)
    os.umask(umask)
    os.fchmod(fd, 0o666 & ~umask)  # mkstemp makes it 0600; the table is for readers
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(data, f, indent=1, allow_nan=True)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _shape(text: str) -> tuple[int, int]:
    r, c = text.lower().split("x")
    return int(r), int(c)


def times_one(repeats: int = 3) -> int:
    """In this process: load the kernels (a solve of the small case), then time ``repeats`` solves
    of each case study (wall and CPU seconds); prints one JSON line."""
    from secplan.verify.problem.problem import load_problem
    from secplan.verify.solvers import solve_game

    out = {}
    solve_game(load_problem("surveillance").product, tol=TOL)
    for case in ("surveillance", "sequence"):
        P = load_problem(case).product
        runs = []
        for _ in range(repeats):
            w, c = time.perf_counter(), time.process_time()
            sol = solve_game(P, tol=TOL)
            runs.append((time.perf_counter() - w, time.process_time() - c))
        out[case] = {"wall": [r[0] for r in runs], "cpu": [r[1] for r in runs], "status": str(sol.status),
                     "evaluations": int(sol.iterations), "uncertified": int(np.sum(~sol.certified))}
    print(json.dumps(out))
    return 0


def solve_times(args) -> int:
    """Median solve times of both case studies in fresh processes of this checkout and, with
    ``--compare-python``, of another one, the processes interleaved (this, other, this, ...)."""
    me = [sys.executable, os.path.abspath(__file__), "--times-one"]
    who = {"this checkout": (me, None)}
    if args.compare_python:
        env = dict(os.environ, PYTHONPATH=args.compare_path) if args.compare_path else None
        who["other checkout"] = ([args.compare_python, os.path.abspath(__file__), "--times-one"], env)
    got: dict = {k: {} for k in who}
    for _ in range(args.rounds):
        for name, (cmd, env) in who.items():
            p = subprocess.run(cmd, capture_output=True, text=True, env=env, check=True)
            for case, r in json.loads(p.stdout.strip().splitlines()[-1]).items():
                d = got[name].setdefault(case, {"wall": [], "cpu": [], "status": set(), "evaluations": set(),
                                                "uncertified": set()})
                d["wall"] += r["wall"]
                d["cpu"] += r["cpu"]
                for k in ("status", "evaluations", "uncertified"):
                    d[k].add(r[k])
    print(f"solve_game on the case studies (IDS paper), after loading the kernels; medians of {args.rounds} processes "
          "x 3 solves")
    for case in ("surveillance", "sequence"):
        for name in who:
            d = got[name][case]
            print(f"  {case:<13} {name:<15} wall {statistics.median(d['wall']):7.3f} s  cpu "
                  f"{statistics.median(d['cpu']):7.3f} s  status {sorted(d['status'])}, evaluations "
                  f"{sorted(d['evaluations'])}, states not certified {sorted(d['uncertified'])}")
        if len(who) == 2:
            a, b = (statistics.median(got[n][case]["cpu"]) for n in who)
            print(f"  {case:<13} other / this (cpu): {b / a:.2f}")
    return 0


def scale_one(grid: str, size: str, out: str) -> int:
    """One (grid, size) in this process: writes ``out/secplan.json`` after every phase (so that
    a timeout still reports what was reached) and ``out/induced.npz`` for Storm."""
    from secplan.models.casestudies import case_study
    from secplan.models.game import Owner
    from secplan.models.grid import compile_grid
    from secplan.verify.automata.translate import translate
    from secplan.verify.evaluation import evaluate_controller
    from secplan.verify.problem.product import build_product
    from secplan.verify.solvers import solve_game
    from secplan.verify.storm import induced_mdp

    res: dict = {"grid": grid, "size": size, "phase": "load"}
    path = os.path.join(out, "secplan.json")
    _write_json(path, res)
    # load the compiled (numba) kernels once, as any process that solves does: a fixed cost per
    # process, reported as load_s and kept out of the solve and evaluation times
    from secplan.verify.problem.problem import load_problem

    t0 = time.perf_counter()
    small = load_problem("surveillance").product
    warm = solve_game(small, tol=TOL)
    evaluate_controller(small, warm.controller)
    evaluate_controller(small, warm.controller, states=small.index.aut_state == small.dra.initial)
    del small, warm
    res.update(load_s=time.perf_counter() - t0, rss_after_load_mb=_rss_mb(), phase="build")
    _write_json(path, res)
    cs = case_study(grid)
    formula = f"({cs.phi_ids['paper']}) | ({cs.phi_task})"
    t0 = time.perf_counter()
    dra = translate(formula, backend="own")
    gg = compile_grid(cs.world.scaled(_shape(size)))
    P = build_product(gg.game, dra, initial=np.arange(gg.game.num_states))
    res.update(build_s=time.perf_counter() - t0, product_states=int(P.num_states), product_entries=int(P.num_entries),
               game_states=int(gg.game.num_states), automaton_states=int(dra.num_states), formula=formula,
               phase="solve", rss_after_build_mb=_rss_mb(), product_arrays_mb=_arrays_mb(P, P.index),
               game_arrays_mb=_arrays_mb(gg.game))
    _write_json(path, res)
    t0 = time.perf_counter()
    sol = solve_game(P, tol=TOL)
    res.update(solve_s=time.perf_counter() - t0, status=str(sol.status), rss_after_solve_mb=_rss_mb(),
               bytes_per_state_solve=_rss_mb() * 2**20 / P.num_states,
               certificate_method=getattr(sol, "certificate_method", None),
               certified_states=int(np.sum(sol.certified)), max_gap=float(sol.max_gap),
               iterations=int(sol.iterations), phase="evaluate")
    n0 = int(P.index.encode(int(gg.game.initial[0]), int(dra.initial)))
    res["value_initial"] = float(sol.values[n0])
    _write_json(path, res)
    t0 = time.perf_counter()
    ev = evaluate_controller(P, sol.controller)
    res["eval_s"] = time.perf_counter() - t0
    diff = np.subtract(ev.values, sol.lower)
    np.abs(diff, out=diff)  # in place: the check's own temporaries are one array, not two
    res["eval_max_diff_L"] = float(diff.max())
    del diff
    del ev  # one evaluation held at a time (with the solution), as a caller that checks one strategy
    q0 = P.index.aut_state == dra.initial
    t0 = time.perf_counter()
    evaluate_controller(P, sol.controller, states=q0)
    res["eval_q0_s"] = time.perf_counter() - t0
    res["peak_rss_mb"] = _rss_mb()
    res["bytes_per_state"] = res["peak_rss_mb"] * 2**20 / P.num_states
    res["phase"] = "induce"
    _write_json(path, res)
    t0 = time.perf_counter()
    mdp = induced_mdp(P, sol.controller, Owner.CONTROLLER)
    res.update(induce_s=time.perf_counter() - t0, storm_states=int(mdp.num_states), storm_choices=int(mdp.num_choices),
               storm_transitions=int(mdp.num_entries), checked_states=int(np.sum(mdp.pre_state >= 0)))
    pre = np.flatnonzero(mdp.pre_state >= 0)
    arrays = {f: getattr(mdp, f) for f in ("row_start", "entry_start", "successor", "probability", "node_state",
                                           "node_letter", "pre_state")}
    arrays.update({f"label:{k}": v for k, v in mdp.labels.items()})
    np.savez(os.path.join(out, "induced.npz"), lower=sol.lower[pre], pre=pre, formula=np.array(formula), **arrays)
    res["rss_at_end_mb"] = _rss_mb()
    res["phase"] = "done"
    _write_json(path, res)
    return 0


def storm_one(npz: str, out: str, method: str = "interval") -> int:
    """Storm's check of the induced MDP saved in ``npz``, in this process; writes ``out``."""
    import stormpy  # imported here: its import belongs to the baseline, not to the build time
    from secplan.models.game import Owner
    from secplan.verify.storm import InducedMDP, check_induced

    res: dict = {"phase": "load", "stormpy": stormpy.__version__, "method": method}
    _write_json(out, res)
    t0 = time.perf_counter()
    with np.load(npz) as z:
        data = {k: z[k] for k in z.files}
    labels = {k[len("label:"):]: v for k, v in data.items() if k.startswith("label:")}
    mdp = InducedMDP(data["row_start"], data["entry_start"], data["successor"], data["probability"],
                     data["node_state"], data["node_letter"], data["pre_state"], labels)
    res.update(load_s=time.perf_counter() - t0, phase="check")
    _write_json(out, res)
    vec, text, t_build, t_check = check_induced(mdp, str(data["formula"]), Owner.CONTROLLER, STORM_PRECISION, method)
    pre = data["pre"]
    diff = np.abs(vec[mdp.pre_state[pre]] - data["lower"])
    res.update(property=text, build_s=t_build, check_s=t_check, peak_rss_mb=_rss_mb(),
               max_diff_L=float(np.max(diff)) if diff.size else 0.0, phase="done")
    _write_json(out, res)
    return 0


def baseline_one(kind: str) -> int:
    """The peak RSS of a bare process with the imports of a scale subprocess."""
    import importlib

    names = ["scipy.sparse", "secplan.verify.evaluation", "secplan.verify.solvers", "secplan.verify.storm"]
    for name in names + (["stormpy"] if kind == "storm" else []):
        importlib.import_module(name)
    print(json.dumps({"kind": kind, "peak_rss_mb": _rss_mb()}))
    return 0


def _limit_memory(gb: float) -> None:
    """An address-space limit on this process (a subprocess of scale mode), so that a size that
    needs too much memory fails with MemoryError instead of crowding the machine."""
    if gb > 0:
        lim = int(gb * 2**30)
        resource.setrlimit(resource.RLIMIT_AS, (lim, lim))


def _run_child(args: list[str], timeout: float, memory: float) -> tuple[str, float, str]:
    """Run this script with ``args`` in a fresh process: (outcome, seconds, stderr tail);
    outcome "ok", "timeout", "out of memory" or "failed (...)"."""
    cmd = [sys.executable, os.path.abspath(__file__), *args, "--memory", str(memory)]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        _, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, 9)
        proc.communicate()
        return "timeout", time.perf_counter() - t0, ""
    dt = time.perf_counter() - t0
    if proc.returncode == 0:
        return "ok", dt, ""
    tail = err.strip().splitlines()[-1] if err.strip() else ""
    oom = proc.returncode == -9 or "MemoryError" in err or "bad_alloc" in err or "Cannot allocate" in err
    return ("out of memory" if oom else f"failed (rc {proc.returncode})"), dt, tail


def _read(path: str) -> dict:
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return {}


def scale_size(grid: str, size: str, args) -> dict:
    """One run of one (grid, size): the secplan subprocess, then (unless --no-storm) Storm's."""
    with tempfile.TemporaryDirectory(prefix="secplan-scale-") as tmp:
        outcome, dt, tail = _run_child(["--one", grid, size, tmp], args.timeout, args.memory)
        row = _read(os.path.join(tmp, "secplan.json"))
        row.update(grid=grid, size=size, outcome=outcome, wall_s=dt)
        if outcome != "ok":
            row["error"] = tail
            row["failed_phase"] = row.get("phase")
            return row
        if args.no_storm:
            return row
        budget = args.storm_timeout if args.storm_timeout is not None else args.timeout
        tries = {"auto": ["interval", "lp"], "interval": ["interval"], "lp": ["lp"]}[args.storm_method]
        attempts = []
        for i, method in enumerate(tries):
            sout = os.path.join(tmp, f"storm-{method}.json")
            limit = min(args.interval_timeout, budget) if i + 1 < len(tries) else budget
            s_outcome, s_dt, s_tail = _run_child(["--storm-one", os.path.join(tmp, "induced.npz"), sout, method],
                                                 limit, args.memory)
            st = {**_read(sout), "method": method, "outcome": s_outcome, "wall_s": s_dt, "limit_s": limit,
                  **({"error": s_tail} if s_tail else {})}
            attempts.append(st)
            if s_outcome == "ok":
                break
        row["storm"] = {**attempts[-1], "attempts": [f"{a['method']}: {a['outcome']} ({a['wall_s']:.0f} s)"
                                                     for a in attempts]}
        return row


_NUMERIC = ("load_s", "build_s", "solve_s", "eval_s", "eval_q0_s", "induce_s", "rss_after_solve_mb",
            "bytes_per_state_solve", "peak_rss_mb", "bytes_per_state", "wall_s", "rss_after_load_mb",
            "rss_after_build_mb")

_CLOSED_SHORT = {"levels without internal entries (one Bellman backup)": "backup",
                 "levels certified when strategy improvement stopped": "direct",
                 "levels that needed the escape step": "escape",
                 "levels that needed the attacker's improvement": "attacker",
                 "levels that needed an improvement threshold below the tolerance": "threshold"}


def _short_method(text: str | None) -> str | None:
    """The per-level counts of ``GameSolution.certificate_method``, abbreviated for the table."""
    if not text or "per level: " not in text:
        return text
    out = text.split("per level: ", 1)[1]
    for long, short in _CLOSED_SHORT.items():
        out = out.replace(long, short)
    return out
_STORM_NUMERIC = ("load_s", "build_s", "check_s", "peak_rss_mb", "wall_s")


def _median_rows(rows: list[dict]) -> dict:
    """The first run's row with the medians of the timed fields over the runs that finished."""
    out = dict(rows[0])
    ok = [r for r in rows if r.get("outcome") == "ok"]
    out["runs"] = len(rows)
    out["runs_ok"] = len(ok)
    if ok and len(rows) > 1:
        out["outcome"] = "ok" if len(ok) == len(rows) else f"ok in {len(ok)} of {len(rows)}"
        for k in _NUMERIC:
            vals = [r[k] for r in ok if r.get(k) is not None]
            if vals:
                out[k] = statistics.median(vals)
        st_ok = [r["storm"] for r in ok if r.get("storm", {}).get("outcome") == "ok"]
        if st_ok:
            out["storm"] = dict(st_ok[0])
            for k in _STORM_NUMERIC:
                vals = [s[k] for s in st_ok if s.get(k) is not None]
                if vals:
                    out["storm"][k] = statistics.median(vals)
            out["storm"]["max_diff_L"] = max(s.get("max_diff_L", 0.0) for s in st_ok)
    st = out.get("storm")
    if st and st.get("outcome") == "ok" and out.get("eval_q0_s"):
        st["check_over_eval"] = st["check_s"] / out["eval_q0_s"]
        st["build_check_over_eval"] = (st["build_s"] + st["check_s"]) / out["eval_q0_s"]
    return out


def _fmt(v, spec: str = ".3g") -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return format(v, spec)
    return str(v)


def _print_table(header: list[str], rows: list[list[str]]) -> None:
    w = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(header)]
    print("  ".join(h.rjust(w[i]) for i, h in enumerate(header)))
    for r in rows:
        print("  ".join(c.rjust(w[i]) for i, c in enumerate(r)))


def _baselines(args) -> dict:
    out = {}
    for kind in ("secplan",) + (() if args.no_storm else ("storm",)):
        try:
            p = subprocess.run([sys.executable, os.path.abspath(__file__), "--baseline", kind],
                               capture_output=True, text=True, timeout=300, check=False)
            out[kind] = json.loads(p.stdout.strip().splitlines()[-1])["peak_rss_mb"]
        except Exception as exc:  # noqa: BLE001 - a baseline that fails is reported, not fatal
            out[kind] = None
            print(f"  baseline {kind} failed: {exc}")
    return out


def scale_main(args) -> int:
    import platform

    sizes = list(dict.fromkeys(args.sizes))
    for s in sizes:
        _shape(s)  # fail early on a malformed size
    meta = {
        "command": "python benchmarks/solver.py " + " ".join(sys.argv[1:]),
        "python": sys.version.split()[0], "numpy": np.__version__, "platform": platform.platform(),
        "cpus": os.cpu_count(), "timeout_s": args.timeout, "memory_gb": args.memory, "repeat": args.repeat,
        "storm_precision": STORM_PRECISION, "agree": AGREE,
    }
    print(f"== scale: grids {', '.join(args.grids)}; sizes {', '.join(sizes)}; {args.repeat} run(s) each, "
          f"timeout {args.timeout:g} s and address space {args.memory:g} GB per subprocess ==")
    base = _baselines(args)
    meta["baseline_rss_mb"] = base
    print("baseline peak RSS of a bare process with the same imports: "
          + ", ".join(f"{k} {_fmt(v, '.0f')} MB" for k, v in base.items()) + " (subtract it)")
    table: list[dict] = []
    for grid in args.grids:
        for size in sizes:
            runs = [scale_size(grid, size, args) for _ in range(max(1, args.repeat))]
            row = _median_rows(runs)
            table.append(row)
            st = row.get("storm") or {}
            print(f"  {grid} {size}: {row['outcome']}"
                  + (f" ({row.get('failed_phase')}: {row.get('error') or ''})" if row["outcome"] != "ok" else "")
                  + f", {_fmt(row.get('product_states'))} product states, solve {_fmt(row.get('solve_s'))} s"
                  + (f"; Storm {st.get('outcome')}, check {_fmt(st.get('check_s'))} s" if st else ""), flush=True)
            if args.json:
                _write_json(args.json, {"meta": meta, "rows": table})
    ok = True
    print("\nsecplan (one fresh process per size; times in s, medians of runs; load = loading the compiled kernels "
          "once per process, kept out of the other times; RSS = ru_maxrss after the solve, and after the two "
          "evaluations too; B/state = that RSS over the product states)")
    methods = {r.get("certificate_method", "").split(" per level: ")[0] for r in table if r.get("certificate_method")}
    for m in sorted(methods):
        print(f"  certificate: {m} per level (counts in 'levels closed')")
    rows = []
    for r in table:
        status = r.get("status", "-") if r["outcome"] == "ok" else f"{r['outcome']} in {r.get('failed_phase')}"
        ok &= r["outcome"] == "ok" and r.get("status") == "certified"
        rows.append([r["grid"], r["size"], _fmt(r.get("product_states")), _fmt(r.get("load_s")), _fmt(r.get("build_s")),
                     _fmt(r.get("solve_s")), status, _fmt(_short_method(r.get("certificate_method"))),
                     _fmt(r.get("max_gap"), ".1e"), _fmt(r.get("rss_after_solve_mb"), ".0f"),
                     _fmt(r.get("bytes_per_state_solve"), ".0f"), _fmt(r.get("peak_rss_mb"), ".0f"),
                     _fmt(r.get("bytes_per_state"), ".0f"), _fmt(r.get("eval_s")), _fmt(r.get("eval_q0_s")),
                     _fmt(r.get("induce_s"))])
    _print_table(["grid", "size", "product states", "load", "build", "solve", "status", "levels closed", "max gap",
                  "RSS solve MB", "B/state solve", "RSS +evals MB", "B/state +evals", "eval", "eval q0", "induce"], rows)
    print("\nwhere the memory goes (MB = MiB; load = RSS after importing and loading the compiled kernels, a "
          "fixed cost of the process; product, game = their numpy arrays; peak = 'RSS +evals' above; "
          "B/state above load = (peak - load) over the product states)")
    rows = []
    for r in table:
        n, peak, load = r.get("product_states"), r.get("peak_rss_mb"), r.get("rss_after_load_mb")
        above = (peak - load) * 2**20 / n if n and peak is not None and load is not None else None
        rows.append([r["grid"], r["size"], _fmt(load, ".0f"), _fmt(r.get("rss_after_build_mb"), ".0f"),
                     _fmt(r.get("product_arrays_mb"), ".0f"), _fmt(r.get("game_arrays_mb"), ".0f"), _fmt(peak, ".0f"),
                     _fmt(r.get("bytes_per_state"), ".0f"), _fmt(above, ".0f")])
    _print_table(["grid", "size", "load MB", "RSS build MB", "product MB", "game MB", "peak MB", "B/state",
                  "B/state above load"], rows)
    if not args.no_storm:
        print("\nStorm on the MDP the optimal controller induces (own process; Pmin; interval: sound interval "
              f"iteration abs {STORM_PRECISION:g}, lp: Storm's LP, no error bound); ratios against 'eval q0' "
              "(secplan's evaluate_controller on the same part)")
        rows, errors = [], []
        for r in table:
            st = r.get("storm") or {}
            if not st:
                rows.append([r["grid"], r["size"]] + ["-"] * 9)
                continue
            good = st.get("outcome") == "ok" and st.get("max_diff_L", 1.0) <= AGREE
            ok &= good
            tried = "; ".join(a for a in st.get("attempts", []) if ": ok" not in a)
            if st.get("error"):
                errors.append(f"  {r['grid']} {r['size']}, Storm {st.get('method')}: {st['error']}")
            rows.append([r["grid"], r["size"], _fmt(r.get("storm_states")), _fmt(r.get("storm_transitions")),
                         (st.get("method", "-") + (f" (after {tried})" if tried else "")) if st.get("outcome") == "ok"
                         else tried,
                         _fmt(st.get("build_s")), _fmt(st.get("check_s")), _fmt(st.get("peak_rss_mb"), ".0f"),
                         _fmt(st.get("check_over_eval"), ".2f"), _fmt(st.get("build_check_over_eval"), ".2f"),
                         _fmt(st.get("max_diff_L"), ".1e") + ("" if good or st.get("outcome") != "ok" else " FAIL")])
        _print_table(["grid", "size", "Storm states", "transitions", "method, outcome", "build", "check", "peak RSS MB",
                      "check/eval", "(build+check)/eval", "max|Storm-L|"], rows)
        for e in errors:
            print(e)
    if args.json:
        _write_json(args.json, {"meta": meta, "rows": table})
        print(f"\nJSON: {args.json}")
    print("\nALL SIZES CERTIFIED" + ("" if args.no_storm else ", STORM AGREES") if ok else "\nSOME SIZES FAILED OR DIFFER")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
