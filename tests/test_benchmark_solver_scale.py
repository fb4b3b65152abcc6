"""``python benchmarks/solver.py --scale``: one small size end to end in a subprocess (fresh
processes per size, the JSON table, Storm's value against L)."""

import importlib.util
import json
import pathlib
import subprocess
import sys

import pytest

pytestmark = pytest.mark.slow
HAS_STORMPY = importlib.util.find_spec("stormpy") is not None
SCRIPT = pathlib.Path(__file__).resolve().parents[1] / "benchmarks" / "solver.py"


def test_scale_mode_one_size_json(tmp_path):
    out = tmp_path / "scale.json"
    cmd = [sys.executable, str(SCRIPT), "--scale", "--sizes", "7x9", "--grids", "surveillance", "--timeout", "300",
           "--json", str(out)] + ([] if HAS_STORMPY else ["--no-storm"])
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=600, check=False)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "product states" in p.stdout and "B/state" in p.stdout
    data = json.loads(out.read_text())
    assert set(data["meta"]["baseline_rss_mb"]) >= {"secplan"}
    assert not list(tmp_path.glob(".tmp-*"))  # the atomic write left no temporary file
    (row,) = data["rows"]
    assert row["grid"] == "surveillance" and row["size"] == "7x9" and row["outcome"] == "ok"
    assert row["status"] == "certified" and row["certified_states"] == row["product_states"] == 14553
    assert "certificate_method" in row
    for k in ("build_s", "solve_s", "eval_s", "eval_q0_s", "induce_s", "peak_rss_mb", "bytes_per_state"):
        assert row[k] > 0, k
    assert row["bytes_per_state"] == row["peak_rss_mb"] * 2**20 / row["product_states"]
    assert row["eval_max_diff_L"] <= 1e-9
    if HAS_STORMPY:
        st = row["storm"]
        assert st["outcome"] == "ok" and st["property"].startswith("Pmin=? [X (")
        assert st["max_diff_L"] <= 1e-8  # Storm's value of the optimal controller is secplan's L
        assert st["build_s"] > 0 and st["check_s"] > 0 and st["peak_rss_mb"] > 0
        assert st["check_over_eval"] == st["check_s"] / row["eval_q0_s"]
        assert row["checked_states"] > 0 and row["storm_states"] >= row["checked_states"]


def test_scale_mode_reports_a_timeout(tmp_path):
    out = tmp_path / "t.json"
    p = subprocess.run([sys.executable, str(SCRIPT), "--scale", "--sizes", "7x9", "--grids", "sequence", "--no-storm",
                        "--timeout", "0.5", "--json", str(out)], capture_output=True, text=True, timeout=300, check=False)
    assert p.returncode == 1 and "Traceback" not in p.stdout + p.stderr
    (row,) = json.loads(out.read_text())["rows"]
    assert row["outcome"] == "timeout" and "timeout in" in p.stdout
