"""Rendering: a ground grid fixed to the substrate, a caption with time and distance, sheet
labels that never overlap, the ground under the worm and the sheet (friction shading, height
contours), a goal out of view pointed to from the frame's edge, and ``render_mode="human"``
(the ``render`` extra) showing the frames in a window."""

from __future__ import annotations

import itertools

import gymnasium as gym
import numpy as np
import pytest

from crawl_env.physics.substrate import Substrate
from crawl_env.render.canvas import INK
from crawl_env.render.ground import CONTOUR, GRIPPY, SLIPPERY
from crawl_env.render.sheet import INSET, LEGEND, SURFACE_LINE, draw_sheet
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


def sheet_canvas(**kwargs):
    """The canvas ``Sheet-v0`` with ``kwargs`` renders after a reset and two steps."""
    env = gym.make("crawl_env/Sheet-v0", render_mode="rgb_array", **kwargs).unwrapped
    env.reset(seed=0)
    for action in np.random.default_rng(0).uniform(-1, 1, (2, *env.action_space.shape)):
        env.step(action)
    mesh, body, p = env.sheet.mesh, env.body, env.params
    canvas = draw_sheet(
        env.positions, mesh.triangles, mesh.element_band, body.contraction[0],
        body.friction[0], p.max_contraction, p.length, caption=env._caption(""),
        substrate=p.substrate, origin=p.centre,
        surface_positions=env.sheet.surface_positions(body.u[0]),
    )  # fmt: skip
    assert np.array_equal(canvas.array(), env.render())  # what the env draws
    return canvas


def colour_distance(pixel, colour) -> float:
    return float(np.abs(pixel - np.array(colour, dtype=float)).sum())


def colour_count(image, colour) -> int:
    return int(np.all(image == np.array(colour, dtype=np.uint8), axis=-1).sum())


@pytest.mark.parametrize("spelling", ["flat", {"friction": "uniform"}, Substrate()], ids=str)
def test_the_sheet_on_flat_uniform_ground_is_drawn_as_without_a_substrate(spelling):
    plain = sheet_canvas()
    flat = sheet_canvas(substrate=spelling)
    assert np.array_equal(flat.array(), plain.array())
    assert [text for text, _ in flat.texts] == [text for text, _ in plain.texts]


def test_a_friction_field_is_shaded_under_the_sheet_and_named_in_the_legend():
    # a gradient along +x: the right of the view grips more than the left
    canvas = sheet_canvas(substrate="gradient")
    image = canvas.array()
    right, left = image[200:280, -40:].mean(axis=(0, 1)), image[200:280, :40].mean(axis=(0, 1))
    assert colour_distance(right, GRIPPY) < colour_distance(left, GRIPPY)
    assert colour_distance(left, SLIPPERY) < colour_distance(right, SLIPPERY)
    texts = [text for text, _ in canvas.texts]
    assert {"ground grips more", "ground grips less", "plan view"} <= set(texts)


@pytest.mark.parametrize(
    ("surface", "label", "view"),
    [
        ({"kind": "sphere", "radius": 0.9}, "sphere R = 0.9 L, stereographic chart", "x"),
        ({"kind": "cylinder", "radius": 0.8}, "cylinder R = 0.8 L, unrolled (arc lengths)", "y"),
    ],
)
def test_a_curved_sheet_is_drawn_in_its_labelled_chart_with_a_side_view(surface, label, view):
    canvas = sheet_canvas(kinematics="finite", substrate={"surface": surface})
    texts = [text for text, _ in canvas.texts]
    assert label in texts and f"side view ({view}, z)" in texts
    boxes = [box for _, box in canvas.texts]
    assert all(not overlap(a, b) for a, b in itertools.combinations(boxes, 2))
    image = canvas.array()
    assert colour_count(image, CONTOUR) > 100  # the height's contours, in the chart
    inset = image[-8 - INSET[1] : -8, -8 - INSET[0] : -8]  # the surface's section, the nodes
    assert colour_count(inset, SURFACE_LINE) > 50 and colour_count(inset, INK) > 100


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


# -- the ground under the worm ----------------------------------------------------------------


def colour_fraction(image: np.ndarray, colour) -> float:
    return float(np.all(image == np.array(colour, dtype=np.uint8), axis=-1).mean())


@pytest.mark.parametrize("spelling", ["flat", {"friction": "uniform"}, Substrate()], ids=str)
def test_flat_uniform_ground_draws_nothing(spelling):
    plain = draw_worm(straight(0.0), np.zeros((1, 2)), 1.0).array()
    assert np.array_equal(draw_worm(straight(0.0), np.zeros((1, 2)), 1.0,
                                    substrate=spelling).array(), plain)  # fmt: skip


def test_friction_is_shaded_sand_where_it_grips_more_and_ice_where_less():
    # a gradient along +x: m = 3 at the right of the view, its floor 0.05 at the left
    steep = {"friction": {"kind": "gradient", "slope": 2.0}}
    image = draw_worm(straight(0.0), np.zeros((1, 2)), 1.0, substrate=steep).array()
    right, left = image[20, -10].astype(float), image[20, 10].astype(float)
    assert np.abs(right - GRIPPY).sum() < np.abs(right - SLIPPERY).sum()
    assert np.abs(left - SLIPPERY).sum() < np.abs(left - GRIPPY).sum()
    assert colour_fraction(image, CONTOUR) == 0.0  # flat: no contours


def test_height_contours_are_drawn_and_fixed_to_the_ground():
    # ridges along y every 0.25 L: the view moved by a whole ridge shows the same contours,
    # moved by a quarter of one it does not
    board = {"surface": {"kind": "washboard", "wavelength": 0.25}}
    track = np.zeros((1, 2))
    still = draw_worm(straight(0.0), track, 1.0, substrate=board).array()
    assert colour_fraction(still, CONTOUR) > 0.02
    moved = draw_worm(straight(0.25), track + [0.25, 0.0], 1.0, substrate=board).array()
    quarter = draw_worm(straight(0.0625), track + [0.0625, 0.0], 1.0, substrate=board).array()
    assert np.any(still != moved, axis=-1).mean() < 0.01
    assert np.any(still != quarter, axis=-1).mean() > 0.05


@pytest.mark.parametrize("env_id", ["crawl_env/Worm-v0", "crawl_env/WormGoal-v0"])
def test_an_env_on_a_substrate_renders_its_ground(env_id):
    env = gym.make(env_id, substrate={"surface": "terrain"}, render_mode="rgb_array")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    assert colour_fraction(env.render(), CONTOUR) > 0.005
    flat = gym.make(env_id, render_mode="rgb_array")
    flat.reset(seed=0)
    assert colour_fraction(flat.render(), CONTOUR) == 0.0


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
