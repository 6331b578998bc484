"""Checks of a primitive read from its trajectory rather than from a grid of samples: the
joints continuous at the phase boundaries, the swing clearance at mid-swing, and the NLP's own
double-support split (reported).

Each takes a primitive's :class:`~.grid.Grid` (``g.prim``; the dense grid for the split) and the
thresholds, and returns its result rows (see :mod:`.physical`).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..model.support import polygon_margins
from ..motion.primitive import rooted_base_state, wrench_of_points
from .grid import Grid
from .report import CheckResult
from .standard import MM, Standard

__all__ = ["joint_continuity", "nlp_split", "swing_clearance"]

Rows = list[CheckResult | None]


def joint_continuity(g: Grid, std: Standard) -> Rows:
    """Joint position/velocity jumps at the phase boundaries (from the Bezier coefficients)."""
    prim, names = g.prim, g.biped.joint_names
    pt = prim.phase_times
    C = prim.joints.coefficients
    if len(C) < 2:
        return []
    dq, dv, tb, det_q, det_v = [], [], [], [], []
    for p in range(len(C) - 1):
        a, b = C[p], C[p + 1]
        da, db = a.shape[0] - 1, b.shape[0] - 1
        Ta, Tb = pt[p + 1] - pt[p], pt[p + 2] - pt[p + 1]
        jq = np.abs(a[-1] - b[0])
        jv = np.abs(da * (a[-1] - a[-2]) / Ta - db * (b[1] - b[0]) / Tb)
        dq.append(jq.max())
        dv.append(jv.max())
        tb.append(pt[p + 1])
        det_q.append(names[int(np.argmax(jq))])
        det_v.append(names[int(np.argmax(jv))])
    tb_a = np.array(tb)
    return [
        CheckResult.from_series(
            "joint_continuity_position", np.array(dq), tb_a, std.continuity_q_max, "rad",
            details=det_q,
        ),
        CheckResult.from_series(
            "joint_continuity_velocity", np.array(dv), tb_a, std.continuity_v_max, "rad/s",
            details=det_v,
        ),
    ]  # fmt: skip


def swing_clearance(g: Grid, std: Standard) -> Rows:
    """Lowest swing-sole corner at the middle of each airborne phase (reported)."""
    prim, biped = g.prim, g.biped
    m = biped.model
    d = m.createData()
    fid = biped.sole_frame_ids[prim.other]
    verts = biped.foot.vertices(prim.other)
    pt = prim.phase_times
    vals, times = [], []
    for p, c in enumerate(prim.contacts):
        if not c.airborne:
            continue
        tm = 0.5 * (pt[p] + pt[p + 1])
        qj = prim.joints.evaluate(np.array([tm]))[0]
        q, _, _ = rooted_base_state(biped, prim.stance, qj, np.zeros_like(qj), np.zeros_like(qj))
        pin.framesForwardKinematics(m, d, q)
        oMf = d.oMf[fid]
        corners = oMf.translation + verts @ oMf.rotation[:, :2].T
        vals.append((corners[:, 2] - g.ground_at(corners[:, :2])).min())  # above the tread
        times.append(tm)
    if not vals:
        return []
    return [
        CheckResult.from_series(
            "swing_clearance", np.array(vals), np.array(times), None, "mm", "min", MM,
            details=[f"mid-swing, {prim.other.value} sole"] * len(vals),
        )
    ]  # fmt: skip


def nlp_split(g: Grid, std: Standard) -> Rows:
    """Report the NLP's own split in double support (informational).

    The NLP fixes the other foot's corner forces as polynomials (``prim.other_force_at``) and
    the stance foot carries the rest of the ground wrench; it enforces that split at its samples
    only. Reported: the stance foot's CoP margin in its sole under that split, and how far the
    sampled split (``sample_at``) departs from it.
    """
    prim, E = g.prim, g.E
    if not any(len(c.other_vertices) for c in prim.contacts):
        return []
    stance, other = prim.stance, prim.other
    t, N, mg = E.t, E.t.size, g.mg
    _, f_other = prim.other_force_at(t)
    W_other = np.zeros((N, 6))
    double = np.zeros(N, bool)
    for p, c in enumerate(prim.contacts):
        sel = np.flatnonzero(E.phase == p)
        if len(c.other_points) and sel.size:
            double[sel] = True
            W_other[sel] = wrench_of_points(c.other_points, np.stack([f_other[i] for i in sel]))
    W_stance = E.W - W_other
    load = W_stance[:, 2] > std.load_fraction * mg
    with np.errstate(divide="ignore", invalid="ignore"):
        cop = np.column_stack([-W_stance[:, 4] / W_stance[:, 2], W_stance[:, 3] / W_stance[:, 2]])
    m = polygon_margins(E.vertices[stance][:, :, :2], np.nan_to_num(cop))
    out: Rows = [
        CheckResult.from_series(
            "nlp_split_cop_margin", np.where(double & load, m, np.nan), t, None, "mm", "min", MM,
            details=[f"{stance.value} sole, polynomial {other.value} forces"] * N,
        )
    ]  # fmt: skip
    if E.has_wrenches:
        d = E.wrench[other] - W_other
        L = g.biped.foot.length
        dev = np.maximum(np.linalg.norm(d[:, :3], axis=1), np.linalg.norm(d[:, 3:], axis=1) / L)
        out.append(
            CheckResult.from_series(
                "nlp_split_deviation", np.where(double, dev / mg, np.nan), t, None, "x mg",
                details=[f"{other.value} wrench vs the polynomial forces"] * N,
            )
        )  # fmt: skip
    return out
