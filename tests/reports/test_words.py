"""Words that mean one thing: a value is exact (certified) when it was computed
exactly; optimality is the gap to the game value, reported separately (README, "Words")."""

import json

import numpy as np
import pytest

from secplan.models.game import Owner
from secplan.reports.cli import main
from secplan.verify.problem.problem import load_problem
from secplan.verify.problem.strategy_io import write_strategy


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
    assert out["exact"] is True and out["is_optimal"] is True
    # the old keys stay readable for one release, with their old meaning, and say so
    assert set(out["deprecated"]) == {"optimal", "certified", "gap", "max_gap", "status", "evaluation_status",
                                      "certified_states"}


@pytest.mark.parametrize("action, value", [(2, 0.8), (0, 0.1)])
def test_the_words_carry_the_numbers_of_a_game_with_a_nontrivial_value(tiny_spec, tmp_path, capsys, action, value):
    """The numbers behind the words on a game whose value is not 0: the 1 x 2 grid (game value
    0.8 by hand): always-E is worth exactly 0.8 (gap 0, optimal), always-N exactly 0.1 (gap
    0.7, exact but not optimal)."""
    problem = load_problem(tiny_spec)
    P = problem.product
    d = write_strategy(tmp_path / "s", P, np.where(P.owner == Owner.CONTROLLER, action, -1), None, model="tiny",
                       formula=problem.objective.text, source="test")
    assert main(["evaluate", str(tiny_spec), "--strategy", str(d), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["exact"] is True and out["value"] == pytest.approx(value, abs=1e-9)
    assert out["game_value"] == pytest.approx(0.8, abs=1e-9)
    assert out["optimality_gap"] == pytest.approx(0.8 - value, abs=1e-9) and out["is_optimal"] is (action == 2)
    # one word, one meaning: "exact" is the evaluation, "optimal" only the controller (gap 0), and
    # "equilibrium" only U = L of this controller and the attacker's best response
    assert out["evaluation"] == "exact"
    # always-E meets the attacker's best response in an equilibrium; always-N does not (the best
    # reply to that attacker is always-E, worth 0.8 > 0.1 at the initial state)
    assert out["equilibrium"] is (action == 2)
    assert out["equilibrium_status"] == ("equilibrium" if out["equilibrium_states"] == P.num_states else "gap")
    words = {k: v for k, v in out.items() if k not in out["deprecated"] and k != "deprecated"}
    assert [k for k, v in words.items() if isinstance(v, str) and ("optimal" in v or "certified" in v)] == []
    # the old keys, with their old meaning
    assert out["optimal"] == out["game_value"] and out["certified"] == out["equilibrium"]
    assert out["evaluation_status"] == "optimal"
    assert out["status"] == ("certified" if out["equilibrium_status"] == "equilibrium" else "gap")
    assert out["certified_states"] == out["equilibrium_states"]
    assert main(["evaluate", str(tiny_spec), "--strategy", str(d)]) == 0
    text = capsys.readouterr().out
    assert f"{value:.6f}" in text and "(exact:" in text
    assert ("the controller is optimal at the initial state" in text) is (action == 2)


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
