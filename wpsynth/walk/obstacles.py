"""Obstacles on the floor for goal planning: rectangles and discs that no footprint may come
closer to than a clearance, read from a TOML file.

**File format** (all lengths in metres, angles in degrees, in the world frame of the walk: the
origin midway between the soles of the first standing posture, x forward, y to the left)::

    clearance = 0.05            # [m] >= 0, optional (default 0.05)

    [[rectangle]]               # any number of them
    center = [1.0, 0.0]         # [m] x, y of its centre
    size = [0.3, 0.3]           # [m] side lengths along its own x and y, > 0
    yaw = 0.0                   # [deg] rotation about the vertical, optional (default 0)

    [[disc]]                    # any number of them
    center = [2.0, -0.5]        # [m]
    radius = 0.2                # [m] > 0

**Meaning.** A placed sole (its rectangle, :class:`..model.robot.FootGeometry`) is clear when
its distance to every obstacle is at least ``clearance``: no point of the sole, in particular no
corner, lies inside an obstacle inflated by the clearance. The swing foot's sweep between its
two footprints is taken as the convex hull of the two soles' corners (conservative: it holds
every intermediate pose on the straight interpolation between them), and must be clear too.

Errors name the file, the field and the reason (:class:`..errors.SpecError`), e.g.
``room.toml: rectangle[1].size: expected a list of 2 numbers > 0, got [0.3]``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SpecError
from ..model.fields import number, numbers, read_toml, table_array
from ..model.support import polygon_distance, polygon_separation

DEFAULT_CLEARANCE = 0.05  # [m]


@dataclass(frozen=True)
class Rectangle:
    """A rectangular obstacle.

    Attributes
    ----------
    center: World position of its centre ``(x, y)`` [m].
    size: Side lengths along its own x and y axes [m].
    yaw: Rotation of its x axis from the world x axis, counter-clockwise [deg].
    """

    center: tuple[float, float]
    size: tuple[float, float]
    yaw: float = 0.0

    def corners(self) -> np.ndarray:
        """The four corners (4 x 2, counter-clockwise) in the world [m]."""
        hx, hy = 0.5 * self.size[0], 0.5 * self.size[1]
        c, s = math.cos(math.radians(self.yaw)), math.sin(math.radians(self.yaw))
        local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
        return local @ np.array([[c, s], [-s, c]]) + np.asarray(self.center)

    @property
    def radius(self) -> float:
        """Radius of its circumscribed circle [m]."""
        return 0.5 * math.hypot(*self.size)

    def axis_gap(self, points: Sequence[tuple[float, float]]) -> float:
        """Gap [m] between the points and the rectangle along the rectangle's own two axes (the
        separating-axis bound: never more than the true distance of their convex hull, so a gap
        at least the clearance proves the hull clear without :meth:`distance`).
        """
        c, s = math.cos(math.radians(self.yaw)), math.sin(math.radians(self.yaw))
        ox, oy = self.center
        hx, hy = 0.5 * self.size[0], 0.5 * self.size[1]
        us = [(x - ox) * c + (y - oy) * s for x, y in points]
        vs = [-(x - ox) * s + (y - oy) * c for x, y in points]
        return max(min(us) - hx, -hx - max(us), min(vs) - hy, -hy - max(vs))

    @functools.cached_property
    def _corner_tuples(self) -> list[tuple[float, float]]:
        return [(float(x), float(y)) for x, y in self.corners()]

    def edge_gap(self, polygon: Sequence[tuple[float, float]]) -> float:
        """The separating-axis gap [m] along the edge normals of a convex polygon
        (counter-clockwise) and the rectangle's own axes: a lower bound of their distance.
        """
        return max(self.axis_gap(polygon), _edge_separation(polygon, self._corner_tuples))

    def distance(self, polygon: np.ndarray) -> float:
        """Distance [m] from a convex polygon (k x 2, counter-clockwise) to the rectangle (0 when
        they overlap).
        """
        return max(float(polygon_separation(polygon, self.corners())[0]), 0.0)

    def point_distance(self, points: np.ndarray) -> np.ndarray:
        """Distance [m] of each point (n x 2) to the rectangle (0 inside)."""
        c, s = math.cos(math.radians(self.yaw)), math.sin(math.radians(self.yaw))
        d = np.asarray(points, float) - np.asarray(self.center)
        u = np.abs(d[..., 0] * c + d[..., 1] * s) - 0.5 * self.size[0]
        v = np.abs(-d[..., 0] * s + d[..., 1] * c) - 0.5 * self.size[1]
        return np.hypot(np.maximum(u, 0.0), np.maximum(v, 0.0))


@dataclass(frozen=True)
class Disc:
    """A circular obstacle.

    Attributes
    ----------
    center: World position of its centre ``(x, y)`` [m].
    radius: Its radius [m].
    """

    center: tuple[float, float]
    radius: float

    def distance(self, polygon: np.ndarray) -> float:
        """Distance [m] from a convex polygon (k x 2, counter-clockwise) to the disc."""
        pts = [tuple(p) for p in np.asarray(polygon, float)]
        if _edge_separation(pts, [tuple(self.center)]) <= 0.0:
            return 0.0  # the centre is inside the polygon
        return max(float(polygon_distance(polygon, [self.center])[0]) - self.radius, 0.0)

    def edge_gap(self, polygon: Sequence[tuple[float, float]]) -> float:
        """Lower bound [m] of the distance of a convex polygon (counter-clockwise) to the disc:
        the centre's largest distance outside an edge line, less the radius (the true distance
        is at least the distance to any line that has the polygon on its other side).
        """
        return _edge_separation(polygon, [tuple(self.center)]) - self.radius

    def point_distance(self, points: np.ndarray) -> np.ndarray:
        """Distance [m] of each point (n x 2) to the disc (0 inside)."""
        d = np.linalg.norm(np.asarray(points, float) - np.asarray(self.center), axis=-1)
        return np.maximum(d - self.radius, 0.0)


Shape = Rectangle | Disc


@dataclass(frozen=True)
class Obstacles:
    """The obstacles of a room and the clearance every footprint keeps from them.

    Attributes
    ----------
    clearance: Smallest distance [m] of any sole point from any obstacle.
    rectangles, discs: The obstacles, in file order.
    source: The file they were read from ('' if built in code).
    """

    clearance: float = DEFAULT_CLEARANCE
    rectangles: tuple[Rectangle, ...] = ()
    discs: tuple[Disc, ...] = ()
    source: str = ""

    @property
    def shapes(self) -> tuple[Shape, ...]:
        """Every obstacle, rectangles first."""
        return (*self.rectangles, *self.discs)

    def __len__(self) -> int:
        return len(self.rectangles) + len(self.discs)

    def moved(self, x: float, y: float, yaw: float) -> Obstacles:
        """The same obstacles seen from another frame: each point ``p`` becomes
        ``R(yaw) p + (x, y)`` (``yaw`` [rad]), rectangles turn by ``yaw``.
        """
        c, s = math.cos(yaw), math.sin(yaw)

        def move(p: tuple[float, float]) -> tuple[float, float]:
            return (c * p[0] - s * p[1] + x, s * p[0] + c * p[1] + y)

        rects = tuple(
            Rectangle(move(r.center), r.size, r.yaw + math.degrees(yaw)) for r in self.rectangles
        )
        discs = tuple(Disc(move(d.center), d.radius) for d in self.discs)
        return Obstacles(self.clearance, rects, discs, self.source)

    def describe(self, shape: Shape) -> str:
        """``rectangle[i]`` or ``disc[i]`` (0-based, file order) of one of the obstacles."""
        if isinstance(shape, Rectangle):
            return f"rectangle[{self.rectangles.index(shape)}]"
        return f"disc[{self.discs.index(shape)}]"

    def blocking(self, polygon: np.ndarray) -> Shape | None:
        """The first obstacle closer than the clearance to a convex polygon (k x 2,
        counter-clockwise, world) [m], or None when the polygon is clear.
        """
        pts = None
        for sh in self.shapes:
            pts = pts if pts is not None else [tuple(p) for p in np.asarray(polygon, float)]
            # cheap bounds first: the separating-axis gaps are lower bounds of the distance
            # (clear when at least the clearance); a negative full gap (the rectangle's axes and
            # the polygon's edge normals, or the disc's centre inside every edge) is an overlap
            cheap = sh.axis_gap(pts) if isinstance(sh, Rectangle) else -math.inf
            if cheap >= self.clearance:
                continue
            gap = sh.edge_gap(pts)
            if gap >= self.clearance:
                continue
            if gap < 0.0 if isinstance(sh, Rectangle) else gap < -sh.radius:
                return sh  # they overlap
            # apart: the exact distance decides (a rectangle's full gap >= 0 means disjoint)
            exact = (
                float(polygon_distance(polygon, sh.corners())[0]) if isinstance(sh, Rectangle)
                else sh.distance(polygon)
            )  # fmt: skip
            if exact < self.clearance:
                return sh
        return None


def _edge_separation(
    polygon: Sequence[tuple[float, float]], points: Sequence[tuple[float, float]]
) -> float:
    """The largest distance, over the edges of a convex polygon (counter-clockwise), by which
    every one of ``points`` lies outside that edge's line (negative: some point is inside every
    edge's half-plane). A lower bound of the distance between the polygon and the points' hull.
    """
    best = -math.inf
    n = len(polygon)
    for i in range(n):
        (ax, ay), (bx, by) = polygon[i], polygon[(i + 1) % n]
        ex, ey = bx - ax, by - ay
        norm = math.hypot(ex, ey)
        if norm > 0.0:
            best = max(best, min(ey * (x - ax) - ex * (y - ay) for x, y in points) / norm)
    return best


# -------------------------------------------------------------------------------------------------
# the file
# -------------------------------------------------------------------------------------------------
def _pair(path: Path, fld: str, value: Any, positive: bool = False) -> tuple[float, float]:
    return numbers(path, fld, value, 2, positive)  # type: ignore[return-value]


def _only(path: Path, fld: str, table: dict, allowed: Iterable[str]) -> None:
    allowed = tuple(allowed)
    for k in table:
        if k not in allowed:
            raise SpecError(path, f"{fld}.{k}" if fld else k, f"unknown field (have: "
                            f"{', '.join(allowed)})")  # fmt: skip


def parse_obstacles(data: dict, path: str | Path = "<obstacles>") -> Obstacles:
    """Type-check the parsed TOML of an obstacle file (module docstring)."""
    path = Path(path)
    _only(path, "", data, ("clearance", "rectangle", "disc"))
    clearance = number(path, "clearance", data.get("clearance", DEFAULT_CLEARANCE), 0.0)
    rects = []
    for i, t in enumerate(table_array(path, data, "rectangle")):
        fld = f"rectangle[{i}]"
        _only(path, fld, t, ("center", "size", "yaw"))
        for k in ("center", "size"):
            if k not in t:
                raise SpecError(path, f"{fld}.{k}", "missing")
        yaw = number(path, f"{fld}.yaw", t.get("yaw", 0.0), -360.0, 360.0)
        rects.append(
            Rectangle(_pair(path, f"{fld}.center", t["center"]),
                      _pair(path, f"{fld}.size", t["size"], positive=True), yaw)
        )  # fmt: skip
    discs = []
    for i, t in enumerate(table_array(path, data, "disc")):
        fld = f"disc[{i}]"
        _only(path, fld, t, ("center", "radius"))
        for k in ("center", "radius"):
            if k not in t:
                raise SpecError(path, f"{fld}.{k}", "missing")
        r = number(path, f"{fld}.radius", t["radius"], 0.0, lo_open=True)
        discs.append(Disc(_pair(path, f"{fld}.center", t["center"]), r))
    return Obstacles(clearance, tuple(rects), tuple(discs), str(path))


def load_obstacles(path: str | Path) -> Obstacles:
    """Read an obstacle file (module docstring); errors are one-line :class:`SpecError`."""
    return parse_obstacles(read_toml(path, "obstacle file"), path)


# -------------------------------------------------------------------------------------------------
# in a walk file: /walks/<name>/obstacles
# -------------------------------------------------------------------------------------------------
def write_obstacles(group, obstacles: Obstacles) -> None:
    """Store ``obstacles`` as ``group/obstacles`` (``docs/format.md``): attribute
    ``clearance`` [m], datasets ``rectangles`` (R x 5: x, y, size x, size y [m], yaw [deg]) and
    ``discs`` (D x 3: x, y, radius [m]).
    """
    g = group.create_group("obstacles")
    g.attrs["clearance"] = float(obstacles.clearance)
    g.attrs["source"] = obstacles.source
    r = np.array([[*o.center, *o.size, o.yaw] for o in obstacles.rectangles], float)
    d = np.array([[*o.center, o.radius] for o in obstacles.discs], float)
    g.create_dataset("rectangles", data=r.reshape(-1, 5))
    g["rectangles"].attrs["columns"] = "x y size_x size_y yaw"
    g["rectangles"].attrs["units"] = "m, m, m, m, deg"
    g.create_dataset("discs", data=d.reshape(-1, 3))
    g["discs"].attrs["columns"] = "x y radius"
    g["discs"].attrs["units"] = "m"


def read_obstacles(group) -> Obstacles | None:
    """The obstacles stored under ``group/obstacles`` (None when there are none)."""
    if "obstacles" not in group:
        return None
    g = group["obstacles"]
    rects = tuple(
        Rectangle((float(a), float(b)), (float(c), float(d)), float(e))
        for a, b, c, d, e in np.asarray(g["rectangles"][()]).reshape(-1, 5)
    )
    rows = np.asarray(g["discs"][()]).reshape(-1, 3)
    discs = tuple(Disc((float(a), float(b)), float(c)) for a, b, c in rows)
    src = g.attrs.get("source", "")
    return Obstacles(float(g.attrs["clearance"]), rects, discs, str(src))


def __getattr__(name: str):
    """``read_gait_obstacles``, now :func:`wpsynth.walk.walk_file.read_walk_obstacles`."""
    from ..deprecation import module_getattr

    old = {"read_gait_obstacles": "wpsynth.walk.walk_file:read_walk_obstacles"}
    return module_getattr(__name__, old)(name)
