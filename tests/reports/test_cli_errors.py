"""Exit codes tell bugs from bad input (``reports/cli.py main``, ``secplan.errors``).

Bad input (an ``InputError``), a missing optional dependency (``SpotUnavailable``) and ``OSError``
exit with code 2 and their message, no traceback; any other exception, a numpy ``ValueError``
included, is a bug: exit code 1, its traceback and an "internal error (a bug)" line.
``--debug`` / ``SECPLAN_DEBUG=1`` print the traceback in every case. The commands run in this
process (``main([...])``), so a library function can be replaced by one that fails.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

import secplan.reports.commands.solve as solve_command
import secplan.verify.automata.spot as spot_backend
from secplan.errors import InputError, MissingDependency, SecplanError
from secplan.models.spec import SpecError
from secplan.reports.cli import main
from secplan.verify.ltl.parser import ParseError
from secplan.verify.status import StatusError

INPUT_ERRORS = [
    ("secplan.models.prism", "PrismError"), ("secplan.models.model", "ModelError"),
    ("secplan.models.spec", "SpecError"), ("secplan.models.game", "GameValidationError"),
    ("secplan.verify.automata.hoa", "HoaError"), ("secplan.verify.automata.cubes", "AutomatonError"),
    ("secplan.verify.automata.translate", "TranslationError"),
    ("secplan.verify.automata.translator.formula", "TranslationLimit"), ("secplan.verify.ltl.lasso", "LassoError"),
    ("secplan.verify.ltl.parser", "ParseError"), ("secplan.verify.ltl.ast", "FormulaError"),
    ("secplan.verify.ltl.ast", "FormulaLimitError"), ("secplan.verify.storm.induced", "StormBridgeError"),
    ("secplan.verify.problem.strategy_io", "StrategyFileError"), ("secplan.verify.problem.problem", "ProductTooLarge"),
    ("secplan.verify.problem.strategies", "StrategyError"), ("secplan.verify.problem.objective", "ObjectiveError"),
    ("secplan.learning.envs.policy", "PolicyError"), ("secplan.learning.checkpoint", "CheckpointError"),
]


def _error_class(module: str, name: str) -> type[Exception]:
    return getattr(__import__(module, fromlist=[name]), name)


def _solve_raises(monkeypatch, exc: BaseException | None = None, bug=None) -> None:
    """Make ``secplan solve``'s call of ``solve_game`` raise ``exc`` (or run ``bug``)."""
    def failing(*args, **kwargs):
        if bug is not None:
            bug()
        raise exc
    monkeypatch.setattr(solve_command, "solve_game", failing)


def _no_spot(monkeypatch) -> None:
    """Spot is installed here: make ``import spot`` fail, as where it is not."""
    monkeypatch.setitem(sys.modules, "spot", None)  # `import spot` now raises ImportError


def test_every_input_error_class_is_an_input_error_and_a_value_error():
    classes = [_error_class(m, n) for m, n in INPUT_ERRORS]
    assert len(set(classes)) == 19
    assert all(issubclass(c, InputError) and issubclass(c, ValueError) for c in classes)
    assert issubclass(spot_backend.SpotUnavailable, MissingDependency)
    assert issubclass(spot_backend.SpotUnavailable, RuntimeError)  # as before: `except RuntimeError` still holds
    assert issubclass(StatusError, SecplanError) and not issubclass(StatusError, (InputError, ValueError))


def test_a_bug_inside_a_command_exits_1_with_its_traceback(monkeypatch, capsys):
    _solve_raises(monkeypatch, ZeroDivisionError("division by zero in the solver"))
    assert main(["solve", "sequence"]) == 1
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err and "in failing" in err
    assert err.rstrip().splitlines()[-1] == ("secplan solve: internal error (a bug): ZeroDivisionError: "
                                             "division by zero in the solver (the traceback is above)")


def test_a_numpy_value_error_is_a_bug_not_bad_input(monkeypatch, capsys):
    _solve_raises(monkeypatch, bug=lambda: np.zeros(3) + np.zeros(4))  # numpy's own ValueError
    assert main(["solve", "sequence"]) == 1
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err
    assert "internal error (a bug): ValueError: operands could not be broadcast together" in err
    assert "secplan solve: error:" not in err


@pytest.mark.parametrize("module, name", INPUT_ERRORS)
def test_input_errors_exit_2_with_their_message(module, name, monkeypatch, capsys):
    cls = _error_class(module, name)
    if cls is SpecError:
        exc = cls("m.toml", "grid.shape", 3, "must be two integers")
        want = "m.toml line 3 (grid.shape): must be two integers"
    elif cls is ParseError:
        exc = cls("G (", 4, "a formula", "end of formula")
        want = "column 4: expected a formula but found end of formula"
    else:
        exc, want = cls("the bad part is here"), "the bad part is here"
    _solve_raises(monkeypatch, exc)
    assert main(["solve", "sequence"]) == 2
    err = capsys.readouterr().err
    assert err.endswith(f"\nsecplan solve: error: {exc}\n") and want in err
    assert "Traceback" not in err


def test_a_status_error_exits_1_as_a_failure_not_a_bug(monkeypatch, capsys):
    _solve_raises(monkeypatch, StatusError("GameSolution has status not_converged, expected an exact status"))
    assert main(["solve", "sequence"]) == 1
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err and "(a bug)" not in err
    assert ("secplan solve: failed: StatusError: GameSolution has status not_converged, expected an exact status"
            in err)


def test_debug_prints_the_traceback_of_bad_input(monkeypatch, capsys):
    assert main(["solve", "no-such-model"]) == 2
    quiet = capsys.readouterr().err
    assert "Traceback" not in quiet and "unknown model 'no-such-model'" in quiet
    assert main(["--debug", "solve", "no-such-model"]) == 2
    loud = capsys.readouterr().err
    assert "Traceback (most recent call last)" in loud and "ModelError: unknown model 'no-such-model'" in loud
    assert loud.endswith(quiet)
    monkeypatch.setenv("SECPLAN_DEBUG", "1")
    assert main(["solve", "no-such-model"]) == 2
    assert capsys.readouterr().err == loud


def test_missing_spot_exits_2_in_translate_and_reproduce(monkeypatch, capsys, tmp_path):
    _no_spot(monkeypatch)
    assert main(["translate", "F a", "--backend", "spot"]) == 2
    assert capsys.readouterr().err == "secplan translate: error: the Spot backend needs Spot: pip install spottl\n"
    assert main(["reproduce", "sequence", "--backend", "spot", "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert "secplan reproduce: error: the Spot backend needs Spot: pip install spottl" in err
    assert "Traceback" not in err


def test_missing_spot_exits_2_in_a_sweep(monkeypatch, capsys, tmp_path):
    _no_spot(monkeypatch)
    (tmp_path / "s.toml").write_text('seeds = 1\n[[models]]\nmodel = "sequence"\nbackend = "spot"\n')
    assert main(["sweep", str(tmp_path / "s.toml"), "--out", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err == "secplan sweep: error: the Spot backend needs Spot: pip install spottl\n"


def test_learn_option_checks_stay_bad_input(capsys, tmp_path):
    """The configuration's own field checks (``MinimaxQConfig.__post_init__``) are input errors."""
    assert main(["learn", "sequence", "--alpha-start", "1.5", "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert err == "secplan learn: error: alpha_start = 1.5 must lie in [0, 1]\n"
