# PPO on Sheet-v0 in finite strain with homogeneous, constant friction: nothing can be
# lifted, the 6 actions are the band contractions. The linear sheet can only return zero
# here; the finite sheet moves when its bands change their areas out of phase. The bar to
# clear is the best two-band cycle (crawl baseline sheet-two-band). 8 backward-Euler substeps
# per control step: with 1 (4), the fast bang-bang gaits PPO finds are 23% (6%) slow (crawl eval
# --verify refines 4x and must change the displacement by less than 5%).
env_id: crawl_env/Sheet-v0
env_kwargs: {kinematics: finite, friction_control: false, n_substeps: 8}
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
