# rl-zoo3 hyper-parameters: TRPO on Pendulum-v1 that learns an AIRL reward from the
# demonstrations shipped with airl-wrappers. Run from the repository root (the demonstrations
# path is relative to the working directory):
#
#   python -m rl_zoo3.train --algo trpo --env Pendulum-v1 -conf examples/rl_zoo3/airl_trpo.yml
#
# rl-zoo3 builds the callback as AIRLCallback(**kwargs) from the mapping below, so only
# YAML-native values work: numbers, strings, booleans, null and lists (g_hidden/h_hidden).
# The TRPO settings are those of examples/quickstart.py (see docs/results.md).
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
  callback:
    - airl_wrappers.AIRLCallback:
        demonstrations: airl_wrappers/data/demos/Pendulum-v1.npz
        state_only: true
        replay_iterations: 20
        entropy_weight: 1.0
        policy_reward: g
        g_hidden: []
        h_hidden: [32, 32]
        seed: 0
        save_reward_path: runs/zoo/reward.airl  # written when training ends
