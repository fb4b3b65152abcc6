"""No data lost: ``secplan sweep --out`` refuses a folder that holds another spec's sweep, another
kind of run or files it did not write, unless ``--resume`` (the same plan) or ``--force``; a start
that fails leaves nothing behind; and every command that writes refuses an unwritable ``--out``
before any work, naming ``--out`` and the path (in-process, ``secplan.reports.cli.main``; the
sweeps run inline, without a Dask cluster)."""

from __future__ import annotations

import importlib
import json
from pathlib import Path

import pytest

from secplan.reports.cli import main
from secplan.reports.studies import executor

SWEEP = importlib.import_module("secplan.reports.commands.sweep")
LEARN = importlib.import_module("secplan.reports.commands.learn")
SHOW = importlib.import_module("secplan.reports.commands.show")
REPRODUCE = importlib.import_module("secplan.reports.reproduce")

TINY = (Path(__file__).resolve().parents[1] / "models" / "data" / "tiny_3x4.toml").read_text()


def _spec(name: str, episodes: int) -> str:
    return (f'name = "{name}"\nseeds = 1\ncheckpoints = 1\nmodels = ["tiny.toml"]\n[grid]\npreset = "paper"\n'
            f"episodes = {episodes}\nsteps = 16\n")


@pytest.fixture
def here(tmp_path, monkeypatch):
    """A folder with the tiny grid and two sweep specs (``a.toml``: 4 episodes, ``b.toml``: 8); the
    sweep command runs its tasks inline."""
    (tmp_path / "tiny.toml").write_text(TINY)
    (tmp_path / "a.toml").write_text(_spec("a", 4))
    (tmp_path / "b.toml").write_text(_spec("b", 8))
    real = executor.run_tasks
    monkeypatch.setattr(SWEEP, "run_tasks", lambda tasks, **kw: real(tasks, solves=kw["solves"], inline=True))
    return tmp_path


def _run(capsys, *argv) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


def _tree(d: Path) -> dict[str, bytes]:
    """Every file under ``d`` with its bytes (what must not change)."""
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


def _rows(csv: Path) -> list[str]:
    return csv.read_text().splitlines()[1:]


def test_a_sweep_of_another_spec_is_refused_and_kept(here, capsys):
    out = here / "study"
    assert _run(capsys, "sweep", here / "a.toml", "--out", out)[0] == 0
    before = _tree(out)
    code, _, err = _run(capsys, "sweep", here / "b.toml", "--out", out)
    assert code == 2
    assert f"--out {out}: holds a sweep of spec 'a'" in err and "plan.json: 1 tasks, 0 of them among the 1" in err
    assert "--force" in err
    code, _, err = _run(capsys, "sweep", here / "b.toml", "--out", out, "--resume")
    assert code == 2 and "--resume" in err and "holds a sweep of spec 'a'" in err and "not this sweep" in err
    assert _tree(out) == before


def test_the_same_spec_needs_resume_and_resume_skips_the_finished_tasks(here, capsys):
    out = here / "study"
    assert _run(capsys, "sweep", here / "a.toml", "--out", out)[0] == 0
    before = _tree(out)
    code, _, err = _run(capsys, "sweep", here / "a.toml", "--out", out)
    assert code == 2 and "holds this sweep (spec 'a'" in err and "1 of 1 tasks finished" in err
    assert "use --resume to continue it or --force to replace it" in err
    assert _tree(out) == before
    code, stdout, err = _run(capsys, "sweep", here / "a.toml", "--out", out, "--resume")
    assert code == 0, err
    assert "tasks: 0 ran, 1 skipped" in stdout
    run = next((out / "runs").iterdir())
    assert (run / "result.json").read_bytes() == before[f"runs/{run.name}/result.json"]


def test_resume_extends_a_sweep_whose_tasks_this_spec_holds(here, capsys):
    """One seed, then two: the first seed's task is skipped, and the table has both rows."""
    out = here / "study"
    assert _run(capsys, "sweep", here / "a.toml", "--out", out)[0] == 0
    first = _rows(out / "results.csv")
    (here / "a2.toml").write_text(_spec("a2", 4).replace("seeds = 1", "seeds = 2"))
    code, _, err = _run(capsys, "sweep", here / "a2.toml", "--out", out)
    assert code == 2 and "holds a sweep of spec 'a'" in err and "1 tasks, all among the 2 of this spec" in err
    assert "use --resume to extend it" in err
    code, stdout, err = _run(capsys, "sweep", here / "a2.toml", "--out", out, "--resume")
    assert code == 0, err
    assert "tasks: 1 ran, 1 skipped" in stdout
    rows = _rows(out / "results.csv")
    assert len(rows) == 2 and first[0].rsplit(",", 2)[0] in [r.rsplit(",", 2)[0] for r in rows]
    # and back: the one-seed spec is not the two-seed sweep (its second task would be dropped)
    code, _, err = _run(capsys, "sweep", here / "a.toml", "--out", out, "--resume")
    assert code == 2 and "2 tasks, 1 of them among the 1 of this spec" in err


def test_force_replaces_the_sweep_and_keeps_other_files(here, capsys):
    out = here / "study"
    assert _run(capsys, "sweep", here / "a.toml", "--out", out)[0] == 0
    old_run = next((out / "runs").iterdir()).name
    (out / "notes.txt").write_text("mine")
    code, stdout, err = _run(capsys, "sweep", here / "b.toml", "--out", out, "--force")
    assert code == 0, err
    assert "tasks: 1 ran, 0 skipped" in stdout
    assert json.loads((out / "plan.json").read_text())["name"] == "b"
    assert [r.name for r in (out / "runs").iterdir()] != [old_run] and not (out / "runs" / old_run).exists()
    rows = _rows(out / "results.csv")
    assert len(rows) == 1 and ",8," in rows[0]  # the 8-episode task of b.toml
    assert (out / "notes.txt").read_text() == "mine"


def test_force_with_resume_is_refused(here, capsys):
    code, _, err = _run(capsys, "sweep", here / "a.toml", "--out", here / "s", "--force", "--resume")
    assert code == 2 and "--force and --resume: choose one" in err
    assert not (here / "s").exists()


def test_a_reproduce_report_is_refused_and_kept(here, capsys):
    report = here / "report"
    assert _run(capsys, "reproduce", here / "tiny.toml", "--seeds", "0", "--out", report)[0] == 0
    before = _tree(report)
    code, _, err = _run(capsys, "sweep", here / "a.toml", "--out", report)
    assert code == 2
    assert f"--out {report}: holds a reproduce report (figures, index.html, index.md, manifest.json" in err
    assert _tree(report) == before


def test_a_learning_run_is_refused_and_kept(here, capsys):
    run = here / "run"
    assert _run(capsys, "learn", here / "tiny.toml", "--episodes", "2", "--steps", "4", "--checkpoints", "1",
                "--out", run)[0] == 0
    before = _tree(run)
    code, _, err = _run(capsys, "sweep", here / "a.toml", "--out", run)
    assert code == 2 and f"--out {run}: holds a learning run (checkpoint.json, checkpoint.npz" in err
    assert _tree(run) == before


def test_files_not_written_by_sweep_are_refused_unless_force(here, capsys):
    out = here / "thesis"
    out.mkdir()
    (out / "thesis.tex").write_text("\\begin{document}")
    (out / "notes.txt").write_text("notes")
    code, _, err = _run(capsys, "sweep", here / "a.toml", "--out", out)
    assert code == 2
    assert f"--out {out}: holds 2 files not written by secplan sweep (notes.txt, thesis.tex)" in err
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "thesis.tex"]
    code, _, err = _run(capsys, "sweep", here / "a.toml", "--out", out, "--resume")
    assert code == 2 and "--resume" in err and "no plan.json" in err
    assert _run(capsys, "sweep", here / "a.toml", "--out", out, "--force")[0] == 0
    assert len(_rows(out / "results.csv")) == 1
    assert (out / "thesis.tex").read_text() == "\\begin{document}" and (out / "notes.txt").read_text() == "notes"


def test_resume_of_a_new_folder_is_refused(here, capsys):
    code, _, err = _run(capsys, "sweep", here / "a.toml", "--out", here / "new", "--resume")
    assert code == 2 and "--resume" in err and "holds no sweep to continue" in err
    assert not (here / "new").exists()


@pytest.mark.parametrize("damage", ["model", "spec"])
def test_a_spec_or_model_that_fails_leaves_nothing(here, capsys, damage):
    if damage == "model":
        (here / "a.toml").write_text(_spec("a", 4).replace("tiny.toml", "missing.toml"))
    else:
        (here / "a.toml").write_text(_spec("a", 4) + "colour = 1\n")
    out = here / "new" / "study"
    code, _, err = _run(capsys, "sweep", here / "a.toml", "--out", out)
    assert code == 2 and "a.toml" in err
    assert not (here / "new").exists()


def test_a_start_that_fails_before_any_task_leaves_nothing(here, capsys, monkeypatch):
    """Like a scheduler address that nothing listens on (distributed raises an OSError after
    its connect timeout): no plan.json, no folder."""
    def no_scheduler(tasks, **kw):
        raise OSError("Timed out trying to connect to tcp://127.0.0.1:1 after 30 s")

    monkeypatch.setattr(SWEEP, "run_tasks", no_scheduler)
    out = here / "new" / "study"
    code, _, err = _run(capsys, "sweep", here / "a.toml", "--out", out, "--scheduler", "tcp://127.0.0.1:1")
    assert code == 2 and "--scheduler tcp://127.0.0.1:1: cannot connect: Timed out trying to connect" in err
    assert not (here / "new").exists()
    # into an existing empty folder: the folder stays, empty
    (here / "empty").mkdir()
    assert _run(capsys, "sweep", here / "a.toml", "--out", here / "empty")[0] == 2
    assert list((here / "empty").iterdir()) == []


def test_an_address_dask_cannot_parse_leaves_nothing_and_names_scheduler(here, capsys, monkeypatch):
    """The real executor (audit W15: it left plan.json behind): exit 2 naming --scheduler."""
    monkeypatch.setattr(SWEEP, "run_tasks", executor.run_tasks)
    out = here / "new" / "study"
    code, _, err = _run(capsys, "sweep", here / "a.toml", "--out", out, "--scheduler", "notanaddress")
    assert code == 2 and "--scheduler notanaddress: cannot connect: missing port number" in err
    assert not (here / "new").exists()


def _must_not_run(what: str):
    def fail(*args, **kwargs):
        raise AssertionError(f"{what} ran before --out was checked")

    return fail


def _writing_commands(here: Path, out: str) -> dict[str, list[str]]:
    tiny = str(here / "tiny.toml")
    return {
        "learn": ["learn", tiny, "--episodes", "2", "--steps", "4", "--out", out],
        "reproduce": ["reproduce", tiny, "--seeds", "0", "--out", out],
        "sweep": ["sweep", str(here / "a.toml"), "--out", out],
        "show": ["show", tiny, "--out", out + ".png"],
    }


@pytest.mark.parametrize("command", ["learn", "reproduce", "sweep", "show"])
@pytest.mark.parametrize("where", ["below a file", "proc"])
def test_an_unwritable_out_is_refused_before_any_work(here, capsys, monkeypatch, command, where):
    """Below a regular file, and in ``/proc`` (where even root cannot create a file): exit 2,
    naming --out and the path, before the model (or the spec) is loaded."""
    if where == "proc" and not Path("/proc/self").is_dir():
        pytest.skip("no /proc here")
    monkeypatch.setattr(LEARN, "problem_from_args", _must_not_run("learn's model loading"))
    monkeypatch.setattr(REPRODUCE, "load_problem", _must_not_run("reproduce's model loading"))
    monkeypatch.setattr(SWEEP, "load_sweep_spec", _must_not_run("sweep's spec loading"))
    monkeypatch.setattr(SHOW, "load_model", _must_not_run("show's model loading"))
    (here / "afile").write_text("x")
    out = str(here / "afile" / "sub") if where == "below a file" else "/proc/secplan-test/sub"
    argv = _writing_commands(here, out)[command]
    code, stdout, err = _run(capsys, *argv)
    path = argv[argv.index("--out") + 1]
    assert code == 2, err
    assert err.startswith(f"secplan {command}: error: --out {path}: ")
    if where == "below a file":
        assert f"is inside {here / 'afile'}, which is a file, not a folder" in err
    else:
        assert "cannot be written: no file can be created in /proc" in err
    assert stdout == "" and (here / "afile").read_text() == "x"


def test_reproduce_and_learn_name_the_run_of_another_command(here, capsys, monkeypatch):
    """Regression (audit R6): reproduce into a learning run said it 'holds a report (manifest.json)'."""
    monkeypatch.setattr(REPRODUCE, "load_problem", _must_not_run("reproduce's model loading"))
    run = here / "run"
    assert _run(capsys, "learn", here / "tiny.toml", "--episodes", "2", "--steps", "4", "--checkpoints", "1",
                "--out", run)[0] == 0
    code, _, err = _run(capsys, "reproduce", here / "tiny.toml", "--out", run)
    assert code == 2 and f"--out {run}: holds a learning run (checkpoint.json, checkpoint.npz" in err
    study = here / "study"
    assert _run(capsys, "sweep", here / "a.toml", "--out", study)[0] == 0
    code, _, err = _run(capsys, "learn", here / "tiny.toml", "--out", study)
    assert code == 2 and f"--out {study}: holds a sweep (exact, figures, index.html" in err
