"""Storm as an independent cross-check: the MDP a fixed strategy induces (:mod:`.induced`, numpy)
and its check by stormpy with the original LTL formula (:mod:`.bridge`)."""

from secplan.verify.storm.bridge import (
    MINMAX_METHODS,
    StormCheck,
    check_attacker,
    check_controller,
    check_induced,
    rabin_formula,
    storm_check,
    storm_formula,
    to_stormpy,
)
from secplan.verify.storm.induced import InducedMDP, StormBridgeError, induced_mdp

__all__ = [
    "StormBridgeError", "InducedMDP", "induced_mdp",
    "MINMAX_METHODS", "StormCheck", "to_stormpy", "rabin_formula", "storm_formula", "storm_check", "check_induced",
    "check_controller", "check_attacker",
]
