"""``secplan solve``: hand-solved grids through the command line, fields, text output, errors."""

import json
import subprocess
import sys

import numpy as np
import pytest

# 1 x 2 grid, g on the absorbing right cell; phi_win = F attack | X g. Attacking makes phi_win
# true, so the attacker never attacks; the controller's best is E: reach g in one round with
# 0.8 (the slips go into the walls and stay). From the right cell X g holds surely.
SPEC = """\
name = "tiny"
[grid]
shape = [1, 2]
slip = 0.2
initial = [0, 0]
absorbing = [[0, 1]]
[labels]
g = [[0, 1]]
[formulas]
task = "X g"
ids = "F attack"
"""


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "secplan.reports.cli", *args], capture_output=True, text=True, timeout=300)


@pytest.fixture()
def tiny(tmp_path):
    spec = tmp_path / "tiny.toml"
    spec.write_text(SPEC)
    return spec


def test_json_fields_and_values(tiny):
    r = _cli("solve", str(tiny), "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    for key in ("value", "lower", "upper", "certified", "game_states", "product_states", "automaton_states",
                "seconds", "cell_values"):
        assert key in out
    assert out["value"] == pytest.approx(0.8, abs=1e-9)
    assert out["lower"] == pytest.approx(0.8, abs=1e-9) and out["upper"] == pytest.approx(0.8, abs=1e-9)
    assert out["certified"] is True and out["status"] == "certified"
    assert out["certified_states"] == out["product_states"]
    assert np.allclose(out["cell_values"], [[0.8, 1.0]], atol=1e-9)
    assert out["game_states"] == 2 * 21
    assert "secplan solve:" in r.stderr  # progress goes to stderr


def test_formula_override(tiny):
    """GF g: the attacker substitutes W at the left cell forever (blocked, no slip can help:
    both perpendicular moves are blocked too), so the value there is 0; the right cell is 1."""
    out = json.loads(_cli("solve", str(tiny), "--formula", "GF g", "--json").stdout)
    assert np.allclose(out["cell_values"], [[0.0, 1.0]], atol=1e-12)
    assert out["certified"] is True and out["automaton_states"] >= 1


def test_text_summary(tiny):
    r = _cli("solve", str(tiny))
    assert r.returncode == 0, r.stderr
    assert "value at the initial state: 0.800000" in r.stdout
    assert "0.8000 1.0000" in r.stdout
    assert "certified" in r.stdout


def test_bad_formula_exits_2(tiny):
    r = _cli("solve", str(tiny), "--formula", "G (g &", "--json")
    assert r.returncode == 2
    assert "error" in r.stderr


def test_solve_problem_in_process_matches_the_case_study_value():
    """The surveillance case study (paper IDS): the solver finds value 0 from every cell, every
    product state certified (issue 7's independent computation suggested exactly this)."""
    from secplan.reports.commands.solve import solve_problem
    from secplan.verify.problem.problem import load_problem

    out, sol = solve_problem(load_problem("surveillance"))
    assert out["status"] == "certified" and out["certified_states"] == out["product_states"]
    assert out["value"] == 0.0
    assert np.all(np.asarray(out["cell_values"]) == 0.0)


@pytest.mark.requires_stormpy
def test_surveillance_attacker_strategy_holds_every_controller_to_zero_in_storm():
    """Independent of our solver's arithmetic: Storm's Pmax of the original LTL formula in the
    MDP left by the solver's attacker strategy is 0 from every cell (automaton initial)."""
    from secplan.verify.problem.problem import load_problem
    from secplan.verify.solvers import solve_game
    from secplan.verify.storm import check_attacker

    problem = load_problem("surveillance")
    sol = solve_game(problem.product)
    st = check_attacker(problem.product, sol.attacker, problem.objective.text)
    assert st.checked.sum() >= 63
    assert np.max(st.values[st.checked]) <= 1e-9


def test_truncated_automaton_exits_2_naming_the_line(tiny, tmp_path):
    hoa = tmp_path / "cut.hoa"
    hoa.write_text('HOA: v1\nStates: 1\nStart: 0\nAP: 1 "g"\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0\n[0] 0 {0}\n')
    r = _cli("solve", str(tiny), "--automaton", str(hoa))
    assert r.returncode == 2, r.stderr
    assert "HOA line 8: unexpected end of input" in r.stderr and "Traceback" not in r.stderr
