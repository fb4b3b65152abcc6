"""Memory of the product game.

For every size (7 x 9, 30 x 30, 60 x 60, 100 x 100) and task (sequence- and surveillance-style:
the case study's labels scaled to the grid as in benchmarks/solver.py, DRA of
``(phi_ids['paper']) | (phi_task)`` from the own translator, every game state a start) a fresh
process builds the product, and this script prints one line each: product states, the bytes per
product state the product's own arrays hold (``nbytes`` of every array of the Product and its
index), the build time of ``build_product``, and the peak RSS per product state of the child
(``resource.getrusage``: peak RSS of the whole child, game and DRA included, minus the peak RSS of
the child right after its imports).

With ``--python OTHER/.venv/bin/python`` the children run under another interpreter, i.e. another
checkout's installed secplan (the "before" numbers of a change: ``git archive`` the old commit,
make a venv there, ``pip install -e .``); ``--compare OTHER_PYTHON`` prints both side by side.

Measured (2-core shared machine, ``--compare`` against commit a17b2dd, all int64, the complete
(entry, automaton state) edge list in memory): 100 x 100 sequence-style, 6,402,459 states: product
164.4 -> 71.1 B/state, build 7.3 -> 3.2 s, peak RSS 539 -> 88 B/state; 30 x 30 (582,981 states):
164.3 -> 71.1 B/state, peak RSS 574 -> 113 B/state. At 7 x 9 the peak is mostly the interpreter's
own growth (translation, grid compilation), not the product.

Usage::

    python benchmarks/memory.py                          # all sizes, both tasks
    python benchmarks/memory.py --sizes 30 60 --cases sequence
    python benchmarks/memory.py --compare /tmp/base/.venv/bin/python
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time

SIZES = {"7": (7, 9), "30": (30, 30), "60": (60, 60), "100": (100, 100)}


def _maxrss() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # KiB on Linux


def product_nbytes(P) -> int:
    """Bytes of every numpy array the product (and its index) holds, each counted once."""
    import numpy as np

    seen, total = set(), 0
    for obj in (P, P.index):
        for v in vars(obj).values():
            if isinstance(v, np.ndarray) and id(v) not in seen:
                seen.add(id(v))
                base = v if v.base is None else v.base
                total += base.nbytes if isinstance(base, np.ndarray) else v.nbytes
    return total


def child(case: str, size: str) -> dict:
    """Runs in the fresh process: build one product, report its numbers as JSON."""
    import numpy as np
    from secplan.models.casestudies import case_study
    from secplan.models.grid import compile_grid
    from secplan.verify.automata.translate import translate
    from secplan.verify.problem.product import build_product

    base = _maxrss()
    cs = case_study(case)
    dra = translate(f"({cs.phi_ids['paper']}) | ({cs.phi_task})", backend="own")
    shape = SIZES[size]
    gg = compile_grid(cs.world if shape == cs.world.shape else cs.world.scaled(shape))
    game_rss = _maxrss()
    t = time.perf_counter()
    P = build_product(gg.game, dra, initial=np.arange(gg.game.num_states))
    dt = time.perf_counter() - t
    peak = _maxrss()
    return {"case": case, "shape": list(shape), "game_states": gg.game.num_states, "game_entries": gg.game.num_entries,
            "aut": dra.num_states, "states": P.num_states, "entries": P.num_entries, "nbytes": product_nbytes(P),
            "seconds": dt, "base_rss": base, "game_rss": game_rss, "peak_rss": peak}


def run_child(python: str, case: str, size: str) -> dict:
    env = dict(os.environ)
    out = subprocess.run([python, os.path.abspath(__file__), "--child", case, size], capture_output=True,
                         text=True, env=env, check=False, cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    if out.returncode != 0:
        raise RuntimeError(f"child {case} {size} failed:\n{out.stderr}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def fmt(r: dict) -> str:
    n = r["states"]
    return (f"{n:>10d} states {r['entries']:>11d} entries  product {r['nbytes'] / n:7.1f} B/state  "
            f"build {r['seconds']:7.2f} s  peak RSS {(r['peak_rss'] - r['base_rss']) / n:7.1f} B/state "
            f"(build only {(r['peak_rss'] - r['game_rss']) / n:7.1f})")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", nargs="*", default=list(SIZES), choices=list(SIZES))
    ap.add_argument("--cases", nargs="*", default=["sequence", "surveillance"])
    ap.add_argument("--python", default=sys.executable, help="interpreter of the children (another checkout's venv)")
    ap.add_argument("--compare", default=None, help="also run every size under this interpreter ('before')")
    ap.add_argument("--child", nargs=2, metavar=("CASE", "SIZE"), help=argparse.SUPPRESS)
    ap.add_argument("--json-out", default=None)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(child(*args.child)))
        return 0
    results = []
    for case in args.cases:
        for size in args.sizes:
            label = f"{case} {'x'.join(map(str, SIZES[size]))}"
            if args.compare:
                before = run_child(args.compare, case, size)
                print(f"{label:<22} before {fmt(before)}", flush=True)
            after = run_child(args.python, case, size)
            print(f"{label:<22} {'after ' if args.compare else ''}{fmt(after)}", flush=True)
            results.append({"after": after, "before": before if args.compare else None})
    if args.json_out:
        with open(args.json_out, "w") as f:
            json.dump(results, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
