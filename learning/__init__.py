"""Model-free minimax-Q on the product game (samples only).

The environment (:class:`ProductEnvironment`) samples the product of a game and a DRA on the
fly; :func:`run_reference` is the plain minimax-Q loop and :func:`run_fast` its numba twin
(same stream, same table); :func:`learn` runs the kernel with checkpoints, learning curves and
strategy files (``secplan learn``), extracting the controller greedily, lexicographically
(:func:`lexicographic_controller`) or loop-safely (:func:`progress_controller`); one resolver
(:func:`resolve_config`) turns a preset and options into the configuration of a run.
"""

from secplan.learning.checkpoint import Checkpoint, CheckpointError, load_checkpoint, save_checkpoint
from secplan.learning.config import PRESETS, MinimaxQConfig, linear_decay, resolve_config
from secplan.learning.sampler import Discounts, ProductEnvironment, Transition, prune_marks
from secplan.learning.extraction import (
    best_pair,
    extract_controller,
    greedy_strategies,
    lexicographic_controller,
    progress_controller,
)
from secplan.learning.kernel import run_fast
from secplan.learning.minimax_q import new_values, run_reference
from secplan.learning.random_stream import SplitMix64, stream_state
from secplan.learning.run import LearningResult, checkpoint_marks, learn

__all__ = [
    "Checkpoint", "CheckpointError", "load_checkpoint", "save_checkpoint",
    "MinimaxQConfig", "PRESETS", "linear_decay", "resolve_config",
    "Discounts", "ProductEnvironment", "Transition", "prune_marks",
    "best_pair", "extract_controller", "greedy_strategies", "lexicographic_controller", "progress_controller",
    "run_fast", "new_values", "run_reference",
    "SplitMix64", "stream_state",
    "LearningResult", "checkpoint_marks", "learn",
]
