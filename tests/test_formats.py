"""Readers of other libraries' formats, each fed a real file of that format made here."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

from airl_wrappers import Demonstrations, DemonstrationsError, Episode
from airl_wrappers.formats import (
    from_trajectories,
    load_demonstrations,
    load_imitation,
    load_minari,
    resolve_time_limits,
)

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning:minari.*")  # missing descriptions


def make_episodes(discrete: bool = False, obs_shape: tuple[int, ...] = (3,)) -> list[Episode]:
    """Three episodes of different lengths: terminated, truncated, terminated."""
    rng = np.random.default_rng(0)
    episodes = []
    for t, terminated in [(4, True), (7, False), (1, True)]:
        obs = rng.normal(size=(t + 1, *obs_shape)).astype(np.float32)
        acts = rng.integers(0, 3, t) if discrete else rng.normal(size=(t, 2)).astype(np.float32)
        episodes.append(Episode(obs, acts, rng.normal(size=t), terminated, not terminated))
    return episodes


def assert_same(
    got: Demonstrations, want: list[Episode], rewards: bool = True, dtypes: bool = True
) -> None:
    assert len(got) == len(want)
    for a, b in zip(got.episodes, want, strict=True):
        for x, y in ((a.obs, b.obs), (a.acts, b.acts)):
            np.testing.assert_array_equal(x, y)
            assert x.shape == y.shape and (not dtypes or x.dtype == y.dtype)
        if rewards:
            np.testing.assert_array_equal(a.rewards, b.rewards)
        else:
            assert a.rewards is None
        assert (a.terminated, a.truncated) == (b.terminated, b.truncated)


def _explode() -> None:
    raise AssertionError("the infos were unpickled")


class Bomb:
    """Pickles fine; unpickling it calls _explode."""

    def __reduce__(self) -> tuple[Any, tuple[()]]:
        return (_explode, ())


# ---------------------------------------------------------------- imitation Trajectory objects


def test_from_trajectories_maps_terminal_to_terminated_or_truncated() -> None:
    want = make_episodes(discrete=True)
    trajs = [
        SimpleNamespace(
            obs=ep.obs, acts=ep.acts, rews=ep.rewards, terminal=ep.terminated, infos=None
        )
        for ep in want
    ]
    demos = from_trajectories(trajs)
    assert_same(demos, want)
    assert demos.metadata["source"] == "imitation"
    no_rews = from_trajectories(
        [SimpleNamespace(obs=e.obs, acts=e.acts, terminal=False) for e in want]
    )
    assert all(ep.rewards is None and ep.truncated and not ep.terminated for ep in no_rews.episodes)


def test_time_limit_truncation_recorded_by_sb3_wins_over_terminal(tmp_path: Path) -> None:
    """imitation's rollouts mark time-limit truncations terminal; SB3's info tells them apart."""
    ep = make_episodes()[0]
    infos: list[dict[str, Any]] = [{}] * (len(ep) - 1) + [
        {"TimeLimit.truncated": True, "terminal_observation": [0]}
    ]
    traj = SimpleNamespace(obs=ep.obs, acts=ep.acts, rews=ep.rewards, terminal=True, infos=infos)
    (got,) = from_trajectories([traj]).episodes
    assert (got.terminated, got.truncated) == (False, True)
    infos[-1] = {"TimeLimit.truncated": False}
    assert from_trajectories([traj]).episodes[0].terminated
    pa = pytest.importorskip("pyarrow")
    last_infos = [{"TimeLimit.truncated": True}, {}]
    table = pa.table(
        {
            "obs": pa.array([ep.obs.tolist()] * 2),
            "acts": pa.array([ep.acts.tolist()] * 2),
            "infos": [["{}"] * (len(ep) - 1) + [json.dumps(i)] for i in last_infos],
            "terminal": [True, True],
        }
    )
    got_hf = load_imitation(write_stream(tmp_path / "hf", table)).episodes
    assert [(e.terminated, e.truncated) for e in got_hf] == [(False, True), (True, False)]


def test_from_trajectories_rejects_bad_objects() -> None:
    with pytest.raises(DemonstrationsError, match="lacks .obs"):
        from_trajectories([SimpleNamespace(obs=np.zeros((2, 1)), acts=np.zeros(1))])
    with pytest.raises(DemonstrationsError, match="Dict"):
        from_trajectories([SimpleNamespace(obs={"a": np.zeros((2, 1))}, acts=[0], terminal=True)])
    with pytest.raises(DemonstrationsError, match="no episodes"):
        from_trajectories([])


# ---------------------------------------------------------------- imitation's old .npz


def imitation_arrays(episodes: list[Episode], rews: bool = True) -> dict[str, Any]:
    """As imitation's old types.save did: concatenated arrays, split indices, pickled infos."""
    arrays: dict[str, Any] = {
        "obs": np.concatenate([ep.obs for ep in episodes]),
        "acts": np.concatenate([ep.acts for ep in episodes]),
        "infos": np.array([Bomb() for ep in episodes for _ in range(len(ep))], dtype=object),
        "terminal": np.array([ep.terminated for ep in episodes]),
        "indices": np.cumsum([len(ep) for ep in episodes[:-1]]),
    }
    if rews:
        arrays["rews"] = np.concatenate([ep.rewards for ep in episodes])
    return arrays


def write_imitation_npz(path: Path, episodes: list[Episode], rews: bool = True) -> Path:
    np.savez_compressed(path, **imitation_arrays(episodes, rews))  # pickles the infos
    return path


@pytest.mark.parametrize("discrete", [False, True])
def test_imitation_npz_round_trip_without_unpickling_infos(tmp_path: Path, discrete: bool) -> None:
    want = make_episodes(discrete=discrete)
    path = write_imitation_npz(tmp_path / "trajs.npz", want)
    assert_same(load_imitation(path), want)
    assert_same(load_demonstrations(path), want)
    assert load_imitation(path).metadata["source"] == "imitation-npz"
    no_rews = write_imitation_npz(tmp_path / "norews.npz", want, rews=False)
    assert_same(load_imitation(no_rews), want, rewards=False)


def test_imitation_npz_single_trajectory(tmp_path: Path) -> None:
    want = make_episodes()[:1]  # indices is an empty (float) array
    assert_same(load_imitation(write_imitation_npz(tmp_path / "one.npz", want)), want)


def test_imitation_npz_bad_inputs(tmp_path: Path) -> None:
    with pytest.raises(DemonstrationsError, match="do not exist"):
        load_imitation(tmp_path / "missing.npz")
    eps = make_episodes()
    arrays = imitation_arrays(eps)
    for name, indices in [("ragged", [4, 3]), ("past_end", [4, 99]), ("too_few", [4])]:
        np.savez(tmp_path / f"{name}.npz", **{**arrays, "indices": np.array(indices)})
        with pytest.raises(DemonstrationsError, match="do not split"):
            load_imitation(tmp_path / f"{name}.npz")
    np.savez(tmp_path / "short_rews.npz", **{**arrays, "rews": arrays["rews"][:-1]})
    with pytest.raises(DemonstrationsError, match="do not split"):
        load_imitation(tmp_path / "short_rews.npz")
    np.savez(tmp_path / "nokeys.npz", obs=arrays["obs"], acts=arrays["acts"])
    with pytest.raises(DemonstrationsError, match=r"lacks \['indices', 'terminal'\]"):
        load_imitation(tmp_path / "nokeys.npz")
    dict_obs = np.array([{"a": 1}] * len(arrays["obs"]), dtype=object)
    np.savez(tmp_path / "dictobs.npz", **{**arrays, "obs": dict_obs})
    with pytest.raises(DemonstrationsError, match="pickled content"):
        load_imitation(tmp_path / "dictobs.npz")
    (tmp_path / "old.pkl").write_bytes(b"\x80\x04K\x01.")  # a pickle, as imitation < 0.3 wrote
    with pytest.raises(DemonstrationsError, match="not a readable imitation"):
        load_imitation(tmp_path / "old.pkl")


# ---------------------------------------------------------------- imitation >= 1.0 (HF datasets)


def _list_type(pa: Any, arr: np.ndarray) -> Any:
    typ = pa.from_numpy_dtype(arr.dtype)
    for _ in range(arr.ndim):
        typ = pa.list_(typ)
    return typ


def write_imitation_hf(
    folder: Path, episodes: list[Episode], shards: int = 2, rews: bool = True
) -> Path:
    """As datasets.Dataset.save_to_disk writes imitation.data.serialize.save's dataset."""
    pa = pytest.importorskip("pyarrow")
    folder.mkdir()
    cols: dict[str, Any] = {
        "obs": pa.array([ep.obs.tolist() for ep in episodes], _list_type(pa, episodes[0].obs)),
        "acts": pa.array([ep.acts.tolist() for ep in episodes], _list_type(pa, episodes[0].acts)),
        "infos": pa.array([[json.dumps({"py/object": "x"})] * len(ep) for ep in episodes]),
        "terminal": pa.array([ep.terminated for ep in episodes]),
    }
    if rews:
        rewards = [np.asarray(ep.rewards).tolist() for ep in episodes]
        cols["rews"] = pa.array(rewards, pa.list_(pa.float64()))
    table = pa.table(cols)
    bounds = np.linspace(0, len(episodes), shards + 1).astype(int)
    names = [f"data-{i:05d}-of-{shards:05d}.arrow" for i in range(shards)]
    for name, lo, hi in zip(names, bounds[:-1], bounds[1:], strict=True):
        with (
            pa.OSFile(str(folder / name), "wb") as sink,
            pa.ipc.new_stream(sink, table.schema) as w,
        ):
            w.write_table(table.slice(lo, hi - lo))
    state = {"_data_files": [{"filename": n} for n in names], "_fingerprint": "0", "_split": None}
    (folder / "state.json").write_text(json.dumps(state))
    (folder / "dataset_info.json").write_text(json.dumps({"features": {}, "description": ""}))
    return folder


@pytest.mark.parametrize("discrete", [False, True])
def test_imitation_hf_round_trip(tmp_path: Path, discrete: bool) -> None:
    want = make_episodes(discrete=discrete, obs_shape=(2, 3))
    folder = write_imitation_hf(tmp_path / "hf", want)
    assert_same(load_imitation(folder), want)
    assert_same(load_demonstrations(folder), want)
    no_rews = write_imitation_hf(tmp_path / "hf_norews", want, shards=1, rews=False)
    assert_same(load_imitation(no_rews), want, rewards=False)


def write_stream(folder: Path, table: Any) -> Path:
    pa = pytest.importorskip("pyarrow")
    folder.mkdir()
    path = folder / "data-00000-of-00001.arrow"
    with pa.OSFile(str(path), "wb") as sink, pa.ipc.new_stream(sink, table.schema) as writer:
        writer.write_table(table)
    (folder / "state.json").write_text(
        json.dumps({"_data_files": [{"filename": "data-00000-of-00001.arrow"}]})
    )
    return folder


def test_imitation_hf_bad_inputs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pa = pytest.importorskip("pyarrow")
    good = {"acts": pa.array([[0, 1]]), "terminal": pa.array([True])}
    ragged = write_stream(
        tmp_path / "ragged", pa.table({"obs": [[[0.0, 1.0], [2.0], [3.0, 4.0]]], **good})
    )
    with pytest.raises(DemonstrationsError, match="ragged"):
        load_imitation(ragged)
    no_obs = write_stream(tmp_path / "no_obs", pa.table(good))
    with pytest.raises(DemonstrationsError, match=r"lacks columns \['obs'\]"):
        load_imitation(no_obs)
    struct_obs = pa.array([[{"a": 1.0}, {"a": 2.0}, {"a": 3.0}]])
    dict_obs = write_stream(tmp_path / "dict_obs", pa.table({"obs": struct_obs, **good}))
    with pytest.raises(DemonstrationsError, match="Dict"):
        load_imitation(dict_obs)
    (dict_obs / "data-00000-of-00001.arrow").write_bytes(b"junk")
    with pytest.raises(DemonstrationsError, match="not an Arrow IPC stream"):
        load_imitation(dict_obs)
    (dict_obs / "data-00000-of-00001.arrow").unlink()
    with pytest.raises(DemonstrationsError, match="shards are missing"):
        load_imitation(dict_obs)
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    with pytest.raises(DemonstrationsError, match="pip install pyarrow"):
        load_imitation(ragged)


# ---------------------------------------------------------------- Minari


class ReplayEnv(gym.Env[np.ndarray, Any]):
    """Replays recorded episodes so Minari's DataCollector records known data."""

    def __init__(self, episodes: list[Episode], obs_space: Any, act_space: Any) -> None:
        self.episodes, self.observation_space, self.action_space = episodes, obs_space, act_space
        self.i, self.t = -1, 0

    def reset(self, *, seed: int | None = None, options: Any = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self.i, self.t = self.i + 1, 0
        return self.episodes[self.i].obs[0], {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        ep, self.t = self.episodes[self.i], self.t + 1
        done = self.t == len(ep)
        reward = float(ep.rewards[self.t - 1])  # type: ignore[index]
        return ep.obs[self.t], reward, done and ep.terminated, done and ep.truncated, {}


def spaces_for(episodes: list[Episode]) -> tuple[Any, Any]:
    obs_space = spaces.Box(-np.inf, np.inf, episodes[0].obs.shape[1:], np.float32)
    discrete = episodes[0].acts.dtype.kind == "i"
    act_space = spaces.Discrete(3) if discrete else spaces.Box(-np.inf, np.inf, (2,), np.float32)
    return obs_space, act_space


def write_minari(
    root: Path, monkeypatch: pytest.MonkeyPatch, episodes: list[Episode], fmt: str
) -> Path:
    """With Minari's own writer if installed, else the HDF5 layout by hand with h5py."""
    obs_space, act_space = spaces_for(episodes)
    try:
        import minari
    except ImportError:
        if fmt != "hdf5":
            pytest.skip("minari is not installed")
        return write_minari_hdf5_by_hand(root / "ds", episodes, obs_space, act_space)
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(root))
    if importlib.util.find_spec("jax") is not None:  # DataCollector needs minari[create]
        env = minari.DataCollector(ReplayEnv(episodes, obs_space, act_space), data_format=fmt)
        for ep in episodes:
            env.reset()
            for act in ep.acts:
                env.step(act)
        env.create_dataset("tests/replay-v0", algorithm_name="replay")
    else:
        from minari.data_collector import EpisodeBuffer

        buffers = [
            EpisodeBuffer(
                observations=list(ep.obs),
                actions=list(ep.acts),
                rewards=list(ep.rewards),  # type: ignore[arg-type]
                terminations=[False] * (len(ep) - 1) + [ep.terminated],
                truncations=[False] * (len(ep) - 1) + [ep.truncated],
            )
            for ep in episodes
        ]
        minari.create_dataset_from_buffers(
            "tests/replay-v0",
            buffers,
            observation_space=obs_space,
            action_space=act_space,
            data_format=fmt,
        )
    return root / "tests" / "replay-v0"


def write_minari_hdf5_by_hand(
    folder: Path, episodes: list[Episode], obs_space: Any, act_space: Any
) -> Path:
    h5py = pytest.importorskip("h5py")
    (folder / "data").mkdir(parents=True)
    with h5py.File(folder / "data" / "main_data.hdf5", "w") as f:
        for i, ep in enumerate(episodes):
            g = f.create_group(f"episode_{i}")
            term, trunc = np.zeros(len(ep), bool), np.zeros(len(ep), bool)
            term[-1], trunc[-1] = ep.terminated, ep.truncated
            g["observations"], g["actions"], g["rewards"] = ep.obs, ep.acts, ep.rewards
            g["terminations"], g["truncations"] = term, trunc

    def box(s: Any) -> str:
        return json.dumps({"type": "Box", "dtype": "float32", "shape": list(s.shape)})

    meta = {
        "data_format": "hdf5",
        "total_episodes": len(episodes),
        "observation_space": box(obs_space),
    }
    (folder / "data" / "metadata.json").write_text(json.dumps(meta))
    return folder


@pytest.mark.parametrize("fmt", ["hdf5", "arrow", "parquet"])
@pytest.mark.parametrize("discrete", [False, True])
def test_minari_round_trip(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, fmt: str, discrete: bool
) -> None:
    if fmt != "hdf5":
        pytest.importorskip("pyarrow")
    want = make_episodes(discrete=discrete, obs_shape=(2, 3))
    folder = write_minari(tmp_path, monkeypatch, want, fmt)
    demos = load_minari(folder)
    assert_same(demos, want)
    assert_same(load_demonstrations(folder), want)
    assert_same(load_minari(folder / "data"), want)  # the data folder itself works too
    assert demos.metadata["source"] == "minari"


def test_minari_dataset_id_resolves_under_datasets_path(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    pytest.importorskip("minari")
    want = make_episodes()
    write_minari(tmp_path, monkeypatch, want, "hdf5")
    assert_same(load_minari("tests/replay-v0"), want)


def test_minari_hdf5_by_hand(tmp_path: Path) -> None:
    want = make_episodes()
    folder = write_minari_hdf5_by_hand(tmp_path / "ds", want, *spaces_for(want))
    assert_same(load_minari(folder), want)


def test_minari_bad_inputs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    h5py = pytest.importorskip("h5py")
    with pytest.raises(DemonstrationsError, match="not a Minari dataset"):
        load_minari(tmp_path / "missing")
    want = make_episodes()
    folder = write_minari_hdf5_by_hand(tmp_path / "ds", want, *spaces_for(want))
    meta_file = folder / "data" / "metadata.json"
    meta = json.loads(meta_file.read_text())
    meta_file.write_text(
        json.dumps({**meta, "observation_space": json.dumps({"type": "Box", "shape": [5]})})
    )
    with pytest.raises(DemonstrationsError, match="JPEG"):
        load_minari(folder)
    meta_file.write_text(json.dumps({**meta, "observation_space": json.dumps({"type": "Dict"})}))
    with pytest.raises(DemonstrationsError, match="Dict"):
        load_minari(folder)
    meta_file.write_text(json.dumps({**meta, "data_format": "zarr"}))
    with pytest.raises(DemonstrationsError, match="unknown Minari data_format 'zarr'"):
        load_minari(folder)
    meta_file.write_text(json.dumps({"data_format": "hdf5"}))
    with h5py.File(folder / "data" / "main_data.hdf5", "a") as f:  # Dict obs: a group
        del f["episode_0"]["observations"]
        f["episode_0"].create_group("observations")["a"] = want[0].obs
    with pytest.raises(DemonstrationsError, match="Dict"):
        load_minari(folder)
    monkeypatch.setitem(sys.modules, "h5py", None)
    with pytest.raises(DemonstrationsError, match="pip install h5py"):
        load_minari(folder)


def test_minari_dict_observations_written_by_minari(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    minari = pytest.importorskip("minari")
    from minari.data_collector import EpisodeBuffer

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    obs = {"a": list(np.zeros((3, 2), np.float32))}
    buffer = EpisodeBuffer(
        observations=obs,
        actions=[0, 1],
        rewards=[0.0, 1.0],
        terminations=[False, True],
        truncations=[False, False],
    )
    space = spaces.Dict({"a": spaces.Box(-1, 1, (2,), np.float32)})
    minari.create_dataset_from_buffers(
        "tests/dict-v0", [buffer], observation_space=space, action_space=spaces.Discrete(2)
    )
    with pytest.raises(DemonstrationsError, match="Dict"):
        load_minari(tmp_path / "tests" / "dict-v0")


# ---------------------------------------------------------------- dispatch


def test_load_demonstrations_dispatch_and_unknown_layouts(tmp_path: Path) -> None:
    want = make_episodes()
    ours = Demonstrations(want, {"env_id": "X-v0"}).save(tmp_path / "ours.npz")
    assert_same(load_demonstrations(ours), want)
    assert load_demonstrations(ours).metadata == {"env_id": "X-v0"}
    with pytest.raises(DemonstrationsError, match="does not exist; recognised formats: airl"):
        load_demonstrations(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(DemonstrationsError, match="folder .* no recognised format.*Minari"):
        load_demonstrations(tmp_path / "empty")
    np.savez(tmp_path / "other.npz", observations=np.zeros(3))
    with pytest.raises(DemonstrationsError, match=r"\.npz keys \['observations'\]"):
        load_demonstrations(tmp_path / "other.npz")
    (tmp_path / "notes.txt").write_text("hello")
    with pytest.raises(DemonstrationsError, match="not a readable .npz"):
        load_demonstrations(tmp_path / "notes.txt")


# ---------------------------------------------------------------- terminal vs time limit
def pendulum_like(lengths: list[int]) -> list[Episode]:
    """Episodes as imitation stores them: terminal=True at every end, time limits included."""
    rng = np.random.default_rng(0)
    return [
        Episode(
            rng.normal(size=(n + 1, 3)).astype(np.float32), rng.uniform(-2, 2, (n, 1)), None, True
        )
        for n in lengths
    ]


def test_imitation_terminal_flags_are_marked_unsure_and_resolved_by_the_step_limit(
    tmp_path: Path,
) -> None:
    path = write_imitation_npz(tmp_path / "t.npz", pendulum_like([200, 120, 200]), rews=False)
    demos = load_demonstrations(path)
    assert [ep.terminated for ep in demos.episodes] == [True, True, True]
    assert demos.metadata["end_flags"] == "terminal only"
    assert demos.metadata["unsure_ends"] == [0, 1, 2]
    resolved = resolve_time_limits(demos, 200)
    # the two 200-step episodes reached Pendulum's limit: truncations; the 120-step one ended
    assert [(ep.terminated, ep.truncated) for ep in resolved.episodes] == [
        (False, True),
        (True, False),
        (False, True),
    ]
    assert resolved.metadata["end_flags"] == "resolved against max_episode_steps=200"
    assert (
        resolved.metadata["unsure_ends"] == [1]
        and resolved.metadata["truncated_by_time_limit"] == 2
    )
    assert resolve_time_limits(demos, None) is demos  # no limit known: left as they are
    # an explicit override: another limit
    assert [ep.truncated for ep in resolve_time_limits(demos, 120).episodes] == [False, True, False]


def test_recorded_time_limits_are_not_second_guessed() -> None:
    class Traj:
        def __init__(self, n: int, info: dict[str, Any]) -> None:
            self.obs, self.acts = np.zeros((n + 1, 3)), np.zeros((n, 1))
            self.terminal, self.infos = True, [{}] * (n - 1) + [info]

    demos = from_trajectories([Traj(200, {"TimeLimit.truncated": False}), Traj(200, {})])
    assert demos.metadata["unsure_ends"] == [1]  # only the one whose info says nothing
    resolved = resolve_time_limits(demos, 200)
    assert [ep.terminated for ep in resolved.episodes] == [True, False]


def test_the_callback_resolves_unsure_ends_against_its_env(tmp_path: Path) -> None:
    from sb3_contrib import TRPO

    from airl_wrappers import AIRLCallback

    path = write_imitation_npz(tmp_path / "t.npz", pendulum_like([200, 200]), rews=False)
    airl = AIRLCallback(path)
    airl.init_callback(TRPO("MlpPolicy", "Pendulum-v1", n_steps=64, batch_size=64))
    assert not any(ep.terminated for ep in airl.demonstrations.episodes)
    assert airl.expert["terminated"].sum() == 0  # so h(s') is kept at the time limits


# ---------------------------------------------------------------- imitation's own files
FIXTURES = Path(__file__).resolve().parent / "fixtures" / "imitation"


@pytest.mark.parametrize(("name", "limit"), [("pendulum", 200), ("cartpole", 500)])
def test_files_written_by_imitation_itself_read_exactly(name: str, limit: int) -> None:
    """Made by imitation 1.0.1's rollout.rollout + serialize.save (make_imitation_fixtures.py)."""
    pytest.importorskip("pyarrow")
    expected = json.loads((FIXTURES / f"{name}.json").read_text())
    demos = load_demonstrations(FIXTURES / name)
    assert demos.metadata["source"] == "imitation-hf"
    assert len(demos) == len(expected["episodes"])
    for ep, want in zip(demos.episodes, expected["episodes"], strict=True):
        assert len(ep) == want["length"] and ep.rewards is not None
        assert float(ep.rewards.sum()) == pytest.approx(want["return"], rel=1e-6)
        np.testing.assert_array_equal(ep.obs[0], np.float32(want["first_obs"]))
        np.testing.assert_array_equal(ep.obs[-1], np.float32(want["last_obs"]))
    env = gym.make(expected["env_id"])
    demos.validate(env.observation_space, env.action_space)
    # imitation says terminal=True for all of them and saved no infos: a guess, marked so ...
    assert all(w["terminal"] for w in expected["episodes"]) and demos.metadata["unsure_ends"]
    # ... that the env's step limit settles: Pendulum's 200-step episodes were truncated,
    # CartPole's short ones really fell.
    resolved = resolve_time_limits(demos, limit)
    falls = name == "cartpole"
    assert [ep.terminated for ep in resolved.episodes] == [falls] * len(demos)
    assert [ep.truncated for ep in resolved.episodes] == [not falls] * len(demos)
