"""The registry table: every id names its body, and the body matches what the id builds."""

from __future__ import annotations

import gymnasium as gym
import pytest

import crawl_env
from crawl_env.envs.sheet import SheetEnv
from crawl_env.envs.worm import WormEnv

ENV_CLASS = {"worm": WormEnv, "sheet": SheetEnv}


@pytest.mark.parametrize("entry", crawl_env.ENV_SPECS, ids=lambda entry: entry.id)
def test_every_id_names_the_body_it_builds(entry):
    assert crawl_env.body_of(entry.id) == entry.body
    assert set(ENV_CLASS) == set(crawl_env.BODIES)
    assert type(gym.make(entry.id).unwrapped) is ENV_CLASS[entry.body]


def test_an_id_outside_the_table_is_an_error_naming_it():
    with pytest.raises(ValueError, match="'CartPole-v1' is not a crawl_env id"):
        crawl_env.body_of("CartPole-v1")
