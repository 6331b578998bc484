"""Dense verification of a walking primitive against the physical standard.

The NLP of :mod:`wpsynth.synthesis` enforces its constraints at a few samples per phase only. This
module checks the result *densely* and *independently of the NLP graph*: pinocchio numerics only
(``rnea``, ``centerOfMass``, frame placements, velocities and accelerations), on a 1 kHz grid of
the primitive and, if given, on the stored ``samples`` treated as plain data: the pinocchio state
``(q, v, a)`` is rebuilt from the stored base pose and world-frame velocities/accelerations
(``v_lin = R^T v_world``, ``w = R^T w_world``, ``a_lin = R^T a_world - w x v_lin``,
``wd = R^T wd_world``) and joints, and everything is recomputed from it.

The physical standard (conventions: root sole frame at the world origin, floor z = 0, gravity -z;
a contact vertex is a corner of ``FootGeometry.vertices``, placed with the sole frame's pinocchio
placement; the vertices *in contact* are the root foot's four and the other foot's
``contacts[p].other_vertices``):

========================  ===================================================================
``zmp_margin``            ZMP of the ground wrench the motion needs (rnea base wrench, world)
                          inside the support polygon of the contact vertices that are on the
                          floor (|z| <= 1 mm): signed margin >= -1 mm.
``ground_force``          vertical ground force > 0 (the floor cannot pull).
``contact_slip_xy/_z``    every contact vertex within 1.5 mm (horizontally / vertically) of its
                          place: the root's at its sole-frame corner (the root sole is the
                          world origin), the other foot's at ``contacts[p].other_points``.
``penetration``           no vertex of either sole below z = -1 mm.
``root_velocity``         root-sole vertices at rest (speed <= 1 mm/s) ...
``root_acceleration``     ... and not accelerating (<= 0.01 m/s^2): the contact constraint the
                          ground wrench relies on.
``joint_position``        at most 1e-4 rad past a position limit.
``joint_velocity``        ``|qd| <= 1.005`` times the velocity limit.
``joint_torque``          ``|tau| <= 1.005`` times the effort limit (tau from rnea with the
                          contact wrenches as external forces on the soles' parent joints).
``normal_force``          each foot in contact: normal force >= -1e-6 N.
``friction``              each foot in contact: ``|F_t| - mu F_z <= 1e-6 N``.
``cop_margin``            each loaded foot (F_z > 1e-4 m g): its CoP (-M_y/F_z, M_x/F_z) inside
                          its own contact (root: sole polygon; other foot: the toe/heel edge
                          segment) with margin >= -1 mm.
``wrench_cone``           each foot's wrench (incl. the yaw moment) is a non-negative combination
                          of forces at its contact vertices inside 16-sided pyramids inscribed in
                          the friction cones: least-squares residual <= 1e-4 m g.
``airborne_wrench``       the other foot carries no wrench while it is not in contact.
``joint_continuity_*``    joint positions (1e-6 rad) and velocities (1e-4 rad/s) continuous at
                          the phase boundaries (no impact).
``swing_clearance``       reported: lowest swing-sole corner at mid-swing, and
``swing_min_height``      lowest swing-sole corner while airborne (>= -1 mm).
========================  ===================================================================

On the stored samples the same checks are run (names prefixed ``stored.``; joint limits there use
the stored joint data), plus consistency with the recomputation: ZMP within 3 mm, CoM within
2 mm, torques within 2 % of each joint's effort limit, the two contact wrenches summing to the
ground wrench (force within 1e-3 m g, moment within 1 mm x m g), unit quaternions, the time grid
spanning the primitive, and stored velocities/accelerations consistent with finite differences of
the stored positions/velocities (within 2 % of the largest value + 1e-3).

The report also gives the mechanical energy ``int sum |tau qd| dt``, the positive work
``int sum max(tau qd, 0) dt`` (trapezoid on the 1 kHz grid) and the cost of transport
``E / (m g d)`` (d the forward CoM displacement; None if |d| < 1 mm).

A primitive that fails any check is never stored: the writers of the database accept only a
passed report (``report.passed``), and ``report.failures()`` says what failed, by how much, when.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import pinocchio as pin

from .primitive import Primitive, rooted_base_state, sample_at
from .robot import Biped, Side
from .support import convex_hull

__all__ = ["CheckResult", "VerificationReport", "verify"]

# -- the physical standard ------------------------------------------------------------------------
FLOOR_TOL = 1e-3  # [m] a vertex with |z| <= this is on the floor (support polygon)
ZMP_MARGIN_MIN = -1e-3  # [m]
SLIP_MAX = 1.5e-3  # [m] contact-vertex drift (xy and z separately)
PENETRATION_MIN = -1e-3  # [m]
ROOT_SPEED_MAX = 1e-3  # [m/s]
ROOT_ACCEL_MAX = 1e-2  # [m/s^2]
POSITION_SLACK = 1e-4  # [rad]
VELOCITY_RATIO = 1.005
TORQUE_RATIO = 1.005
NORMAL_FORCE_MIN = -1e-6  # [N]
FRICTION_SLACK = 1e-6  # [N]
COP_MARGIN_MIN = -1e-3  # [m]
LOAD_FRACTION = 1e-4  # a foot is loaded when F_z > this * m g (CoP defined)
CONE_EDGES = 16
CONE_RESIDUAL_MAX = 1e-4  # [m g]
AIRBORNE_WRENCH_MAX = 1e-6  # [m g]
CONTINUITY_Q_MAX = 1e-6  # [rad]
CONTINUITY_V_MAX = 1e-4  # [rad/s]
# stored vs recomputed
ZMP_ERROR_MAX = 3e-3  # [m]
COM_ERROR_MAX = 2e-3  # [m]
TORQUE_ERROR_MAX = 0.02  # [fraction of the effort limit]
WRENCH_FORCE_ERROR_MAX = 1e-3  # [m g]
WRENCH_MOMENT_ERROR_MAX = 1e-3  # [m] moment error / (m g)
QUATERNION_NORM_ERROR_MAX = 1e-6
TIME_SPAN_ERROR_MAX = 1e-6  # [s]
FD_RELATIVE = 0.02
FD_ABSOLUTE = 1e-3
COT_MIN_DISTANCE = 1e-3  # [m]
UNDEFINED_ZMP_MARGIN = -1.0  # [m] counted for the ZMP where the ground force is not upward

MM = 1e3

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


@dataclass(frozen=True)
class CheckResult:
    """One check of the standard.

    Attributes
    ----------
    name: Check name (``stored.`` prefix: on the stored samples).
    worst: Worst value over the grid, in ``unit``.
    limit: The standard, in ``unit``; None for a reported (informational) value.
    passed: Whether ``worst`` meets ``limit``.
    unit: Unit of ``worst`` and ``limit`` (``mm``, ``rad``, ``x limit``, ``x mg``, ...).
    where: Time [s] of the worst value (None if it is not a time-local value).
    kind: ``max`` (``worst <= limit`` passes) or ``min`` (``worst >= limit`` passes).
    detail: Which joint/foot/vertex gave the worst value, and context.
    """

    name: str
    worst: float
    limit: float | None
    passed: bool
    unit: str
    where: float | None
    kind: str = "max"
    detail: str = ""

    def line(self) -> str:
        """One line: ``name: worst -3.2 mm at t=0.41 s (limit -1 mm)``."""
        s = f"{self.name}: worst {_fmt(self.worst)} {self.unit}"
        if self.where is not None:
            s += f" at t={self.where:.3f} s"
        s += f" (limit {_fmt(self.limit)} {self.unit})" if self.limit is not None else " (reported)"
        if self.detail:
            s += f" [{self.detail}]"
        return s

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict."""
        return {
            "name": self.name,
            "worst": float(self.worst),
            "limit": None if self.limit is None else float(self.limit),
            "passed": bool(self.passed),
            "unit": self.unit,
            "where": None if self.where is None else float(self.where),
            "kind": self.kind,
            "detail": self.detail,
        }


@dataclass(frozen=True)
class VerificationReport:
    """Outcome of :func:`verify`.

    Attributes
    ----------
    passed: Every check passed.
    checks: The checks by name (see the module docstring).
    mechanical_energy: ``int sum_i |tau_i qd_i| dt`` on the dense grid [J].
    positive_work: ``int sum_i max(tau_i qd_i, 0) dt`` [J].
    cost_of_transport: ``mechanical_energy / (m g d)``, d the forward CoM displacement; None if
        |d| < 1 mm.
    min_zmp_margin: Worst ZMP margin in the support polygon, dense grid and stored samples [m].
    dt: Dense grid step [s]; n_dense, n_stored: grid sizes (n_stored 0 without samples).
    verify_time: Wall time of the verification [s].
    """

    passed: bool
    checks: dict[str, CheckResult]
    mechanical_energy: float
    positive_work: float
    cost_of_transport: float | None
    min_zmp_margin: float
    dt: float = 1e-3
    n_dense: int = 0
    n_stored: int = 0
    verify_time: float = 0.0
    extras: dict[str, Any] = field(default_factory=dict)

    def failures(self) -> list[str]:
        """One line per failed check (empty if passed)."""
        return [c.line() for c in self.checks.values() if not c.passed]

    def summary(self) -> str:
        """Multi-line table of every check plus the energy figures."""
        w = max(len(n) for n in self.checks) if self.checks else 10
        head = f"{'check':<{w}}  {'worst':>12}  {'limit':>12}  {'unit':<8} {'t [s]':>7}  result"
        lines = [head, "-" * len(head)]
        for c in self.checks.values():
            where = f"{c.where:7.3f}" if c.where is not None else "       "
            res = "ok" if c.passed else "FAIL"
            if c.limit is None:
                res = "reported"
            lim = "-" if c.limit is None else ("<= " if c.kind == "max" else ">= ") + _fmt(c.limit)
            row = f"{c.name:<{w}}  {_fmt(c.worst):>12}  {lim:>12}  {c.unit:<8} {where}  {res}"
            if c.detail:
                row += f"  {c.detail}"
            lines.append(row)
        lines.append("-" * len(head))
        cot = "n/a" if self.cost_of_transport is None else f"{self.cost_of_transport:.4f}"
        lines.append(
            f"mechanical energy {self.mechanical_energy:.4f} J, positive work "
            f"{self.positive_work:.4f} J, cost of transport {cot}, min ZMP margin "
            f"{MM * self.min_zmp_margin:.2f} mm"
        )
        lines.append(
            f"{'PASSED' if self.passed else 'FAILED'} ({len(self.failures())} of "
            f"{len(self.checks)} checks failed; {self.n_dense} dense points at dt = {self.dt:g} s, "
            f"{self.n_stored} stored samples, {self.verify_time:.2f} s)"
        )
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict (nested; ``checks`` maps names to :meth:`CheckResult.to_dict`)."""
        return {
            "passed": bool(self.passed),
            "mechanical_energy": float(self.mechanical_energy),
            "positive_work": float(self.positive_work),
            "cost_of_transport": (
                None if self.cost_of_transport is None else float(self.cost_of_transport)
            ),
            "min_zmp_margin": float(self.min_zmp_margin),
            "dt": float(self.dt),
            "n_dense": int(self.n_dense),
            "n_stored": int(self.n_stored),
            "verify_time": float(self.verify_time),
            "failures": self.failures(),
            "checks": {k: c.to_dict() for k, c in self.checks.items()},
            **{k: _jsonable(v) for k, v in self.extras.items()},
        }


def _fmt(x: float | None) -> str:
    if x is None:
        return "-"
    x = float(x)
    if x == 0.0 or 1e-3 <= abs(x) < 1e5:
        return f"{x:.4g}"
    return f"{x:.3e}"


def _jsonable(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    return v


# -- per-sample recomputation ---------------------------------------------------------------------
class _Eval:
    """Quantities recomputed with pinocchio from one samples dict (N points).

    ``split_from_primitive``: ignore any stored contact wrenches and use the primitive's own
    definition of the split (other-foot corner forces ``prim.other_force_at`` at
    ``contacts[p].other_points``, the root foot carrying the rest of the ground wrench).
    """

    def __init__(
        self,
        prim: Primitive,
        biped: Biped,
        S: dict[str, np.ndarray],
        split_from_primitive: bool = False,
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
        self.phase = prim.joints.phase_of(t)
        P = np.asarray(S["base_position"], float)
        Qt = np.asarray(S["base_quaternion"], float)
        Vw = np.asarray(S["base_linear_velocity"], float)
        Ww = np.asarray(S["base_angular_velocity"], float)
        Aw = np.asarray(S["base_linear_acceleration"], float)
        Wdw = np.asarray(S["base_angular_acceleration"], float)
        Qj = np.asarray(S["joint_position"], float)
        Vj = np.asarray(S["joint_velocity"], float)
        Aj = np.asarray(S["joint_acceleration"], float)
        self.qj, self.vj = Qj, Vj
        self.quat_norm = np.linalg.norm(Qt, axis=1)
        root, other = prim.root, prim.other
        if split_from_primitive:
            self.has_wrenches = True
            _, f_other = prim.other_force_at(t)
            self.wrench = {s: np.zeros((N, 6)) for s in Side}
        else:
            self.has_wrenches = all(f"contact_wrench_{s.value}" in S for s in Side)
            self.wrench = {
                s: (
                    np.asarray(S[f"contact_wrench_{s.value}"], float).copy()
                    if self.has_wrenches
                    else np.zeros((N, 6))
                )
                for s in Side
            }
        fids = biped.sole_frame_ids
        jids = {s: m.frames[fids[s]].parentJoint for s in Side}
        verts = {s: biped.foot.vertices(s) for s in Side}
        self.vertices = {s: np.zeros((N, 4, 3)) for s in Side}
        self.root_speed = np.zeros(N)
        self.root_accel = np.zeros(N)
        self.W = np.zeros((N, 6))  # ground wrench the motion needs (world, about the origin)
        self.W_residual = np.zeros((N, 6))  # W - W_left - W_right
        self.com = np.zeros((N, 3))
        self.tau = np.zeros((N, n))
        for i in range(N):
            quat = Qt[i] / self.quat_norm[i]
            R = pin.Quaternion(quat).toRotationMatrix()
            vl, wl = R.T @ Vw[i], R.T @ Ww[i]
            al = R.T @ Aw[i] - np.cross(wl, vl)
            wdl = R.T @ Wdw[i]
            q = np.concatenate([P[i], quat, Qj[i]])
            v = np.concatenate([vl, wl, Vj[i]])
            a = np.concatenate([al, wdl, Aj[i]])
            self.com[i] = pin.centerOfMass(m, d, q, False)
            # NB pin.rnea does not update data.oMi: the placements used below (base wrench to the
            # world, contact wrenches to the joints) come from this forward kinematics.
            pin.forwardKinematics(m, d, q, v, a)
            for s in Side:
                oMf = pin.updateFramePlacement(m, d, fids[s])
                Rf, pf = oMf.rotation, oMf.translation
                r = verts[s] @ Rf[:, :2].T  # (4 x 3) sole-frame corner offsets in world axes
                self.vertices[s][i] = pf + r
                if s is root:
                    vel = pin.getFrameVelocity(m, d, fids[s], pin.LOCAL_WORLD_ALIGNED)
                    acc = pin.getFrameClassicalAcceleration(
                        m, d, fids[s], pin.LOCAL_WORLD_ALIGNED
                    )
                    w_, al_ = vel.angular, acc.angular
                    pv = vel.linear + np.cross(w_, r)
                    pa = acc.linear + np.cross(al_, r) + np.cross(w_, np.cross(w_, r))
                    self.root_speed[i] = np.linalg.norm(pv, axis=1).max()
                    self.root_accel[i] = np.linalg.norm(pa, axis=1).max()
            oMb = d.oMi[1].copy()
            oMj = {s: d.oMi[jids[s]].copy() for s in Side}
            tau0 = np.array(pin.rnea(m, d, q, v, a), copy=True)
            W = oMb.act(pin.Force(tau0[:6])).vector
            self.W[i] = W
            if split_from_primitive:
                pts = prim.contacts[self.phase[i]].other_points
                fo = f_other[i]
                if len(pts):
                    self.wrench[other][i] = np.concatenate(
                        [fo.sum(axis=0), np.cross(pts, fo).sum(axis=0)]
                    )
                self.wrench[root][i] = W - self.wrench[other][i]
            fext = [pin.Force.Zero() for _ in range(m.njoints)]
            for s in Side:
                fext[jids[s]] = fext[jids[s]] + oMj[s].actInv(pin.Force(self.wrench[s][i]))
            tau = np.array(pin.rnea(m, d, q, v, a, fext), copy=True)
            self.W_residual[i] = W - self.wrench[Side.LEFT][i] - self.wrench[Side.RIGHT][i]
            self.tau[i] = tau[6:]
        Fz = self.W[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            self.zmp = np.column_stack([-self.W[:, 4] / Fz, self.W[:, 3] / Fz])
        self.contact_idx = [np.asarray(prim.contacts[p].other_vertices, int) for p in self.phase]


# -- check helpers --------------------------------------------------------------------------------
def _result(
    name: str,
    values: np.ndarray,
    t: np.ndarray,
    limit: float | None,
    unit: str,
    kind: str = "max",
    scale: float = 1.0,
    details: list[str] | None = None,
    where: bool = True,
) -> CheckResult | None:
    """Worst of ``values`` (NaN = not applicable) as a check; None if nothing applies."""
    vals = np.asarray(values, float)
    ok = ~np.isnan(vals)
    if not ok.any():
        return None
    idx = np.flatnonzero(ok)
    j = idx[np.argmax(vals[idx])] if kind == "max" else idx[np.argmin(vals[idx])]
    worst = float(vals[j]) * scale
    lim = None if limit is None else limit * scale
    if lim is None:
        passed = True
    else:
        passed = bool(worst <= lim) if kind == "max" else bool(worst >= lim)
    return CheckResult(
        name=name,
        worst=worst,
        limit=lim,
        passed=passed,
        unit=unit,
        where=float(t[j]) if where else None,
        kind=kind,
        detail=details[j] if details else "",
    )


def _add(checks: dict[str, CheckResult], c: CheckResult | None) -> None:
    if c is not None:
        checks[c.name] = c


def _cone_generators(mu: float, k: int = CONE_EDGES) -> np.ndarray:
    """Unit edges (k x 3) of a k-sided pyramid inscribed in the friction cone of coefficient mu."""
    th = 2.0 * np.pi * np.arange(k) / k
    e = np.column_stack([mu * np.cos(th), mu * np.sin(th), np.ones(k)])
    return e / np.linalg.norm(e, axis=1, keepdims=True)


def _nnls(A: np.ndarray, b: np.ndarray, max_iter: int = 200) -> float:
    """Residual ``min_{x >= 0} |A x - b|`` (Lawson-Hanson active set)."""
    n = A.shape[1]
    x = np.zeros(n)
    passive = np.zeros(n, bool)
    r = b - A @ x
    w = A.T @ r
    tol = 1e-12 * max(1.0, float(np.abs(A).max()) * n)
    it = 0
    while (~passive).any() and w[~passive].max() > tol and it < max_iter:
        it += 1
        j = int(np.argmax(np.where(passive, -np.inf, w)))
        passive[j] = True
        while True:
            it += 1
            z = np.zeros(n)
            z[passive] = np.linalg.lstsq(A[:, passive], b, rcond=None)[0]
            if z[passive].min() > 0.0 or it >= max_iter:
                break
            neg = passive & (z <= 0.0)
            alpha = float(np.min(x[neg] / (x[neg] - z[neg])))
            x = x + alpha * (z - x)
            passive &= x > 1e-15
        x = z
        w = A.T @ (b - A @ x)
    return float(np.linalg.norm(A @ x - b))


def _cone_residual(points: np.ndarray, wrench: np.ndarray, gens: np.ndarray, L: float, mg: float):
    """Distance (in m g) of ``wrench`` (world, about the origin) to the cone of forces inside
    ``gens`` at ``points`` (k x 3); moments scaled by the length L."""
    cols = []
    for p in points:
        cols.append(np.vstack([gens.T, np.cross(p, gens).T / L]))
    A = np.hstack(cols)
    b = np.concatenate([wrench[:3], wrench[3:] / L]) / mg
    return _nnls(A, b)


# -- the checks -----------------------------------------------------------------------------------
def _physical_checks(
    prim: Primitive, biped: Biped, E: _Eval, prefix: str, stored: dict | None
) -> dict[str, CheckResult]:
    """The physical standard on one grid (``stored``: the samples dict when checking data)."""
    checks: dict[str, CheckResult] = {}
    t, N = E.t, E.t.size
    root, other = prim.root, prim.other
    mg = biped.mass * biped.gravity
    mu = biped.friction
    L = biped.foot.length
    gens = _cone_generators(mu)
    lim = biped.limits
    root_ref = np.column_stack([biped.foot.vertices(root), np.zeros(4)])
    VR, VO = E.vertices[root], E.vertices[other]
    nm = prefix

    # contact vertices: reference positions and drift
    slip_xy = np.zeros(N)
    slip_z = np.zeros(N)
    slip_det: list[str] = []
    zmp_margin = np.zeros(N)
    for i in range(N):
        dr = VR[i] - root_ref
        cand_xy = np.linalg.norm(dr[:, :2], axis=1)
        cand_z = np.abs(dr[:, 2])
        labels = [f"{root.value} vertex {k}" for k in range(4)]
        ci = E.contact_idx[i]
        if ci.size:
            ref = prim.contacts[E.phase[i]].other_points
            do = VO[i, ci] - ref
            cand_xy = np.concatenate([cand_xy, np.linalg.norm(do[:, :2], axis=1)])
            cand_z = np.concatenate([cand_z, np.abs(do[:, 2])])
            labels += [f"{other.value} vertex {k}" for k in ci]
        kx, kz = int(np.argmax(cand_xy)), int(np.argmax(cand_z))
        slip_xy[i], slip_z[i] = cand_xy[kx], cand_z[kz]
        slip_det.append(f"xy {labels[kx]}, z {labels[kz]}")
        # support polygon: contact vertices on the floor
        pts = [VR[i][np.abs(VR[i][:, 2]) <= FLOOR_TOL, :2]]
        if ci.size:
            vo = VO[i, ci]
            pts.append(vo[np.abs(vo[:, 2]) <= FLOOR_TOL, :2])
        pts_a = np.vstack(pts)
        if E.W[i, 2] <= 0.0 or not np.all(np.isfinite(E.zmp[i])):
            zmp_margin[i] = UNDEFINED_ZMP_MARGIN
        elif pts_a.shape[0] == 0:
            zmp_margin[i] = UNDEFINED_ZMP_MARGIN
        else:
            zmp_margin[i] = convex_hull(pts_a).margin(E.zmp[i])
    _add(checks, _result(nm + "zmp_margin", zmp_margin, t, ZMP_MARGIN_MIN, "mm", "min", MM))
    _add(checks, _result(nm + "ground_force", E.W[:, 2] / mg, t, 0.0, "x mg", "min"))
    _add(checks, _result(nm + "contact_slip_xy", slip_xy, t, SLIP_MAX, "mm", "max", MM, slip_det))
    _add(checks, _result(nm + "contact_slip_z", slip_z, t, SLIP_MAX, "mm", "max", MM, slip_det))
    zmin = np.minimum(VR[:, :, 2].min(axis=1), VO[:, :, 2].min(axis=1))
    pen_det = [
        root.value if VR[i, :, 2].min() <= VO[i, :, 2].min() else other.value for i in range(N)
    ]
    _add(checks, _result(nm + "penetration", zmin, t, PENETRATION_MIN, "mm", "min", MM, pen_det))
    _add(checks, _result(nm + "root_velocity", E.root_speed, t, ROOT_SPEED_MAX, "mm/s", "max", MM))
    _add(checks, _result(nm + "root_acceleration", E.root_accel, t, ROOT_ACCEL_MAX, "m/s^2"))
    airborne = np.array([prim.contacts[p].airborne for p in E.phase])
    h = np.where(airborne, VO[:, :, 2].min(axis=1), np.nan)
    _add(checks, _result(nm + "swing_min_height", h, t, PENETRATION_MIN, "mm", "min", MM))

    # joint limits (stored data: the stored joint values themselves)
    names = biped.joint_names
    qj, vj = E.qj, E.vj
    tau = E.tau
    if stored is not None and "joint_torque" in stored:
        tau = np.asarray(stored["joint_torque"], float)
    exc = np.maximum(qj - lim.upper, lim.lower - qj)
    jq = np.argmax(exc, axis=1)
    _add(
        checks,
        _result(nm + "joint_position", exc.max(axis=1), t, POSITION_SLACK, "rad",
                details=[names[j] for j in jq]),
    )
    rv = np.abs(vj) / lim.velocity
    _add(
        checks,
        _result(nm + "joint_velocity", rv.max(axis=1), t, VELOCITY_RATIO, "x limit",
                details=[names[j] for j in np.argmax(rv, axis=1)]),
    )
    if E.has_wrenches or stored is None or "joint_torque" in stored:
        rt = np.abs(tau) / lim.effort
        _add(
            checks,
            _result(nm + "joint_torque", rt.max(axis=1), t, TORQUE_RATIO, "x limit",
                    details=[names[j] for j in np.argmax(rt, axis=1)]),
        )

    # contact wrenches: each one a foot can produce
    if E.has_wrenches:
        normal = np.full(N, np.nan)
        fric = np.full(N, np.nan)
        cop = np.full(N, np.nan)
        cone = np.full(N, np.nan)
        air = np.full(N, np.nan)
        det_n, det_f, det_c, det_k = [""] * N, [""] * N, [""] * N, [""] * N
        ratio_max = 0.0
        for i in range(N):
            ci = E.contact_idx[i]
            feet = [(root, VR[i]), (other, VO[i, ci])] if ci.size else [(root, VR[i])]
            if not ci.size:
                w = E.wrench[other][i]
                air[i] = max(np.linalg.norm(w[:3]), np.linalg.norm(w[3:]) / L) / mg
            vals_n, vals_f, vals_c, vals_k = [], [], [], []
            for side, pts in feet:
                w = E.wrench[side][i]
                fz = w[2]
                ft = math.hypot(w[0], w[1])
                vals_n.append((fz, side.value))
                vals_f.append((ft - mu * fz, side.value))
                if fz > LOAD_FRACTION * mg:
                    ratio_max = max(ratio_max, ft / fz)
                    c = np.array([-w[4] / fz, w[3] / fz])
                    poly = convex_hull(pts[:, :2])
                    vals_c.append((poly.margin(c), side.value))
                vals_k.append((_cone_residual(pts, w, gens, L, mg), side.value))
            normal[i], det_n[i] = min(vals_n)
            fric[i], det_f[i] = max(vals_f)
            if vals_c:
                cop[i], det_c[i] = min(vals_c)
            cone[i], det_k[i] = max(vals_k)
        _add(checks, _result(nm + "normal_force", normal, t, NORMAL_FORCE_MIN, "N", "min",
                             details=det_n))
        c = _result(nm + "friction", fric, t, FRICTION_SLACK, "N", "max", details=det_f)
        if c is not None:
            c = replace(c, detail=f"{c.detail}; max |Ft|/Fz = {ratio_max:.3f} (mu = {mu:g})")
        _add(checks, c)
        _add(checks, _result(nm + "cop_margin", cop, t, COP_MARGIN_MIN, "mm", "min", MM, det_c))
        _add(checks, _result(nm + "wrench_cone", cone, t, CONE_RESIDUAL_MAX, "x mg", "max",
                             details=det_k))
        _add(checks, _result(nm + "airborne_wrench", air, t, AIRBORNE_WRENCH_MAX, "x mg"))
    return checks


def _stencils(t: np.ndarray, phase_times: np.ndarray) -> list[list[int]]:
    """Three neighbouring samples per sample, all inside one phase (the polynomial pieces are
    smooth; across a boundary the jerk jumps). A sample on a boundary uses one side."""
    N = t.size
    eps = 1e-9 * max(1.0, float(phase_times[-1]))
    segs = []
    for p in range(len(phase_times) - 1):
        idx = np.flatnonzero((t >= phase_times[p] - eps) & (t <= phase_times[p + 1] + eps))
        if idx.size >= 3:
            segs.append(idx)
    if not segs:
        segs = [np.arange(N)]
    out: list[list[int]] = [[] for _ in range(N)]
    for idx in segs:
        for k, i in enumerate(idx):
            if out[i] and 0 < out[i].index(i) < 2:
                continue  # already centred in an earlier phase
            if idx.size < 3:
                st = list(idx)
            elif k == 0:
                st = list(idx[:3])
            elif k == idx.size - 1:
                st = list(idx[-3:])
            else:
                st = list(idx[k - 1 : k + 2])
            out[i] = [int(j) for j in st]
    for i in range(N):  # samples outside every phase with >= 3 points (tiny grids)
        if not out[i]:
            out[i] = [j for j in (i - 1, i, i + 1) if 0 <= j < N] if N >= 2 else [i]
    return out


def _derivative_weights(ts: np.ndarray, x: float) -> np.ndarray:
    """Weights of the derivative at ``x`` of the Lagrange interpolant through nodes ``ts``."""
    k = len(ts)
    w = np.zeros(k)
    for j in range(k):
        others = [ts[m] for m in range(k) if m != j]
        den = np.prod([ts[j] - o for o in others])
        num = 0.0
        for skip in range(len(others)):
            num += np.prod([x - o for m, o in enumerate(others) if m != skip])
        w[j] = num / den
    return w


def _fd(y: np.ndarray, t: np.ndarray, stencils: list[list[int]]) -> np.ndarray:
    """Finite-difference time derivative along axis 0 on phase-wise stencils."""
    out = np.zeros_like(y, dtype=float)
    for i, st in enumerate(stencils):
        if len(st) < 2:
            continue
        out[i] = _derivative_weights(t[st], t[i]) @ y[st]
    return out


def _fd_angular_velocity(
    quat: np.ndarray, t: np.ndarray, stencils: list[list[int]]
) -> np.ndarray:
    """World angular velocity from unit quaternions (x y z w): finite differences of the rotation
    vectors ``log(R_k R_i^T)`` of the stencil around each sample."""
    Rs = [pin.Quaternion(q / np.linalg.norm(q)).toRotationMatrix() for q in quat]
    out = np.zeros((t.size, 3))
    for i, st in enumerate(stencils):
        if len(st) < 2:
            continue
        r = np.array([pin.log3(Rs[k] @ Rs[i].T) for k in st])
        out[i] = _derivative_weights(t[st], t[i]) @ r
    return out


def _fd_check(name: str, stored_v: np.ndarray, fd: np.ndarray, t: np.ndarray, unit: str):
    err = np.linalg.norm(stored_v - fd, axis=1) if stored_v.ndim == 2 else np.abs(stored_v - fd)
    scale = float(np.max(np.linalg.norm(stored_v, axis=1))) if stored_v.size else 0.0
    return _result(name, err, t, FD_RELATIVE * scale + FD_ABSOLUTE, unit)


def _stored_checks(
    prim: Primitive, biped: Biped, E: _Eval, S: dict[str, np.ndarray]
) -> dict[str, CheckResult]:
    """Stored samples against the recomputation and against their own finite differences."""
    checks: dict[str, CheckResult] = {}
    t = E.t
    mg = biped.mass * biped.gravity
    names = biped.joint_names
    span = np.array([abs(t[0]), abs(t[-1] - prim.duration)])
    _add(checks, _result("stored.time_span", span, np.array([t[0], t[-1]]),
                         TIME_SPAN_ERROR_MAX, "s"))
    _add(checks, _result("stored.quaternion_norm", np.abs(E.quat_norm - 1.0), t,
                         QUATERNION_NORM_ERROR_MAX, "-"))
    if "zmp" in S:
        err = np.linalg.norm(np.asarray(S["zmp"], float) - E.zmp, axis=1)
        err = np.where(np.isfinite(err), err, np.inf)
        _add(checks, _result("stored.zmp_error", err, t, ZMP_ERROR_MAX, "mm", scale=MM))
    if "com" in S:
        err = np.linalg.norm(np.asarray(S["com"], float) - E.com, axis=1)
        _add(checks, _result("stored.com_error", err, t, COM_ERROR_MAX, "mm", scale=MM))
    if "joint_torque" in S and E.has_wrenches:
        rel = np.abs(np.asarray(S["joint_torque"], float) - E.tau) / biped.limits.effort
        _add(checks, _result("stored.torque_error", rel.max(axis=1), t, TORQUE_ERROR_MAX,
                             "x limit", details=[names[j] for j in np.argmax(rel, axis=1)]))
    if E.has_wrenches:
        rf = np.linalg.norm(E.W_residual[:, :3], axis=1) / mg
        rm = np.linalg.norm(E.W_residual[:, 3:], axis=1) / mg
        _add(checks, _result("stored.wrench_balance_force", rf, t, WRENCH_FORCE_ERROR_MAX,
                             "x mg"))
        _add(checks, _result("stored.wrench_balance_moment", rm, t, WRENCH_MOMENT_ERROR_MAX,
                             "mm", scale=MM))
    if t.size >= 2:
        P = np.asarray(S["base_position"], float)
        V = np.asarray(S["base_linear_velocity"], float)
        W = np.asarray(S["base_angular_velocity"], float)
        A = np.asarray(S["base_linear_acceleration"], float)
        Wd = np.asarray(S["base_angular_acceleration"], float)
        Qt = np.asarray(S["base_quaternion"], float)
        st = _stencils(t, prim.phase_times)
        _add(checks, _fd_check("stored.base_linear_velocity", V, _fd(P, t, st), t, "m/s"))
        _add(checks, _fd_check("stored.base_angular_velocity", W,
                               _fd_angular_velocity(Qt, t, st), t, "rad/s"))
        _add(checks, _fd_check("stored.base_linear_acceleration", A, _fd(V, t, st), t,
                               "m/s^2"))
        _add(checks, _fd_check("stored.base_angular_acceleration", Wd, _fd(W, t, st), t,
                               "rad/s^2"))
        qj = np.asarray(S["joint_position"], float)
        vj = np.asarray(S["joint_velocity"], float)
        aj = np.asarray(S["joint_acceleration"], float)
        for nm, y, dy, unit in (
            ("stored.joint_velocity_fd", qj, vj, "rad/s"),
            ("stored.joint_acceleration_fd", vj, aj, "rad/s^2"),
        ):
            err = np.abs(dy - _fd(y, t, st))
            lim = FD_RELATIVE * float(np.abs(dy).max()) + FD_ABSOLUTE
            _add(checks, _result(nm, err.max(axis=1), t, lim, unit,
                                 details=[names[j] for j in np.argmax(err, axis=1)]))
    return checks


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
    _add(checks, _result("joint_continuity_position", np.array(dq), tb_a, CONTINUITY_Q_MAX,
                         "rad", details=det_q))
    _add(checks, _result("joint_continuity_velocity", np.array(dv), tb_a, CONTINUITY_V_MAX,
                         "rad/s", details=det_v))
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
        q, _, _ = rooted_base_state(biped, prim.root, qj, np.zeros_like(qj), np.zeros_like(qj))
        pin.framesForwardKinematics(m, d, q)
        oMf = d.oMf[fid]
        z = (oMf.translation + verts @ oMf.rotation[:, :2].T)[:, 2]
        vals.append(z.min())
        times.append(tm)
    if not vals:
        return None
    return _result("swing_clearance", np.array(vals), np.array(times), None, "mm", "min", MM,
                   details=[f"mid-swing, {prim.other.value} sole"] * len(vals))


def verify(
    prim: Primitive,
    biped: Biped,
    samples: dict[str, np.ndarray] | None = None,
    dt: float = 1e-3,
) -> VerificationReport:
    """Check ``prim`` (and its stored ``samples``, as data) against the physical standard.

    Parameters
    ----------
    prim: The primitive (root sole at the world origin).
    biped: The robot it was synthesised for.
    samples: Stored samples (``prim.sample(biped, dt)`` layout) to check as data; None: only the
        dense grid.
    dt: Dense grid step [s] (1 kHz by default).

    Returns
    -------
    VerificationReport
        ``passed`` and every check's worst value and time (see the module docstring).
    """
    import time

    t_start = time.perf_counter()
    n = int(np.ceil(prim.duration / dt - 1e-9)) + 1
    t = np.linspace(0.0, prim.duration, n)
    dense = sample_at(prim, biped, t)
    E = _Eval(prim, biped, dense, split_from_primitive=True)
    checks = _physical_checks(prim, biped, E, "", None)
    checks.update(_continuity_checks(prim, biped))
    _add(checks, _swing_clearance(prim, biped))
    min_margin = checks["zmp_margin"].worst / MM
    n_stored = 0
    if samples is not None:
        ES = _Eval(prim, biped, samples)
        n_stored = ES.t.size
        checks.update(_physical_checks(prim, biped, ES, "stored.", samples))
        checks.update(_stored_checks(prim, biped, ES, samples))
        if "stored.zmp_margin" in checks:
            min_margin = min(min_margin, checks["stored.zmp_margin"].worst / MM)
    # energy on the dense grid
    power = E.tau * E.vj
    mech = float(np.trapezoid(np.abs(power).sum(axis=1), t))
    pos = float(np.trapezoid(np.maximum(power, 0.0).sum(axis=1), t))
    dist = float(E.com[-1, 0] - E.com[0, 0])
    mg = biped.mass * biped.gravity
    cot = mech / (mg * dist) if abs(dist) >= COT_MIN_DISTANCE else None
    passed = all(c.passed for c in checks.values())
    return VerificationReport(
        passed=passed,
        checks=checks,
        mechanical_energy=mech,
        positive_work=pos,
        cost_of_transport=cot,
        min_zmp_margin=float(min_margin),
        dt=float(t[1] - t[0]) if n > 1 else float(dt),
        n_dense=n,
        n_stored=n_stored,
        verify_time=time.perf_counter() - t_start,
        extras={"com_displacement": dist},
    )
