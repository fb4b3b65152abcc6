"""PRISM-games import: an ``smg`` file becomes a turn-based stochastic game (docs/semantics.md §1).

Storm (through stormpy) parses and builds the model; this module only translates Storm's sparse
model into a :class:`~secplan.models.game.Game`:

- every Storm state becomes a game state, every Storm choice a choice (its action name is the
  command's action label, ``tau`` for an unlabelled command), every matrix entry an entry;
- the state labels of the file (all except Storm's ``init`` and ``deadlock``) are the atomic
  propositions; the letter of every entry leaving state s is L(s) (the state-labelled games of
  the paper's Definition 1);
- the first declared player is the controller unless ``controller`` names another; the other
  player is the attacker; ``Game.player_names`` keeps both names. States Storm gives to no
  player (deadlock states, which Storm closes with a self-loop) are nature states.

Accepted model types: ``smg`` with one or two players, and, as one-player games, ``mdp`` (every
state is the controller's) and ``dtmc`` (every state is nature's). Rejected with an error that
names the file: a third player, concurrent games (``csg``) and every other model type.

Size limit (``max_states``, the CLI's ``--max-states``): a file whose variables allow more states
than the limit (the product of their ranges) is first built in a child process under an
address-space limit (:data:`BUILD_BYTES_PER_STATE` per state of the limit, at most 3/4 of the
machine's memory) and a timeout (:data:`BUILD_STATES_PER_SECOND`), so a state space too large
to build is refused with :class:`ModelTooLarge` within seconds and bounded memory instead of
filling the machine's memory; only a model within the limit is then built here, as without a
limit (so such a model is built twice). Storm's builder (stormpy 2.0) offers no state limit of
its own. The child is ``python -m secplan.models.prism FILE CONSTANTS BUDGET``, which prints
one JSON line.

This module is the only one in ``models`` that imports stormpy (lazily, inside
:func:`load_prism` and its size probe).

References
----------
Kwiatkowska, Norman, Parker, Santos, "PRISM-games 3.0", TACAS 2020 (the ``smg`` language);
Hensel, Junges, Katoen, Quatmann, Volk, "The probabilistic model checker Storm", STTT 2022;
storm.md §1 (``prog.model_type`` raises on smg programs; building still works).
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from secplan.errors import InputError
from secplan.models.game import Game, GameValidationError, Owner, validate

__all__ = ["PrismError", "ModelTooLarge", "PrismGame", "load_prism", "BUILD_BYTES_PER_STATE", "BUILD_STATES_PER_SECOND"]

_STORM_LABELS = {"init", "deadlock"}
_SUPPORTED = {"smg": "smg", "mdp": "mdp", "nondeterministic": "mdp", "dtmc": "dtmc", "probabilistic": "dtmc"}
_NO_PLAYER = 2**64 - 1  # Storm's invalid player index


class PrismError(InputError):
    """A PRISM file cannot be imported; the message names the file."""


class ModelTooLarge(PrismError):
    """The model's state space exceeds ``max_states`` (or the build's memory or time budget for
    it); the message names the file, the limit, the size reached and ``--max-states``."""


BUILD_BYTES_PER_STATE = 600
"""Address space Storm's build may use per state allowed by ``max_states`` (in the child process,
beyond what it holds after importing stormpy): twice the 290 bytes measured for a model of
10^6 states, 3 choices and 6 entries per state (VmPeak), rounded up."""

BUILD_STATES_PER_SECOND = 20_000
"""The build's timeout is 30 s plus ``max_states`` / this: a tenth of the rate Storm builds the
model above at here (about 200,000 states per second)."""

_BUILD_MIN_BYTES = 256 * 2**20  # the budget of small limits: Storm's own start-up allocations


@dataclass(frozen=True, eq=False)
class PrismGame:
    """A game imported from a PRISM(-games) file.

    Attributes
    ----------
    game : the game (``game.player_names`` = controller, attacker, ``"nature"``)
    path : the file
    model_type : ``"smg"``, ``"mdp"`` or ``"dtmc"``
    players : the declared players, in declaration order (empty for mdp and dtmc)
    controller : the controller's player name (``None`` for mdp and dtmc)
    """

    game: Game
    path: str
    model_type: str
    players: tuple[str, ...]
    controller: str | None


def _strip_comments(text: str) -> str:
    return re.sub(r"//[^\n]*", "", text)


def _model_type(file: str, text: str) -> str:
    m = re.match(r"\s*([A-Za-z_][A-Za-z0-9_-]*)", _strip_comments(text))
    word = m.group(1) if m else ""
    if word == "csg":
        raise PrismError(f"{file}: concurrent stochastic games (csg) are not supported; secplan needs a turn-based game (smg)")
    if word not in _SUPPORTED:
        got = f"model type {word!r}" if word else "no model type"
        raise PrismError(f"{file}: {got}; secplan imports smg (turn-based games), mdp and dtmc models")
    return _SUPPORTED[word]


def _storm_call(file: str, what: str, fn, *args, **kwargs):
    """Call into Storm with its C++ log silenced; Storm errors become :class:`PrismError`."""
    import stormpy
    from stormpy import developer

    level = developer.get_log_level()
    developer.set_log_level(developer.LogLevel.OFF)
    try:
        return fn(*args, **kwargs)
    except (RuntimeError, stormpy.exceptions.StormError) as exc:
        msg = " ".join(str(exc).split())
        raise PrismError(f"{file}: Storm could not {what}: {msg}") from None
    finally:
        developer.set_log_level(level)


def load_prism(path: str | os.PathLike[str], controller: str | None = None, constants: str = "",
               max_states: int | None = None) -> PrismGame:
    """Import a PRISM-games ``smg`` file (or an ``mdp``/``dtmc``) as a :class:`~secplan.models.game.Game`.

    Parameters
    ----------
    path : the PRISM file
    controller : the player that is the controller (default: the first declared player)
    constants : values for undefined constants, e.g. ``"N=3,p=0.5"``
    max_states : refuse (:class:`ModelTooLarge`) a model with more states; ``None``: no limit

    Returns
    -------
    PrismGame

    Raises
    ------
    PrismError
        For a syntax error (with Storm's line and column), a csg or unsupported model type, a
        third player, an unknown ``controller``, or undefined constants.
    ModelTooLarge
        A model with more than ``max_states`` states, or whose build exceeds the memory
        (``max_states`` x :data:`BUILD_BYTES_PER_STATE`) or the time budget for that many.
    OSError
        If the file cannot be read.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "coin.prism"
    >>> _ = p.write_text('dtmc\\nmodule m x : [0..1] init 0;\\n [] x=0 -> 0.5:(x\\'=0) + 0.5:(x\\'=1);\\n'
    ...                  ' [] x=1 -> true; endmodule\\nlabel "heads" = x=1;\\n')
    >>> g = load_prism(p).game
    >>> g.num_states, g.ap, [sorted(g.letter_of(e)) for e in range(g.num_entries)]
    (2, ('heads',), [[], [], ['heads']])
    """
    import stormpy

    file = os.fspath(path)
    text = Path(file).read_text(encoding="utf-8", errors="replace")
    mtype = _model_type(file, text)
    prog = _storm_call(file, "parse the file", stormpy.parse_prism_program, file)

    # players in declaration order (Storm numbers them so); str(prog) is comment-free
    players = tuple(re.findall(r"^\s*player\s+([A-Za-z_][A-Za-z0-9_]*)", str(prog), flags=re.M)) if mtype == "smg" else ()
    if len(players) > 2:
        raise PrismError(
            f"{file}: declares {len(players)} players ({', '.join(players)}); secplan's games have two "
            "(a controller and an attacker)"
        )
    if mtype == "smg" and not players:
        raise PrismError(f"{file}: an smg file must declare its players")
    if controller is not None and controller not in players:
        known = f"the players are {', '.join(players)}" if players else f"a {mtype} has no players"
        raise PrismError(f"{file}: no player named {controller!r}; {known}")
    ctrl = controller if controller is not None else (players[0] if players else None)

    if constants:
        prog, _ = _storm_call(file, f"set the constants {constants!r}", stormpy.instantiate_constants, prog, constants)
    if prog.has_undefined_constants:
        names = ", ".join(str(c.name) for c in prog.get_undefined_constants())
        raise PrismError(f"{file}: undefined constants {names}; give their values (e.g. constants=\"N=3\")")

    bound = _variable_bound(prog)
    if max_states is not None and bound > max_states:
        _probe_size(file, constants, int(max_states), bound)
    model = _storm_call(file, "build the model", stormpy.build_model, prog, options=_builder_options())
    game = _to_game(file, model, prog, mtype, players, ctrl)
    return PrismGame(game=game, path=file, model_type=mtype, players=players, controller=ctrl)


def _builder_options():
    import stormpy

    opts = stormpy.BuilderOptions()
    opts.set_build_all_labels(True)
    opts.set_build_choice_labels(True)
    opts.set_build_state_valuations(True)
    return opts


def _variable_bound(prog) -> float:
    """The product of the ranges of the program's variables (``inf`` for an unbounded one): an
    upper bound on its number of states."""
    bound = 1.0
    variables = [*prog.global_integer_variables, *prog.global_boolean_variables]
    for module in prog.modules:
        variables += [*module.integer_variables, *module.boolean_variables]
    for v in variables:
        if not hasattr(v, "lower_bound_expression"):
            bound *= 2
            continue
        low, high = v.lower_bound_expression, v.upper_bound_expression
        if "notinitialized" in f"{low}{high}":  # an unbounded 'int' (reading its bound would crash Storm)
            return float("inf")
        try:
            bound *= max(high.evaluate_as_int() - low.evaluate_as_int() + 1, 1)
        except (RuntimeError, AttributeError):
            return float("inf")
    return bound


def _probe_size(file: str, constants: str, max_states: int, bound: float) -> None:
    """Build the model in a child process under an address-space limit and a timeout; return if it
    has at most ``max_states`` states, raise :class:`ModelTooLarge` otherwise."""
    budget = max(max_states * BUILD_BYTES_PER_STATE, _BUILD_MIN_BYTES)
    try:  # never more than 3/4 of the machine's memory, so the build is refused before the OOM killer acts
        budget = min(budget, os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") * 3 // 4)
    except (ValueError, OSError):
        pass
    timeout = 30 + max_states / BUILD_STATES_PER_SECOND
    # a fresh interpreter (not multiprocessing: no fork of a parent that may run threads, and it
    # works inside daemonic worker processes too)
    command = [sys.executable, "-W", "ignore::RuntimeWarning:runpy", "-m", "secplan.models.prism", file, constants,
               str(budget)]
    reply: list[Any]
    start = time.monotonic()
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
        lines = done.stdout.splitlines()
        reply = json.loads(lines[-1]) if done.returncode == 0 and lines else ["ended", done.returncode]
    except subprocess.TimeoutExpired:  # run() has killed the child
        reply = ["timeout", 0]
    seconds = time.monotonic() - start
    outcome, detail = reply
    if outcome == "states":
        states = int(detail)
        if states <= max_states:
            return
        raise ModelTooLarge(f"{file}: the model has {states:,} states, more than the limit of {max_states:,} "
                            f"states (--max-states); raise it with --max-states {states} if the machine has the memory")
    if outcome == "error":
        raise PrismError(f"{file}: Storm could not build the model: {detail}")
    if outcome == "ended" and detail != -signal.SIGKILL:  # SIGKILL: the kernel's OOM killer
        raise PrismError(f"{file}: Storm crashed building the model (exit code {detail}, in a child process)")
    what = {"memory": f"ran out of its memory budget of {budget / 1e9:.1f} GB",
            "ended": "was killed (out of memory)",
            "timeout": f"did not finish within its time budget of {timeout:.0f} s"}[outcome]
    allowed = "an unbounded number of" if bound == float("inf") else f"up to {bound:,.0f}"
    raise ModelTooLarge(
        f"{file}: refused under --max-states {max_states}: Storm's build {what} after {seconds:.1f} s, before "
        f"it had explored the whole state space, so the model probably has more than {max_states:,} states "
        f"(its variables allow {allowed}; the budget is {BUILD_BYTES_PER_STATE} bytes and "
        f"1/{BUILD_STATES_PER_SECOND:,} s per state of the limit); raise the limit with --max-states if the "
        "machine has the memory")


def _count_states(file: str, constants: str, budget: int) -> list[Any]:
    """The size probe's child: build under an address-space limit of ``budget`` bytes beyond the
    current one; ``["states", n]``, ``["memory", 0]`` or ``["error", message]``."""
    import resource

    import stormpy
    from stormpy import developer

    developer.set_log_level(developer.LogLevel.OFF)
    try:  # Linux; elsewhere only the timeout applies
        with open("/proc/self/statm") as f:
            current = int(f.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    except OSError:
        current = None
    if current is not None:
        hard = resource.getrlimit(resource.RLIMIT_AS)[1]
        soft = current + budget if hard == resource.RLIM_INFINITY else min(current + budget, hard)
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
    try:
        prog = stormpy.parse_prism_program(file)
        if constants:
            prog, _ = stormpy.instantiate_constants(prog, constants)
        return ["states", int(stormpy.build_model(prog, options=_builder_options()).nr_states)]
    except MemoryError:
        return ["memory", 0]
    except (RuntimeError, stormpy.exceptions.StormError) as exc:
        return ["error", " ".join(str(exc).split())]


def _to_game(file: str, model, prog, mtype: str, players: tuple[str, ...], ctrl: str | None) -> Game:
    S = model.nr_states
    tm = model.transition_matrix
    ap = tuple(dict.fromkeys(l.name for l in prog.labels if l.name not in _STORM_LABELS))
    # owners
    if mtype == "smg":
        ctrl_index = players.index(ctrl)
        ind = list(model.get_state_player_indications())
        owner = np.array(
            [Owner.NATURE if p == _NO_PLAYER else (Owner.CONTROLLER if p == ctrl_index else Owner.ATTACKER) for p in ind],
            dtype=np.int8,
        )
    elif mtype == "mdp":
        owner = np.full(S, Owner.CONTROLLER, dtype=np.int8)
    else:
        owner = np.full(S, Owner.NATURE, dtype=np.int8)
    # choices and entries (bulk: one pass over the matrix entries, row lengths per row)
    R = int(tm.nr_rows)
    if tm.has_trivial_row_grouping:
        row_start = np.arange(S + 1, dtype=np.int64)
    else:
        row_start = np.fromiter((tm.get_row_group_start(s) for s in range(S)), dtype=np.int64, count=S)
        row_start = np.append(row_start, R)
    lengths = np.fromiter((len(tm.get_row(r)) for r in range(R)), dtype=np.int64, count=R)
    entry_start = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
    entries = list(tm)
    successor = np.fromiter((e.column for e in entries), dtype=np.int64, count=len(entries))
    probability = np.fromiter((float(e.value) for e in entries), dtype=np.float64, count=len(entries))
    # action names: the command labels of every choice ("tau" for unlabelled commands)
    row_labels: list[list[str]] = [[] for _ in range(R)]
    if model.has_choice_labeling():
        cl = model.choice_labeling
        for name in sorted(cl.get_labels()):
            for r in cl.get_choices(name):
                row_labels[r].append(name)
    actions: dict[str, int] = {}
    action = np.fromiter(
        (actions.setdefault("+".join(ls) if ls else "tau", len(actions)) for ls in row_labels), dtype=np.int32, count=R
    )
    # letters: L(s) on every entry leaving s (label sets as bit masks; one column per 62 labels)
    mask = np.zeros((S, len(ap) // 62 + 1), dtype=np.int64)
    for k, name in enumerate(ap):
        if model.labeling.contains_label(name):
            idx = np.fromiter(model.labeling.get_states(name), dtype=np.int64)
            mask[idx, k // 62] |= np.int64(1) << (k % 62)
    uniq, state_letter = np.unique(mask, axis=0, return_inverse=True)
    state_letter = state_letter.reshape(-1)
    letters = tuple(
        frozenset(a for k, a in enumerate(ap) if (int(m[k // 62]) >> (k % 62)) & 1) for m in uniq
    )
    choice_state = np.repeat(np.arange(S), np.diff(row_start))
    letter = np.repeat(state_letter.astype(np.int32)[choice_state], lengths).astype(np.int32)
    vals = model.state_valuations if model.has_state_valuations() else None
    names_ = tuple(f"state {s} {vals.to_string(s)}" if vals is not None else f"state {s}" for s in range(S))
    others = [p for p in players if p != ctrl]
    player_names = (ctrl or "controller", others[0] if others else "attacker", "nature")
    game = Game(
        owner=owner,
        row_start=row_start,
        action=action,
        entry_start=entry_start,
        successor=successor,
        probability=probability,
        letter=letter,
        letters=letters,
        ap=ap,
        action_names=tuple(actions),
        initial=np.asarray(sorted(int(i) for i in model.initial_states), dtype=np.int64),
        player_names=player_names,
        state_names=names_,
    )
    try:
        validate(game)
    except GameValidationError as exc:
        raise PrismError(f"{file}: the imported game is invalid: {exc}") from None
    return game


if __name__ == "__main__":  # the size probe's child (see _probe_size): FILE CONSTANTS BUDGET -> one JSON line
    sys.stdout.write(json.dumps(_count_states(sys.argv[1], sys.argv[2], int(sys.argv[3]))) + "\n")
