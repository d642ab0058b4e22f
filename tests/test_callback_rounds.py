"""The discriminator's side of a round: advantages after relabelling and the probes."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest
import torch
from gymnasium import spaces
from stable_baselines3.common.buffers import RolloutBuffer

from airl_wrappers import AIRLCallback, Demonstrations
from airl_wrappers.callback_relabel import recompute_advantages
from airl_wrappers.reward_net import RewardNet
from tests.test_callback import learn
from tests.test_callback_options import pendulum_trpo


def filled_buffer(n_steps: int, n_envs: int, seed: int) -> RolloutBuffer:
    box = spaces.Box(-1.0, 1.0, (3,))
    buf = RolloutBuffer(n_steps, box, spaces.Box(-1.0, 1.0, (1,)), n_envs=n_envs, gamma=0.9)
    rng = np.random.default_rng(seed)
    buf.rewards[:] = rng.normal(size=buf.rewards.shape)
    buf.values[:] = rng.normal(size=buf.values.shape)
    buf.episode_starts[:] = rng.random(buf.episode_starts.shape) < 0.2
    return buf


def test_the_stock_buffer_gets_sb3s_advantages_for_each_env() -> None:
    ours, sb3 = filled_buffer(16, 3, 0), filled_buffer(16, 3, 0)
    last = torch.tensor([[0.5], [-1.0], [2.0]])
    dones = np.array([False, True, False])
    recompute_advantages(ours, last, dones)
    RolloutBuffer.compute_returns_and_advantage(sb3, last, dones)
    np.testing.assert_allclose(ours.advantages, sb3.advantages, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(ours.returns, sb3.returns, rtol=1e-5, atol=1e-6)


def test_a_buffer_with_its_own_advantage_method_gets_that_method() -> None:
    calls: list[tuple[Any, Any]] = []

    class OwnAdvantages(RolloutBuffer):
        def compute_returns_and_advantage(
            self, last_values: torch.Tensor, dones: np.ndarray
        ) -> None:
            calls.append((last_values, dones))
            self.advantages[:] = 7.0

    stock = filled_buffer(4, 1, 1)
    buf = OwnAdvantages(4, spaces.Box(-1, 1, (3,)), spaces.Box(-1, 1, (1,)), n_envs=1)
    buf.rewards[:] = stock.rewards
    last, dones = torch.ones(1, 1), np.array([False])
    recompute_advantages(buf, last, dones)
    assert len(calls) == 1 and calls[0][0] is last and calls[0][1] is dones
    assert (buf.advantages == 7.0).all()


@pytest.fixture
def trained(pendulum_demos: Demonstrations) -> AIRLCallback:
    airl = AIRLCallback(pendulum_demos, seed=0, disc_batch_size=16)
    learn(pendulum_trpo(), airl)
    return airl


def probe_of(airl: AIRLCallback, obs: np.ndarray, env_reward: np.ndarray) -> dict[str, float]:
    airl = copy.copy(airl)
    airl.recorder = copy.copy(airl.recorder)
    airl.recorder.env_rewards = env_reward.reshape(-1, 1).astype(np.float32)
    acts = np.zeros((len(obs), 1), np.float32)
    return airl.probe({"obs": obs.astype(np.float32), "g_acts": acts})


def test_the_probe_reports_gs_range_and_its_correlation_where_both_vary(
    trained: AIRLCallback,
) -> None:
    assert isinstance(trained.reward_net, RewardNet)
    obs = np.random.default_rng(0).normal(size=(64, 3))
    with torch.no_grad():
        g = trained.reward_net.g(torch.as_tensor(obs, dtype=torch.float32), None).numpy()
    assert np.ptp(g) > 0
    out = probe_of(trained, obs, 1e-3 * g + 5.0)  # a range far below 1 still counts
    assert out["g_range"] == pytest.approx(float(np.ptp(g)), rel=1e-6)
    assert out["g_env_reward_corr"] == pytest.approx(1.0, abs=1e-4)
    anti = probe_of(trained, obs, -g)
    assert anti["g_env_reward_corr"] == pytest.approx(-1.0, abs=1e-4)
    # A constant env reward (or a constant g) has no correlation to report.
    assert set(probe_of(trained, obs, np.full(64, 3.0))) == {"g_range"}
    same = np.repeat(obs[:1], 64, axis=0)
    flat = probe_of(trained, same, g)
    assert set(flat) == {"g_range"} and flat["g_range"] == 0.0


class StepSpy:
    """Stands in for `DiscriminatorTrainer.step`: keeps each step's batches and returns
    metrics that count the calls, so the round's means can be checked by hand."""

    def __init__(self) -> None:
        self.batches: list[tuple[Any, Any]] = []
        self.scales: list[float | None] = []  # None: called without one, as before lazy steps

    def __call__(self, expert: Any, policy: Any, *scale: float) -> dict[str, float]:
        self.batches.append((expert, policy))
        self.scales.append(scale[0] if scale else None)
        i = float(len(self.batches))
        # a penalty only where one was asked: 100·i on those steps
        penalty = 100.0 * i if (scale[0] if scale else 1.0) > 0 else 0.0
        return {"disc_loss": i, "expert_acc": 10.0 * i, "grad_penalty": penalty}


def spied(demos: Demonstrations, **options: Any) -> tuple[AIRLCallback, StepSpy]:
    airl = AIRLCallback(demos, seed=0, **options)
    airl.init_callback(pendulum_trpo())
    assert airl.trainer is not None
    spy = StepSpy()
    airl.trainer.step = spy  # type: ignore[method-assign]
    return airl, spy


def test_a_rounds_metrics_are_the_means_over_its_steps(pendulum_demos: Demonstrations) -> None:
    airl, spy = spied(pendulum_demos, disc_updates=4, disc_batch_size=8)
    logged = learn(airl.model, airl).snapshots[0]["logged"]
    assert len(spy.batches) == 4
    assert logged["airl/disc_loss"] == pytest.approx(2.5)  # (1 + 2 + 3 + 4) / 4
    assert logged["airl/expert_acc"] == pytest.approx(25.0)
    assert logged["airl/replay_size"] == len(airl.replay) == 64  # rows, one rollout of 64


@pytest.mark.parametrize("every", [1, 3])
def test_a_lazy_penalty_falls_on_every_kth_step_at_k_times_lambda(
    pendulum_demos: Demonstrations, every: int
) -> None:
    airl, spy = spied(
        pendulum_demos, disc_updates=7, disc_batch_size=8, disc_grad_penalty_every=every
    )
    logged = learn(airl.model, airl).snapshots[0]["logged"]
    if every == 1:  # called as before the option existed: the same runs, bit for bit
        assert spy.scales == [None] * 7
        assert logged["airl/grad_penalty"] == pytest.approx(400.0)  # 100·(1 + ... + 7) / 7
    else:  # steps 1, 4 and 7 (i = 0, 3, 6); the last stands for itself alone, so Σ = 7·λ
        assert spy.scales == [3.0, 0.0, 0.0, 3.0, 0.0, 0.0, 1.0]
        assert logged["airl/grad_penalty"] == pytest.approx(400.0)  # 100·(1 + 4 + 7) / 3
    assert logged["airl/disc_loss"] == pytest.approx(4.0)


def test_the_newest_rollout_share_reaches_the_policy_batches(
    pendulum_demos: Demonstrations,
) -> None:
    airl, spy = spied(pendulum_demos, disc_updates=2, disc_batch_size=32, replay_current_share=1.0)
    learn(airl.model, airl, rollouts=3)
    newest = torch.as_tensor(airl.replay.rollouts[-1]["obs"])
    for _, policy in spy.batches[-2:]:  # the last round: every row from its own rollout
        assert (policy.obs[:, None, :] == newest[None]).all(-1).any(-1).all()
    older = torch.cat([torch.as_tensor(r["obs"]) for r in list(airl.replay.rollouts)[:-1]])
    assert not (spy.batches[-1][1].obs[:, None, :] == older[None]).all(-1).any(-1).any()


def test_expert_rows_are_drawn_by_their_weights(pendulum_demos: Demonstrations) -> None:
    airl, spy = spied(pendulum_demos, disc_updates=1, disc_batch_size=2000)
    learn(airl.model, airl)  # (learn sets the callback up again, expert rows included)
    weights = np.zeros(len(airl.expert["obs"]), np.float32)
    weights[:5] = 1.0  # only the first five rows can be drawn
    airl.expert["weight"] = weights
    airl.train_discriminator()
    drawn = spy.batches[-1][0].obs
    allowed = torch.as_tensor(airl.expert["obs"][:5])
    assert (drawn[:, None, :] == allowed[None]).all(-1).any(-1).all()


def test_the_discriminator_budget_never_falls_below_one_step(
    pendulum_demos: Demonstrations,
) -> None:
    airl = AIRLCallback(pendulum_demos, disc_updates=None, disc_sample_ratio=0.01)
    airl.init_callback(pendulum_trpo(n_steps=64))
    assert airl.n_disc_updates() == 1  # round(0.01 · 64 / 256) = 0
    airl.disc_sample_ratio, airl.disc_batch_size = 3.0, 16
    assert airl.n_disc_updates() == 12  # 3 · 64 / 16


def test_log_pi_of_raw_rows_normalises_them_as_the_policy_saw_them(
    pendulum_demos: Demonstrations,
) -> None:
    from sb3_contrib import TRPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    env = VecNormalize(make_vec_env("Pendulum-v1", seed=0), norm_reward=False)
    model = TRPO("MlpPolicy", env, n_steps=64, batch_size=64, seed=0)
    learn(model, AIRLCallback(pendulum_demos, seed=0, disc_batch_size=16))  # statistics move
    airl = AIRLCallback(pendulum_demos, seed=0)
    airl.init_callback(model)
    rows = {k: v[:32] for k, v in airl.expert.items()}
    assert env.obs_rms.count > 64
    normalised = torch.as_tensor(env.normalize_obs(rows["obs"]), dtype=torch.float32)
    with torch.no_grad():
        dist = model.policy.get_distribution(normalised)
        expected = dist.log_prob(torch.as_tensor(rows["pi_acts"]))
    torch.testing.assert_close(airl._log_pi(rows), expected)


@pytest.mark.parametrize("absorbing", [True, False])  # with absorbing rows added or not
def test_the_replay_samples_with_the_callbacks_own_generator(
    absorbing: bool, pendulum_demos: Demonstrations
) -> None:
    airl = AIRLCallback(
        pendulum_demos, seed=0, disc_batch_size=16, replay="reservoir", absorbing=absorbing
    )
    model = pendulum_trpo()
    airl.init_callback(model)
    generators = []
    add = airl.replay.add

    def spy(rows: Any, generator: torch.Generator | None = None) -> None:
        generators.append(generator)
        add(rows, generator)

    airl.replay.add = spy  # type: ignore[method-assign]
    learn(model, airl, rollouts=2)
    assert len(generators) == 2 and all(g is airl.generator for g in generators)
    assert airl.uses_absorbing == absorbing


def _fixed_log_pi(rows: dict[str, np.ndarray]) -> torch.Tensor:
    """−30 to 2 nats over the rows, in order: both sides of a −5 floor."""
    return torch.linspace(-30.0, 2.0, len(rows["obs"]))


@pytest.mark.parametrize("floor", [None, -5.0])
def test_the_log_pi_floor_lifts_only_the_rows_below_it_and_the_metrics_see_log_pi_as_it_is(
    pendulum_demos: Demonstrations, floor: float | None
) -> None:
    airl, spy = spied(pendulum_demos, disc_updates=2, disc_batch_size=8, disc_log_pi_floor=floor)
    learn(airl.model, airl)  # one round fills the replay
    airl._log_pi = _fixed_log_pi  # type: ignore[method-assign]
    spy.batches.clear()
    metrics = airl.train_discriminator()
    raw = torch.linspace(-30.0, 2.0, 16)  # 2 steps of 8 rows, for each class
    expected = raw if floor is None else raw.clamp(min=-5.0)
    for which in (0, 1):  # expert rows, then policy rows
        got = torch.cat([batches[which].log_pi for batches in spy.batches])
        torch.testing.assert_close(got, expected)
    # what the policy's density alone says, before any floor: −mean(raw) = 14 nats
    assert metrics["expert_neg_log_pi"] == pytest.approx(14.0)
    assert metrics["policy_neg_log_pi"] == pytest.approx(14.0)


def test_the_log_pi_floor_counts_nats_per_action_dimension(
    pendulum_demos: Demonstrations,
) -> None:
    airl, spy = spied(pendulum_demos, disc_updates=1, disc_batch_size=3, disc_log_pi_floor=-2.0)
    learn(airl.model, airl)
    airl.act_space = spaces.Box(-1.0, 1.0, (3,))  # the floor of a 3-wide action: −6 in all
    airl._log_pi = lambda rows: torch.tensor([-30.0, -6.5, -5.5])  # type: ignore[method-assign]
    spy.batches.clear()
    airl.train_discriminator()
    torch.testing.assert_close(spy.batches[0][0].log_pi, torch.tensor([-6.0, -6.0, -5.5]))


def test_the_log_pi_metric_leaves_out_absorbing_rows() -> None:
    from airl_wrappers.callback_rounds import _live_mean
    from airl_wrappers.discriminator import Batch

    rows = torch.zeros(3, 1)
    batch = Batch(rows, rows, rows, torch.zeros(3), torch.zeros(3), torch.tensor([0.0, 1.0, 0.0]))
    assert float(_live_mean(torch.tensor([2.0, 100.0, 4.0]), batch)) == pytest.approx(3.0)
    none_live = Batch(rows, rows, rows, torch.zeros(3), torch.zeros(3), torch.ones(3))
    assert float(_live_mean(torch.tensor([2.0, 100.0, 4.0]), none_live)) == 0.0
