"""Model-free minimax-Q on the product game (samples only).

The environment (:class:`ProductEnvironment`) samples the product of a game and a DRA on the
fly; :func:`run_reference` is the plain minimax-Q loop and :func:`run_fast` its numba twin
(same stream, same table); :func:`minimax_q` runs either and returns greedy strategies.
"""

from .config import MinimaxQConfig, linear_decay
from .environment import Discounts, ProductEnvironment, Transition
from .kernel import run_fast
from .minimax_q import new_values, run_reference
from .random_stream import SplitMix64, stream_state

__all__ = [
    "MinimaxQConfig", "linear_decay",
    "Discounts", "ProductEnvironment", "Transition",
    "run_fast", "new_values", "run_reference",
    "SplitMix64", "stream_state",
]
