from __future__ import annotations

import numpy as np
import pytest
import torch
from gymnasium import spaces

from airl_wrappers.replay import RolloutReplay, draw, rollout_rows, with_absorbing_rows


def rollout(tag: int, n: int = 4) -> dict[str, np.ndarray]:
    return {"obs": np.full((n, 2), tag, np.float32), "terminated": np.zeros(n, np.float32)}


def test_keeps_exactly_the_last_k_rollouts() -> None:
    replay = RolloutReplay(capacity=3)
    for tag in range(5):
        replay.add(rollout(tag))
    assert tags(replay) == [2, 3, 4]
    assert len(replay) == 12
    sampled = replay.sample(500, torch.Generator().manual_seed(0))["obs"][:, 0]
    assert set(np.unique(sampled).tolist()) == {2.0, 3.0, 4.0}


def test_state_dict_round_trip() -> None:
    replay = RolloutReplay(capacity=2)
    for tag in range(3):
        replay.add(rollout(tag))
    other = RolloutReplay(capacity=20)
    other.load_state_dict(replay.state_dict())
    assert other.capacity == 2
    for a, b in zip(replay.rollouts, other.rollouts, strict=True):
        np.testing.assert_array_equal(a["obs"], b["obs"])


def test_rejects_bad_capacity_and_ragged_rollouts() -> None:
    with pytest.raises(ValueError, match="at least 1"):
        RolloutReplay(0)
    with pytest.raises(ValueError, match="differ in length"):
        RolloutReplay(2).add({"obs": np.zeros((3, 1)), "terminated": np.zeros(2)})


def test_rollout_rows_give_g_the_executed_action_and_log_pi_the_sampled_one() -> None:
    # 2 steps x 2 envs of 1-D obs and 2-D actions in [-1, 1], laid out as SB3's buffer is.
    obs = np.arange(4, dtype=np.float64).reshape(2, 2, 1)
    sampled = np.array([[[2.0, -0.5], [0.25, -3.0]], [[0.0, 0.0], [1.5, 1.0]]])
    executed = np.clip(sampled, -1, 1)
    terminated = np.array([[False, True], [False, False]])
    rows = rollout_rows(spaces.Box(-1, 1, (2,)), obs, obs + 10, terminated, executed, sampled)
    np.testing.assert_array_equal(rows["obs"][:, 0], [0, 1, 2, 3])
    np.testing.assert_array_equal(rows["next_obs"][:, 0], [10, 11, 12, 13])
    np.testing.assert_array_equal(rows["terminated"], [False, True, False, False])
    np.testing.assert_array_equal(rows["g_acts"][0], [1.0, -0.5])
    np.testing.assert_array_equal(rows["pi_acts"][0], [2.0, -0.5])
    np.testing.assert_array_equal(rows["pi_acts"][1], [0.25, -3.0])
    assert all(v.dtype == np.float32 for k, v in rows.items() if k != "terminated")
    obs[:] = -1  # the recorder reuses its arrays: the rows must be copies
    assert rows["obs"][0, 0] == 0
    # Discrete actions: one-hot for g, the index for log pi.
    rows = rollout_rows(
        spaces.Discrete(3), obs, obs, terminated, np.array([2, 0, 1, 1]), np.array([2, 0, 1, 1])
    )
    np.testing.assert_array_equal(rows["g_acts"][0], [0, 0, 1])
    np.testing.assert_array_equal(rows["pi_acts"][:, 0], [2, 0, 1, 1])


def test_current_share_draws_that_share_from_the_newest_rollout_shuffled() -> None:
    replay = RolloutReplay(capacity=5)
    for tag in range(5):
        replay.add(rollout(tag, n=100))
    rows = replay.sample(400, torch.Generator().manual_seed(0), current_share=0.5)["obs"][:, 0]
    # half drawn from the newest rollout, plus its 1-in-5 share of the uniform half
    assert (rows == 4).sum() == pytest.approx(200 + 200 / 5, abs=25)
    assert {0.0, 1.0, 2.0, 3.0} <= set(np.unique(rows).tolist())
    # shuffled: every minibatch of 50 carries about the same share
    per_batch = (rows.reshape(8, 50) == 4).mean(1)
    assert per_batch.min() > 0.3 and per_batch.max() < 0.9
    uniform = replay.sample(400, torch.Generator().manual_seed(0))["obs"][:, 0]
    assert (uniform == 4).sum() == pytest.approx(80, abs=25)


def test_one_absorbing_row_follows_each_true_termination() -> None:
    terminated = np.array([[0.0, 1.0], [1.0, 0.0], [0.0, 1.0]])  # 3 steps x 2 envs
    obs = np.arange(6, dtype=np.float32).reshape(3, 2, 1) + 1
    acts = np.ones((3, 2))
    rows = rollout_rows(spaces.Discrete(2), obs, obs + 10, terminated, acts, acts)
    assert rows["absorbing"].tolist() == [0.0] * 6
    assert len(with_absorbing_rows({**rows, "terminated": np.zeros(6)})["obs"]) == 6
    out = with_absorbing_rows(rows)
    assert len(out["obs"]) == 9 and out["absorbing"].tolist() == [0.0] * 6 + [1.0] * 3
    np.testing.assert_array_equal(out["obs"][:6], rows["obs"])  # the rollout keeps its order
    assert not out["obs"][6:].any() and not out["terminated"][6:].any()
    assert {len(v) for v in out.values()} == {9}


def test_checkpoints_from_before_absorbing_states_resume() -> None:
    replay = RolloutReplay(capacity=2)
    replay.add(rollout(1))
    state = replay.state_dict()
    other = RolloutReplay()
    other.load_state_dict(state)
    assert other.rollouts[0]["absorbing"].tolist() == [0.0] * 4


def test_weighted_rows_are_drawn_in_proportion_and_unit_weights_draw_as_before() -> None:
    weights = np.array([1.0, 1.0, 8.0], np.float32)
    idx = draw(3, 20_000, torch.Generator().manual_seed(0), weights)
    np.testing.assert_allclose(np.bincount(idx, minlength=3) / 20_000, [0.1, 0.1, 0.8], atol=0.01)
    plain = draw(3, 50, torch.Generator().manual_seed(1), np.ones(3, np.float32))
    np.testing.assert_array_equal(
        plain, torch.randint(3, (50,), generator=torch.Generator().manual_seed(1)).numpy()
    )
    rows = rollout_rows(
        spaces.Discrete(2),
        np.zeros((2, 1)),
        np.zeros((2, 1)),
        np.array([1.0, 1.0]),
        np.ones(2),
        np.ones(2),
    )
    out = with_absorbing_rows(rows, np.array([7.0, 3.0]))
    assert out["weight"].tolist() == [1.0, 1.0, 7.0, 3.0]
    replay = RolloutReplay(2)
    replay.add(out)
    sampled = replay.sample(10_000, torch.Generator().manual_seed(0))
    assert sampled["absorbing"].mean() == pytest.approx(10 / 12, abs=0.02)


def tags(replay: RolloutReplay) -> list[int]:
    return [int(r["obs"][0, 0]) for r in replay.rollouts]


def test_reservoir_keeps_the_newest_and_replaces_a_slot_by_algorithm_r() -> None:
    replay, gen = RolloutReplay(capacity=3, keep="reservoir"), torch.Generator().manual_seed(3)
    for tag in range(3):
        replay.add(rollout(tag), gen)
    assert tags(replay) == [0, 1, 2]  # not full before: everything kept, no draw
    expected = torch.Generator().manual_seed(3)
    # Adding 3: rollout 2 becomes the third older one; it takes slot j = randint(3) if j < 2.
    slot = int(torch.randint(3, (1,), generator=expected))
    replay.add(rollout(3), gen)
    older = [0, 1]
    if slot < 2:
        older[slot] = 2
    assert tags(replay) == [*older, 3]
    assert replay.seen == 4 and len(replay) == 12


def test_reservoir_holds_a_uniform_sample_of_all_earlier_rollouts() -> None:
    kept = np.zeros(40)
    for trial in range(300):
        replay, gen = RolloutReplay(5, keep="reservoir"), torch.Generator().manual_seed(trial)
        for tag in range(41):
            replay.add(rollout(tag, n=1), gen)
        assert tags(replay)[-1] == 40
        kept[tags(replay)[:-1]] += 1
    share = kept / 300  # each of the 40 older rollouts: kept with probability 4/40
    assert share.sum() == pytest.approx(4.0)
    assert share[:20].mean() == pytest.approx(0.1, abs=0.025)  # early ones stay, unlike FIFO
    assert share[20:].mean() == pytest.approx(0.1, abs=0.025)
    recent = RolloutReplay(5)
    for tag in range(41):
        recent.add(rollout(tag, n=1))
    assert tags(recent) == [36, 37, 38, 39, 40]


def test_reservoir_state_round_trip_and_bad_settings() -> None:
    replay, gen = RolloutReplay(3, keep="reservoir"), torch.Generator().manual_seed(0)
    for tag in range(7):
        replay.add(rollout(tag), gen)
    other = RolloutReplay(20)
    other.load_state_dict(replay.state_dict())
    assert (other.keep, other.seen, tags(other)) == ("reservoir", 7, tags(replay))
    with pytest.raises(ValueError, match='"recent" or "reservoir"'):
        RolloutReplay(3, keep="all")
    with pytest.raises(ValueError, match="≥ 2"):
        RolloutReplay(1, keep="reservoir")


def test_rollout_rows_flatten_envs_and_keep_each_observation_whole() -> None:
    # (n_steps=2, n_envs=3) of 4-dimensional observations: 6 rows of 4 columns, step-major.
    obs = np.arange(24, dtype=np.float64).reshape(2, 3, 4)
    box = spaces.Box(-1.0, 1.0, (2,))
    acts = np.zeros((2, 3, 2))
    rows = rollout_rows(box, obs, obs + 100, np.zeros((2, 3)), acts, acts)
    assert rows["obs"].shape == rows["next_obs"].shape == (6, 4)
    np.testing.assert_array_equal(rows["obs"][4], obs[1, 1])
    np.testing.assert_array_equal(rows["next_obs"][4], obs[1, 1] + 100)
    assert rows["g_acts"].shape == rows["pi_acts"].shape == (6, 2)
    assert all(v.dtype == np.float32 for k, v in rows.items() if k != "terminated")


def test_a_single_termination_gets_its_absorbing_row_of_unit_weight() -> None:
    rows = {
        "obs": np.ones((3, 2), np.float32),
        "terminated": np.array([0, 1, 0], np.float32),
        "absorbing": np.zeros(3, np.float32),
        "weight": np.ones(3, np.float32),
    }
    out = with_absorbing_rows(rows)
    np.testing.assert_array_equal(out["absorbing"], [0, 0, 0, 1])
    np.testing.assert_array_equal(out["weight"], [1, 1, 1, 1])
    np.testing.assert_array_equal(out["obs"][3], [0, 0])
    assert all(v.dtype == np.float32 for v in out.values())


def test_sampling_follows_the_generator_alone() -> None:
    replay = RolloutReplay(capacity=3)
    for tag in range(3):
        rows = rollout(tag, n=50)
        rows["obs"][:, 1] = np.arange(50)  # every row distinct
        replay.add(rows)
    for share in (None, 0.5):
        torch.manual_seed(0)
        first = replay.sample(40, torch.Generator().manual_seed(7), share)["obs"]
        torch.manual_seed(123)  # the global seed must not matter
        again = replay.sample(40, torch.Generator().manual_seed(7), share)["obs"]
        other = replay.sample(40, torch.Generator().manual_seed(8), share)["obs"]
        np.testing.assert_array_equal(first, again)
        assert not np.array_equal(first, other)


def test_current_share_follows_the_newest_rollouts_weights() -> None:
    replay = RolloutReplay(capacity=2)
    replay.add(rollout(0) | {"weight": np.ones(4, np.float32)})
    newest = rollout(1) | {"weight": np.array([0, 0, 0, 1], np.float32)}
    newest["obs"][3] = 9.0
    replay.add(newest)
    rows = replay.sample(100, torch.Generator().manual_seed(0), current_share=0.5)
    # Half the rows come from the newest rollout, all of them its only weighted row.
    assert (rows["obs"][:, 0] == 9.0).sum() >= 50
    assert not (rows["obs"][:, 0] == 1.0).any()


def test_old_checkpoints_load_as_a_recent_replay_that_still_drops_the_oldest() -> None:
    replay = RolloutReplay(capacity=2)
    replay.add(rollout(0))
    replay.add(rollout(1))
    state = replay.state_dict()
    del state["keep"], state["seen"]  # what checkpoints from before the reservoir held
    loaded = RolloutReplay(capacity=5, keep="reservoir")
    loaded.load_state_dict(state)
    assert loaded.keep == "recent" and loaded.seen == 2 and loaded.capacity == 2
    loaded.add(rollout(2))
    assert tags(loaded) == [1, 2]


def test_defaults_and_the_reservoirs_message() -> None:
    assert RolloutReplay().capacity == 20 and RolloutReplay().keep == "recent"
    with pytest.raises(ValueError, match=r"a reservoir replay needs replay_iterations ≥ 2"):
        RolloutReplay(capacity=1, keep="reservoir")
    RolloutReplay(capacity=2, keep="reservoir")  # the smallest that works
    with pytest.raises(ValueError, match="replay"):
        RolloutReplay(keep="newest")
