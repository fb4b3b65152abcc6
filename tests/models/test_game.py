"""Turn-based games: validation (one test per rule of docs/semantics.md §1), building, sampling."""

import math

import numpy as np
import pytest

from secplan.models.game import SILENT, GameBuilder, GameValidationError, Owner, step


def two_state(p0=(0.5, 0.5), owner1=Owner.NATURE):
    b = GameBuilder(ap=["g"])
    s0 = b.add_state(Owner.CONTROLLER, "start")
    s1 = b.add_state(owner1, "coin")
    b.add_choice(s0, "go", {s1: 1.0})
    b.add_choice(s1, "toss", [(s0, p0[0], ()), (s1 if len(p0) < 3 else s0, p0[1], {"g"})])
    return b


def test_valid_game_sizes_and_letters():
    g = two_state().build(initial=0)
    assert (g.num_states, g.num_choices, g.num_entries) == (2, 2, 3)
    assert g.letter_of(0) is None and g.letter[0] == SILENT
    assert g.letter_of(1) == frozenset() and g.letter_of(2) == frozenset({"g"})
    assert g.counts() == {"states": 2, "controller": 1, "attacker": 0, "nature": 1, "choices": 2, "entries": 3}
    assert g.ap == ("g",)


def test_sum_not_one_is_rejected_naming_the_state():
    with pytest.raises(GameValidationError, match=r"coin, choice 0 \('toss'\): probabilities sum to 0.9"):
        two_state((0.5, 0.4)).build()


def test_sum_within_tolerance_is_accepted():
    two_state((0.5, 0.5 + 5e-10)).build()
    with pytest.raises(GameValidationError, match="sum to"):
        two_state((0.5, 0.5 + 5e-9)).build()


def test_negative_probability_is_rejected():
    with pytest.raises(GameValidationError, match=r"coin, choice 0 \('toss'\): probability -0.5 is negative or NaN"):
        two_state((1.5, -0.5)).build()


def test_nan_probability_is_rejected():
    with pytest.raises(GameValidationError, match="coin.*probability nan is negative or NaN"):
        two_state((math.nan, 0.5)).build()


def test_successor_out_of_range_is_rejected():
    b = GameBuilder()
    s = b.add_state(Owner.NATURE, "only")
    b.add_choice(s, "go", {s: 0.5, 7: 0.5}, letter=())
    with pytest.raises(GameValidationError, match=r"only, choice 0 \('go'\): successor 7 is out of range 0..0"):
        b.build()


def test_state_without_choices_is_rejected():
    b = GameBuilder()
    s = b.add_state(Owner.NATURE, "a")
    b.add_state(Owner.ATTACKER, "stuck")
    b.add_choice(s, "go", {s: 1.0}, letter=())
    with pytest.raises(GameValidationError, match="stuck has no choices"):
        b.build()


def test_nature_state_with_two_choices_is_rejected():
    b = GameBuilder()
    s = b.add_state(Owner.NATURE, "dice")
    b.add_choice(s, "x", {s: 1.0}, letter=())
    b.add_choice(s, "y", {s: 1.0}, letter=())
    with pytest.raises(GameValidationError, match="dice is a nature state with 2 choices"):
        b.build()
    # the same state owned by a player is fine
    b2 = GameBuilder()
    s = b2.add_state(Owner.CONTROLLER, "dice")
    b2.add_choice(s, "x", {s: 1.0}, letter=())
    b2.add_choice(s, "y", {s: 1.0}, letter=())
    assert b2.build().num_choices == 2


def test_silent_cycle_is_rejected():
    b = GameBuilder()
    s0, s1, s2 = (b.add_state(Owner.CONTROLLER, n) for n in ("p", "q", "r"))
    b.add_choice(s0, "a", {s1: 1.0})
    b.add_choice(s1, "a", {s2: 1.0})
    b.add_choice(s2, "a", {s0: 1.0})  # p -> q -> r -> p, all silent
    with pytest.raises(GameValidationError, match="lies on a cycle made only of silent entries"):
        b.build()


def test_silent_self_loop_is_rejected_and_lettered_cycle_accepted():
    b = GameBuilder()
    s = b.add_state(Owner.CONTROLLER, "spin")
    b.add_choice(s, "a", {s: 1.0})
    with pytest.raises(GameValidationError, match="spin has a silent self-loop"):
        b.build()
    b = GameBuilder()
    s0, s1 = b.add_state(Owner.CONTROLLER, "p"), b.add_state(Owner.CONTROLLER, "q")
    b.add_choice(s0, "a", {s1: 1.0})
    b.add_choice(s1, "a", {s0: 1.0}, letter=())  # the empty letter is not silent
    assert b.build().num_states == 2


def test_initial_state_out_of_range_and_numpy_initial():
    with pytest.raises(GameValidationError, match="initial state"):
        two_state().build(initial=5)
    assert two_state().build(initial=np.int64(1)).initial.tolist() == [1]
    assert two_state().build(initial=[0, 1]).initial.tolist() == [0, 1]


def test_game_is_immutable():
    g = two_state().build()
    with pytest.raises(ValueError):
        g.probability[0] = 0.3
    with pytest.raises(AttributeError):
        g.owner = None  # frozen dataclass


def test_step_frequencies_and_letters():
    b = GameBuilder()
    s = b.add_state(Owner.NATURE, "s")
    t = b.add_state(Owner.NATURE, "t")
    b.add_choice(s, "go", [(s, 0.3, {"x"}), (t, 0.7, ())])
    b.add_choice(t, "back", {s: 1.0}, letter={"y"})
    g = b.build()
    rng = np.random.default_rng(12345)
    n = 20000
    draws = [step(g, 0, 0, rng) for _ in range(n)]
    frac = sum(d[0] == 0 for d in draws) / n
    assert abs(frac - 0.3) < 4 * math.sqrt(0.3 * 0.7 / n)
    assert {d for d in draws} == {(0, frozenset({"x"})), (1, frozenset())}
    assert step(g, 1, 0, rng) == (0, frozenset({"y"}))
    # the same seed gives the same draws
    a = [step(g, 0, 0, np.random.default_rng(7))[0] for _ in range(5)]
    assert a == [step(g, 0, 0, np.random.default_rng(7))[0] for _ in range(5)]
    with pytest.raises(ValueError, match="choice 1 does not exist"):
        step(g, 0, 1, rng)


def test_replace_validates_and_digest_changes():
    g = two_state().build()
    with pytest.raises(GameValidationError, match="sum to"):
        g.replace(probability=np.array([1.0, 0.5, 0.4]))
    g2 = g.replace(probability=np.array([1.0, 0.25, 0.75]))
    assert g2.digest() != g.digest() and g.digest() == two_state().build().digest()


def test_state_and_player_names_are_checked():
    g = two_state().build()
    with pytest.raises(GameValidationError, match="state_names has 1 names for 2 states"):
        g.replace(state_names=("x",))
    with pytest.raises(GameValidationError, match="player_names"):
        g.replace(player_names=("a", "b"))
    assert g.state_name(1) == "coin" and g.replace(state_names=None).state_name(1) == "state 1"
