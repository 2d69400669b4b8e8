# PPO hyperparameter search on Worm-v0 (19 bending moments): Optuna (TPE) proposes 32
# trials of 200k steps, ASHA stops those whose periodic evaluation (every 25k steps) trails
# the others', so most of the budget goes to the promising ones. A few hours on 2 cores;
# spread it over a cluster with --address (see docs/guide/sweeps.md).
#   crawl sweep configs/sweeps/ppo_search.yaml
kind: train
name: ppo_search
base: configs/worm_ppo.yaml
search: optuna
scheduler: asha
grace_period: 50000
reduction_factor: 3
fixed:
  total_timesteps: 200000
  eval_freq: 25000
  checkpoint_freq: 50000
  eval_episodes: 1
random:
  ppo.learning_rate: {loguniform: [5e-5, 2e-3]}
  ppo.clip_range: {uniform: [0.1, 0.3]}
  ppo.gae_lambda: {uniform: [0.9, 0.99]}
  ppo.ent_coef: {loguniform: [1e-6, 1e-2]}
  ppo.n_epochs: {randint: [4, 16]}
  ppo.log_std_init: {uniform: [-1.5, 0.0]}
  ppo.n_steps: {choice: [128, 256, 512]}
seeds: [0]
num_samples: 32
