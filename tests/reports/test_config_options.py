"""One list of learning options (``learning.config.OPTIONS``), one resolver: for every option in
the list, every kind of value and both presets, ``secplan learn``'s parser and a one-cell sweep
spec give the same configuration, or both refuse it (a new option is covered automatically)."""

from __future__ import annotations

import json

import pytest

from secplan.learning.config import OPTIONS, PRESETS, MinimaxQConfig, Option
from secplan.learning.sampler import Discounts
from secplan.reports.cli import build_parser
from secplan.reports.commands.learn import config_from_args
from secplan.reports.studies import config_for, loads_sweep_spec
from secplan.verify.problem.problem import load_problem


def _values(option: Option) -> list:
    """Values of each kind of option (checked values, as ``Option.check`` returns them)."""
    samples = {
        "int": [max(option.low, 1) + 4],
        "float": [0.25],
        "bool": [True, False],
        "choice": list(option.choices),
        "discounts": [(0.5, 0.25, 0.125)],
        "floats": [(0.01, 0.001), ()],
    }[option.kind]
    return samples + ([None] if option.none else [])


def _cli(option: Option, v) -> list[str]:
    if option.kind == "bool":
        return [option.flag if v else "--no-" + option.flag[2:]]
    if v is None:
        return [option.flag, "none"]
    if isinstance(v, tuple):
        return [option.flag, ",".join(map(str, v)) or "none"]
    return [option.flag, str(v)]


def _toml(v) -> str:
    if v is None:
        return '"none"'
    return json.dumps(list(v) if isinstance(v, tuple) else v)  # JSON scalars and arrays are TOML


CASES = [(p, o, v) for p in PRESETS for o in OPTIONS for v in _values(o)]


@pytest.fixture(scope="module")
def problem():
    return load_problem("surveillance")


@pytest.mark.parametrize("preset, option, value", CASES,
                         ids=[f"{p}-{o.name}={v}" for p, o, v in CASES])
def test_learn_and_a_sweep_resolve_every_option_alike(problem, preset, option, value):
    multi = problem.product.num_pairs > 1
    args = build_parser().parse_args(["learn", "surveillance", "--out", "unused", "--preset", preset,
                                      *_cli(option, value)])
    spec = f'models = ["surveillance"]\nseeds = 1\n[[cells]]\npreset = "{preset}"\n{option.name} = {_toml(value)}\n'
    try:
        from_cli = config_from_args(args, problem.model.hyper, multi_pair=multi)
    except ValueError as exc:
        from_cli = exc
    try:
        s = loads_sweep_spec(spec, file="one.toml")
        assert len(s.cells) == 1 and s.cells[0][1] == ((option.name, value),)
        from_sweep = config_for(problem, *s.cells[0][:2])
    except ValueError as exc:
        from_sweep = exc
    if isinstance(from_cli, Exception) or isinstance(from_sweep, Exception):
        # refused by both, each naming where
        assert isinstance(from_cli, ValueError) and isinstance(from_sweep, ValueError), (from_cli, from_sweep)
        assert str(from_sweep).startswith("one.toml line 3 (cells[0]): configuration")  # the [[cells]] table
        return
    assert from_cli == from_sweep
    assert from_cli.preset_name == preset
    field = getattr(from_cli, option.target)
    assert field == (Discounts(*value) if option.kind == "discounts" and value is not None else value)


def test_the_paper_preset_anneals_over_half_the_episodes_on_both_sides(problem):
    """The case that had drifted: paper + anneal_from (a sweep annealed over all episodes)."""
    args = build_parser().parse_args(["learn", "surveillance", "--out", "unused", "--preset", "paper",
                                      "--episodes", "100", "--anneal-from", "0.9,0.9,0.9"])
    cli = config_from_args(args, problem.model.hyper)
    s = loads_sweep_spec('models = ["surveillance"]\nseeds = 1\n[grid]\npreset = "paper"\nepisodes = 100\n'
                         'anneal_from = [0.9, 0.9, 0.9]\n')
    assert cli == config_for(problem, *s.cells[0][:2])
    assert cli.anneal_episodes == 50 and cli.anneal_from == Discounts(0.9, 0.9, 0.9)
    # given explicitly, anneal_episodes is kept; without anneal_from both refuse it
    args = build_parser().parse_args(["learn", "surveillance", "--out", "unused", "--preset", "paper",
                                      "--anneal-from", "0.9,0.9,0.9", "--anneal-episodes", "7"])
    s = loads_sweep_spec('models = ["surveillance"]\nseeds = 1\n[grid]\npreset = "paper"\nanneal_episodes = 7\n'
                         'anneal_from = [0.9, 0.9, 0.9]\n')
    assert config_from_args(args, problem.model.hyper) == config_for(problem, *s.cells[0][:2])
    assert config_for(problem, *s.cells[0][:2]).anneal_episodes == 7
    args = build_parser().parse_args(["learn", "surveillance", "--out", "unused", "--preset", "paper",
                                      "--anneal-episodes", "7"])
    with pytest.raises(ValueError, match="--anneal-episodes: the paper preset does not anneal"):
        config_from_args(args, problem.model.hyper)
    with pytest.raises(ValueError, match=r"s\.toml line 3 \(grid\).*anneal_episodes: the paper preset does not"):
        loads_sweep_spec('models = ["surveillance"]\nseeds = 1\n[grid]\npreset = "paper"\nanneal_episodes = 7\n',
                         file="s.toml")


def test_every_option_is_a_flag_with_the_presets_defaults_in_its_help():
    learn = next(a for a in build_parser()._actions if a.dest == "command").choices["learn"].build()
    flags = {s for a in learn._actions for s in a.option_strings}
    assert {o.flag for o in OPTIONS} <= flags
    assert {"--direct-moves", "--no-direct-moves", "--random-ties", "--no-random-ties", "--no-average"} <= flags
    text = " ".join(learn.format_help().split())
    assert "episodes [default: paper 2^19, certified 2^15]" in text  # the paper's 2^19, certified's 2^15
    assert "final learning rate [default: paper 0.05, certified 0.005]" in text
    assert "steps per episode [default: 2^10]" in text
    assert MinimaxQConfig.preset("certified").episodes == 2**15 and MinimaxQConfig().episodes == 2**19
