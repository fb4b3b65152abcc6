"""Schedules of the minimax-Q hyperparameters (the paper's values)."""

import pytest

from secplan.learning.config import MinimaxQConfig
from secplan.learning.sampler import Discounts


def test_paper_defaults_and_linear_schedules():
    c = MinimaxQConfig()
    assert (c.episodes, c.steps) == (2**19, 2**10)
    assert (c.final.gamma, c.final.gamma_B, c.final.gamma_C) == (0.999, 0.99, 0.9)
    # max(0.5 - k / 2**15, 0.05)
    assert c.alpha(0) == 0.5 and c.epsilon(0) == 0.5
    assert c.alpha(2**14) == 0.05 and c.alpha(2**13) == 0.25 and c.epsilon(2**12) == 0.375
    assert c.alpha(int(0.45 * 2**15)) == pytest.approx(0.05, abs=1e-4)
    assert c.alpha(2**19 - 1) == 0.05


def test_the_papers_numbers_have_one_source():
    # the paper's discounts and hyperparameters are written once (models.casestudies); every
    # default reads them there
    from secplan.models.casestudies import PAPER_DISCOUNTS, PAPER_HYPERPARAMETERS, Hyperparameters
    from secplan.verify import solvers

    assert PAPER_DISCOUNTS == (0.999, 0.99, 0.9) and solvers.PAPER_DISCOUNTS is PAPER_DISCOUNTS
    assert Discounts() == Discounts(0.999, 0.99, 0.9) == MinimaxQConfig().final
    assert PAPER_HYPERPARAMETERS == Hyperparameters()
    assert MinimaxQConfig.from_hyperparameters(PAPER_HYPERPARAMETERS) == MinimaxQConfig()
    assert MinimaxQConfig.preset("certified").anneal_from == Discounts(0.999, 0.99, 0.9)


def test_discount_annealing_rises_linearly_then_stays():
    c = MinimaxQConfig(anneal_from=Discounts(0.9, 0.8, 0.5), anneal_episodes=1000)
    assert c.discounts(0) == Discounts(0.9, 0.8, 0.5)
    d = c.discounts(250)
    assert d.gamma == pytest.approx(0.92475) and d.gamma_B == pytest.approx(0.8475) and d.gamma_C == pytest.approx(0.6)
    assert c.discounts(1000) == c.final == c.discounts(10**6)


def test_config_round_trips_through_a_dict_and_rejects_bad_values():
    c = MinimaxQConfig(episodes=10, anneal_from=Discounts(0.9, 0.8, 0.5), anneal_episodes=3, skip_attacker=True)
    assert MinimaxQConfig.from_dict(c.to_dict()) == c
    with pytest.raises(ValueError, match="steps"):
        MinimaxQConfig(steps=0)
    with pytest.raises(ValueError, match="anneal"):
        MinimaxQConfig(anneal="cubic")
    with pytest.raises(ValueError, match="gamma_B"):
        Discounts(0.9, 1.5, 0.5)
