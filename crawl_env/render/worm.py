"""Draw a worm state: the ground under it, body, head, centroid track, ground grid, scale bar
and caption."""

from __future__ import annotations

import numpy as np

from crawl_env.render.canvas import Canvas
from crawl_env.render.ground import draw_ground

BODY = (60, 110, 170)
HEAD = (200, 60, 50)
TRACK = (120, 170, 90)


def draw_worm(
    x: np.ndarray,
    track: np.ndarray,
    length: float,
    width: int = 480,
    height: int = 320,
    caption: str | None = None,
    substrate=None,
) -> Canvas:
    """Draw nodes ``x: (n_nodes, 2)`` and centroid ``track: (m, 2)``; ``.array()`` of the
    result is the ``(H, W, 3) uint8`` image (its ``texts`` can be inspected).

    The view follows the centroid and spans two body lengths across; a ground grid every
    quarter body length stays fixed to the substrate, so the motion shows. ``caption``
    (e.g. the elapsed time and the distance travelled) goes in the top-left corner. On a
    ``substrate`` (any value of the keyword) the ground is drawn under the worm in chart
    coordinates (``render.ground``): friction shaded, sand where it grips more, ice where
    less, and the height's contour lines.
    """
    canvas = Canvas(width, height, center=x.mean(axis=0), span=2.0 * length)
    draw_ground(canvas, substrate, length)
    canvas.ground_grid(0.25 * length)
    canvas.polyline(track, TRACK, width=2)
    canvas.polyline(x, BODY, width=max(2.0, 0.04 * length * canvas.scale))
    for node in x[1:]:
        canvas.circle(node, 2.5, BODY)
    canvas.circle(x[0], 5.0, HEAD)
    if len(track):
        canvas.circle(track[-1], 3.0, TRACK)
    canvas.scale_bar(0.25 * length, f"{0.25 * length:g} L")
    if caption:
        canvas.caption(caption)
    return canvas
