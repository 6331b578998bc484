"""The result of a synthesis: a walking primitive that can be sampled at any rate.

A primitive is stored in the frame of its *stance* sole (the supporting foot of a step; the
kinematic tree is rooted at it): world origin at that sole frame, x forward, z up, floor z = 0.
Its joints are piecewise Bezier polynomials; the floating base follows from the joints with the
stance sole fixed (pinocchio numerics here); in phases with a second contact, the forces at that
contact's sole corners are polynomials too, and the stance foot carries the remainder of the
ground wrench that the motion requires.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import numpy as np
import pinocchio as pin

from ..model.nnls import nnls_residuals
from ..model.robot import Biped, Side
from ..model.terrain import SwingProfile, leaning_gravity, pitch_rotation, slope_gravity
from ..model.trajectory import PiecewiseBezier
from .flags import parse_flag, relative_height, relative_pose, relative_transform

GRAVITY_AXIS = 2
SAMPLE_DT = 0.005  # [s] the grid of stored samples (primitives and gaits)
#: The joint torques the NLP allows at its samples, and the double-support split keeps between
#: them (:func:`split_ground_wrench`), as a fraction of the effort limits: the verifier's limit
#: is the effort itself (times its slack), so 2 % is left for what happens between samples.
TORQUE_FRACTION = 0.98


class PrimitiveKind(str, Enum):
    """The kinds of walking primitive (report §4.2.1)."""

    STEP = "step"
    ZMP_SHIFT = "zmp_shift"
    TRANSITION = "transition"
    START = "start"
    STOP = "stop"
    #: the periodic step + double-support shift that defines a cyclic gait (solved once per
    #: gait, never stored: it is stored as its step and its ZMP shift)
    CYCLE = "cycle"

    def __str__(self) -> str:
        return self.value


def bezier_end_state(
    C: np.ndarray, T: float, at_end: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity and acceleration at the start (or ``at_end``) of one Bezier phase of
    coefficients ``C`` ((d+1) x n) and duration ``T``, from its three boundary rows.
    """
    C = np.asarray(C, float)
    d = C.shape[0] - 1
    c0, c1, c2 = (C[d], C[d - 1], C[d - 2]) if at_end else (C[0], C[1], C[2])
    direction = -1.0 if at_end else 1.0  # the neighbouring coefficients lie back in time
    return c0.copy(), direction * d * (c1 - c0) / T, d * (d - 1) * (c2 - 2 * c1 + c0) / T**2


@dataclass(frozen=True)
class PhaseContact:
    """Contacts of one phase besides the stance sole (always flat on the floor).

    Attributes
    ----------
    name: Phase name (``pre_swing``, ``swing``, ...).
    other_vertices: Indices into ``FootGeometry.vertices(other side)`` of the other foot's sole
        corners on the floor in this phase ((1, 2) toe edge, (3, 0) heel edge, all four flat,
        () in the air).
    other_points: World positions (k x 3) of those corners, fixed during the phase [m].
    """

    name: str
    other_vertices: tuple[int, ...]
    other_points: np.ndarray

    @property
    def airborne(self) -> bool:
        """The other foot is in the air."""
        return len(self.other_vertices) == 0


@dataclass
class Primitive:
    """A walking primitive.

    Attributes
    ----------
    name, kind: Identification (:class:`PrimitiveKind`: step, zmp_shift, ...).
    stance: The stance foot: its sole is fixed at the world origin during the whole primitive
        (the kinematic tree is rooted at it).
    joints: Joint positions [rad] as piecewise Bezier polynomials (columns = joint order).
    other_forces: Per phase, Bezier coefficients ((d+1) x 3k) of the world forces [N] at the
        other foot's contact corners (None where it has none).
    contacts: Per phase contact description.
    start_flag, end_flag: Boundary posture classes (strings, see :mod:`wpsynth.motion.flags`).
    spec_text, spec_hash: The specification it was solved from (its canonical TOML and hash).
    stats: Solver statistics (status, iterations, build_time, solve_time, objective...).
    verification: Report of the dense verifier (filled by :func:`wpsynth.check.verify.verify`).
    mirrored_from: The primitive it is the mirror image of (None: solved).
    terrain: The ground it was made for, in its stance sole frame: the tread edges under its
        swing and the tread heights between them (:class:`~wpsynth.model.terrain.SwingProfile`;
        None: the flat floor z = 0).
    """

    name: str
    kind: PrimitiveKind
    stance: Side
    joints: PiecewiseBezier
    other_forces: list[np.ndarray | None]
    contacts: list[PhaseContact]
    start_flag: str
    end_flag: str
    spec_text: str = ""
    spec_hash: str = ""
    stats: dict[str, Any] = field(default_factory=dict)
    verification: dict[str, Any] = field(default_factory=dict)
    mirrored_from: str | None = None
    terrain: SwingProfile | None = None

    @property
    def slope(self) -> float:
        """[deg] pitch of the plane both soles stand on, from its flags (0: level ground;
        :mod:`wpsynth.motion.flags`).
        """
        if not self.start_flag:  # a probe without flags: level ground
            return 0.0
        return float(getattr(parse_flag(self.start_flag), "slope", 0.0))

    @property
    def stance_slope(self) -> float:
        """[deg] the slope of the stance sole's plane: its flags' ``slope`` (of the rear sole)
        plus, where the stance sole is the front one on two planes, their ``pitch``.
        """
        if not self.start_flag:  # a probe without flags: level ground
            return 0.0
        f = parse_flag(self.start_flag)
        front = getattr(f, "front", None) is self.stance
        return float(getattr(f, "slope", 0.0) + (getattr(f, "pitch", 0.0) if front else 0.0))

    def other_pitch(self, ip: int) -> float:
        """[rad] the pitch of the other sole's plane relative to the stance sole in phase
        ``ip`` (:func:`other_pitches`; 0 on one plane).
        """
        if not (self.start_flag and self.end_flag):  # a probe without flags: one plane
            return 0.0
        air = [c.airborne for c in self.contacts]
        return other_pitches(self.start_flag, self.end_flag, self.stance, air)[ip]

    def other_sole_origin(self, ip: int) -> np.ndarray:
        """The other sole frame's origin (3) in the stance sole frame in phase ``ip`` (not an
        airborne one), from the flag it stands at then (the start flag before the swing, the
        end flag after it; :func:`~.flags.relative_pose`, :func:`~.flags.relative_height`).
        """
        air = [c.airborne for c in self.contacts]
        f = parse_flag(phase_flags(self.start_flag, self.end_flag, air)[ip])
        x, y, _ = relative_pose(f, self.stance)
        return np.array([x, y, relative_height(f, self.stance)])

    def gravity(self, biped: Biped) -> np.ndarray | None:
        """Gravity in the stance sole frame on its slope (None: the model's, on level ground;
        :func:`~wpsynth.model.terrain.slope_gravity`).
        """
        slope = self.stance_slope
        return slope_gravity(slope, biped.gravity) if slope else None

    @property
    def phase_times(self) -> np.ndarray:
        """Phase boundary times [s]."""
        return self.joints.phase_times

    def boundary_state(self, at_end: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint position, velocity and acceleration at the start (or ``at_end``)."""
        k = -1 if at_end else 0
        T = float(np.diff(self.phase_times)[k])
        return bezier_end_state(self.joints.coefficients[k], T, at_end)

    @property
    def phase_names(self) -> list[str]:
        """Phase names."""
        return [c.name for c in self.contacts]

    @property
    def duration(self) -> float:
        """Duration [s]."""
        return self.joints.duration

    @property
    def other(self) -> Side:
        """The non-stance foot."""
        return self.stance.other

    def other_force_at(self, t: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
        """Other-contact corner forces at times ``t``: phase index per time and a list of
        (k x 3) force arrays (empty where that phase has no other contact).
        """
        t = np.atleast_1d(np.asarray(t, float))
        ph = self.joints.phase_of(t)
        out: list[np.ndarray] = [np.zeros((0, 3))] * t.size
        for p in np.unique(ph):
            C = self.other_forces[p]
            if C is None:
                continue
            sel = np.flatnonzero(ph == p)
            pw = PiecewiseBezier(self.phase_times[p : p + 2] - self.phase_times[p], (C,))
            vals = pw.evaluate(t[sel] - self.phase_times[p])
            for i, v in zip(sel, vals, strict=True):
                out[i] = v.reshape(-1, 3)
        return ph, out

    def sample(self, biped: Biped, dt: float = SAMPLE_DT) -> dict[str, np.ndarray]:
        """Sample on a uniform grid of step at most ``dt`` [s] including both ends.

        Returns the datasets of the HDF5 ``samples`` group (see docs/format.md), plus
        ``contact_wrench_left``/``contact_wrench_right`` (N x 6 world wrench about the origin).
        """
        n = int(np.ceil(self.duration / dt - 1e-9)) + 1
        t = np.linspace(0.0, self.duration, n)
        return sample_at(self, biped, t)


def rooted_base_state(
    biped: Biped, stance: Side, qj: np.ndarray, vj: np.ndarray, aj: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pinocchio (q, v, a) of the model rooted at the ``stance`` sole (its frame fixed at the world
    origin, flat).

    Numeric counterpart of :meth:`wpsynth.model.dynamics.SymbolicBiped.stance_rooted`; one sample of
    :func:`rooted_base_states`.
    """
    q, v, a = rooted_base_states(biped, stance, qj, vj, aj)
    return q[0], v[0], a[0]


def rooted_base_states(
    biped: Biped, stance: Side, Qj: np.ndarray, Vj: np.ndarray, Aj: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pinocchio states of the model rooted at the ``stance`` sole (its frame fixed at the world
    origin, flat).

    Parameters
    ----------
    biped
        The robot.
    stance
        The stance sole, fixed at the world origin.
    Qj, Vj, Aj
        Joint positions, velocities and accelerations (N x n, or one sample of n).

    Returns
    -------
    tuple of numpy.ndarray
        ``q`` (N x nq), ``v`` (N x nv), ``a`` (N x nv): the base placement is the inverse of the
        sole's placement relative to the base, the base velocity and acceleration cancel the
        sole's relative ones (pinocchio numerics).
    """
    m, d = biped.model, biped.data
    fid = biped.sole_frame_ids[stance]
    Qj, Vj, Aj = (np.atleast_2d(np.asarray(x, float)) for x in (Qj, Vj, Aj))
    N = Qj.shape[0]
    q0 = np.zeros((N, m.nq))
    q0[:, 6] = 1.0  # base at the origin: the configuration relative to the base
    q0[:, 7:] = Qj
    q = q0.copy()
    v = np.zeros((N, m.nv))
    v[:, 6:] = Vj
    a = np.zeros((N, m.nv))
    a[:, 6:] = Aj
    for i in range(N):
        # the base velocity and acceleration are still zero here: relative motion of the sole
        pin.forwardKinematics(m, d, q0[i], v[i])
        bMs = pin.updateFramePlacement(m, d, fid).copy()
        v[i, :6] = -bMs.act(pin.getFrameVelocity(m, d, fid, pin.LOCAL)).vector
        pin.forwardKinematics(m, d, q0[i], v[i], a[i])
        a[i, :6] = -bMs.act(pin.getFrameAcceleration(m, d, fid, pin.LOCAL)).vector
        oMb = bMs.inverse()
        q[i, :3] = oMb.translation
        q[i, 3:7] = pin.Quaternion(oMb.rotation).coeffs()
    return q, v, a


def continuous_quaternions(quat: np.ndarray) -> np.ndarray:
    """Unit quaternions (N x 4) with signs flipped so that each is in the hemisphere of the one
    before (``q`` and ``-q`` are the same rotation; pinocchio's conversion from a rotation matrix
    picks either, e.g. when a walk's heading passes 180 deg), so that interpolating neighbours
    takes the short way.
    """
    quat = np.array(quat, float)
    if len(quat) < 2:
        return quat
    flip = np.sum(quat[1:] * quat[:-1], axis=-1) < 0
    sign = np.cumprod(np.where(flip, -1.0, 1.0))
    quat[1:] *= sign[:, None]
    return quat


def quaternion_matrices(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices (N x 3 x 3) of unit quaternions (N x 4, x y z w).

    Eigen's ``toRotationMatrix`` term by term, so that the matrices equal pinocchio's bit for bit.
    """
    x, y, z, w = np.asarray(quat, float).T
    tx, ty, tz = 2.0 * x, 2.0 * y, 2.0 * z
    twx, twy, twz = tx * w, ty * w, tz * w
    txx, txy, txz = tx * x, ty * x, tz * x
    tyy, tyz, tzz = ty * y, tz * y, tz * z
    rows = [
        [1.0 - (tyy + tzz), txy - twz, txz + twy],
        [txy + twz, 1.0 - (txx + tzz), tyz - twx],
        [txz - twy, tyz + twx, 1.0 - (txx + tyy)],
    ]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def mechanical_energy(t: np.ndarray, tau: np.ndarray, qd: np.ndarray) -> float:
    """``int sum_i |tau_i qd_i| dt`` [J] by the trapezoidal rule (report eq. 4.5), torques and
    velocities N x n at the times ``t``.
    """
    return float(np.trapezoid(np.abs(np.asarray(tau) * np.asarray(qd)).sum(axis=1), t))


def positive_work(t: np.ndarray, tau: np.ndarray, qd: np.ndarray) -> float:
    """``int sum_i max(tau_i qd_i, 0) dt`` [J] by the trapezoidal rule."""
    power = np.asarray(tau) * np.asarray(qd)
    return float(np.trapezoid(np.maximum(power, 0.0).sum(axis=1), t))


def pyramid_edges(mu: float, pitch: float = 0.0) -> np.ndarray:
    """Edges (3 x 4, unit normal component) of the friction pyramid inscribed in the cone about
    the normal of a sole pitched by ``pitch`` [rad] (its x axis ``(cos p, 0, sin p)``, normal
    ``(-sin p, 0, cos p)``: the other sole on another plane; 0: the vertical).
    """
    m = mu / np.sqrt(2.0)
    E = np.array([[m, -m, m, -m], [m, m, -m, -m], [1.0, 1.0, 1.0, 1.0]])
    return E if pitch == 0.0 else pitch_rotation(pitch) @ E


def phase_flags(start: str, end: str, airborne: list[bool]) -> list[str | None]:
    """Per phase the flag the other sole stands at: the start flag before the first airborne
    phase, the end flag after it, None in the air (the one choice of the other sole's pose,
    height and plane per phase).
    """
    out, flown = [], False
    for air in airborne:
        flown = flown or air
        out.append(None if air else (end if flown else start))
    return out


def other_pitches(start: str, end: str, stance: Side, airborne: list[bool]) -> tuple[float, ...]:
    """Per phase the pitch [rad] of the other sole's plane relative to the stance sole
    (:func:`~.flags.relative_transform` of its :func:`phase_flags`; 0 on one plane and in the
    air).
    """
    return tuple(
        0.0 if f is None else relative_transform(parse_flag(f), stance)[2]
        for f in phase_flags(start, end, airborne)
    )


def edge_wrenches(points: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """6 x 4k matrix: world wrench (about the origin) of a unit weight on each pyramid edge."""
    P = np.repeat(np.asarray(points, float).reshape(-1, 3), edges.shape[1], axis=0)
    G = np.tile(edges.T, (len(P) // edges.shape[1], 1))
    M = np.column_stack(
        [
            P[:, 1] * G[:, 2] - P[:, 2] * G[:, 1],
            P[:, 2] * G[:, 0] - P[:, 0] * G[:, 2],
            P[:, 0] * G[:, 1] - P[:, 1] * G[:, 0],
        ]
    )
    return np.hstack([G, M]).T


def split_ground_wrench(
    W: np.ndarray,
    stance_points: np.ndarray,
    other_points: np.ndarray,
    f_other: np.ndarray,
    mu: float,
    weight: float,
    torques: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    other_edges: np.ndarray | None = None,
) -> np.ndarray:
    """Wrenches of the other foot in double support, as close as possible to ``f_other``.

    The NLP fixes the split of the ground wrench ``W`` between the feet at its samples (the
    polynomial other-foot corner forces ``f_other``); between samples the stance foot's share
    ``W - W_other`` could leave the stance sole. Here the split is the non-negative combination
    of friction-pyramid edges at both feet's contact corners that reproduces ``W`` and keeps the
    other foot's corner forces nearest to ``f_other`` (NNLS); where the NLP's split is feasible
    (at its samples) it is returned unchanged up to the NNLS tolerance.

    With ``torques``, the split also keeps the joint torques within their bound: where the split
    above needs more, it is replaced by the split nearest to ``f_other`` (L1, a linear program)
    that reproduces ``W`` inside both feet's pyramids with every torque within the bound, or,
    where none exists, by the split of the least overloaded joint. The split in double support
    is the controller's choice (the NLP fixes it only at its samples, and its cost hardly weighs
    it: a foot's share that costs no power is arbitrary), so between samples the split a torque-
    limited controller would make is the physical one. Measured on Romeo's moving transition
    from 0.23 to 0.29 m (23 Dec 2026): the nearest split needed 1.020 x the right knee's limit
    between two pre-swing samples, where a split within 0.71 x every limit existed.

    Parameters
    ----------
    W
        Ground wrenches the motion needs (N x 6, world, about the origin).
    stance_points, other_points
        Contact corners of the stance foot (4 x 3) and of the other foot (k x 3), fixed over the
        N samples.
    f_other
        The NLP's corner forces of the other foot (N x k x 3) [N].
    mu
        Friction coefficient.
    weight
        The robot's weight m g [N].
    torques
        ``(tau0, B, bound)``: the joint torques with the whole of ``W`` on the stance foot
        (N x n), their change per unit of the other foot's wrench (N x n x 6: the torques are
        ``tau0 + B @ W_other``) and the bound on their magnitudes (n) [N m].
    other_edges
        The other foot's pyramid edges (3 x 4; default the vertical pyramid's: a sole on
        another plane has its own, :func:`pyramid_edges` with its pitch).

    Returns
    -------
    numpy.ndarray
        The other foot's wrenches (N x 6, world, about the origin).
    """
    from scipy.optimize import nnls

    E = pyramid_edges(mu)
    Eo = E if other_edges is None else np.asarray(other_edges, float)
    # edge weights in units of the robot's weight: A @ lam = W / weight, G @ lam = f / weight
    A_stance = edge_wrenches(stance_points, E)
    A_other = edge_wrenches(other_points, Eo)
    f_other = np.asarray(f_other, float)
    W_poly = wrench_of_points(other_points, f_other)
    scale = np.array([1, 1, 1, 10, 10, 10.0])  # moments [N m] vs forces [N]: ~0.1 m lever
    k, n_stance = len(other_points), 4 * len(stance_points)
    G_other = np.kron(np.eye(k), Eo)  # 3k x 4k: edge weights -> corner forces
    s = 1e4  # weight of the wrench equality
    M = np.block(
        [
            [s * scale[:, None] * A_stance, s * scale[:, None] * A_other],
            [np.zeros((3 * k, n_stance)), G_other],
            [1e-3 * np.eye(n_stance), np.zeros((n_stance, 4 * k))],
        ]
    )
    # the NLP's own split, exactly, wherever the stance foot can carry the remainder
    A_feasible = np.broadcast_to(scale[:, None] * A_stance, (len(W), *A_stance.shape))
    r = nnls_residuals(A_feasible, scale * (W - W_poly) / weight)
    out = W_poly.copy()
    for i in np.flatnonzero(~(r < 1e-9)):
        rhs = np.concatenate(
            [s * scale * W[i] / weight, f_other[i].ravel() / weight, np.zeros(n_stance)]
        )
        lam, _ = nnls(M, rhs, maxiter=2000)
        out[i] = A_other @ lam[n_stance:] * weight
    if torques is None:
        return out
    tau0, B, bound = torques
    over = np.abs(tau0 + np.einsum("inj,ij->in", B, out)) > bound * (1.0 + 1e-6)
    for i in np.flatnonzero(over.any(axis=1)):
        lam = _torque_limited_split(
            scale * W[i] / weight, scale[:, None] * A_stance, scale[:, None] * A_other,
            np.kron(np.eye(k), Eo), f_other[i].ravel() / weight,
            (tau0[i], B[i] @ A_other * weight, bound),
        )  # fmt: skip
        if lam is not None:
            out[i] = A_other @ lam * weight
    return out


def _torque_limited_split(
    w: np.ndarray,
    A_stance: np.ndarray,
    A_other: np.ndarray,
    G_other: np.ndarray,
    f: np.ndarray,
    torque: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> np.ndarray | None:
    """The other foot's edge weights of one double-support instant (:func:`split_ground_wrench`):
    ``A_stance @ ls + A_other @ lo = w``, ``ls, lo >= 0``, ``|tau0 + T @ lo| <= bound`` and
    ``|G_other @ lo - f|_1`` least (HiGHS); where the torques cannot be held within the bound,
    the split of the smallest largest ``|tau| / bound``. None where no split reproduces ``w``
    at all (a motion whose ground wrench leaves both feet's pyramids: the nearest split of
    :func:`split_ground_wrench` stays, and the verifier reports the wrench).
    """
    from scipy.optimize import linprog

    tau0, T, bound = torque
    ns, no, nf, n = A_stance.shape[1], A_other.shape[1], len(f), len(tau0)
    Tn, t0 = T / bound[:, None], tau0 / bound  # torques in units of their bound
    Z = np.zeros
    # variables [ls, lo, e (|G lo - f| <= e), r (|tau| / bound <= r)]
    A_eq = np.hstack([A_stance, A_other, Z((6, nf + 1))])
    A_ub = np.vstack(
        [
            np.hstack([Z((nf, ns)), G_other, -np.eye(nf), Z((nf, 1))]),
            np.hstack([Z((nf, ns)), -G_other, -np.eye(nf), Z((nf, 1))]),
            np.hstack([Z((n, ns)), Tn, Z((n, nf)), -np.ones((n, 1))]),
            np.hstack([Z((n, ns)), -Tn, Z((n, nf)), -np.ones((n, 1))]),
        ]
    )
    b_ub = np.concatenate([f, -f, -t0, t0])
    # first the least overload, then the nearest split that keeps it (at most the bound)
    c = np.zeros(ns + no + nf + 1)
    c[-1] = 1.0
    bounds = [(0.0, None)] * (ns + no + nf) + [(0.0, None)]
    least = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=w, bounds=bounds, method="highs")
    if not least.success:
        return None
    r = max(1.0, float(least.x[-1]) * (1.0 + 1e-9))
    c = np.concatenate([Z(ns + no), np.ones(nf), [0.0]])
    bounds[-1] = (0.0, r)
    near = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=w, bounds=bounds, method="highs")
    x = near.x if near.success else least.x
    return x[ns : ns + no]


def wrench_of_points(points: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """Wrench (force, moment about the origin) of forces (... x k x 3) at points (k x 3)."""
    P, f = np.asarray(points, float), np.asarray(forces, float)
    mom = np.stack(
        [
            P[..., 1] * f[..., 2] - P[..., 2] * f[..., 1],
            P[..., 2] * f[..., 0] - P[..., 0] * f[..., 2],
            P[..., 0] * f[..., 1] - P[..., 1] * f[..., 0],
        ],
        axis=-1,
    ).sum(axis=-2)
    return np.concatenate([f.sum(axis=-2), mom], axis=-1)


def sample_at(prim: Primitive, biped: Biped, t: np.ndarray) -> dict[str, np.ndarray]:
    """Primitive state, torques, ZMP, CoM and contact wrenches at times ``t`` (pinocchio; on a
    slope under the gravity that leans in the stance sole frame, :meth:`Primitive.gravity`).
    """
    with leaning_gravity(biped.model, prim.gravity(biped)):
        return _sample_at(prim, biped, t)


def _sample_at(prim: Primitive, biped: Biped, t: np.ndarray) -> dict[str, np.ndarray]:
    m, d = biped.model, biped.data
    Q = prim.joints.evaluate(t, 0)
    V = prim.joints.evaluate(t, 1)
    A = prim.joints.evaluate(t, 2)
    ph, f_other = prim.other_force_at(t)
    N, n = Q.shape
    q, v, a = rooted_base_states(biped, prim.stance, Q, V, A)
    sides = (prim.stance, prim.other)
    jids = [m.frames[biped.sole_frame_ids[s]].parentJoint for s in sides]
    W = np.zeros((N, 6))  # ground wrench needed (world, origin)
    com = np.zeros((N, 3))
    oMj: list[list[pin.SE3]] = [[], []]  # sole joint placements, for the contact wrenches
    oMi, position = d.oMi, pin.KinematicLevel.POSITION
    for i in range(N):
        # data.oMi at the rooted configuration (pin.rnea does not update it)
        pin.forwardKinematics(m, d, q[i])
        com[i] = pin.centerOfMass(m, d, position, False)
        W[i] = oMi[1].act(pin.Force(pin.rnea(m, d, q[i], v[i], a[i])[:6])).vector
        for k, j in enumerate(jids):
            oMj[k].append(oMi[j].copy())
    weight = biped.mass * biped.gravity
    stance_points = np.column_stack([biped.foot.vertices(prim.stance), np.zeros(4)])
    fext = pin.StdVec_Force()
    fext.extend(pin.Force.Zero() for _ in range(m.njoints))

    def torques(i: int, W_stance: np.ndarray, W_other: np.ndarray) -> np.ndarray:
        for k, w in enumerate((W_stance, W_other)):
            fext[jids[k]] = oMj[k][i].actInv(pin.Force(w))
        return pin.rnea(m, d, q[i], v[i], a[i], fext)[6:]

    bound = TORQUE_FRACTION * biped.limits.effort
    W_other = np.zeros((N, 6))
    groups = []  # (rows, other corners, their forces) of each double-support phase
    for p in np.unique(ph):
        pts = prim.contacts[p].other_points
        sel = np.flatnonzero(ph == p)
        if len(pts):
            F = np.stack([f_other[i] for i in sel])
            E_other = pyramid_edges(biped.friction, prim.other_pitch(int(p)))
            W_other[sel] = split_ground_wrench(
                W[sel], stance_points, pts, F, biped.friction, weight, other_edges=E_other
            )
            groups.append((sel, pts, F, E_other))
    tau = np.stack([torques(i, W[i] - W_other[i], W_other[i]) for i in range(N)])
    # where the nearest split needs more torque than the bound, the torque-limited one: the
    # torques are affine in the other foot's wrench (rnea is linear in fext)
    for sel, pts, F, E_other in groups:
        over = np.flatnonzero((np.abs(tau[sel]) > bound * (1.0 + 1e-6)).any(axis=1))
        if not over.size:
            continue
        rows = sel[over]
        tau0 = np.stack([torques(i, W[i], np.zeros(6)) for i in rows])
        B = np.stack(
            [
                np.column_stack([torques(i, W[i] - e, e) for e in np.eye(6)]) - t0[:, None]
                for i, t0 in zip(rows, tau0, strict=True)
            ]
        )
        W_other[rows] = split_ground_wrench(
            W[rows], stance_points, pts, F[over], biped.friction, weight, (tau0, B, bound),
            other_edges=E_other,
        )  # fmt: skip
        tau[rows] = np.stack([torques(i, W[i] - W_other[i], W_other[i]) for i in rows])
    W_stance = W - W_other
    R = quaternion_matrices(q[:, 3:7])
    vl, wl = v[:, :3], v[:, 3:6]
    al, wdl = a[:, :3], a[:, 3:6]
    zmp = np.column_stack([-W[:, 4] / W[:, 2], W[:, 3] / W[:, 2]])
    return {
        "base_position": np.ascontiguousarray(q[:, :3]),
        "base_quaternion": np.ascontiguousarray(q[:, 3:7]),
        "base_linear_velocity": apply_rotations(R, vl),
        "base_angular_velocity": apply_rotations(R, wl),
        "base_linear_acceleration": apply_rotations(R, al + np.cross(wl, vl)),
        "base_angular_acceleration": apply_rotations(R, wdl),
        "joint_torque": tau,
        "zmp": zmp,
        "com": com,
        f"contact_wrench_{prim.stance.value}": W_stance,
        f"contact_wrench_{prim.other.value}": W_other,
        "t": t,
        "joint_position": Q,
        "joint_velocity": V,
        "joint_acceleration": A,
    }


def apply_rotations(R: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Rows ``R[i] @ x[i]`` of matrices (N x 3 x 3) and vectors (N x 3).

    ``np.matmul`` on stacks, not ``einsum``: it forms the products as ``R[i] @ x[i]`` does, so
    batched and per-sample results agree bit for bit.
    """
    return np.matmul(R, x[:, :, None])[:, :, 0]


# ---------------------------------------------------------------------------------------------
# a primitive as flat numpy arrays (the caches' .npz files)
# ---------------------------------------------------------------------------------------------
def primitive_arrays(prim: Primitive, prefix: str = "") -> dict[str, np.ndarray]:
    """``prim`` as named arrays (keys start with ``prefix``), for ``np.savez``: what
    :func:`primitive_from_arrays` needs to rebuild it exactly (the verification report is not
    kept: a cached primitive is verified again before it is stored).
    """
    out: dict[str, Any] = {
        "stance": prim.stance.value,
        "n_phases": len(prim.joints.coefficients),
        "phase_names": np.array(prim.phase_names),
        "phase_times": np.asarray(prim.phase_times, float),
        "start_flag": prim.start_flag,
        "end_flag": prim.end_flag,
        "mirrored_from": prim.mirrored_from or "",
        "stats": json.dumps(
            {k: v for k, v in prim.stats.items() if isinstance(v, (int, float, str, bool))}
        ),
    }
    for k, (C, F, c) in enumerate(
        zip(prim.joints.coefficients, prim.other_forces, prim.contacts, strict=True)
    ):
        out[f"joints{k}"] = np.asarray(C, float)
        if F is not None:
            out[f"forces{k}"] = np.asarray(F, float)
        out[f"vertices{k}"] = np.asarray(c.other_vertices, np.int64)
        out[f"points{k}"] = np.asarray(c.other_points, float).reshape(-1, 3)
    if prim.terrain is not None:
        out.update(prim.terrain.to_arrays())
    return {prefix + k: np.asarray(v) for k, v in out.items()}


def primitive_from_arrays(
    z: Any, name: str, kind: PrimitiveKind, spec_text: str, spec_hash: str, prefix: str = ""
) -> Primitive:
    """The primitive of :func:`primitive_arrays` (``z``: a mapping, e.g. an open ``.npz``),
    named ``name``, of ``kind`` and solved from that specification (what a cache's key already
    says is not stored). Raises ``KeyError`` / ``ValueError`` for arrays that are not one.
    """

    def get(key: str) -> Any:
        return z[prefix + key]

    keys = set(z.keys())
    P = int(get("n_phases"))
    names = [str(n) for n in get("phase_names")]
    return Primitive(
        name=name,
        kind=kind,
        stance=Side(str(get("stance"))),
        joints=PiecewiseBezier(
            get("phase_times").copy(), tuple(get(f"joints{k}").copy() for k in range(P))
        ),
        other_forces=[
            get(f"forces{k}").copy() if prefix + f"forces{k}" in keys else None for k in range(P)
        ],
        contacts=[
            PhaseContact(
                names[k],
                tuple(int(v) for v in get(f"vertices{k}")),
                get(f"points{k}").reshape(-1, 3).copy(),
            )
            for k in range(P)
        ],
        start_flag=str(get("start_flag")),
        end_flag=str(get("end_flag")),
        spec_text=spec_text,
        spec_hash=spec_hash,
        stats=json.loads(str(get("stats"))),
        mirrored_from=str(get("mirrored_from")) or None,
        terrain=SwingProfile.from_arrays(
            {k[len(prefix) :]: z[k] for k in keys if k.startswith(prefix + "terrain_")}
        ),
    )
