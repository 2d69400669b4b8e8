"""Draws the contractile sheet: deformed mesh coloured by contraction, lifted bands marked."""

from __future__ import annotations

import numpy as np

from crawl_env.render.canvas import Canvas, Color

RELAXED: Color = (214, 226, 240)  # band at zero contraction
CONTRACTED: Color = (200, 40, 40)  # band at max_contraction
CONTACT: Color = (60, 60, 60)  # substrate strip under a band in contact
LIFTED_FILL: Color = (255, 255, 255)
MESH_LINE: Color = (120, 120, 130)
LIFTED_BELOW = 0.5  # a band with friction multiplier below this is drawn as lifted


def _mix(a: Color, b: Color, t: float) -> Color:
    t = float(np.clip(t, 0.0, 1.0))
    return tuple(round((1.0 - t) * ca + t * cb) for ca, cb in zip(a, b, strict=True))


def render_sheet(
    positions: np.ndarray,
    triangles: np.ndarray,
    element_band: np.ndarray,
    contraction: np.ndarray,
    friction: np.ndarray,
    max_contraction: float,
    length: float,
    width: int = 480,
    height: int = 480,
) -> np.ndarray:
    """The sheet as an ``(height, width, 3) uint8`` image centred on its body centroid.

    ``positions``: ``(n_nodes, 2)`` deformed nodes; ``triangles``: ``(n_elements, 3)``;
    ``element_band``: ``(n_elements,)``; ``contraction``, ``friction``: ``(n_bands,)``.
    Elements are shaded from pale blue (relaxed) to red (``max_contraction``); lifted bands
    (friction multiplier below 0.5) are drawn pale with a "lifted" label, and a dark strip
    under each band in contact marks the substrate it grips.
    """
    canvas = Canvas(width, height, positions.mean(axis=0), span=2.0 * length)
    lifted = np.asarray(friction) < LIFTED_BELOW
    level = np.asarray(contraction) / max(max_contraction, 1e-12)
    for corners, band in zip(positions[triangles], element_band, strict=True):
        fill = _mix(RELAXED, CONTRACTED, level[band])
        if lifted[band]:
            fill = _mix(fill, LIFTED_FILL, 0.6)
        canvas.polygon(corners, fill=fill, outline=MESH_LINE)
    below = positions[:, 1].min() - 0.04 * length
    for band in range(len(lifted)):
        xs = positions[triangles[element_band == band]][..., 0]
        left, right = xs.min(), xs.max()
        if lifted[band]:
            x_px, y_px = canvas.to_px(np.array([left, below]))[0]
            canvas.text((x_px, y_px - 4.0), "lifted")
        else:
            canvas.polyline(np.array([[left, below], [right, below]]), CONTACT, width=4.0)
    canvas.scale_bar(0.25 * length, "0.25 L")
    return canvas.array()
