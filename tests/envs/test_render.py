"""Rendering: a ground grid fixed to the substrate, a caption with time and distance,
sheet labels that never overlap, a goal out of view pointed to from the frame's edge, and
``render_mode="human"`` (the ``render`` extra) showing the frames in a window."""

from __future__ import annotations

import itertools

import gymnasium as gym
import numpy as np
import pytest

from crawl_env.render.sheet import LEGEND, draw_sheet
from crawl_env.render.worm import draw_worm


def straight(shift: float) -> np.ndarray:
    x = np.zeros((21, 2))
    x[:, 0] = 0.5 - np.linspace(0.0, 1.0, 21) + shift
    return x


def test_the_ground_grid_is_fixed_to_the_substrate_so_the_view_shows_motion():
    # the view follows the body: moved by a whole grid cell the picture repeats, moved by
    # half a cell the grid slides under the body
    track = np.zeros((1, 2))
    still = draw_worm(straight(0.0), track, 1.0).array()
    moved = draw_worm(straight(0.25), track + [0.25, 0.0], 1.0).array()
    assert np.array_equal(still, moved)
    half = draw_worm(straight(0.125), track + [0.125, 0.0], 1.0).array()
    assert not np.array_equal(still, half)


def test_a_rendered_episode_is_captioned_with_elapsed_time_and_distance_travelled():
    env = gym.make("crawl_env/Worm-v0", render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(4):
        env.step(env.action_space.sample())
    unwrapped = env.unwrapped
    caption = unwrapped._caption(" s")
    travelled = (unwrapped.centroid[0] - unwrapped._track[0][0]) / unwrapped.params.length
    assert caption == f"t = 0.20 s   travelled {travelled:+.3f} L"
    canvas = draw_worm(unwrapped.positions, np.asarray(unwrapped._track), 1.0, caption=caption)
    assert caption in [text for text, _ in canvas.texts]


def overlap(a, b) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


@pytest.mark.parametrize("lifted", list(itertools.product([0.0, 1.0], repeat=6))[::7])
def test_sheet_labels_never_overlap_and_the_legend_names_every_colour(lifted):
    env = gym.make("crawl_env/Sheet-v0", render_mode="rgb_array").unwrapped
    env.reset(seed=0)
    mesh = env.sheet.mesh
    canvas = draw_sheet(
        env.positions, mesh.triangles, mesh.element_band, np.full(6, 0.05), np.array(lifted),
        0.1, 1.0, caption="t = 0.00   travelled +0.000 L",
    )  # fmt: skip
    boxes = [box for _, box in canvas.texts]
    assert all(not overlap(a, b) for a, b in itertools.combinations(boxes, 2))
    texts = [text for text, _ in canvas.texts]
    assert all(label in texts for _, label in LEGEND)
    assert "lifted" not in texts  # no per-band labels


def goal_pixels(frame: np.ndarray) -> np.ndarray:
    """``(m, 2)`` (row, column) of the pixels in the goal's colour."""
    from crawl_env.envs.worm_goal import GOAL_COLOUR

    return np.argwhere(np.all(frame == GOAL_COLOUR, axis=-1))


@pytest.mark.parametrize("distance", [0.4, 20.0])
def test_a_goal_out_of_view_is_an_arrow_at_the_frame_edge_on_its_side(distance):
    """The view spans two body lengths across (1.33 L up and down): a goal 20 L away is off
    the frame, and a small arrow on its edge points to it; a goal 0.4 L away is its disc,
    drawn where it is."""
    env = gym.make("crawl_env/WormGoal-v0", render_mode="rgb_array",
                   goal_distance_min=distance, goal_distance_max=distance)  # fmt: skip
    env.reset(seed=0)
    frame = env.render()
    unwrapped = env.unwrapped
    pixels = goal_pixels(frame)
    height, width = frame.shape[:2]
    offset = unwrapped.goal - unwrapped.positions.mean(axis=0)
    seen = pixels.mean(axis=0) - [height / 2, width / 2]  # (down, right) from the middle
    bearing = np.arctan2(-seen[0], seen[1])
    assert abs(np.angle(np.exp(1j * (bearing - np.arctan2(offset[1], offset[0]))))) < 0.2
    to_edge = np.min([pixels[:, 0], height - 1 - pixels[:, 0], pixels[:, 1],
                      width - 1 - pixels[:, 1]])  # fmt: skip
    if distance > 2.0:
        assert 10 < len(pixels) < 500 and to_edge < 8  # an arrow at the edge
    else:
        assert len(pixels) > 2000  # the disc of the goal's radius


@pytest.mark.filterwarnings("ignore:.*'human' rendering.*HumanRendering wrapper")  # it says so
@pytest.mark.parametrize("env_id", ["crawl_env/Worm-v0", "crawl_env/Sheet-v0"])
def test_human_rendering_shows_each_frame_in_a_window(env_id, monkeypatch):
    """``render_mode="human"`` is Gymnasium's HumanRendering around the rgb_array frames
    (pygame, the ``render`` extra), here on SDL's headless driver: after a step the window
    holds that step's frame, and ``render()`` returns None."""
    pygame = pytest.importorskip("pygame", reason="the render extra (pygame) is not installed")
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    env = gym.make(env_id, render_mode="human")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    assert env.render() is None
    window = env
    while not hasattr(window, "window"):
        window = window.env
    shown = pygame.surfarray.array3d(window.window).transpose(1, 0, 2)
    assert np.array_equal(shown, env.unwrapped.render())
    env.close()
