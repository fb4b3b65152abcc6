"""``--json``, ``--quiet`` and ``--verbose`` on every command (issue 26 item 3, docs/cli.md §3):
``--json`` prints one JSON object and nothing else on stdout; ``--quiet`` leaves stderr empty;
the default says a few lines at most; ``--verbose`` says more."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from secplan_testkit.cli import secplan
from secplan_testkit.data import data_file

TINY_TEXT = data_file("tiny_hazard_3x4.toml").read_text()
"""A 3 x 4 grid with one obstacle: 11 free cells, so 11 controller states."""


@pytest.fixture(scope="module")
def TINY(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("flags") / "tiny.toml"
    path.write_text(TINY_TEXT)
    return path


def _one_object(stdout: str) -> dict:
    """The JSON object that is the whole of stdout (json.loads refuses anything after it)."""
    obj = json.loads(stdout)
    assert isinstance(obj, dict)
    return obj


def test_show_json(tmp_path, TINY):
    png = tmp_path / "tiny.png"
    r = secplan("show", TINY, "--json", "--out", png, check=True)
    obj = _one_object(r.stdout)
    assert (obj["grid"]["rows"], obj["grid"]["columns"]) == (3, 4)
    assert obj["grid"]["obstacles"] == [[1, 1]]
    assert obj["controller_states"] == 3 * 4 - 1
    assert obj["picture"] == str(png) and png.stat().st_size > 0
    assert r.stderr == ""


def test_translate_json_is_format_json():
    a = secplan("translate", "GF a", "--json", check=True)
    b = secplan("translate", "GF a", "--format", "json", check=True)
    assert a.stdout == b.stdout
    obj = _one_object(a.stdout)
    assert obj["ap"] == ["a"] and obj["states"] >= 1
    r = secplan("translate", "GF a", "--json", "--format", "hoa")
    assert r.returncode == 2 and "--json and --format hoa" in r.stderr
    v = secplan("translate", "GF a", "--verbose", check=True)
    assert "Rabin pair" in v.stderr and v.stdout.startswith("HOA: v1")


def test_solve_quiet_default_verbose(TINY):
    quiet = secplan("solve", TINY, "--quiet", "--json", check=True)
    assert quiet.stderr == ""
    value = _one_object(quiet.stdout)["value"]
    default = secplan("solve", TINY, "--json", check=True)
    assert _one_object(default.stdout)["value"] == value  # the same result, however much is said
    assert 1 <= len(default.stderr.splitlines()) <= 3, default.stderr
    verbose = secplan("solve", TINY, "--verbose", "--json", check=True)
    assert "level 1/" in verbose.stderr
    assert len(verbose.stderr.splitlines()) > len(default.stderr.splitlines())
    r = secplan("solve", TINY, "--quiet", "--verbose")
    assert r.returncode == 2 and "not allowed with argument" in r.stderr


def test_ids_analysis_json_and_quiet():
    r = secplan("ids-analysis", "--window", "2", "--max-anomalies", "0", "--p", "0.5", "--json", "--quiet", check=True)
    obj = _one_object(r.stdout)
    # one window of 2 steps without any anomaly: 0.5^2, so an alarm with probability 0.75
    assert abs(obj["false_alarm_probability"] - 0.75) < 1e-12
    assert r.stderr == ""


def test_learn_json_and_quiet(tmp_path, TINY):
    out = tmp_path / "run"
    r = secplan("learn", TINY, "--episodes", "16", "--steps", "32", "--out", out, "--json", "--quiet", check=True)
    assert r.stderr == ""
    obj = _one_object(r.stdout)
    assert obj["strategy"] == str(out) and (out / "strategy.npz").is_file()
    assert (obj["episodes"], obj["steps"], obj["seed"], obj["preset"]) == (16, 32, 0, "certified")
    assert obj["kernel_steps"] == 16 * 32
    assert set(obj["worst_case"]) == {obj["extract"], "greedy"}
    assert all(0.0 <= v <= 1.0 for v in obj["worst_case"].values())
    v = secplan("learn", TINY, "--episodes", "16", "--steps", "32", "--out", out, "--force", "--verbose", check=True)
    assert "secplan learn: configuration: " in v.stderr and '"episodes": 16' in v.stderr


SPEC = """\
name = "flags"
seeds = 1
checkpoints = 2
models = ["tiny.toml"]
[grid]
preset = ["certified"]
episodes = [16]
steps = 64
"""


def test_sweep_json(tmp_path):
    (tmp_path / "tiny.toml").write_text(TINY_TEXT)
    (tmp_path / "sweep.toml").write_text(SPEC)
    out = tmp_path / "out"
    r = secplan("sweep", tmp_path / "sweep.toml", "--out", out, "--workers", "1", "--json", "--quiet", check=True)
    obj = _one_object(r.stdout)
    assert (obj["tasks"], obj["ran"], obj["skipped"], obj["failed"]) == (1, 1, 0, 0)
    assert obj["results"] == str(out / "results.csv") and (out / "results.csv").is_file()
    assert obj["report"] == str(out / "index.html") and len(obj["rows"]) == 1
    assert obj["rows"][0]["model"].startswith("tiny.toml") and obj["rows"][0]["ran"] == 1 and obj["failures"] == []
    assert "secplan sweep:" not in r.stderr


def test_reproduce_json_and_quiet(tmp_path, TINY):
    out = tmp_path / "report"
    r = secplan("reproduce", TINY, "--seeds", "1", "--out", out, "--json", "--quiet", check=True)
    obj = _one_object(r.stdout)
    assert "secplan reproduce:" not in r.stderr
    assert obj["report"] == str(out / "index.html") and (out / "index.html").is_file()
    assert all(Path(p).is_file() for p in obj["paths"].values())
    solved = _one_object(secplan("solve", TINY, "--json", "--quiet", check=True).stdout)
    assert obj["game_value"] == solved["value"] and obj["exact"] is solved["exact"]
    assert [p["name"] for p in obj["learned"]] == ["learned, seed 0"]
    assert obj["storm"]["status"] in ("agrees", "disagrees", "skipped", "timed out", "failed")
