"""The objective's options on every command that takes one (issue 26 item 3, docs/cli.md §1):
``--backend`` is read, and an option that does not apply to the model is refused, naming it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from secplan_testkit.cli import secplan

PRISM = Path(__file__).resolve().parents[2] / "examples" / "robot_intruder.smg"


@pytest.mark.parametrize("command", ["show", "solve", "learn", "evaluate", "reproduce"])
def test_ids_is_refused_for_a_prism_model(command, tmp_path):
    extra = {"show": [], "solve": ["--formula", "F goal"], "learn": ["--formula", "F goal", "--out", tmp_path / "o"],
             "reproduce": ["--formula", "F goal", "--out", tmp_path / "o"],
             "evaluate": ["--formula", "F goal", "--strategy", tmp_path / "none"]}[command]
    r = secplan(command, PRISM, "--ids", "reference", *extra)
    assert r.returncode == 2, r.stderr
    assert "--ids reference: applies to case studies and grid specs" in r.stderr
    assert "Traceback" not in r.stderr


def test_backend_with_an_automaton_is_refused(tmp_path):
    hoa = tmp_path / "a.hoa"
    hoa.write_text(secplan("translate", "F g", check=True).stdout)
    r = secplan("solve", "sequence", "--automaton", hoa, "--backend", "own")
    assert r.returncode == 2 and "--backend own: applies to a formula" in r.stderr


def test_backend_own_is_the_default():
    a = json.loads(secplan("solve", "surveillance", "--json", "--quiet", check=True).stdout)
    b = json.loads(secplan("solve", "surveillance", "--json", "--quiet", "--backend", "own", check=True).stdout)
    assert a["value"] == b["value"] and a["automaton_states"] == b["automaton_states"]


def test_learn_and_evaluate_take_an_automaton(tmp_path):
    """A strategy learned for a HOA file evaluates, with that file, to the value learn certified;
    --formula and --automaton exclude each other."""
    hoa = tmp_path / "a.hoa"
    hoa.write_text(secplan("translate", "F g & G !h", check=True).stdout)
    spec = tmp_path / "tiny.toml"
    spec.write_text('name = "tiny"\n[grid]\nshape = [3, 4]\nslip = 0.2\ninitial = [2, 0]\nobstacles = [[1, 1]]\n'
                    '[labels]\ng = [[0, 3]]\nh = [[1, 2]]\n[formulas]\ntask = "F g & G !h"\n')
    out = tmp_path / "run"
    learned = json.loads(secplan("learn", spec, "--automaton", hoa, "--episodes", "16", "--steps", "32",
                                 "--out", out, "--json", "--quiet", check=True).stdout)
    ev = json.loads(secplan("evaluate", spec, "--automaton", hoa, "--strategy", out, "--json", "--quiet",
                            check=True).stdout)
    assert abs(ev["value"] - learned["worst_case"][learned["extract"]]) < 1e-9
    r = secplan("learn", spec, "--automaton", hoa, "--formula", "F g", "--out", tmp_path / "x")
    assert r.returncode == 2 and "not allowed with argument" in r.stderr
