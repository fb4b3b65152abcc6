"""``secplan solve``: hand-solved grids through the command line, fields, text output, errors."""

import json

import numpy as np
import pytest

from secplan_testkit.cli import secplan

# tiny_spec (tests/conftest.py): the hand-solved 1 x 2 grid tests/models/data/tiny_1x2.toml; the
# controller's best is E, worth 0.8.


def test_json_fields_and_values(tiny_spec):
    r = secplan("solve", str(tiny_spec), "--json")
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


def test_formula_override(tiny_spec):
    """GF g: the attacker substitutes W at the left cell forever (blocked, no slip can help:
    both perpendicular moves are blocked too), so the value there is 0; the right cell is 1."""
    out = json.loads(secplan("solve", str(tiny_spec), "--formula", "GF g", "--json").stdout)
    assert np.allclose(out["cell_values"], [[0.0, 1.0]], atol=1e-12)
    assert out["certified"] is True and out["automaton_states"] >= 1


def test_text_summary(tiny_spec):
    r = secplan("solve", str(tiny_spec))
    assert r.returncode == 0, r.stderr
    assert "value at the initial state: 0.800000" in r.stdout
    assert "0.8000 1.0000" in r.stdout
    assert "certified" in r.stdout


def test_bad_formula_exits_2(tiny_spec):
    r = secplan("solve", str(tiny_spec), "--formula", "G (g &", "--json")
    assert r.returncode == 2
    # the message names the option, the column and the formula
    assert "error: formula (--formula): column 7: expected a formula" in r.stderr and "'G (g &'" in r.stderr
    assert "Traceback" not in r.stderr


def test_solve_problem_in_process_matches_the_case_study_value():
    """The surveillance case study (paper IDS): the solver finds value 0 from every cell, every
    product state certified."""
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


def test_truncated_automaton_exits_2_naming_the_line(tiny_spec, tmp_path):
    hoa = tmp_path / "cut.hoa"
    hoa.write_text('HOA: v1\nStates: 1\nStart: 0\nAP: 1 "g"\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0\n[0] 0 {0}\n')
    r = secplan("solve", str(tiny_spec), "--automaton", str(hoa))
    assert r.returncode == 2, r.stderr
    assert "HOA line 8: unexpected end of input" in r.stderr and "Traceback" not in r.stderr
