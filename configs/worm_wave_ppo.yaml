# PPO on WormWave-v1: each interval the action steers the travelling wave's (amplitude,
# omega, k), which follow it with a 0.5 s lag (wave_time_constant). The lag averages the
# per-step exploration noise (std 0.22 here) over ~10 intervals, so the wave stays coherent
# while the policy explores; without it (wave_time_constant: 0) noise of std 0.05 on k
# already costs the best wave ~80% of its speed and PPO stalls below half of it.
env_id: crawl_env/WormWave-v1
env_kwargs: {}
n_envs: 8
vectorization: native
normalize_obs: true
normalize_reward: true
total_timesteps: 600000
eval_freq: 50000
checkpoint_freq: 50000
eval_episodes: 2
seed: 0
ppo:
  learning_rate: 3e-4
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  log_std_init: -1.5
  net_arch: [64, 64]
