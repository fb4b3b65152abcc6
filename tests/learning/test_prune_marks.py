"""prune_marks keeps the accepted runs (lasso-word oracle) and removes what cannot matter."""

import numpy as np

from secplan.learning.config import MinimaxQConfig
from secplan.learning.sampler import IN_C, ProductEnvironment, prune_marks
from secplan.learning.minimax_q import new_values, run_reference
from secplan_testkit.learning import small_grid
from secplan.verify.automata.dra import fin_bit, inf_bit


def _accepted(dst, marks, pairs, q0, prefix, cycle):
    """Rabin acceptance of the run on prefix . cycle^omega (letters are table columns)."""
    q = q0
    for l in prefix:
        q = dst[q, l]
    seen = {}
    i = 0
    path = []
    while (q, i) not in seen:  # iterate the cycle until (state, position) repeats
        seen[(q, i)] = len(path)
        l = cycle[i]
        path.append(marks[q, l])
        q = dst[q, l]
        i = (i + 1) % len(cycle)
    inf = path[seen[(q, i)]:]
    m_or = 0
    for m in inf:
        m_or |= int(m)
    return any(not (m_or & fin_bit(p)) and (m_or & inf_bit(p)) for p in range(pairs))


def test_prune_marks_keeps_every_lasso_verdict():
    rng = np.random.default_rng(7)
    checked = changed = 0
    for trial in range(30):
        Q, L, pairs = int(rng.integers(2, 7)), int(rng.integers(1, 5)), int(rng.integers(1, 3))
        # sparse random structure so that transient edges and B-free components occur
        dst = np.where(rng.random((Q, L)) < 0.5, np.arange(Q)[:, None], rng.integers(0, Q, (Q, L)))
        marks = rng.integers(0, 1 << (2 * pairs), (Q, L))
        pruned = prune_marks(dst, marks, pairs)
        assert np.all((pruned & ~marks) == 0)  # only removes marks
        changed += int(np.any(pruned != marks))
        for _ in range(60):
            prefix = rng.integers(0, L, int(rng.integers(0, 5)))
            cycle = rng.integers(0, L, int(rng.integers(1, 5)))
            q0 = int(rng.integers(Q))
            assert _accepted(dst, marks, pairs, q0, prefix, cycle) == _accepted(dst, pruned, pairs, q0, prefix, cycle)
            checked += 1
    assert checked == 1800 and changed > 10


def test_pruned_environment_has_no_transient_c_and_must_match_the_config():
    # chain q0 -C-> q1 -C-> q2 (accepting loop, B); the C edges are transient
    from secplan.verify.automata.dra import DRA

    gg = small_grid()
    dra = DRA.from_function(gg.game.ap, 3, 0, 1, lambda q, l: (min(q + 1, 2), inf_bit(0) if q == 2 else fin_bit(0)))
    plain = ProductEnvironment.build(gg.game, dra)
    pruned = ProductEnvironment.build(gg.game, dra, prune=True)
    assert np.all(plain.entry_class[0, :2] == IN_C) and not np.any(pruned.entry_class == IN_C)
    assert np.array_equal(plain.aut_next, pruned.aut_next)
    cfg = MinimaxQConfig(episodes=1, steps=4)
    try:
        run_reference(pruned, cfg, new_values(pruned, cfg), 1)
    except ValueError as exc:
        assert "prune" in str(exc)
    else:
        raise AssertionError("a pruned environment with prune_marks=False must be refused")
