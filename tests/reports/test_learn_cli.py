"""Subprocess smoke tests of ``secplan learn`` with tiny budgets (plus exit codes)."""

import json

import numpy as np
import pytest

from secplan_testkit.cli import secplan


def test_learn_writes_a_strategy_that_evaluate_reads_and_resume_continues(tmp_path):
    out = tmp_path / "run"
    r = secplan("learn", "surveillance", "--preset", "paper", "--episodes", "30", "--steps", "64", "--checkpoints", "2",
                "--seed", "4", "--out", str(out), check=True)
    assert "30 episodes x 64 steps, seed 4" in r.stdout
    for name in ("strategy.npz", "manifest.json", "checkpoint.npz", "checkpoint.json", "curve.npz", "curve.json"):
        assert (out / name).is_file(), name
    curve = json.loads((out / "curve.json").read_text())
    assert curve["episodes"] == [15, 30]
    assert len(curve["cell_certified"][0]) == 7 and len(curve["cell_certified"][0][0]) == 9
    ev = json.loads(secplan("evaluate", "surveillance", "--strategy", str(out), "--json", check=True).stdout)
    # the curve's last point is the certified value of the very strategy that was written
    assert ev["value"] == pytest.approx(curve["certified_at_initial"][-1], abs=1e-9)
    assert np.allclose(np.array(ev["cell_values"], dtype=float), np.array(curve["cell_certified"][-1], dtype=float))
    man = json.loads((out / "checkpoint.json").read_text())
    assert man["seed"] == 4 and man["episode"] == 30 and man["config"]["steps"] == 64
    assert man["automaton"]["hoa"].startswith("HOA: v1")
    # resume to 40 episodes: same table as a fresh 40-episode run
    secplan("learn", "surveillance", "--episodes", "40", "--resume", "--checkpoints", "2", "--seed", "4", "--out", str(out), check=True)
    fresh = tmp_path / "fresh"
    secplan("learn", "surveillance", "--preset", "paper", "--episodes", "40", "--steps", "64", "--checkpoints", "2",
            "--seed", "4", "--out", str(fresh), check=True)
    with np.load(out / "checkpoint.npz") as a, np.load(fresh / "checkpoint.npz") as b:
        assert int(a["episode"][0]) == 40 and np.array_equal(a["values"], b["values"])


def test_learn_certified_preset_writes_both_strategies_and_overrides_one_by_one(tmp_path):
    out = tmp_path / "cert"
    r = secplan("learn", "surveillance", "--episodes", "16", "--steps", "64", "--checkpoints", "1",
                "--alpha-end", "0.01", "--no-counterfactual", "--extract", "lex", "--lex-tau", "0.01",
                "--average-every", "2", "--out", str(out), check=True)
    assert "preset certified, extraction lex" in r.stdout
    for d in (out, out / "greedy"):
        ev = json.loads(secplan("evaluate", "surveillance", "--strategy", str(d), "--json", check=True).stdout)
        assert 0.0 <= ev["value"] <= 1.0
    assert (out / "snapshots.npz").is_file()
    cfg = json.loads((out / "manifest.json").read_text())["extra"]["config"]
    # the preset's fields, the overrides, and the derived schedule numbers
    assert cfg["preset_name"] == "certified" and cfg["anneal"] == "geometric" and cfg["alpha_end"] == 0.01
    assert cfg["counterfactual"] is False and cfg["extract"] == "lex" and cfg["lex_tau"] == 0.01
    assert cfg["average_from"] == 0.75 and cfg["average_every"] == 2
    assert cfg["anneal_episodes_used"] == 16 and cfg["alpha_decay_used"] == pytest.approx((0.5 - 0.01) / 12)
    assert json.loads((out / "greedy" / "manifest.json").read_text())["extra"]["extraction"] == "greedy"


def test_learn_bad_input_exits_2(tmp_path):
    r = secplan("learn", "surveillance", "--episodes", "0", "--out", str(tmp_path / "x"))
    assert r.returncode == 2 and "--episodes" in r.stderr
    r = secplan("learn", "surveillance", "--resume", "--out", str(tmp_path / "none"))
    assert r.returncode == 2 and "nothing to resume" in r.stderr
    r = secplan("learn", "surveillance", "--discounts", "0.9,0.8", "--episodes", "2", "--out", str(tmp_path / "y"))
    assert r.returncode == 2 and "--discounts" in r.stderr
    r = secplan("learn", "no-such-model", "--out", str(tmp_path / "z"))
    assert r.returncode == 2 and "unknown model 'no-such-model'" in r.stderr


def test_resume_with_other_options_names_each_key_that_differs(tmp_path):
    out = tmp_path / "run"
    secplan("learn", "surveillance", "--episodes", "8", "--steps", "32", "--checkpoints", "1", "--out", str(out),
            check=True)
    stored = json.loads((out / "checkpoint.json").read_text())["config"]
    assert stored["alpha_end"] == 0.005  # the certified preset's
    r = secplan("learn", "surveillance", "--episodes", "16", "--steps", "16", "--alpha-end", "0.01", "--resume",
                "--out", str(out))
    assert r.returncode == 2
    assert r.stderr.endswith(f"\nsecplan learn: error: {out / 'checkpoint.json'}: config differs from this run's "
                             "(steps: 32 in the checkpoint, 16 now; alpha_end: 0.005 in the checkpoint, 0.01 now); "
                             "only episodes may change\n")
