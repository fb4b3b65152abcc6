"""The README's end-to-end example runs: stable-baselines3 trains on the Gymnasium environment,
saves the agent, and ``secplan evaluate --policy`` certifies it (skipped without the rl extra)."""

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from secplan.learning.envs import evaluate_policy
from secplan.verify.problem.problem import initial_product_state, load_problem

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "train_sb3.py"

pytestmark = [pytest.mark.slow, pytest.mark.skipif(
    importlib.util.find_spec("stable_baselines3") is None,
    reason="the rl extra is not installed (pip install -e '.[rl]': stable-baselines3 and PyTorch train the "
           "example's agent)",
)]


def test_train_save_and_certify(tmp_path):
    out = tmp_path / "sb3"
    env = dict(os.environ, SECPLAN_SB3_MODEL=str(out / "model.zip"))
    r = subprocess.run([sys.executable, str(EXAMPLE), "--model", "examples/goal_trap.toml", "--attacker", "optimal",
                        "--timesteps", "2048", "--seed", "0", "--out", str(out)],
                       capture_output=True, text=True, timeout=300, cwd=ROOT, env=env)
    assert r.returncode == 0, r.stderr
    assert (out / "model.zip").is_file()
    record = json.loads((out / "training.json").read_text())
    assert record["timesteps"] == 2048 and record["algorithm"] == "PPO"
    r = subprocess.run([sys.executable, "-m", "secplan.reports.cli", "evaluate", "examples/goal_trap.toml",
                        "--policy", "examples/train_sb3.py:greedy", "--json"],
                       capture_output=True, text=True, timeout=300, cwd=ROOT, env=env)
    assert r.returncode == 0, r.stderr
    greedy = json.loads(r.stdout)
    problem = load_problem(ROOT / "examples" / "goal_trap.toml")
    assert greedy["randomised"] is False and greedy["queries"] == int((problem.product.owner == 0).sum())
    # the game value of goal_trap (the README's table) and the gap of this controller to it
    assert greedy["game_value"] == pytest.approx(0.138216, abs=1e-6)
    assert 0.0 <= greedy["value"] <= greedy["game_value"] + 1e-9
    assert greedy["optimality_gap"] == pytest.approx(greedy["game_value"] - greedy["value"], abs=1e-12)
    cells = np.array([[np.nan if v is None else v for v in row] for row in greedy["cell_values"]])
    assert cells.shape == (5, 5) and np.nanmax(cells) <= 1.0

    # the network's own distribution, in process: a randomised policy, never above the game value
    sys.path.insert(0, str(ROOT / "examples"))
    os.environ["SECPLAN_SB3_MODEL"] = str(out / "model.zip")
    try:
        import train_sb3

        n0 = initial_product_state(problem)
        # the command line's number is the library's evaluation of the same greedy policy
        assert evaluate_policy(problem, train_sb3.greedy).values[n0] == pytest.approx(greedy["value"], abs=1e-9)
        ev = evaluate_policy(problem, train_sb3.softmax)
        assert ev.randomised
        assert 0.0 <= ev.values[n0] <= greedy["game_value"] + 1e-9
        assert ev.upper[n0] >= greedy["game_value"] - 1e-9
    finally:
        sys.path.remove(str(ROOT / "examples"))
        os.environ.pop("SECPLAN_SB3_MODEL", None)
        sys.modules.pop("train_sb3", None)
