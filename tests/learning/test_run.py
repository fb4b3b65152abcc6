"""Runs: checkpoints, resume equals an uninterrupted run, curves, strategy files."""

import json

import numpy as np
import pytest

from secplan.learning.checkpoint import CheckpointError, load_checkpoint
from secplan.learning.config import MinimaxQConfig
from secplan.learning.sampler import Discounts, ProductEnvironment
from secplan.learning.kernel import run_fast
from secplan.learning.minimax_q import new_values
from secplan.learning.random_stream import stream_state
from secplan.learning.run import RUN_FILES, checkpoint_marks, learn
from secplan.models.game import Owner
from secplan_testkit.learning import small_grid
from secplan.verify.automata.dra import DRA, inf_bit
from secplan.verify.evaluation import evaluate_controller
from secplan.verify.problem.product import build_product
from secplan.verify.problem.strategy_io import load_strategy
from secplan.verify.status import Status


def _problem():
    gg = small_grid()
    # GF b, one pair: B on every letter with b
    dra = DRA.from_function(gg.game.ap, 1, 0, 1, lambda q, l: (0, inf_bit(0) if "b" in l else 0))
    P = build_product(gg.game, dra, initial=np.arange(gg.game.num_states))
    return gg, P


CFG = MinimaxQConfig(episodes=40, steps=64, alpha_decay=0.01, epsilon_decay=0.01)


def test_run_writes_strategy_curve_and_checkpoint(tmp_path):
    gg, P = _problem()
    calls = []
    res = learn(P, tmp_path / "run", CFG, seed=3, checkpoints=4, model="grid", formula="GF b",
                cell_state=gg.layout.cell_state, progress=lambda *a: calls.append(a), chunk_steps=64 * 7)
    assert res.status == "done" and res.episode == 40
    assert sum(c[2] for c in calls) == 40 * 64 and calls[-1][:2] == (40, 40)
    # the table is exactly the kernel's from the run's seed
    env = ProductEnvironment.build(P.game, P.dra)
    v = new_values(env, CFG)
    run_fast(env, CFG, v, stream_state(np.random.SeedSequence(3)))
    assert np.array_equal(v, res.values)
    # strategy files load against the product; the curve's last point is their certified value
    sf = load_strategy(tmp_path / "run", P)
    assert np.array_equal(sf.controller, res.controller) and np.array_equal(sf.attacker, res.attacker)
    assert sf.manifest["extra"]["seed"] == 3 and sf.manifest["source"] == "minimax-q"
    L = evaluate_controller(P, res.controller).values
    q0 = P.index.table[:, P.dra.initial]
    ctl = np.flatnonzero(P.game.owner == Owner.CONTROLLER)
    assert res.curve["episodes"].tolist() == [10, 20, 30, 40]
    assert np.allclose(res.curve["worst_case"][-1][ctl], L[q0[ctl]])
    # without an IDS the attacker keeps the robot away from b forever (it executes the move away
    # from b, whose slips are perpendicular): GF b has value 0 from every cell
    assert np.allclose(L[q0[ctl]], 0.0)
    doc = json.loads((tmp_path / "run" / "curve.json").read_text())
    assert len(doc["cell_certified"]) == 4 and len(doc["cell_certified"][0]) == 3
    assert doc["certified_at_initial"][-1] == pytest.approx(0.0)
    # the files keep their keys (a file format): the worst-case values are stored as "certified"
    with np.load(tmp_path / "run" / "curve.npz", allow_pickle=False) as z:
        assert z.files == ["episodes", "certified", "estimate", "seconds"]
        assert np.array_equal(z["certified"], res.curve["worst_case"], equal_nan=True)
    assert np.allclose(np.array(doc["certified"], dtype=float), res.curve["worst_case"], equal_nan=True)
    assert sf.manifest["extra"]["certified_at_initial"] == pytest.approx(res.worst_case["greedy"][gg.game.initial[0]])


def test_each_controller_is_evaluated_once(tmp_path, monkeypatch):
    # 4 curve points evaluate the greedy controller; the final greedy controller is the last
    # point's (the same table), so its evaluation is reused: 4 exact evaluations, not 5
    import secplan.learning.run as run

    _, P = _problem()
    calls = []
    real = run.evaluate_controller
    monkeypatch.setattr(run, "evaluate_controller", lambda *a, **k: calls.append(1) or real(*a, **k))
    res = learn(P, tmp_path / "run", CFG, seed=3, checkpoints=4)
    assert len(calls) == 4
    L = real(P, res.controller).values
    ctl = np.flatnonzero(P.game.owner == Owner.CONTROLLER)
    q0 = P.index.table[ctl, P.dra.initial]
    assert np.array_equal(res.worst_case["greedy"][ctl], L[q0])
    assert np.array_equal(res.curve["worst_case"][-1], res.worst_case["greedy"], equal_nan=True)


def test_an_inexact_evaluation_is_recorded_not_raised(tmp_path, monkeypatch):
    # an evaluation that did not converge (status not exact) used to raise StatusError after all
    # the episodes, before the strategy files; now its values are NaN, its status is recorded and
    # the strategies are written
    import dataclasses

    import secplan.learning.run as run

    _, P = _problem()
    real = run.evaluate_controller
    monkeypatch.setattr(run, "evaluate_controller",
                        lambda *a, **k: dataclasses.replace(real(*a, **k), status=Status.NOT_CONVERGED))
    res = learn(P, tmp_path / "run", CFG, seed=3, checkpoints=2)
    assert res.status == "done" and res.evaluation_status == {"greedy": Status.NOT_CONVERGED}
    assert np.isnan(res.worst_case["greedy"]).all() and np.isnan(res.curve["worst_case"]).all()
    sf = load_strategy(tmp_path / "run", P)
    assert np.array_equal(sf.controller, res.controller)
    assert sf.manifest["extra"]["evaluation_status"] == "not_converged"
    assert sf.manifest["extra"]["certified_at_initial"] is None
    doc = json.loads((tmp_path / "run" / "curve.json").read_text())
    assert doc["certified_at_initial"] == [None, None]
    # an exact evaluation leaves no evaluation_status in the manifest (the files are as before)
    monkeypatch.setattr(run, "evaluate_controller", real)
    learn(P, tmp_path / "ok", CFG, seed=3, checkpoints=2)
    assert "evaluation_status" not in load_strategy(tmp_path / "ok", P).manifest["extra"]


def test_resume_gives_the_uninterrupted_result(tmp_path):
    _, P = _problem()
    full = learn(P, tmp_path / "a", CFG, seed=5, checkpoints=4)
    part = learn(P, tmp_path / "b", CFG, seed=5, checkpoints=4, until=15)
    assert part.status == "stopped" and part.episode == 20
    assert not (tmp_path / "b" / "strategy.npz").exists()
    ck = load_checkpoint(tmp_path / "b", P)
    assert ck.episode == 20 and ck.curve_episodes.tolist() == [10, 20]
    rest = learn(P, tmp_path / "b", CFG, seed=5, checkpoints=4, resume=True)
    assert rest.status == "done" and rest.episode == 40
    assert np.array_equal(rest.values, full.values)
    assert np.array_equal(rest.curve["worst_case"], full.curve["worst_case"], equal_nan=True)
    assert np.array_equal(load_strategy(tmp_path / "b", P).controller, full.controller)
    # resuming to more episodes continues the same stream
    more = learn(P, tmp_path / "b", CFG.replace(episodes=50), seed=5, checkpoints=5, resume=True)
    env = ProductEnvironment.build(P.game, P.dra)
    v = new_values(env, CFG)
    run_fast(env, CFG, v, stream_state(np.random.SeedSequence(5)), 0, 50)
    assert more.episode == 50 and np.array_equal(more.values, v)


def test_resume_with_two_threads_continues_every_worker_stream(tmp_path):
    """``resume=True`` with ``config.threads = 2``: the checkpoint holds one stream state per
    worker and the resumed run continues each. The Hogwild! table depends on thread timing, but
    under uniform exploration (epsilon 1) the workers' samples never read it, so the streams of a
    stopped and resumed run equal those of an uninterrupted one, which equal each worker's share
    (episodes w, w + 2, ...) run alone on its spawned stream."""
    _, P = _problem()
    cfg = CFG.replace(threads=2, epsilon_start=1.0, epsilon_end=1.0)
    learn(P, tmp_path / "a", cfg, seed=5, checkpoints=4)
    part = learn(P, tmp_path / "b", cfg, seed=5, checkpoints=4, until=15)
    assert part.status == "stopped" and part.episode == 20 and len(load_checkpoint(tmp_path / "b", P).stream) == 2
    rest = learn(P, tmp_path / "b", cfg, seed=5, checkpoints=4, resume=True)
    assert rest.status == "done" and rest.episode == 40
    full_ck, rest_ck = load_checkpoint(tmp_path / "a", P), load_checkpoint(tmp_path / "b", P)
    assert list(rest_ck.stream) == list(full_ck.stream)
    env = ProductEnvironment.build(P.game, P.dra)
    one = CFG.replace(episodes=20, epsilon_start=1.0, epsilon_end=1.0)
    alone = [run_fast(env, one, new_values(env, one), stream_state(c)) for c in np.random.SeedSequence(5).spawn(2)]
    assert list(rest_ck.stream) == alone
    assert 0.0 <= rest.values.min() and rest.values.max() <= 1.0


def test_resume_refuses_a_foreign_checkpoint(tmp_path):
    _, P = _problem()
    learn(P, tmp_path / "r", CFG, seed=1, checkpoints=2, until=1)
    with pytest.raises(CheckpointError, match="seed"):
        learn(P, tmp_path / "r", CFG, seed=2, checkpoints=2, resume=True)
    with pytest.raises(CheckpointError) as refused:  # more episodes are fine, the rest is named
        learn(P, tmp_path / "r", CFG.replace(steps=32, alpha_end=0.01, episodes=80,
                                             final=Discounts(0.95, CFG.final.gamma_B, CFG.final.gamma_C)),
              seed=1, checkpoints=2, resume=True)
    assert str(refused.value) == (
        f"{tmp_path / 'r' / 'checkpoint.json'}: config differs from this run's (steps: 64 in the checkpoint, 32 now; "
        "final.gamma: 0.999 in the checkpoint, 0.95 now; alpha_end: 0.05 in the checkpoint, 0.01 now); "
        "only episodes may change")
    with pytest.raises(CheckpointError, match="no checkpoint"):
        learn(P, tmp_path / "empty", CFG, seed=1, resume=True)
    gg = small_grid()
    other = DRA.from_function(gg.game.ap, 1, 0, 1, lambda q, l: (0, inf_bit(0) if "c" in l else 0))
    P2 = build_product(gg.game, other, initial=np.arange(gg.game.num_states))
    with pytest.raises(CheckpointError, match="product_digest"):
        learn(P2, tmp_path / "r", CFG, seed=1, resume=True)
    # an interrupted write (manifest and arrays disagree) is detected
    m = json.loads((tmp_path / "r" / "checkpoint.json").read_text())
    m["episode"] += 1
    (tmp_path / "r" / "checkpoint.json").write_text(json.dumps(m))
    with pytest.raises(CheckpointError, match="interrupted"):
        load_checkpoint(tmp_path / "r", P)


def test_checkpoint_marks():
    assert checkpoint_marks(2**19, 8).tolist() == [2**16 * k for k in range(1, 9)]
    with pytest.raises(ValueError):
        checkpoint_marks(10, 0)


def test_snapshots_and_the_sampled_graph_survive_resume(tmp_path):
    _, P = _problem()
    cfg = MinimaxQConfig.preset("certified", episodes=40, steps=64, final=Discounts(0.9999, 0.99, 0.9),
                                anneal_from=Discounts(0.99, 0.99, 0.9), snapshots=(1e-3, 1e-6), extract="lex",
                                average_every=3)
    at = cfg.snapshot_episodes()
    assert cfg.average_episodes() == [33, 36, 39, 40]
    assert 0 < at[0] < 40 and at[1] == 40  # the second is never reached: the end of the run
    full = learn(P, tmp_path / "a", cfg, seed=2, checkpoints=4, extractions=("snapshot", "progress"))
    # the first snapshot is the table of an uninterrupted kernel run stopped at its episode
    env = ProductEnvironment.build(P.game, P.dra)
    v = new_values(env, cfg)
    run_fast(env, cfg, v, stream_state(np.random.SeedSequence(2)), 0, at[0])
    assert np.array_equal(full.snapshots[0], v) and np.array_equal(full.snapshots[1], full.values)
    # the average: the running mean of the tables after episodes 33, 36, 39 and 40
    v = new_values(env, cfg)
    st, tables, k = stream_state(np.random.SeedSequence(2)), [], 0
    for e in cfg.average_episodes():
        st = run_fast(env, cfg, v, st, k, e)
        tables.append(v.copy())
        k = e
    assert np.allclose(full.average, np.mean(tables, axis=0), rtol=0, atol=1e-15)
    with np.load(tmp_path / "a" / "snapshots.npz") as z:
        assert z["snapshot_episodes"].tolist() == at and np.array_equal(z["snapshots"], full.snapshots)
    assert set(full.worst_case) == {"lex", "greedy", "snapshot", "progress"}
    assert full.seen.sum() > 20
    # stopped before the first snapshot and resumed: the same snapshots, graph, table, strategies
    part = learn(P, tmp_path / "b", cfg, seed=2, checkpoints=4, until=1)
    assert part.episode < at[0] and "snapshots" in load_checkpoint(tmp_path / "b", P).extras
    rest = learn(P, tmp_path / "b", cfg, seed=2, checkpoints=4, resume=True, extractions=("snapshot", "progress"))
    assert np.array_equal(rest.snapshots, full.snapshots) and np.array_equal(rest.seen, full.seen)
    assert np.array_equal(rest.values, full.values) and np.array_equal(rest.average, full.average)
    for name in full.controllers:
        assert np.array_equal(rest.controllers[name], full.controllers[name]), name
    assert np.array_equal(load_strategy(tmp_path / "b", P).controller, full.controllers["lex"])
    assert np.array_equal(load_strategy(tmp_path / "b" / "greedy", P).controller, full.controllers["greedy"])
    # RUN_FILES names every file a run with snapshots writes (secplan learn --force removes them)
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == sorted(RUN_FILES)
