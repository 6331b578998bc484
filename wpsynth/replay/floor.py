"""Obstacles on the floor in a top view (the path plot of a gait planned around them)."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.patches import Circle, Polygon

from ..model.support import convex_hull
from ..walk.obstacles import Obstacles


def draw_obstacles(ax: Axes, obstacles: Obstacles) -> None:
    """Fill each obstacle (grey, gid ``"obstacle:<i>"``) and outline it grown by the clearance
    (dashed, gid ``"clearance:<i>"``).
    """
    c = obstacles.clearance
    for i, sh in enumerate(obstacles.shapes):
        if hasattr(sh, "corners"):
            v = sh.corners()
            ax.add_patch(
                Polygon(v, closed=True, color="0.55", alpha=0.6, lw=0, gid=f"obstacle:{i}")
            )
            a = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False)
            ring = np.vstack([p + c * np.column_stack([np.cos(a), np.sin(a)]) for p in v])
            hull = convex_hull(ring).vertices
            ax.add_patch(
                Polygon(hull, closed=True, fill=False, ls="--", lw=0.7, ec="0.4",
                        gid=f"clearance:{i}")
            )  # fmt: skip
        else:
            ax.add_patch(Circle(sh.center, sh.radius, color="0.55", alpha=0.6, lw=0,
                                gid=f"obstacle:{i}"))  # fmt: skip
            ax.add_patch(Circle(sh.center, sh.radius + c, fill=False, ls="--", lw=0.7, ec="0.4",
                                gid=f"clearance:{i}"))  # fmt: skip
    ax.autoscale_view()
