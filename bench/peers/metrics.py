"""Shared yardsticks of the peer benchmark (numpy only: imported by both venvs).

Both sides are measured the same way: the ZMP of the summed contact wrenches on the floor plane,
its signed distance to the convex hull of the soles in contact (a 0.2 x 0.1 m rectangle centred
on each sole frame), the per-foot CoP in its own sole frame, and the mechanical energy
``sum_t sum_j |tau_j qd_j| dt``.
"""

from __future__ import annotations

import numpy as np

SOLE_HALF = (0.10, 0.05)  # [m] half length / half width of the 0.2 x 0.1 m sole
CROC_BOX_HALF = (0.05, 0.025)  # [m] half sizes of Crocoddyl's own 0.1 x 0.05 m CoP box


def rectangle_in_world(rotation: np.ndarray, translation: np.ndarray, half: tuple) -> np.ndarray:
    """Corners (4 x 3) of a ``2 half[0] x 2 half[1]`` rectangle centred on a sole frame."""
    hx, hy = half
    local = np.array([[hx, hy, 0.0], [-hx, hy, 0.0], [-hx, -hy, 0.0], [hx, -hy, 0.0]])
    return local @ np.asarray(rotation).T + np.asarray(translation)


def convex_hull_2d(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise hull vertices (Andrew's monotone chain) of ``points`` (N x 2).

    Coordinates are snapped to 1 nm first: corners that share an x up to rounding would
    otherwise sort off their line, and dropping "collinear" points would cut the hull.
    """
    snapped = np.round(np.asarray(points, float)[:, :2], 9)
    pts = sorted({(float(x), float(y)) for x, y in snapped})
    if len(pts) <= 2:
        return np.array(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 1e-12:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 1e-12:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def polygon_margin(hull: np.ndarray, point: np.ndarray) -> float:
    """Signed distance [m] of ``point`` to the edges of a CCW convex polygon (> 0 inside)."""
    p = np.asarray(point, float)[:2]
    if len(hull) < 3:  # a segment (one edge on the floor): distance to it, negative
        a, b = hull[0], hull[-1]
        ab = b - a
        s = np.clip(np.dot(p - a, ab) / max(np.dot(ab, ab), 1e-18), 0.0, 1.0)
        return -float(np.linalg.norm(p - (a + s * ab)))
    a = hull
    b = np.roll(hull, -1, axis=0)
    e = b - a
    n = np.column_stack([e[:, 1], -e[:, 0]]) / np.linalg.norm(e, axis=1)[:, None]  # outward
    return float(np.min(-np.sum((p - a) * n, axis=1)))


def zmp_on_floor(wrench_world: np.ndarray, floor_z: float) -> np.ndarray:
    """ZMP (x, y) of a world wrench (force, moment about the origin) on the plane z = floor_z."""
    f, m = wrench_world[:3], wrench_world[3:]
    m_p = m - np.cross([0.0, 0.0, floor_z], f)  # moment about (0, 0, floor_z)
    return np.array([-m_p[1] / f[2], m_p[0] / f[2]])


def cop_in_sole(wrench_world: np.ndarray, rotation: np.ndarray, translation: np.ndarray):
    """(CoP x, y in the sole frame [m], normal force [N]) of a foot's world wrench."""
    R, p = np.asarray(rotation), np.asarray(translation)
    f_w, m_w = wrench_world[:3], wrench_world[3:]
    m_at_sole = m_w - np.cross(p, f_w)
    f, m = R.T @ f_w, R.T @ m_at_sole
    if f[2] <= 1e-9:
        return np.array([np.nan, np.nan]), float(f[2])
    return np.array([-m[1] / f[2], m[0] / f[2]]), float(f[2])


def box_margin(cop: np.ndarray, half: tuple) -> float:
    """Signed distance [m] of a sole-frame CoP to the edges of a centred box (> 0 inside)."""
    if not np.all(np.isfinite(cop)):
        return float("nan")
    return float(min(half[0] - abs(cop[0]), half[1] - abs(cop[1])))


def nanmin(values) -> float | None:
    """Minimum ignoring NaN; None if there is none."""
    v = np.asarray([x for x in values if x is not None], float)
    v = v[np.isfinite(v)]
    return float(v.min()) if v.size else None


def emit_json(obj, path) -> None:
    """Write ``obj`` as indented JSON to ``path`` (a Path), or print it when ``path`` is None."""
    import json

    doc = json.dumps(obj, indent=1)
    if path:
        path.write_text(doc)
    else:
        print(doc)
