"""``secplan learn MODEL [--preset paper|certified] [options] --out DIR``: minimax-Q on the
model's product (docs/semantics.md §8, docs/formats.md §2).

Runs :func:`secplan.learning.run.learn` with a preset (``MinimaxQConfig.preset``): ``certified`` (the
default) is the recipe that the quality benchmark certifies near-optimal, ``paper`` the paper's
recipe with the model's hyperparameters, exactly as before presets existed. Every option below
overrides one field of the preset; the run's manifests record the fully resolved configuration
(``MinimaxQConfig.resolved``). Writes DIR: ``strategy.npz`` + ``manifest.json`` (the extracted
controller, what ``secplan evaluate --strategy DIR`` reads), ``greedy/`` (the plain greedy
strategies, also readable by ``evaluate``), ``snapshots.npz``, ``checkpoint.npz`` +
``checkpoint.json`` (``--resume`` continues from them with the stored configuration, the
options given again applied on top), and the learning curve ``curve.npz`` + ``curve.json``. A
tqdm progress bar (episodes, steps per second) goes to stderr; a summary to stdout. ``--resume``
takes the checkpoint's seed unless one is given (a different seed or configuration is refused:
exit code 2, naming each option that differs with both values). An automaton with several Rabin pairs is learned with the pair index in the state
(a lower bound).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from tqdm import tqdm

from secplan.errors import InputError
from secplan.verify.problem.problem import initial_product_state

from secplan.learning.config import (
    DEFAULT_PRESET,
    INT64_MAX,
    OPTIONS,
    PRESETS,
    MinimaxQConfig,
    Option,
    option_changes,
    resolve_config,
)
from secplan.learning.run import learn
from secplan.reports.commands._common import (
    NORMAL,
    VERBOSE,
    add_backend,
    add_max_states,
    add_model,
    add_objective,
    add_output,
    print_json,
    problem_from_args,
    verbosity,
)
from secplan.reports.outputs import LEARN_RUN_FILES, prepare_output_dir
from secplan.reports.progress import phase

__all__ = ["add_arguments", "run", "config_from_args"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``secplan learn``: the model's, the run's, and one per learning option
    (``secplan.learning.config.OPTIONS``)."""
    add_model(p)
    add_objective(p, "objective of the controller (default: the model's phi_win)")
    p.add_argument("--preset", choices=tuple(PRESETS), default=DEFAULT_PRESET,
                   help="certified (default): the recipe certified near-optimal by benchmarks/learner.py "
                        "--quality; paper: the paper's recipe (the model's hyperparameters). Every option "
                        "below overrides one field of it")
    p.add_argument("--seed", type=int, default=None,
                   help="the run's SeedSequence seed, 0 to 2^63-1 (default 0; resume: the stored one)")
    p.add_argument("--resume", action="store_true", help="continue from the checkpoint in --out")
    p.add_argument("--checkpoints", type=int, default=8,
                   help="number of checkpoints (learning-curve points; default %(default)s)")
    for option in OPTIONS:
        _add_option(p, option)
    p.add_argument("--no-average", action="store_true", help="the same as --average-from none")
    p.add_argument("--out", metavar="DIR", required=True,
                   help="the run folder (strategy, checkpoint, learning curve); refused if it holds another run")
    p.add_argument("--force", action="store_true",
                   help="replace the learning run already in --out (its files are removed first)")
    add_max_states(p)
    add_backend(p)
    add_output(p)


def _add_option(p: argparse.ArgumentParser, option: Option) -> None:
    """The flag of one learning option; its default None keeps the preset's value."""
    none = f"; none: {option.none}" if option.none else ""
    kw: dict[str, Any] = {"default": None, "help": f"{option.help} [default: {option.defaults()}{none}]".replace("%", "%%")}
    if option.metavar is not None:
        kw["metavar"] = option.metavar
    if option.kind == "int":
        kw["type"] = int
    elif option.kind == "float":
        kw["type"] = _float_or_none if option.none else float
    elif option.kind == "bool":
        kw["action"] = argparse.BooleanOptionalAction
    elif option.kind == "choice":
        kw["choices"] = option.choices
    p.add_argument(option.flag, **kw)


def _float_or_none(text: str) -> float | str:
    return "none" if text.strip() == "none" else float(text)


_float_or_none.__name__ = "float"  # argparse's message: "invalid float value"


def _int_option(value: int | None, flag: str, low: int) -> None:
    """An integer option within [low, 2^63 - 1] (the kernel counts in int64)."""
    if value is not None and not low <= value <= INT64_MAX:
        raise InputError(f"{flag} {_shown(value)}: must be an integer from {low} to 2^63-1")


def _shown(given: Any) -> str:
    """An option's value in an error message (long ones cut)."""
    if isinstance(given, str):
        return repr(given[:40])
    if isinstance(given, int) and abs(given) >= 10**30:
        return f"{str(given)[:12]}..."
    return str(given)


def _stored_run(out: Path) -> tuple[dict, MinimaxQConfig]:
    """The manifest of the checkpoint in ``out`` and its configuration (``--resume``)."""
    mpath = out / "checkpoint.json"
    if not mpath.is_file():
        raise InputError(f"--resume: {mpath} does not exist (nothing to resume)")
    try:
        stored = json.loads(mpath.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"--resume: {mpath} is not a secplan checkpoint (not JSON: {exc})") from None
    try:
        old = MinimaxQConfig.from_dict(stored["config"])
        int(stored["episode"]), int(stored.get("seed", 0))
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise InputError(f"--resume: {mpath} is not a secplan checkpoint (truncated or corrupted: "
                         f"{type(exc).__name__} {exc})") from None
    return stored, old


def _option_values(args: argparse.Namespace) -> dict[str, Any]:
    """The learning options given on the command line: option name -> checked value
    (``Option.check``); an error names the flag."""
    values: dict[str, Any] = {}
    for option in OPTIONS:
        given = getattr(args, option.name)
        if given is None:
            continue
        try:
            values[option.name] = option.check(_from_text(option, given))
        except ValueError as exc:
            raise InputError(f"{option.flag} {_shown(given)}: {exc}") from None
    if args.no_average:
        values["average_from"] = None
    return values


def _from_text(option: Option, given: Any) -> Any:
    """A ``discounts`` or ``floats`` option's comma-separated text as a list of numbers (the
    other kinds come typed from argparse; ``none`` passes through)."""
    if option.kind not in ("discounts", "floats") or (option.none and given.strip() == "none"):
        return given
    if option.kind == "floats":
        if given.strip() in ("", "none"):
            return []
        try:
            return [float(x) for x in given.split(",")]
        except ValueError:
            raise InputError("expected comma-separated values of 1 - gamma") from None
    try:
        g = [float(x) for x in given.split(",")]
    except ValueError:
        g = []
    if len(g) != 3:
        raise InputError("expected three comma-separated numbers G,GB,GC")
    return g


def config_from_args(args: argparse.Namespace, model_hyper: Any, stored: dict[str, Any] | None = None,
                     multi_pair: bool = False) -> MinimaxQConfig:
    """The configuration of ``secplan learn``: the stored one when resuming, else
    :func:`secplan.learning.config.resolve_config` of the preset (``paper``: the model's
    hyperparameters); every option given on top."""
    changes = option_changes(_option_values(args))
    if stored is not None:
        return MinimaxQConfig.from_dict(stored).replace(**changes)
    if args.preset == "paper" and "anneal_episodes" in changes and changes.get("anneal_from") is None:
        # resolve_config's rule, in the words of the command line
        raise InputError("--anneal-episodes: the paper preset does not anneal; give --anneal-from G,GB,GC "
                         "(the discounts annealing starts from)")
    return resolve_config(args.preset, model_hyper, multi_pair=multi_pair, **changes)


def run(args: argparse.Namespace) -> int:
    _option_values(args)  # every bad option is refused before any work
    _int_option(args.checkpoints, "--checkpoints", 1)
    _int_option(args.seed, "--seed", 0)
    out = prepare_output_dir(args.out, LEARN_RUN_FILES, force=bool(getattr(args, "force", False)),
                             resume=bool(args.resume), what="a learning run",
                             allow="--resume to continue it or --force to replace it")
    stored = _stored_run(out)[0] if args.resume else None

    level = verbosity(args)
    with phase("secplan learn: loading the model, translating, building the product", show=level >= NORMAL):
        problem = problem_from_args(args)
    P = problem.product
    model = problem.model
    cfg = config_from_args(args, model.hyper, stored["config"] if stored is not None else None,
                           multi_pair=P.num_pairs > 1)
    seed = int(args.seed) if args.seed is not None else (int(stored.get("seed", 0)) if stored is not None else 0)

    if level >= VERBOSE:
        print(f"secplan learn: product: {P.num_states} states ({P.game.num_states} game states x "
              f"{P.dra.num_states} automaton states, {P.num_pairs} Rabin pair(s))", file=sys.stderr)
        print(f"secplan learn: configuration: {json.dumps(cfg.to_dict(), default=str)}", file=sys.stderr, flush=True)
    done0 = int(stored["episode"]) if stored is not None else 0
    bar = tqdm(total=cfg.episodes, initial=done0, unit="ep", desc="minimax-Q", file=sys.stderr,
               dynamic_ncols=True, mininterval=0.5, disable=level < NORMAL)

    # the bar and the summary show the same rate: kernel steps over kernel seconds of this call
    ran = {"steps": 0, "seconds": 0.0}

    def progress(done: int, total: int, steps_done: int, seconds: float) -> None:
        ran["steps"] += steps_done
        ran["seconds"] += seconds
        bar.update(done - bar.n)
        if ran["seconds"] > 0:
            bar.set_postfix_str(f"{ran['steps'] / ran['seconds'] / 1e6:.1f}M steps/s", refresh=False)

    t0 = time.perf_counter()
    try:
        res = learn(
            P, out, cfg, seed=seed, checkpoints=args.checkpoints, resume=bool(args.resume),
            model=model.name, formula=problem.objective.text,
            cell_state=model.grid.layout.cell_state if model.grid is not None else None,
            progress=progress,
        )
    finally:
        bar.close()
    s0 = int(model.game.initial[0])
    n0 = initial_product_state(problem)
    if args.json:
        print_json({
            "strategy": str(out), "greedy": str(out / "greedy"), "status": res.status,
            "episodes": int(res.episode), "steps": int(cfg.steps), "seed": seed,
            "preset": cfg.preset_name or "custom", "extract": cfg.extract,
            "worst_case": {name: float(cert[s0]) for name, cert in res.worst_case.items()},
            "estimate": float(res.estimate[n0]), "rabin_pairs": int(P.num_pairs),
            "pair": int(res.pair) if P.num_pairs > 1 else None,
            "kernel_seconds": ran["seconds"], "kernel_steps": ran["steps"],
            "seconds_learning": float(res.seconds_learning), "seconds": time.perf_counter() - t0,
        })
        return 0
    print(f"strategy: {out} ({res.status}, {res.episode} episodes x {cfg.steps} steps, seed {seed}, "
          f"preset {cfg.preset_name or 'custom'}, extraction {cfg.extract})")
    rate = f"{ran['steps'] / ran['seconds']:,.0f} steps/s" if ran["seconds"] > 0 else "no steps"
    print(f"learning: {ran['seconds']:.1f} s in the kernel in this call, {rate} (the progress bar's rate; "
          f"{res.seconds_learning:.1f} s with any resumed part; wall {time.perf_counter() - t0:.1f} s with evaluations)")
    for name, cert in res.worst_case.items():
        where = out if name == cfg.extract else out / "greedy"
        print(f"at the initial state: certified value of the {name} controller {cert[s0]:.6f} ({where})")
    print(f"at the initial state: Q estimate {float(res.estimate[n0]):.6f}")
    if P.num_pairs > 1:
        print(f"{P.num_pairs} Rabin pairs: strategies for pair {res.pair} (a lower bound)")
    return 0
