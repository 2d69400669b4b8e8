"""The registry table: every id names its body and its task, and they match what the id
builds."""

from __future__ import annotations

import gymnasium as gym
import pytest

import crawl_env
from crawl_env.bodies.sheet import SheetBody
from crawl_env.bodies.worm import WormBody
from crawl_env.tasks.forward import Forward
from crawl_env.tasks.goal import Goal
from crawl_env.tasks.turn import Turn

BODY_CLASS = {"worm": WormBody, "sheet": SheetBody}
TASK_CLASS = {"forward": Forward, "turn": Turn, "goal": Goal}


@pytest.mark.parametrize("entry", crawl_env.ENV_SPECS, ids=lambda entry: entry.id)
def test_every_id_names_the_body_and_the_task_it_builds(entry):
    assert crawl_env.body_of(entry.id) == entry.body
    assert crawl_env.task_of(entry.id) == entry.task
    assert set(BODY_CLASS) == set(crawl_env.BODIES) and set(TASK_CLASS) == set(crawl_env.TASKS)
    env = gym.make(entry.id).unwrapped
    assert type(env.body) is entry.body_class  # the named body or a kind of it
    assert issubclass(entry.body_class, BODY_CLASS[entry.body])
    assert type(env.task) is TASK_CLASS[entry.task]


def test_an_id_outside_the_table_is_an_error_naming_it():
    with pytest.raises(ValueError, match="'CartPole-v1' is not a crawl_env id"):
        crawl_env.body_of("CartPole-v1")
    with pytest.raises(ValueError, match="'CartPole-v1' is not a crawl_env id"):
        crawl_env.task_of("CartPole-v1")
