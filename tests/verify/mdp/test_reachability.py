"""Prob0/Prob1 precomputation and max/min reachability (LP and policy iteration) on hand-solved
MDPs, and both methods against brute force over all pure memoryless strategies."""

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from secplan.verify.mdp import SparseMDP, max_reachability, min_reachability, prob0_max, prob0_min, prob1_max, prob1_min

# 0: loop, or gamble 1/2 target(1) / sink(2); 3 -> 0; 4 -> 1 or loop; 5 -> {1: .5, 5: .5}
GAMBLE = SparseMDP.from_rows(
    [
        [{0: 1.0}, {1: 0.5, 2: 0.5}],
        [{1: 1.0}],
        [{2: 1.0}],
        [{0: 1.0}],
        [{1: 1.0}, {4: 1.0}],
        [{1: 0.5, 5: 0.5}],
    ]
)
T = np.array([False, True, False, False, False, False])


def test_prob01_cases():
    assert prob0_max(GAMBLE, T).tolist() == [False, False, True, False, False, False]
    assert prob1_max(GAMBLE, T).tolist() == [False, True, False, False, True, True]
    assert prob0_min(GAMBLE, T).tolist() == [True, False, True, True, True, False]
    assert prob1_min(GAMBLE, T).tolist() == [False, True, False, False, False, True]
    # restricting state 4 to its loop: it can no longer reach the target
    allowed = np.array([True, True, True, True, True, False, True, True])
    assert prob0_max(GAMBLE, T, allowed).tolist() == [False, False, True, False, True, False]


@pytest.mark.parametrize("method", ["lp", "iterative", "interval"])
def test_values_hand_solved(method):
    r = max_reachability(GAMBLE, T, method=method)
    assert r.status == "optimal"
    assert np.allclose(r.values, [0.5, 1, 0, 0.5, 1, 1], atol=1e-12)
    assert r.strategy[0] == 1 and r.strategy[4] == 0  # the Prob1 state must leave its loop
    r = min_reachability(GAMBLE, T, method=method)
    assert r.status == "optimal"
    assert np.allclose(r.values, [0, 1, 0, 0, 0, 1], atol=1e-12)
    assert r.strategy[0] == 0 and r.strategy[4] == 1


@pytest.mark.parametrize("method", ["lp", "iterative", "interval"])
def test_end_component_in_maybe_region(method):
    # 0 <-> 1 is an EC; 0 may exit to {goal: .3, sink: .7}, 1 may exit to {goal: .6, sink: .4}.
    # Pmax = 0.6 at both (stay in the EC until 1, then exit); Pmin = 0 (stay forever).
    m = SparseMDP.from_rows(
        [
            [{1: 1.0}, {2: 0.3, 3: 0.7}],
            [{0: 1.0}, {2: 0.6, 3: 0.4}],
            [{2: 1.0}],
            [{3: 1.0}],
        ]
    )
    t = np.array([False, False, True, False])
    r = max_reachability(m, t, method=method)
    assert np.allclose(r.values, [0.6, 0.6, 1, 0], atol=1e-12)
    assert r.strategy[:2].tolist() == [0, 1]
    r = min_reachability(m, t, method=method)
    assert np.allclose(r.values, [0, 0, 1, 0], atol=1e-12)
    # min with the loop removed at 1: must exit at 1 (0.6) or at 0 (0.3) -> 0.3 at 0, 0.3 at 1
    allowed = np.array([True, True, False, True, True, True])
    r = min_reachability(m, t, allowed, method=method)
    assert np.allclose(r.values, [0.3, 0.6, 1, 0], atol=1e-12)


def _chain_reach(P: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Reachability in a Markov chain by a dense linear solve after graph analysis."""
    n = P.shape[0]
    A = (P > 0).astype(int)
    reach = t.copy()
    while True:  # can reach t
        new = reach | (A @ reach.astype(int) > 0)
        if (new == reach).all():
            break
        reach = new
    x = np.zeros(n)
    x[t] = 1
    u = reach & ~t
    if u.any():
        M = np.eye(u.sum()) - P[np.ix_(u, u)]
        x[u] = np.linalg.solve(M, P[np.ix_(u, t)].sum(axis=1))
    return x


@st.composite
def random_mdps(draw):
    n = draw(st.integers(2, 5))
    states = []
    for s in range(n):
        k = draw(st.integers(1, 3))
        choices = []
        for _ in range(k):
            succ = draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=3, unique=True))
            w = draw(st.lists(st.integers(1, 4), min_size=len(succ), max_size=len(succ)))
            choices.append({t: wi / sum(w) for t, wi in zip(succ, w)})
        states.append(choices)
    target = draw(st.lists(st.booleans(), min_size=n, max_size=n))
    return SparseMDP.from_rows(states), np.array(target)


@given(random_mdps())
def test_against_brute_force(mt):
    m, t = mt
    n = m.num_states
    ks = np.diff(m.row_start)
    vals = []
    for pol in itertools.product(*[range(k) for k in ks]):
        P = np.zeros((n, n))
        for s, c in enumerate(pol):
            r = m.row_start[s] + c
            for e in range(m.entry_start[r], m.entry_start[r + 1]):
                P[s, m.successor[e]] += m.probability[e]
        vals.append(_chain_reach(P, t))
    vals = np.array(vals)
    for method in ("lp", "iterative", "interval"):
        hi = max_reachability(m, t, method=method, max_iterations=100_000)
        lo = min_reachability(m, t, method=method, max_iterations=100_000)
        assert hi.status == lo.status == "optimal"
        assert np.allclose(hi.values, vals.max(axis=0), atol=1e-9)
        assert np.allclose(lo.values, vals.min(axis=0), atol=1e-9)
        # sound bounds (equal to the values for the exact methods)
        for res, want in ((hi, vals.max(axis=0)), (lo, vals.min(axis=0))):
            assert np.all(res.lower <= want + 1e-12) and np.all(want <= res.upper + 1e-12)
            assert np.all(res.upper - res.lower <= 1e-10 + 1e-15)
        # the returned strategies attain the values
        for res in (hi, lo):
            pol = res.strategy
            P = np.zeros((n, n))
            for s in range(n):
                r = m.row_start[s] + pol[s]
                for e in range(m.entry_start[r], m.entry_start[r + 1]):
                    P[s, m.successor[e]] += m.probability[e]
            assert np.allclose(_chain_reach(P, t), res.values, atol=1e-9 if method != "interval" else 1e-7)


def test_validation_messages():
    with pytest.raises(ValueError, match="target must be a boolean array over the 6 states"):
        max_reachability(GAMBLE, np.array([True]))
    r = max_reachability(GAMBLE, T, method="interval", max_iterations=1)
    assert r.status == "not_converged" and r.upper[3] - r.lower[3] > 0.1  # 3 -> 0 needs two sweeps
    with pytest.raises(ValueError, match="method must be"):
        max_reachability(GAMBLE, T, method="vi")


def test_system_matches_an_independent_construction():
    """The maybe-state system (built by numba kernels) has one stored entry per distinct (row,
    maybe column), columns increasing in each row, explicit zeros kept, and its ``Pm``, ``b``
    and row values equal a dense construction with ``np.add.at`` to 1e-12 -- also for long rows
    and repeated successors (the kernels sum in another order)."""
    rng = np.random.default_rng(7)
    for _ in range(20):
        _check_system(rng, 60)


def _check_system(rng, n):
    from secplan.models.sparse import gather_ranges
    from secplan.verify.mdp._sparse import arrays
    from secplan.verify.mdp.maybe_system import MaybeSystem

    rows = []
    for s in range(n):
        choices = []
        for _ in range(int(rng.integers(1, 4))):
            k = int(rng.choice([1, 2, 3, 12, 16, 17, 40, 70]))
            succ = rng.integers(0, n if rng.random() < 0.5 else 4, size=k)  # repeats on purpose
            w = rng.random(k) * (rng.random(k) > 0.1)  # some zeros
            w[0] += 0.1
            choices.append([(int(t), float(p)) for t, p in zip(succ, w / w.sum())])
        rows.append(choices)
    m = SparseMDP.from_rows(rows)
    a = arrays(m)
    maybe = rng.random(n) < 0.6
    yes = ~maybe & (rng.random(n) < 0.5)
    sys = MaybeSystem(a, maybe, yes)
    R = sys.rows.size
    ent = gather_ranges(a.entry_start, sys.rows)
    erow = np.repeat(np.arange(R), a.entry_start[sys.rows + 1] - a.entry_start[sys.rows])
    succ, p = a.successor[ent], a.probability[ent]
    inm = maybe[succ]
    col = np.full(n, -1)
    col[maybe] = np.arange(int(maybe.sum()))
    pairs = np.unique(np.stack([erow[inm], col[succ[inm]]]), axis=1)  # sorted by row, then column
    assert np.array_equal(np.repeat(np.arange(R), np.diff(sys.indptr)), pairs[0])
    assert np.array_equal(sys.indices, pairs[1])
    P = np.zeros((R, n))
    np.add.at(P, (erow, succ), p)
    Pm = P[:, maybe]
    b = P[:, yes].sum(axis=1)
    assert np.allclose(sys.Pm.toarray(), Pm, rtol=0, atol=1e-12)
    assert np.allclose(sys.b, b, rtol=0, atol=1e-12)
    for _ in range(5):
        v = rng.random(n)
        assert np.allclose(sys.q(v), P @ v, rtol=0, atol=1e-12)
        assert np.allclose(sys.qm(v[maybe]), Pm @ v[maybe] + b, rtol=0, atol=1e-12)


def _chain_mdp(n):
    """State i < n advances to i + 1 with 1/2 or with 1/4, else falls to the sink n + 1; the
    target is n. The largest probability of reaching it from i is 2**-(n - i), the least
    4**-(n - i)."""
    rows = [[{i + 1: 0.5, n + 1: 0.5}, {i + 1: 0.25, n + 1: 0.75}] for i in range(n)]
    rows += [[{n: 1.0}], [{n + 1: 1.0}]]
    target = np.zeros(n + 2, dtype=bool)
    target[n] = True
    return SparseMDP.from_rows(rows), target


def test_lp_prints_nothing_and_leaves_stdout_working(capfd):
    """The LP (HiGHS) writes nothing to file descriptors 1 and 2, and ``sys.stdout`` works
    afterwards."""
    m, t = _chain_mdp(10)
    hi = max_reachability(m, t, method="lp")
    lo = min_reachability(m, t, method="lp")
    assert hi.method == lo.method == "lp" and hi.status == lo.status == "optimal"
    assert np.allclose(hi.values[:10], 0.5 ** np.arange(10, 0, -1), rtol=1e-12, atol=0)
    assert np.allclose(lo.values[:10], 0.25 ** np.arange(10, 0, -1), rtol=1e-12, atol=0)
    assert hi.strategy[:10].tolist() == [0] * 10 and lo.strategy[:10].tolist() == [1] * 10
    assert capfd.readouterr() == ("", "")
    print("still here")
    assert capfd.readouterr() == ("still here\n", "")


LP_THREADS = """
import sys, threading
import numpy as np
from secplan.verify.mdp import SparseMDP, max_reachability
n = 300
m = SparseMDP.from_rows([[{i + 1: 0.5, n + 1: 0.5}, {i + 1: 0.25, n + 1: 0.75}] for i in range(n)]
                        + [[{n: 1.0}], [{n + 1: 1.0}]])
t = np.zeros(n + 2, dtype=bool)
t[n] = True
out = []
def solve():
    for _ in range(20):
        out.append(max_reachability(m, t, method="lp"))
threads = [threading.Thread(target=solve) for _ in range(2)]
for th in threads:
    th.start()
for th in threads:
    th.join()
assert len(out) == 40 and all(r.method == "lp" and r.values[n - 1] == 0.5 for r in out)
print("stdout works")
"""


def test_concurrent_lp_solves_leave_stdout_working():
    """Two threads solving LPs at the same time leave the process's stdout working. In a
    subprocess: under pytest's capture ``sys.stdout`` is no real file, and the hazard (a
    process-wide redirection of file descriptor 1, undone by each solve) needs a real one; with
    that redirection this script lost its output in 4 runs out of 4."""
    import subprocess
    import sys

    p = subprocess.run([sys.executable, "-c", LP_THREADS], capture_output=True, text=True, timeout=300, check=False)
    assert p.returncode == 0, p.stderr
    assert p.stdout == "stdout works\n" and p.stderr == ""
