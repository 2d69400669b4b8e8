"""Draws the contractile sheet: deformed mesh coloured by contraction, lifted bands pale, the
bands in contact underlined, a ground grid, a legend and a caption."""

from __future__ import annotations

import numpy as np

from crawl_env.render.canvas import Canvas, Color

RELAXED: Color = (214, 226, 240)  # band at zero contraction
CONTRACTED: Color = (200, 40, 40)  # band at max_contraction
CONTACT: Color = (60, 60, 60)  # substrate strip under a band in contact
LIFTED_FILL: Color = (255, 255, 255)
MESH_LINE: Color = (120, 120, 130)
LIFTED_BELOW = 0.5  # a band with friction multiplier below this is drawn as lifted
LIFTED_SHADE = 0.6  # how far a lifted band's colour is mixed towards white


def _mix(a: Color, b: Color, t: float) -> Color:
    t = float(np.clip(t, 0.0, 1.0))
    return tuple(round((1.0 - t) * ca + t * cb) for ca, cb in zip(a, b, strict=True))


LEGEND = [
    (RELAXED, "relaxed band"),
    (CONTRACTED, "fully contracted band"),
    (_mix(RELAXED, LIFTED_FILL, LIFTED_SHADE), "lifted band (pale)"),
    (CONTACT, "band gripping (strip below)"),
]


def draw_sheet(
    positions: np.ndarray,
    triangles: np.ndarray,
    element_band: np.ndarray,
    contraction: np.ndarray,
    friction: np.ndarray,
    max_contraction: float,
    length: float,
    width: int = 480,
    height: int = 480,
    caption: str | None = None,
) -> Canvas:
    """Draw the sheet centred on its body centroid; ``.array()`` of the result is the
    ``(height, width, 3) uint8`` image (its ``texts`` can be inspected).

    ``positions``: ``(n_nodes, 2)`` deformed nodes; ``triangles``: ``(n_elements, 3)``;
    ``element_band``: ``(n_elements,)``; ``contraction``, ``friction``: ``(n_bands,)``.
    Elements are shaded from pale blue (relaxed) to red (``max_contraction``); lifted bands
    (friction multiplier below 0.5) are drawn paler, and a dark strip under each band in
    contact marks the substrate it grips. A legend explains the colours (no per-band
    labels, which would overlap on narrow bands); ``caption`` goes in the top-left corner.
    """
    canvas = Canvas(width, height, positions.mean(axis=0), span=2.0 * length)
    canvas.ground_grid(0.25 * length)
    lifted = np.asarray(friction) < LIFTED_BELOW
    level = np.asarray(contraction) / max(max_contraction, 1e-12)
    for corners, band in zip(positions[triangles], element_band, strict=True):
        fill = _mix(RELAXED, CONTRACTED, level[band])
        if lifted[band]:
            fill = _mix(fill, LIFTED_FILL, LIFTED_SHADE)
        canvas.polygon(corners, fill=fill, outline=MESH_LINE)
    below = positions[:, 1].min() - 0.04 * length
    for band in np.flatnonzero(~lifted):
        xs = positions[triangles[element_band == band]][..., 0]
        canvas.polyline(np.array([[xs.min(), below], [xs.max(), below]]), CONTACT, width=4.0)
    canvas.legend(LEGEND)
    canvas.scale_bar(0.25 * length, f"{0.25 * length:g} L")
    if caption:
        canvas.caption(caption)
    return canvas
