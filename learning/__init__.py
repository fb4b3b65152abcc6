"""Model-free minimax-Q on the product game (samples only).

The environment (:class:`ProductEnvironment`) samples the product of a game and a DRA on the
fly; :func:`run_reference` is the plain minimax-Q loop and :func:`run_fast` its numba twin
(same stream, same table); :func:`learn` runs the kernel with checkpoints, learning curves and
strategy files (``secplan learn``), extracting the controller greedily, lexicographically
(:func:`lexicographic_controller`) or loop-safely (:func:`progress_controller`);
:func:`learn_preset` learns with a preset over several seeds and certifies the runs.
"""

from secplan.learning.checkpoint import Checkpoint, CheckpointError, load_checkpoint, save_checkpoint
from secplan.learning.config import PRESETS, MinimaxQConfig, linear_decay
from secplan.learning.environment import Discounts, ProductEnvironment, Transition, prune_marks
from secplan.learning.greedy import best_pair, greedy_strategies
from secplan.learning.lexicographic import lexicographic_controller
from secplan.learning.progress import progress_controller
from secplan.learning.kernel import run_fast
from secplan.learning.minimax_q import new_values, run_reference
from secplan.learning.random_stream import SplitMix64, stream_state
from secplan.learning.run import LearningResult, checkpoint_marks, extract_controller, learn
from secplan.learning.presets import PresetRuns, learn_preset, preset_config

__all__ = [
    "Checkpoint", "CheckpointError", "load_checkpoint", "save_checkpoint",
    "MinimaxQConfig", "PRESETS", "linear_decay",
    "Discounts", "ProductEnvironment", "Transition", "prune_marks",
    "best_pair", "greedy_strategies", "lexicographic_controller", "progress_controller",
    "run_fast", "new_values", "run_reference",
    "SplitMix64", "stream_state",
    "LearningResult", "checkpoint_marks", "extract_controller", "learn",
    "PresetRuns", "learn_preset", "preset_config",
]
