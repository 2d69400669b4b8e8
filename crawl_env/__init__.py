"""crawl-env: Gymnasium environments for crawling on viscous substrates.

Importing the package registers its environment ids with Gymnasium (idempotently):

=============================  ==========================================================
id                             body
=============================  ==========================================================
``crawl_env/Worm-v0``          the overdamped worm driven by bending moments (Example 2)
``crawl_env/WormWave-v1``      the same worm, actions are traveling-wave parameters
``crawl_env/Sheet-v0``         the contractile finite-element sheet (Example 1)
=============================  ==========================================================

The physics follows J. J. Munoz, L. Condamin and D. Doste, *On the net displacement of
contact surface centroid in contractile bodies*: under homogeneous isotropic viscous
friction no actuation moves the contact centroid; propulsion needs anisotropic friction
or friction that changes in space or time. See ``crawl_env.physics`` for the conventions.
"""

from __future__ import annotations

import os

# Idle OpenMP threads sleep instead of spinning. numba's parallel worm kernel runs on
# OpenMP; with the default (active) wait policy, a second process on the same cores makes
# its threads spin against each other's (measured here: a batch of 16 worms stepped 6x
# slower beside another busy process, and no slower than alone with PASSIVE). It must be set
# before OpenMP starts, so it is set on import unless the user chose a policy.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import gymnasium as gym  # noqa: E402

__version__ = "0.1.0"

# (id, entry point, vector entry point or None, default kwargs, max_episode_steps)
ENV_SPECS: tuple[tuple[str, str, str | None, dict, int], ...] = (
    (
        "crawl_env/Worm-v0",
        "crawl_env.envs.worm:WormEnv",
        "crawl_env.vector:WormVectorEnv",
        {},
        1000,
    ),
    (
        "crawl_env/WormWave-v1",
        "crawl_env.envs.worm:WormEnv",
        "crawl_env.vector:WormVectorEnv",
        {"action_mode": "wave"},
        1000,
    ),
    (
        "crawl_env/Sheet-v0",
        "crawl_env.envs.sheet:SheetEnv",
        "crawl_env.vector:SheetVectorEnv",
        {},
        200,
    ),
)


def register_envs() -> None:
    """Register every crawl_env id with Gymnasium; calling it again changes nothing."""
    for env_id, entry_point, vector_entry_point, kwargs, max_steps in ENV_SPECS:
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point=entry_point,
                vector_entry_point=vector_entry_point,
                kwargs=dict(kwargs),
                max_episode_steps=max_steps,
            )


register_envs()

ENV_IDS: tuple[str, ...] = tuple(spec[0] for spec in ENV_SPECS)

__all__ = ["ENV_IDS", "ENV_SPECS", "register_envs", "__version__"]
