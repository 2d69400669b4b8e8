"""Draws the contractile sheet: deformed mesh coloured by contraction, lifted bands pale, the
bands in contact underlined, a ground grid, a legend and a caption; on a substrate, the
ground under it (``render.ground``) and, on a curved surface, a side view.

On any ground but flat and uniform the sheet is drawn in its substrate's chart (the
coordinates its physics steps, ``crawl_env.physics.substrate``), labelled with what the chart
is: the plan view under a height field, the cylinder unrolled (arc lengths along and around
its axis), the sphere's stereographic projection from its bottom pole. The friction field
is shaded under it, the surface's height drawn as contour lines, and an inset in the
lower-right corner shows the sheet's nodes and the surface's section in a vertical plane
(the one along x or y in which the surface falls most), to scale."""

from __future__ import annotations

import numpy as np

from crawl_env.physics.substrate import Substrate, as_substrate
from crawl_env.render.canvas import INK, Canvas, Color
from crawl_env.render.ground import GRIPPY, SLIPPERY, draw_ground

RELAXED: Color = (214, 226, 240)  # band at zero contraction
CONTRACTED: Color = (200, 40, 40)  # band at max_contraction
CONTACT: Color = (60, 60, 60)  # substrate strip under a band in contact
LIFTED_FILL: Color = (255, 255, 255)
MESH_LINE: Color = (120, 120, 130)
LIFTED_BELOW = 0.5  # a band with friction multiplier below this is drawn as lifted
LIFTED_SHADE = 0.6  # how far a lifted band's colour is mixed towards white
SURFACE_LINE: Color = (150, 120, 80)  # the surface's section in the side view
INSET = (150, 96)  # the side view's size in pixels
CHARTS = {  # what the chart of each surface is, for the label
    "cylinder": "cylinder R = {radius:g} L, unrolled (arc lengths)",
    "sphere": "sphere R = {radius:g} L, stereographic chart",
}


def _mix(a: Color, b: Color, t: float) -> Color:
    t = float(np.clip(t, 0.0, 1.0))
    return tuple(round((1.0 - t) * ca + t * cb) for ca, cb in zip(a, b, strict=True))


LEGEND = [
    (RELAXED, "relaxed band"),
    (CONTRACTED, "fully contracted band"),
    (_mix(RELAXED, LIFTED_FILL, LIFTED_SHADE), "lifted band (pale)"),
    (CONTACT, "band gripping (strip below)"),
]
FIELD_LEGEND = [(GRIPPY, "ground grips more"), (SLIPPERY, "ground grips less")]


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
    substrate=None,
    origin: tuple[float, float] = (0.0, 0.0),
    surface_positions: np.ndarray | None = None,
) -> Canvas:
    """Draw the sheet centred on its body centroid; ``.array()`` of the result is the
    ``(height, width, 3) uint8`` image (its ``texts`` can be inspected).

    ``positions``: ``(n_nodes, 2)`` deformed nodes; ``triangles``: ``(n_elements, 3)``;
    ``element_band``: ``(n_elements,)``; ``contraction``, ``friction``: ``(n_bands,)``.
    Elements are shaded from pale blue (relaxed) to red (``max_contraction``); lifted bands
    (friction multiplier below 0.5) are drawn paler, and a dark strip under each band in
    contact marks the substrate it grips. A legend explains the colours (no per-band
    labels, which would overlap on narrow bands); ``caption`` goes in the top-left corner.

    On a ``substrate`` (any value of the keyword) other than flat and uniform the sheet is
    drawn in its chart (the module docstring): ``origin`` is the point of ``positions``'
    frame over the chart's origin, ``surface_positions`` ``(n_nodes, 3)`` the nodes in 3-D
    in the same frame, for the side view of a curved surface.
    """
    ground = as_substrate(substrate)
    if not ground.is_trivial:
        positions = positions - np.asarray(origin, dtype=np.float64)
    canvas = Canvas(width, height, positions.mean(axis=0), span=2.0 * length)
    draw_ground(canvas, ground, length)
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
    canvas.legend(LEGEND + ([] if ground.friction.is_uniform else FIELD_LEGEND))
    canvas.scale_bar(0.25 * length, f"{0.25 * length:g} L")
    if caption:
        canvas.caption(caption)
    if not ground.is_trivial:
        canvas.text((8.0, 22.0), chart_label(ground))
    if not ground.surface.is_flat and surface_positions is not None:
        origin_3d = np.array([*origin, 0.0])
        side_view(canvas, ground, np.asarray(surface_positions) - origin_3d, length)
    return canvas


def chart_label(ground: Substrate) -> str:
    """What the drawing's coordinates are on ``ground``."""
    surface = ground.surface
    if surface.name in CHARTS:
        return CHARTS[surface.name].format(radius=surface.radius)
    return f"{surface.name}: plan view" if not surface.is_flat else "plan view"


def side_view(canvas: Canvas, ground: Substrate, nodes: np.ndarray, length: float) -> None:
    """An inset in the lower-right corner of ``canvas``: the nodes ``(n_nodes, 3)`` (in the
    chart's frame) and the surface's section through their mean, in the vertical plane
    along x or y in which the surface falls most over a body length, to scale."""
    s = np.linspace(-1.5 * length, 1.5 * length, 121)
    sections = []
    for axis in (0, 1):
        q = np.zeros((s.size, 2))
        q[:, axis] = s
        sections.append(ground.surface.evaluate(q + canvas.center)[0])
    axis = int(np.ptp(sections[1][:, 2]) > np.ptp(sections[0][:, 2]))
    section = sections[axis][:, [axis, 2]]
    view = nodes.mean(axis=0)[[axis, 2]]
    inset = Canvas(*INSET, view, span=2.0 * length)
    inset.polyline(section, SURFACE_LINE, width=2)
    for point in nodes[:, [axis, 2]]:
        inset.circle(point, 1.2, INK)
    inset.draw.rectangle((0, 0, INSET[0] - 1, INSET[1] - 1), outline=INK)
    x0, y0 = canvas.width - INSET[0] - 8, canvas.height - INSET[1] - 8
    canvas.image.paste(inset.image, (x0, y0))
    canvas.text((x0, y0 - 14.0), f"side view ({'xy'[axis]}, z)")
