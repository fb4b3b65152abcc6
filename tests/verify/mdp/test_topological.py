"""SCC levels, level sub-models, level-by-level evaluation and block-triangular linear solves
(verify.mdp.topological, verify.mdp.linsolve), against direct computations."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from secplan.models.game import Owner
from secplan.models.sparse import SparseMDP
from secplan.verify.evaluation import evaluate_attacker, evaluate_controller
from secplan.verify.mdp import linsolve
from secplan.verify.mdp.linsolve import SingularSystem, solve_blocks
from secplan.verify.mdp.topological import scc_levels
from secplan.verify.problem.problem import load_problem
from secplan_testkit.qualitative_oracle import random_product


def _longest_path_levels(m):
    """Reference levels: longest path to a bottom SCC in the condensation, by brute relaxation."""
    N = m.num_states
    cs = np.repeat(np.arange(N), np.diff(m.row_start))
    src = np.repeat(cs, np.diff(m.entry_start))
    pos = m.probability > 0
    g = csr_matrix((np.ones(int(pos.sum())), (src[pos], m.successor[pos])), shape=(N, N))
    k, lab = connected_components(g, directed=True, connection="strong")
    edges = {(int(lab[a]), int(lab[b])) for a, b in zip(src[pos], m.successor[pos]) if lab[a] != lab[b]}
    level = np.zeros(k, dtype=int)
    for _ in range(k):
        for a, b in edges:
            level[a] = max(level[a], level[b] + 1)
    return level[lab]


def _random_mdp(rng, n):
    rows = []
    for _ in range(n):
        ch = []
        for _ in range(int(rng.integers(1, 3))):
            succ = rng.integers(0, n, size=int(rng.integers(1, 3)))
            p = rng.random(succ.size)
            if rng.random() < 0.2:
                p[0] = 0.0
            p = p / p.sum() if p.sum() > 0 else np.full(succ.size, 1.0 / succ.size)
            ch.append([(int(a), float(b)) for a, b in zip(succ, p)])
        rows.append(ch)
    return SparseMDP.from_rows(rows)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 14))
def test_levels_are_the_longest_paths_of_the_condensation(seed, n):
    m = _random_mdp(np.random.default_rng(seed), n)
    lv = scc_levels(m)
    assert lv.level.tolist() == _longest_path_levels(m).tolist()
    # every positive entry stays in its level or goes down
    cs = np.repeat(np.arange(n), np.diff(m.row_start))
    src = np.repeat(cs, np.diff(m.entry_start))
    pos = m.probability > 0
    assert np.all(lv.level[m.successor[pos]] <= lv.level[src[pos]])
    assert sorted(itertools.chain.from_iterable(lv.states(k).tolist() for k in range(lv.count))) == list(range(n))


@pytest.mark.parametrize("seed", range(40))
def test_level_by_level_evaluation_equals_the_direct_one(seed):
    """evaluate_* level by level (the default, on the whole product and on the part reachable
    from some states) against one solve of the whole model (``levels=False``), for random
    strategies of random games with one and two Rabin pairs."""
    rng = np.random.default_rng(seed)
    P = random_product(rng, int(rng.integers(3, 9)), num_pairs=1 + seed % 2)
    allst = np.ones(P.num_states, dtype=bool)
    k = np.diff(P.row_start)
    for _ in range(3):
        sigma = np.where(P.owner == Owner.CONTROLLER, rng.integers(0, 1 << 20, P.num_states) % k, -1)
        tau = np.where(P.owner == Owner.ATTACKER, rng.integers(0, 1 << 20, P.num_states) % k, -1)
        some = rng.random(P.num_states) < 0.5
        for ev, direct in ((evaluate_controller(P, sigma), evaluate_controller(P, sigma, levels=False)),
                           (evaluate_attacker(P, tau), evaluate_attacker(P, tau, levels=False)),
                           (evaluate_controller(P, sigma, states=some),
                            evaluate_controller(P, sigma, states=some, levels=False)),
                           (evaluate_attacker(P, tau, states=allst), evaluate_attacker(P, tau, levels=False))):
            assert ev.status == direct.status == "optimal"
            assert np.allclose(ev.values, direct.values, atol=1e-12, rtol=0, equal_nan=True)


@pytest.mark.parametrize("case", ["surveillance", "sequence"])
def test_level_by_level_evaluation_on_the_case_studies(case):
    P = load_problem(case, ids="paper").product
    rng = np.random.default_rng(3)
    sigma = np.where(P.owner == Owner.CONTROLLER, rng.integers(0, 1 << 20, P.num_states) % np.diff(P.row_start), -1)
    ev = evaluate_controller(P, sigma)
    direct = evaluate_controller(P, sigma, levels=False)
    assert np.max(np.abs(ev.values - direct.values)) <= 1e-10


def _substochastic(rng, n, density=0.15):
    A = rng.random((n, n)) * (rng.random((n, n)) < density)
    A = A / np.maximum(A.sum(1, keepdims=True), 1.0) * rng.uniform(0.3, 0.99, (n, 1))
    return A


@pytest.mark.parametrize("seed", range(60))
def test_block_solve_equals_a_dense_solve(seed, monkeypatch):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 80))
    A = _substochastic(rng, n, density=float(rng.uniform(0.02, 0.3)))
    b = rng.random(n)
    ref = np.linalg.solve(np.eye(n) - A, b)
    assert np.max(np.abs(solve_blocks(csr_matrix(A), b) - ref)) <= 1e-12
    monkeypatch.setattr(linsolve, "DENSE_LIMIT", 0)  # every system through SuperLU
    assert np.max(np.abs(solve_blocks(csr_matrix(A), b) - ref)) <= 1e-12


def test_a_closed_class_is_singular():
    # states 0 and 1 move to each other forever: I - P is singular
    P = csr_matrix(np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.5, 0.0, 0.0]]))
    with pytest.raises(SingularSystem):
        solve_blocks(P, np.array([0.0, 0.0, 0.5]))


def _reference_level(m, level_of, lvl, values):
    """The level's sub-model by plain loops: per row its internal entries in order (local
    successors), then WIN with sum p * v and LOSE with sum p * (1 - v) over its exits."""
    states = [s for s in range(m.num_states) if level_of[s] == lvl]
    local = {s: i for i, s in enumerate(states)}
    n = len(states)
    rows = []
    for s in states:
        for r in range(m.row_start[s], m.row_start[s + 1]):
            inside, win, lose, exits = [], 0.0, 0.0, False
            for e in range(m.entry_start[r], m.entry_start[r + 1]):
                t, p = int(m.successor[e]), float(m.probability[e])
                if level_of[t] == lvl:
                    inside.append((local[t], p, int(m.marks[e])))
                else:
                    exits = True
                    win += p * values[t]
                    lose += p * (1.0 - values[t])
            rows.append(inside + ([(n, win, 0), (n + 1, lose, 0)] if exits else []))
    return states, rows


@pytest.mark.parametrize("seed", range(30))
def test_level_models_equal_a_plain_construction_and_their_exits_switch_in_place(seed):
    from secplan.verify.mdp.topological import LOSE_MARK, WIN_MARK, level_model

    rng = np.random.default_rng(seed)
    m = random_product(rng, int(rng.integers(2, 14)), num_pairs=int(rng.integers(1, 3)))
    lv = scc_levels(m)
    L, U = rng.random(m.num_states), rng.random(m.num_states)
    for lvl in range(lv.count):
        sub = level_model(m, lv, lvl, L, np.asarray(m.owner), m.marks, m.num_pairs, Owner.NATURE)
        states, rows = _reference_level(m, lv.level, lvl, L)
        n = len(states)
        assert sub.states.tolist() == states and sub.size == n
        assert sub.owner.tolist() == list(np.asarray(m.owner)[states]) + [Owner.NATURE] * 2
        got = [[(int(sub.successor[e]), float(sub.probability[e]), int(sub.marks[e]))
                for e in range(sub.entry_start[r], sub.entry_start[r + 1])] for r in range(sub.row_start[n])]
        assert got == rows  # WIN / LOSE summed in entry order: equal bit for bit
        assert sub.successor[-2:].tolist() == [n, n + 1] and sub.marks[-2:].tolist() == [WIN_MARK, LOSE_MARK]
        assert sub.trivial == all(p == 0 for row in rows for (t, p, _) in row if t < n)
        before = sub.probability.copy()
        sub.set_exits(U)
        assert [[(int(sub.successor[e]), float(sub.probability[e])) for e in range(sub.entry_start[r], sub.entry_start[r + 1])]
                for r in range(sub.row_start[n])] == [[(t, p) for t, p, _ in row] for row in _reference_level(m, lv.level, lvl, U)[1]]
        assert np.array_equal(sub.set_exits(L).probability, before)
