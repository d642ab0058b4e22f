"""What the benchmark scripts share: resumable TRPO runs, true-return evaluation, curves, results.

A work directory holds one benchmark at one setting::

    WORKDIR/settings.json              what the runs were made with (a rerun must match)
    WORKDIR/results.json               finished (method, seed) pairs: a rerun skips them
    WORKDIR/<method>/seed<k>/<phase>/  model.zip, airl-<steps>.pt, vecnorm-<steps>.npz, curve.csv

A phase (one ``learn``) checkpoints at the start of a rollout, the one point where the policy
update of the previous rollout is done and nothing of the next has happened, so the model and
the AIRL state agree; the step count in the file names ties the files together. A rerun resumes
from the last checkpoint with fresh environments (close to, not bit-for-bit, an unbroken run).
"""

from __future__ import annotations

import argparse
import inspect
import io
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from sb3_contrib import TRPO
from stable_baselines3 import A2C, PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.vec_env import VecEnv, VecNormalize
from torch import nn
from tqdm.auto import tqdm

from airl_wrappers import AIRLCallback, LearnedRewardWrapper, snapshot_path
from airl_wrappers.atomic import atomic_write_bytes
from airl_wrappers.cli_parser import positive_int
from airl_wrappers.obs_scaling import OBS_SCALINGS
from airl_wrappers.replay import REPLAYS

Record = dict[str, Any]  # one finished (method, seed): "return", "steps", ...
# App. D: a two-layer, 32-unit ReLU Gaussian policy for every method (it gives no critic).
POLICY_KWARGS: dict[str, Any] = {
    "net_arch": {"pi": [32, 32], "vf": [64, 64]},
    "activation_fn": nn.ReLU,
}
# App. D's TRPO batch of 10000 steps on MuJoCo. The paper gives no critic settings: 20 passes
# in minibatches of 1000, and SB3's defaults otherwise (KL step 0.01, as rllab's TRPO).
MUJOCO_TRPO: dict[str, Any] = {
    "n_steps": 10_000,
    "batch_size": 1000,
    "gamma": 0.99,
    "gae_lambda": 0.95,
    "n_critic_updates": 20,
    "policy_kwargs": POLICY_KWARGS,
}
CURVE_HEADER = "steps,return,episodes\n"
# rl-zoo3's tuned PPO for Pendulum-v1 (hyperparams/ppo.yml): (envs, keyword arguments). It
# is the PPO row's learner in both phases; SB3's default PPO does not swing Pendulum up.
ZOO_PPO: dict[str, tuple[int, dict[str, Any]]] = {
    "Pendulum-v1": (
        4,
        {
            "n_steps": 1024,
            "gae_lambda": 0.95,
            "gamma": 0.9,
            "n_epochs": 10,
            "ent_coef": 0.0,
            "learning_rate": 1e-3,
            "clip_range": 0.2,
            "use_sde": True,
            "sde_sample_freq": 4,
        },
    ),
}
# The learners a phase can use: the on-policy algorithms AIRLCallback works with.
# SAC only re-optimises a learned reward (Rethinking-AIRL's finding: an entropy-regularised
# off-policy learner transfers AIRL rewards better); its replay buffer is not checkpointed,
# so a resumed SAC phase starts with an empty one.
LEARNERS: dict[str, type[BaseAlgorithm]] = {"trpo": TRPO, "ppo": PPO, "a2c": A2C, "sac": SAC}


def hidden_sizes(text: str) -> tuple[int, ...]:
    """argparse type: ``"32,32"`` -> (32, 32); ``"linear"`` or ``""`` -> () (a linear g)."""
    if text.strip().lower() in ("", "linear"):
        return ()
    try:
        return tuple(positive_int(part) for part in text.split(","))
    except (ValueError, argparse.ArgumentTypeError) as err:
        raise argparse.ArgumentTypeError(f"expected widths like 32,32, got {text!r}") from err


def add_common_flags(parser: argparse.ArgumentParser) -> None:
    """Flags both benchmarks take; ``None`` means the per-env default of the script's table."""
    add = parser.add_argument
    add("--policy-reward", choices=("f", "g"), help="AIRL policy reward: f or g, minus α log π")
    add("--entropy-weight", type=float, help="α in f − α log π (App. D: 0.1, point mass 1.0)")
    add("--g-hidden", type=hidden_sizes, help="widths of g, e.g. 32,32, or linear (App. D)")
    add("--disc-weight-decay", type=float, help="L2 penalty on g and h (default 0)")
    add("--obs-scaling", choices=OBS_SCALINGS, help="how the reward model scales observations")
    add("--disc-updates", type=disc_updates, help="steps per rollout, or auto (from the ratio)")
    add("--disc-sample-ratio", type=float, help="with --disc-updates auto: samples per env step")
    add("--disc-batch-size", type=positive_int, help="expert and policy rows per step, each")
    add("--disc-grad-penalty", type=float, help="λ of the gradient penalty on the logit")
    add("--disc-grad-penalty-every", type=positive_int, help="the penalty on every k-th step")
    add("--disc-log-pi-floor", type=float, help="lowest log π a dimension in the logit")
    add("--replay-current-share", type=float, help="share of each batch from the newest rollout")
    add("--replay", choices=REPLAYS, help="last K rollouts, or a uniform sample")
    add("--replay-iterations", type=positive_int, help="rollouts the replay holds (K)")
    add("--log-pi", choices=("clipped", "sampled"), help="log π of the executed or sampled action")
    add("--absorbing-weight", choices=("episode", "horizon"), help="weight of absorbing rows")
    add("--absorbing-log-pi", choices=("zero", "mean"), help="log π of the absorbing action")
    add("--absorbing-lr-scale", type=float, help="r_abs's learning rate over disc_lr")
    add("--n-steps", type=positive_int, help="TRPO steps per env per update (batch / envs)")
    add(
        "--snapshot-every",
        type=positive_int,
        metavar="N",
        help="also save the reward every N rounds (reward-roundNNNNN.airl beside reward.airl)",
    )
    add("--eval-episodes", type=positive_int, default=20, help="episodes per final score")
    add("--checkpoints", type=positive_int, default=10, help="checkpoints per training phase")
    add("--out", type=Path, default=Path("docs/results"), help="summary, curves and figure")
    add("--workdir", type=Path, help="checkpoints (default runs/benchmarks/<name>-<hash>)")
    add("--threads", type=positive_int, default=1, help="torch threads (small nets: 1)")
    add("--no-progress", action="store_true", help="no SB3 progress bars")


# What every imitation and transfer AIRL run passes besides its grid's settings: App. D's
# replay of 20 rollouts (its flag, where given, overrides it).
FIXED_AIRL_KWARGS: dict[str, Any] = {"replay_iterations": 20}

# AIRLCallback arguments that the benchmarks take as flags (see add_common_flags).
AIRL_FLAGS = (
    "disc_weight_decay",
    "obs_scaling",
    "disc_updates",
    "disc_sample_ratio",
    "disc_batch_size",
    "disc_grad_penalty",
    "disc_grad_penalty_every",
    "disc_log_pi_floor",
    "replay_current_share",
    "replay",
    "replay_iterations",
    "log_pi",
    "absorbing_weight",
    "absorbing_log_pi",
    "absorbing_lr_scale",
)


def optional_airl_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    """AIRLCallback arguments of the discriminator flags given on the command line.

    They go into a grid's settings and into every AIRL run alike. A flag left out is left out
    of both, so the grids run before it existed keep their settings hash.
    """
    given = {name: getattr(args, name, None) for name in AIRL_FLAGS}
    # --disc-updates auto is None inside the callback: spelled out here, so that "not given"
    # stays None. (obs_scaling's "auto" is a value of the callback's own.)
    return {
        key: (None if key == "disc_updates" and v == "auto" else v)
        for key, v in given.items()
        if v is not None
    }


def override_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    """For scripts that run the package defaults: every AIRLCallback flag given, discriminator
    and policy-reward flags alike, each overriding one default (none given: the defaults)."""
    overrides = optional_airl_kwargs(args)
    for name in ("policy_reward", "entropy_weight", "g_hidden"):
        if getattr(args, name) is not None:
            overrides[name] = getattr(args, name)
    return overrides


def snapshot_kwargs(args: argparse.Namespace, reward: Path) -> dict[str, Any]:
    """AIRLCallback arguments that save ``reward``'s snapshots every ``--snapshot-every`` rounds.
    Saving changes nothing a run computes, so they are no setting of a grid."""
    if not args.snapshot_every:
        return {}
    return {"save_reward_every": args.snapshot_every, "save_reward_path": str(reward)}


def add_reopt_round(parser: argparse.ArgumentParser) -> None:
    """``--reopt-round R``, for scripts that re-optimise in the same run: the snapshot of round R
    (saved by ``--snapshot-every``), not the final reward; ``check_reopt_round`` checks it."""
    parser.add_argument(
        "--reopt-round",
        type=positive_int,
        help="re-optimise the reward snapshot of this round, not the final reward "
        "(a multiple of --snapshot-every)",
    )


def check_reopt_round(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """A usage error unless ``--reopt-round`` names a round that ``--snapshot-every`` saves."""
    if args.reopt_round and (not args.snapshot_every or args.reopt_round % args.snapshot_every):
        parser.error("--reopt-round needs a --snapshot-every that divides it")


def reopt_reward(args: argparse.Namespace, reward: Path) -> Path:
    """The file to re-optimise: ``reward``, or its snapshot of ``--reopt-round``."""
    return snapshot_path(reward, args.reopt_round) if args.reopt_round else reward


def package_defaults() -> dict[str, Any]:
    """AIRLCallback's keyword defaults (those that shape training; not paths or logging)."""
    skip = {"demonstrations", "seed", "save_reward_path", "save_reward_every", "verbose"}
    params = inspect.signature(AIRLCallback.__init__).parameters.values()
    return {p.name: p.default for p in params if p.name not in skip and p.default is not p.empty}


def disc_updates(text: str) -> int | str:
    """argparse type: a positive number of discriminator steps per rollout, or ``auto``."""
    return "auto" if text == "auto" else positive_int(text)


def with_n_steps(trpo: dict[str, Any], n_steps: int | None, n_envs: int) -> dict[str, Any]:
    """TRPO keyword arguments with another rollout length (``None``: unchanged)."""
    if n_steps is None:
        return trpo
    # SB3 takes the critic's minibatch from the rollout: it must not be the larger.
    return trpo | {
        "n_steps": n_steps,
        "batch_size": min(trpo.get("batch_size", 128), n_steps * n_envs),
    }


def add_sampled_demos_flag(parser: Any) -> None:
    """``--sampled-demos`` on a parser (or a group of one): the shipped set of sampled actions."""
    parser.add_argument(
        "--sampled-demos",
        action="store_true",
        help="the env's shipped set of sampled actions (ENV:sampled), and its return as the "
        "expert's, where the default set is deterministic",
    )


def no_demos_message(err: Exception, env_id: str, sampled: bool = False) -> str:
    """demos_path's error, plus how this checkout makes the demonstrations it lacks."""
    target = env_id + (":sampled --stochastic" if sampled else "")
    return f"{err}; in this checkout: python -m benchmarks.train_experts --env {target}"


def write_json(path: Path, data: Any) -> Path:
    """Write ``data`` as indented JSON, atomically (a crash never leaves half a file)."""
    return atomic_write_bytes(path, (json.dumps(data, indent=2, default=str) + "\n").encode())


# --- one training phase, resumable ------------------------------------------------------------
@dataclass
class Phase:
    """One learner's run (TRPO unless ``algo`` says otherwise): on ``env_id``'s true reward,
    with AIRL, or on a learned reward file. ``trpo`` holds the learner's keyword arguments."""

    env_id: str
    steps: int
    n_envs: int
    trpo: dict[str, Any]
    normalize: bool = False  # VecNormalize observations (never rewards: AIRL replaces them)
    airl: dict[str, Any] | None = None  # AIRLCallback keyword arguments
    reward: Path | None = None  # train on LearnedRewardWrapper(env, reward)
    shaped: bool = False  # with reward: pay f = g + γ·h(s') − h(s) instead of g
    reward_out: Path | None = None  # with airl: save the learned reward here when done
    checkpoints: int = 10
    progress: bool = True
    callbacks: list[BaseCallback] = field(default_factory=list)  # extra, e.g. a test's
    algo: str = "trpo"  # a key of LEARNERS


@dataclass
class Trained:
    """A trained model acting on raw observations (it applies its own normalisation)."""

    model: BaseAlgorithm
    vec_normalize: VecNormalize | None

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> tuple[np.ndarray, Any]:
        if self.vec_normalize is not None:
            obs = np.asarray(self.vec_normalize.normalize_obs(obs))
        return self.model.predict(obs, deterministic=deterministic)


class Checkpointer(BaseCallback):
    """Every ``every`` steps, at a rollout start: AIRL state, obs statistics, then the model."""

    def __init__(self, directory: Path, every: int, airl: AIRLCallback | None) -> None:
        super().__init__()
        self.directory, self.every, self.airl, self.last = directory, every, airl, 0

    def _init_callback(self) -> None:
        self.last = self.model.num_timesteps

    def _on_rollout_start(self) -> None:
        if self.model.num_timesteps - self.last >= self.every:
            self.save()

    def _on_step(self) -> bool:
        return True

    def save(self) -> None:
        steps, d = self.model.num_timesteps, self.directory
        if self.airl is not None:
            self.airl.save_checkpoint(d / f"airl-{steps}.pt")
        rms = getattr(self.model.get_vec_normalize_env(), "obs_rms", None)
        if rms is not None:  # an .npz, not VecNormalize.save: nothing pickled to read back
            buffer = io.BytesIO()
            np.savez(buffer, mean=rms.mean, var=rms.var, count=np.asarray(rms.count))
            atomic_write_bytes(d / f"vecnorm-{steps}.npz", buffer.getvalue())
        self.model.save(d / "model.tmp.zip")
        os.replace(d / "model.tmp.zip", d / "model.zip")  # written last: it names the step
        for stale in [*d.glob("airl-*.pt"), *d.glob("vecnorm-*.npz")]:
            if stale.stem.rsplit("-", 1)[-1] != str(steps):
                stale.unlink()
        self.last = steps


class CurveRecorder(BaseCallback):
    """At each rollout end, append (env steps, mean true return, episodes) to a CSV.

    The mean is over the episodes that ended in this rollout: the newest entries of
    ``model.ep_info_buffer``, where SB3's Monitor (below any reward wrapper) puts the true
    return. Averaging the whole 100-episode buffer instead would make the curve lag.
    """

    def __init__(self, path: Path) -> None:
        super().__init__()
        self.path, self.ended = path, 0

    def _init_callback(self) -> None:
        # Rows logged after the checkpoint we resume from will be logged again: drop them.
        keep = [row for row in read_curve(self.path) if row[0] <= self.model.num_timesteps]
        write_curve(self.path, keep)

    def _on_step(self) -> bool:
        self.ended += sum("episode" in info for info in self.locals["infos"])
        return True

    def _on_rollout_end(self) -> None:
        episodes = list(self.model.ep_info_buffer or [])[-self.ended :] if self.ended else []
        if episodes:
            mean = float(np.mean([ep["r"] for ep in episodes]))
            with self.path.open("a") as handle:
                handle.write(f"{self.model.num_timesteps},{mean!r},{len(episodes)}\n")
        self.ended = 0


def write_curve(path: Path, rows: list[tuple[int, float, int]]) -> None:
    """Write a curve CSV (what `read_curve` reads) atomically: (steps, return, episodes) rows."""
    lines = "".join(f"{steps},{ret!r},{n}\n" for steps, ret, n in rows)
    atomic_write_bytes(path, (CURVE_HEADER + lines).encode())


def read_curve(path: Path) -> list[tuple[int, float, int]]:
    """Rows of a curve CSV; a line cut short by a crash is skipped."""
    rows = []
    for line in path.read_text().splitlines()[1:] if path.is_file() else []:
        try:
            steps, ret, n = line.split(",")
            rows.append((int(steps), float(ret), int(n)))
        except ValueError:
            continue
    return rows


def restore_obs_rms(env: VecNormalize, stats_file: Path) -> None:
    """Load a checkpoint's observation statistics (``vecnorm-<steps>.npz``) into ``env``."""
    with np.load(stats_file, allow_pickle=False) as stats:
        rms: Any = env.obs_rms
        rms.mean, rms.var, rms.count = stats["mean"], stats["var"], float(stats["count"])


def load_finished(directory: Path, env_id: str, algo: str = "trpo") -> Trained:
    """A phase's saved policy (``model.zip``, and its observation statistics if it had any),
    to act on raw observations of ``env_id``, as ``train_phase`` returns a finished one."""
    model = LEARNERS[algo].load(directory / "model.zip", device="cpu")
    stats = directory / f"vecnorm-{model.num_timesteps}.npz"
    if not stats.is_file():
        return Trained(model, None)
    env = VecNormalize(make_vec_env(env_id, n_envs=1), norm_reward=False, training=False)
    restore_obs_rms(env, stats)
    return Trained(model, env)


def train_phase(directory: Path, phase: Phase, seed: int) -> Trained:
    """Train, resume, or (when finished) just load one phase; returns the trained policy."""
    directory.mkdir(parents=True, exist_ok=True)
    saved = directory / "model.zip"
    learner = LEARNERS[phase.algo]
    if phase.airl is not None and not issubclass(learner, OnPolicyAlgorithm):
        raise ValueError(f"AIRLCallback trains on-policy learners only, not {phase.algo}")
    model = learner.load(saved, device="cpu") if saved.is_file() else None
    done = 0 if model is None else model.num_timesteps
    wrapper: Any = LearnedRewardWrapper if phase.reward is not None else None
    env: VecEnv = make_vec_env(
        phase.env_id,
        n_envs=phase.n_envs,
        seed=seed + done,  # a resumed run does not replay the first run's starts
        wrapper_class=wrapper,
        wrapper_kwargs={"reward": str(phase.reward), "shaped": phase.shaped} if wrapper else None,
    )
    if phase.normalize:
        env = VecNormalize(env, norm_reward=False)
        if done:
            restore_obs_rms(env, directory / f"vecnorm-{done}.npz")
    airl = AIRLCallback(**phase.airl) if phase.airl is not None else None
    if model is None:
        model = learner("MlpPolicy", env, seed=seed, device="cpu", **phase.trpo)
    else:
        model.set_env(env)
        model.set_random_seed(seed + done)
        if done < phase.steps:
            if airl is not None:
                airl.load_checkpoint(directory / f"airl-{done}.pt")
            tqdm.write(f"resuming {directory} from {done} steps")
    if done < phase.steps:
        checkpointer = Checkpointer(directory, max(phase.steps // phase.checkpoints, 1), airl)
        callbacks: list[BaseCallback] = [airl] if airl is not None else []
        callbacks += [CurveRecorder(directory / "curve.csv"), checkpointer, *phase.callbacks]
        model.learn(
            phase.steps - done,
            callback=CallbackList(callbacks),
            reset_num_timesteps=False,
            progress_bar=phase.progress,
        )
        if airl is not None and phase.reward_out is not None:
            airl.save_reward(phase.reward_out)  # before the checkpoint that marks it done
        checkpointer.save()
    elif phase.reward_out is not None and not phase.reward_out.is_file():
        raise RuntimeError(f"{directory} is finished but {phase.reward_out} is missing")
    if isinstance(env, VecNormalize):
        env.training = False
        return Trained(model, env)
    return Trained(model, None)


# --- evaluation -------------------------------------------------------------------------------
class RandomPolicy:
    """Uniform random actions, with ``predict`` like an SB3 model."""

    def __init__(self, space: gym.Space[Any], seed: int) -> None:
        self.space = space
        self.space.seed(seed)

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> tuple[Any, None]:
        return self.space.sample(), None


def true_return(policy: Any, env_id: str, episodes: int, seed: int) -> tuple[float, float]:
    """Mean and std over ``episodes`` of the undiscounted true return, deterministic actions."""
    env, returns = gym.make(env_id), []
    for i in range(episodes):
        # Evaluation starts are seeded apart from every training seed.
        obs, _ = env.reset(seed=10_000 + 1000 * seed + i)
        total, over = 0.0, False
        while not over:
            action, _ = policy.predict(obs, deterministic=True)
            obs, reward, terminated, truncated, _ = env.step(action)
            total, over = total + float(reward), terminated or truncated
        returns.append(total)
    env.close()
    return float(np.mean(returns)), float(np.std(returns))
