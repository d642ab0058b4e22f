"""Property-based tests: random bad inputs get the package's own error, good ones round-trip.

(a) ``Demonstrations`` over random episode lists, (b) ``LearnedRewardWrapper`` over random
spaces, (c) random corruptions of reward files. The tests at the end pin bad
inputs that once got another exception or none.
"""

from __future__ import annotations

import copy
import io
import re
import tempfile
import zipfile
from functools import cache
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium import spaces
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from sb3_contrib import TRPO
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

from airl_wrappers import (
    AIRLCallback,
    Demonstrations,
    DemonstrationsError,
    Episode,
    LearnedRewardVecEnvWrapper,
    LearnedRewardWrapper,
    NonFiniteError,
    RewardFileError,
    SpaceMismatchError,
    load_reward,
)
from airl_wrappers.data import demos_path
from airl_wrappers.reward_file import save_reward_file
from airl_wrappers.reward_net import RewardNet, RewardNetConfig
from airl_wrappers.spaces import action_dim, obs_dim

PROPERTY = settings(
    max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)

# ------------------------------------------------------------------ (a) demonstrations

OBS_DTYPES = [np.float32, np.float64, np.float16, np.int64, np.int8, np.uint8, np.bool_]
ACT_DTYPES = [np.float32, np.float64, np.int64, np.int32]
FIELDS = ("obs", "acts", "rewards")
JSON = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(2**53), 2**53)
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=4), inner),
    max_leaves=6,
)
# "format" and "version" are the file's own keys (save writes them, load drops them)
METADATA = st.dictionaries(
    st.text(max_size=6).filter(lambda k: k not in ("format", "version")), JSON, max_size=3
)


def values(rng: np.random.Generator, shape: tuple[int, ...], dtype: Any) -> np.ndarray:
    """Finite values of any numeric dtype."""
    kind = np.dtype(dtype).kind
    if kind == "b":
        return rng.integers(0, 2, shape).astype(bool)
    if kind in "iu":
        info = np.iinfo(dtype)
        return rng.integers(max(info.min, -1000), min(info.max, 1000), shape, endpoint=True).astype(
            dtype
        )
    return (rng.normal(size=shape) * 100).astype(dtype)


@st.composite
def good_episodes(draw: st.DrawFn) -> list[Episode]:
    """1-4 valid episodes with shapes and dtypes shared by all, as one collector makes them."""
    obs_shape = tuple(draw(st.lists(st.integers(1, 3), max_size=2)))
    act_shape = tuple(draw(st.lists(st.integers(1, 2), max_size=1)))
    obs_dtype, act_dtype = draw(st.sampled_from(OBS_DTYPES)), draw(st.sampled_from(ACT_DTYPES))
    reward_dtype = draw(st.sampled_from([None, np.float32, np.float64]))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    episodes = []
    for _ in range(draw(st.integers(1, 4))):
        t = draw(st.integers(1, 6))
        terminated, truncated = draw(
            st.sampled_from([(False, False), (True, False), (False, True)])
        )
        rewards = None if reward_dtype is None else values(rng, (t,), reward_dtype)
        episodes.append(
            Episode(
                values(rng, (t + 1, *obs_shape), obs_dtype),
                values(rng, (t, *act_shape), act_dtype),
                rewards,
                terminated,
                truncated,
            )
        )
    return episodes


def with_rows(arr: np.ndarray, rows: int) -> np.ndarray:
    """``arr`` cut or extended (by repeating its first row) to ``rows`` rows."""
    if rows <= len(arr):
        return arr[:rows]
    return np.concatenate([arr, np.repeat(arr[:1], rows - len(arr), axis=0)])


@st.composite
def broken(draw: st.DrawFn, episode: Episode, i: int) -> tuple[Episode, str]:
    """``episode`` with one defect, and (a regex of) the message that names it."""
    obs, acts, rewards = episode.obs, episode.acts, episode.rewards
    flags = (episode.terminated, episode.truncated)
    t = len(acts)
    defect = draw(
        st.sampled_from(
            ["empty", "obs_rows", "act_rows", "reward_rows", "nonfinite", "dtype", "both_flags"]
        )
    )
    if defect == "empty":
        rewards = None if rewards is None else rewards[:0]
        return Episode(obs[:1], acts[:0], rewards, *flags), rf"^episode {i} is empty"
    if defect == "obs_rows":
        rows = draw(st.integers(0, t + 4).filter(lambda n: n != t + 1))
        message = rf"^episode {i} has {rows} observations for {t} actions"
        return Episode(with_rows(obs, rows), acts, rewards, *flags), message
    if defect == "act_rows":
        rows = draw(st.integers(0, t + 4).filter(lambda n: n != t))
        message = (
            rf"^episode {i} is empty"
            if rows == 0
            else rf"^episode {i} has {t + 1} observations for {rows} actions"
        )
        return Episode(obs, with_rows(acts, rows), rewards, *flags), message
    if defect == "reward_rows":
        rows = draw(st.integers(0, t + 4).filter(lambda n: n != t))
        new = with_rows(np.zeros(t) if rewards is None else rewards, rows)
        return Episode(obs, acts, new, *flags), rf"^episode {i} has {rows} rewards for {t} actions"
    if defect == "both_flags":
        return Episode(obs, acts, rewards, True, True), rf"^episode {i} is marked both"
    field = draw(st.sampled_from(FIELDS))
    arrays = {"obs": obs, "acts": acts, "rewards": np.zeros(t) if rewards is None else rewards}
    arr = arrays[field]
    if defect == "nonfinite":
        arr = arr.astype(draw(st.sampled_from([np.float16, np.float32, np.float64])))
        at = draw(st.integers(0, arr.size - 1))
        arr.reshape(-1)[at] = draw(st.sampled_from([np.nan, np.inf, -np.inf]))
        message = rf"^episode {i}: {field} contains NaN or infinite values"
    else:
        target: Any = draw(st.sampled_from([str, object, np.complex128, "S4", "datetime64[s]"]))
        arr = (
            arr.astype(target) if target != "datetime64[s]" else arr.astype(np.int64).astype(target)
        )
        message = rf"^episode {i}: {field} has dtype .+, not numeric"
    arrays[field] = arr
    return Episode(arrays["obs"], arrays["acts"], arrays["rewards"], *flags), message


@st.composite
def bad_episodes(draw: st.DrawFn) -> tuple[list[Episode], str]:
    """Good episodes with defects in one or more of them; the first defective one is named."""
    episodes = draw(good_episodes())
    hit = sorted(draw(st.sets(st.integers(0, len(episodes) - 1), min_size=1)))
    first = ""
    for i in hit:
        episodes[i], message = draw(broken(episodes[i], i))
        first = first or message
    return episodes, first


def assert_same_episodes(got: Demonstrations, want: list[Episode]) -> None:
    assert len(got) == len(want)
    for a, b in zip(got.episodes, want, strict=True):
        for x, y in ((a.obs, b.obs), (a.acts, b.acts)):
            assert x.dtype == y.dtype and x.shape == y.shape
            np.testing.assert_array_equal(x, y)
        if b.rewards is None:
            assert a.rewards is None
        else:
            assert a.rewards is not None and a.rewards.dtype == b.rewards.dtype
            np.testing.assert_array_equal(a.rewards, b.rewards)
        assert (a.terminated, a.truncated) == (b.terminated, b.truncated)


@PROPERTY
@given(episodes=good_episodes(), metadata=METADATA)
def test_good_demonstrations_round_trip_exactly(
    tmp_path: Path, episodes: list[Episode], metadata: dict[str, Any]
) -> None:
    demos = Demonstrations(episodes, metadata)
    loaded = Demonstrations.load(demos.save(tmp_path / "demos.npz"))
    assert_same_episodes(loaded, episodes)
    assert loaded.metadata == metadata
    assert loaded.n_transitions == sum(len(ep) for ep in episodes)


@PROPERTY
@given(case=bad_episodes())
def test_bad_demonstrations_raise_demonstrations_error(case: tuple[list[Episode], str]) -> None:
    episodes, message = case
    with pytest.raises(DemonstrationsError, match=message):
        Demonstrations(episodes)


def test_no_episodes_is_a_demonstrations_error() -> None:
    with pytest.raises(DemonstrationsError, match="^no episodes"):
        Demonstrations([])


# ------------------------------------------------------------------ (b) the reward wrapper


class TinyEnv(gym.Env[np.ndarray, Any]):
    """Random observations of any Box space; episodes of ``horizon`` steps end by termination."""

    def __init__(self, observation_space: spaces.Box, action_space: spaces.Space[Any]) -> None:
        self.observation_space, self.action_space = observation_space, action_space
        self.horizon, self.t = 3, 0

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        if seed is not None:
            self.observation_space.seed(seed)
        self.t = 0
        return self.observation_space.sample(), {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        self.t += 1
        reward = float(self.np_random.normal())
        return self.observation_space.sample(), reward, self.t == self.horizon, False, {}


def bounds(draw: st.DrawFn, shape: tuple[int, ...], dtype: Any) -> tuple[np.ndarray, np.ndarray]:
    kind = draw(st.sampled_from(["unbounded", "finite", "mixed"]))
    rng = np.random.default_rng(draw(st.integers(0, 2**16)))
    low = -rng.uniform(0.5, 5.0, shape)
    high = rng.uniform(0.5, 5.0, shape)
    if kind == "unbounded":
        low[:], high[:] = -np.inf, np.inf
    elif kind == "mixed":
        low[rng.random(shape) < 0.5] = -np.inf
    return low.astype(dtype), high.astype(dtype)


@st.composite
def obs_spaces(draw: st.DrawFn) -> spaces.Box:
    shape = tuple(draw(st.lists(st.integers(1, 3), min_size=1, max_size=3)))
    dtype: Any = draw(st.sampled_from([np.float32, np.float64]))
    return spaces.Box(*bounds(draw, shape, dtype), shape=shape, dtype=dtype)


@st.composite
def act_spaces(draw: st.DrawFn) -> spaces.Space[Any]:
    if draw(st.booleans()):
        return spaces.Discrete(draw(st.integers(1, 5)), start=draw(st.integers(-3, 3)))
    shape = tuple(draw(st.lists(st.integers(1, 3), min_size=1, max_size=2)))
    dtype: Any = draw(st.sampled_from([np.float32, np.float64]))
    return spaces.Box(*bounds(draw, shape, dtype), shape=shape, dtype=dtype)


def save_random_reward(
    path: Path, obs_space: spaces.Box, act_space: spaces.Space[Any], state_only: bool, seed: int
) -> Path:
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    d = obs_dim(obs_space)
    config = RewardNetConfig(d, action_dim(act_space), state_only, 0.9, (4,), (4,))
    net = RewardNet(config, rng.normal(size=d), rng.uniform(0.5, 2.0, d))
    return save_reward_file(path, net, obs_space, act_space)


@PROPERTY
@given(
    obs_space=obs_spaces(),
    act_space=act_spaces(),
    state_only=st.booleans(),
    seed=st.integers(0, 2**16),
)
def test_wrapper_reward_is_g_of_the_state_acted_in(
    tmp_path: Path,
    obs_space: spaces.Box,
    act_space: spaces.Space[Any],
    state_only: bool,
    seed: int,
) -> None:
    path = save_random_reward(tmp_path / "r.airl", obs_space, act_space, state_only, seed)
    reward = load_reward(path)
    env = LearnedRewardWrapper(TinyEnv(obs_space, act_space), path)
    # the same env unwrapped, for the true rewards (own copies: a space holds its own RNG)
    raw = TinyEnv(copy.deepcopy(obs_space), copy.deepcopy(act_space))
    act_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    raw_obs, _ = raw.reset(seed=seed)
    for _ in range(7):  # crosses two episode ends
        action = act_space.sample()
        new_obs, r, terminated, truncated, info = env.step(action)
        raw_new, raw_r, *_ = raw.step(action)
        expected = reward.g(obs, None if state_only else np.asarray(action))
        assert isinstance(r, float) and np.isfinite(r)
        assert r == float(expected)
        assert info["env_reward"] == raw_r
        np.testing.assert_array_equal(new_obs, raw_new)
        obs = new_obs
        if terminated or truncated:
            obs, _ = env.reset()
            raw.reset()


@st.composite
def mismatched(
    draw: st.DrawFn, obs_space: spaces.Box, act_space: spaces.Space[Any]
) -> tuple[spaces.Box, spaces.Space[Any], str]:
    """Spaces differing from the given ones in one way, and which space differs."""
    change = draw(st.sampled_from(["obs_shape", "obs_bounds", "act"]))
    if change == "obs_shape":
        shape = obs_space.shape + (1,) if draw(st.booleans()) else (obs_space.shape[0] + 1,)
        return spaces.Box(-np.inf, np.inf, shape, obs_space.dtype), act_space, "observation"
    if change == "obs_bounds":
        low = np.where(np.isfinite(obs_space.low), obs_space.low - 1, -10.0)
        return spaces.Box(low, obs_space.high, dtype=obs_space.dtype), act_space, "observation"
    if isinstance(act_space, spaces.Discrete):
        n, start = int(act_space.n), int(act_space.start)
        other = draw(
            st.sampled_from(
                [
                    spaces.Discrete(n + 1, start=start),
                    spaces.Discrete(n, start=start + 1),
                    spaces.Box(-1.0, 1.0, (n,), np.float32),
                ]
            )
        )
        return obs_space, other, "action"
    assert isinstance(act_space, spaces.Box)
    if draw(st.booleans()):
        return obs_space, spaces.Discrete(action_dim(act_space)), "action"
    high = np.where(np.isfinite(act_space.high), act_space.high + 1, 10.0)
    return obs_space, spaces.Box(act_space.low, high, dtype=act_space.dtype), "action"


@PROPERTY
@given(data=st.data(), obs_space=obs_spaces(), act_space=act_spaces())
def test_wrapper_refuses_mismatched_spaces(
    tmp_path: Path, data: st.DataObject, obs_space: spaces.Box, act_space: spaces.Space[Any]
) -> None:
    path = save_random_reward(tmp_path / "r.airl", obs_space, act_space, True, 0)
    other_obs, other_act, which = data.draw(mismatched(obs_space, act_space))
    with pytest.raises(SpaceMismatchError, match=f"the {which} space differs"):
        LearnedRewardWrapper(TinyEnv(other_obs, other_act), path)
    LearnedRewardWrapper(TinyEnv(other_obs, other_act), path, check_spaces=False)  # opt-out


# ------------------------------------------------------------------ (c) corrupted reward files


@cache
def reward_blob(variant: int) -> bytes:
    """A valid reward file: 0 state-only Box, 1 state-action Discrete, 2 state-action Box."""
    obs_space = spaces.Box(-np.inf, np.inf, (3, 2), np.float32)
    act_space = spaces.Discrete(4) if variant == 1 else spaces.Box(-2, 2, (2,), np.float64)
    with tempfile.TemporaryDirectory() as folder:
        path = save_random_reward(Path(folder) / "r.airl", obs_space, act_space, variant == 0, 7)
        return path.read_bytes()


@st.composite
def corrupted(draw: st.DrawFn) -> bytes:
    blob = reward_blob(draw(st.integers(0, 2)))
    header_end = 8 + int.from_bytes(blob[:8], "little")
    anywhere = st.integers(0, len(blob) - 1)
    position = st.one_of(anywhere, st.integers(0, header_end - 1), st.integers(0, 15))
    how = draw(st.sampled_from(["flip", "truncate", "insert", "delete", "append"]))
    out = bytearray(blob)
    if how == "flip":
        for at in draw(st.sets(position, min_size=1, max_size=4)):
            out[at] ^= draw(st.integers(1, 255))
    elif how == "truncate":
        out = out[: draw(anywhere)]
    elif how == "insert":
        at = draw(position)
        out[at:at] = draw(st.binary(min_size=1, max_size=8))
    elif how == "delete":
        at = draw(position)
        del out[at : at + draw(st.integers(1, 8))]
    else:
        out += draw(st.binary(min_size=1, max_size=8))
    assume(bytes(out) != blob)
    return bytes(out)


@settings(PROPERTY, max_examples=40)
@given(blob=corrupted())
def test_corrupted_reward_files_raise_reward_file_error(tmp_path: Path, blob: bytes) -> None:
    path = tmp_path / "bad.airl"
    path.write_bytes(blob)
    with pytest.raises(RewardFileError, match=f"^reward file {re.escape(str(path))}: "):
        load_reward(path)


def test_the_uncorrupted_files_load() -> None:
    """The other side of the property above: the blobs it corrupts are valid."""
    for variant in range(3):
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / "r.airl"
            path.write_bytes(reward_blob(variant))
            assert load_reward(path).state_only == (variant == 0)


# ------------------------------------------------------------------ known gaps (see module doc)


def _scalar_obs() -> list[Episode]:
    return [Episode(np.array(1.0), np.zeros((1, 1)))]


def _list_obs() -> list[Episode]:
    return [Episode([[0.0, 0.0], [1.0, 1.0]], np.zeros((1, 1)))]  # type: ignore[arg-type]


@pytest.mark.parametrize("make", [_scalar_obs, _list_obs], ids=["0-d array", "list"])
def test_non_row_arrays_are_demonstrations_errors(make: Any) -> None:
    with pytest.raises(DemonstrationsError):
        Demonstrations(make())


def test_episodes_of_different_shapes_are_refused(tmp_path: Path) -> None:
    episodes = [
        Episode(np.zeros((2, 2)), np.zeros((1, 1))),
        Episode(np.zeros((2, 3)), np.zeros((1, 1))),
    ]
    with pytest.raises(DemonstrationsError):
        Demonstrations(episodes).save(tmp_path / "d.npz")


def test_a_mix_of_episodes_with_and_without_rewards_is_refused_by_name() -> None:
    # Dropping the rewards silently, or keeping some, would both lose data without a word.
    episodes = [
        Episode(np.zeros((2, 2)), np.zeros((1, 1)), np.ones(1)),
        Episode(np.zeros((2, 2)), np.zeros((1, 1))),
    ]
    with pytest.raises(DemonstrationsError, match="some episodes have rewards and some do not"):
        Demonstrations(episodes)


@pytest.mark.parametrize("member", ["rewards.npy", "truncated.npy"])
def test_a_demonstrations_file_that_lost_a_member_is_refused(tmp_path: Path, member: str) -> None:
    episodes = [Episode(np.zeros((3, 2)), np.zeros((2, 1)), np.ones(2), False, True)]
    good = Demonstrations(episodes, {"env_id": "X-v0"}).save(tmp_path / "good.npz")
    out = io.BytesIO()
    with zipfile.ZipFile(good) as src, zipfile.ZipFile(out, "w") as dst:
        for info in src.infolist():
            if info.filename != member:
                dst.writestr(info, src.read(info))
    bad = tmp_path / "bad.npz"
    bad.write_bytes(out.getvalue())
    with pytest.raises(DemonstrationsError):
        Demonstrations.load(bad)


def test_a_demonstrations_file_with_no_rows_says_it_is_empty(tmp_path: Path) -> None:
    path = tmp_path / "empty.npz"
    np.savez(path, obs=np.zeros((0, 3)), acts=np.zeros((0, 1)), lengths=np.zeros(0, np.int64))
    with pytest.raises(DemonstrationsError, match="is empty.*airl-wrappers collect"):
        Demonstrations.load(path)


def test_box_actions_outside_the_bounds_are_refused(pendulum_demos: Demonstrations) -> None:
    # Pendulum's ±2 demonstrations on an env rescaled to ±1: the scales do not match.
    env = gym.wrappers.RescaleAction(gym.make("Pendulum-v1"), -1.0, 1.0)
    with pytest.raises(
        DemonstrationsError, match="outside the action space's bounds.*RescaleAction"
    ):
        pendulum_demos.validate(env.observation_space, env.action_space)
    pendulum_demos.validate(*spaces_of("Pendulum-v1"))  # on the env they came from: fine
    with pytest.raises(DemonstrationsError, match="outside"):
        AIRLCallback(pendulum_demos).init_callback(
            TRPO("MlpPolicy", make_vec_env(lambda: env, n_envs=1), n_steps=64, batch_size=64)
        )


def spaces_of(env_id: str) -> tuple[Any, Any]:
    env = gym.make(env_id)
    return env.observation_space, env.action_space


@pytest.mark.parametrize("alpha", [-1.0, float("nan")])
def test_a_negative_or_nan_entropy_weight_is_refused(
    pendulum_demos: Demonstrations, alpha: float
) -> None:
    with pytest.raises(ValueError, match="entropy_weight.*for being certain"):
        AIRLCallback(pendulum_demos, entropy_weight=alpha)


def test_absorbing_states_without_a_discount_are_refused(
    pendulum_demos: Demonstrations,
) -> None:
    model = PPO("MlpPolicy", "Pendulum-v1", n_steps=64, gamma=1.0, seed=0)
    with pytest.raises(ValueError, match="absorbing=False"):
        AIRLCallback(pendulum_demos).init_callback(model)
    AIRLCallback(pendulum_demos, absorbing=False).init_callback(model)


def test_missing_shipped_demonstrations_name_the_installed_command() -> None:
    with pytest.raises(FileNotFoundError, match="airl-wrappers collect EXPERT.zip MountainCar-v0"):
        demos_path("MountainCar-v0")


# ------------------------------------------------------------------ non-finite numbers
def nan_reward_net() -> RewardNet:
    net = RewardNet(RewardNetConfig(3, 1, state_only=True, g_hidden=()))
    with torch.no_grad():
        net.g_net[-1].bias.fill_(float("nan"))
    return net


def test_save_reward_refuses_non_finite_weights(tmp_path: Path) -> None:
    obs, act = spaces_of("Pendulum-v1")
    with pytest.raises(NonFiniteError) as error:
        save_reward_file(tmp_path / "nan.airl", nan_reward_net(), obs, act)
    assert str(error.value) == (
        f"not writing {tmp_path / 'nan.airl'}: the reward model's g_net.0.bias: 1 of 1 values "
        "are NaN or infinite. A diverged discriminator writes such a file; save an earlier "
        "snapshot instead."
    )
    assert not list(tmp_path.iterdir())  # nothing written, not even a temporary file


def test_load_reward_refuses_non_finite_weights_even_with_a_valid_checksum(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import airl_wrappers.reward_file as reward_file

    obs, act = spaces_of("Pendulum-v1")
    # Write the file the way a version without the check would have: checksum and all valid.
    monkeypatch.setattr(reward_file, "require_finite", lambda *args: None)
    path = save_reward_file(tmp_path / "nan.airl", nan_reward_net(), obs, act)
    monkeypatch.undo()
    with pytest.raises(RewardFileError) as error:
        load_reward(path)
    assert str(error.value) == (
        f"reward file {path}: its weights hold NaN or infinity (g_net.0.bias): the "
        "discriminator that wrote it had diverged. Use an earlier snapshot, or retrain with a "
        "lower disc_lr."
    )


def test_the_wrappers_raise_when_a_reward_comes_out_non_finite(tmp_path: Path) -> None:
    box = spaces.Box(-np.inf, np.inf, (1,), np.float32)
    net = RewardNet(RewardNetConfig(1, 1, state_only=True, g_hidden=()))
    reward = save_reward_file(tmp_path / "r.airl", net, box, spaces.Box(-1, 1, (1,), np.float32))

    class Inf(gym.Env[np.ndarray, np.ndarray]):
        observation_space, action_space = box, spaces.Box(-1, 1, (1,), np.float32)

        def reset(self, *, seed: int | None = None, options: Any = None) -> Any:
            return np.array([np.inf], np.float32), {}

        def step(self, action: Any) -> Any:
            return np.array([np.inf], np.float32), 0.0, False, False, {}

    with pytest.raises(NonFiniteError, match=r"observation \[inf\]"):
        env = LearnedRewardWrapper(Inf(), reward)
        env.reset()
        env.step(np.zeros(1, np.float32))
    venv = LearnedRewardVecEnvWrapper(make_vec_env(Inf, n_envs=2), reward)
    venv.reset()
    with pytest.raises(NonFiniteError, match="learned reward"):
        venv.step(np.zeros((2, 1), np.float32))


def test_the_callback_stops_at_the_round_whose_reward_is_non_finite(
    pendulum_demos: Demonstrations,
) -> None:
    model = TRPO("MlpPolicy", make_vec_env("Pendulum-v1", n_envs=1), n_steps=64, batch_size=64)
    airl = AIRLCallback(pendulum_demos, disc_lr=1e30, disc_updates=4, disc_batch_size=32, seed=0)
    with pytest.raises(NonFiniteError, match=r"round 1 .*after 64 steps.*diverged"):
        model.learn(128, callback=airl)
    assert np.isfinite(model.rollout_buffer.advantages).all()  # SB3 never saw the NaN
