"""Cross-check strategy evaluations with Storm: the induced MDP (:mod:`secplan.verify.storm.induced`)
checked with the ORIGINAL LTL formula (the only module that imports stormpy for checking).

Storm settings: the sound environment with interval iteration and an
absolute precision; ``Pmin`` on the LTL formula (never ``Pmin`` with ``HOA:``, which silently
maximises); no LTL scheduler extraction (it crashes on some models); the formula printed fully
parenthesised (Storm's parser binds X, F, G weaker than &).

References
----------
Hensel, Junges, Katoen, Quatmann, Volk, "The probabilistic model checker Storm", STTT 2022;
stormpy 2.0 (``SparseMatrixBuilder``, ``SparseMdp``, ``model_checking``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from secplan.models.game import Owner
from secplan.verify.ltl import parse, to_storm
from secplan.verify.problem.product import Product
from secplan.verify.status import Result, Status

from secplan.verify.storm.induced import InducedMDP, StormBridgeError, induced_mdp

__all__ = [
    "StormCheck",
    "to_stormpy",
    "MINMAX_METHODS",
    "rabin_formula",
    "storm_formula",
    "storm_check",
    "check_induced",
    "check_controller",
    "check_attacker",
]


@dataclass(frozen=True, eq=False)
class StormCheck(Result):
    """Storm's values at the checked product states.

    Attributes
    ----------
    status : Status.OK
    values : float64 (N,)  Storm's P_opt[X phi] at the pre-state of every checked state, NaN elsewhere
    checked : bool (N,)
    formula : str  the property text given to Storm
    storm_states, storm_choices, storm_transitions : int
    build_seconds : float  building the induced MDP and the Storm model
    check_seconds : float  Storm's model checking call only
    seconds : float  both
    """

    values: NDArray[np.float64]
    checked: NDArray[np.bool_]
    formula: str
    storm_states: int
    storm_choices: int
    storm_transitions: int
    build_seconds: float
    check_seconds: float


def to_stormpy(mdp: InducedMDP) -> Any:
    """A ``stormpy.SparseMdp`` of ``mdp`` (bulk ``SparseMatrixBuilder``); pre-states are ``init``."""
    import stormpy
    from stormpy.datastructures import BitVector, SparseMatrixBuilder
    from stormpy.models import SparseModelComponents, StateLabeling

    M = mdp.num_states
    b = SparseMatrixBuilder[float](
        rows=0, columns=0, entries=0, force_dimensions=False, has_custom_row_grouping=True, row_groups=M
    )
    rows = mdp.entry_choice
    b.add_next_values(rows.tolist(), mdp.successor.tolist(), mdp.probability.tolist(), mdp.row_start[:-1].tolist())
    lab = StateLabeling(M)
    if "init" in mdp.labels:
        raise StormBridgeError("an atomic proposition is named 'init', which Storm reserves for initial states")
    lab.add_label("init")
    lab.set_states("init", BitVector(M, [int(i) for i in np.flatnonzero(mdp.node_letter < 0)]))
    for name, mask in mdp.labels.items():
        lab.add_label(name)
        lab.set_states(name, BitVector(M, [int(i) for i in np.flatnonzero(mask)]))
    comp = SparseModelComponents[float](transition_matrix=b.build(), state_labeling=lab)
    return stormpy.models.SparseMdp[float](comp)


#: Storm's min-max methods that :func:`storm_check` offers
MINMAX_METHODS = ("interval", "lp")


def _environment(precision: float, minmax: str = "interval") -> Any:
    import stormpy
    from stormpy import environments as E

    if minmax not in MINMAX_METHODS:
        raise ValueError(f"minmax must be one of {MINMAX_METHODS}, not {minmax!r}")
    if minmax == "lp":  # no bounds, but it finishes where the iterations stall (docs/semantics.md §9)
        env = E.Environment()
        env.solver().min_max().method = E.MinMaxMethod.LINEAR_PROGRAMMING
        return env
    env = E.sound()
    mm = env.solver().min_max()
    mm.method = E.MinMaxMethod.INTERVAL_ITERATION
    mm.precision = stormpy.Rational(repr(float(precision)))
    mm.relative_termination_criterion = False
    return env


def rabin_formula(num_pairs: int) -> str:
    """The transition-based Rabin condition over the mark labels of :func:`induced_mdp`
    (``mark_labels=True``), in secplan syntax.

    >>> rabin_formula(2)
    '(FG !C0 & GF B0) | (FG !C1 & GF B1)'
    """
    if num_pairs == 0:
        return "false"
    return " | ".join(f"(FG !C{i} & GF B{i})" for i in range(num_pairs))


def storm_formula(formula: str) -> str:
    """``formula`` (secplan syntax) printed for Storm's parser, fully parenthesised."""
    return to_storm(parse(formula))


def storm_check(
    product: Product,
    strategy: ArrayLike,
    fixed: Owner | int,
    formula: str | None,
    states: NDArray[np.bool_] | None = None,
    precision: float = 1e-10,
    mark_labels: bool = False,
    minmax: str = "interval",
) -> StormCheck:
    """Storm's optimum of ``formula`` for the non-fixed player (Pmin for the attacker, Pmax for
    the controller) at the checked product states (default: automaton in its initial state).

    ``minmax``: Storm's min-max method, "interval" (sound interval iteration to absolute
    ``precision``, the default) or "lp" (Storm's linear program: no error bound, but it
    finishes on induced MDPs where the iterations stall, e.g. the task sequence's exact
    strategies).

    ``formula=None`` checks the product's own Rabin condition through mark labels
    (:func:`rabin_formula`); then every product state can be checked, whatever its automaton
    state."""
    t0 = time.perf_counter()
    fixed = Owner(int(fixed))
    if formula is None:
        mark_labels = True
        formula = rabin_formula(product.num_pairs)
    mdp = induced_mdp(product, strategy, fixed, states, mark_labels=mark_labels)
    t_mdp = time.perf_counter() - t0
    vec, text, t_build, t_check = check_induced(mdp, formula, fixed, precision, minmax)
    values = np.full(product.num_states, np.nan)
    chk = mdp.pre_state >= 0
    values[chk] = vec[mdp.pre_state[chk]]
    values.setflags(write=False)
    return StormCheck(Status.OK, values, chk, text, mdp.num_states, mdp.num_choices, mdp.num_entries,
                      t_mdp + t_build, t_check, seconds=t_mdp + t_build + t_check)


def check_induced(
    mdp: InducedMDP,
    formula: str,
    fixed: Owner | int = Owner.CONTROLLER,
    precision: float = 1e-10,
    minmax: str = "interval",
) -> tuple[NDArray[np.float64], str, float, float]:
    """Storm's check of an :class:`InducedMDP` already built (the second half of
    :func:`storm_check`): ``(values at every Storm state, property text, seconds building the
    stormpy model, seconds of Storm's model checking call)``."""
    import stormpy

    fixed = Owner(int(fixed))
    t0 = time.perf_counter()
    model = to_stormpy(mdp)
    opt = "Pmin" if fixed == Owner.CONTROLLER else "Pmax"
    text = f"{opt}=? [X ({storm_formula(formula)})]"
    props = stormpy.parse_properties(text)
    env = _environment(precision, minmax)
    t1 = time.perf_counter()
    res = stormpy.model_checking(model, props[0], environment=env)
    t2 = time.perf_counter()
    if res is None:
        raise StormBridgeError(f"Storm returned no result for {text}")
    return np.asarray(res.get_value_vector(), dtype=np.float64), text, t1 - t0, t2 - t1


def check_controller(product: Product, controller: ArrayLike, formula: str | None, **kw: Any) -> StormCheck:
    """Storm's ``Pmin`` of ``formula`` against a fixed controller strategy (compare with
    :func:`secplan.verify.evaluation.evaluate_controller`)."""
    return storm_check(product, controller, Owner.CONTROLLER, formula, **kw)


def check_attacker(product: Product, attacker: ArrayLike, formula: str | None, **kw: Any) -> StormCheck:
    """Storm's ``Pmax`` of ``formula`` against a fixed attacker strategy (compare with
    :func:`secplan.verify.evaluation.evaluate_attacker`)."""
    return storm_check(product, attacker, Owner.ATTACKER, formula, **kw)
