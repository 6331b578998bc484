"""Dense verification of a walking primitive against the physical standard.

The NLP (:mod:`..synthesis.nlp`) enforces its constraints at a few samples per phase only. This
module checks the result *densely* and *independently of the NLP graph*: pinocchio numerics only
(``rnea``, ``centerOfMass``, frame placements, velocities and accelerations).

* **Dense grid** (1 kHz by default): :func:`~..motion.primitive.sample_at` gives the state (the
  base of the tree rooted at the stance sole, :func:`~..motion.primitive.rooted_base_state`) and
  the contact-wrench split; everything else is recomputed here from that state.
* **Stored samples** (if given) are checked *as data* in the same way.

Both grids are treated alike: the pinocchio state ``(q, v, a)`` is rebuilt from the base pose,
the world-frame base velocities/accelerations (``v_lin = R^T v_world``, ``w = R^T w_world``,
``a_lin = R^T a_world - w x v_lin``, ``wd = R^T wd_world``) and the joints. The ground wrench the
motion needs is the rnea base wrench mapped to the world (about the origin) with the placements
of a fresh forward kinematics (``pin.rnea`` does not update ``data.oMi``). Torques come from rnea
with the contact wrenches as external forces (``fext[j] = oMi[j].actInv(wrench)`` on each sole's
parent joint). Checks on the stored samples carry the prefix ``stored.``.

The physical standard (stance sole frame at the world origin, floor z = 0, gravity -z; a contact
vertex is a corner of ``FootGeometry.vertices`` placed with the sole frame's pinocchio placement;
the vertices *in contact* are the stance foot's four and the other foot's
``contacts[p].other_vertices``; lengths are reported in mm):

==========================  =================================================================
``zmp_margin``              ZMP of the ground wrench (``x = -M_y/F_z``, ``y = M_x/F_z``) in the
                            support polygon of the contact vertices that are on the floor
                            (|z| <= 1 mm): signed margin >= -1 mm.
``ground_force``            vertical ground force > 0 (the floor cannot pull).
``ground_wrench_cone``      the whole ground wrench is producible by *some* split over those
                            vertices (diagnostic of the motion itself, see ``wrench_cone``).
``contact_slip_xy/_z``      every contact vertex within 1.5 mm (horizontally / vertically) of
                            its place: the stance foot's at its sole-frame corner (the stance
                            sole is the world origin), the other foot's at
                            ``contacts[p].other_points`` (their positions at the phase start).
``penetration``             no vertex of either sole below z = -1 mm.
``stance_velocity``,        stance-sole vertices at rest (<= 1 mm/s) and not accelerating
``stance_acceleration``     (<= 0.01 m/s^2): the contact the ground wrench relies on.
``swing_min_height``        lowest swing-sole corner while airborne (>= -1 mm).
``swing_clearance``         reported only: lowest swing-sole corner at mid-swing.
``foot_separation``         no foot collision: the floor projections of the two soles do not
                            overlap (separating-axis gap >= 0; turned feet included).
``joint_position``          at most 1e-4 rad past a position limit.
``joint_velocity``          ``|qd| <= 1.005`` x the velocity limit.
``joint_torque``            ``|tau| <= 1.005`` x the effort limit.
``normal_force``            each foot in contact: normal force >= -1e-6 N.
``friction``                each foot in contact: ``|F_t| - mu F_z <= 1e-6 N``.
``cop_margin``              each loaded foot (F_z > 1e-4 m g): its CoP ``(-M_y/F_z, M_x/F_z)``
                            (a force on the floor plane, moment about the origin) inside its own
                            contact (stance: its sole polygon; other foot: the toe/heel edge
                            segment): margin >= -1 mm.
``wrench_cone``             each foot's full wrench (yaw moment included) is a non-negative
                            combination of forces inside 16-sided pyramids inscribed in the
                            friction cones, at its contact vertices grown by the 1 mm CoP slack:
                            least-squares residual <= 1e-4 m g.
``airborne_wrench``         the other foot carries no wrench while it is not in contact.
``joint_continuity_*``      joint positions (1e-6 rad) and velocities (1e-4 rad/s) continuous
                            at the phase boundaries (no impact).
``finite``                  no NaN/inf anywhere.
``nlp_split_*``             reported only: the NLP's own double-support split (polynomial
                            other-foot forces, the stance foot carrying the rest), which it
                            enforces at its samples only: the stance foot's CoP margin under it,
                            and how far the ``sample_at`` split departs from it.
==========================  =================================================================

Besides the physical standard (joint limits on the joint data, torque limits on both the data
and the recomputation), the samples must agree with the recomputation: ZMP within 3 mm, CoM
within 2 mm, torques within 2 % of each joint's effort limit, the two contact wrenches summing to
the ground wrench (force within 1e-3 m g, moment within 1 mm x m g), unit quaternions, an
increasing time grid spanning the primitive, and velocities/accelerations consistent with
phase-wise 5-point finite differences of the positions/velocities (within 2 % of the largest
value + 1e-3, plus the truncation estimate |FD5 - FD3|; only on grids with steps <= 20 ms). On
the dense grid these are a self-check of ``sample_at``.

The report also gives the mechanical energy ``int sum |tau qd| dt``, the positive work
``int sum max(tau qd, 0) dt`` (trapezoid on the dense grid) and the cost of transport
``E / (m g d)`` (d the forward CoM displacement; None if |d| < 1 mm).

Failures are never stored: a primitive whose report has not ``passed`` is not written to a
database (the CLI refuses it and prints ``report.failures()``: what failed, by how much, when).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pinocchio as pin

from ..model.nnls import nnls_residuals, run_length
from ..model.robot import Biped, Side
from ..model.support import HULL_TOL, convex_hull, polygon_separation
from ..motion.primitive import (
    Primitive,
    apply_rotations,
    mechanical_energy,
    positive_work,
    quaternion_matrices,
    rooted_base_state,
    sample_at,
    wrench_of_points,
)
from .contact import contact_checks
from .report import CheckResult, VerificationReport
from .standard import MM, STANDARD

__all__ = ["CheckResult", "VerificationReport", "verify"]

# -- the physical standard ------------------------------------------------------------------------
# stored vs recomputed


REQUIRED_KEYS = (
    "t",
    "base_position",
    "base_quaternion",
    "base_linear_velocity",
    "base_angular_velocity",
    "base_linear_acceleration",
    "base_angular_acceleration",
    "joint_position",
    "joint_velocity",
    "joint_acceleration",
)


# -- per-sample recomputation ---------------------------------------------------------------------
class Recomputation:
    """Quantities recomputed with pinocchio from one samples dict (N points), in whatever world
    frame the samples are expressed (a primitive's stance sole frame, or a gait's world).

    The pinocchio state ``(q, v, a)`` is rebuilt from the base pose and the world-frame base
    velocities/accelerations (module docstring); ``W`` is the ground wrench the motion needs
    (rnea base wrench to the world, about the origin), ``tau`` the torques with the samples'
    contact wrenches as external forces (zero wrenches if the samples have none), ``vertices``
    the sole corners placed by forward kinematics, ``zmp`` that of ``W``. With ``moving_sole``,
    ``corner_speed`` and ``corner_accel`` are the largest speed and classical acceleration of
    that sole's corners (from its frame velocity and acceleration).
    """

    def __init__(
        self, biped: Biped, S: dict[str, np.ndarray], moving_sole: Side | None = None
    ) -> None:
        missing = [k for k in REQUIRED_KEYS if k not in S]
        if missing:
            raise ValueError(f"samples lack {', '.join(missing)}")
        m = biped.model
        d = m.createData()
        t = np.asarray(S["t"], float).ravel()
        N = t.size
        n = biped.n_joints
        self.t = t
        P = np.asarray(S["base_position"], float)
        Qt = np.asarray(S["base_quaternion"], float)
        Vw = np.asarray(S["base_linear_velocity"], float)
        Ww = np.asarray(S["base_angular_velocity"], float)
        Aw = np.asarray(S["base_linear_acceleration"], float)
        Wdw = np.asarray(S["base_angular_acceleration"], float)
        Qj = np.asarray(S["joint_position"], float)
        Vj = np.asarray(S["joint_velocity"], float)
        Aj = np.asarray(S["joint_acceleration"], float)
        self.qj, self.vj, self.aj = Qj, Vj, Aj
        # the samples as float arrays, for the checks of the data against itself
        self.base_position, self.base_quaternion = P, Qt
        self.base_linear_velocity, self.base_angular_velocity = Vw, Ww
        self.base_linear_acceleration, self.base_angular_acceleration = Aw, Wdw
        self.quat_norm = np.linalg.norm(Qt, axis=1)
        self.has_wrenches = all(f"contact_wrench_{s.value}" in S for s in Side)
        self.wrench = {
            s: (
                np.asarray(S[f"contact_wrench_{s.value}"], float)
                if self.has_wrenches
                else np.zeros((N, 6))
            )
            for s in Side
        }
        fids = biped.sole_frame_ids
        jids = {s: m.frames[fids[s]].parentJoint for s in Side}
        quat = Qt / self.quat_norm[:, None]
        Rt = np.swapaxes(quaternion_matrices(quat), 1, 2)
        vl, wl = apply_rotations(Rt, Vw), apply_rotations(Rt, Ww)
        al = apply_rotations(Rt, Aw) - _cross(wl, vl)
        wdl = apply_rotations(Rt, Wdw)
        q = np.hstack([P, quat, Qj])
        v = np.hstack([vl, wl, Vj])
        a = np.hstack([al, wdl, Aj])
        self.W = np.zeros((N, 6))  # ground wrench the motion needs (world, about the origin)
        self.com = np.zeros((N, 3))
        self.tau = np.zeros((N, n))
        R_sole = {s: np.zeros((N, 3, 3)) for s in Side}
        p_sole = {s: np.zeros((N, 3)) for s in Side}
        motion = np.zeros((N, 12))  # moving sole: velocity, classical acceleration
        fext = pin.StdVec_Force()
        fext.extend(pin.Force.Zero() for _ in range(m.njoints))
        # per-sample loop: plain locals, no enum iteration or dict look-ups
        soles = [(fids[s], R_sole[s], p_sole[s]) for s in Side]
        loads = [(jids[s], self.wrench[s]) for s in Side]
        fid = None if moving_sole is None else fids[moving_sole]
        W, com, tau, oMi = self.W, self.com, self.tau, d.oMi
        lwa, position = pin.LOCAL_WORLD_ALIGNED, pin.KinematicLevel.POSITION
        for i in range(N):
            qi, vi, ai = q[i], v[i], a[i]
            # NB pin.rnea does not update data.oMi: the placements used below (base wrench to the
            # world, contact wrenches to the joints) come from this forward kinematics.
            pin.forwardKinematics(m, d, qi, vi, ai)
            com[i] = pin.centerOfMass(m, d, position, False)
            for f, R_f, p_f in soles:
                oMf = pin.updateFramePlacement(m, d, f)
                R_f[i] = oMf.rotation
                p_f[i] = oMf.translation
            if fid is not None:
                motion[i, :6] = pin.getFrameVelocity(m, d, fid, lwa).vector
                motion[i, 6:] = pin.getFrameClassicalAcceleration(m, d, fid, lwa).vector
            W[i] = oMi[1].act(pin.Force(pin.rnea(m, d, qi, vi, ai)[:6])).vector
            for j, w in loads:
                fext[j] = oMi[j].actInv(pin.Force(w[i]))
            tau[i] = pin.rnea(m, d, qi, vi, ai, fext)[6:]
        # sole-frame corner offsets in world axes
        r = {
            s: np.matmul(biped.foot.vertices(s)[None], np.swapaxes(R_sole[s][:, :, :2], 1, 2))
            for s in Side
        }
        self.vertices = {s: p_sole[s][:, None, :] + r[s] for s in Side}
        if moving_sole is not None:
            rs = r[moving_sole]
            w_, al_ = motion[:, None, 3:6], motion[:, None, 9:12]
            pv = motion[:, None, :3] + _cross(w_, rs)
            pa = motion[:, None, 6:9] + _cross(al_, rs) + _cross(w_, _cross(w_, rs))
            self.corner_speed = np.linalg.norm(pv, axis=2).max(axis=1)
            self.corner_accel = np.linalg.norm(pa, axis=2).max(axis=1)
        self.W_residual = self.W - self.wrench[Side.LEFT] - self.wrench[Side.RIGHT]
        Fz = self.W[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            self.zmp = np.column_stack([-self.W[:, 4] / Fz, self.W[:, 3] / Fz])


class _Eval(Recomputation):
    """:class:`Recomputation` of a primitive's samples (stance sole at the origin) with the stance
    sole's corner motion, plus each sample's phase.
    """

    def __init__(self, prim: Primitive, biped: Biped, S: dict[str, np.ndarray]) -> None:
        super().__init__(biped, S, moving_sole=prim.stance)
        self.phase = prim.joints.phase_of(self.t)


# -- check helpers --------------------------------------------------------------------------------
def _add(checks: dict[str, CheckResult], c: CheckResult | None) -> None:
    if c is not None:
        checks[c.name] = c


def _cross(p: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Cross product along the last axis (np.cross is slow on small arrays)."""
    x = p[..., 1] * f[..., 2] - p[..., 2] * f[..., 1]
    y = p[..., 2] * f[..., 0] - p[..., 0] * f[..., 2]
    z = p[..., 0] * f[..., 1] - p[..., 1] * f[..., 0]
    return np.stack([x, y, z], axis=-1)


def _cone_generators(mu: float, k: int = STANDARD.cone_edges) -> np.ndarray:
    """Return the unit edges (k x 3) of a k-sided pyramid inscribed in the friction cone.

    With k divisible by 4 the diagonal edges of the synthesis' friction pyramid are among them.
    """
    th = 2.0 * np.pi * np.arange(k) / k
    e = np.column_stack([mu * np.cos(th), mu * np.sin(th), np.ones(k)])
    return e / np.linalg.norm(e, axis=1, keepdims=True)


def _inflate(points: np.ndarray, delta: float) -> np.ndarray:
    """Grow contact points (... x k x 3, on the floor) by ``delta`` in the floor plane.

    A CCW convex polygon (k >= 3) is offset outwards, a segment (k = 2) becomes a thin rectangle,
    a point a square.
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


def _cone_matrix(points: np.ndarray, gens: np.ndarray, L: float) -> np.ndarray:
    """Columns [e; (p x e) / L] (... x 6 x k g) of the force edges ``gens`` (g x 3) at each of
    ``points`` (... x k x 3).
    """
    *lead, k, _ = points.shape
    g = gens.shape[0]
    out = np.empty((*lead, 6, k, g))
    out[..., :3, :, :] = gens.T[:, None, :]
    out[..., 3:, :, :] = np.moveaxis(_cross(points[..., :, None, :], gens), -1, -3) / L
    return out.reshape(*lead, 6, k * g)


def _polygon_margins(verts: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Signed margins of points (N x 2) in per-sample CCW convex polygons (N x K x 2).

    Inside: the distance to the nearest edge; outside: minus the distance to the polygon.
    A point far away or not finite (a ZMP where the normal force vanishes) gives a large
    negative or NaN margin without floating-point warnings.
    """
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        e = np.roll(verts, -1, axis=1) - verts
        ln = np.linalg.norm(e, axis=2)
        nrm = np.stack([e[..., 1], -e[..., 0]], axis=2) / ln[..., None]
        slack = np.einsum("nki,nki->nk", nrm, verts - pts[:, None, :])
        inside = slack.min(axis=1)
        d = pts[:, None, :] - verts
        tpar = np.clip(np.einsum("nki,nki->nk", d, e) / ln**2, 0.0, 1.0)
        dist = np.linalg.norm(d - tpar[..., None] * e, axis=2).min(axis=1)
        return np.where(inside >= 0.0, inside, -dist)


def _segment_margins(a: np.ndarray, b: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Minus the distances of points (N x 2) to per-sample segments [a, b] (N x 2 each)."""
    ab = b - a
    tpar = np.clip(np.einsum("ni,ni->n", pts - a, ab) / np.einsum("ni,ni->n", ab, ab), 0, 1)
    return -np.linalg.norm(pts - (a + tpar[:, None] * ab), axis=1)


def _spans(P: np.ndarray, order: list[int]) -> np.ndarray:
    """Whether the polygons ``P[:, order]`` (K >= 3) are the convex hulls of the point sets
    ``P`` (n x m x 2) up to the tolerance of :func:`~wpsynth.support.convex_hull`: corners
    strictly convex and counter-clockwise, every other point inside or within the tolerance of
    an edge line.
    """
    eps = HULL_TOL * np.maximum(1.0, np.abs(P).max(axis=(1, 2)))[:, None]
    V = P[:, order]
    prev, nxt = np.roll(V, 1, axis=1), np.roll(V, -1, axis=1)
    a, c = V - prev, nxt - prev
    turn = a[..., 0] * c[..., 1] - a[..., 1] * c[..., 0]
    ok = (turn > eps * np.linalg.norm(c, axis=2)).all(axis=1)
    rest = [j for j in range(P.shape[1]) if j not in order]
    if rest:
        e = nxt - V
        d = P[:, None, rest] - V[:, :, None]  # n x K x r: edge k's start to point j
        side = e[:, :, None, 0] * d[..., 1] - e[:, :, None, 1] * d[..., 0]
        tol = eps[:, :, None] * np.linalg.norm(e, axis=2)[:, :, None]
        ok &= (side >= -tol).all(axis=(1, 2))
    return ok


def _hull_margins(P: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Signed margins of points (n x 2) in the convex hulls of per-sample point sets (n x m x 2).

    The hull (:func:`~wpsynth.support.convex_hull`) of a sample gives a vertex order that
    serves the following samples as long as it still spans their points (:func:`_spans`; rigid
    feet move by < 1.5 mm), so that the margins are those of batched polygons; a degenerate
    hull (a segment or a point) is taken sample by sample.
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
        k = i + 1 + run_length(lambda a, b, o=order: _spans(P[a:b], o), i + 1, n)
        out[i:k] = _polygon_margins(P[i:k][:, order], pts[i:k])
        i = k
    return out


# -- the checks -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Grid:
    """What every family of physical checks reads on one grid."""

    prim: Primitive
    biped: Biped
    E: _Eval
    stored: dict | None
    t: np.ndarray
    N: int
    stance: Side
    other: Side
    mg: float
    mu: float
    L: float
    gens: np.ndarray
    lim: Any
    stance_ref: np.ndarray
    VS: np.ndarray
    VO: np.ndarray
    nm: str
    contact_idx: list[np.ndarray]
    has_other: np.ndarray
    phase_rows: list[np.ndarray]


def _grid(prim: Primitive, biped: Biped, E: _Eval, prefix: str, stored: dict | None) -> _Grid:
    stance = prim.stance
    contact_idx = [np.asarray(c.other_vertices, int) for c in prim.contacts]
    return _Grid(
        prim=prim,
        biped=biped,
        E=E,
        stored=stored,
        t=E.t,
        N=E.t.size,
        stance=stance,
        other=prim.other,
        mg=biped.mass * biped.gravity,
        mu=biped.friction,
        L=biped.foot.length,
        gens=_cone_generators(biped.friction),
        lim=biped.limits,
        stance_ref=np.column_stack([biped.foot.vertices(stance), np.zeros(4)]),
        VS=E.vertices[stance],
        VO=E.vertices[prim.other],
        nm=prefix,
        contact_idx=contact_idx,
        has_other=np.array([ci.size > 0 for ci in contact_idx])[E.phase],
        phase_rows=[np.flatnonzero(E.phase == p) for p in range(len(prim.contacts))],
    )


def _contact_drift_checks(g: _Grid, checks: dict[str, CheckResult]) -> None:
    """Contact vertices at their places (slip, penetration), the stance sole still, the swing sole
    above the floor.
    """
    # contact vertices: drift from their places
    ds = g.VS - g.stance_ref[None]
    cand_xy = [np.linalg.norm(ds[:, :, :2], axis=2)]
    cand_z = [np.abs(ds[:, :, 2])]
    labels = [f"{g.stance.value} vertex {k}" for k in range(4)]
    do_xy = np.full((g.N, 4), np.nan)
    do_z = np.full((g.N, 4), np.nan)
    for p, c in enumerate(g.prim.contacts):
        ci, sel = g.contact_idx[p], g.phase_rows[p]
        if ci.size and sel.size:
            dd = g.VO[sel][:, ci] - c.other_points
            do_xy[np.ix_(sel, ci)] = np.linalg.norm(dd[:, :, :2], axis=2)
            do_z[np.ix_(sel, ci)] = np.abs(dd[:, :, 2])
    cand_xy.append(do_xy)
    cand_z.append(do_z)
    labels += [f"{g.other.value} vertex {k}" for k in range(4)]
    # the stance foot's vertices are always in contact: every instant has a worst vertex
    for key, cand in (("contact_slip_xy", cand_xy), ("contact_slip_z", cand_z)):
        _add(
            checks,
            CheckResult.from_columns(
                g.nm + key, np.hstack(cand), labels, g.t, STANDARD.slip_max, "mm", "max", MM
            ),
        )
    zs, zo = g.VS[:, :, 2].min(axis=1), g.VO[:, :, 2].min(axis=1)
    _add(
        checks,
        CheckResult.from_series(
            g.nm + "penetration",
            np.minimum(zs, zo),
            g.t,
            STANDARD.penetration_min,
            "mm",
            "min",
            MM,
            [g.stance.value if a <= b else g.other.value for a, b in zip(zs, zo, strict=True)],
        ),
    )
    _add(
        checks,
        CheckResult.from_series(
            g.nm + "stance_velocity",
            g.E.corner_speed,
            g.t,
            STANDARD.stance_speed_max,
            "mm/s",
            "max",
            MM,
        ),
    )
    _add(
        checks,
        CheckResult.from_series(
            g.nm + "stance_acceleration", g.E.corner_accel, g.t, STANDARD.stance_accel_max, "m/s^2"
        ),
    )
    airborne = np.array([c.airborne for c in g.prim.contacts])[g.E.phase]
    _add(
        checks,
        CheckResult.from_series(
            g.nm + "swing_min_height",
            np.where(airborne, zo, np.nan),
            g.t,
            STANDARD.penetration_min,
            "mm",
            "min",
            MM,
        ),
    )


def _zmp_checks(g: _Grid, checks: dict[str, CheckResult]) -> None:
    """The ZMP in the support polygon of the vertices on the floor, the ground force upward, and
    the whole ground wrench producible by some split over those vertices.
    """
    # ZMP in the support polygon of the contact vertices on the floor (and the total wrench
    # producible by some split over those vertices), per run of samples with the same vertices on
    # the floor
    on_s = np.abs(g.VS[:, :, 2]) <= STANDARD.floor_tol
    on_o = np.zeros((g.N, 4), bool)  # in the order of the phase's contact_idx
    for p, ci in enumerate(g.contact_idx):
        sel = g.phase_rows[p]
        if ci.size and sel.size:
            on_o[sel, : ci.size] = np.abs(g.VO[sel][:, ci, 2]) <= STANDARD.floor_tol
    bits = 1 << np.arange(4)
    key = (g.E.phase * 16 + on_s @ bits) * 16 + on_o @ bits
    zmp_margin = np.full(g.N, STANDARD.undefined_zmp_margin)
    ground_cone = np.full(g.N, np.nan)
    defined = (g.E.W[:, 2] > 0.0) & np.all(np.isfinite(g.E.zmp), axis=1)
    ground: dict[int, list[tuple[np.ndarray, np.ndarray]]] = {}  # by column count
    starts = np.flatnonzero(np.diff(key, prepend=-1))
    for i0, i1 in zip(starts, [*starts[1:], g.N], strict=True):
        rows = np.arange(i0, i1)
        ci = g.contact_idx[g.E.phase[i0]]
        pts = [g.VS[i0:i1][:, on_s[i0]], g.VO[i0:i1][:, ci[on_o[i0, : ci.size]]]]
        on = np.concatenate(pts, axis=1)
        zrows = rows[defined[rows]]
        if on.shape[1] and zrows.size:
            zmp_margin[zrows] = _hull_margins(on[zrows - i0][:, :, :2], g.E.zmp[zrows])
        gp = [_inflate(x, -STANDARD.cop_margin_min) for x in pts if x.shape[1]]
        if gp:
            A = _cone_matrix(np.concatenate(gp, axis=1), g.gens, g.L)
            ground.setdefault(A.shape[2], []).append((rows, A))
    b_ground = np.concatenate([g.E.W[:, :3], g.E.W[:, 3:] / g.L], axis=1) / g.mg
    for parts in ground.values():
        rows = np.concatenate([r for r, _ in parts])
        ground_cone[rows] = nnls_residuals(np.concatenate([A for _, A in parts]), b_ground[rows])
    _add(
        checks,
        CheckResult.from_series(
            g.nm + "zmp_margin", zmp_margin, g.t, STANDARD.zmp_margin_min, "mm", "min", MM
        ),
    )
    _add(
        checks,
        CheckResult.from_series(g.nm + "ground_force", g.E.W[:, 2] / g.mg, g.t, 0.0, "x mg", "min"),
    )
    _add(
        checks,
        CheckResult.from_series(
            g.nm + "ground_wrench_cone",
            ground_cone,
            g.t,
            STANDARD.cone_residual_max,
            "x mg",
            "max",
            details=["some split over the contact vertices"] * g.N,
        ),
    )


def _joint_limit_checks(g: _Grid, checks: dict[str, CheckResult]) -> None:
    """Joint positions, velocities and torques within their limits (stored data: the stored
    values themselves too).
    """
    # joint limits (stored data: the stored joint values themselves)
    names = g.biped.joint_names
    qj, vj = g.E.qj, g.E.vj
    tau = np.abs(g.E.tau) if g.E.has_wrenches else np.zeros_like(g.E.tau)
    if g.stored is not None and "joint_torque" in g.stored:  # the data and the recomputation
        tau = np.maximum(tau, np.abs(np.asarray(g.stored["joint_torque"], float)))
    exc = np.maximum(qj - g.lim.upper, g.lim.lower - qj)
    _add(
        checks,
        CheckResult.from_columns(
            g.nm + "joint_position", exc, names, g.t, STANDARD.position_slack, "rad"
        ),
    )
    rv = np.abs(vj) / g.lim.velocity
    _add(
        checks,
        CheckResult.from_columns(
            g.nm + "joint_velocity", rv, names, g.t, STANDARD.velocity_ratio, "x limit"
        ),
    )
    if g.E.has_wrenches or (g.stored is not None and "joint_torque" in g.stored):
        rt = np.abs(tau) / g.lim.effort
        _add(
            checks,
            CheckResult.from_columns(
                g.nm + "joint_torque", rt, names, g.t, STANDARD.torque_ratio, "x limit"
            ),
        )


def _contact_wrench_checks(g: _Grid, checks: dict[str, CheckResult]) -> None:
    """Each foot's contact wrench: unilateral, inside friction, its CoP in its own contact, its
    whole wrench producible by its vertices; none on a foot in the air.
    """
    # contact wrenches: each one the foot can produce
    WS, WO = g.E.wrench[g.stance], g.E.wrench[g.other]
    load = STANDARD.load_fraction * g.mg
    normal = np.column_stack([WS[:, 2], np.where(g.has_other, WO[:, 2], np.nan)])
    ft = np.column_stack([np.hypot(WS[:, 0], WS[:, 1]), np.hypot(WO[:, 0], WO[:, 1])])
    fric = ft - g.mu * normal
    foot = [g.stance.value, g.other.value]
    _add(
        checks,
        CheckResult.from_columns(
            g.nm + "normal_force", normal, foot, g.t, STANDARD.normal_force_min, "N", "min"
        ),
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(normal > load, ft / normal, np.nan)
    rmax = float(np.nanmax(ratio)) if np.isfinite(ratio).any() else 0.0
    c = CheckResult.from_columns(g.nm + "friction", fric, foot, g.t, STANDARD.friction_slack, "N")
    if c is not None:
        c = replace(c, detail=f"{c.detail}; max |Ft|/Fz = {rmax:.3f} (mu = {g.mu:g})")
    _add(checks, c)
    # CoP in the foot's own contact: the stance sole polygon, the other foot's edge segment
    with np.errstate(divide="ignore", invalid="ignore"):
        cop_s = np.column_stack([-WS[:, 4] / WS[:, 2], WS[:, 3] / WS[:, 2]])
        cop_o = np.column_stack([-WO[:, 4] / WO[:, 2], WO[:, 3] / WO[:, 2]])
    m_s = np.where(WS[:, 2] > load, _polygon_margins(g.VS[:, :, :2], np.nan_to_num(cop_s)), np.nan)
    m_o = np.full(g.N, np.nan)
    for p, ci in enumerate(g.contact_idx):
        sel = g.phase_rows[p][WO[g.phase_rows[p], 2] > load]
        if not (ci.size and sel.size):
            continue
        pts = g.VO[sel][:, ci, :2]
        if ci.size == 2:
            m_o[sel] = _segment_margins(pts[:, 0], pts[:, 1], cop_o[sel])
        else:
            m_o[sel] = _hull_margins(pts, cop_o[sel])
    mc = np.column_stack([m_s, m_o])
    _add(
        checks,
        CheckResult.from_columns(
            g.nm + "cop_margin", mc, foot, g.t, STANDARD.cop_margin_min, "mm", "min", MM
        ),
    )
    # full wrench (incl. yaw moment) from forces at the (slack-inflated) contact vertices
    cone = np.full((g.N, 2), np.nan)
    AS = _cone_matrix(_inflate(g.VS, -STANDARD.cop_margin_min), g.gens, g.L)
    cone[:, 0] = nnls_residuals(AS, np.concatenate([WS[:, :3], WS[:, 3:] / g.L], axis=1) / g.mg)
    others: dict[int, list[tuple[np.ndarray, np.ndarray]]] = {}  # by column count
    for p, ci in enumerate(g.contact_idx):
        if ci.size and g.phase_rows[p].size:
            A = _cone_matrix(
                _inflate(g.VO[g.phase_rows[p]][:, ci], -STANDARD.cop_margin_min), g.gens, g.L
            )
            others.setdefault(A.shape[2], []).append((g.phase_rows[p], A))
    b_other = np.concatenate([WO[:, :3], WO[:, 3:] / g.L], axis=1) / g.mg
    for parts in others.values():
        rows = np.concatenate([r for r, _ in parts])
        order = np.argsort(rows, kind="stable")  # warm starts follow the samples
        A = np.concatenate([A for _, A in parts])[order]
        cone[rows[order], 1] = nnls_residuals(A, b_other[rows[order]])
    _add(
        checks,
        CheckResult.from_columns(
            g.nm + "wrench_cone", cone, foot, g.t, STANDARD.cone_residual_max, "x mg"
        ),
    )
    air = np.where(
        g.has_other,
        np.nan,
        np.maximum(np.linalg.norm(WO[:, :3], axis=1), np.linalg.norm(WO[:, 3:], axis=1) / g.L)
        / g.mg,
    )
    _add(
        checks,
        CheckResult.from_series(
            g.nm + "airborne_wrench", air, g.t, STANDARD.airborne_wrench_max, "x mg"
        ),
    )


def _collision_checks(g: _Grid, checks: dict[str, CheckResult]) -> None:
    """No foot collision: the floor projections of the two soles never overlap (turned feet
    included; the NLP keeps its swing corners beyond a separating line at the samples).
    """
    gap = polygon_separation(g.VO, g.VS)
    _add(
        checks,
        CheckResult.from_series(
            g.nm + "foot_separation", gap, g.t, STANDARD.foot_separation_min, "mm", "min", MM,
            details=[f"{g.other.value} sole from the {g.stance.value} sole"] * g.N,
        ),
    )  # fmt: skip


def _physical_checks(
    prim: Primitive, biped: Biped, E: _Eval, prefix: str, stored: dict | None
) -> dict[str, CheckResult]:
    """Check the physical standard on one grid (``stored``: the samples dict, if data)."""
    checks: dict[str, CheckResult] = {}
    g = _grid(prim, biped, E, prefix, stored)
    _contact_drift_checks(g, checks)
    _collision_checks(g, checks)
    _zmp_checks(g, checks)
    _joint_limit_checks(g, checks)
    if E.has_wrenches:
        _contact_wrench_checks(g, checks)
    return checks


def _stencils(
    t: np.ndarray, phase_times: np.ndarray, k: int = STANDARD.fd_points
) -> tuple[np.ndarray, np.ndarray]:
    """Pick ``k`` neighbouring samples per sample, all inside one phase, and their weights.

    The polynomial pieces are smooth, but the jerk jumps across a phase boundary; a sample near
    a boundary uses an off-centre stencil. Returns the indices (N x k) and the weights (N x k) of
    the derivative at each sample of the polynomial through its stencil.
    """
    N = t.size
    k = min(k, N)
    eps = 1e-9 * max(1.0, float(phase_times[-1]))
    idx = np.zeros((N, k), int)
    done = np.zeros(N, bool)
    centred = np.zeros(N, bool)
    h = k // 2
    for p in range(len(phase_times) - 1):
        seg = np.flatnonzero((t >= phase_times[p] - eps) & (t <= phase_times[p + 1] + eps))
        if seg.size < k:
            continue
        j = np.arange(seg.size)
        free = ~centred[seg]  # a sample centred in the phase before keeps that stencil
        j0 = np.clip(j - h, 0, seg.size - k)
        idx[seg[free]] = seg[j0[free, None] + np.arange(k)]
        done[seg[free]] = True
        centred[seg[free]] = ((h <= j) & (j < seg.size - h))[free]
    rest = np.flatnonzero(~done)  # phases with fewer than k samples: ignore the boundaries
    idx[rest] = np.clip(rest - h, 0, N - k)[:, None] + np.arange(k)
    X = t[idx]  # N x k nodes
    x = t[:, None]
    w = np.zeros((N, k))
    for j in range(k):
        den = np.ones(N)
        for m in range(k):
            if m != j:
                den *= X[:, j] - X[:, m]
        num = np.zeros(N)
        for skip in range(k):
            if skip == j:
                continue
            term = np.ones(N)
            for m in range(k):
                if m not in (j, skip):
                    term *= x[:, 0] - X[:, m]
            num += term
        w[:, j] = num / den
    return idx, w


def _fd(y: np.ndarray, st: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """Finite-difference time derivative along axis 0 on the phase-wise stencils ``st``."""
    idx, w = st
    return np.einsum("nk,nk...->n...", w, y[idx])


def _fd_angular_velocity(
    quat: np.ndarray, stencils: list[tuple[np.ndarray, np.ndarray]]
) -> list[np.ndarray]:
    """World angular velocity from unit quaternions (x y z w) by finite differences.

    Differentiates the rotation vectors ``log(R_k R_i^T)`` of each stencil around each sample;
    the stencils share the logarithm of each pair of samples.
    """
    N = len(quat)
    # row by row: the norm of one vector (a dot product) rounds unlike norm(axis=1), and these
    # differences of nearby rotations are sensitive to the last bit
    norms = np.array([np.linalg.norm(q) for q in quat])
    Rs = quaternion_matrices(quat / norms[:, None])
    keys = [np.arange(N)[:, None] * N + idx for idx, _ in stencils]  # pair (i, k): i N + k
    pairs, inverse = np.unique(np.concatenate([k.ravel() for k in keys]), return_inverse=True)
    rel = np.matmul(Rs[pairs % N], np.swapaxes(Rs[pairs // N], 1, 2))
    logs = np.array([pin.log3(r) for r in rel]).reshape(-1, 3)
    out, start = [], 0
    for k, (idx, w) in zip(keys, stencils, strict=True):
        r = logs[inverse[start : start + k.size]].reshape(N, idx.shape[1], 3)
        out.append(np.matmul(w[:, None, :], r)[:, 0])
        start += k.size
    return out


def _fd_check(
    name: str,
    data: np.ndarray,
    fds: tuple[np.ndarray, np.ndarray],
    t: np.ndarray,
    unit: str,
    names: list[str] | None = None,
) -> CheckResult | None:
    """Compare data with the 5-point finite difference of its integral, beyond truncation.

    ``fds`` are the 5-point and 3-point differences; their disagreement estimates the truncation
    error (of the 3-point one, so generously of the 5-point one) and is allowed on top of the
    tolerance, 2 % of the largest value + 1e-3. Vectors (N x 3): norms; joints (N x n): each.
    """
    fd5, fd3 = fds
    if names is None:
        err = np.linalg.norm(data - fd5, axis=1) - np.linalg.norm(fd5 - fd3, axis=1)
        scale = float(np.max(np.linalg.norm(data, axis=1)))
        return CheckResult.from_series(
            name, err, t, STANDARD.fd_relative * scale + STANDARD.fd_absolute, unit
        )
    err = np.abs(data - fd5) - np.abs(fd5 - fd3)
    lim = STANDARD.fd_relative * float(np.abs(data).max()) + STANDARD.fd_absolute
    return CheckResult.from_columns(name, err, names, t, lim, unit)


def _consistency_checks(
    prim: Primitive, biped: Biped, E: _Eval, S: dict[str, np.ndarray], prefix: str
) -> dict[str, CheckResult]:
    """Compare sample data with the recomputation and with their own finite differences."""
    checks: dict[str, CheckResult] = {}
    t = E.t
    mg = biped.mass * biped.gravity
    names = biped.joint_names
    if t.size >= 2:
        steps = np.diff(t)
        _add(
            checks,
            CheckResult.from_series(
                prefix + "time_grid", steps, t[1:], STANDARD.time_step_min, "s", "min", where=True
            ),
        )
    increasing = t.size < 2 or bool(np.all(np.diff(t) > STANDARD.time_step_min))
    span = np.array([abs(t[0]), abs(t[-1] - prim.duration)])
    _add(
        checks,
        CheckResult.from_series(
            prefix + "time_span", span, np.array([t[0], t[-1]]), STANDARD.time_span_error_max, "s"
        ),
    )
    _add(
        checks,
        CheckResult.from_series(
            prefix + "quaternion_norm",
            np.abs(E.quat_norm - 1.0),
            t,
            STANDARD.quaternion_norm_error_max,
            "-",
        ),
    )
    if "zmp" in S:
        err = np.linalg.norm(np.asarray(S["zmp"], float) - E.zmp, axis=1)
        err = np.where(np.isfinite(err), err, np.inf)
        _add(
            checks,
            CheckResult.from_series(
                prefix + "zmp_error", err, t, STANDARD.zmp_error_max, "mm", scale=MM
            ),
        )
    if "com" in S:
        err = np.linalg.norm(np.asarray(S["com"], float) - E.com, axis=1)
        _add(
            checks,
            CheckResult.from_series(
                prefix + "com_error", err, t, STANDARD.com_error_max, "mm", scale=MM
            ),
        )
    if "joint_torque" in S and E.has_wrenches:
        rel = np.abs(np.asarray(S["joint_torque"], float) - E.tau) / biped.limits.effort
        _add(
            checks,
            CheckResult.from_columns(
                prefix + "torque_error", rel, names, t, STANDARD.torque_error_max, "x limit"
            ),
        )
    if E.has_wrenches:
        rf = np.linalg.norm(E.W_residual[:, :3], axis=1) / mg
        rm = np.linalg.norm(E.W_residual[:, 3:], axis=1) / mg
        _add(
            checks,
            CheckResult.from_series(
                prefix + "wrench_balance_force", rf, t, STANDARD.wrench_force_error_max, "x mg"
            ),
        )
        _add(
            checks,
            CheckResult.from_series(
                prefix + "wrench_balance_moment",
                rm,
                t,
                STANDARD.wrench_moment_error_max,
                "mm",
                scale=MM,
            ),
        )
    if t.size >= 3 and increasing and float(np.max(np.diff(t))) <= STANDARD.fd_max_step:
        P, Qt = E.base_position, E.base_quaternion
        V, W = E.base_linear_velocity, E.base_angular_velocity
        A, Wd = E.base_linear_acceleration, E.base_angular_acceleration
        st5 = _stencils(t, prim.phase_times, STANDARD.fd_points)
        st3 = _stencils(t, prim.phase_times, 3)

        def fd(y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            return _fd(y, st5), _fd(y, st3)

        fd_w = tuple(_fd_angular_velocity(Qt, [st5, st3]))
        qj, vj, aj = E.qj, E.vj, E.aj
        for c in (
            _fd_check(prefix + "base_linear_velocity", V, fd(P), t, "m/s"),
            _fd_check(prefix + "base_angular_velocity", W, fd_w, t, "rad/s"),
            _fd_check(prefix + "base_linear_acceleration", A, fd(V), t, "m/s^2"),
            _fd_check(prefix + "base_angular_acceleration", Wd, fd(W), t, "rad/s^2"),
            _fd_check(prefix + "joint_velocity_fd", vj, fd(qj), t, "rad/s", names),
            _fd_check(prefix + "joint_acceleration_fd", aj, fd(vj), t, "rad/s^2", names),
        ):
            _add(checks, c)
    return checks


def _finite_check(name: str, S: dict[str, np.ndarray], E: _Eval) -> CheckResult:
    """Count the non-finite values in the samples and in the recomputation.

    Must be 0: a NaN would otherwise read as "not applicable" in the other checks.
    """
    arrays = [np.asarray(v, float) for k, v in S.items() if isinstance(v, np.ndarray)]
    arrays += [E.W, E.com, E.tau, E.vertices[Side.LEFT], E.vertices[Side.RIGHT]]
    bad = sum(int(np.count_nonzero(~np.isfinite(a))) for a in arrays)
    return CheckResult(name, float(bad), 0.0, bad == 0, "values", None)


def _continuity_checks(prim: Primitive, biped: Biped) -> dict[str, CheckResult]:
    """Joint position/velocity jumps at the phase boundaries (from the Bezier coefficients)."""
    checks: dict[str, CheckResult] = {}
    pt = prim.phase_times
    C = prim.joints.coefficients
    if len(C) < 2:
        return checks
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
        det_q.append(biped.joint_names[int(np.argmax(jq))])
        det_v.append(biped.joint_names[int(np.argmax(jv))])
    tb_a = np.array(tb)
    _add(
        checks,
        CheckResult.from_series(
            "joint_continuity_position",
            np.array(dq),
            tb_a,
            STANDARD.continuity_q_max,
            "rad",
            details=det_q,
        ),
    )
    _add(
        checks,
        CheckResult.from_series(
            "joint_continuity_velocity",
            np.array(dv),
            tb_a,
            STANDARD.continuity_v_max,
            "rad/s",
            details=det_v,
        ),
    )
    return checks


def _swing_clearance(prim: Primitive, biped: Biped) -> CheckResult | None:
    """Lowest swing-sole corner at the middle of each airborne phase (reported)."""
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
        z = (oMf.translation + verts @ oMf.rotation[:, :2].T)[:, 2]
        vals.append(z.min())
        times.append(tm)
    if not vals:
        return None
    return CheckResult.from_series(
        "swing_clearance",
        np.array(vals),
        np.array(times),
        None,
        "mm",
        "min",
        MM,
        details=[f"mid-swing, {prim.other.value} sole"] * len(vals),
    )


def _grid_checks(
    prim: Primitive, biped: Biped, E: _Eval, S: dict[str, np.ndarray], prefix: str
) -> dict[str, CheckResult]:
    """Every check of one grid of samples: finite, physical standard, consistency."""
    checks: dict[str, CheckResult] = {}
    _add(checks, _finite_check(prefix + "finite", S, E))
    checks.update(_physical_checks(prim, biped, E, prefix, S))
    checks.update(_consistency_checks(prim, biped, E, S, prefix))
    return checks


def _nlp_split_checks(prim: Primitive, biped: Biped, E: _Eval) -> dict[str, CheckResult]:
    """Report the NLP's own split in double support (informational).

    The NLP fixes the other foot's corner forces as polynomials (``prim.other_force_at``) and
    the stance foot carries the rest of the ground wrench; it enforces that split at its samples
    only. Reported: the stance foot's CoP margin in its sole under that split, and how far the
    sampled split (``sample_at``) departs from it.
    """
    checks: dict[str, CheckResult] = {}
    if not any(len(c.other_vertices) for c in prim.contacts):
        return checks
    stance, other = prim.stance, prim.other
    t, N = E.t, E.t.size
    mg = biped.mass * biped.gravity
    L = biped.foot.length
    _, f_other = prim.other_force_at(t)
    W_other = np.zeros((N, 6))
    double = np.zeros(N, bool)
    for p, c in enumerate(prim.contacts):
        sel = np.flatnonzero(E.phase == p)
        if len(c.other_points) and sel.size:
            double[sel] = True
            W_other[sel] = wrench_of_points(c.other_points, np.stack([f_other[i] for i in sel]))
    W_stance = E.W - W_other
    load = W_stance[:, 2] > STANDARD.load_fraction * mg
    with np.errstate(divide="ignore", invalid="ignore"):
        cop = np.column_stack([-W_stance[:, 4] / W_stance[:, 2], W_stance[:, 3] / W_stance[:, 2]])
    m = _polygon_margins(E.vertices[stance][:, :, :2], np.nan_to_num(cop))
    m = np.where(double & load, m, np.nan)
    _add(
        checks,
        CheckResult.from_series(
            "nlp_split_cop_margin",
            m,
            t,
            None,
            "mm",
            "min",
            MM,
            details=[f"{stance.value} sole, polynomial {other.value} forces"] * N,
        ),
    )
    if E.has_wrenches:
        d = E.wrench[other] - W_other
        dev = np.maximum(np.linalg.norm(d[:, :3], axis=1), np.linalg.norm(d[:, 3:], axis=1) / L)
        _add(
            checks,
            CheckResult.from_series(
                "nlp_split_deviation",
                np.where(double, dev / mg, np.nan),
                t,
                None,
                "x mg",
                details=[f"{other.value} wrench vs the polynomial forces"] * N,
            ),
        )
    return checks


def verify(
    prim: Primitive,
    biped: Biped,
    samples: dict[str, np.ndarray] | None = None,
    dt: float = 1e-3,
) -> VerificationReport:
    """Check ``prim`` (and its stored ``samples``, as data) against the physical standard.

    Parameters
    ----------
    prim
        The primitive (stance sole at the world origin).
    biped
        The robot it was synthesised for.
    samples
        Stored samples (the ``prim.sample(biped, dt)`` layout) to check as data; None: only the
        dense grid.
    dt
        Dense grid step [s] (1 kHz by default).

    Returns
    -------
    VerificationReport
        ``passed`` and every check's worst value and time (see the module docstring).
    """
    t_start = time.perf_counter()
    n = int(np.ceil(prim.duration / dt - 1e-9)) + 1
    t = np.linspace(0.0, prim.duration, n)
    dense = sample_at(prim, biped, t)
    E = _Eval(prim, biped, dense)
    checks = _grid_checks(prim, biped, E, dense, "")
    checks.update(_continuity_checks(prim, biped))
    _add(checks, _swing_clearance(prim, biped))
    checks.update(_nlp_split_checks(prim, biped, E))
    checks.update(contact_checks(prim, biped, E.t, E.vertices[prim.other]))
    margins = [checks["zmp_margin"].worst / MM]
    n_stored = 0
    if samples is not None:
        ES = _Eval(prim, biped, samples)
        n_stored = ES.t.size
        checks.update(_grid_checks(prim, biped, ES, samples, "stored."))
        margins.append(checks["stored.zmp_margin"].worst / MM)
    # energy on the dense grid (torques recomputed with the contact wrenches)
    mech = mechanical_energy(t, E.tau, E.vj)
    pos = positive_work(t, E.tau, E.vj)
    dist = float(E.com[-1, 0] - E.com[0, 0])
    mg = biped.mass * biped.gravity
    cot = mech / (mg * abs(dist)) if abs(dist) >= STANDARD.cot_min_distance else None
    return VerificationReport(
        passed=all(c.passed for c in checks.values()),
        checks=checks,
        mechanical_energy=mech,
        positive_work=pos,
        cost_of_transport=cot,
        min_zmp_margin=float(min(margins)),
        dt=float(t[1] - t[0]) if n > 1 else float(dt),
        n_dense=n,
        n_stored=n_stored,
        verify_time=time.perf_counter() - t_start,
        extras={"com_displacement": dist},
    )
