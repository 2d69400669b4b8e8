"""Experiment configuration: dataclasses with one docstring per field, loaded from YAML.

YAML holds values only. Loading is strict: an unknown key or a value of the wrong type is an
error naming the key. YAML 1.1 reads ``6e-4`` (no dot) as a string, so numbers are coerced
by the dataclass field type.
"""

from __future__ import annotations

import dataclasses
import importlib.resources
import typing
from dataclasses import dataclass, field
from pathlib import Path

import gymnasium as gym
import numpy as np
import yaml

import crawl_env  # noqa: F401  (registers the ids)

EVAL_SEED_OFFSET = 10_000  # evaluation episodes are seeded from seed + this
# the documented default env of a config (``env_id``) and of ``crawl optimize --env-id``
DEFAULT_ENV_ID = "crawl_env/Worm-v0"
SHIPPED_CONFIGS = "crawl_agents.configs"  # the repository's configs/, shipped in the wheel


@dataclass
class PPOConfig:
    """Stable-Baselines3 PPO hyperparameters (passed to ``PPO(...)`` by name)."""

    learning_rate: float = 3e-4
    """Adam step size (constant)."""
    n_steps: int = 256
    """Rollout length per environment; one update sees ``n_steps * n_envs`` transitions."""
    batch_size: int = 256
    """Minibatch size; should divide ``n_steps * n_envs``."""
    n_epochs: int = 10
    """Passes over each rollout."""
    gamma: float = 0.99
    """Discount factor."""
    gae_lambda: float = 0.95
    """GAE bias/variance trade-off."""
    clip_range: float = 0.2
    """PPO policy clip range."""
    ent_coef: float = 0.0
    """Entropy bonus coefficient."""
    vf_coef: float = 0.5
    """Value loss coefficient."""
    max_grad_norm: float = 0.5
    """Gradient norm clip."""
    use_sde: bool = False
    """Generalised state-dependent exploration (gSDE): smooth noise instead of per-step."""
    sde_sample_freq: int = -1
    """With gSDE, resample the noise matrix every this many steps (-1: once per rollout)."""
    log_std_init: float = 0.0
    """Initial log standard deviation of the Gaussian policy."""
    net_arch: list[int] = field(default_factory=lambda: [64, 64])
    """Hidden layer sizes, shared by the separate policy and value networks."""

    def policy_kwargs(self) -> dict:
        """The policy's keywords (``PPO(policy_kwargs=...)``, ``ActorCriticPolicy(...)``):
        separate policy and value networks of ``net_arch``, ``log_std_init``."""
        return {"net_arch": {"pi": list(self.net_arch), "vf": list(self.net_arch)},
                "log_std_init": self.log_std_init}  # fmt: skip

    def algorithm_kwargs(self) -> dict:
        """The others, PPO's own keywords."""
        hyper = dataclasses.asdict(self)
        return {k: v for k, v in hyper.items() if k not in ("net_arch", "log_std_init")}


VECTORIZATIONS = ("native", "dummy", "subprocess")


@dataclass
class ExperimentConfig:
    """One training run: environment, vectorisation, PPO, budget and evaluation."""

    env_id: str = DEFAULT_ENV_ID
    """A registered Gymnasium id (``crawl_env/Worm-v0`` by default)."""
    env_kwargs: dict = field(default_factory=dict)
    """Keyword arguments for ``gym.make(env_id, **env_kwargs)``."""
    n_envs: int = 8
    """Parallel environments."""
    vectorization: str = "native"
    """How the ``n_envs`` envs are stepped: ``native`` (crawl_env's batched vector env via
    ``crawl_agents.vec_env.SB3VecEnv``, for ids with a ``vector_entry_point``), ``dummy`` (SB3's
    DummyVecEnv over single envs) or ``subprocess`` (SubprocVecEnv, one process per env)."""
    normalize_obs: bool = True
    """VecNormalize running mean/std on observations."""
    normalize_reward: bool = True
    """VecNormalize scaling of rewards by the running return std."""
    total_timesteps: int = 200_000
    """Environment steps summed over all envs."""
    eval_freq: int = 20_000
    """Evaluate every this many total timesteps (0 disables periodic evaluation)."""
    checkpoint_freq: int = 50_000
    """Save the checkpoint set (model, VecNormalize stats, progress) every this many total
    timesteps (0 disables)."""
    checkpoint_seconds: float = 60.0
    """Also save it every this many seconds of wall-clock (0 disables), so that a killed run
    loses at most this much work."""
    eval_episodes: int = 2
    """Deterministic episodes per evaluation."""
    seed: int = 0
    """Seed for PPO, the envs and evaluation."""
    threads: int = 1
    """Threads for numba (the batched physics) and torch, also exported as OMP_NUM_THREADS
    and MKL_NUM_THREADS to the subprocesses a run starts. 0: every core this process may
    use (fewer if NUMBA_NUM_THREADS is set). The default is 1: with OpenMP's threads
    sleeping between parallel regions (``crawl`` sets ``OMP_WAIT_POLICY=PASSIVE``, so
    that runs sharing a machine do not spin against each other), waking torch's threads
    for every small tensor operation of PPO costs more than a second thread gains: a lone
    run of ``worm_ppo.yaml`` measured about 1.9x faster on one thread than on both cores
    (``benchmarks/concurrent_runs.py``). ``crawl sweep`` gives each trial
    ``max(1, cores // concurrent trials)``."""
    ppo: PPOConfig = field(default_factory=PPOConfig)
    """PPO hyperparameters."""

    @property
    def eval_seed(self) -> int:
        """Seed of the first evaluation episode (``seed + EVAL_SEED_OFFSET``; the next
        episodes take the next seeds), apart from the training envs' seeds."""
        return self.seed + EVAL_SEED_OFFSET

    def __post_init__(self) -> None:
        if self.env_id not in gym.registry:
            known = ", ".join(sorted(k for k in gym.registry if k.startswith("crawl_env/")))
            raise ValueError(f"env_id {self.env_id!r} is not registered; known: {known}")
        if self.vectorization not in VECTORIZATIONS:
            raise ValueError(
                f"vectorization must be one of {VECTORIZATIONS}, got {self.vectorization!r}"
            )
        if self.vectorization == "native" and not gym.spec(self.env_id).vector_entry_point:
            raise ValueError(
                f"vectorization 'native' needs a vector_entry_point, which {self.env_id} lacks;"
                " use 'dummy' or 'subprocess'"
            )
        for name in ("n_envs", "total_timesteps", "eval_episodes"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        for name in ("eval_freq", "checkpoint_freq", "checkpoint_seconds", "threads"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")


def make_env(env_id: str, env_kwargs: dict, **options) -> gym.Env:
    """``gym.make(env_id, **env_kwargs, **options)``: the one place single envs are built
    (training's Dummy/SubprocVecEnv, evaluation, validation)."""
    return gym.make(env_id, **env_kwargs, **options)


def compile_kernels(env_id: str, env_kwargs: dict) -> None:
    """Step a single env and a native vector env of two of ``env_id`` once, so that numba
    compiles the kernels they run, or loads them from its cache: in a fresh install that
    takes a minute or more (``benchmarks/cold_start.py``; ``COMPILING`` says so), then a
    few seconds."""
    env = make_env(env_id, env_kwargs)
    env.reset(seed=0)
    env.step(np.zeros(env.action_space.shape, env.action_space.dtype))
    env.close()
    if gym.spec(env_id).vector_entry_point is None:  # no native vector env to compile
        return
    vector = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point",
                          **env_kwargs)  # fmt: skip
    vector.reset(seed=0)
    vector.step(np.zeros(vector.action_space.shape, vector.action_space.dtype))
    vector.close()


# a cold numba cache costs a minute or more on 2 shared cores (benchmarks/cold_start.py,
# docs/results/bench-cold-start/); a warm one a second or two
COMPILING = "compiling the physics kernels on first use (once, up to a few minutes; then cached)"


def check_env_kwargs(cfg: ExperimentConfig) -> None:
    """Build the config's env once, so that a bad ``env_kwargs`` fails before any run dir
    exists (``ValueError``/``TypeError`` naming the keyword)."""
    make_env(cfg.env_id, cfg.env_kwargs).close()


def _coerce(key: str, value, annotation):
    """Return ``value`` as ``annotation`` (float, int, bool, str, dict, list[int]) or raise."""
    origin = typing.get_origin(annotation)
    if origin is list:
        (item_type,) = typing.get_args(annotation)
        if not isinstance(value, list):
            raise TypeError(f"{key} must be a list, got {value!r}")
        return [_coerce(f"{key}[{i}]", v, item_type) for i, v in enumerate(value)]
    if annotation is dict:
        if not isinstance(value, dict):
            raise TypeError(f"{key} must be a mapping, got {value!r}")
        return dict(value)
    if annotation is bool:
        if not isinstance(value, bool):
            raise TypeError(f"{key} must be true or false, got {value!r}")
        return value
    if annotation in (int, float):
        if isinstance(value, bool):
            raise TypeError(f"{key} must be a number, got {value!r}")
        try:
            number = float(value) if isinstance(value, str) else value
        except ValueError:
            raise TypeError(f"{key} must be a number, got {value!r}") from None
        if not isinstance(number, (int, float)):
            raise TypeError(f"{key} must be a number, got {value!r}")
        if annotation is int:
            if not float(number).is_integer():
                raise TypeError(f"{key} must be an integer, got {value!r}")
            return int(number)
        return float(number)
    if annotation is str:
        if not isinstance(value, str):
            raise TypeError(f"{key} must be a string, got {value!r}")
        return value
    raise TypeError(f"{key}: unsupported field type {annotation!r}")


def build_dataclass(cls, data: dict, prefix: str = ""):
    """Instantiate dataclass ``cls`` from a mapping, recursing into nested dataclasses."""
    if not isinstance(data, dict):
        raise TypeError(f"{prefix or 'config'} must be a mapping, got {data!r}")
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        key = f"{prefix}{unknown[0]}"
        raise ValueError(f"unknown config key {key!r}; allowed here: {', '.join(sorted(names))}")
    values = {}
    for name, value in data.items():
        annotation = hints[name]
        if dataclasses.is_dataclass(annotation):
            values[name] = build_dataclass(annotation, value, prefix=f"{prefix}{name}.")
        else:
            values[name] = _coerce(f"{prefix}{name}", value, annotation)
    return cls(**values)


def config_from_dict(data: dict) -> ExperimentConfig:
    """Build a validated ``ExperimentConfig`` from a (YAML-loaded) mapping."""
    return build_dataclass(ExperimentConfig, data)


def load_config(path: str | Path) -> ExperimentConfig:
    """Read a YAML experiment file (a path, or a shipped config's resource from
    ``find_config``); missing keys take the dataclass defaults."""
    with open(path) if isinstance(path, str | Path) else path.open() as stream:
        data = yaml.safe_load(stream) or {}
    return config_from_dict(data)


def shipped_configs() -> dict[str, importlib.resources.abc.Traversable]:
    """The experiment configs shipped in the package (``crawl_agents.configs``) by name:
    ``{"worm_ppo": <its worm_ppo.yaml>, ...}`` (not RL Zoo's ``rlzoo_ppo.yml``)."""
    root = importlib.resources.files(SHIPPED_CONFIGS)
    return {entry.name.removesuffix(".yaml"): entry for entry in sorted(root.iterdir(), key=str)
            if entry.name.endswith(".yaml")}  # fmt: skip


def find_config(name: str):
    """The experiment file ``name``: a path if there is a file there, else the shipped config
    of that name (``worm_ppo`` or ``worm_ppo.yaml``), so that ``crawl train worm_ppo`` works
    from any directory and from a wheel. A missing path (``FileNotFoundError``) or an
    unknown name (``ValueError`` listing the shipped ones) otherwise."""
    if Path(name).is_file():
        return Path(name)
    shipped = shipped_configs()
    if "/" not in name and name.removesuffix(".yaml") in shipped:
        return shipped[name.removesuffix(".yaml")]
    if "/" in name:
        raise FileNotFoundError(2, "no such file", name)
    raise ValueError(f"no such file, and no shipped config of that name; shipped: "
                     f"{', '.join(shipped)}")  # fmt: skip


def save_config(cfg: ExperimentConfig, path: str | Path) -> None:
    """Write the fully resolved config as YAML (loads back to an equal config)."""
    with open(path, "w") as stream:
        yaml.safe_dump(dataclasses.asdict(cfg), stream, sort_keys=False)
