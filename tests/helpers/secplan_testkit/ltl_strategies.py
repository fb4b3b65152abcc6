"""Hypothesis strategies for LTL formulas and lasso words, shared by the LTL tests."""

from hypothesis import strategies as st

from secplan.verify.ltl.ast import (
    FALSE, TRUE, And, Atom, BoundedFinally, BoundedGlobally, Equiv, Finally, Globally, Implies,
    Next, NextN, Not, Or, Release, StrongRelease, Until, WeakUntil, Xor,
)

APS = ("a", "b", "c")

_UNARY = [Not, Next, Finally, Globally]
_BINARY = [Implies, Equiv, Xor, Until, Release, WeakUntil, StrongRelease]


def _extend(children, bounded: bool):
    opts = [
        st.tuples(st.sampled_from(_UNARY), children).map(lambda t: t[0](t[1])),
        st.tuples(st.sampled_from(_BINARY), children, children).map(lambda t: t[0](t[1], t[2])),
        st.lists(children, min_size=2, max_size=3).map(lambda xs: And(tuple(xs))),
        st.lists(children, min_size=2, max_size=3).map(lambda xs: Or(tuple(xs))),
    ]
    if bounded:
        bnd = st.tuples(st.integers(0, 2), st.integers(0, 2)).map(lambda t: (min(t), max(t)))
        opts += [
            st.tuples(st.integers(0, 2), children).map(lambda t: NextN(t[0], t[1])),
            st.tuples(bnd, children).map(lambda t: BoundedFinally(t[0][0], t[0][1], t[1])),
            st.tuples(bnd, children).map(lambda t: BoundedGlobally(t[0][0], t[0][1], t[1])),
        ]
    return st.one_of(opts)


def formulas(aps=APS, max_leaves: int = 8, bounded: bool = True, constants: bool = True):
    """Random formulas over ``aps`` using every operator of the AST."""
    leaves = [st.sampled_from([Atom(p) for p in aps])]
    if constants:
        leaves.append(st.sampled_from([TRUE, FALSE]))
    return st.recursive(st.one_of(leaves), lambda c: _extend(c, bounded), max_leaves=max_leaves)


def letters(aps=APS):
    return st.frozensets(st.sampled_from(aps))


def lassos(aps=APS, max_prefix: int = 3, max_cycle: int = 4):
    """A lasso word u . v^omega as (u, v): lists of frozensets of propositions, v non-empty."""
    return st.tuples(st.lists(letters(aps), max_size=max_prefix),
                     st.lists(letters(aps), min_size=1, max_size=max_cycle))
