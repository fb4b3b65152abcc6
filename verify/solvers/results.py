"""The fields that every certified game solution has (:class:`CertifiedSolution`): values,
both players' strategies and the L = U certificate that vouches for them."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from secplan.verify.status import Result

__all__ = ["CertifiedSolution"]


@dataclass(frozen=True, eq=False)
class CertifiedSolution(Result):
    """Values and pure memoryless strategies of a game, with their certificate.

    Attributes
    ----------
    status : Status
        CERTIFIED (L = U within the tolerance at every state), GAP (somewhere not; see
        ``max_gap``) or the status of what failed.
    values : float64 (N,)
        The game value (L of ``controller``) at every state.
    controller, attacker : int64 (N,)
        The strategies (local choice indices, -1 at other owners' states).
    lower, upper : float64 (N,)
        L of ``controller`` and U of ``attacker``.
    certified : bool (N,)
        ``|U - L| <= tol``.
    max_gap : float
    iterations : int
        Strategy evaluations.
    seconds : float
    """

    values: NDArray[np.float64]
    controller: NDArray[np.int64]
    attacker: NDArray[np.int64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    certified: NDArray[np.bool_]
    max_gap: float
    iterations: int
