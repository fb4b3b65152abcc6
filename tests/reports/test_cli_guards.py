"""The documented options work, bad numbers and damaged files give exit 2 naming the
option or file, and no command writes over another run (in-process, ``secplan.reports.cli.main``)."""

import importlib
import json
import os
import stat

import pytest

from secplan.reports.cli import main

REPRODUCE = importlib.import_module("secplan.reports.reproduce")

TINY = ["--episodes", "4", "--steps", "8", "--checkpoints", "1"]


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


def _no_model_loading(monkeypatch):
    """Make ``reproduce`` fail the test if it loads (translates, builds, solves) anything."""
    def load_problem(*args, **kwargs):
        raise AssertionError("reproduce loaded the model before refusing --out")

    monkeypatch.setattr(REPRODUCE, "load_problem", load_problem)


def test_anneal_from_with_anneal_episodes_learns(tmp_path, capsys):
    """Regression: the documented option always failed (the config was validated before the annealing
    length was filled in)."""
    out = tmp_path / "run"
    code, _, err = _run(capsys, "learn", "surveillance", *TINY, "--preset", "paper", "--anneal-from", "0.9,0.9,0.5",
                        "--anneal-episodes", "2", "--out", str(out))
    assert code == 0, err
    cfg = json.loads((out / "checkpoint.json").read_text())["config"]
    assert cfg["anneal_episodes"] == 2 and cfg["anneal_from"]["gamma"] == 0.9
    # the paper preset without --anneal-episodes: half the episodes
    code, _, err = _run(capsys, "learn", "surveillance", *TINY, "--preset", "paper", "--anneal-from", "0.9,0.9,0.5",
                        "--out", str(tmp_path / "half"))
    assert code == 0, err
    assert json.loads((tmp_path / "half" / "checkpoint.json").read_text())["config"]["anneal_episodes"] == 2


def test_anneal_episodes_alone_names_the_missing_option(tmp_path, capsys):
    code, _, err = _run(capsys, "learn", "surveillance", *TINY, "--preset", "paper", "--anneal-episodes", "2",
                        "--out", str(tmp_path / "r"))
    assert code == 2 and "--anneal-episodes" in err and "--anneal-from" in err


@pytest.mark.parametrize("flag", ["--steps", "--episodes", "--checkpoints", "--seed", "--anneal-episodes"])
@pytest.mark.parametrize("value", [str(2**63), str(10**40), "-1"])
def test_integers_outside_int64_name_the_option(tmp_path, capsys, flag, value):
    """Regressions: seeds beyond int64 (a numba TypingError traceback) and ``--seed -1``."""
    extra = ["--anneal-from", "0.9,0.9,0.5"] if flag == "--anneal-episodes" else []
    argv = ["learn", "surveillance", *TINY, *extra, flag, value, "--out", str(tmp_path / "r")]
    code, _, err = _run(capsys, *argv)
    assert code == 2 and err.count("\n") == 1 and flag in err, err
    assert not (tmp_path / "r").exists()


def test_discounts_outside_the_unit_interval_are_refused(tmp_path, capsys):
    """Regression: ``--discounts 1,1,1`` was accepted silently."""
    code, _, err = _run(capsys, "learn", "surveillance", *TINY, "--discounts", "1,1,1", "--out", str(tmp_path / "r"))
    assert code == 2 and "--discounts" in err


def _learn(capsys, out, *extra):
    return _run(capsys, "learn", "surveillance", *TINY, "--out", str(out), *extra)


def test_learn_refuses_a_folder_with_another_run_unless_resume_or_force(tmp_path, capsys):
    """Regression: ``learn`` without ``--resume`` started over next to the old strategy files."""
    out = tmp_path / "run"
    assert _learn(capsys, out)[0] == 0
    before = (out / "strategy.npz").read_bytes()
    code, _, err = _learn(capsys, out, "--seed", "3")
    assert code == 2 and "--out" in err and "strategy.npz" in err and "--resume" in err and "--force" in err
    assert (out / "strategy.npz").read_bytes() == before
    code, _, err = _learn(capsys, out, "--seed", "3", "--force")
    assert code == 0, err
    assert json.loads((out / "checkpoint.json").read_text())["seed"] == 3
    # a folder with unrelated files only is fine
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    assert _learn(capsys, other)[0] == 0 and (other / "notes.txt").read_text() == "mine"


def test_out_below_a_regular_file_says_so(tmp_path, capsys):
    """Regression: "File exists" when the parent is a regular file."""
    (tmp_path / "f").write_text("x")
    code, _, err = _learn(capsys, tmp_path / "f" / "run")
    assert code == 2 and "--out" in err and "is a file, not a folder" in err and "File exists" not in err


@pytest.mark.parametrize("damage", ["truncate-npz", "garbage-npz", "json-object", "json-list", "not-json"])
def test_resume_from_a_damaged_checkpoint_names_the_file(tmp_path, capsys, damage):
    """Regression: ``--resume`` from a truncated or corrupted checkpoint gave a traceback."""
    out = tmp_path / "run"
    assert _learn(capsys, out)[0] == 0
    npz, js = out / "checkpoint.npz", out / "checkpoint.json"
    if damage == "truncate-npz":
        npz.write_bytes(npz.read_bytes()[:200])
    elif damage == "garbage-npz":
        npz.write_bytes(b"PK\x03\x04" + os.urandom(300))
    elif damage == "json-object":
        js.write_text('{"a": 1}')
    elif damage == "json-list":
        js.write_text("[1, 2]")
    else:
        js.write_bytes(b"\xff\xfe{")
    code, _, err = _run(capsys, "learn", "surveillance", "--resume", "--episodes", "8", "--out", str(out))
    assert code == 2, err
    assert ("checkpoint.npz" if "npz" in damage else "checkpoint.json") in err.splitlines()[-1]


def test_outputs_get_the_umask_permissions(tmp_path, capsys):
    """Regression: every output was mode 0600 (``tempfile.mkstemp``) whatever the umask."""
    old = os.umask(0o022)
    try:
        assert _learn(capsys, tmp_path / "run")[0] == 0
    finally:
        os.umask(old)
    written = sorted((tmp_path / "run").rglob("*"))
    assert any(f.is_dir() for f in written) and sum(f.is_file() for f in written) >= 6
    for f in written:
        assert stat.S_IMODE(f.stat().st_mode) == (0o755 if f.is_dir() else 0o644), f.name


@pytest.mark.parametrize("backend", ["own", "spot"])
@pytest.mark.parametrize("text", ["F !" * 300 + "a", "X " * 600 + "a", "a & " * 30000 + "a"])
def test_translate_deep_or_huge_formula_is_an_input_error(capsys, backend, text):
    """Regressions: more than about 500 chained prefix operators gave a RecursionError traceback (and
    Spot segfaulted on a 100 KB formula); the formula was echoed whole."""
    code, out, err = _run(capsys, "translate", text, "--backend", backend)
    assert code == 2 and out == ""
    if "Spot" not in err:  # without Spot installed: the limits still come first
        assert "nested at most 300 deep" in err or "at most 20000 characters" in err
    assert len(err) < 400


def test_solve_formula_too_deep_is_an_input_error(capsys):
    code, _, err = _run(capsys, "solve", "surveillance", "--formula", "X " * 400 + "b")
    assert code == 2 and "nested at most 300 deep" in err and len(err) < 400


@pytest.mark.parametrize("command", ["reproduce"])
def test_no_automaton_hint_for_commands_without_that_option(tmp_path, capsys, command):
    """Regression: "give one with --formula or an automaton with --automaton" was offered to
    commands that reject --automaton."""
    model = tmp_path / "m.prism"
    model.write_text("smg\nplayer p\n  [a]\nendplayer\nmodule m\n  s : [0..1] init 0;\n  [a] s=0 -> (s'=1);\nendmodule\n")
    extra = {"learn": ["--out", str(tmp_path / "o")], "evaluate": ["--strategy", str(tmp_path)],
             "reproduce": ["--out", str(tmp_path / "o")]}[command]
    code, _, err = _run(capsys, command, str(model), *extra)
    assert code == 2 and "--formula" in err and "--automaton" not in err


def test_learn_rate_in_the_summary_is_the_progress_bar_rate(tmp_path, capsys):
    """Regression: the bar's steps/s (last chunk) disagreed with the summary's (whole run)."""
    code, out, err = _learn(capsys, tmp_path / "run")
    assert code == 0 and "(the progress bar's rate;" in out


TINY_SPEC = """name = "tiny"
[grid]
shape = [3, 4]
initial = [2, 0]
[labels]
g = [[0, 3]]
[formulas]
task = "GF g"
"""


def test_reproduce_refuses_another_report_before_any_work_and_force_replaces_it(tmp_path, capsys, monkeypatch):
    """Regressions: an interrupted reproduce into an existing report left the old index.html beside
    runs of another formula; --out was checked only after solving (the refusal comes before the
    model is loaded)."""
    spec = tmp_path / "tiny.toml"
    spec.write_text(TINY_SPEC)
    out = tmp_path / "report"
    (out / "runs" / "seed-0").mkdir(parents=True)
    (out / "index.html").write_text("old report")
    (out / "runs" / "seed-0" / "strategy.npz").write_bytes(b"old")
    with monkeypatch.context() as patch:
        _no_model_loading(patch)
        code, _, err = _run(capsys, "reproduce", str(spec), "--seeds", "0", "--out", str(out))
    assert code == 2 and "holds a report" in err and "index.html" in err and "--force" in err
    assert (out / "index.html").read_text() == "old report"
    code, _, err = _run(capsys, "reproduce", str(spec), "--seeds", "0", "--force", "--out", str(out))
    assert code == 0, err
    assert "old report" not in (out / "index.html").read_text() and not (out / "runs").exists()


def test_reproduce_out_below_a_file_is_refused_before_solving(tmp_path, capsys, monkeypatch):
    (tmp_path / "f").write_text("x")
    _no_model_loading(monkeypatch)
    code, _, err = _run(capsys, "reproduce", "sequence", "--out", str(tmp_path / "f" / "r"))
    assert code == 2 and "is a file, not a folder" in err


def test_write_errors_name_the_file_not_the_temporary_one(tmp_path, monkeypatch):
    """Regression: errors showed ``.tmp-XXXX-name`` paths."""
    import errno

    from secplan import files as mio

    def refuse(src, dst):
        raise OSError(errno.EACCES, "Permission denied", src)

    monkeypatch.setattr(mio.os, "replace", refuse)
    target = tmp_path / "out.json"
    with pytest.raises(OSError) as info:
        mio.write_atomic(target, "{}")
    assert str(target) in str(info.value) and ".tmp-" not in str(info.value)
    assert not list(tmp_path.iterdir())  # and the temporary file is gone
    (tmp_path / "file").write_text("x")
    with pytest.raises(NotADirectoryError, match="a file is in the way"):
        mio.write_atomic(tmp_path / "file" / "x.json", "{}")
