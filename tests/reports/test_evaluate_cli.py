"""``secplan evaluate``: numbers on a hand-solved grid, strategy files and their errors."""

import json
from pathlib import Path

import numpy as np
import pytest

from secplan.models.game import Owner
from secplan_testkit.cli import secplan
from secplan_testkit.data import data_file

# the hand-solved 1 x 2 grid tests/models/data/tiny_1x2.toml (fixture tiny_spec): always-E is worth
# 0.8, always-N 0.1.


def _problem(spec: Path):
    from secplan.verify.problem.problem import load_problem

    return load_problem(spec)


@pytest.fixture()
def tiny(tiny_spec):
    return tiny_spec, _problem(tiny_spec)


def _write(problem, d, action, attacker=None):
    from secplan.verify.problem.strategy_io import write_strategy

    P = problem.product
    ctrl = np.where(P.owner == Owner.CONTROLLER, action, -1)
    return write_strategy(d, P, ctrl, attacker, model="tiny", formula=problem.objective.text, source="test")


def test_always_east_is_optimal(tiny, tmp_path):
    spec, problem = tiny
    d = _write(problem, tmp_path / "east", 2)
    r = secplan("evaluate", str(spec), "--strategy", str(d), "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["value"] == pytest.approx(0.8, abs=1e-9)
    assert out["lower"] == pytest.approx(0.8, abs=1e-9) and out["upper"] == pytest.approx(0.8, abs=1e-9)
    assert out["certified"] is True
    assert out["optimal"] == pytest.approx(0.8, abs=1e-9)  # the game value (exact solver), by hand
    assert np.allclose(out["cell_values"], [[0.8, 1.0]], atol=1e-9)
    assert out["product_states"] == problem.product.num_states


def test_always_north_has_a_gap(tiny, tmp_path):
    spec, problem = tiny
    d = _write(problem, tmp_path / "north", 0)
    r = secplan("evaluate", str(spec), "--strategy", str(d), "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["value"] == pytest.approx(0.1, abs=1e-9)
    assert out["upper"] == pytest.approx(0.8, abs=1e-9)  # the controller's best reply to "never attack"
    assert out["certified"] is False and out["gap"] == pytest.approx(0.7, abs=1e-9)
    text = secplan("evaluate", str(spec), "--strategy", str(d))
    assert text.returncode == 0 and "0.100000" in text.stdout and "(exact:" in text.stdout
    assert "optimality gap 0.700000" in text.stdout and "certified" not in text.stdout
    assert out["exact"] is True and out["optimality_gap"] == pytest.approx(0.7, abs=1e-9)
    assert out["equilibrium"] is False and out["is_optimal"] is False


def test_file_attacker_is_used(tiny, tmp_path):
    spec, problem = tiny
    P = problem.product
    # an attacker that always substitutes W: every attack makes phi_win true, so U = 1
    att = np.where(P.owner == Owner.ATTACKER, 3, -1)
    d = _write(problem, tmp_path / "eastw", 2, att)
    out = json.loads(secplan("evaluate", str(spec), "--strategy", str(d), "--json").stdout)
    assert out["attacker"] == "file"
    assert out["lower"] == pytest.approx(0.8, abs=1e-9) and out["upper"] == pytest.approx(1.0, abs=1e-9)


def test_roundtrip_and_greedy(tiny, tmp_path):
    from secplan.verify.evaluation import evaluate_controller
    from secplan.verify.problem.strategy_io import greedy_from_values, load_strategy, write_greedy

    _, problem = tiny
    P = problem.product
    low = evaluate_controller(P, np.where(P.owner == Owner.CONTROLLER, 0, -1))
    d = write_greedy(tmp_path / "g", P, low.values, model="tiny", formula=problem.objective.text)
    sf = load_strategy(d, P)
    c, a = greedy_from_values(P, low.values)
    assert np.array_equal(sf.controller, c) and np.array_equal(sf.attacker, a)
    assert sf.manifest["schema"] == "secplan.strategy" and sf.manifest["source"] == "greedy"
    assert sf.manifest["product"]["states"] == P.num_states
    assert sf.manifest["automaton"]["hoa"].startswith("HOA: v1")
    assert sorted(p.name for p in Path(d).iterdir()) == ["manifest.json", "strategy.npz"]


def test_errors_exit_2(tiny, tmp_path):
    spec, problem = tiny
    r = secplan("evaluate", str(spec), "--strategy", str(tmp_path / "nowhere"), "--json")
    assert r.returncode == 2 and "no such strategy directory" in r.stderr
    # a strategy for another model: the case study
    d = _write(problem, tmp_path / "east", 2)
    r = secplan("evaluate", "surveillance", "--strategy", str(d), "--json")
    assert r.returncode == 2 and "game_digest" in r.stderr
    # a different objective on the same grid: the product differs
    r = secplan("evaluate", str(spec), "--formula", "GF g", "--strategy", str(d), "--json")
    assert r.returncode == 2 and "product_digest" in r.stderr
    # broken manifest
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "manifest.json").write_text("{not json")
    (bad / "strategy.npz").write_bytes(b"")
    r = secplan("evaluate", str(spec), "--strategy", str(bad))
    assert r.returncode == 2 and "manifest.json: not valid JSON: line 1" in r.stderr
    # a manifest without its archive, then a broken archive
    good = _write(problem, tmp_path / "good", 2)
    (good / "strategy.npz").unlink()
    r = secplan("evaluate", str(spec), "--strategy", str(good))
    assert r.returncode == 2 and "missing strategy.npz" in r.stderr
    (good / "strategy.npz").write_bytes(b"PK\x03\x04 not really a zip")
    r = secplan("evaluate", str(spec), "--strategy", str(good))
    assert r.returncode == 2 and "strategy.npz: not a readable numpy archive" in r.stderr
    # out-of-range choice inside the archive
    from secplan.verify.problem.strategy_io import load_strategy

    np.savez(d / "strategy.npz", controller=np.full(problem.product.num_states, 7))
    with pytest.raises(ValueError, match=r"strategy.npz: controller strategy at product state \d+ \(game state"):
        load_strategy(d, problem.product)


def test_prism_model_without_cells(tmp_path):
    """tests/models/data/two_players.smg with GF goal: north reaches goal with 3/4 unless the
    intruder blocks the remaining 1/4 (it does): 0.75, the game value; no cells."""
    from secplan.verify.problem.problem import load_problem
    from secplan.verify.problem.strategy_io import write_strategy

    smg = data_file("two_players.smg")
    problem = load_problem(smg, formula="GF goal")
    P = problem.product
    north = np.where(P.owner == Owner.CONTROLLER, 0, -1)
    d = write_strategy(tmp_path / "n", P, north, model="two_players", formula="GF goal")
    r = secplan("evaluate", smg, "--formula", "GF goal", "--strategy", str(d), "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["value"] == pytest.approx(0.75, abs=1e-9) and out["certified"] is True
    assert out["cell_values"] is None
