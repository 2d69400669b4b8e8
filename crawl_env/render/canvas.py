"""A world-to-pixel canvas on Pillow, shared by the body renderers."""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw

Color = tuple[int, int, int]

BACKGROUND: Color = (250, 248, 240)
INK: Color = (40, 40, 40)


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
        (x, y), r = self.to_px(point)[0], radius_px
        self.draw.ellipse((x - r, y - r, x + r, y + r), fill=fill)

    def scale_bar(self, length: float, label: str) -> None:
        """A bar of ``length`` world units in the lower-left corner, labelled."""
        x0, y0 = 12.0, self.height - 14.0
        x1 = x0 + length * self.scale
        self.draw.line([(x0, y0), (x1, y0)], fill=INK, width=3)
        for x in (x0, x1):
            self.draw.line([(x, y0 - 5), (x, y0 + 5)], fill=INK, width=2)
        self.draw.text((x0, y0 - 18), label, fill=INK)

    def text(self, xy_px: tuple[float, float], text: str, color: Color = INK) -> None:
        self.draw.text(xy_px, text, fill=color)

    def array(self) -> np.ndarray:
        """The image as ``(height, width, 3) uint8``."""
        return np.asarray(self.image, dtype=np.uint8).copy()
