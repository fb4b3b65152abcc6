"""False alarms of a window IDS without an attacker: per-window probability and time to the first alarm.

The IDS raises an alarm when more than K anomalies fall in a window of W consecutive steps.
With no attacker, anomalies are independent with probability p per step (the slip of the
grid), so:

* one window of W steps has a false alarm with probability ``P(Bin(W, p) > K)``
  (the paper: p = 0.1, K = 1, W = 4 gives 0.0523);
* the sliding-window IDS, started with an empty history (no anomaly before step 1), raises
  its first alarm at a random step T >= 1. ``E[T]`` is the expected absorption time of a
  Markov chain whose state is the anomaly bits of the last W - 1 steps (only patterns with at
  most K anomalies are transient; a step that brings the window count above K is the alarm):
  ``(I - Q) t = 1`` with Q the transient part, solved as a sparse linear system. For the paper's
  numbers ``E[T] = 46.90`` steps.

References
----------
Bozkurt, Wang, Pajic, ICRA 2021, Section V (the IDS of the case studies: p = 0.1, alarm when
more than one anomaly in four steps); Kemeny, Snell, *Finite Markov Chains*, 1960, Thm. 3.3.5
(expected absorption times, ``t = (I - Q)^{-1} 1``).

Examples
--------
>>> r = analyse_window_ids(window=4, max_anomalies=1, p=0.1)
>>> round(r.false_alarm_probability, 4), round(r.expected_steps_to_alarm, 2), r.status
(0.0523, 46.9, <Status.OK: 'ok'>)
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from itertools import combinations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray
from scipy.stats import binom

from secplan.errors import InputError
from secplan.verify.status import Result, Status

__all__ = ["WindowIDSAnalysis", "analyse_window_ids", "window_false_alarm_probability",
           "expected_steps_to_first_alarm", "simulate_first_alarm", "MAX_CHAIN_STATES"]

#: Largest Markov chain (number of transient anomaly patterns) that is solved.
MAX_CHAIN_STATES = 2_000_000


@dataclass(frozen=True)
class WindowIDSAnalysis(Result):
    """Result of :func:`analyse_window_ids`.

    Attributes
    ----------
    window, max_anomalies, p : the IDS (W, K) and the anomaly probability
    false_alarm_probability : P(Bin(W, p) > K), one window
    expected_steps_to_alarm : E[T], steps until the first alarm (``inf`` if it never comes)
    chain_states : number of transient states of the Markov chain (0 when not solved)
    status : Status.OK, or Status.NEVER when no alarm is possible (p = 0 or K >= W)
    seconds : float
    """

    window: int
    max_anomalies: int
    p: float
    false_alarm_probability: float
    expected_steps_to_alarm: float
    chain_states: int


MAX_WINDOW = 2**31 - 1
"""Longest window accepted (the binomial tail is computed in C integers)."""


def _short(v: object) -> str:
    text = repr(v)
    return text if len(text) <= 30 else text[:12] + "..."


def _check(window: int, max_anomalies: int, p: float) -> tuple[int, int, float]:
    if (isinstance(window, bool) or not isinstance(window, (int, np.integer)) or window < 1
            or window > MAX_WINDOW):
        raise InputError(f"the window W (--window) must be an integer from 1 to {MAX_WINDOW}, got {_short(window)}")
    if (isinstance(max_anomalies, bool) or not isinstance(max_anomalies, (int, np.integer)) or max_anomalies < 0
            or max_anomalies > MAX_WINDOW):
        raise InputError(f"the maximum number of anomalies K (--max-anomalies) must be an integer from 0 to "
                         f"{MAX_WINDOW}, got {_short(max_anomalies)}")
    try:
        pf = float(p)
    except (TypeError, ValueError):
        raise InputError(f"the anomaly probability p (--p) must be a number in [0, 1], got {_short(p)}") from None
    if not (0.0 <= pf <= 1.0):  # also rejects NaN
        raise InputError(f"the anomaly probability p (--p) must be in [0, 1], got {_short(p)}")
    return int(window), int(max_anomalies), pf


def window_false_alarm_probability(window: int, max_anomalies: int, p: float) -> float:
    """Probability that one window of W steps holds more than K anomalies: ``P(Bin(W, p) > K)``.

    >>> round(window_false_alarm_probability(4, 1, 0.1), 4)
    0.0523
    """
    w, k, pf = _check(window, max_anomalies, p)
    if k >= w:
        return 0.0
    return float(binom.sf(k, w, pf))


def _patterns(bits: int, k: int) -> list[int]:
    """All bit masks over ``bits`` bits with at most k ones (bit 0 = the latest step)."""
    out = []
    for c in range(min(k, bits) + 1):
        for ones in combinations(range(bits), c):
            out.append(sum(1 << i for i in ones))
    return out


def _chain_size(bits: int, k: int, limit: int | None = None) -> int:
    """Number of bit masks over ``bits`` bits with at most k ones; stops counting once past
    ``limit`` (huge windows would take long to count exactly)."""
    n, term = 0, 1  # term = comb(bits, c)
    for c in range(min(k, bits) + 1):
        n += term
        if limit is not None and n > limit:
            return n
        term = term * (bits - c) // (c + 1)
    return n


def expected_steps_to_first_alarm(window: int, max_anomalies: int, p: float) -> float:
    """Expected step of the first alarm of the sliding-window IDS, from an empty history.

    Step 1 is the first step; the answer counts the alarming step itself. ``inf`` when no
    alarm can happen (p = 0 or K >= W).

    Raises
    ------
    ValueError
        Bad W, K or p, or a Markov chain of more than :data:`MAX_CHAIN_STATES` states.

    >>> round(expected_steps_to_first_alarm(1, 0, 0.25), 6)   # geometric: 1 / p
    4.0
    """
    w, k, pf = _check(window, max_anomalies, p)
    if k >= w or pf == 0.0:
        return math.inf
    return _solve(w, k, pf)[0]


def _solve(w: int, k: int, p: float) -> tuple[float, int]:
    bits = w - 1
    n = _chain_size(bits, k, MAX_CHAIN_STATES)
    if n > MAX_CHAIN_STATES:
        raise InputError(f"the Markov chain of a window IDS with W = {w} (--window), K = {k} (--max-anomalies) has "
                         f"more than {MAX_CHAIN_STATES} states, over the limit")
    states = _patterns(bits, k)
    index = {s: i for i, s in enumerate(states)}
    full = (1 << bits) - 1
    rows, cols, vals = [], [], []
    for i, s in enumerate(states):
        ones = bin(s).count("1")
        for bit, prob in ((0, 1.0 - p), (1, p)):
            if prob == 0.0 or ones + bit > k:  # ones + bit anomalies in the window ending now
                continue                       # > K: the alarm (absorbing)
            t = ((s << 1) | bit) & full
            rows.append(i)
            cols.append(index[t])
            vals.append(prob)
    q = sp.csr_matrix((vals, (rows, cols)), shape=(n, n))
    a = (sp.identity(n, format="csc") - q).tocsc()
    times = np.atleast_1d(spla.spsolve(a, np.ones(n)))  # Kemeny-Snell: t = (I - Q)^-1 1
    return float(times[index[0]]), n


def analyse_window_ids(window: int, max_anomalies: int, p: float) -> WindowIDSAnalysis:
    """Both numbers for a window IDS (alarm when more than K anomalies in W steps) with anomaly rate p.

    Parameters
    ----------
    window : int
        W >= 1.
    max_anomalies : int
        K >= 0.
    p : float
        Anomaly probability per step, in [0, 1].

    Returns
    -------
    WindowIDSAnalysis

    Raises
    ------
    ValueError
        W < 1, K < 0, p outside [0, 1], or a chain over :data:`MAX_CHAIN_STATES` states.
    """
    t0 = time.perf_counter()
    w, k, pf = _check(window, max_anomalies, p)
    fa = window_false_alarm_probability(w, k, pf)
    if k >= w or pf == 0.0:
        return WindowIDSAnalysis(Status.NEVER, w, k, pf, fa, math.inf, 0, seconds=time.perf_counter() - t0)
    et, n = _solve(w, k, pf)
    return WindowIDSAnalysis(Status.OK, w, k, pf, fa, et, n, seconds=time.perf_counter() - t0)


def simulate_first_alarm(window: int, max_anomalies: int, p: float, rng: np.random.Generator,
                         runs: int = 10_000, max_steps: int = 10_000) -> NDArray[np.int64]:
    """Monte Carlo: the step of the first alarm in each of ``runs`` independent runs.

    Each run draws anomaly bits with probability p, starting from an empty history, and
    reports the first step t (1-based) whose window of the last W steps holds more than K
    anomalies; runs without an alarm within ``max_steps`` report ``max_steps + 1``.

    >>> t = simulate_first_alarm(1, 0, 1.0, np.random.default_rng(0), runs=3, max_steps=5)
    >>> t.tolist()
    [1, 1, 1]
    """
    w, k, pf = _check(window, max_anomalies, p)
    out = np.empty(runs, dtype=np.int64)
    chunk = max(1, 4_000_000 // max(max_steps, 1))  # bound the memory of one batch
    lag = np.maximum(np.arange(1, max_steps + 1) - w, 0)
    for start in range(0, runs, chunk):
        m = min(chunk, runs - start)
        bits = rng.random((m, max_steps)) < pf
        c = np.zeros((m, max_steps + 1), dtype=np.int32)
        np.cumsum(bits, axis=1, out=c[:, 1:])
        alarm = (c[:, 1:] - c[:, lag]) > k  # anomalies in the window ending at step t
        out[start:start + m] = np.where(alarm.any(axis=1), alarm.argmax(axis=1) + 1, max_steps + 1)
    return out
