"""Model-free minimax-Q on the product game (samples only).

The environment (:class:`ProductEnvironment`) samples the product of a game and a DRA on the
fly; :func:`run_reference` is the plain minimax-Q loop and :func:`run_fast` its numba twin
(same stream, same table); :func:`learn` runs the kernel with checkpoints, learning curves and
strategy files (``secplan learn``).
"""

from secplan.learning.checkpoint import Checkpoint, CheckpointError, load_checkpoint, save_checkpoint
from secplan.learning.config import MinimaxQConfig, linear_decay
from secplan.learning.environment import Discounts, ProductEnvironment, Transition, prune_marks
from secplan.learning.greedy import best_pair, greedy_strategies
from secplan.learning.kernel import run_fast
from secplan.learning.minimax_q import new_values, run_reference
from secplan.learning.random_stream import SplitMix64, stream_state
from secplan.learning.run import LearningResult, checkpoint_marks, learn

__all__ = [
    "Checkpoint", "CheckpointError", "load_checkpoint", "save_checkpoint",
    "MinimaxQConfig", "linear_decay",
    "Discounts", "ProductEnvironment", "Transition", "prune_marks",
    "best_pair", "greedy_strategies",
    "run_fast", "new_values", "run_reference",
    "SplitMix64", "stream_state",
    "LearningResult", "checkpoint_marks", "learn",
]
