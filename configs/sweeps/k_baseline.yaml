# Open-loop travelling waves against friction anisotropy K = mu_n/mu_t (presets keep
# mu_n = 1, mu_t = 1/K: water 1.5, paper 10, agar 40). 3 K x 4 omega x 4 k rollouts of 6 s,
# about a minute on 2 cores: crawl sweep configs/sweeps/k_baseline.yaml
kind: baseline
name: k_baseline
fixed:
  seconds: 6.0
grid:
  env_kwargs.friction: [water, paper, agar]
  omega: [7.854, 15.708, 31.416, 62.832]  # rad/s; pi/dt = 62.8 is the Nyquist limit
  k: [3.1416, 6.2832, 9.163, 12.566]  # rad/L
seeds: [0]
