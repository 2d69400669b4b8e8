# PPO (Worm-v0, 19 bending moments) against friction anisotropy K = mu_n/mu_t, 2 seeds,
# 50k steps each: 6 trials, a few minutes on 2 cores. Each trial's metrics also hold the
# best open-loop wave for its K (baseline_speed), so the plot compares the two.
#   crawl sweep configs/sweeps/k_ppo.yaml
kind: train
name: k_ppo
base: configs/worm_ppo.yaml
fixed:
  total_timesteps: 50000
  eval_freq: 0
  checkpoint_freq: 10000
  eval_episodes: 1
grid:
  env_kwargs.friction: [water, paper, agar]
seeds: [0, 1]
