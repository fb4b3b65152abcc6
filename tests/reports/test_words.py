"""Words that mean one thing: a value is exact (certified) when it was computed
exactly; optimality is the gap to the game value, reported separately (README, "Words")."""

import json

import pytest

from secplan.reports.cli import main


@pytest.fixture(scope="module")
def surveillance_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("words") / "run"
    assert main(["learn", "surveillance", "--episodes", "4", "--steps", "8", "--checkpoints", "1",
                 "--out", str(out)]) == 0
    return out


def test_provably_optimal_controller_is_called_exact_and_optimal(surveillance_run, capsys):
    """Surveillance has game value 0, so every controller is optimal (worst case 0 = game
    value 0); evaluate printed "not certified: gap 1" for it."""
    capsys.readouterr()
    assert main(["evaluate", "surveillance", "--strategy", str(surveillance_run)]) == 0
    text = capsys.readouterr().out
    assert "not certified" not in text and "gap 1" not in text
    assert "(exact: its worst case over every attacker)" in text
    assert "the controller is optimal at the initial state" in text
    assert main(["evaluate", "surveillance", "--strategy", str(surveillance_run), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["exact"] is True and out["value"] == 0.0 and out["game_value"] == 0.0
    assert out["optimality_gap"] == 0.0 and out["is_optimal"] is True
    # the old keys stay readable for one release, with their old meaning, and say so
    assert out["certified"] == out["equilibrium"] and out["optimal"] == out["game_value"]
    assert set(out["deprecated"]) == {"optimal", "certified", "gap", "max_gap"}


def test_solve_says_exact_for_the_game_value(capsys):
    assert main(["solve", "surveillance"]) == 0
    text = capsys.readouterr().out
    assert "game value at the initial state: 0.000000 (exact: L = U)" in text
    assert main(["solve", "surveillance", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["exact"] is True and out["certified"] is True


def test_readme_defines_the_words_once():
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    assert readme.count("## Words") == 1
    words = readme.split("## Words", 1)[1].split("\n## ", 1)[0]
    for w in ("**exact**", "**certified**", "**optimality gap**", "**not checked**", "**not judged**"):
        assert w in words
