"""The ground under a body, drawn in plan view (chart coordinates): the friction field as a
shading of the background, the surface's height as contour lines. Flat, uniform ground
draws nothing, so a body on it is drawn as it always was."""

from __future__ import annotations

import math

import numpy as np
from PIL import Image

from crawl_env.physics.substrate import Substrate, as_substrate
from crawl_env.render.canvas import BACKGROUND, Canvas, Color

GRIPPY: Color = (196, 170, 128)  # where friction is high (m > 1): sand
SLIPPERY: Color = (190, 218, 236)  # where it is low (m < 1): ice
CONTOUR: Color = (165, 155, 135)
FULL_SHADE = math.log(3.0)  # |log m| at which the shading reaches its colour
PIXELS_PER_SAMPLE = 2  # the field and the height are sampled every this many pixels
N_CONTOURS = 3  # about this many contour intervals over the surface's range near the origin


def draw_ground(canvas: Canvas, substrate=None, length: float = 1.0) -> None:
    """Shade ``canvas`` by the friction field of ``substrate`` and draw the contours of its
    height (``length``: the body length, the scale of the contours' sampling window)."""
    ground = as_substrate(substrate)
    if ground.is_trivial:
        return
    q, shape = _sample_points(canvas)
    rgb = np.empty((*shape, 3))
    rgb[:] = BACKGROUND
    if not ground.friction.is_uniform:
        m, _ = ground.friction.evaluate(q)
        rgb = _shade(rgb, np.log(m.reshape(shape)))
    if not ground.surface.is_flat:
        X, _, _ = ground.surface.evaluate(q)
        edges = _contour_edges(X[:, 2].reshape(shape), contour_spacing(ground, length))
        rgb[edges] = CONTOUR
    image = np.repeat(np.repeat(rgb.astype(np.uint8), PIXELS_PER_SAMPLE, 0), PIXELS_PER_SAMPLE, 1)
    canvas.image.paste(Image.fromarray(image[: canvas.height, : canvas.width]))


def _sample_points(canvas: Canvas) -> tuple[np.ndarray, tuple[int, int]]:
    """The world points under every ``PIXELS_PER_SAMPLE``-th pixel, ``(rows * cols, 2)``,
    and ``(rows, cols)``, row 0 at the top of the image."""
    step = PIXELS_PER_SAMPLE
    px = np.arange(0, canvas.width, step) + 0.5 * step
    py = np.arange(0, canvas.height, step) + 0.5 * step
    wx = canvas.center[0] + (px - canvas.width / 2.0) / canvas.scale
    wy = canvas.center[1] - (py - canvas.height / 2.0) / canvas.scale
    gx, gy = np.meshgrid(wx, wy)
    return np.stack([gx.ravel(), gy.ravel()], axis=1), gx.shape


def _shade(rgb: np.ndarray, log_m: np.ndarray) -> np.ndarray:
    """``rgb`` blended towards ``GRIPPY`` where ``log m > 0`` and ``SLIPPERY`` where < 0."""
    t = np.clip(np.abs(log_m) / FULL_SHADE, 0.0, 1.0)[..., None]
    target = np.where((log_m > 0)[..., None], np.array(GRIPPY), np.array(SLIPPERY))
    return (1.0 - t) * rgb + t * target


def contour_spacing(substrate: Substrate, length: float) -> float:
    """The height between contours: a 1-2-5 number near ``1 / N_CONTOURS`` of the height's
    range over ``[-2 length, 2 length]^2`` (fixed to the ground, so the contours do not move
    from frame to frame as the view follows the body)."""
    axis = np.linspace(-2.0 * length, 2.0 * length, 65)
    gx, gy = np.meshgrid(axis, axis)
    X, _, _ = substrate.surface.evaluate(np.stack([gx.ravel(), gy.ravel()], axis=1))
    span = float(np.ptp(X[:, 2]))
    if span <= 1e-12 * length:
        return math.inf
    raw = span / N_CONTOURS
    decade = 10.0 ** math.floor(math.log10(raw))
    return decade * min((1.0, 2.0, 5.0, 10.0), key=lambda f: abs(math.log(f * decade / raw)))


def _contour_edges(height: np.ndarray, spacing: float) -> np.ndarray:
    """``(rows, cols)`` bool: the samples where the contour level ``floor(h / spacing +
    1/2)`` changes to the next sample right or below (contours half a spacing off the round
    heights, where a surface's crests and zero crossings lie)."""
    edges = np.zeros(height.shape, dtype=bool)
    if not math.isfinite(spacing):
        return edges
    level = np.floor(height / spacing + 0.5)
    edges[:, :-1] |= level[:, :-1] != level[:, 1:]
    edges[:-1, :] |= level[:-1, :] != level[1:, :]
    return edges
