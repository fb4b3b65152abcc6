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
