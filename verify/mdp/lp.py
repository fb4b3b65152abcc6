"""The linear program of a reachability objective, and a strategy from its values (for :mod:`secplan.verify.mdp.reachability`).

Over the maybe states the values are the least solution of ``x_s >= sum_t P(s,a,t) x_t +
P(s,a,yes)`` for every allowed choice ``a`` (Pmax), or the greatest of the ``<=`` inequalities
(Pmin): the LP minimises (maximises) ``sum x`` under them and ``0 <= x <= 1``. It is solved by
HiGHS through :func:`scipy.optimize.linprog` (``method="highs"``), whose output is off unless
asked for (``disp=False`` sets HiGHS' ``output_flag``): nothing is printed, and no process-wide
state (such as file descriptor 1) is touched, so concurrent solves are safe.

References
----------
Puterman, *Markov Decision Processes*, 1994, Section 6.9; Baier and Katoen, *Principles of
Model Checking*, 2008, Thm. 10.105 (the LP for Pmax); Huangfu and Hall, "Parallelizing the dual
revised simplex method", Math. Prog. Comp. 2018 (HiGHS).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linprog
from scipy.sparse import csr_matrix

from secplan.verify.mdp._sparse import Arrays, backward_reach, choice_toward
from secplan.verify.mdp.maybe_system import MaybeSystem, best_values

__all__ = ["lp_policy", "solve_lp"]


def solve_lp(sys: MaybeSystem, maximize: bool) -> tuple[NDArray[np.float64] | None, str]:
    """The optimal values of the maybe states (Pmax if ``maximize``, else Pmin) and HiGHS'
    status message; the values are ``None`` when HiGHS did not report an optimum.

    Examples
    --------
    >>> from secplan.verify.mdp import SparseMDP
    >>> from secplan.verify.mdp._sparse import arrays
    >>> m = SparseMDP.from_rows([[{1: 0.5, 2: 0.5}, {3: 1.0}], [{1: 1.0}], [{2: 1.0}], [{1: 0.75, 2: 0.25}]])
    >>> maybe, yes = np.array([True, False, False, True]), np.array([False, True, False, False])
    >>> v, _ = solve_lp(MaybeSystem(arrays(m), maybe, yes), maximize=True)
    >>> v.round(12).tolist()
    [0.75, 0.75]
    """
    m, n = sys.m, sys.rows.size
    sel = csr_matrix((np.ones(n), (np.arange(n), sys.row_owner)), shape=(n, m))
    A = (sel - sys.Pm).tocsr()  # row r: x_s - sum_t P(r,t) x_t, compared with b_r
    if maximize:  # least x with x_s >= P x + b: minimise sum x subject to -A x <= -b
        res = linprog(np.ones(m), A_ub=-A, b_ub=-sys.b, bounds=(0.0, 1.0), method="highs")
    else:  # greatest x with x_s <= P x + b: maximise sum x subject to A x <= b
        res = linprog(-np.ones(m), A_ub=A, b_ub=sys.b, bounds=(0.0, 1.0), method="highs")
    if res.status == 0 and res.x is not None:
        return np.asarray(res.x, dtype=np.float64), res.message
    return None, res.message


def lp_policy(a: Arrays, sys: MaybeSystem, v: NDArray[np.float64], maximize: bool, yes: NDArray[np.bool_],
              tol: float) -> NDArray[np.int64]:
    """A proper value-optimal policy (global rows per maybe state) from LP values ``v``: the
    rows within ``tol`` of the best; for Pmax, among them one that moves toward the value-1
    states (properness), for Pmin the first."""
    full = np.zeros(a.num_states)
    full[yes] = 1.0
    full[sys.states] = v
    q = sys.q(full)
    best = best_values(sys, q, maximize)
    opt_local = np.abs(q - best[sys.row_owner]) <= tol
    if maximize:
        # among optimal choices, move toward the value-1 states (properness)
        opt = np.zeros(a.num_choices, dtype=bool)
        opt[sys.rows[opt_local]] = True
        maybe = np.zeros(a.num_states, dtype=bool)
        maybe[sys.states] = True
        _, toward = backward_reach(a, yes, opt, sources=maybe)
        pol = choice_toward(a, opt, toward)[sys.states]
        # states with value 0 in the LP (or not reached through optimal choices): attractor
        bad = pol < 0
        if bad.any():
            _, toward2 = backward_reach(a, yes, a.allowed, sources=maybe)
            pol[bad] = choice_toward(a, a.allowed, toward2)[sys.states][bad]
        return pol
    idx = np.flatnonzero(opt_local)
    pol = np.full(sys.m, -1, dtype=np.int64)
    pol[sys.row_owner[idx][::-1]] = sys.rows[idx][::-1]
    return pol
