# PPO on Sheet-v0 in finite strain on a sphere of radius L, under homogeneous, constant,
# isotropic friction per unit reference area (fixed weights): nothing can be lifted and no
# area change can move the sheet, so on the plane every policy returns zero to round-off.
# The sphere's curvature alone lets a non-reciprocal contraction cycle move it (at second
# order in the amplitude, docs/physics/curved_sheet.md). The bar to clear is the best
# two-band cycle on the same sphere (crawl baseline sheet-two-band with these env_kwargs).
# 8 backward-Euler substeps per control step: a two-band cycle of period 12 steps moves the
# sheet 3% less than with 32 substeps, one of period 4 steps 8% less (crawl eval --verify
# refines 4x and asks for less than 5%). Seed 0's result: docs/results/agents.md.
env_id: crawl_env/Sheet-v0
env_kwargs:
  kinematics: finite
  friction_control: false
  friction_area: reference
  substrate: {surface: {kind: sphere, radius: 1.0}}
  n_substeps: 8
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
