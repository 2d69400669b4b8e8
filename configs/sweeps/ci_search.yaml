# A CI-sized PPO hyperparameter search, to check the search path end to end in under a
# minute on 2 cores: Optuna proposes 4 tiny trials (Worm-v0 with 10 segments, 1024 steps
# each), ASHA stops those that trail at their evaluations (every 256 steps).
#   crawl sweep configs/sweeps/ci_search.yaml
kind: train
name: ci_search
base: configs/worm_ppo.yaml
search: optuna
scheduler: asha
reduction_factor: 2
fixed:
  env_kwargs.n_segments: 10
  n_envs: 2
  total_timesteps: 1024
  eval_freq: 256
  checkpoint_freq: 0
  eval_episodes: 1
  ppo.n_steps: 64
  ppo.batch_size: 64
  ppo.n_epochs: 2
  ppo.net_arch: [16]
random:
  ppo.learning_rate: {loguniform: [1e-4, 1e-2]}
  ppo.clip_range: {uniform: [0.1, 0.3]}
seeds: [0]
num_samples: 4
