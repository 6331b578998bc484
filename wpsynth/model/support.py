"""Planar geometry of the soles and their supports: convex hulls, support polygons of the contact
modes, margins, half-spaces, and the batched per-sample margins, separations and offsets the
verifier (:mod:`wpsynth.check`) and the walk planner use.

Everything is in the floor plane (world xy) [m]. The batched functions take one polygon per
sample (N x K x 2) and are written so that the same sample gives the same bits whatever the
batch: the verifier's reported margins do not depend on how its samples are grouped.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np
from numpy.typing import ArrayLike

from .nnls import run_length

__all__ = [
    "HEEL",
    "HULL_TOL",
    "TOE",
    "ContactMode",
    "ConvexPolygon",
    "convex_hull",
    "cross2",
    "edge_distances",
    "heel_edge",
    "hull_margins",
    "hull_spans",
    "offset_polygon",
    "place_sole",
    "polygon_distance",
    "polygon_margins",
    "polygon_separation",
    "segment_margins",
    "sole_vertices",
    "support_polygon",
    "toe_edge",
]

HULL_TOL: float = 1e-12
"""Default relative tolerance of :func:`convex_hull` (times ``max(1, max |coordinate|)``) [-]."""

HEEL: tuple[int, int] = (3, 0)
"""Row indices of the heel-edge corners in the output of :func:`sole_vertices`."""

TOE: tuple[int, int] = (1, 2)
"""Row indices of the toe-edge corners in the output of :func:`sole_vertices`."""


def cross2(o: ArrayLike, a: ArrayLike, b: ArrayLike) -> np.ndarray:
    """Z-component of ``(a - o) x (b - o)`` [m^2] along the last axis (... x 2 each, broadcast);
    positive for a counter-clockwise turn o -> a -> b.
    """
    o, a, b = np.asarray(o), np.asarray(a), np.asarray(b)
    return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (
        b[..., 0] - o[..., 0]
    )


@dataclass(frozen=True, eq=False)
class ConvexPolygon:
    """Convex polygon in the floor plane (world xy, or any 2-D frame) [m].

    Attributes
    ----------
    vertices
        K x 2 vertices [m], counter-clockwise, without repeated points or collinear interior
        points. K = 1 (a point) and K = 2 (a segment) represent degenerate supports. Build it with
        :func:`convex_hull` from an arbitrary point set. Stored as a read-only copy; equality is
        identity (compare ``vertices`` with numpy for value equality).
    """

    vertices: np.ndarray

    def __post_init__(self) -> None:
        v = np.array(self.vertices, dtype=float, copy=True)
        if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 1:
            raise ValueError(f"vertices must be K x 2 with K >= 1, got shape {v.shape}")
        if not np.all(np.isfinite(v)):
            raise ValueError("vertices must be finite")
        k = v.shape[0]
        if k == 2 and np.array_equal(v[0], v[1]):
            raise ValueError("a segment needs two distinct vertices")
        if k >= 3:
            for i in range(k):
                if float(cross2(v[i - 1], v[i], v[(i + 1) % k])) <= 0.0:
                    raise ValueError(
                        "vertices must be strictly convex and counter-clockwise "
                        f"(turn at vertex {i} is not a left turn); use convex_hull()"
                    )
        v.setflags(write=False)
        object.__setattr__(self, "vertices", v)

    @classmethod
    def from_points(cls, points: ArrayLike, tol: float = HULL_TOL) -> ConvexPolygon:
        """Convex hull of ``points`` (N x 2) [m]; see :func:`convex_hull`."""
        return convex_hull(points, tol=tol)

    @property
    def n_vertices(self) -> int:
        """Number of vertices K."""
        return int(self.vertices.shape[0])

    @property
    def area(self) -> float:
        """Area [m^2] (shoelace formula); 0 for a point or a segment."""
        if self.n_vertices < 3:
            return 0.0
        x, y = self.vertices[:, 0], self.vertices[:, 1]
        return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))

    def centroid(self) -> np.ndarray:
        """Centroid [m], shape (2,).

        Area centroid for K >= 3, midpoint for a segment, the point itself for K = 1.
        """
        v = self.vertices
        if self.n_vertices < 3:
            return v.mean(axis=0)
        # Shifting to the first vertex keeps the shoelace sums well conditioned far from 0.
        p = v - v[0]
        x, y = p[:, 0], p[:, 1]
        xn, yn = np.roll(x, -1), np.roll(y, -1)
        w = x * yn - xn * y
        a6 = 3.0 * float(np.sum(w))
        return v[0] + np.array([np.sum((x + xn) * w), np.sum((y + yn) * w)]) / a6

    def halfspaces(self, margin: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Half-space form ``A p <= b - margin`` with unit-norm rows of A.

        Parameters
        ----------
        margin
            Inward offset [m]; ``A p <= b - margin`` means "inside with at least ``margin`` to
            every edge line", used for "ZMP inside with margin" constraints.

        Returns
        -------
        A
            R x 2 outward unit normals [-]. K >= 3: one row per edge (R = K). Segment: 4 rows,
            +-normal (an equality written as two inequalities) and the two end caps. Point:
            4 rows, +-x and +-y.
        b
            R offsets [m], already reduced by ``margin``.
        """
        v = self.vertices
        k = self.n_vertices
        if k == 1:
            a_mat = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
            b = a_mat @ v[0]
        elif k == 2:
            d = v[1] - v[0]
            d = d / np.linalg.norm(d)
            n = np.array([-d[1], d[0]])
            a_mat = np.vstack([n, -n, d, -d])
            b = np.array([n @ v[0], -n @ v[0], d @ v[1], -d @ v[0]])
        else:
            edges = np.roll(v, -1, axis=0) - v
            edges = edges / np.linalg.norm(edges, axis=1, keepdims=True)
            a_mat = np.column_stack([edges[:, 1], -edges[:, 0]])  # outward normal of a CCW edge
            b = np.einsum("ij,ij->i", a_mat, v)
        return a_mat, b - margin

    def margins(self, points: ArrayLike) -> np.ndarray:
        """Signed Euclidean distances [m] of N x 2 ``points`` to the polygon boundary, shape (N,).

        Positive inside (distance to the nearest edge), zero on the boundary, negative outside
        with magnitude the true Euclidean distance to the polygon (near a corner this is the
        distance to the corner, not the largest half-space violation). For a point or segment
        polygon the margin is ``-(distance to the set)``, hence 0 on it and never positive.
        """
        p = np.atleast_2d(np.asarray(points, dtype=float))
        if p.ndim != 2 or p.shape[1] != 2:
            raise ValueError(f"points must be N x 2, got shape {p.shape}")
        v = self.vertices
        k = self.n_vertices
        if k == 1:
            return -np.linalg.norm(p - v[0], axis=1)
        n = p.shape[0]
        if k == 2:
            return segment_margins(np.broadcast_to(v[0], (n, 2)), np.broadcast_to(v[1], (n, 2)), p)
        return polygon_margins(np.broadcast_to(v, (n, k, 2)), p)

    def margin(self, point: ArrayLike) -> float:
        """Signed Euclidean distance [m] of one point (2,) to the boundary; see :meth:`margins`."""
        return float(self.margins(np.reshape(np.asarray(point, dtype=float), (1, 2)))[0])

    def contains(self, point: ArrayLike, margin: float = 0.0, tol: float = 0.0) -> bool:
        """Whether ``point`` [m] lies inside with at least ``margin`` [m] (up to ``tol`` [m])."""
        return self.margin(point) >= margin - tol


def convex_hull(points: ArrayLike, tol: float = HULL_TOL) -> ConvexPolygon:
    """Convex hull of a 2-D point set by Andrew's monotone chain [m].

    Parameters
    ----------
    points
        N x 2 points (N >= 1) [m].
    tol
        Relative tolerance; with ``eps = tol * max(1, max |coordinate|)`` [m], points closer than
        ``eps`` are merged and a vertex closer than ``eps`` to the line through its neighbours is
        dropped as collinear.

    Returns
    -------
    ConvexPolygon
        Counter-clockwise hull starting from the lexicographically smallest (x, then y) vertex.
        A single point (all points coincide) or a segment (all points collinear) when degenerate.
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim == 1 and pts.shape == (2,):
        pts = pts[None, :]
    if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 1:
        raise ValueError(f"points must be N x 2 with N >= 1, got shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise ValueError("points must be finite")
    eps = tol * max(1.0, float(np.max(np.abs(pts))))
    # Snap to a grid of 1e-3 eps: coordinates that differ by rounding noise (contact points from
    # forward kinematics, 1e-17 m off a sole edge) become equal, so the lexicographic order is
    # the true one; without this a near-vertical collinear edge could lose a hull vertex.
    # The hull is computed on the snapped points and returned with the caller's coordinates.
    snapped = np.round(pts / (1e-3 * eps)) * (1e-3 * eps)
    original = {tuple(q): tuple(p) for q, p in zip(snapped, pts, strict=True)}
    # Qhull first: the monotone chain below lost a vertex on two side-by-side soles whose edges
    # are collinear only up to the posture solver's tolerance (1e-10 m); Qhull is robust there.
    try:
        from scipy.spatial import ConvexHull, QhullError

        u = np.asarray(_merge_close(snapped, eps))
        try:
            qh = ConvexHull(u) if len(u) >= 3 else None
        except QhullError:
            qh = None
        if qh is not None and qh.volume > eps * float(np.ptp(u, axis=0).max()):
            hv = [u[i] for i in qh.vertices]  # counter-clockwise in 2-D
            verts = np.asarray(_drop_collinear(hv, eps, 3))
            start = int(np.lexsort((verts[:, 1], verts[:, 0]))[0])
            verts = np.roll(verts, -start, axis=0)
            return ConvexPolygon(np.array([original[tuple(v)] for v in verts], float))
    except ImportError:  # pragma: no cover - scipy is a dependency
        pass
    return _hull_of_snapped(snapped, eps, original)


def _merge_close(pts: np.ndarray, eps: float) -> list[np.ndarray]:
    """The points in lexicographic order, each one closer than ``eps`` to a kept one dropped
    (near-duplicates need not be adjacent after sorting).
    """
    unique: list[np.ndarray] = []
    for p in pts[np.lexsort((pts[:, 1], pts[:, 0]))]:
        if not unique or np.min(np.linalg.norm(np.asarray(unique) - p, axis=1)) > eps:
            unique.append(p)
    return unique


def _left_turn(o: np.ndarray, a: np.ndarray, b: np.ndarray, eps: float) -> bool:
    """Whether o -> a -> b turns left by more than ``eps`` from the line o-b (keep a)."""
    return float(cross2(o, a, b)) > eps * float(np.linalg.norm(b - o))


def _drop_collinear(hull: list[np.ndarray], eps: float, keep: int) -> list[np.ndarray]:
    """Drop, one at a time and cyclically, the vertices of a CCW ring that do not turn left by
    more than ``eps`` (:func:`_left_turn`), while more than ``keep`` remain.
    """
    changed = True
    while changed and len(hull) > keep:
        changed = False
        for i in range(len(hull)):
            if not _left_turn(hull[i - 1], hull[i], hull[(i + 1) % len(hull)], eps):
                del hull[i]
                changed = True
                break
    return hull


def _hull_of_snapped(pts: np.ndarray, eps: float, original: dict) -> ConvexPolygon:
    """Monotone chain on grid-snapped points; vertices mapped back through ``original``."""

    def back(vs) -> np.ndarray:
        return np.array([original[tuple(v)] for v in np.atleast_2d(vs)], float)

    unique = _merge_close(pts, eps)
    if len(unique) == 1:
        return ConvexPolygon(back(unique[0][None, :]))

    def chain(seq: list[np.ndarray]) -> list[np.ndarray]:
        out: list[np.ndarray] = []
        for p in seq:
            while len(out) >= 2 and not _left_turn(out[-2], out[-1], p, eps):
                out.pop()
            out.append(p)
        return out

    lower = chain(unique)
    upper = chain(unique[::-1])
    hull = lower[:-1] + upper[:-1]

    # Cyclic clean-up of near-collinear vertices at the chain junctions.
    hull = _drop_collinear(hull, eps, 2)
    if len(hull) < 3:
        # Collinear set: the point farthest from any point is an end point, and the point
        # farthest from that end point is the other one (robust to noise on vertical lines).
        u = np.asarray(unique)
        end_a = u[np.argmax(np.linalg.norm(u - u[0], axis=1))]
        end_b = u[np.argmax(np.linalg.norm(u - end_a, axis=1))]
        seg = np.vstack([end_a, end_b])
        return ConvexPolygon(back(seg[np.lexsort((seg[:, 1], seg[:, 0]))]))
    verts = np.asarray(hull)
    start = int(np.lexsort((verts[:, 1], verts[:, 0]))[0])
    return ConvexPolygon(back(np.roll(verts, -start, axis=0)))


class ContactMode(Enum):
    """Contact modes of a walking step (report Fig. 5.5, section 2.1.2)."""

    DOUBLE = "double"
    """Both soles flat on the floor."""
    PRE_SWING = "pre_swing"
    """Stance sole flat, swing foot on its toe edge (heel lifted)."""
    SINGLE = "single"
    """Stance sole only, swing foot in the air."""
    POST_SWING = "post_swing"
    """Stance sole flat, swing foot on its heel edge (heel strike)."""


def sole_vertices(toe: float, heel: float, inner: float, outer: float, side: str) -> np.ndarray:
    """Corners of a rectangular sole in the sole frame [m], shape 4 x 2, counter-clockwise.

    The sole frame has x towards the toe, z normal to the sole and its origin in the sole plane;
    the sole spans x in [-heel, +toe]. The inner side faces the other foot: for ``side="left"``
    it is -y, so y in [-inner, +outer]; for ``side="right"`` y in [-outer, +inner].

    Parameters
    ----------
    toe, heel
        Distances [m] from the origin to the toe edge (x = +toe) and to the heel edge (x = -heel).
    inner, outer
        Distances [m] from the origin to the inner and outer sole edges.
    side
        ``"left"`` or ``"right"``.

    Returns
    -------
    np.ndarray
        Rows in the fixed order ``[(-heel, y_min), (+toe, y_min), (+toe, y_max), (-heel, y_max)]``:
        rows :data:`TOE` = (1, 2) are the toe edge, rows :data:`HEEL` = (3, 0) the heel edge.
        The two feet's vertex lists are y-mirrors of each other in reverse order (left vertex
        i <-> right vertex 3 - i), which :mod:`wpsynth.motion.mirror` relies on. This is the one
        definition of the sole corners (``FootGeometry.vertices`` calls it).
    """
    if side == "left":
        y_min, y_max = -inner, outer
    elif side == "right":
        y_min, y_max = -outer, inner
    else:
        raise ValueError(f"side must be 'left' or 'right', got {side!r}")
    if not (toe + heel > 0.0 and y_max - y_min > 0.0):
        raise ValueError("sole must have positive length (toe + heel) and width (inner + outer)")
    return np.array([[-heel, y_min], [toe, y_min], [toe, y_max], [-heel, y_max]], dtype=float)


def toe_edge(toe: float, heel: float, inner: float, outer: float, side: str) -> np.ndarray:
    """Toe-edge corners (x = +toe) of :func:`sole_vertices` in the sole frame [m], shape 2 x 2."""
    return sole_vertices(toe, heel, inner, outer, side)[list(TOE)]


def heel_edge(toe: float, heel: float, inner: float, outer: float, side: str) -> np.ndarray:
    """Heel-edge corners (x = -heel) of :func:`sole_vertices` in the sole frame [m], shape 2 x 2."""
    return sole_vertices(toe, heel, inner, outer, side)[list(HEEL)]


def _edge_normals(P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Edges ``P[k] -> P[k+1]`` and their unit outward normals of convex polygons (N x K x 2,
    either orientation).
    """
    e = np.roll(P, -1, axis=1) - P
    x, y = P[..., 0], P[..., 1]
    area2 = np.sum(x * np.roll(y, -1, 1) - np.roll(x, -1, 1) * y, axis=1)
    n = np.stack([e[..., 1], -e[..., 0]], axis=2) * np.sign(area2)[:, None, None]
    return e, n / np.linalg.norm(n, axis=2, keepdims=True)


def edge_distances(d: np.ndarray, e: np.ndarray, ee: np.ndarray) -> np.ndarray:
    """Distances [m] of points to segments, given ``d`` the points minus the segments' starts
    (... x 2), ``e`` the segments (... x 2, broadcast against ``d``) and ``ee`` their squared
    lengths (...): ``|d - s e|`` with ``s = clip(d . e / ee, 0, 1)``.
    """
    s = np.clip(np.einsum("...i,...i->...", d, e) / ee, 0.0, 1.0)
    return np.linalg.norm(d - s[..., None] * e, axis=-1)


def _points_to_edges(pts: np.ndarray, P: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Smallest distance of points (N x M x 2) to the edges ``P[k] + s e[k]`` (N x K x 2)."""
    d = pts[:, :, None, :] - P[:, None, :, :]  # N x M x K x 2
    ee = np.einsum("nki,nki->nk", e, e)[:, None, :]
    return edge_distances(d, e[:, None], ee).min(axis=(1, 2))


def polygon_separation(A: ArrayLike, B: ArrayLike) -> np.ndarray:
    """Signed separation [m] of two convex polygons per sample (N x K x >=2 each, vertices in
    order, either orientation; e.g. the floor projections of the two soles' corners at every
    instant, or a footprint and an obstacle): the distance between them when they are apart,
    minus the depth of their overlap (the smallest translation that separates them) otherwise.

    By the separating-axis theorem two convex polygons overlap exactly when no edge normal of
    either separates them; the largest gap along those normals is then minus the overlap depth
    (exact for parallelograms, such as the projections of rectangular soles; for other convex
    polygons at least the depth).
    """
    A, B = np.asarray(A, float)[..., :2], np.asarray(B, float)[..., :2]
    if A.ndim == 2:  # one pair
        return polygon_separation(A[None], B[None])
    (_, nA), (_, nB) = _edge_normals(A), _edge_normals(B)
    gaps = []
    for P, n, Q in ((A, nA, B), (B, nB, A)):
        # along P's outward normal k: Q's nearest point beyond P's edge k
        proj_q = np.einsum("nki,nmi->nkm", n, Q).min(axis=2)
        proj_p = np.einsum("nki,nki->nk", n, P)
        gaps.append((proj_q - proj_p).max(axis=1))
    sat = np.maximum(*gaps)
    return np.where(sat > 0.0, polygon_distance(A, B), sat)


def polygon_distance(A: ArrayLike, B: ArrayLike) -> np.ndarray:
    """Distance [m] between two convex polygons that do not overlap, per sample (N x K x 2 and
    N x M x 2, vertices in order; M = 1 is a point): the smallest vertex-to-edge distance
    either way (where two disjoint convex polygons are closest). One pair: K x 2 and M x 2.
    """
    A, B = np.asarray(A, float)[..., :2], np.asarray(B, float)[..., :2]
    if A.ndim == 2:
        return polygon_distance(A[None], B[None])
    d = _points_to_edges(B, A, np.roll(A, -1, axis=1) - A)
    if B.shape[1] > 1:
        d = np.minimum(d, _points_to_edges(A, B, np.roll(B, -1, axis=1) - B))
    return d


def place_sole(vertices_sole: ArrayLike, position_world: ArrayLike, yaw: float = 0.0) -> np.ndarray:
    """Floor projection of sole corners for a flat sole: ``p_world = R_z(yaw) p_sole + position``.

    Parameters
    ----------
    vertices_sole
        K x 2 corners in the sole frame [m].
    position_world
        (2,) world xy of the sole-frame origin [m].
    yaw
        Sole heading about world z [rad].

    Returns
    -------
    np.ndarray
        K x 2 corners in world xy [m], same row order (a rotation keeps the CCW order).
    """
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s], [s, c]])
    return np.asarray(vertices_sole, dtype=float) @ rot.T + np.asarray(position_world, dtype=float)


def support_polygon(
    mode: ContactMode,
    stance_vertices_world: ArrayLike,
    swing_vertices_world: ArrayLike | None = None,
    tol: float = HULL_TOL,
) -> ConvexPolygon:
    """Support polygon of a contact mode (report Fig. 5.5, section 2.1.2) in world xy [m].

    Parameters
    ----------
    mode
        Contact mode.
    stance_vertices_world
        K x 2 floor projections of the stance-sole corners [m] (any order).
    swing_vertices_world
        4 x 2 floor projections of the swing-sole corners [m], in the row order of
        :func:`sole_vertices` (rows :data:`HEEL` heel edge, rows :data:`TOE` toe edge). Not used,
        and may be None, for :attr:`ContactMode.SINGLE`.
    tol
        Hull tolerance, see :func:`convex_hull`.

    Returns
    -------
    ConvexPolygon
        DOUBLE: hull of both soles; PRE_SWING: stance sole + swing toe edge; SINGLE: stance sole;
        POST_SWING: stance sole + swing heel edge.
    """
    stance = np.asarray(stance_vertices_world, dtype=float).reshape(-1, 2)
    mode = ContactMode(mode)
    if mode is ContactMode.SINGLE:
        return convex_hull(stance, tol=tol)
    if swing_vertices_world is None:
        raise ValueError(f"contact mode {mode.name} needs swing_vertices_world")
    swing = np.asarray(swing_vertices_world, dtype=float)
    if swing.shape != (4, 2):
        raise ValueError(f"swing_vertices_world must be 4 x 2, got shape {swing.shape}")
    if mode is ContactMode.DOUBLE:
        extra = swing
    elif mode is ContactMode.PRE_SWING:
        extra = swing[list(TOE)]
    else:
        extra = swing[list(HEEL)]
    return convex_hull(np.vstack([stance, extra]), tol=tol)


# -- batched margins: one polygon per sample ------------------------------------------------------
def polygon_margins(verts: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Signed margins [m] of points (N x 2) in per-sample CCW convex polygons (N x K x 2).

    Inside: the distance to the nearest edge; outside: minus the distance to the polygon.
    A point far away or not finite (a ZMP where the normal force vanishes) gives a large
    negative or NaN margin without floating-point warnings. :meth:`ConvexPolygon.margins` of
    K >= 3 vertices.
    """
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        e = np.roll(verts, -1, axis=1) - verts
        ln = np.linalg.norm(e, axis=2)
        nrm = np.stack([e[..., 1], -e[..., 0]], axis=2) / ln[..., None]
        slack = np.einsum("nki,nki->nk", nrm, verts - pts[:, None, :])
        inside = slack.min(axis=1)
        dist = edge_distances(pts[:, None, :] - verts, e, ln**2).min(axis=1)
        return np.where(inside >= 0.0, inside, -dist)


def segment_margins(a: np.ndarray, b: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Minus the distances [m] of points (N x 2) to per-sample segments [a, b] (N x 2 each,
    a != b): the margins of :meth:`ConvexPolygon.margins` for a segment.
    """
    ab = b - a
    tpar = np.clip(np.einsum("ni,ni->n", pts - a, ab) / np.einsum("ni,ni->n", ab, ab), 0, 1)
    return -np.linalg.norm(pts - (a + tpar[:, None] * ab), axis=1)


def hull_spans(P: np.ndarray, order: list[int]) -> np.ndarray:
    """Whether the polygons ``P[:, order]`` (K >= 3) are the convex hulls of the point sets
    ``P`` (n x m x 2) up to the tolerance of :func:`convex_hull`: corners strictly convex and
    counter-clockwise, every other point inside or within the tolerance of an edge line.
    """
    eps = HULL_TOL * np.maximum(1.0, np.abs(P).max(axis=(1, 2)))[:, None]
    V = P[:, order]
    prev, nxt = np.roll(V, 1, axis=1), np.roll(V, -1, axis=1)
    ok = (cross2(prev, V, nxt) > eps * np.linalg.norm(nxt - prev, axis=2)).all(axis=1)
    rest = [j for j in range(P.shape[1]) if j not in order]
    if rest:
        # n x K x r: point j against edge k (from V[k] to nxt[k])
        side = cross2(V[:, :, None], nxt[:, :, None], P[:, None, rest])
        tol = eps[:, :, None] * np.linalg.norm(nxt - V, axis=2)[:, :, None]
        ok &= (side >= -tol).all(axis=(1, 2))
    return ok


def hull_margins(P: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Signed margins [m] of points (n x 2) in the convex hulls of per-sample point sets
    (n x m x 2).

    The hull (:func:`convex_hull`) of a sample gives a vertex order that serves the following
    samples as long as it still spans their points (:func:`hull_spans`; rigid feet move by
    < 1.5 mm), so that the margins are those of batched polygons (:func:`polygon_margins`); a
    degenerate hull (a segment or a point) is taken sample by sample.
    """
    n = P.shape[0]
    out = np.zeros(n)
    i = 0
    while i < n:
        hull = convex_hull(P[i])
        if hull.n_vertices < 3:
            out[i] = hull.margin(pts[i])
            i += 1
            continue
        order = [int(np.argmin(np.linalg.norm(P[i] - v, axis=1))) for v in hull.vertices]
        k = i + 1 + run_length(lambda a, b, o=order: hull_spans(P[a:b], o), i + 1, n)
        out[i:k] = polygon_margins(P[i:k][:, order], pts[i:k])
        i = k
    return out


def offset_polygon(points: np.ndarray, delta: float) -> np.ndarray:
    """Grow contact points (... x k x 3, on the floor) by ``delta`` [m] in the floor plane.

    A CCW convex polygon (k >= 3) is offset outwards (its corners moved along the bisectors so
    that every edge moves by ``delta``), a segment (k = 2) becomes a thin rectangle, a point a
    square; z is kept.
    """
    P = np.asarray(points, float)
    k = P.shape[-2]
    if k >= 3:
        xy = P[..., :2]
        e = np.roll(xy, -1, axis=-2) - xy
        e /= np.linalg.norm(e, axis=-1, keepdims=True)
        n_out = np.stack([e[..., 1], -e[..., 0]], axis=-1)  # outward normal of edge i -> i+1
        n_prev = np.roll(n_out, 1, axis=-2)
        off = (n_prev + n_out) / (1.0 + np.einsum("...ij,...ij->...i", n_prev, n_out))[..., None]
        out = P.copy()
        out[..., :2] += delta * off
        return out
    if k == 2:
        u = P[..., 1, :2] - P[..., 0, :2]
        u /= np.linalg.norm(u, axis=-1, keepdims=True)
        nrm = np.stack([-u[..., 1], u[..., 0]], axis=-1)
        out = []
        for base, sgn in ((P[..., 0, :], -1.0), (P[..., 1, :], 1.0)):
            for side in (-1.0, 1.0):
                q = base.copy()
                q[..., :2] += delta * (sgn * u + side * nrm)
                out.append(q)
        return np.stack(out, axis=-2)
    out = np.repeat(P, 4, axis=-2)
    out[..., :2] += delta * np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], float)
    return out
