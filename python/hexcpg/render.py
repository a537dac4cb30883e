"""Top-down pictures of an episode (matplotlib, Agg)."""

from __future__ import annotations

import math

import numpy as np


def draw_top_down(obstacles: np.ndarray, path: np.ndarray, trajectory: np.ndarray, body_size: tuple[float, float],
                  size: int = 480) -> np.ndarray:
    """An RGB image (``size`` x ``size`` x 3, uint8) of the terrain around the robot: obstacles
    shaded by height, the desired path, the body's trail and the robot's footprint (the body's
    ``body_size`` = (length, width), m, with a nose marking its front)."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Polygon

    t, x, y, yaw = trajectory[-1]
    half = 2.5
    fig = Figure(figsize=(size / 100, size / 100), dpi=100)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes([0, 0, 1, 1])
    ax.set_facecolor("#f4f1ea")
    for cx, cy, hx, hy, oyaw, h in obstacles:
        if abs(cx - x) > half + 0.5 or abs(cy - y) > half + 0.5:
            continue
        c, s = math.cos(oyaw), math.sin(oyaw)
        pts = [(cx + c * px - s * py, cy + s * px + c * py) for px, py in ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))]
        shade = 0.75 - 0.6 * min(h / 0.10, 1.0)
        ax.add_patch(Polygon(pts, closed=True, color=(shade, shade, shade), lw=0))
    ax.plot(path[:, 0], path[:, 1], "--", color="tab:blue", lw=1.5)
    ax.plot(trajectory[:, 1], trajectory[:, 2], "-", color="tab:red", lw=2)
    c, s = math.cos(yaw), math.sin(yaw)
    bx, by = body_size[0] / 2, body_size[1] / 2
    outline = ((-bx, -by), (bx, -by), (bx + 0.5 * by, 0.0), (bx, by), (-bx, by))
    body = [(x + c * px - s * py, y + s * px + c * py) for px, py in outline]
    ax.add_patch(Polygon(body, closed=True, color="tab:orange", alpha=0.9))
    ax.text(x - half + 0.1, y + half - 0.3, f"t = {t:.1f} s", fontsize=10)
    ax.set_xlim(x - half, x + half)
    ax.set_ylim(y - half, y + half)
    ax.set_aspect("equal")
    ax.axis("off")
    canvas.draw()
    img = np.asarray(canvas.buffer_rgba())[:, :, :3].copy()
    return img
