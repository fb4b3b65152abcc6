"""Exit codes tell bugs from bad input (``reports/cli.py main``, ``secplan.errors``).

Bad input (an ``InputError``), a missing optional dependency (``SpotUnavailable``) and ``OSError``
exit with code 2 and their message, no traceback; any other exception, a numpy ``ValueError``
included, is a bug: exit code 1, one "internal error (a bug)" line naming a file in the temporary
folder that holds the traceback. ``--debug`` / ``SECPLAN_DEBUG=1`` print the traceback in every
case. The commands run in this process (``main([...])``), so a library function can be replaced
by one that fails.
"""

from __future__ import annotations

import functools
import os
import sys
import tempfile
import time

import numpy as np
import pytest

import secplan.reports.commands.solve as solve_command
import secplan.reports.progress as progress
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


def _temp_dir(monkeypatch, folder) -> None:
    """Make ``tempfile.gettempdir()`` (where a traceback file goes) answer ``folder``."""
    monkeypatch.setattr(tempfile, "tempdir", str(folder))


def _one_line(err: str) -> str:
    """The error's one line: the last of stderr (``solve`` prints the product's size before it)."""
    assert err.endswith("\n") and "Traceback" not in err, err
    before, _, line = err[:-1].rpartition("\n")
    assert "error" not in before and "failed" not in before, err
    return line


def _traceback_file(tmp_path) -> str:
    """The one traceback file in ``tmp_path``, checked by name; its text."""
    files = list(tmp_path.iterdir())
    assert len(files) == 1 and files[0].name.startswith("secplan-error-"), files
    assert files[0].name.endswith(f"-{os.getpid()}.txt")
    return files[0].read_text()


def test_a_bug_exits_1_with_one_line_and_the_traceback_in_a_file(monkeypatch, capsys, tmp_path):
    _temp_dir(monkeypatch, tmp_path)
    _solve_raises(monkeypatch, ZeroDivisionError("division by zero in the solver\nsecond line"))
    assert main(["solve", "sequence"]) == 1
    line = _one_line(capsys.readouterr().err)
    text = _traceback_file(tmp_path)
    path = tmp_path / next(tmp_path.iterdir()).name
    assert line == ("secplan solve: internal error (a bug): ZeroDivisionError: division by zero in the solver; "
                    f"traceback in {path} (rerun with --debug to print it)")
    assert text.startswith("secplan solve sequence\nsecplan ")
    assert "Traceback (most recent call last)" in text and "in failing" in text
    assert text.endswith("ZeroDivisionError: division by zero in the solver\nsecond line\n")


def test_a_numpy_value_error_is_a_bug_not_bad_input(monkeypatch, capsys, tmp_path):
    _temp_dir(monkeypatch, tmp_path)
    _solve_raises(monkeypatch, bug=lambda: np.zeros(3) + np.zeros(4))  # numpy's own ValueError
    assert main(["solve", "sequence"]) == 1
    line = _one_line(capsys.readouterr().err)
    assert line.startswith("secplan solve: internal error (a bug): ValueError: operands could not be broadcast together")
    assert "Traceback" in _traceback_file(tmp_path)


def test_debug_prints_the_traceback_of_a_bug_and_writes_no_file(monkeypatch, capsys, tmp_path):
    _temp_dir(monkeypatch, tmp_path)
    _solve_raises(monkeypatch, ZeroDivisionError("division by zero in the solver"))
    assert main(["--debug", "solve", "sequence"]) == 1
    err = capsys.readouterr().err
    assert "\nTraceback (most recent call last)" in err and "in failing" in err
    assert err.endswith("\nsecplan solve: internal error (a bug): ZeroDivisionError: division by zero in the solver; "
                        "the traceback is above\n")
    monkeypatch.setenv("SECPLAN_DEBUG", "1")
    _solve_raises(monkeypatch, ZeroDivisionError("division by zero in the solver"))  # a fresh traceback
    assert main(["solve", "sequence"]) == 1
    assert capsys.readouterr().err == err
    assert list(tmp_path.iterdir()) == []


def test_an_unwritable_temporary_folder_prints_the_traceback_instead(monkeypatch, capsys, tmp_path):
    (tmp_path / "not-a-folder").write_text("")
    _temp_dir(monkeypatch, tmp_path / "not-a-folder")
    _solve_raises(monkeypatch, ZeroDivisionError("division by zero in the solver"))
    assert main(["solve", "sequence"]) == 1
    err = capsys.readouterr().err
    assert "\nTraceback (most recent call last)" in err and "in failing" in err
    assert "During handling" not in err  # the bug's traceback, not the failed write's
    last = err.rstrip("\n").splitlines()[-1]
    assert last.startswith("secplan solve: internal error (a bug): ZeroDivisionError: division by zero in the solver; "
                           f"the traceback is above (it could not be written to {tmp_path / 'not-a-folder'}/secplan-error-")


def test_a_bug_during_a_shown_progress_bar_starts_a_line_of_its_own(monkeypatch, capsys, tmp_path):
    """The bar of the step that failed ends with a newline; the error line does not run into it."""
    _temp_dir(monkeypatch, tmp_path)
    monkeypatch.setattr(solve_command, "phase", functools.partial(progress.phase, delay=0.0, interval=0.02))
    _solve_raises(monkeypatch, bug=lambda: time.sleep(0.3) or 1 / 0)
    assert main(["solve", "sequence"]) == 1
    bar, line, rest = capsys.readouterr().err.rsplit("\n", 2)
    assert bar.rsplit("\r", 1)[-1].startswith("secplan solve: solving the product game: ")
    assert line.startswith("secplan solve: internal error (a bug): ZeroDivisionError: division by zero; traceback in ")
    assert rest == ""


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


def test_a_status_error_exits_1_as_a_failure_not_a_bug(monkeypatch, capsys, tmp_path):
    _temp_dir(monkeypatch, tmp_path)
    _solve_raises(monkeypatch, StatusError("GameSolution has status not_converged, expected an exact status"))
    assert main(["solve", "sequence"]) == 1
    line = _one_line(capsys.readouterr().err)
    assert "(a bug)" not in line
    assert line.startswith("secplan solve: failed (not a bug: a result that did not converge or is not certified): "
                           "StatusError: GameSolution has status not_converged, expected an exact status; traceback in ")
    assert "StatusError: GameSolution has status not_converged" in _traceback_file(tmp_path)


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
