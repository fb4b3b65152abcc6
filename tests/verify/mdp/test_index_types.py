"""The MDP analyses and the evaluations read int32 index arrays as they are (no int64 copies)
and give the same results as on int64 ones, bit for bit."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from secplan.models.game import Owner
from secplan.models.sparse import SparseMDP
from secplan.verify import mdp as M
from secplan.verify.evaluation import evaluate_attacker, evaluate_controller
from secplan.verify.mdp._sparse import arrays
from secplan.verify.mdp.topological import level_model, scc_levels
from secplan_testkit.qualitative_oracle import random_product


def _int32(m: SparseMDP) -> SparseMDP:
    return SparseMDP(m.row_start.astype(np.int32), m.entry_start.astype(np.int32), m.successor.astype(np.int32),
                     m.probability, m.marks)


def _same(x, y) -> None:
    for f in dataclasses.fields(x):
        a, b = getattr(x, f.name), getattr(y, f.name)
        if f.name == "seconds":
            continue
        if isinstance(a, np.ndarray):
            assert a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True), f.name
        else:
            assert a == b, f.name


def test_arrays_keep_int32_index_arrays():
    P = random_product(np.random.default_rng(0), 20)
    m = _int32(SparseMDP(P.row_start, P.entry_start, P.successor, P.probability, P.marks))
    a = arrays(m)
    for name in ("row_start", "entry_start", "successor"):
        assert getattr(a, name) is getattr(m, name)


@pytest.mark.parametrize("seed", range(12))
def test_analyses_agree_on_int32_and_int64(seed):
    rng = np.random.default_rng(seed)
    P = random_product(rng, int(rng.integers(5, 40)), num_pairs=1 + seed % 3, max_choices=3)
    m64 = SparseMDP(P.row_start, P.entry_start, P.successor, P.probability, P.marks)
    m32 = _int32(m64)
    allowed = rng.random(P.num_choices) < 0.7
    allowed[P.row_start[:-1]] = True
    t = rng.random(P.num_states) < 0.2
    _same(M.maximal_end_components(m64, allowed), M.maximal_end_components(m32, allowed))
    for k in (1, 2):
        _same(M.rabin_targets(m64, m64.marks, k, allowed), M.rabin_targets(m32, m32.marks, k, allowed))
        _same(M.streett_targets(m64, m64.marks, k, allowed), M.streett_targets(m32, m32.marks, k, allowed))
    for f in (M.prob0_max, M.prob1_max, M.prob0_min, M.prob1_min):
        assert np.array_equal(f(m64, t, allowed), f(m32, t, allowed))
    for method in ("iterative", "interval", "lp"):
        _same(M.max_reachability(m64, t, allowed, method=method), M.max_reachability(m32, t, allowed, method=method))
        _same(M.min_reachability(m64, t, allowed, method=method), M.min_reachability(m32, t, allowed, method=method))


@pytest.mark.parametrize("seed", range(6))
def test_evaluations_agree_on_an_int32_level(seed):
    rng = np.random.default_rng(seed)
    P = random_product(rng, 60, max_choices=3)
    lv = scc_levels(P)
    big = int(np.argmax(np.diff(lv.bounds)))
    sub = level_model(P, lv, big, rng.random(P.num_states), P.owner, P.marks, P.num_pairs, Owner.NATURE)
    sub32 = dataclasses.replace(sub, row_start=sub.row_start.astype(np.int32),
                                entry_start=sub.entry_start.astype(np.int32), successor=sub.successor.astype(np.int32))
    k = np.diff(sub.row_start)
    for player, evaluate in ((Owner.CONTROLLER, evaluate_controller), (Owner.ATTACKER, evaluate_attacker)):
        s = np.where(sub.owner == player, (rng.random(sub.num_states) * k).astype(np.int64), -1)
        a, b = evaluate(sub, s, method="iterative"), evaluate(sub32, s, method="iterative")
        assert np.array_equal(a.values, b.values) and np.array_equal(a.strategy, b.strategy)
        assert a.iterations == b.iterations
