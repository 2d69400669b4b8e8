# PPO on Sheet-v0 in finite strain with homogeneous, constant friction: nothing can be
# lifted, the 6 actions are the band contractions. The linear sheet can only return zero
# here; the finite sheet moves when its bands change their areas out of phase. The bar to
# clear is the best two-band cycle (crawl baseline sheet-two-band).
env_id: crawl_env/Sheet-v0
env_kwargs: {kinematics: finite, friction_control: false}
n_envs: 8
vectorization: native
normalize_obs: true
normalize_reward: true
total_timesteps: 400000
eval_freq: 50000
checkpoint_freq: 100000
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
