"""The flag matrix of the command line (issue 26 item 3, docs/cli.md §1): every subcommand x
every option, derived from ``build_parser()`` (each lazy subparser built with ``.build()``).

Rules: every command has ``--json``, ``--quiet`` and ``--verbose``; ``--quiet`` and ``--verbose``
exclude each other; every command that takes an objective takes the options of ``OBJECTIVE``
(but for the cells of ``NOT_YET``); the help of every option that takes a value states its default (unless the
option is required); an option shared by several commands takes the same kind of value
everywhere (same choices, same type, same metavar; ``--out`` is a file for ``show``, a folder
elsewhere). A failure lists the offending cells as ``command option: problem``.
"""

from __future__ import annotations

import argparse

from secplan.reports.cli import COMMANDS, build_parser

EVERY_COMMAND = ("--json", "--quiet", "--verbose")
OBJECTIVE = ("--formula", "--automaton", "--ids", "--controller", "--backend", "--max-states")
"""Every command that takes an objective (has ``--formula``) takes these ..."""
NOT_YET = {("reproduce", "--automaton")}
"""... except these (issue 26 item 3: still to do; remove a cell when it is added)."""


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return {name: sub.choices[name].build() for name in COMMANDS}


def _options(p: argparse.ArgumentParser) -> dict[str, argparse.Action]:
    """The long option -> its action (help excluded)."""
    out = {}
    for a in p._actions:
        if isinstance(a, argparse._HelpAction):
            continue
        for s in a.option_strings:
            if s.startswith("--"):
                out[s] = a
    return out


def _in_required_group(p: argparse.ArgumentParser, a: argparse.Action) -> bool:
    return any(g.required and a in g._group_actions for g in p._mutually_exclusive_groups)


def _exclusive(p: argparse.ArgumentParser, x: argparse.Action, y: argparse.Action) -> bool:
    return any(x in g._group_actions and y in g._group_actions for g in p._mutually_exclusive_groups)


def test_the_matrix_covers_every_command():
    parsers = _subparsers()
    assert sorted(parsers) == sorted(["show", "translate", "solve", "learn", "evaluate", "reproduce", "sweep",
                                      "ids-analysis"])
    # options every objective-taking command has today (a sanity check of the derivation)
    for name in ("solve", "learn", "evaluate"):
        assert {"--ids", "--controller", "--formula", "--max-states"} <= set(_options(parsers[name])), name


def test_every_command_has_json_quiet_and_verbose():
    bad = []
    for name, p in _subparsers().items():
        opts = _options(p)
        bad += [f"{name} {flag}: missing" for flag in EVERY_COMMAND if flag not in opts]
        if "--quiet" in opts and "--verbose" in opts and not _exclusive(p, opts["--quiet"], opts["--verbose"]):
            bad.append(f"{name} --quiet/--verbose: not mutually exclusive")
    assert not bad, "\n".join(bad)


def test_every_command_with_an_objective_has_the_objective_options():
    parsers = _subparsers()
    with_objective = [name for name, p in parsers.items() if "--formula" in _options(p)]
    assert sorted(with_objective) == ["evaluate", "learn", "reproduce", "solve"]
    missing = {(name, flag) for name in with_objective for flag in OBJECTIVE if flag not in _options(parsers[name])}
    bad = [f"{name} {flag}: missing" for name, flag in sorted(missing - NOT_YET)]
    bad += [f"{name} {flag}: present now; remove it from NOT_YET" for name, flag in sorted(NOT_YET - missing)]
    assert not bad, "\n".join(bad)


def test_every_default_is_shown():
    bad = []
    for name, p in _subparsers().items():
        for flag, a in _options(p).items():
            takes_value = a.nargs != 0 and not isinstance(a, (argparse._StoreTrueAction, argparse._VersionAction))
            if isinstance(a, argparse.BooleanOptionalAction):
                takes_value = True  # --x / --no-x: which one is the default must be said
            if not takes_value or a.required or _in_required_group(p, a):
                continue
            if "default" not in (a.help or "").lower():
                bad.append(f"{name} {flag}: the help does not state the default ({a.help!r})")
    assert not bad, "\n".join(bad)


def test_a_shared_option_takes_the_same_values_everywhere():
    seen: dict[str, dict[str, tuple]] = {}
    for name, p in _subparsers().items():
        for flag, a in _options(p).items():
            if flag == "--out" and name == "show":
                continue  # a PNG file; every other --out is a folder
            kind = (tuple(a.choices) if a.choices else None, getattr(a.type, "__name__", a.type),
                    a.metavar, type(a).__name__)
            seen.setdefault(flag, {})[name] = kind
    bad = [f"{flag}: {', '.join(f'{n} {k}' for n, k in by.items())}"
           for flag, by in sorted(seen.items()) if len(set(by.values())) > 1]
    assert not bad, "options that differ from command to command:\n" + "\n".join(bad)
