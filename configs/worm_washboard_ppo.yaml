# PPO on Worm-v0 under isotropic friction on a washboard whose ridges run along y: flat
# ground gives exactly zero (the paper's theorem), the washboard's slopes do not. The
# hyperparameters of configs/worm_ppo.yaml.
env_id: crawl_env/Worm-v0
env_kwargs:
  friction: isotropic
  substrate: {surface: {kind: washboard, amplitude: 0.02, wavelength: 0.25}}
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
