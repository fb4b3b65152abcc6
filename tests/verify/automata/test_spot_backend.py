"""The optional Spot backend (verify/automata/spot.py): the sizes of docs/semantics.md §4 and language equivalence."""

import pytest

from secplan.verify.automata.hoa import to_hoa
from secplan.verify.automata.translate import translate

IDS1 = "F(anomaly & X anomaly & (X X attack | X X X attack))"
IDS2 = "F(anomaly & X(anomaly & X F<=1(attack & X F attack)))"
IDS2_REF = "F(anomaly & X anomaly & ((X X attack & X X X F attack) | (X X X attack & X X X X F attack)))"
TASK1 = "GF b & GF c & FG d"
TASK2 = "F(b & F(c & F(d & F e))) & G !a"

# docs/semantics.md §4, completed automata, one pair each
CASES = [(TASK1, 2), (TASK2, 6), (IDS1, 5), (IDS2, 6), (IDS2_REF, 6), (f"({IDS1}) | ({TASK1})", 9),
         (f"({IDS1}) | ({TASK2})", 25), (f"({IDS2}) | ({TASK1})", 11), (f"({IDS2}) | ({TASK2})", 31)]


@pytest.mark.requires_spot
@pytest.mark.parametrize("formula, states", CASES)
def test_case_study_sizes(formula, states):
    import spot

    a = translate(formula, backend="spot")
    a.check()
    assert (a.num_states, a.num_pairs) == (states, 1)
    f = spot.formula(formula.replace("F<=1", "F[0..1]"))
    assert spot.are_equivalent(spot.automaton(to_hoa(a)), f)


@pytest.mark.requires_spot
def test_two_pairs_when_needed_and_bad_formula():
    a = translate("GF a | FG b", backend="spot")
    assert (a.num_states, a.num_pairs) == (1, 2)
    with pytest.raises(ValueError, match="column 7"):
        translate("a U (b", backend="spot")


def test_unknown_backend():
    with pytest.raises(ValueError, match="unknown translator backend"):
        translate("a", backend="ltl3dra")
