# PPO on WormGoal-v0 at its defaults (2M steps: at 600k it reaches 90% of the goals, slower than
# the open-loop baseline): a goal 1-3 body lengths away in any direction, reached
# within 0.25 L (bonus 1), at most 50 s. Compared with the best travelling wave plus a
# constant bias moment aimed at each goal (crawl baseline worm-goal): success rate over
# 100 seeded episodes and median time to goal (crawl eval RUN --episodes 100).
env_id: crawl_env/WormGoal-v0
env_kwargs: {}
n_envs: 8
vectorization: native
normalize_obs: true
normalize_reward: true
total_timesteps: 2000000
eval_freq: 50000
checkpoint_freq: 50000
eval_episodes: 10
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
  log_std_init: -0.5
  net_arch: [128, 128]
