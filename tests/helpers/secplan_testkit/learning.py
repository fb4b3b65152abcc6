"""Small games and automata shared by the learning tests (hand-made, no translator needed)."""

from __future__ import annotations

import numpy as np

from secplan.models.game import SILENT, GameBuilder, Owner
from secplan.models.grid import GridWorld, compile_grid
from secplan.verify.automata.dra import DRA, fin_bit, inf_bit
from secplan.verify.problem.product import build_product


def random_dra(ap, num_states: int, num_pairs: int, seed: int) -> DRA:
    """A random complete DRA over ``ap`` (each (state, letter) gets a random target and marks)."""
    rng = np.random.default_rng(seed)
    table: dict = {}

    def delta(q, letter):
        key = (q, letter)
        if key not in table:
            table[key] = (int(rng.integers(num_states)), int(rng.integers(1 << (2 * num_pairs))))
        return table[key]

    return DRA.from_function(ap, num_states, 0, num_pairs, delta)


def small_grid(shape=(3, 3)):
    labels = {(0, 0): {"b"}, (shape[0] - 1, shape[1] - 1): {"c"}}
    return compile_grid(GridWorld(shape, labels=labels))


def surrogate_values(game, dra, gamma, gamma_B, gamma_C, pair=0, iterations=20000):
    """Exact value iteration of the Prop. 1 surrogate on the full product (uses probabilities:
    the independent oracle). Returns (product, V over product states, Q over product rows)."""
    P = build_product(game, dra, initial=np.arange(game.num_states))
    silent = P.letter == SILENT
    in_c = (P.marks & fin_bit(pair)) != 0
    in_b = ((P.marks & inf_bit(pair)) != 0) & ~in_c
    r = np.where(silent, 0.0, np.where(in_b, 1.0 - gamma_B, 0.0))
    d = np.where(silent, 1.0, np.where(in_c, gamma_C, np.where(in_b, gamma_B, gamma)))
    ec = P.entry_choice
    cs = P.choice_state
    V = np.zeros(P.num_states)
    for _ in range(iterations):
        Qr = np.bincount(ec, weights=P.probability * (r + d * V[P.successor]), minlength=P.num_choices)
        hi = np.maximum.reduceat(Qr, P.row_start[:-1])
        lo = np.minimum.reduceat(Qr, P.row_start[:-1])
        newV = np.where(P.owner == Owner.CONTROLLER, hi, np.where(P.owner == Owner.ATTACKER, lo, hi))
        if np.max(np.abs(newV - V)) < 1e-13:
            V = newV
            break
        V = newV
    Qr = np.bincount(ec, weights=P.probability * (r + d * V[P.successor]), minlength=P.num_choices)
    del cs
    return P, V, Qr


def nature_cycle_game():
    """A controller state with two choices; one leads into a nature chain that cycles among
    nature states (never returning), the other back to the controller."""
    b = GameBuilder(ap=["p", "q"])
    c = b.add_state(Owner.CONTROLLER, "c")
    n1 = b.add_state(Owner.NATURE, "n1")
    n2 = b.add_state(Owner.NATURE, "n2")
    b.add_choice(c, "stay", [(c, 0.7, {"q"}), (n1, 0.3, ())])
    b.add_choice(c, "go", {n1: 1.0})
    b.add_choice(n1, "m", [(n2, 0.5, {"p"}), (n1, 0.5, ())])
    b.add_choice(n2, "m", [(n1, 0.6, ()), (n2, 0.4, {"p", "q"})])
    return b.build(initial=c)
