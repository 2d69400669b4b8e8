# PPO on WormTerrain-v0: the worm on ground drawn per episode (friction textures, gradients,
# washboards, hills), observing what each node feels. The hyperparameters of
# configs/worm_ppo.yaml.
env_id: crawl_env/WormTerrain-v0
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
  log_std_init: -0.5
  net_arch: [128, 128]
