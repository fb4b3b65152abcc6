"""The small product the Examples of :mod:`secplan.verify.evaluation.evaluate` and
:mod:`secplan.verify.evaluation.exact` evaluate (one copy of the game for both)."""

from __future__ import annotations

from secplan.models.game import GameBuilder, Owner
from secplan.verify.automata.dra import DRA, Edge, inf_bit
from secplan.verify.problem.product import Product, build_product

__all__ = ["stay_or_leave"]


def stay_or_leave() -> Product:
    """One controller state that may stay on a B_0 loop (win) or leave to an attacker state that
    may move to a losing sink or go back, in product with the DRA of ``GF p``.

    The game: controller ``c`` -stay-> nature ``n`` -tick (letter p)-> ``c``, or ``c`` -leave->
    attacker ``x``, who goes back to ``n`` or kills: -> sink ``z`` (letter {}), which loops.
    Staying wins surely (value 1); leaving loses against the killing attacker (value 0).

    >>> P = stay_or_leave()
    >>> P.num_states, P.owner.tolist() == [Owner.CONTROLLER, Owner.NATURE, Owner.ATTACKER, Owner.NATURE]
    (4, True)
    """
    b = GameBuilder(ap=["p"])
    c = b.add_state(Owner.CONTROLLER)
    n = b.add_state(Owner.NATURE)
    x = b.add_state(Owner.ATTACKER)
    z = b.add_state(Owner.NATURE)
    b.add_choice(c, "stay", {n: 1.0})
    b.add_choice(c, "leave", {x: 1.0})
    b.add_choice(n, "tick", {c: 1.0}, letter={"p"})
    b.add_choice(x, "back", {n: 1.0})
    b.add_choice(x, "kill", {z: 1.0})
    b.add_choice(z, "sink", {z: 1.0}, letter=())
    gfp = DRA(("p",), 0, 1, ((Edge(((1, 0),), 0, inf_bit(0)), Edge(((0, 1),), 0, 0)),))
    return build_product(b.build(initial=c), gfp)
