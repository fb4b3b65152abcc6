"""The product game as environments of the field's conventions, and policies checked exactly.

- :class:`ProductGameEnv` (:mod:`.aec`): PettingZoo AEC, controller against attacker.
- :class:`ControllerEnv` (:mod:`.controller`): Gymnasium, the controller against a fixed
  attacker (none, the exact optimal one, or a strategy file).
- :func:`evaluate_policy` (:mod:`.policy`): the exact worst-case value of any policy callable
  (observation -> action or probability vector) against the attacker's best response.
- :class:`ObservationLayout` (:mod:`.observation`): what the agents see.

Rendering takes a drawing callable, so this layer does not import ``reports``;
``secplan.reports.envs`` registers the Gymnasium ids with the grid drawing of ``secplan.reports.plots``.
"""

from secplan.learning.envs.aec import AGENTS, ProductGameEnv, Renderer, start_states
from secplan.learning.envs.controller import ATTACKERS, ControllerEnv, attacker_strategy, make_controller_env
from secplan.learning.envs.observation import ObservationLayout
from secplan.learning.envs.policy import PolicyError, PolicyEvaluation, evaluate_policy, query_policy
from secplan.learning.envs.rollout import Move, advance

__all__ = [
    "AGENTS", "ProductGameEnv", "Renderer", "start_states",
    "ATTACKERS", "ControllerEnv", "attacker_strategy", "make_controller_env",
    "ObservationLayout",
    "PolicyError", "PolicyEvaluation", "evaluate_policy", "query_policy",
    "Move", "advance",
]
