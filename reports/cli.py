"""The ``secplan`` command line (DESIGN §9).

Each subcommand lives in ``reports/commands/<name>.py`` as ``run(args) -> int``. Exit codes:
0 success, 2 bad input (a message on stderr), 1 a failure or a bug (its traceback on stderr),
130 interrupted; :func:`main` says which exceptions are which.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import traceback
from collections.abc import Sequence

from secplan import __version__
from secplan.errors import InputError, MissingDependency, SecplanError

__all__ = ["main", "build_parser"]

MODEL_HELP = (
    "a case-study name (surveillance, sequence), a grid spec file (.toml) "
    "or a PRISM-games file (.prism, .smg)"
)


def _add_model(p: argparse.ArgumentParser, ids: bool = True) -> None:
    p.add_argument("model", metavar="MODEL", help=MODEL_HELP)
    if ids:
        p.add_argument("--ids", choices=["paper", "reference"], default="paper",
                       help="which phi_ids variant of a case study (default: paper)")
    p.add_argument("--controller", metavar="PLAYER", default=None,
                   help="PRISM-games models: the player that is the controller (default: the first declared)")


def _add_max_states(p: argparse.ArgumentParser) -> None:
    p.add_argument("--max-states", type=int, metavar="N", default=None,
                   help="refuse before building a product that may have more than N states "
                        "(game states x automaton states; default 10,000,000, about 7 GB)")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="secplan", description="Security-aware planning against stealthy actuation attacks.")
    parser.add_argument("--version", action="version", version=f"secplan {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("show", help="summarise a model; for grids, draw its cells and labels")
    _add_model(p)
    p.add_argument("--out", metavar="PNG", default=None, help="where to write the grid picture (default: MODEL.png here)")

    p = sub.add_parser("translate", help="translate an LTL formula to a deterministic Rabin automaton")
    p.add_argument("formula", metavar="FORMULA", help="an LTL formula in Spot's syntax, e.g. 'GF b & FG d'")
    p.add_argument("--backend", choices=["own", "spot"], default="own",
                   help="secplan's own translator (default) or Spot (optional, PyPI spottl)")
    p.add_argument("--format", choices=["hoa", "json"], default="hoa", help="HOA v1 text (default) or one JSON object")

    p = sub.add_parser("solve", help="solve the product game exactly")
    _add_model(p)
    g = p.add_mutually_exclusive_group()
    g.add_argument("--formula", metavar="LTL", default=None, help="objective of the controller (default: the model's phi_win)")
    g.add_argument("--automaton", metavar="FILE.hoa", default=None, help="a deterministic automaton in HOA v1 instead of a formula")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    _add_max_states(p)

    p = sub.add_parser("learn", help="learn controller and attacker strategies with minimax-Q")
    _add_model(p)
    p.add_argument("--formula", metavar="LTL", default=None,
                   help="objective of the controller (default: the model's phi_win)")
    p.add_argument("--preset", choices=["certified", "paper"], default="certified",
                   help="certified (default): the recipe certified near-optimal by benchmarks/learner.py "
                        "--quality; paper: the paper's recipe (the model's hyperparameters). Every option "
                        "below overrides one field of it")
    p.add_argument("--episodes", type=int, default=None, help="episodes (paper: 2^19, certified: 2^15)")
    p.add_argument("--steps", type=int, default=None, help="steps per episode (both presets: 2^10)")
    p.add_argument("--seed", type=int, default=None,
                   help="the run's SeedSequence seed, 0 to 2^63-1 (default 0; resume: the stored one)")
    p.add_argument("--resume", action="store_true", help="continue from the checkpoint in --out")
    p.add_argument("--checkpoints", type=int, default=8, help="number of checkpoints (learning-curve points)")
    bo = argparse.BooleanOptionalAction
    p.add_argument("--skip-attacker", action=bo, default=None,
                   help="skip the attacker's turn where every attack completes the IDS (the paper's option)")
    p.add_argument("--discounts", metavar="G,GB,GC", default=None,
                   help="final gamma, gamma_B, gamma_C (paper: the model's 0.999,0.99,0.9; certified: 0.999998,0.99,0.9)")
    p.add_argument("--anneal-from", metavar="G,GB,GC", default=None,
                   help="discount annealing: start from these discounts (certified: 0.999,0.99,0.9)")
    p.add_argument("--anneal", choices=["linear", "geometric"], default=None,
                   help="linear: each discount moves linearly (paper, Bozkurt et al. 2020); geometric: "
                        "log(1 - gamma) moves linearly (certified; Even-Dar and Mansour 2003)")
    p.add_argument("--anneal-episodes", type=int, default=None,
                   help="episodes of discount annealing (0: all; paper preset: half the episodes)")
    p.add_argument("--alpha-start", type=float, default=None, help="initial learning rate (0.5)")
    p.add_argument("--alpha-end", type=float, default=None, help="final learning rate (paper 0.05, certified 0.005)")
    p.add_argument("--alpha-decay", type=float, default=None, help="learning-rate decay per episode (paper 2^-15)")
    p.add_argument("--alpha-floor-at", type=float, default=None, metavar="FRACTION",
                   help="alpha reaches --alpha-end after this fraction of the episodes (replaces --alpha-decay; certified 0.75)")
    p.add_argument("--epsilon-start", type=float, default=None, help="initial exploration rate (0.5)")
    p.add_argument("--epsilon-end", type=float, default=None, help="final exploration rate (0.05)")
    p.add_argument("--epsilon-decay", type=float, default=None, help="exploration decay per episode (paper 2^-15)")
    p.add_argument("--epsilon-floor-at", type=float, default=None, metavar="FRACTION",
                   help="epsilon reaches --epsilon-end after this fraction of the episodes (certified 0.45)")
    p.add_argument("--prune-marks", action=bo, default=None,
                   help="drop acceptance marks that cannot matter (transient edges; C where B cannot recur)")
    p.add_argument("--counterfactual", action=bo, default=None,
                   help="replay every sample from every automaton state (certified; Toro Icarte et al. 2022)")
    p.add_argument("--snapshots", metavar="X,Y", default=None,
                   help="keep the table when the annealed 1 - gamma reaches these values (certified: 1e-5; 'none')")
    p.add_argument("--extract", choices=["greedy", "snapshot", "lex", "progress"], default=None,
                   help="the controller written to --out: greedy, snapshot (greedy of the first snapshot), lex "
                        "(near-ties broken by the snapshot, --lex-tau) or progress (loop-safe, certified's)")
    p.add_argument("--lex-tau", type=float, default=None, help="near-tie width of --extract lex (0.005)")
    p.add_argument("--average-from", type=float, default=None, metavar="FRACTION",
                   help="extract from the running average of the table over the episodes after this fraction "
                        "(Polyak-Ruppert averaging; certified 0.75)")
    p.add_argument("--average-every", type=int, default=None, help="episodes between updates of the average (32)")
    p.add_argument("--no-average", action="store_true", help="extract from the final table (no averaging)")
    p.add_argument("--out", metavar="DIR", required=True,
                   help="the run folder (strategy, checkpoint, learning curve); refused if it holds another run")
    p.add_argument("--force", action="store_true",
                   help="replace the learning run already in --out (its files are removed first)")
    _add_max_states(p)

    p = sub.add_parser("evaluate", help="certified worst-case value of a controller strategy or policy")
    _add_model(p)
    p.add_argument("--formula", metavar="LTL", default=None,
                   help="objective the strategy was learned for (default: the model's phi_win)")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--strategy", metavar="DIR", default=None,
                   help="a strategy directory (strategy.npz + manifest.json), e.g. the --out of secplan learn")
    g.add_argument("--policy", metavar="MODULE:CALLABLE", default=None,
                   help="a Python callable from an observation to an action or a probability vector "
                        "(MODULE is an importable module or a path to a .py file)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    _add_max_states(p)

    p = sub.add_parser("reproduce", help="the paper's case study end to end: solve, learn, evaluate, report")
    p.add_argument("case", metavar="CASE", help="surveillance, sequence, or any MODEL that solve accepts")
    p.add_argument("--ids", choices=["paper", "reference"], default="paper",
                   help="which phi_ids variant of a case study (default: paper)")
    p.add_argument("--formula", metavar="LTL", default=None,
                   help="objective of the controller (default: the model's phi_win)")
    p.add_argument("--controller", metavar="PLAYER", default=None,
                   help="PRISM-games models: the player that is the controller (default: the first declared)")
    p.add_argument("--budget", choices=["quick", "paper"], default="quick",
                   help="learning budget: quick (default, minutes) or the paper's 2^19 episodes x 2^10 steps")
    p.add_argument("--seeds", type=int, default=None, help="learning seeds (default: by budget)")
    p.add_argument("--backend", choices=["own", "spot"], default="own", help="LTL translator for phi_win (default: own)")
    p.add_argument("--out", metavar="DIR", required=True,
                   help="the report folder; refused if it holds another report")
    p.add_argument("--force", action="store_true",
                   help="replace the report already in --out (its files are removed first)")
    _add_max_states(p)

    p = sub.add_parser("sweep", help="a study of many learning runs (models, presets, options, seeds) on Dask")
    p.add_argument("spec", metavar="SPEC.toml", help="the sweep spec (schema: reports/studies/spec.py)")
    p.add_argument("--out", metavar="DIR", required=True, help="results.csv, the report, one run directory per task")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes of the local cluster (default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="an existing Dask scheduler (tcp://HOST:PORT) instead of a local cluster")

    p = sub.add_parser("ids-analysis", help="false-alarm rate of a window IDS without attacker")
    p.add_argument("--window", type=int, required=True, metavar="W", help="window length in steps")
    p.add_argument("--max-anomalies", type=int, required=True, metavar="K",
                   help="alarm when more than K anomalies fall in a window of W steps")
    p.add_argument("--p", type=float, required=True, metavar="P", help="anomaly probability per step")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one subcommand; the exit code is 0, 2 for bad input, 1 for a failure, 130 if interrupted.

    Bad input is an :class:`~secplan.errors.InputError` (a user's model, formula, file, option),
    an :class:`OSError` (a missing or unreadable file) or a missing optional dependency
    (:class:`~secplan.errors.MissingDependency`): its message, no traceback. Anything else is a
    failure with its traceback on stderr: a :class:`~secplan.errors.SecplanError` reported on
    purpose (a result that did not converge), or a bug (a plain ``ValueError`` from numpy
    included). ``--debug`` or ``SECPLAN_DEBUG=1`` prints the traceback in every case.
    """
    parser = build_parser()
    parser.add_argument("--debug", action="store_true",
                        help="print the traceback of every error, bad input included (or set SECPLAN_DEBUG=1)")
    args = parser.parse_args(argv)
    debug = args.debug or os.environ.get("SECPLAN_DEBUG", "") not in ("", "0")
    name = args.command.replace("-", "_")
    try:
        module = importlib.import_module(f"secplan.reports.commands.{name}")
        return int(module.run(args) or 0)
    except (InputError, MissingDependency, OSError) as exc:
        if debug:
            traceback.print_exc()
        print(f"secplan {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"secplan {args.command}: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:
        traceback.print_exc()
        what = "failed" if isinstance(exc, SecplanError) else "internal error (a bug)"
        print(f"secplan {args.command}: {what}: {type(exc).__name__}: {exc} (the traceback is above)", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
