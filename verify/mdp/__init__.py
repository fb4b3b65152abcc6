"""MDP analysis on sparse arrays: end components, acceptance, Prob0/Prob1, reachability.

Every function takes an MDP in Storm's sparse layout -- any object with ``row_start`` (N+1,),
``entry_start`` (R+1,), ``successor`` (E,) and ``probability`` (E,), such as a
:class:`secplan.models.game.Game`, a :class:`secplan.verify.problem.product.Product` or a :class:`SparseMDP` -- and an
optional ``allowed`` (R,) boolean mask of the choices that may be used (how a fixed strategy of
the other player is applied without copying the model). Owners are ignored.

References
----------
Baier and Katoen, *Principles of Model Checking*, MIT Press 2008, Chapter 10.6.
"""

from secplan.models.sparse import SparseMDP
from secplan.verify.mdp.acceptance import TargetRegion, accepting_end_components, rabin_targets, streett_targets
from secplan.verify.mdp.end_components import EndComponents, maximal_end_components
from secplan.verify.mdp.precomputation import prob0_max, prob0_min, prob1_max, prob1_min, reachable_from
from secplan.verify.mdp.reachability import ReachabilityResult, max_reachability, min_reachability

__all__ = [
    "SparseMDP",
    "EndComponents",
    "maximal_end_components",
    "TargetRegion",
    "accepting_end_components",
    "rabin_targets",
    "streett_targets",
    "prob0_max",
    "prob1_max",
    "prob0_min",
    "prob1_min",
    "reachable_from",
    "ReachabilityResult",
    "max_reachability",
    "min_reachability",
]
