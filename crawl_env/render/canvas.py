"""A world-to-pixel canvas on Pillow, shared by the body renderers."""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw

Color = tuple[int, int, int]

BACKGROUND: Color = (250, 248, 240)
INK: Color = (40, 40, 40)
GRID: Color = (222, 218, 205)  # ground grid, a shade darker than the background


class Canvas:
    """An ``(height, width, 3)`` RGB image showing the world box centred on ``center``.

    ``span`` is the world width shown across the image, in body lengths; the vertical
    span follows from the aspect ratio, so a circle stays a circle.
    """

    def __init__(self, width: int, height: int, center: np.ndarray, span: float):
        self.width, self.height = int(width), int(height)
        self.center = np.asarray(center, dtype=np.float64)
        self.scale = self.width / float(span)  # pixels per body length
        self.image = Image.new("RGB", (self.width, self.height), BACKGROUND)
        self.draw = ImageDraw.Draw(self.image)
        self.texts: list[tuple[str, tuple[float, float, float, float]]] = []  # text, box

    def to_px(self, points: np.ndarray) -> list[tuple[float, float]]:
        """World points ``(m, 2)`` to pixel tuples, y pointing up on the screen."""
        p = (np.asarray(points, dtype=np.float64).reshape(-1, 2) - self.center) * self.scale
        px = p[:, 0] + self.width / 2.0
        py = self.height / 2.0 - p[:, 1]
        return list(zip(px.tolist(), py.tolist(), strict=True))

    def polyline(self, points: np.ndarray, color: Color, width: float = 2.0) -> None:
        if len(points) >= 2:
            self.draw.line(self.to_px(points), fill=color, width=max(1, round(width)))

    def polygon(self, points: np.ndarray, fill: Color, outline: Color | None = None) -> None:
        self.draw.polygon(self.to_px(points), fill=fill, outline=outline)

    def circle(self, point: np.ndarray, radius_px: float, fill: Color) -> None:
        """A disc at ``point``; a point outside the frame (a goal out of view) is an arrow
        of the same colour on the frame's edge, pointing towards it."""
        (x, y), r = self.to_px(point)[0], radius_px
        if 0.0 <= x < self.width and 0.0 <= y < self.height:
            self.draw.ellipse((x - r, y - r, x + r, y + r), fill=fill)
        else:
            self.edge_arrow(np.array([x, y]), fill)

    def edge_arrow(self, target_px: np.ndarray, fill: Color, size: float = 18.0) -> None:
        """A narrow triangle (``size`` pixels long) just inside the frame's edge on the line
        from its centre to the pixel ``target_px`` (outside the frame), its tip towards it."""
        middle = np.array([self.width, self.height]) / 2.0
        direction = (target_px - middle) / np.linalg.norm(target_px - middle)
        reach = (middle - 4.0) / np.maximum(np.abs(direction), 1e-12)  # to each edge
        tip = middle + direction * reach.min()
        normal = np.array([-direction[1], direction[0]])
        back = tip - size * direction
        corners = [tip, back + 0.3 * size * normal, back - 0.3 * size * normal]
        self.draw.polygon([tuple(c) for c in corners], fill=fill, outline=INK)

    def scale_bar(self, length: float, label: str) -> None:
        """A bar of ``length`` world units in the lower-left corner, labelled."""
        x0, y0 = 12.0, self.height - 14.0
        x1 = x0 + length * self.scale
        self.draw.line([(x0, y0), (x1, y0)], fill=INK, width=3)
        for x in (x0, x1):
            self.draw.line([(x, y0 - 5), (x, y0 + 5)], fill=INK, width=2)
        self.text((x0, y0 - 18), label)

    def text(self, xy_px: tuple[float, float], text: str, color: Color = INK) -> None:
        """Draw ``text`` with its top-left corner at ``xy_px``; its box is kept in ``texts``."""
        self.draw.text(xy_px, text, fill=color)
        self.texts.append((text, self.draw.textbbox(xy_px, text)))

    def ground_grid(self, spacing: float, color: Color = GRID) -> None:
        """Lines every ``spacing`` world units, fixed to the ground: as the view follows a
        body, the grid slides under it, so its motion is visible."""
        half = 0.5 * np.array([self.width, self.height]) / self.scale
        low, high = self.center - half, self.center + half
        for x in np.arange(np.ceil(low[0] / spacing), high[0] / spacing + 1) * spacing:
            self.polyline(np.array([[x, low[1]], [x, high[1]]]), color, width=1)
        for y in np.arange(np.ceil(low[1] / spacing), high[1] / spacing + 1) * spacing:
            self.polyline(np.array([[low[0], y], [high[0], y]]), color, width=1)

    def caption(self, text: str) -> None:
        """One line of text in the top-left corner."""
        self.text((8.0, 6.0), text)

    def legend(self, entries: list[tuple[Color, str]]) -> None:
        """Colour swatches with labels, one per line, in the top-right corner."""
        size, gap = 10.0, 4.0
        widths = [self.draw.textlength(label) for _, label in entries]
        x0 = self.width - 8.0 - size - gap - max(widths)
        for i, (color, label) in enumerate(entries):
            y0 = 6.0 + i * (size + 6.0)
            self.draw.rectangle((x0, y0, x0 + size, y0 + size), fill=color, outline=INK)
            self.text((x0 + size + gap, y0 - 1.0), label)

    def array(self) -> np.ndarray:
        """The image as ``(height, width, 3) uint8``."""
        return np.asarray(self.image, dtype=np.uint8).copy()
