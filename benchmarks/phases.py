"""One resumable training phase of a benchmark (TRPO unless told otherwise), and evaluation.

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

import io
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.vec_env import VecEnv, VecNormalize
from tqdm.auto import tqdm

from airl_wrappers import AIRLCallback, LearnedRewardWrapper
from airl_wrappers.atomic import atomic_write_bytes
from benchmarks.common import LEARNERS

CURVE_HEADER = "steps,return,episodes\n"


@dataclass
class Phase:
    """One learner's run (TRPO unless ``algo`` says otherwise): on ``env_id``'s true reward,
    with AIRL, or on a learned reward file. ``trpo`` holds the learner's keyword arguments."""

    env_id: str
    steps: int
    n_envs: int
    trpo: dict[str, Any]
    normalize: bool = False  # VecNormalize observations
    # With normalize, rewards too: for re-optimising a learned reward (session 32), never in an
    # AIRL phase, whose callback replaces the rewards after the env has given them.
    norm_reward: bool = False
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
        vec_normalize = self.model.get_vec_normalize_env()
        if vec_normalize is not None:  # an .npz, not VecNormalize.save: nothing pickled
            rms: Any = vec_normalize.obs_rms  # a dict only for Dict spaces, not used here
            ret = vec_normalize.ret_rms
            buffer = io.BytesIO()
            np.savez(
                buffer,
                mean=rms.mean,
                var=rms.var,
                count=np.asarray(rms.count),
                ret_mean=ret.mean,
                ret_var=ret.var,
                ret_count=np.asarray(ret.count),
            )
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
    """Load a checkpoint's observation statistics (``vecnorm-<steps>.npz``) into ``env``, and
    its return statistics where the file has them (files before session 32 do not; the
    running return of the episode under way restarts at 0, as at any episode's start)."""
    with np.load(stats_file, allow_pickle=False) as stats:
        rms: Any = env.obs_rms
        rms.mean, rms.var, rms.count = stats["mean"], stats["var"], float(stats["count"])
        if "ret_mean" in stats:
            ret: Any = env.ret_rms
            ret.mean, ret.var = stats["ret_mean"], stats["ret_var"]
            ret.count = float(stats["ret_count"])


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
    if phase.norm_reward and (not phase.normalize or phase.airl is not None):
        raise ValueError("norm_reward needs normalize (VecNormalize carries both) and no AIRL")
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
        gamma = phase.trpo.get("gamma", 0.99)  # the discount of the returns it scales by
        env = VecNormalize(env, norm_reward=phase.norm_reward, gamma=gamma)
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
    return episode_returns(policy, gym.make(env_id), episodes, seed)


def learned_return(
    policy: Any, env_id: str, reward: Path, episodes: int, seed: int
) -> tuple[float, float]:
    """`true_return`'s episodes (the same starts), scored by the learned ``reward`` file as
    `LearnedRewardWrapper` pays it: what a user without the true reward can rank policies by."""
    return episode_returns(
        policy, LearnedRewardWrapper(gym.make(env_id), str(reward)), episodes, seed
    )


def episode_returns(
    policy: Any, env: gym.Env[Any, Any], episodes: int, seed: int
) -> tuple[float, float]:
    """Mean and std of the undiscounted return of ``episodes`` deterministic episodes in ``env``."""
    # Evaluation starts are seeded apart from every training seed.
    walked = walk_episodes(policy, env, episodes, 10_000 + 1000 * seed)
    returns = [sum(rewards.tolist()) for _, rewards in walked]  # in step order, as paid
    return float(np.mean(returns)), float(np.std(returns))


def walk_episodes(
    policy: Any, env: gym.Env[Any, Any], episodes: int, first_seed: int
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per episode, the observations ``policy`` acted on (deterministic actions) and the rewards
    ``env`` paid, one row each a step; episode i resets with seed ``first_seed + i``. Closes
    ``env``."""
    walked = []
    for i in range(episodes):
        obs, _ = env.reset(seed=first_seed + i)
        seen, paid, over = [], [], False
        while not over:
            action, _ = policy.predict(obs, deterministic=True)
            seen.append(obs)
            obs, reward, terminated, truncated, _ = env.step(action)
            paid.append(float(reward))
            over = terminated or truncated
        walked.append((np.asarray(seen), np.asarray(paid)))
    env.close()
    return walked
