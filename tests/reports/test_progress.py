"""The progress line of a long step (``reports/progress.py``): shown only after its delay, cleared
when the step ends, ended by a newline when the step raises (so an error message after it starts
a line of its own)."""

import re
import time

import pytest

from secplan.reports.progress import phase


def test_nothing_is_shown_before_the_delay_however_often_it_ticks(capsys):
    with phase("quick", delay=5.0, interval=0.01):
        time.sleep(0.2)
    assert capsys.readouterr().err == ""


def test_a_step_that_ends_clears_its_line(capsys):
    with phase("long", delay=0.0, interval=0.02):
        time.sleep(0.3)
    err = capsys.readouterr().err
    assert re.search(r"\rlong: \d\d:\d\d", err) and "\n" not in err
    assert err.endswith("\r") and err.rsplit("\r", 2)[-2].strip() == ""  # the line blanked, the cursor at its start


def test_a_step_that_raises_ends_its_line_with_a_newline(capsys):
    with pytest.raises(ZeroDivisionError):
        with phase("long", delay=0.0, interval=0.02):
            time.sleep(0.3)
            1 / 0
    err = capsys.readouterr().err
    assert err.endswith("\n") and err.count("\n") == 1
    assert re.fullmatch(r"long: \d\d:\d\d", err[:-1].rsplit("\r", 1)[-1])
