# PPO on WormWave-v0: actions are the travelling wave's (amplitude, omega, k) each interval.
# Exploration noise must stay tiny: per-step noise of std 0.05 on the wave number action
# already cuts the speed of the best wave by ~80% (the moments jump every step), hence
# log_std_init -3.5, and a larger learning rate and clip range to move the mean anyway.
env_id: crawl_env/WormWave-v0
env_kwargs: {}
n_envs: 8
vectorization: native
normalize_obs: true
normalize_reward: true
total_timesteps: 1000000
eval_freq: 100000
checkpoint_freq: 100000
eval_episodes: 2
seed: 0
ppo:
  learning_rate: 1e-3
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.3
  ent_coef: 0.0
  log_std_init: -3.5
  net_arch: [64, 64]
