"""The physical standard's checks, on any :class:`~.grid.Grid` (a primitive's or a walk's).

Each function takes the grid and the thresholds (:class:`~.standard.Standard`) and returns its
result rows (:class:`~.report.CheckResult`, None where nothing applies); :mod:`.checks` lists
them in its registry. What each one checks is the table of :mod:`.verify`'s docstring; the
contact schedule they read (scheduled corners, their anchors, airborne feet) is
:mod:`.grid`'s.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..model.nnls import nnls_residuals
from ..model.support import (
    hull_margins,
    offset_polygon,
    polygon_margins,
    polygon_separation,
    segment_margins,
)
from ..model.terrain import clip_to_tread
from .grid import Grid
from .recompute import cross
from .report import CheckResult
from .standard import MM, Standard

__all__ = [
    "airborne_wrench",
    "cone_generators",
    "cone_matrix",
    "contact_forces",
    "contact_height",
    "contact_slip",
    "cop_margin",
    "floor_runs",
    "foot_separation",
    "ground_wrench_cone",
    "joint_limits",
    "penetration",
    "stance_motion",
    "swing_min_height",
    "wrench_cone",
    "zmp_margin",
]

Rows = list[CheckResult | None]


# -- wrench cones ---------------------------------------------------------------------------------
def cone_generators(mu: float, k: int) -> np.ndarray:
    """Return the unit edges (k x 3) of a k-sided pyramid inscribed in the friction cone.

    With k divisible by 4 the diagonal edges of the synthesis' friction pyramid are among them.
    """
    th = 2.0 * np.pi * np.arange(k) / k
    e = np.column_stack([mu * np.cos(th), mu * np.sin(th), np.ones(k)])
    return e / np.linalg.norm(e, axis=1, keepdims=True)


def cone_matrix(points: np.ndarray, gens: np.ndarray, L: float) -> np.ndarray:
    """Columns [e; (p x e) / L] (... x 6 x k g) of the force edges ``gens`` (g x 3) at each of
    ``points`` (... x k x 3).
    """
    *lead, k, _ = points.shape
    g = gens.shape[0]
    out = np.empty((*lead, 6, k, g))
    out[..., :3, :, :] = gens.T[:, None, :]
    out[..., 3:, :, :] = np.moveaxis(cross(points[..., :, None, :], gens), -1, -3) / L
    return out.reshape(*lead, 6, k * g)


def _cone_residuals(parts: list[tuple[np.ndarray, np.ndarray]], b: np.ndarray) -> tuple:
    """Rows and NNLS residuals of the cone matrices ``parts`` ((rows, A) of one column count)
    against the scaled wrenches ``b``, solved in sample order (warm starts follow the samples).
    """
    rows = np.concatenate([r for r, _ in parts])
    order = np.argsort(rows, kind="stable")
    A = np.concatenate([A for _, A in parts])[order]
    return rows[order], nnls_residuals(A, b[rows[order]])


# -- the contact vertices at their places ---------------------------------------------------------
def contact_slip(g: Grid, std: Standard) -> Rows:
    """Every scheduled corner within ``slip_max`` of its anchor, horizontally and vertically."""
    cand_xy, cand_z, labels = [], [], []
    for f in g.feet:
        d = g.E.vertices[f] - g.anchors[f]  # NaN where the corner is not scheduled
        cand_xy.append(np.linalg.norm(d[:, :, :2], axis=2))
        cand_z.append(np.abs(d[:, :, 2]))
        labels += [f"{f.value} vertex {k}" for k in range(4)]
    return [
        CheckResult.from_columns(key, np.hstack(c), labels, g.t, std.slip_max, "mm", "max", MM)
        for key, c in (("contact_slip_xy", cand_xy), ("contact_slip_z", cand_z))
    ]


def penetration(g: Grid, std: Standard) -> Rows:
    """No corner of either sole below the floor by more than ``-penetration_min``."""
    a, b = g.feet
    za, zb = (g.heights(f).min(axis=1) for f in g.feet)
    detail = [a.value if x <= y else b.value for x, y in zip(za, zb, strict=True)]
    return [
        CheckResult.from_series(
            "penetration", np.minimum(za, zb), g.t, std.penetration_min, "mm", "min", MM, detail
        )
    ]


def stance_motion(g: Grid, std: Standard) -> Rows:
    """A primitive's stance-sole corners at rest and not accelerating (the contact the ground
    wrench relies on; from :class:`~.recompute.PrimitiveRecomputation`'s corner motion).
    """
    return [
        CheckResult.from_series(
            "stance_velocity", g.E.corner_speed, g.t, std.stance_speed_max, "mm/s", "max", MM
        ),
        CheckResult.from_series(
            "stance_acceleration", g.E.corner_accel, g.t, std.stance_accel_max, "m/s^2"
        ),
    ]


def swing_min_height(g: Grid, std: Standard) -> Rows:
    """The lowest corner of an airborne foot not below ``penetration_min``."""
    low = np.full(g.N, np.nan)
    for f in g.feet:
        z = g.heights(f).min(axis=1)
        low = np.fmin(low, np.where(g.airborne[f], z, np.nan))
    return [
        CheckResult.from_series(
            "swing_min_height", low, g.t, std.penetration_min, "mm", "min", MM
        )
    ]  # fmt: skip


def contact_height(g: Grid, std: Standard) -> Rows:
    """Every scheduled corner within ``contact_height`` of the ground under it (a primitive's
    tread, a walk's floor or scene): a contact is on its surface, whatever its anchor says.
    """
    dev = np.zeros(g.N)
    H = {f: g.heights(f) for f in g.feet}
    for rows, idx in g.groups:
        P = np.concatenate([H[f][rows][:, list(v)] for f, v in idx.items() if v], 1)
        dev[rows] = np.abs(P).max(axis=1)
    return [
        CheckResult.from_series("contact_height", dev, g.t, std.contact_height, "mm", "max", MM)
    ]


def foot_separation(g: Grid, std: Standard) -> Rows:
    """No foot collision: the floor projections of the two soles never overlap (turned feet
    included; the NLP keeps its swing corners beyond a separating line at the samples).
    """
    a, b = g.feet
    gap = polygon_separation(g.E.vertices[b], g.E.vertices[a])
    return [
        CheckResult.from_series(
            "foot_separation", gap, g.t, std.foot_separation_min, "mm", "min", MM,
            details=[f"{b.value} sole from the {a.value} sole"] * g.N,
        )
    ]  # fmt: skip


# -- the ground wrench ----------------------------------------------------------------------------
def floor_runs(g: Grid, std: Standard) -> list[tuple[np.ndarray, list[np.ndarray]]]:
    """Runs of samples of one schedule group with the same scheduled corners on the floor
    (|z| <= ``floor_tol``): per run its rows, per foot those corners (rows x k x 3), and the
    feet.
    """
    out = []
    V = g.E.vertices
    H = {f: g.heights(f) for f in g.feet}
    for rows, idx in g.groups:
        if not rows.size:
            continue
        feet = [(f, list(vs)) for f, vs in idx.items()]
        on = [np.abs(H[f][rows][:, vs]) <= std.floor_tol for f, vs in feet]
        allon = np.concatenate(on, axis=1)
        key = allon @ (1 << np.arange(allon.shape[1]))
        starts = np.flatnonzero(np.diff(key, prepend=-1))
        for i0, i1 in zip(starts, [*starts[1:], rows.size], strict=True):
            rr = rows[i0:i1]
            pts = [
                V[f][rr][:, [v for v, o in zip(vs, m[i0], strict=True) if o]]
                for (f, vs), m in zip(feet, on, strict=True)
            ]
            out.append((rr, pts, [f for f, _ in feet]))
    return out


def zmp_margin(g: Grid, std: Standard) -> Rows:
    """The ZMP in the support polygon of the scheduled corners on the floor (margin
    ``undefined_zmp_margin`` where the ground force is not upward), the ground force upward.
    """
    margin = np.full(g.N, std.undefined_zmp_margin)
    defined = (g.E.W[:, 2] > 0.0) & np.all(np.isfinite(g.E.zmp), axis=1)
    feet_cop = None
    for rows, pts, _ in floor_runs(g, std):
        on = np.concatenate(pts, axis=1)
        m = defined[rows]
        if not (on.shape[1] and m.any()):
            continue
        z = g.ground_at(on[:, :, :2])
        two = g.planes is not None and sum(x.shape[1] > 0 for x in pts) > 1  # across a crease
        if two or np.ptp(z) > std.floor_tol:
            # feet on two planes (stairs): no planar ZMP; the criterion is each loaded foot's
            # CoP inside its own sole (the NLP's rows), its worst margin here
            feet_cop = cop_margins(g, std) if feet_cop is None else feet_cop
            margin[rows[m]] = np.nanmin(feet_cop[rows[m]], axis=1)
            continue
        zmp = g.E.zmp[rows[m]]
        h = float(z.mean())
        if h != 0.0:  # one tread above the floor: the ZMP on its plane
            W = g.E.W[rows[m]]
            zmp = np.column_stack(
                [(h * W[:, 0] - W[:, 4]) / W[:, 2], (W[:, 3] + h * W[:, 1]) / W[:, 2]]
            )
        margin[rows[m]] = hull_margins(on[m][:, :, :2], zmp)
    return [
        CheckResult.from_series("zmp_margin", margin, g.t, std.zmp_margin_min, "mm", "min", MM),
        CheckResult.from_series("ground_force", g.E.W[:, 2] / g.mg, g.t, 0.0, "x mg", "min"),
    ]


def ground_wrench_cone(g: Grid, std: Standard) -> Rows:
    """The whole ground wrench producible by *some* split over the corners on the floor (grown
    by the CoP slack): NNLS residual in the friction pyramids.
    """
    gens = cone_generators(g.biped.friction, std.cone_edges)
    L = g.biped.foot.length
    ground: dict[int, list[tuple[np.ndarray, np.ndarray]]] = {}  # by column count
    for rows, pts, feet in floor_runs(g, std):
        gp = [
            (offset_polygon(x, -std.cop_margin_min), f)
            for x, f in zip(pts, feet, strict=True) if x.shape[1]
        ]  # fmt: skip
        if not gp:
            continue
        if g.planes is None:
            A = cone_matrix(g.local(np.concatenate([x for x, _ in gp], axis=1), rows), gens, L)
        else:  # each foot's pyramids about its own plane's normal (one per sample)
            A = np.concatenate([
                np.stack([cone_matrix(x[i], gens @ g.planes[f][1][r].T, L)
                          for i, r in enumerate(rows)])
                for x, f in gp
            ], axis=2)  # fmt: skip
        ground.setdefault(A.shape[2], []).append((rows, A))
    W = g.local_wrench(g.E.W)
    b = np.concatenate([W[:, :3], W[:, 3:] / L], axis=1) / g.mg
    cone = np.full(g.N, np.nan)
    for parts in ground.values():
        rows = np.concatenate([r for r, _ in parts])
        cone[rows] = nnls_residuals(np.concatenate([A for _, A in parts]), b[rows])
    return [
        CheckResult.from_series(
            "ground_wrench_cone", cone, g.t, std.cone_residual_max, "x mg", "max",
            details=["some split over the contact vertices"] * g.N,
        )
    ]  # fmt: skip


# -- the joints -----------------------------------------------------------------------------------
def joint_limits(g: Grid, std: Standard) -> Rows:
    """Joint positions, velocities and torques within their limits (torques: the recomputed
    ones and, where the samples have them, the samples' own).
    """
    names, lim, E = g.biped.joint_names, g.biped.limits, g.E
    tau = np.abs(E.tau) if E.has_wrenches else np.zeros_like(E.tau)
    has_tau = "joint_torque" in g.S
    if has_tau:  # the data and the recomputation
        tau = np.maximum(tau, np.abs(np.asarray(g.S["joint_torque"], float)))
    exc = np.maximum(E.qj - lim.upper, lim.lower - E.qj)
    out = [
        CheckResult.from_columns("joint_position", exc, names, g.t, std.position_slack, "rad"),
        CheckResult.from_columns(
            "joint_velocity", np.abs(E.vj) / lim.velocity, names, g.t, std.velocity_ratio,
            "x limit",
        ),
    ]  # fmt: skip
    if E.has_wrenches or has_tau:
        rt = np.abs(tau) / lim.effort
        out.append(
            CheckResult.from_columns("joint_torque", rt, names, g.t, std.torque_ratio, "x limit")
        )
    return out


# -- each foot's contact wrench -------------------------------------------------------------------
def contact_forces(g: Grid, std: Standard) -> Rows:
    """Each foot in contact: normal force not negative, tangential force inside friction (about
    its plane's normal, :attr:`~.grid.Grid.planes`).
    """
    W = [g.plane_wrench(f, g.E.wrench[f]) for f in g.feet]
    normal = np.column_stack(
        [np.where(g.in_contact[f], w[:, 2], np.nan) for f, w in zip(g.feet, W, strict=True)]
    )
    ft = np.column_stack([np.hypot(w[:, 0], w[:, 1]) for w in W])
    mu = g.biped.friction
    fric = ft - mu * normal
    foot = [f.value for f in g.feet]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(normal > std.load_fraction * g.mg, ft / normal, np.nan)
    rmax = float(np.nanmax(ratio)) if np.isfinite(ratio).any() else 0.0
    c = CheckResult.from_columns("friction", fric, foot, g.t, std.friction_slack * g.mg, "N")
    if c is not None:
        c = replace(c, detail=f"{c.detail}; max |Ft|/Fz = {rmax:.3f} (mu = {mu:g})")
    lim = std.normal_force_min * g.mg
    return [CheckResult.from_columns("normal_force", normal, foot, g.t, lim, "N", "min"), c]


def cop_margins(g: Grid, std: Standard) -> np.ndarray:
    """(N x 2) each loaded foot's CoP margin in its own scheduled contact (NaN unloaded):
    :func:`cop_margin`'s values.

    The CoP lies on the plane of the foot's tread (height ``h``, the ground under its scheduled
    corners): ``x = (h F_x - M_y) / F_z``, ``y = (M_x + h F_y) / F_z`` for a wrench about the
    origin (``h = 0`` on the floor). On stairs a sole's polygon is clipped to its tread.
    """
    mc = np.full((g.N, 2), np.nan)
    load = std.load_fraction * g.mg
    for c, f in enumerate(g.feet):
        w = g.plane_wrench(f, g.E.wrench[f])  # in its plane, about its origin (two planes)
        for rows, vs in g.foot_groups(f):
            sel = rows[w[rows, 2] > load]
            if not sel.size:
                continue
            pts = g.on_plane(f, g.E.vertices[f][sel][:, list(vs)], sel)[..., :2]
            h = g.ground_at(pts).mean(axis=1) if g.ground is not None else 0.0
            ws = w[sel]
            with np.errstate(divide="ignore", invalid="ignore"):
                cop = np.column_stack(
                    [(h * ws[:, 0] - ws[:, 4]) / ws[:, 2], (ws[:, 3] + h * ws[:, 1]) / ws[:, 2]]
                )
            if g.ground is not None and g.prim is not None and g.prim.terrain is not None:
                pts = clip_to_tread(pts, g.prim.terrain)
                if len(vs) == 4:
                    mc[sel, c] = hull_margins(pts, cop)
                    continue
            if len(vs) == 2:
                mc[sel, c] = segment_margins(pts[:, 0], pts[:, 1], cop)
            elif tuple(vs) == (0, 1, 2, 3):  # the sole's corners, counter-clockwise
                mc[sel, c] = polygon_margins(pts, cop)
            else:
                mc[sel, c] = hull_margins(pts, cop)
    return mc


def cop_margin(g: Grid, std: Standard) -> Rows:
    """Each loaded foot's CoP inside its own scheduled contact: its sole polygon (four
    corners), its edge segment (two), or the hull of its corners (:func:`cop_margins`).
    """
    mc = cop_margins(g, std)
    foot = [f.value for f in g.feet]
    return [
        CheckResult.from_columns("cop_margin", mc, foot, g.t, std.cop_margin_min, "mm", "min", MM)
    ]


def wrench_cone(g: Grid, std: Standard) -> Rows:
    """Each foot's full wrench (yaw moment included) a non-negative combination of forces in
    the friction pyramids at its scheduled corners grown by the CoP slack.
    """
    gens = cone_generators(g.biped.friction, std.cone_edges)
    L = g.biped.foot.length
    cone = np.full((g.N, 2), np.nan)
    for c, f in enumerate(g.feet):
        w = g.local_wrench(g.plane_wrench(f, g.E.wrench[f]))
        by_count: dict[int, list[tuple[np.ndarray, np.ndarray]]] = {}
        for rows, vs in g.foot_groups(f):
            P = offset_polygon(g.E.vertices[f][rows][:, list(vs)], -std.cop_margin_min)
            P = g.local(g.on_plane(f, P, rows), rows)
            A = cone_matrix(P, gens, L)  # a grown segment has four corners, like a sole
            by_count.setdefault(A.shape[2], []).append((rows, A))
        b = np.concatenate([w[:, :3], w[:, 3:] / L], axis=1) / g.mg
        for parts in by_count.values():
            rows, res = _cone_residuals(parts, b)
            cone[rows, c] = res
    foot = [f.value for f in g.feet]
    return [CheckResult.from_columns("wrench_cone", cone, foot, g.t, std.cone_residual_max, "x mg")]


def airborne_wrench(g: Grid, std: Standard) -> Rows:
    """A foot with no scheduled corner carries no wrench."""
    L = g.biped.foot.length
    air = np.full(g.N, np.nan)
    for f in g.feet:
        w = g.E.wrench[f]
        size = np.maximum(np.linalg.norm(w[:, :3], axis=1), np.linalg.norm(w[:, 3:], axis=1) / L)
        air = np.fmax(air, np.where(g.in_contact[f], np.nan, size / g.mg))
    return [CheckResult.from_series("airborne_wrench", air, g.t, std.airborne_wrench_max, "x mg")]
