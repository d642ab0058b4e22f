"""Reward files: bit-identical round trips, and one clear error for every bad file."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from gymnasium import spaces

from airl_wrappers import RewardFileError, load_reward
from airl_wrappers import reward_file as rf
from airl_wrappers.reward_net import RewardNet, RewardNetConfig

OBS = spaces.Box(-np.inf, np.inf, (3,), np.float32)
ACT = spaces.Box(-2.0, 2.0, (1,), np.float32)


def make_net(state_only: bool = True) -> RewardNet:
    torch.manual_seed(1)
    cfg = RewardNetConfig(obs_dim=3, act_dim=1, state_only=state_only, gamma=0.95, g_hidden=(8,))
    return RewardNet(cfg, obs_mean=np.array([0.1, 0.2, 0.3]), obs_std=np.array([1.0, 2.0, 3.0]))


@pytest.fixture
def saved(tmp_path: Path) -> tuple[Path, RewardNet]:
    net = make_net(state_only=False)
    return rf.save_reward_file(tmp_path / "r.airl", net, OBS, ACT, {"note": "x"}), net


def test_round_trip_is_bit_identical(saved: tuple[Path, RewardNet]) -> None:
    path, net = saved
    reward = load_reward(path)
    obs = np.random.default_rng(0).normal(size=(50, 3)).astype(np.float32)
    acts = np.random.default_rng(1).uniform(-2, 2, size=(50, 1)).astype(np.float32)
    with torch.no_grad():
        expected = net.g(torch.from_numpy(obs), torch.from_numpy(acts)).numpy()
    np.testing.assert_array_equal(reward(obs, acts, obs), expected)
    assert reward.gamma == 0.95 and not reward.state_only
    assert reward.observation_space == OBS and reward.action_space == ACT
    assert reward.metadata["extra"] == {"note": "x"}
    assert reward.metadata["package_version"] == rf._package_version()  # who wrote it
    # single observations give a scalar
    assert np.asarray(reward(obs[0], acts[0])).shape == ()


def test_saving_twice_gives_identical_bytes(tmp_path: Path) -> None:
    a = rf.save_reward_file(tmp_path / "a", make_net(), OBS, ACT).read_bytes()
    b = rf.save_reward_file(tmp_path / "b", make_net(), OBS, ACT).read_bytes()
    assert a == b


@pytest.mark.parametrize("where", ["start", "header", "middle", "end"])
def test_any_changed_byte_is_caught(saved: tuple[Path, RewardNet], where: str) -> None:
    path, _ = saved
    blob = bytearray(path.read_bytes())
    header_end = 8 + int.from_bytes(blob[:8], "little")
    at = {
        "start": 9,
        "header": header_end - 3,
        "middle": (header_end + len(blob)) // 2,
        "end": len(blob) - 1,
    }[where]
    blob[at] ^= 0x01
    path.write_bytes(bytes(blob))
    with pytest.raises(RewardFileError, match=r"checksum mismatch|not an airl-wrappers"):
        load_reward(path)


def test_padding_whitespace_change_is_caught(saved: tuple[Path, RewardNet]) -> None:
    # A change JSON would still parse (a space turned into a tab) must not slip through.
    path, _ = saved
    blob = bytearray(path.read_bytes())
    at = blob.index(b", ") + 1 if b", " in blob else blob.index(b"{") + 1
    blob.insert(at, ord(" "))
    blob[:8] = (int.from_bytes(blob[:8], "little") + 1).to_bytes(8, "little")
    path.write_bytes(bytes(blob))
    with pytest.raises(RewardFileError, match="checksum mismatch"):
        load_reward(path)


@pytest.mark.parametrize("keep", [0, 5, 100, -1])
def test_truncated_file_gives_clear_error(saved: tuple[Path, RewardNet], keep: int) -> None:
    path, _ = saved
    blob = path.read_bytes()
    path.write_bytes(blob[:keep])
    with pytest.raises(RewardFileError, match="truncated|checksum mismatch"):
        load_reward(path)


def test_other_files_are_refused(tmp_path: Path) -> None:
    npz = tmp_path / "demos.npz"
    np.savez(npz, obs=np.zeros(3))
    with pytest.raises(RewardFileError, match="not an airl-wrappers reward file|truncated"):
        load_reward(npz)
    with pytest.raises(RewardFileError, match="no such file"):
        load_reward(tmp_path / "missing.airl")


def test_other_format_version_names_both_versions(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(rf, "FORMAT_VERSION", 7)
    path = rf.save_reward_file(tmp_path / "v7.airl", make_net(), OBS, ACT)
    monkeypatch.setattr(rf, "FORMAT_VERSION", 1)
    with pytest.raises(RewardFileError) as error:
        load_reward(path)
    version = rf._package_version()
    assert str(error.value) == (
        f"reward file {path}: format version 7, written by airl-wrappers {version}; this "
        f"airl-wrappers ({version}) reads format version 1. Install the airl-wrappers version "
        "that wrote it."
    )


def test_no_temporary_files_left_behind(tmp_path: Path) -> None:
    rf.save_reward_file(tmp_path / "r.airl", make_net(), OBS, ACT)
    assert [p.name for p in tmp_path.iterdir()] == ["r.airl"]


def test_the_absorbing_reward_survives_the_round_trip(tmp_path: Path) -> None:
    cfg = RewardNetConfig(obs_dim=3, act_dim=1, gamma=0.95, absorbing=True)
    net = RewardNet(cfg)
    assert net.absorbing_logit is not None
    with torch.no_grad():
        net.absorbing_logit.fill_(0.5)
    loaded = load_reward(rf.save_reward_file(tmp_path / "a.airl", net, OBS, ACT))
    assert loaded.net.config.absorbing
    assert loaded.absorbing_value == pytest.approx(0.95 * 0.5 / 0.05)
    plain = load_reward(rf.save_reward_file(tmp_path / "p.airl", make_net(), OBS, ACT))
    assert plain.absorbing_value == 0.0


def test_a_state_action_reward_names_missing_or_miscounted_actions(
    saved: tuple[Path, RewardNet],
) -> None:
    reward, obs = load_reward(saved[0]), np.zeros((3, 3), np.float32)
    with pytest.raises(ValueError, match="^this reward is state-action: pass the actions too$"):
        reward(obs)
    with pytest.raises(ValueError, match="^2 actions for 3 observations$"):
        reward(obs, np.zeros((2, 1), np.float32))


def test_each_bad_file_gets_its_whole_message(saved: tuple[Path, RewardNet]) -> None:
    # The message names the file, the problem and the fix, word for word.
    path, _ = saved
    blob = path.read_bytes()
    header_len = int.from_bytes(blob[:8], "little")
    resave = "Re-save it with AIRLCallback.save_reward()."
    other = "Pass a file written by AIRLCallback.save_reward()."
    stored = rf.read_reward_file(path)[0]["sha256"]
    cases = {
        b"": "only 0 bytes, the file is truncated. " + resave,
        blob[:7]: "only 7 bytes, the file is truncated. " + resave,
        # 8 bytes: a whole length field and nothing after it, so no JSON header.
        blob[:8]: "not an airl-wrappers reward file (no safetensors header). " + other,
        b"PK\x03\x04" + bytes(20): "not an airl-wrappers reward file (no safetensors header). "
        + other,
        blob[: 8 + header_len]: "checksum mismatch: the file was truncated, corrupted or "
        "edited after it was written. " + resave,
        blob[: 8 + header_len - 1]: f"the file is truncated ({8 + header_len - 1} bytes, header "
        f"alone needs {8 + header_len}). " + resave,
        blob.replace(stored.encode(), b"0" * 64): "checksum mismatch: the file was truncated, "
        "corrupted or edited after it was written. " + resave,
    }
    for content, message in cases.items():
        path.write_bytes(content)
        with pytest.raises(RewardFileError) as error:
            rf.read_reward_file(path)
        assert str(error.value) == f"reward file {path}: {message}"
    path.write_bytes((5).to_bytes(8, "little") + b"{abcd")  # a header that is not JSON
    with pytest.raises(RewardFileError) as error:
        rf.read_reward_file(path)
    text = str(error.value)
    assert text.startswith(f"reward file {path}: not an airl-wrappers reward file (unreadable ")
    assert text.endswith(f"). {other}")
    path.unlink()
    with pytest.raises(RewardFileError) as error:
        rf.read_reward_file(path)
    assert str(error.value) == f"reward file {path}: no such file. Check the path."


def test_headers_that_are_not_ours_get_their_whole_message(tmp_path: Path) -> None:
    from safetensors.numpy import save

    def message(meta: dict[str, object]) -> str:
        path = tmp_path / "x.airl"
        path.write_bytes(save({"w": np.zeros(2, np.float32)}, {rf._META_KEY: json.dumps(meta)}))
        with pytest.raises(RewardFileError) as error:
            rf.read_reward_file(path)
        prefix = f"reward file {path}: "
        assert str(error.value).startswith(prefix)
        return str(error.value)[len(prefix) :]

    other = "Pass a file written by AIRLCallback.save_reward()."
    assert message({"format": "npz"}) == (
        f"not an airl-wrappers reward file (format 'npz'). {other}"
    )
    resave = "Re-save it with AIRLCallback.save_reward()."
    assert message({"format": rf.FORMAT}) == f"its checksum is missing. {resave}"
    wrong = "checksum mismatch: the file was truncated, corrupted or edited after it was written"
    assert message({"format": rf.FORMAT, "sha256": "ab" * 32}) == f"{wrong}. {resave}"


def test_f_of_one_observation_is_one_number_and_the_weights_are_frozen(
    saved: tuple[Path, RewardNet],
) -> None:
    reward = load_reward(saved[0])
    obs, next_obs = np.full((2, 3), 0.3, np.float32), np.full((2, 3), -0.2, np.float32)
    acts = np.zeros((2, 1), np.float32)
    batch = reward.f(obs, acts, next_obs, np.array([False, True]))
    one = reward.f(obs[1], acts[1], next_obs[1], np.array([True]))
    assert np.ndim(one) == 0 and float(one) == pytest.approx(float(batch[1]))
    assert batch[0] != pytest.approx(batch[1])  # the termination zeroes h(s′) in row 1 only
    assert not any(p.requires_grad for p in reward.net.parameters())


def test_weights_that_do_not_match_the_config_name_the_problem_and_the_fix(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # A valid checksum over a config that promises an absorbing state the weights lack: only
    # a strict load notices the missing tensor.
    real = RewardNetConfig.to_dict
    monkeypatch.setattr(RewardNetConfig, "to_dict", lambda self: real(self) | {"absorbing": True})
    path = rf.save_reward_file(tmp_path / "odd.airl", make_net(), OBS, ACT)
    monkeypatch.undo()
    with pytest.raises(RewardFileError) as error:
        load_reward(path)
    text = str(error.value)
    assert text.startswith(f"reward file {path}: its contents do not form a reward model (")
    assert "absorbing_logit" in text
    assert text.endswith("). Re-save it with AIRLCallback.save_reward().")


def test_h_is_the_networks_potential_for_a_batch_and_for_one_observation(
    saved: tuple[Path, RewardNet],
) -> None:
    path, net = saved
    reward = load_reward(path)
    obs = np.array([[0.3, -1.0, 2.0], [1.5, 0.0, -0.5]], np.float32)
    with torch.no_grad():
        expected = net.h(torch.as_tensor(obs)).numpy()
    np.testing.assert_allclose(reward.h(obs), expected, rtol=1e-6)
    assert np.ndim(reward.h(obs[1])) == 0
    assert float(reward.h(obs[1])) == pytest.approx(float(expected[1]), rel=1e-6)


def test_every_non_finite_weight_is_named(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    net = make_net()
    with torch.no_grad():
        net.g_net[0].bias.fill_(float("nan"))  # type: ignore[operator]
        net.h_net[0].bias.fill_(float("inf"))  # type: ignore[operator]
    monkeypatch.setattr(rf, "require_finite", lambda *args: None)  # as an unchecked writer would
    path = rf.save_reward_file(tmp_path / "bad.airl", net, OBS, ACT)
    monkeypatch.undo()
    with pytest.raises(
        RewardFileError, match=r"NaN or infinity \(g_net\.0\.bias, h_net\.0\.bias\)"
    ):
        load_reward(path)


def test_observations_of_another_shape_are_refused_by_name(saved: tuple[Path, RewardNet]) -> None:
    reward = load_reward(saved[0])
    with pytest.raises(ValueError) as error:
        reward.g(np.zeros((2, 5), np.float32), np.zeros((2, 1), np.float32))
    assert str(error.value) == (
        f"observations of shape (2, 5) do not fit the reward's observation space {OBS} "
        "(one or a batch)"
    )
