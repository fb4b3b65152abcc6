"""SplitMix64: one tiny random stream implemented identically in Python and in the numba kernel.

The reference minimax-Q loop and the fast kernel draw every random number from this stream, so
with the same starting state they make the same choices and produce bit-identical Q-tables
(the equivalence test in ``tests/learning/test_kernel.py`` checks it). The state is one unsigned
64-bit integer; a run derives it from its :class:`numpy.random.SeedSequence`
(:func:`stream_state`), so there is still one seed per run (docs/style.md §8).

A uniform draw is ``(z >> 11) * 2**-53`` for the 64-bit output ``z``: an exact multiple of
``2**-53`` in ``[0, 1)``, the same float in both implementations. The numba version of
:meth:`SplitMix64.next` is ``secplan.learning.kernel.splitmix_next``.

References
----------
Steele, Lea, Flood, "Fast splittable pseudorandom number generators", OOPSLA 2014 (SplitMix);
Vigna, ``splitmix64.c`` (the constants used here), https://prng.di.unimi.it/splitmix64.c
"""

from __future__ import annotations

import numpy as np

__all__ = ["SplitMix64", "stream_state", "MASK64", "GOLDEN", "MIX1", "MIX2", "TO_UNIT"]

MASK64 = (1 << 64) - 1
GOLDEN = 0x9E3779B97F4A7C15
MIX1 = 0xBF58476D1CE4E5B9
MIX2 = 0x94D049BB133111EB
TO_UNIT = 2.0**-53


def stream_state(seed: int | np.random.SeedSequence) -> int:
    """The 64-bit starting state of a run's stream, drawn from its ``SeedSequence``.

    Examples
    --------
    >>> stream_state(0) == stream_state(np.random.SeedSequence(0))
    True
    >>> 0 <= stream_state(7) < 2**64
    True
    """
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    return int(ss.generate_state(1, dtype=np.uint64)[0])


class SplitMix64:
    """The stream in plain Python (the reference loop's generator).

    It offers ``random()`` like :class:`numpy.random.Generator`, so the environment's samplers
    accept either.

    Examples
    --------
    >>> g = SplitMix64(0)
    >>> hex(g.next())   # first output of Vigna's splitmix64.c from state 0
    '0xe220a8397b1dcdaf'
    >>> 0.0 <= g.random() < 1.0
    True
    """

    __slots__ = ("state",)

    def __init__(self, state: int) -> None:
        self.state = int(state) & MASK64

    def next(self) -> int:
        """The next 64-bit output."""
        self.state = (self.state + GOLDEN) & MASK64
        z = self.state
        z = ((z ^ (z >> 30)) * MIX1) & MASK64
        z = ((z ^ (z >> 27)) * MIX2) & MASK64
        return z ^ (z >> 31)

    def random(self) -> float:
        """A uniform float in [0, 1), a multiple of 2**-53."""
        return (self.next() >> 11) * TO_UNIT
