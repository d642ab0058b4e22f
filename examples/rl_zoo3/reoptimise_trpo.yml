# rl-zoo3 hyper-parameters: a fresh TRPO on Pendulum-v1 trained on a learned AIRL reward alone.
# `reward` is the path of a reward file (here the one `make demo` writes), relative to the
# working directory; run from the repository root:
#
#   python -m rl_zoo3.train --algo trpo --env Pendulum-v1 -conf examples/rl_zoo3/reoptimise_trpo.yml
#
# rl-zoo3 puts the wrapper on every env it makes, the evaluation env included, above SB3's
# Monitor: rollout/ep_rew_mean and the evaluations report the true return, the policy sees g.
Pendulum-v1:
  n_envs: 4
  n_timesteps: !!float 2e5
  policy: 'MlpPolicy'
  n_steps: 512
  batch_size: 512
  gamma: 0.9
  gae_lambda: 0.95
  use_sde: True
  sde_sample_freq: 4
  learning_rate: !!float 1e-3
  n_critic_updates: 10
  target_kl: 0.05
  env_wrapper:
    - airl_wrappers.LearnedRewardWrapper:
        reward: runs/quickstart/reward.airl
