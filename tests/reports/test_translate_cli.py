"""``secplan translate`` (reports/commands/translate.py): HOA and JSON output, exit codes."""

import json
import subprocess
import sys

import pytest

from secplan.reports.cli import main
from secplan.verify.automata.hoa import from_hoa

TASK1 = "GF b & GF c & FG d"


def test_hoa_output_is_a_complete_deterministic_automaton(capsys):
    assert main(["translate", TASK1]) == 0
    out = capsys.readouterr().out
    assert out.startswith("HOA: v1") and "complete deterministic" in out
    a = from_hoa(out)
    a.check()
    assert (a.num_states, a.num_pairs) == (2, 1)
    assert a.accepts_lasso([], [{"b", "d"}, {"c", "d"}]) and not a.accepts_lasso([], [{"b", "c"}, set()])


def test_json_output(capsys):
    assert main(["translate", "a U b", "--format", "json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["ap"] == ["a", "b"] and obj["pairs"] == 1 and obj["states"] == 3
    assert obj["acceptance"] == "2 Fin(0) & Inf(1)"
    # every state has edges covering all 4 letters exactly once
    for q in range(obj["states"]):
        covered = []
        for e in obj["edges"]:
            if e["src"] == q:
                covered += [c for c in range(4) for p, n in e["cubes"] if c & p == p and c & n == 0]
        assert sorted(covered) == [0, 1, 2, 3]


@pytest.mark.requires_spot
def test_spot_backend(capsys):
    assert main(["translate", TASK1, "--backend", "spot"]) == 0
    assert from_hoa(capsys.readouterr().out).num_states == 2


@pytest.mark.parametrize("formula, message", [
    ("", "empty formula"), ("a U (b", "column"), ("a $ b", "column"), ("F[2..1] a", "lower bound"),
    ("X[5000] a", "nested too deeply"), ("F[0..3000] a", "BDD nodes"),
])
def test_bad_input_exits_2(formula, message, capsys):
    assert main(["translate", formula]) == 2
    err = capsys.readouterr().err
    assert "error" in err and message in err


def test_formula_too_large_exits_2(capsys):
    big = " & ".join(f"F p{i}" for i in range(20))
    assert main(["translate", big]) == 2
    assert "atomic propositions" in capsys.readouterr().err


def test_subprocess_smoke():
    r = subprocess.run([sys.executable, "-m", "secplan.reports.cli", "translate", "G a", "--format", "json"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and json.loads(r.stdout)["states"] == 2
