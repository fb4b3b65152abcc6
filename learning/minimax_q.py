"""Turn-based minimax-Q on the product game: the plain reference loop (docs/semantics.md §8, docs/style.md §7).

The controller maximises and the attacker minimises the discounted surrogate of Prop. 1. Values
are kept per (game choice, automaton state) -- and per Rabin pair with ``multi_pair`` -- in one
float64 array ``values[p, q, r]`` of shape ``(P, Q, R_game)``: ``values[p].T`` is the (R_game, Q)
Q-table. V at a player state is the max (controller) or min (attacker) of its choices' values.
The learner never reads a probability: nature moves are sampled, one entry at a time.

The update (the same in :func:`run_reference` and the numba kernel ``secplan.learning.kernel``): when a
player at product state (s, q) has taken choice r, the environment is sampled through silent
entries and nature states until the next player state (s', q'), collecting the sampled reward R
and discount D of those entries (R = 0, D = 1 when they are all silent). Then

    Q(r, q) <- (1 - alpha) Q(r, q) + alpha (R + D V(s', q')).

For the grid game this is the attacker's update ``Q_att(x, a, q, a') <- ... r + d V(x', q')``
after a round, and the controller's own backup ``Q_ctl(x, q, a) <- V_att((x, a), q)`` (R = 0,
D = 1; the attacker state is reached deterministically, so with ``direct_moves``, the default,
this backup takes learning rate 1: the target is exact and Q_ctl is min_a' Q_att as in the
paper's joint table Q(x, q, a, a'), without lagging behind it). Its fixed point is exactly the
surrogate's Bellman equation V(ctl) = max_a V(att), V(att) = min_a' sum_x' p (r + d V(x')), so
minimax-Q converges to the values that ``verify``'s surrogate solver computes (under the usual
step-size and exploration conditions; Littman 1994). Because nature states are sampled one
entry at a time, R + D V is an unbiased sample of the backup.

An episode starts at a uniformly random controller state (a random cell) with a uniformly random
automaton state (and pair) and runs T time steps (lettered entries; for the grid, T rounds);
it ends at the first player state at or after step T, after that state's backups.

Games whose nature states can cycle among themselves (``ProductEnvironment.nature_cycles``;
never a grid) could keep a player's backup pending forever. There nature choices get values too
(a nature state's V is its only choice's), learned by the one-step sample backup
``Q(n, q) <- ... r + d V(next)``, and an episode ends right at step T, backing the pending
player choice up with R + D V(current state). Every fixed point is still the surrogate's
Bellman equation.

Exploration: epsilon-greedy for both players, one uniform draw u: if u < epsilon a second draw
picks a choice uniformly, else the greedy one. Ties between greedy choices are broken uniformly
at random by a further draw (``random_ties``, the default; with it off: the lowest index).
Without random ties a zero-initialised table makes the greedy controller repeat its first action
wherever nothing has been learned yet, and on the task-sequence case study no value ever reaches
the initial automaton state within the paper's budget. The final greedy strategies
(``secplan.learning.extraction.greedy``) break ties by the lowest index. Attacker-turn skipping
(``skip_attacker``): where every attack would complete the IDS the attacker plays its no-attack
choice and its V is that choice's value. Several Rabin pairs (``multi_pair``): the pair index is
drawn at the start of each episode and stays in the state; the greedy controller commits to one
pair per start, so its value is a lower bound on the game value (Bozkurt et al. 2020).

Counterfactual automaton updates (``counterfactual``, off by default; not in the paper): the
automaton is the known specification, so every game sample is replayed from *every* automaton
state x -- the pending choice's row is backed up at (row, x) with the rewards, discounts and
automaton run that the same entries give from x (Toro Icarte et al., "Reward machines", JAIR
2022, counterfactual experiences). Q times more updates per step, far fewer steps needed.

All randomness comes from one SplitMix64 stream (``secplan.learning.random_stream``), so the kernel
reproduces this loop bit for bit.

References
----------
Littman, "Markov games as a framework for multi-agent reinforcement learning", ICML 1994
(minimax-Q); Bozkurt, Wang, Pajic, ICRA 2021, Algorithm 1 and Prop. 1; Bozkurt, Wang, Zavlanos,
Pajic, ICRA 2020 (several Rabin pairs with the pair index in the state); Toro Icarte, Klassen,
Valenzano, McIlraith, "Reward Machines: Exploiting Reward Function Structure in Reinforcement
Learning", JAIR 73, 2022 (counterfactual experiences).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from secplan.models.game import Owner

from secplan.learning.config import MinimaxQConfig
from secplan.learning.sampler import ProductEnvironment
from secplan.learning.random_stream import SplitMix64

__all__ = ["new_values", "run_reference", "check_table"]


def new_values(env: ProductEnvironment, config: MinimaxQConfig) -> NDArray[np.float64]:
    """A zero value table of shape (P, Q, R_game) (P = 1 unless ``config.multi_pair``).

    Raises
    ------
    ValueError
        If the automaton has several Rabin pairs and ``multi_pair`` is off.
    """
    P = env.num_pairs
    if P > 1 and not config.multi_pair:
        raise ValueError(
            f"the automaton has {P} Rabin pairs; minimax-Q handles one pair, or several with "
            "multi_pair=True (pair index in the state, a lower bound)"
        )
    return np.zeros((P, env.num_aut_states, env.game.num_choices), dtype=np.float64)


def check_table(env: ProductEnvironment, config: MinimaxQConfig, values: NDArray[np.float64]) -> None:
    """The table and the environment must fit the configuration."""
    shape = (env.num_pairs, env.num_aut_states, env.game.num_choices)
    if values.shape != shape or values.dtype != np.float64:
        raise ValueError(f"values must be float64 of shape {shape}, got {values.dtype} {values.shape}")
    if env.pruned != config.prune_marks:
        raise ValueError(f"config.prune_marks is {config.prune_marks} but the environment was built with "
                         f"prune={env.pruned}")


def best_choice_with_ties(values, p: int, q: int, r0: int, nchoice: int, maximise: bool, u: float) -> int:
    """The ``int(u * ties)``-th (0-based) of the best choices of rows ``r0 .. r0 + nchoice - 1``."""
    v = values[p, q, r0]
    ties = 1
    for c in range(1, nchoice):
        x = values[p, q, r0 + c]
        if (x > v) if maximise else (x < v):
            v, ties = x, 1
        elif x == v:
            ties += 1
    j = int(u * ties)
    for c in range(nchoice):
        if values[p, q, r0 + c] == v:
            if j == 0:
                return c
            j -= 1
    return 0  # not reached


def run_reference(
    env: ProductEnvironment,
    config: MinimaxQConfig,
    values: NDArray[np.float64],
    rng_state: int,
    start_episode: int = 0,
    stop_episode: int | None = None,
    seen: NDArray[np.uint8] | None = None,
) -> int:
    """Run episodes ``start_episode .. stop_episode - 1`` of minimax-Q in plain Python.

    ``values`` (from :func:`new_values`) is updated in place. Returns the stream state after
    the last episode (pass it back to continue). ``seen`` (uint8, one per game entry), if
    given, gets a 1 at every entry sampled: the game graph the samples revealed (what the
    ``progress`` extraction may use; never a probability).

    Examples
    --------
    A controller that can stay in ``p`` forever or leave for a dead end wins GF p:

    >>> from secplan.models.game import GameBuilder
    >>> from secplan.verify.automata.dra import DRA, Edge, inf_bit
    >>> b = GameBuilder(ap=["p"]); s = b.add_state(Owner.CONTROLLER); t = b.add_state(Owner.NATURE)
    >>> b.add_choice(s, "stay", {s: 1.0}, letter={"p"}); b.add_choice(s, "leave", {t: 1.0}, letter=())
    >>> b.add_choice(t, "dead", {t: 1.0}, letter=())
    >>> dra = DRA(("p",), 0, 1, ((Edge(((1, 0),), 0, inf_bit(0)), Edge(((0, 1),), 0, 0)),))
    >>> env = ProductEnvironment.build(b.build(), dra)
    >>> cfg = MinimaxQConfig(episodes=200, steps=100)
    >>> v = new_values(env, cfg); _ = run_reference(env, cfg, v, 1)
    >>> bool(v[0, 0, 0] > 0.9 > v[0, 0, 1])
    True
    """
    # -- setup: the game's arrays as plain lookups (the loop below reads only these) ----------
    check_table(env, config, values)
    game = env.game
    owner, row_start, successor, letter = game.owner, game.row_start, game.successor, game.letter
    aut_next, entry_class = env.aut_next, env.entry_class
    P, Q = values.shape[0], values.shape[1]
    if config.skip_attacker:
        skip, forced = env.attacker_skip(config.attack_ap)
    else:
        skip, forced = np.zeros((game.num_states, Q), dtype=bool), np.full(game.num_states, -1)
    learn_nature = env.nature_cycles  # nature chains that may never return to a player
    rng = SplitMix64(rng_state)
    stop = config.episodes if stop_episode is None else stop_episode
    T = config.steps
    random_ties = config.random_ties
    direct = env.direct_rows if config.direct_moves else np.zeros(game.num_choices, dtype=bool)
    counterfactual = config.counterfactual
    if seen is None:
        seen = np.zeros(game.num_entries, dtype=np.uint8)
    # the schedules of all episodes (MinimaxQConfig.schedule, the kernel reads the same arrays)
    alphas, epsilons, discs = config.schedule(start_episode, max(stop, start_episode))
    cR: list[float] = []
    cD: list[float] = []
    cq: list[int] = []

    def state_value(values: NDArray[np.float64], p: int, q: int, s: int) -> float:
        """V(s, q): max or min of the choice values (the forced one where skipped)."""
        r0 = int(row_start[s])
        if owner[s] == Owner.ATTACKER and skip[s, q]:
            return values[p, q, r0 + int(forced[s])]
        v = values[p, q, r0]
        for c in range(1, int(row_start[s + 1]) - r0):
            x = values[p, q, r0 + c]
            if (x > v) if owner[s] == Owner.CONTROLLER else (x < v):
                v = x
        return v

    for k in range(start_episode, stop):
        # -- schedules for episode k ------------------------------------------------------------
        i = k - start_episode
        alpha = float(alphas[i])
        epsilon = float(epsilons[i])
        g, g_B, g_C = (float(x) for x in discs[i])
        rewards, discount = [0.0, 1.0 - g_B, 0.0], [g, g_B, g_C]  # Prop. 1: R and Gamma per class

        # -- reset: random cell, random automaton state, random pair ----------------------------
        s, q = env.reset(rng)
        p = int(rng.random() * P) if P > 1 else 0
        pending_row, pending_q = -1, -1  # the last player choice, waiting for its backup
        R, D = 0.0, 1.0  # reward and discount collected since that choice
        nature_row, nature_q = -1, -1  # the last nature choice, waiting for its one-step backup
        nature_r, nature_d = 0.0, 1.0
        t = 0

        while True:
            # -- V(s, q): max (controller) or min (attacker) over the choices; a nature state's
            #    value is its only choice's
            r0 = int(row_start[s])
            nchoice = int(row_start[s + 1]) - r0
            skipped = owner[s] == Owner.ATTACKER and skip[s, q]
            best = int(forced[s]) if skipped else 0  # skipped: the attacker does not attack
            v = values[p, q, r0 + best]
            ties = 1
            if owner[s] != Owner.NATURE and not skipped:
                for c in range(1, nchoice):
                    x = values[p, q, r0 + c]
                    if (x > v) if owner[s] == Owner.CONTROLLER else (x < v):
                        best, v, ties = c, x, 1
                    elif x == v:
                        ties += 1

            # -- minimax-Q backups ---------------------------------------------------------------
            if nature_row >= 0:  # nature's one-step sample backup r + d V(s, q)
                old = values[p, nature_q, nature_row]
                values[p, nature_q, nature_row] = old + alpha * (nature_r + nature_d * v - old)
                nature_row = -1
            stop_here = t >= T and (owner[s] != Owner.NATURE or learn_nature)
            if pending_row >= 0 and (owner[s] != Owner.NATURE or stop_here) and not counterfactual:
                # the player's choice: R + D V(next player state) (or V of the nature state
                # where the episode ends)
                if direct[pending_row]:  # exact target: learning rate 1
                    values[p, pending_q, pending_row] = R + D * v
                else:
                    old = values[p, pending_q, pending_row]
                    values[p, pending_q, pending_row] = old + alpha * (R + D * v - old)
                pending_row = -1
            if pending_row >= 0 and (owner[s] != Owner.NATURE or stop_here):
                # counterfactual: the same game samples replayed from every automaton state x
                for x in range(Q):
                    vx = state_value(values, p, cq[x], s)
                    if direct[pending_row]:
                        values[p, x, pending_row] = cR[x] + cD[x] * vx
                    else:
                        old = values[p, x, pending_row]
                        values[p, x, pending_row] = old + alpha * (cR[x] + cD[x] * vx - old)
                pending_row = -1
            if stop_here:
                break

            # -- choice: epsilon-greedy for the players, the only one for nature ------------------
            if owner[s] == Owner.NATURE or skipped:
                c = best
            elif rng.random() < epsilon:
                c = int(rng.random() * nchoice)
            elif ties > 1 and random_ties:
                # greedy with ties: a uniformly random one of the best choices, taken from the
                # values as they are now (after the backups above)
                c = best_choice_with_ties(values, p, q, r0, nchoice, owner[s] == Owner.CONTROLLER, rng.random())
            else:
                c = best
            row = r0 + c
            if owner[s] != Owner.NATURE:
                pending_row, pending_q = row, q
                R, D = 0.0, 1.0
                if counterfactual:
                    cR, cD, cq = [0.0] * Q, [1.0] * Q, list(range(Q))

            # -- environment: sample an entry, advance the automaton, collect reward/discount -----
            e = env.sample_entry(row, rng)
            seen[e] = 1
            l = int(letter[e])
            r_e, d_e = 0.0, 1.0  # silent entry
            if l >= 0:
                cls = int(entry_class[p, q, l])
                r_e, d_e = rewards[cls], discount[cls]
                R = R + D * r_e
                D = D * d_e
                t += 1
                if counterfactual and pending_row >= 0:
                    for x in range(Q):
                        cx = int(entry_class[p, cq[x], l])
                        cR[x] = cR[x] + cD[x] * rewards[cx]
                        cD[x] = cD[x] * discount[cx]
                        cq[x] = int(aut_next[cq[x], l])
            if owner[s] == Owner.NATURE and learn_nature:
                nature_row, nature_q, nature_r, nature_d = row, q, r_e, d_e
            if l >= 0:
                q = int(aut_next[q, l])
            s = int(successor[e])
    return rng.state
