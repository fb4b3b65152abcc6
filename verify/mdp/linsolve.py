"""Sparse linear systems of strategy evaluations, solved block by block along their SCCs.

A policy evaluation solves ``(I - P) x = b`` on the "maybe" states of an MDP under a fixed
strategy. Its graph (an edge i -> j for every off-diagonal non-zero) is mostly acyclic: on the
product games most strongly connected components have one state, the largest a few hundred. In
the order in which Tarjan's algorithm completes the SCCs every SCC comes after all the SCCs it
reaches, so the system is block triangular in that order and is solved by substitution: a
singleton by one division, a larger block by Gaussian elimination of its own rows (stored
densely, zeros skipped, no pivoting: ``I - P`` of a proper policy is a non-singular M-matrix,
whose pivots stay positive). That is exact Gaussian elimination with a block-triangular
ordering (no fill outside the blocks), about ten times faster than a general sparse LU
(SuperLU) on these systems, whose cost is mostly its analysis. Systems with a block above
``DENSE_LIMIT`` go to SuperLU.

References
----------
Tarjan, "Depth-first search and linear graph algorithms", SIAM J. Comput. 1972; Duff and Reid,
"An implementation of Tarjan's algorithm for the block triangularization of a matrix", ACM TOMS
1978; Golub and Van Loan, *Matrix Computations*, Section 3.2 (LU with partial pivoting).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray
from scipy.sparse import csr_matrix, identity
from scipy.sparse.linalg import splu

from secplan.verify.mdp._sparse import tarjan

__all__ = ["DENSE_LIMIT", "SingularSystem", "solve_blocks", "solve_csr"]

#: the largest SCC solved densely; a system with a larger one is handed to SuperLU
DENSE_LIMIT = 400


class SingularSystem(ArithmeticError):
    """The system is singular (a zero pivot or a non-finite solution)."""


def solve_blocks(P: csr_matrix, b: NDArray[np.float64], refine: int = 1) -> NDArray[np.float64]:
    """``x`` with ``(I - P) x = b`` for a square sparse ``P`` (CSR; the transition
    probabilities among the unknowns), block by block along the SCCs of the graph of ``P``. A
    system handed to SuperLU (a block above ``DENSE_LIMIT``) gets ``refine`` steps of
    iterative refinement (the residual solved with the same factors). Raises
    :class:`SingularSystem` when ``I - P`` is singular.

    Examples
    --------
    >>> P = csr_matrix(np.array([[0.0, 0.5, 0.0], [0.0, 0.0, 0.5], [0.0, 0.5, 0.0]]))
    >>> x = solve_blocks(P, np.array([0.0, 0.25, 0.25]))
    >>> bool(np.allclose(x - P @ x, [0.0, 0.25, 0.25]))
    True
    """
    return solve_csr(P.indptr, P.indices, P.data, b, refine)


def solve_csr(indptr: NDArray[np.integer], indices: NDArray[np.integer], data: NDArray[np.float64],
              b: NDArray[np.float64], refine: int = 1) -> NDArray[np.float64]:
    """:func:`solve_blocks` on the CSR arrays of ``P`` (index arrays int32 or int64, used as
    they are: no copies)."""
    b = np.asarray(b, dtype=np.float64)
    n = indptr.shape[0] - 1
    if n == 0:
        return np.zeros(0)
    data = np.asarray(data, dtype=np.float64)
    every_edge, every_node = np.ones(indices.shape[0], dtype=np.bool_), np.ones(n, dtype=np.bool_)
    _, _, order, bounds = tarjan(indptr, indices, every_edge, every_node)
    del every_edge, every_node
    largest = int(np.max(np.diff(bounds)))
    if largest > DENSE_LIMIT:
        del order, bounds
        P = csr_matrix((data, indices, indptr), shape=(n, n))
        M = (identity(n, format="csc") - P).tocsc()
        del P
        try:
            lu = splu(M)
        except RuntimeError:  # "Factor is exactly singular"
            raise SingularSystem("singular system") from None
        x = lu.solve(b)
        for _ in range(refine):
            x = x + lu.solve(b - M @ x)
    else:
        pos = np.empty(n, dtype=np.int64)
        pos[order] = np.arange(n, dtype=np.int64)
        x, ok = _substitute(indptr, indices, data, b, order, bounds, pos)
        if not ok:
            raise SingularSystem("singular system")
    if not np.all(np.isfinite(x)):
        raise SingularSystem("singular system")
    return x


@njit(cache=True)
def _substitute(indptr, indices, data, b, order, bounds, pos):
    """Block substitution in completion order (every block's successors are solved first)."""
    n = b.shape[0]
    x = np.zeros(n)
    for k in range(bounds.shape[0] - 1):
        lo, hi = bounds[k], bounds[k + 1]
        size = hi - lo
        if size == 1:
            i = order[lo]
            diag = 1.0
            r = b[i]
            for p in range(indptr[i], indptr[i + 1]):
                j = indices[p]
                if j == i:
                    diag -= data[p]
                else:
                    r += data[p] * x[j]
            if diag == 0.0:
                return x, False
            x[i] = r / diag
            continue
        # Gaussian elimination without pivoting, skipping zeros: M = I - P of a proper policy is
        # a non-singular M-matrix, whose pivots stay positive (no pivoting needed, stable)
        A = np.zeros((size, size))
        r = np.empty(size)
        first = np.full(size, size, dtype=np.int64)  # first and last non-zero column of each row
        last = np.zeros(size, dtype=np.int64)
        for a in range(size):
            i = order[lo + a]
            r[a] = b[i]
            A[a, a] = 1.0
            for p in range(indptr[i], indptr[i + 1]):
                j = indices[p]
                if lo <= pos[j] < hi:
                    c = pos[j] - lo
                    A[a, c] -= data[p]
                    if c < first[a]:
                        first[a] = c
                    if c > last[a]:
                        last[a] = c
                else:
                    r[a] += data[p] * x[j]
        for a in range(size):
            if first[a] > a:
                first[a] = a
            if last[a] < a:
                last[a] = a
            for j in range(first[a], a):
                f = A[a, j]
                if f == 0.0:
                    continue
                f /= A[j, j]
                for c in range(j + 1, last[j] + 1):
                    A[a, c] -= f * A[j, c]
                if last[j] > last[a]:
                    last[a] = last[j]
                r[a] -= f * r[j]
            if A[a, a] == 0.0:
                return x, False
        for a in range(size - 1, -1, -1):
            t = r[a]
            for c in range(a + 1, last[a] + 1):
                t -= A[a, c] * r[c]
            r[a] = t / A[a, a]
        for a in range(size):
            x[order[lo + a]] = r[a]
    return x, True
