"""LogPiLockWarning: the discriminator separating expert from policy through −log π alone."""

from __future__ import annotations

import copy
import warnings

import pytest
from gymnasium import spaces

from airl_wrappers import AIRLCallback, Demonstrations, LogPiLockWarning
from tests.test_callback import learn
from tests.test_callback_options import pendulum_trpo

ROUND = "AIRLCallback round 7 (after 448 steps)"


@pytest.fixture
def watching(pendulum_demos: Demonstrations) -> AIRLCallback:
    """An AIRL callback set up on Pendulum (one action dimension), its watch at zero."""
    airl = AIRLCallback(pendulum_demos, seed=0, disc_batch_size=16)
    airl.init_callback(pendulum_trpo())
    assert airl._locked_rounds == 0 and not airl._warned_lock
    return airl


def lock_messages(caught: list[warnings.WarningMessage]) -> list[str]:
    return [str(w.message) for w in caught if issubclass(w.category, LogPiLockWarning)]


def told(airl: AIRLCallback, rounds: list[tuple[float, float]]) -> list[str]:
    """Feed the watch one round's (expert, policy) −log π at a time; the warnings it gave."""
    airl = copy.copy(airl)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for expert, policy in rounds:
            airl.watch_log_pi({"expert_neg_log_pi": expert, "policy_neg_log_pi": policy}, ROUND)
    return lock_messages(caught)


def test_three_locked_rounds_in_a_row_warn_once_naming_the_round_and_the_fix(
    watching: AIRLCallback,
) -> None:
    # one action dimension: a round is locked when the gap is above 20 nats
    assert told(watching, [(30.0, 1.0)] * 2) == []
    assert told(watching, [(30.0, 1.0), (30.0, 1.0), (5.0, 1.0), (30.0, 1.0)]) == []
    assert told(watching, [(21.0, 1.0)] * 3) == []  # exactly 20 nats: not locked
    messages = told(watching, [(21.5, 1.0)] * 6)
    assert len(messages) == 1
    assert messages[0].startswith(ROUND)
    assert "22 against 1 nats" in messages[0] and "disc_log_pi_floor=-5" in messages[0]


def test_a_lock_that_ends_and_comes_back_is_not_told_twice(watching: AIRLCallback) -> None:
    assert len(told(watching, [(30.0, 1.0)] * 3 + [(5.0, 1.0)] + [(30.0, 1.0)] * 3)) == 1


def test_the_line_scales_with_the_factors_of_log_pi(watching: AIRLCallback) -> None:
    wide = copy.copy(watching)
    wide.act_space = spaces.Box(-1.0, 1.0, (3,))  # three factors: locked above 60 nats
    assert told(wide, [(50.0, 1.0)] * 3) == []
    assert len(told(wide, [(70.0, 1.0)] * 3)) == 1
    square = copy.copy(watching)
    square.act_space = spaces.Box(-1.0, 1.0, (2, 2))  # four factors, not the first axis's two
    assert told(square, [(70.0, 1.0)] * 3) == []
    assert len(told(square, [(90.0, 1.0)] * 3)) == 1
    discrete = copy.copy(watching)
    discrete.act_space = spaces.Discrete(4)  # one factor, whatever the number of actions
    assert len(told(discrete, [(30.0, 1.0)] * 3)) == 1


def test_no_lock_warning_with_a_floor_or_for_gail(
    watching: AIRLCallback, pendulum_demos: Demonstrations
) -> None:
    floored = copy.copy(watching)
    floored.disc_log_pi_floor = -5.0
    assert told(floored, [(500.0, 1.0)] * 3) == []
    gail = AIRLCallback(pendulum_demos, seed=0, discriminator="gail")
    gail.init_callback(pendulum_trpo())
    assert told(gail, [(500.0, 1.0)] * 3) == []


def test_a_policy_far_from_every_expert_action_gets_the_warning_in_a_run(
    pendulum_demos: Demonstrations,
) -> None:
    # σ = e^-6: the expert's actions lie hundreds of σ from the policy's mean, while the
    # policy's own samples get −log π of about −5 nats.
    airl = AIRLCallback(pendulum_demos, seed=0, disc_batch_size=16)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        learn(pendulum_trpo(log_std_init=-6.0), airl, rollouts=3)
    messages = lock_messages(caught)
    assert len(messages) == 1 and messages[0].startswith("AIRLCallback round 3 (after 192 steps)")


def test_an_ordinary_run_gets_no_lock_warning(pendulum_demos: Demonstrations) -> None:
    airl = AIRLCallback(pendulum_demos, seed=0, disc_batch_size=16)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        learn(pendulum_trpo(), airl, rollouts=3)
    assert lock_messages(caught) == []
    assert airl._locked_rounds == 0
