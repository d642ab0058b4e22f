"""Demonstrations: file round trip, transitions, and a clear error for each bad input."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from airl_wrappers import Demonstrations, DemonstrationsError, Episode


def episode(t: int = 3, obs_dim: int = 2, terminated: bool = False) -> Episode:
    obs = np.arange((t + 1) * obs_dim, dtype=np.float32).reshape(t + 1, obs_dim)
    return Episode(obs, np.ones((t, 1), np.float32), np.full(t, 0.5), terminated, not terminated)


def test_round_trip(tmp_path: Path) -> None:
    demos = Demonstrations([episode(3), episode(5, terminated=True)], {"env_id": "X-v0"})
    loaded = Demonstrations.load(demos.save(tmp_path / "d.npz"))
    assert len(loaded) == 2 and loaded.metadata == {"env_id": "X-v0"}
    for a, b in zip(demos.episodes, loaded.episodes, strict=True):
        np.testing.assert_array_equal(a.obs, b.obs)
        np.testing.assert_array_equal(a.acts, b.acts)
        np.testing.assert_array_equal(a.rewards, b.rewards)  # type: ignore[arg-type]
        assert (a.terminated, a.truncated) == (b.terminated, b.truncated)
    np.testing.assert_allclose(loaded.returns(), [1.5, 2.5])


def test_transitions_mark_only_the_last_step_of_a_terminated_episode() -> None:
    tr = Demonstrations([episode(2, terminated=False), episode(3, terminated=True)]).transitions()
    assert len(tr) == 5
    np.testing.assert_array_equal(tr.terminated, [0, 0, 0, 0, 1])
    np.testing.assert_array_equal(tr.next_obs[1], episode(2).obs[2])  # last s' is the final obs
    np.testing.assert_array_equal(tr.obs[2], episode(3).obs[0])


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: [], "no episodes"),
        (lambda: [Episode(np.zeros((1, 2)), np.zeros((0, 1)))], "is empty"),
        (lambda: [Episode(np.zeros((3, 2)), np.zeros((3, 1)))], "one more observation"),
        (lambda: [Episode(np.full((3, 2), np.nan), np.zeros((2, 1)))], "NaN"),
        (lambda: [Episode(np.zeros((3, 2)), np.zeros((2, 1)), np.array([1.0, np.inf]))], "NaN"),
        (lambda: [Episode(np.zeros((3, 2)), np.zeros((2, 1)), np.zeros(3))], "rewards for"),
        (lambda: [Episode(np.array([["a"]] * 3), np.zeros((2, 1)))], "not numeric"),
        (lambda: [Episode(np.zeros((3, 2)), np.zeros((2, 1)), None, True, True)], "both"),
    ],
)
def test_bad_demonstrations_are_rejected(make, message: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(DemonstrationsError, match=message):
        Demonstrations(make())


def test_validate_against_spaces() -> None:
    env = gym.make("Pendulum-v1")
    demos = Demonstrations([episode(3, obs_dim=2)])
    with pytest.raises(DemonstrationsError, match="observations have shape"):
        demos.validate(env.observation_space, env.action_space)
    cartpole = gym.make("CartPole-v1")
    bad = Demonstrations([Episode(np.zeros((3, 4)), np.array([0, 2]))])
    with pytest.raises(DemonstrationsError, match="do not fit the action space"):
        bad.validate(cartpole.observation_space, cartpole.action_space)


def test_load_refuses_missing_foreign_and_pickled_files(tmp_path: Path) -> None:
    with pytest.raises(DemonstrationsError, match="does not exist"):
        Demonstrations.load(tmp_path / "nope.npz")
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, observations=np.zeros(3))
    with pytest.raises(DemonstrationsError, match="lacks"):
        Demonstrations.load(foreign)
    pickled = tmp_path / "pickled.npz"
    np.savez(pickled, obs=np.array([{"a": 1}], dtype=object), acts=np.zeros(1), lengths=np.ones(1))
    with pytest.raises(DemonstrationsError, match="not a readable"):
        Demonstrations.load(pickled)
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(DemonstrationsError, match=r"not an \.npz \(zip\) file"):
        Demonstrations.load(tmp_path / "junk.npz")


def test_load_rejects_inconsistent_lengths(tmp_path: Path) -> None:
    path = tmp_path / "bad.npz"
    np.savez(path, obs=np.zeros((4, 2)), acts=np.zeros((3, 1)), lengths=np.array([2]))
    with pytest.raises(DemonstrationsError, match="lengths do not match"):
        Demonstrations.load(path)


def test_cut_falls_drops_the_last_steps_of_terminated_episodes_only() -> None:
    def episode(length: int, terminated: bool) -> Episode:
        obs = np.arange(length + 1, dtype=np.float32)[:, None]
        acts = np.zeros((length, 1), np.float32)
        return Episode(obs, acts, np.ones(length), terminated, not terminated)

    demos = Demonstrations([episode(10, True), episode(6, False), episode(3, True)])
    cut = demos.cut_falls(4)
    assert [len(ep) for ep in cut.episodes] == [6, 6]  # the 3-step fall is dropped
    first = cut.episodes[0]
    assert not first.terminated and first.truncated
    np.testing.assert_array_equal(first.obs[:, 0], np.arange(7))  # s_0 .. s_6
    assert first.rewards is not None and len(first.rewards) == 6
    assert cut.episodes[1] is demos.episodes[1] and cut.metadata["cut_expert_falls"] == 4
    with pytest.raises(DemonstrationsError, match="nothing is left; cut fewer steps"):
        Demonstrations([episode(3, True)]).cut_falls(4)
    # An end the source could not tell apart stays whole, and its index follows it.
    unsure = Demonstrations([episode(3, True), episode(10, True)], {"unsure_ends": [1]})
    with pytest.warns(UserWarning, match=r"left 1 terminated episode\(s\) whole"):
        cut = unsure.cut_falls(4)
    assert [len(ep) for ep in cut.episodes] == [10] and cut.metadata["unsure_ends"] == [0]
    with pytest.raises(ValueError, match="steps must be a whole number"):
        demos.cut_falls(0)
