"""The ``airl-wrappers`` CLI end to end on Pendulum-v1 with tiny budgets.

One module-scoped ``train`` run (256 steps, TRPO with 64-step rollouts) feeds the tests of the
other subcommands; every run goes through ``main([...])`` except the checks of the installed
script itself.
"""

from __future__ import annotations

import csv
import json
import math
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import A2C

from airl_wrappers import Demonstrations, cli_plot, load_reward
from airl_wrappers import cli as cli_module
from airl_wrappers.cli import main
from airl_wrappers.data import demos_path
from airl_wrappers.reward_file import save_reward_file
from airl_wrappers.reward_net import RewardNet, RewardNetConfig
from tests.conftest import constant_pendulum_reward

ENV = "Pendulum-v1"
SUBCOMMANDS = ("collect", "train", "transfer", "evaluate", "plot", "inspect")
# 4 rollouts of 64 steps on one env: one 200-step episode ends, so ep_rew_mean is logged.
TINY = ["--steps", "256", "--algo-kwargs", '{"n_steps": 64, "batch_size": 64}', "--no-progress"]
# Pendulum's true reward per step lies in [-(π² + 0.1·8² + 0.001·2²), 0], 200 steps an episode.
TRUE_RETURN_RANGE = (-200 * (math.pi**2 + 6.4 + 0.004), 0.0)
# What the constant reward file below pays per step: a logged return of 200 × this is the
# learned one, anything in TRUE_RETURN_RANGE the true one.
CONSTANT_REWARD = 50.0


def script() -> list[str]:
    """The installed console script, or the module when the venv has no script yet."""
    exe = shutil.which("airl-wrappers", path=str(Path(sys.executable).parent))
    return [exe] if exe else [sys.executable, "-m", "airl_wrappers.cli"]


def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


def logged(rows: list[dict[str, str]], key: str) -> list[float]:
    return [float(r[key]) for r in rows if r.get(key)]


@pytest.fixture(scope="module", autouse=True)
def one_torch_thread() -> Iterator[None]:
    """Tiny networks run fastest on one thread, and a busy machine makes two spin."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("cli") / "airl"
    # no --policy-reward: the CLI takes AIRLCallback's default
    args = [
        "train",
        ENV,
        str(demos_path(ENV)),
        *TINY,
        "--save-reward-every",
        "2",
        "--out",
        str(out),
    ]
    assert main(args) == 0
    return out


@pytest.fixture(scope="module")
def transferred(trained: Path) -> tuple[Path, str]:
    out = trained.parent / "transfer"
    args = ["transfer", str(trained / "reward.airl"), ENV, *TINY, "--eval-episodes", "2"]
    return out, _run_capturing(args + ["--out", str(out)])


def _run_capturing(args: list[str]) -> str:
    """Run ``main`` and return what it printed (the module fixtures cannot use capsys)."""
    import contextlib
    import io

    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        assert main(args) == 0
    return buffer.getvalue()


def test_help_lists_the_six_subcommands() -> None:
    result = subprocess.run([*script(), "--help"], capture_output=True, text=True, check=True)
    for name in SUBCOMMANDS:
        assert f"    {name} " in result.stdout


@pytest.mark.parametrize("name", SUBCOMMANDS)
def test_every_subcommand_has_help(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main([name, "--help"])
    assert exit_info.value.code == 0
    assert capsys.readouterr().out.startswith(f"usage: airl-wrappers {name}")


def test_train_writes_reward_policy_and_progress(trained: Path) -> None:
    reward = load_reward(trained / "reward.airl")
    assert reward.state_only and reward.metadata["extra"]["policy_reward"] == "g"
    assert reward.metadata["extra"]["rounds"] == 4  # one per 64-step rollout
    snapshots = sorted(p.name for p in trained.glob("reward-round*.airl"))
    assert snapshots == ["reward-round00002.airl", "reward-round00004.airl"]
    assert load_reward(trained / snapshots[0]).metadata["extra"]["rounds"] == 2
    obs = Demonstrations.load(demos_path(ENV)).episodes[0].obs
    assert np.isfinite(reward(obs)).all()
    rows = read_csv(trained / "progress.csv")
    assert logged(rows, "time/total_timesteps") == [64, 128, 192, 256]
    assert all(math.isfinite(x) for x in logged(rows, "airl/disc_loss"))
    (ret,) = logged(rows, "rollout/ep_rew_mean")  # the true return of the one finished episode
    assert TRUE_RETURN_RANGE[0] <= ret <= TRUE_RETURN_RANGE[1]
    policy = cli_module.ALGOS["trpo"].load(trained / "policy.zip")
    assert policy.n_steps == 64


def test_train_with_a2c(tmp_path: Path) -> None:
    args = ["train", ENV, str(demos_path(ENV)), "--algo", "a2c", "--steps", "64", "--no-progress"]
    assert main([*args, "--algo-kwargs", '{"n_steps": 16}', "--out", str(tmp_path)]) == 0
    assert load_reward(tmp_path / "reward.airl").metadata["extra"]["rounds"] == 4  # 64 / 16
    assert isinstance(cli_module.ALGOS["a2c"].load(tmp_path / "policy.zip"), A2C)


def test_train_state_action_reward(tmp_path: Path) -> None:
    args = ["train", ENV, str(demos_path(ENV)), "--state-action", "--entropy-weight", "0.3"]
    args += ["--steps", "64", "--algo-kwargs", '{"n_steps": 64, "batch_size": 64}', "--no-progress"]
    assert main([*args, "--out", str(tmp_path)]) == 0
    reward = load_reward(tmp_path / "reward.airl")
    assert not reward.state_only and reward.metadata["extra"]["entropy_weight"] == 0.3
    obs = np.zeros((2, 3), np.float32)
    assert not np.allclose(*[reward(obs[:1], np.array([[a]], np.float32)) for a in (-2, 2)])


def constant_reward(path: Path) -> Path:
    """A Pendulum reward file whose g is CONSTANT_REWARD everywhere."""
    return constant_pendulum_reward(path, CONSTANT_REWARD)


def test_transfer_logs_and_prints_the_true_return_not_the_learned_one(tmp_path: Path) -> None:
    # With a reward of +50 a step, a learned return would be +10000; the true one is below 0.
    reward = constant_reward(tmp_path / "constant.airl")
    args = ["transfer", str(reward), ENV, *TINY, "--eval-episodes", "2", "--out", str(tmp_path)]
    line = _run_capturing(args).strip().splitlines()[-1]
    mean = float(line.rsplit(": ", 1)[1].split(" ± ")[0])
    (logged_return,) = logged(read_csv(tmp_path / "progress.csv"), "rollout/ep_rew_mean")
    for value in (mean, logged_return):
        assert TRUE_RETURN_RANGE[0] <= value < 0, value
    # and the file does pay +50 a step, so the check above tells the two returns apart
    assert load_reward(reward)(np.zeros((1, 3), np.float32)) == pytest.approx(CONSTANT_REWARD)


def test_transfer_trains_on_the_learned_reward_and_scores_truly(
    transferred: tuple[Path, str],
) -> None:
    out, printed = transferred
    assert (out / "policy.zip").is_file()
    line = printed.strip().splitlines()[-1]
    assert line.startswith(f"true return on {ENV} over 2 episodes: ")
    mean, std = (float(x) for x in line.rsplit(": ", 1)[1].split(" ± "))
    assert TRUE_RETURN_RANGE[0] <= mean <= 0 and std >= 0
    # Monitor sits below LearnedRewardWrapper, so the logged return is the true one too.
    (ret,) = logged(read_csv(out / "progress.csv"), "rollout/ep_rew_mean")
    assert TRUE_RETURN_RANGE[0] <= ret <= TRUE_RETURN_RANGE[1]


def test_evaluate_json_is_finite_and_seeded(
    trained: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["evaluate", str(trained / "policy.zip"), ENV, "--episodes", "2", "--json"]
    results = []
    for _ in range(2):
        assert main(args) == 0
        results.append(json.loads(capsys.readouterr().out))
    assert results[0] == results[1]  # same --seed, same episodes
    assert results[0]["episodes"] == 2 and results[0]["env"] == ENV
    assert TRUE_RETURN_RANGE[0] <= results[0]["mean"] <= 0 and results[0]["std"] >= 0


def test_collect_records_the_models_demonstrations(trained: Path, tmp_path: Path) -> None:
    out = tmp_path / "demos.npz"
    args = ["collect", str(trained / "policy.zip"), ENV, "--episodes", "2", "--seed", "3"]
    printed = _run_capturing([*args, "--no-progress", "--out", str(out)])
    demos = Demonstrations.load(out)
    assert len(demos) == 2 and demos.n_transitions == 400
    assert np.isfinite(demos.returns()).all()
    assert f"{demos.returns().mean():.1f} ± {demos.returns().std():.1f}" in printed
    demos.validate(gym.make(ENV).observation_space, gym.make(ENV).action_space)


@pytest.fixture
def figures(monkeypatch: pytest.MonkeyPatch) -> Iterator[list[Any]]:
    """The figures the plot command saves, kept open so that a test can read what they show."""
    saved: list[Any] = []

    def keep(fig: Any, out: Path) -> Path:
        saved.append(fig)
        fig.savefig(out, dpi=20)
        return out

    monkeypatch.setattr(cli_plot, "save_figure", keep)
    yield saved
    for fig in saved:
        cli_plot.pyplot().close(fig)


def test_plot_learning_curves(
    trained: Path, transferred: tuple[Path, str], tmp_path: Path, figures: list[Any]
) -> None:
    out = tmp_path / "curves.png"
    progress = transferred[0] / "progress.csv"
    assert main(["plot", str(trained), str(progress), "--out", str(out)]) == 0
    assert out.stat().st_size > 0
    (fig,) = figures
    returns, losses = fig.axes[0], fig.axes[1]  # the second panel: only the AIRL run has a loss
    for line, source in zip(returns.lines, (trained / "progress.csv", progress), strict=True):
        rows = [r for r in read_csv(source) if r["rollout/ep_rew_mean"]]
        expected = [
            [float(r[k]) for k in ("time/total_timesteps", "rollout/ep_rew_mean")] for r in rows
        ]
        np.testing.assert_allclose(line.get_xydata(), expected)
    curve = losses.lines[0].get_xydata()
    np.testing.assert_allclose(
        curve[:, 1], logged(read_csv(trained / "progress.csv"), "airl/disc_loss")
    )


def _maze_reward(path: Path) -> Path:
    env = gym.make("airl_wrappers/PointMazeTrain-v0")
    torch.manual_seed(0)
    net = RewardNet(RewardNetConfig(2, 2, True, 0.99, (8,), (8,)))
    return save_reward_file(path, net, env.observation_space, env.action_space)


def test_plot_learning_curves_from_monitor_files(tmp_path: Path, figures: list[Any]) -> None:
    # What a plain script leaves with make_vec_env(..., monitor_dir=...): one file per env.
    from stable_baselines3.common.env_util import make_vec_env

    venv = make_vec_env(ENV, n_envs=2, seed=0, monitor_dir=str(tmp_path / "run"))
    venv.reset()
    for _ in range(450):  # two 200-step episodes per env
        venv.step(np.zeros((2, 1), np.float32))
    venv.close()
    out = tmp_path / "curves.png"
    assert main(["plot", str(tmp_path / "run"), "--out", str(out)]) == 0
    (fig,) = figures
    ((steps, returns),) = [line.get_xydata().T for line in fig.axes[0].lines]
    monitors = [
        np.loadtxt(f, delimiter=",", skiprows=2, ndmin=2) for f in (tmp_path / "run").glob("*.csv")
    ]
    episodes = np.concatenate(monitors)  # r, l, t
    assert steps.tolist() == [200, 400, 600, 800] and len(fig.axes) == 1  # no loss panel
    np.testing.assert_allclose(sorted(returns), sorted(episodes[:, 0]))


def test_plot_reward_heat_map(tmp_path: Path, figures: list[Any]) -> None:
    pytest.importorskip("mujoco")
    reward = _maze_reward(tmp_path / "maze.airl")
    out = tmp_path / "maze.png"
    args = ["plot", "--reward", str(reward), "--env", "airl_wrappers/PointMazeTrain-v0"]
    assert main([*args, "--resolution", "20", "--out", str(out)]) == 0
    assert out.stat().st_size > 0
    (fig,) = figures
    g_image = fig.axes[0].images[0]
    x0, x1, y0, y1 = g_image.get_extent()
    shown = np.asarray(g_image.get_array())
    loaded = load_reward(reward)
    # origin="lower": row 0 is y0, column -1 is x1; each pixel is g at that point
    corners = np.array([[x0, y0], [x1, y0], [x0, y1]], np.float32)
    np.testing.assert_allclose(
        [shown[0, 0], shown[0, -1], shown[-1, 0]], loaded.g(corners), rtol=1e-5
    )
    space = gym.make("airl_wrappers/PointMazeTrain-v0").observation_space
    assert (x0, x1, y0, y1) == pytest.approx(
        (space.low[0], space.high[0], space.low[1], space.high[1])
    )
    h_shown = np.asarray(fig.axes[1].images[0].get_array())  # the second panel: h
    np.testing.assert_allclose(h_shown[0, 0], loaded.h(corners[:1])[0], rtol=1e-5)


def test_inspect_prints_metadata_and_checksum(
    trained: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["inspect", str(trained / "reward.airl")]) == 0
    out = capsys.readouterr().out
    assert out.strip().endswith("checksum OK")
    for expected in ("state_only:        True", "gamma:             0.99", '"env_id": "Pendulum'):
        assert expected in out
    assert main(["inspect", str(trained / "reward.airl"), "--json"]) == 0
    meta = json.loads(capsys.readouterr().out)
    assert meta["config"]["obs_dim"] == 3 and len(meta["sha256"]) == 64


def test_inspect_compares_with_a_reference_reward(
    trained: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from airl_wrappers.data import demos_path

    reward = str(trained / "reward.airl")
    coverage = str(demos_path("Pendulum-v1"))
    assert main(["inspect", reward, "--reference", reward, "--coverage", coverage]) == 0
    out = capsys.readouterr().out
    assert "EPIC distance:     0.0000" in out and "Pearson r:         1.0000" in out
    assert main(["inspect", reward, "--reference", reward]) == 2
    assert "needs --coverage" in capsys.readouterr().err


def test_inspect_tampered_file_exits_1(
    trained: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blob = bytearray((trained / "reward.airl").read_bytes())
    blob[-3] ^= 1  # one bit of one weight
    tampered = tmp_path / "tampered.airl"
    tampered.write_bytes(bytes(blob))
    assert main(["inspect", str(tampered)]) == 1
    assert "checksum mismatch" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["train", ENV, "missing.npz", "--out", "{tmp}/x"], "missing.npz does not exist"),
        (["transfer", "{reward}", "NoSuchEnv-v0", "--out", "{tmp}/x"], "doesn't exist"),
        (["transfer", "{reward}", "CartPole-v1", "--out", "{tmp}/x"], "space differs"),
        (["transfer", "{corrupt}", ENV, "--out", "{tmp}/x"], "checksum mismatch"),
        (["evaluate", "{policy}", "MountainCarContinuous-v0"], "does not fit"),
        (["evaluate", "{policy}", ENV, "--algo", "sac"], "is --algo right?"),
        (["evaluate", "{tmp}/none.zip", ENV], "none.zip does not exist"),
        (["train", ENV, "{demos}", "--out", "{tmp}/x", "--algo-kwargs", "{{"], "not valid JSON"),
        (["train", ENV, "{demos}", "--out", "{tmp}/x", "--airl-kwargs", '{{"x": 1}}'], "'x'"),
        (["plot", "--reward", "{reward}", "--out", "{tmp}/p.png"], "2-D Box"),
        (["plot", "{tmp}", "--out", "{tmp}/p.png"], "no progress.csv"),
        (["inspect", "{tmp}/none.airl"], "none.airl does not exist"),
    ],
)
def test_bad_input_exits_2_with_one_line(
    args: list[str],
    message: str,
    trained: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    corrupt = tmp_path / "corrupt.airl"
    corrupt.write_bytes((trained / "reward.airl").read_bytes()[:-1] + b"\x00")
    paths = {
        "tmp": tmp_path,
        "reward": trained / "reward.airl",
        "policy": trained / "policy.zip",
        "corrupt": corrupt,
        "demos": demos_path(ENV),
    }
    assert main([a.format(**paths) for a in args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith(f"airl-wrappers {args[0]}: error: ") and message in err[-1]
    assert not any("Traceback" in line for line in err)


def test_script_exit_status_and_stderr(tmp_path: Path) -> None:
    result = subprocess.run(
        [*script(), "inspect", str(tmp_path / "none.airl")], capture_output=True, text=True
    )
    assert result.returncode == 2 and result.stdout == ""
    assert result.stderr.strip().count("\n") == 0 and "does not exist" in result.stderr


def test_missing_optional_packages_are_named(
    trained: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib -> ImportError
    assert main(["plot", str(trained), "--out", str(tmp_path / "p.png")]) == 2
    assert "airl-wrappers[plot]" in capsys.readouterr().err
    monkeypatch.setattr(cli_module, "find_spec", lambda name: None)
    args = ["train", ENV, str(demos_path(ENV)), "--out", str(tmp_path), "--tensorboard", "tb"]
    assert main(args) == 2
    assert "pip install tensorboard" in capsys.readouterr().err


def test_plot_reward_needs_limits_for_an_unbounded_box(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], figures: list[Any]
) -> None:
    box = gym.spaces.Box(-np.inf, np.inf, (2,), np.float32)
    net = RewardNet(RewardNetConfig(2, 1, True, 0.9))
    reward = save_reward_file(tmp_path / "r.airl", net, box, gym.spaces.Discrete(3))
    out = tmp_path / "r.png"
    assert main(["plot", "--reward", str(reward), "--out", str(out)]) == 2
    assert "pass --xlim" in capsys.readouterr().err and not out.exists()
    limits = ["--xlim", "-1", "1", "--ylim", "0", "2", "--resolution", "10"]
    assert main(["plot", "--reward", str(reward), *limits, "--out", str(out)]) == 0
    (fig,) = figures  # the limits given are the limits drawn
    assert fig.axes[0].images[0].get_extent() == [-1, 1, 0, 2]
