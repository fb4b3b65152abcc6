"""``secplan ids-analysis``: the paper's numbers, JSON output, exit code 2 on bad input."""

import json

import pytest

from secplan.reports.cli import main
from secplan_testkit.cli import secplan


def test_paper_numbers_text(capsys):
    assert main(["ids-analysis", "--window", "4", "--max-anomalies", "1", "--p", "0.1"]) == 0
    out = capsys.readouterr().out
    assert "0.0523" in out and "46.90" in out


def test_json(capsys):
    assert main(["ids-analysis", "--window", "4", "--max-anomalies", "1", "--p", "0.1", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["false_alarm_probability"] == pytest.approx(0.0523)
    assert d["expected_steps_to_first_alarm"] == pytest.approx(46.9004, abs=1e-4)
    assert d["status"] == "ok"


def test_never_is_null_in_json(capsys):
    assert main(["ids-analysis", "--window", "2", "--max-anomalies", "2", "--p", "0.3", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["expected_steps_to_first_alarm"] is None and d["status"] == "never"


@pytest.mark.parametrize("argv, message", [
    (["--window", "0", "--max-anomalies", "1", "--p", "0.1"], "the window W (--window) must be an integer from 1 to"),
    (["--window", "4", "--max-anomalies", "-1", "--p", "0.1"],
     "the maximum number of anomalies K (--max-anomalies) must be an integer from 0 to"),
    (["--window", "4", "--max-anomalies", "1", "--p", "1.2"], "the anomaly probability p (--p) must be in [0, 1], got 1.2"),
    (["--window", "4", "--max-anomalies", "1", "--p", "-0.5"], "the anomaly probability p (--p) must be in [0, 1], got -0.5"),
])
def test_bad_input_exits_2(argv, message, capsys):
    assert main(["ids-analysis", *argv]) == 2
    assert f"secplan ids-analysis: error: {message}" in capsys.readouterr().err


def test_subprocess_smoke():
    r = secplan("ids-analysis", "--window", "4", "--max-anomalies", "1", "--p", "2")
    assert r.returncode == 2 and "[0, 1]" in r.stderr
