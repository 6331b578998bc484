"""The result of a synthesis: a walking primitive that can be sampled at any rate.

A primitive is stored in the frame of its *root* sole (the stance foot of a step): world origin at
that sole frame, x forward, z up, floor z = 0. Its joints are piecewise Bezier polynomials; the
floating base follows from the joints with the root sole fixed (pinocchio numerics here); in
phases with a second contact, the forces at that contact's sole corners are polynomials too, and
the root foot carries the remainder of the ground wrench that the motion requires.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from ..model.robot import Biped, Side
from ..model.trajectory import PiecewiseBezier

GRAVITY_AXIS = 2


@dataclass(frozen=True)
class PhaseContact:
    """Contacts of one phase besides the root sole (always flat on the floor).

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
    name, kind: Identification (kind: ``step``, ``zmp_shift``, ...).
    root: The sole fixed at the world origin during the whole primitive (stance foot).
    joints: Joint positions [rad] as piecewise Bezier polynomials (columns = joint order).
    other_forces: Per phase, Bezier coefficients ((d+1) x 3k) of the world forces [N] at the
        other foot's contact corners (None where it has none).
    contacts: Per phase contact description.
    start_flag, end_flag: Boundary posture classes (strings, see :mod:`wpsynth.motion.flags`).
    spec_text, spec_hash: The specification it was solved from.
    stats: Solver statistics (status, iterations, build_time, solve_time, objective...).
    verification: Report of the dense verifier (filled by :func:`wpsynth.check.verify.verify`).
    """

    name: str
    kind: str
    root: Side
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

    @property
    def phase_times(self) -> np.ndarray:
        """Phase boundary times [s]."""
        return self.joints.phase_times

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
        """The non-root foot."""
        return self.root.other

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

    def sample(self, biped: Biped, dt: float = 0.005) -> dict[str, np.ndarray]:
        """Sample on a uniform grid of step at most ``dt`` [s] including both ends.

        Returns the datasets of the HDF5 ``samples`` group (see the README), plus
        ``contact_wrench_left``/``contact_wrench_right`` (N x 6 world wrench about the origin).
        """
        n = int(np.ceil(self.duration / dt - 1e-9)) + 1
        t = np.linspace(0.0, self.duration, n)
        return sample_at(self, biped, t)


def rooted_base_state(
    biped: Biped, root: Side, qj: np.ndarray, vj: np.ndarray, aj: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pinocchio (q, v, a) with the ``root`` sole frame fixed at the world origin, flat.

    Numeric counterpart of :meth:`wpsynth.model.dynamics.SymbolicBiped.stance_rooted`.
    """
    m, d = biped.model, biped.data
    fid = biped.sole_frame_ids[root]
    q = biped.configuration(qj)
    pin.framesForwardKinematics(m, d, q)
    bMs = d.oMf[fid].copy()
    oMb = bMs.inverse()
    v = np.concatenate([np.zeros(6), vj])
    pin.forwardKinematics(m, d, q, v)
    v_s_rel = pin.getFrameVelocity(m, d, fid, pin.LOCAL).vector
    v_b = -bMs.act(pin.Motion(v_s_rel)).vector
    v = np.concatenate([v_b, vj])
    a = np.concatenate([np.zeros(6), aj])
    pin.forwardKinematics(m, d, q, v, a)
    a_s_rel = pin.getFrameAcceleration(m, d, fid, pin.LOCAL).vector
    a_b = -bMs.act(pin.Motion(a_s_rel)).vector
    quat = pin.Quaternion(oMb.rotation).coeffs()
    qf = biped.configuration(qj, oMb.translation, quat)
    return qf, v, np.concatenate([a_b, aj])


def pyramid_edges(mu: float) -> np.ndarray:
    """Edges (3 x 4, unit vertical component) of the friction pyramid inscribed in the cone."""
    m = mu / np.sqrt(2.0)
    return np.array([[m, -m, m, -m], [m, m, -m, -m], [1.0, 1.0, 1.0, 1.0]])


def _edge_wrenches(points: np.ndarray, edges: np.ndarray) -> np.ndarray:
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
    root_points: np.ndarray,
    other_points: np.ndarray,
    f_other: np.ndarray,
    mu: float,
    weight: float,
) -> np.ndarray:
    """Wrench of the other foot in double support, as close as possible to ``f_other``.

    The NLP fixes the split of the ground wrench ``W`` between the feet at its samples (the
    polynomial other-foot corner forces ``f_other``); between samples the root foot's share
    ``W - W_other`` could leave the root sole. Here the split is the non-negative combination
    of friction-pyramid edges at both feet's contact corners that reproduces ``W`` and keeps the
    other foot's corner forces nearest to ``f_other`` (NNLS); where the NLP's split is feasible
    (at its samples) it is returned unchanged up to the NNLS tolerance.
    """
    from scipy.optimize import nnls

    E = pyramid_edges(mu)
    # edge weights in units of the robot's weight: A @ lam = W / weight, G @ lam = f / weight
    A_root = _edge_wrenches(root_points, E)
    A_other = _edge_wrenches(other_points, E)
    W_poly = _wrench_of_points(other_points, f_other)
    scale = np.array([1, 1, 1, 10, 10, 10.0])  # moments [N m] vs forces [N]: ~0.1 m lever
    # the NLP's own split, exactly, wherever the root foot can carry the remainder
    _, r = nnls(scale[:, None] * A_root, scale * (W - W_poly) / weight, maxiter=2000)
    if r < 1e-9:
        return W_poly
    k = len(other_points)
    G_other = np.kron(np.eye(k), E)  # 3k x 4k: edge weights -> corner forces
    s = 1e4  # weight of the wrench equality
    M = np.block(
        [
            [s * scale[:, None] * A_root, s * scale[:, None] * A_other],
            [np.zeros((3 * k, 4 * len(root_points))), G_other],
            [1e-3 * np.eye(4 * len(root_points)), np.zeros((4 * len(root_points), 4 * k))],
        ]
    )
    rhs = np.concatenate(
        [s * scale * W / weight, f_other.ravel() / weight, np.zeros(4 * len(root_points))]
    )
    lam, _ = nnls(M, rhs, maxiter=2000)
    return A_other @ lam[4 * len(root_points) :] * weight


def _wrench_of_points(points: np.ndarray, forces: np.ndarray) -> np.ndarray:
    P, f = np.asarray(points, float), np.asarray(forces, float)
    mom = np.column_stack(
        [
            P[:, 1] * f[:, 2] - P[:, 2] * f[:, 1],
            P[:, 2] * f[:, 0] - P[:, 0] * f[:, 2],
            P[:, 0] * f[:, 1] - P[:, 1] * f[:, 0],
        ]
    ).sum(axis=0)
    return np.concatenate([f.sum(axis=0), mom])


def sample_at(prim: Primitive, biped: Biped, t: np.ndarray) -> dict[str, np.ndarray]:
    """Primitive state, torques, ZMP, CoM and contact wrenches at times ``t`` (pinocchio)."""
    m, d = biped.model, biped.data
    Q = prim.joints.evaluate(t, 0)
    V = prim.joints.evaluate(t, 1)
    A = prim.joints.evaluate(t, 2)
    ph, f_other = prim.other_force_at(t)
    N, n = Q.shape
    out = {
        k: np.zeros((N, s))
        for k, s in [
            ("base_position", 3),
            ("base_quaternion", 4),
            ("base_linear_velocity", 3),
            ("base_angular_velocity", 3),
            ("base_linear_acceleration", 3),
            ("base_angular_acceleration", 3),
            ("joint_torque", n),
            ("zmp", 2),
            ("com", 3),
            ("contact_wrench_left", 6),
            ("contact_wrench_right", 6),
        ]
    }
    weight = biped.mass * biped.gravity
    root_points = np.column_stack([biped.foot.vertices(prim.root), np.zeros(4)])
    for i in range(N):
        q, v, a = rooted_base_state(biped, prim.root, Q[i], V[i], A[i])
        pin.forwardKinematics(m, d, q, v, a)  # data.oMi at the rooted configuration
        tau0 = pin.rnea(m, d, q, v, a)
        W = d.oMi[1].act(pin.Force(tau0[:6])).vector  # ground wrench needed (world, origin)
        pts = prim.contacts[ph[i]].other_points
        if len(pts):
            W_other = split_ground_wrench(W, root_points, pts, f_other[i], biped.friction, weight)
        else:
            W_other = np.zeros(6)
        W_root = W - W_other
        fext = [pin.Force.Zero() for _ in range(m.njoints)]
        for side, w in ((prim.root, W_root), (prim.other, W_other)):
            jid = m.frames[biped.sole_frame_ids[side]].parentJoint
            fext[jid] = fext[jid] + d.oMi[jid].actInv(pin.Force(w))
        tau = pin.rnea(m, d, q, v, a, fext)
        R = pin.Quaternion(q[3:7]).toRotationMatrix()
        vl, wl = v[:3], v[3:6]
        al, wdl = a[:3], a[3:6]
        out["base_position"][i] = q[:3]
        out["base_quaternion"][i] = q[3:7]
        out["base_linear_velocity"][i] = R @ vl
        out["base_angular_velocity"][i] = R @ wl
        out["base_linear_acceleration"][i] = R @ (al + np.cross(wl, vl))
        out["base_angular_acceleration"][i] = R @ wdl
        out["joint_torque"][i] = tau[6:]
        out["zmp"][i] = [-W[4] / W[2], W[3] / W[2]]
        out["com"][i] = pin.centerOfMass(m, d, q)
        out[f"contact_wrench_{prim.root.value}"][i] = W_root
        out[f"contact_wrench_{prim.other.value}"][i] = W_other
    out["t"] = t
    out["joint_position"] = Q
    out["joint_velocity"] = V
    out["joint_acceleration"] = A
    return out
