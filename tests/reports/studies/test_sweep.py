"""``secplan sweep`` on a real Dask ``LocalCluster``: 1 and 2 workers give the same results, a
killed worker changes nothing, resume skips finished tasks and restarts unfinished ones, a
failing task does not stop the others, seeds do not depend on order, spec errors name lines."""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import logging
import os
import shutil
import signal
import threading
import time
from pathlib import Path

import psutil
import pytest
from secplan_testkit.data import data_file
from dask.distributed import Client, LocalCluster

from secplan.reports.studies import (
    WALL_COLUMNS,
    loads_sweep_spec,
    load_sweep_spec,
    plan_sweep,
    result_rows,
    run_tasks,
)
from secplan.learning.run import LearningResult, learn
from secplan.models.model import ModelError
from secplan.models.spec import SpecError
from secplan.reports.commands import sweep as sweep_command
from secplan.reports.studies import executor, worker
from secplan.reports.cli import main
from secplan.reports.render import render_csv, Table

pytestmark = pytest.mark.slow

TINY = data_file("tiny_hazard_3x4.toml").read_text() + 'ids = "F(anomaly & X anomaly & X X attack)"\n'

SPEC = """\
name = "test"
seeds = 2
checkpoints = 2
models = ["tiny.toml"]
[grid]
preset = ["paper", "certified"]
episodes = [16, 32]
steps = 128
"""


def _strip_wall(csv_text: str) -> str:
    """results.csv without its wall-time columns (the last two)."""
    lines = csv_text.splitlines()
    head = lines[0].split(",")
    assert tuple(head[-len(WALL_COLUMNS):]) == WALL_COLUMNS
    return "\n".join(",".join(line.split(",")[: -len(WALL_COLUMNS)]) for line in lines) + "\n"


def _sweep(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(["sweep", *argv])
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("sweep")
    (d / "tiny.toml").write_text(TINY)
    (d / "sweep.toml").write_text(SPEC)
    return d


@pytest.fixture(scope="module")
def reference(study) -> str:
    """The sweep on one worker, through the command: its results.csv."""
    rc, out, err = _sweep(str(study / "sweep.toml"), "--out", str(study / "one"), "--workers", "1")
    assert rc == 0, out + err
    assert "8 ran, 0 skipped" in out and "8/8 done" in err
    for name in ("results.csv", "index.html", "index.md", "manifest.json", "plan.json", "figures/value_vs_budget.png"):
        assert (study / "one" / name).is_file(), name
    return (study / "one" / "results.csv").read_text()


@pytest.fixture(scope="module")
def client():
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as c:
        yield c


def _children() -> list[psutil.Process]:
    return [p for p in psutil.Process().children(recursive=True) if p.is_running()
            and p.status() != psutil.STATUS_ZOMBIE]


def test_one_and_two_workers_give_the_same_results_and_leave_no_process(study, reference):
    before = {p.pid for p in _children()}
    rc, out, err = _sweep(str(study / "sweep.toml"), "--out", str(study / "two"), "--workers", "2")
    assert rc == 0, out + err
    two = (study / "two" / "results.csv").read_text()
    assert _strip_wall(two) == _strip_wall(reference)
    rows = reference.splitlines()[1:]
    assert len(rows) == 8 and all(",ok," in r for r in rows)
    deadline = time.monotonic() + 10
    while {p.pid for p in _children()} - before and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not ({p.pid for p in _children()} - before), "worker processes left behind"
    # every run directory is a strategy directory that `secplan evaluate` reads
    run = next((study / "two" / "runs").iterdir())
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["evaluate", str(study / "tiny.toml"), "--strategy", str(run), "--json"]) == 0


def test_a_killed_worker_ends_with_the_same_results(study, reference, client):
    """Through ``secplan sweep --scheduler ADDRESS`` (an existing cluster): one worker process is
    killed in the middle of a task; the scheduler retries it elsewhere."""
    killed: list[int] = []

    def killer() -> None:
        pids = client.run(os.getpid)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not killed:
            busy = [w for w, keys in client.processing().items() if any(str(k).startswith("learn-") for k in keys)]
            if busy and busy[0] in pids:
                time.sleep(0.3)  # in the middle of a task
                os.kill(pids[busy[0]], signal.SIGKILL)
                killed.append(pids[busy[0]])
                return
            time.sleep(0.05)

    th = threading.Thread(target=killer, daemon=True)
    th.start()
    rc, out, err = _sweep(str(study / "sweep.toml"), "--out", str(study / "killed"), "--scheduler",
                          client.scheduler.address)
    th.join()
    assert rc == 0, out + err
    assert killed, "no worker was killed"
    assert not psutil.pid_exists(killed[0]) or psutil.Process(killed[0]).status() == psutil.STATUS_ZOMBIE
    assert client.scheduler.address in err and "tasks: 8 ran, 0 skipped" in out
    assert _strip_wall((study / "killed" / "results.csv").read_text()) == _strip_wall(reference)


def test_resume_skips_finished_tasks_and_restarts_unfinished_ones(study, reference, client):
    d = study / "resumed"
    shutil.copytree(study / "one", d)
    runs = sorted((d / "runs").iterdir())
    # unfinished: stopped after its first checkpoint (a checkpoint, no result.json)
    task = next(t for t in plan_sweep(load_sweep_spec(study / "sweep.toml"), d).tasks if Path(t.run_dir) == runs[0])
    shutil.rmtree(runs[0])
    res = learn(task.model.load().product, runs[0], task.config, seed=task.seed, checkpoints=task.checkpoints,
                until=1)
    assert res.status == "stopped" and 0 < res.episode < task.config.episodes
    assert not (runs[0] / "result.json").exists()
    shutil.rmtree(runs[1])  # never started
    kept = {r.name: (r / "result.json").stat().st_mtime_ns for r in runs[2:]}
    rc, out, err = _sweep(str(study / "sweep.toml"), "--out", str(d), "--scheduler", client.scheduler.address)
    assert rc == 2 and "holds this sweep" in err and "6 of 8 tasks finished" in err and "--resume" in err
    rc, out, err = _sweep(str(study / "sweep.toml"), "--out", str(d), "--scheduler", client.scheduler.address,
                          "--resume")
    assert rc == 0, out + err
    assert "2 ran, 6 skipped" in out and "(6 skipped)" in err
    assert {r.name: (r / "result.json").stat().st_mtime_ns for r in runs[2:]} == kept
    assert (runs[0] / "result.json").is_file() and (runs[1] / "result.json").is_file()
    assert json.loads((runs[0] / "result.json").read_text())["resumed"] is True
    assert _strip_wall((d / "results.csv").read_text()) == _strip_wall(reference)


def test_a_failing_task_does_not_stop_the_others(study, client):
    d = study / "failing"
    d.mkdir()
    shutil.copy(study / "tiny.toml", d / "tiny.toml")
    (d / "gone.toml").write_text(TINY.replace("initial = [2, 0]", "initial = [0, 0]"))
    spec = loads_sweep_spec('seeds = 1\nmodels = ["tiny.toml", "gone.toml"]\n[grid]\npreset = "paper"\n'
                            'episodes = 16\nsteps = 64\n', file="failing.toml", base=d)
    plan = plan_sweep(spec, d / "out")
    (d / "gone.toml").unlink()  # a model file that the workers no longer see
    outcomes, exact = run_tasks(plan.tasks, solves=plan.solves, client=client)
    assert [o.outcome for o in outcomes] == ["ran", "failed"]
    assert "no such file" in outcomes[1].error and "gone.toml" in outcomes[1].error
    cols, rows = result_rows(plan, outcomes, exact)
    st, er = cols.index("status"), cols.index("error")
    assert rows[0][st] == "ok" and rows[0][er] is None
    assert rows[1][st] == "failed" and "no such file" in rows[1][er]
    # the short form in the outcome; the whole traceback, with the worker's frames, in RUN_DIR/error.txt
    assert outcomes[1].error.startswith("ModelError: ") and "\n" not in outcomes[1].error
    text = (Path(outcomes[1].task.run_dir) / "error.txt").read_text()
    assert text == outcomes[1].traceback and text.startswith("Traceback (most recent call last)")
    assert "in run_learn_task" in text and "in _problem" in text and "gone.toml: no such file" in text
    assert isinstance(outcomes[1].exception, ModelError)
    assert not (Path(outcomes[0].task.run_dir) / "error.txt").exists()


def test_an_inline_failing_task_writes_its_traceback_and_a_later_success_removes_it(study):
    d = study / "failing-inline"
    d.mkdir()
    (d / "tiny.toml").write_text(TINY)
    spec = loads_sweep_spec('seeds = 1\nmodels = ["tiny.toml"]\n[grid]\npreset = "paper"\nepisodes = 4\nsteps = 16\n',
                            file="failing.toml", base=d)
    plan = plan_sweep(spec, d / "out")
    (d / "tiny.toml").write_text(TINY.replace("slip = 0.2", "slip = 0.3"))  # changed since planning
    outcomes, _ = run_tasks(plan.tasks, inline=True)
    error_file = Path(outcomes[0].task.run_dir) / "error.txt"
    assert outcomes[0].outcome == "failed" and outcomes[0].error.startswith("InputError: model 'tiny.toml' changed")
    text = error_file.read_text()
    assert text.startswith("Traceback (most recent call last)") and "in _problem" in text and "changed since" in text
    (d / "tiny.toml").write_text(TINY)  # as planned again: the task runs and its old error file goes
    outcomes, _ = run_tasks(plan.tasks, inline=True)
    assert outcomes[0].outcome == "ran" and not error_file.exists()


def test_a_failed_task_names_its_traceback_file_in_the_sweep_output(study, monkeypatch):
    d = study / "failing-cli"
    d.mkdir()
    (d / "tiny.toml").write_text(TINY)
    (d / "s.toml").write_text('seeds = 1\nmodels = ["tiny.toml"]\n[grid]\npreset = "paper"\nepisodes = 4\nsteps = 16\n')

    def broken(*args, **kwargs):
        raise ZeroDivisionError("a bug in a task")

    monkeypatch.setattr(worker, "learn", broken)
    real = executor.run_tasks  # inline: in this process, where `learn` is replaced
    monkeypatch.setattr(sweep_command, "run_tasks", lambda tasks, **kw: real(tasks, solves=kw["solves"], inline=True))
    rc, out, err = _sweep(str(d / "s.toml"), "--out", str(d / "out"), "--workers", "1")
    assert rc == 1, out + err
    line = next(x for x in out.splitlines() if x.startswith("failed: task"))
    run_dir = next((d / "out" / "runs").iterdir())
    assert line.endswith(f": ZeroDivisionError: a bug in a task (traceback: {run_dir / 'error.txt'})")
    assert "in broken" in (run_dir / "error.txt").read_text()


def test_seeds_come_from_one_seed_sequence_per_cell(study):
    def seeds(text: str) -> dict[tuple, int]:
        plan = plan_sweep(loads_sweep_spec(text, base=study), study / "x")
        return {(t.model.label, t.preset, t.config.episodes, t.seed_index): t.seed for t in plan.tasks}

    a = seeds(SPEC)
    # another order of the grid, other seed indices: the same seed for the same cell and index
    b = seeds(SPEC.replace('["paper", "certified"]', '["certified", "paper"]').replace("[16, 32]", "[32, 16]")
              .replace("seeds = 2", "seeds = [1, 3]"))
    assert {k: v for k, v in b.items() if k[3] == 1} == {k: v for k, v in a.items() if k[3] == 1}
    assert len(set(a.values())) == len(a)
    c = seeds("seed = 7\n" + SPEC)
    assert set(c.values()).isdisjoint(a.values())


@pytest.mark.parametrize("text, where", [
    ('seeds = 2\nmodels = ["tiny.toml"]\n[grid]\nepisodes = [32, "x"]\n', 'line 4 (grid.episodes[1])'),
    ('seeds = 2\nmodels = ["tiny.toml"]\n[grid]\nbogus = 1\n', "line 4 (grid.bogus)"),
    ('seeds = 0\nmodels = ["tiny.toml"]\n', "line 1 (seeds)"),
    ('seeds = 1\nmodels = [\n  "tiny.toml",\n  { model = "tiny.toml", ids = "other" },\n]\n', "line 4 (models[1].ids)"),
    ('seeds = 1\nmodels = ["tiny.toml"]\n[[cells]]\npreset = "paper"\n[[cells]]\npreset = "nope"\n',
     "line 6 (cells[1].preset)"),
    ('seeds = 1\nmodels = ["tiny.toml"]\n[[cells]]\nextract = "lex"\nsnapshots = []\n', "line 3 (cells[0])"),
    ('seeds = 1\n[[models]]\nmodel = "tiny.toml"\nbackend = "other"\n', "line 4 (models[0].backend)"),
    ('seeds = 1\nmodels = ["tiny.toml"]\n[grid]\ndiscounts = [0.9, 0.9]\n', "line 4 (grid.discounts)"),
])
def test_spec_errors_name_the_key_and_its_line(text, where):
    with pytest.raises(SpecError, match=__import__("re").escape(where)):
        loads_sweep_spec(text, file="s.toml")


def test_bad_input_exits_2_with_the_spec_line(study, capsys):
    (study / "bad.toml").write_text('seeds = 1\nmodels = ["tiny.toml", "nosuchmodel"]\n')
    assert main(["sweep", str(study / "bad.toml"), "--out", str(study / "bad")]) == 2
    err = capsys.readouterr().err
    assert "bad.toml line 2 (models[1])" in err and "nosuchmodel" in err
    assert main(["sweep", str(study / "sweep.toml"), "--out", str(study / "bad"), "--workers", "0"]) == 2
    assert capsys.readouterr().err == "secplan sweep: error: --workers 0: must be at least 1\n"


def test_inline_full_tasks_give_the_same_rows_and_the_learning_results(study, reference):
    """The executor API that ``secplan reproduce`` calls: tasks with full=True, in this process."""
    plan = plan_sweep(load_sweep_spec(study / "sweep.toml"), study / "inline")
    tasks = [dataclasses.replace(t, full=True) for t in plan.tasks[:2]]
    outcomes, exact = run_tasks(tasks, solves=plan.solves, inline=True)
    assert [o.outcome for o in outcomes] == ["ran", "ran"]
    assert all(isinstance(o.learning, LearningResult) and o.learning.status == "done" for o in outcomes)
    cols, rows = result_rows(dataclasses.replace(plan, tasks=tuple(tasks)), outcomes, exact)
    want = _strip_wall(reference).splitlines()[:3]
    assert _strip_wall(render_csv(Table(cols, tuple(rows)))).splitlines() == want

