"""Symbolic whole-body dynamics: CasADi RNEA written over a pinocchio model's own data.

The PyPI ``pin`` wheel has no ``pinocchio.casadi``. We measured two candidates (the issue's
numbers: adam-robotics ~10 500 SX instructions for M a + h, a compact RNEA ~2 500) and chose the
compact recursive Newton-Euler algorithm below: it reads the pinocchio model's joint placements,
spatial inertias and joint axes, so it is exact against ``pin.rnea`` (see tests) and needs no
second URDF parser, and it gives full inverse dynamics with contact wrenches.

Conventions are pinocchio's: spatial motion ``[linear; angular]`` and force ``[force; moment]``
in the local frame of each joint; the floating base velocity ``v_base`` is expressed in the base
frame; gravity enters as the acceleration of the universe (``a_0 = -g``).

Besides the generic functions of ``(q, v, a)`` (``q`` with a unit quaternion, as in pinocchio),
:class:`SymbolicBiped` offers *stance-rooted* kinematics: with the stance sole fixed at a known
world placement, the floating base pose, velocity and acceleration are functions of the joint
trajectory alone (the stance sole is then exactly fixed, and the base wrench of the RNEA is the
ground reaction). This is what the step NLP uses.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import pinocchio as pin

from ..errors import RobotModelError
from .robot import Biped, Side

Sym = ca.SX


# ---------------------------------------------------------------------------------------------
# spatial algebra on CasADi expressions (R: 3x3, p: 3, motion/force: 6 = [lin; ang])
# ---------------------------------------------------------------------------------------------
def _cross(a, b):
    return ca.vertcat(
        a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]
    )


def _axis_rotation(axis: np.ndarray, angle) -> Sym:
    """Rotation matrix about a unit ``axis`` by ``angle`` (Rodrigues)."""
    c, s = ca.cos(angle), ca.sin(angle)
    x, y, z = (float(a) for a in axis)
    C = 1 - c
    return ca.vertcat(
        ca.horzcat(c + x * x * C, x * y * C - z * s, x * z * C + y * s),
        ca.horzcat(y * x * C + z * s, c + y * y * C, y * z * C - x * s),
        ca.horzcat(z * x * C - y * s, z * y * C + x * s, c + z * z * C),
    )


@dataclass
class _SE3:
    R: object
    p: object

    def __mul__(self, other: _SE3) -> _SE3:
        return _SE3(ca.mtimes(self.R, other.R), self.p + ca.mtimes(self.R, other.p))

    def inverse(self) -> _SE3:
        Rt = self.R.T
        return _SE3(Rt, -ca.mtimes(Rt, self.p))

    def act_point(self, x):
        return self.p + ca.mtimes(self.R, x)

    def act_inv_motion(self, m):
        """Motion expressed in the parent frame -> expressed in this (child) frame."""
        v, w = m[:3], m[3:]
        Rt = self.R.T
        return ca.vertcat(ca.mtimes(Rt, v - _cross(self.p, w)), ca.mtimes(Rt, w))

    def act_motion(self, m):
        """Motion in this (child) frame -> parent frame."""
        v, w = m[:3], m[3:]
        wp = ca.mtimes(self.R, w)
        return ca.vertcat(ca.mtimes(self.R, v) + _cross(self.p, wp), wp)

    def act_force(self, f):
        """Force in this (child) frame -> parent frame."""
        fl, n = f[:3], f[3:]
        fp = ca.mtimes(self.R, fl)
        return ca.vertcat(fp, ca.mtimes(self.R, n) + _cross(self.p, fp))

    def act_inv_force(self, f):
        """Force in the parent frame -> this (child) frame."""
        fl, n = f[:3], f[3:]
        Rt = self.R.T
        return ca.vertcat(ca.mtimes(Rt, fl), ca.mtimes(Rt, n - _cross(self.p, fl)))


def _const_se3(M: pin.SE3) -> _SE3:
    return _SE3(ca.DM(M.rotation), ca.DM(M.translation))


def _motion_cross(m1, m2):
    v1, w1, v2, w2 = m1[:3], m1[3:], m2[:3], m2[3:]
    return ca.vertcat(_cross(w1, v2) + _cross(v1, w2), _cross(w1, w2))


def _force_cross(m, f):
    v, w, fl, n = m[:3], m[3:], f[:3], f[3:]
    return ca.vertcat(_cross(w, fl), _cross(w, n) + _cross(v, fl))


def _inertia_times(mass: float, c: np.ndarray, Ic: np.ndarray, m):
    """Spatial inertia (mass, CoM lever c, rotational inertia about the CoM) times motion m."""
    v, w = m[:3], m[3:]
    cd = ca.DM(c)
    lin = mass * (v - _cross(cd, w))
    ang = ca.mtimes(ca.DM(Ic), w) + _cross(cd, lin)
    return ca.vertcat(lin, ang)


def quaternion_to_rotation(quat) -> Sym:
    """Rotation matrix of a unit quaternion ``[x, y, z, w]`` (pinocchio's coefficient order)."""
    x, y, z, w = quat[0], quat[1], quat[2], quat[3]
    return ca.vertcat(
        ca.horzcat(1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)),
        ca.horzcat(2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)),
        ca.horzcat(2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)),
    )


@dataclass
class _Pass:
    """Result of a forward pass: world placements, local velocities and accelerations."""

    oMi: list
    v: list
    a: list


class SymbolicBiped:
    """CasADi functions of a :class:`~wpsynth.model.robot.Biped`'s floating-base model.

    Every ``*_fun`` builder returns a named ``ca.Function`` with named inputs and outputs.
    """

    def __init__(self, biped: Biped) -> None:
        self.biped = biped
        model = biped.model
        self.model = model
        self.nq, self.nv, self.n = model.nq, model.nv, biped.n_joints
        self._axes: list[np.ndarray | None] = [None, None]
        for jid in range(2, model.njoints):
            jm = model.joints[jid]
            short = jm.shortname()
            if short in ("JointModelRX", "JointModelRY", "JointModelRZ"):
                axis = np.eye(3)["XYZ".index(short[-1])]
            elif short == "JointModelRevoluteUnaligned":
                axis = np.asarray(jm.extract().axis).copy()
            else:
                raise RobotModelError(f"joint {model.names[jid]!r}: unsupported type {short}")
            self._axes.append(axis)
        self.gravity = np.asarray(model.gravity.linear).copy()
        if not model.jointPlacements[1].isIdentity():
            raise RobotModelError("the free-flyer root joint must have an identity placement")

    # -- core passes ----------------------------------------------------------------------------
    def _forward(
        self, R_base, p_base, v_base, a_base, qj, vj, aj, with_gravity: bool, gravity=None
    ) -> _Pass:
        model = self.model
        nj = model.njoints
        oMi: list = [None] * nj
        v: list = [None] * nj
        a: list = [None] * nj
        M1 = _const_se3(model.jointPlacements[1]) * _SE3(R_base, p_base)
        oMi[1] = M1
        v[1] = v_base
        if not with_gravity:
            a0 = ca.DM.zeros(6)
        elif gravity is None:
            a0 = ca.DM(np.concatenate([-self.gravity, np.zeros(3)]))
        else:  # a gravity vector of the world frame (an expression: a slope's, in its sole frame)
            a0 = ca.vertcat(-gravity, ca.DM.zeros(3))
        a[1] = M1.act_inv_motion(a0) + a_base
        for jid in range(2, nj):
            k = jid - 2
            parent = model.parents[jid]
            axis = self._axes[jid]
            liMi = _const_se3(model.jointPlacements[jid]) * _SE3(
                _axis_rotation(axis, qj[k]), ca.DM.zeros(3)
            )
            oMi[jid] = oMi[parent] * liMi
            S = ca.DM(np.concatenate([np.zeros(3), axis]))
            vJ = S * vj[k]
            v[jid] = liMi.act_inv_motion(v[parent]) + vJ
            a[jid] = liMi.act_inv_motion(a[parent]) + S * aj[k] + _motion_cross(v[jid], vJ)
        return _Pass(oMi, v, a)

    def _local_placements(self, qj) -> list:
        """Parent-to-child placements liMi as functions of the joint positions."""
        out: list = [None, None]
        for jid in range(2, self.model.njoints):
            out.append(
                _const_se3(self.model.jointPlacements[jid])
                * _SE3(_axis_rotation(self._axes[jid], qj[jid - 2]), ca.DM.zeros(3))
            )
        return out

    def _backward(self, fw: _Pass, qj, external: dict[int, object]):
        """RNEA backward pass. ``external``: joint id -> world wrench (about the world origin)."""
        model = self.model
        nj = model.njoints
        liMi = self._local_placements(qj)
        f: list = [None] * nj
        for jid in range(1, nj):
            Y = model.inertias[jid]
            Iv = _inertia_times(Y.mass, Y.lever, Y.inertia, fw.v[jid])
            f[jid] = _inertia_times(Y.mass, Y.lever, Y.inertia, fw.a[jid]) + _force_cross(
                fw.v[jid], Iv
            )
            if jid in external:
                f[jid] = f[jid] - fw.oMi[jid].act_inv_force(external[jid])
        tau = [None] * nj
        for jid in range(nj - 1, 1, -1):
            axis = self._axes[jid]
            tau[jid] = ca.dot(ca.DM(axis), f[jid][3:])
            parent = model.parents[jid]
            f[parent] = f[parent] + liMi[jid].act_force(f[jid])
        return f[1], ca.vertcat(*tau[2:])

    def _frame(self, fw: _Pass, frame_id: int):
        fr = self.model.frames[frame_id]
        jMf = _const_se3(fr.placement)
        return fr.parentJoint, jMf, fw.oMi[fr.parentJoint] * jMf

    # -- generic functions of (q, v, a) -------------------------------------------------------
    def _split(self, q, v, a=None):
        R = quaternion_to_rotation(q[3:7])
        out = [R, q[:3], v[:6], q[7:], v[6:]]
        if a is not None:
            out += [a[:6], a[6:]]
        return out

    def _syms(self):
        return Sym.sym("q", self.nq), Sym.sym("v", self.nv), Sym.sym("a", self.nv)

    def frame_placement_fun(self, frame: str) -> ca.Function:
        """World position and rotation of ``frame``: ``(q) -> (position, rotation)``."""
        q, v, a = self._syms()
        R, p, vb, qj, vj = self._split(q, v)
        fw = self._forward(R, p, vb, Sym.zeros(6), qj, vj, Sym.zeros(self.n), False)
        _, _, oMf = self._frame(fw, self.model.getFrameId(frame))
        return ca.Function(
            f"placement_{frame}", [q], [oMf.p, oMf.R], ["q"], ["position", "rotation"]
        )

    def point_kinematics_fun(self, frame: str, point: np.ndarray, name: str) -> ca.Function:
        """World position, velocity and acceleration of a point fixed in ``frame``.

        ``(q, v, a) -> (position, velocity, acceleration)``; classical (not spatial) derivatives.
        """
        q, v, a = self._syms()
        R, p, vb, qj, vj, ab, aj = self._split(q, v, a)
        fw = self._forward(R, p, vb, ab, qj, vj, aj, False)
        jid, jMf, oMf = self._frame(fw, self.model.getFrameId(frame))
        pos, vel, acc = self._point_kin(fw, jid, jMf, ca.DM(point))
        return ca.Function(
            name,
            [q, v, a],
            [pos, vel, acc],
            ["q", "v", "a"],
            ["position", "velocity", "acceleration"],
        )

    @staticmethod
    def _point_kin(fw: _Pass, jid: int, jMf: _SE3, point):
        oMj = fw.oMi[jid]
        r = jMf.act_point(point)  # point in the joint frame
        vj, aj = fw.v[jid], fw.a[jid]
        vp_local = vj[:3] + _cross(vj[3:], r)
        ap_local = aj[:3] + _cross(aj[3:], r) + _cross(vj[3:], vp_local)
        return oMj.act_point(r), ca.mtimes(oMj.R, vp_local), ca.mtimes(oMj.R, ap_local)

    def _com_momentum(self, fw: _Pass, fw_acc: _Pass | None):
        """CoM and momentum about the world origin (world frame); rate if ``fw_acc`` given."""
        model = self.model
        mtot = 0.0
        c = 0
        h = Sym.zeros(6)
        dh = Sym.zeros(6)
        for jid in range(1, model.njoints):
            Y = model.inertias[jid]
            oMi = fw.oMi[jid]
            mtot += Y.mass
            c = c + Y.mass * oMi.act_point(ca.DM(Y.lever))
            Iv = _inertia_times(Y.mass, Y.lever, Y.inertia, fw.v[jid])
            h = h + oMi.act_force(Iv)
            if fw_acc is not None:
                Ia = _inertia_times(Y.mass, Y.lever, Y.inertia, fw_acc.a[jid])
                dh = dh + oMi.act_force(Ia + _force_cross(fw.v[jid], Iv))
        return c / mtot, h, dh

    def centroidal_fun(self) -> ca.Function:
        """``(q, v, a) -> (com, P, H, dP, dH)``: CoM [m], linear momentum [kg m/s], angular
        momentum about the world origin [kg m^2/s] and their time derivatives, world frame.
        """
        q, v, a = self._syms()
        R, p, vb, qj, vj, ab, aj = self._split(q, v, a)
        fw = self._forward(R, p, vb, ab, qj, vj, aj, False)
        com, h, dh = self._com_momentum(fw, fw)
        return ca.Function(
            "centroidal",
            [q, v, a],
            [com, h[:3], h[3:], dh[:3], dh[3:]],
            ["q", "v", "a"],
            ["com", "P", "H", "dP", "dH"],
        )

    def inverse_dynamics_fun(self, contact_frames: list[str]) -> ca.Function:
        """Full inverse dynamics with contact wrenches.

        ``(q, v, a, w_1..w_k) -> (tau)`` where ``w_i`` is the wrench [force; moment about the world
        origin] (world frame) that the environment applies to the body carrying frame i, and
        ``tau`` (nv) is ``M a + h - sum J_i^T w_i``: its first 6 entries are the base residual
        (zero for a consistent motion), the rest the joint torques.
        """
        q, v, a = self._syms()
        R, p, vb, qj, vj, ab, aj = self._split(q, v, a)
        ws = [Sym.sym(f"w_{f}", 6) for f in contact_frames]
        fw = self._forward(R, p, vb, ab, qj, vj, aj, True)
        ext: dict[int, object] = {}
        for f, w in zip(contact_frames, ws, strict=True):
            jid = self.model.frames[self.model.getFrameId(f)].parentJoint
            ext[jid] = ext[jid] + w if jid in ext else w
        f1, tau = self._backward(fw, qj, ext)
        return ca.Function(
            "inverse_dynamics",
            [q, v, a, *ws],
            [ca.vertcat(f1, tau)],
            ["q", "v", "a", *[f"w_{f}" for f in contact_frames]],
            ["tau"],
        )

    def ground_wrench_fun(self) -> ca.Function:
        """``(q, v, a) -> (force, moment)``: total external wrench the motion needs (world frame,
        moment about the world origin) = rate of momentum minus the gravity wrench.
        """
        q, v, a = self._syms()
        R, p, vb, qj, vj, ab, aj = self._split(q, v, a)
        fw = self._forward(R, p, vb, ab, qj, vj, aj, True)
        f1, _ = self._backward(fw, qj, {})
        w = fw.oMi[1].act_force(f1)
        return ca.Function(
            "ground_wrench", [q, v, a], [w[:3], w[3:]], ["q", "v", "a"], ["force", "moment"]
        )

    # -- stance-rooted kinematics ---------------------------------------------------------------
    def stance_rooted(self, stance: Side, stance_R, stance_p, qj, vj, aj):
        """Base pose, base velocity and acceleration (base frame) with the stance sole fixed.

        The stance sole frame is held at the world placement ``(stance_R, stance_p)``; returns
        ``(R_base, p_base, v_base, a_base)``. Exact: the sole twist and spatial acceleration are
        affine in the base ones with the (invertible) adjoint of the base-to-sole placement.
        """
        fid = self.biped.sole_frame_ids[stance]
        zero6 = Sym.zeros(6)
        fw0 = self._forward(ca.DM.eye(3), ca.DM.zeros(3), zero6, zero6, qj, vj, aj, False)
        jid, jMf, bMs = self._frame(fw0, fid)  # base frame at identity: bMs = base->sole
        oMb = _SE3(stance_R, stance_p) * bMs.inverse()
        # sole twist with zero base twist, expressed in the sole frame
        v_s_rel = jMf.act_inv_motion(fw0.v[jid])
        v_base = -bMs.act_motion(v_s_rel)
        fw1 = self._forward(ca.DM.eye(3), ca.DM.zeros(3), v_base, zero6, qj, vj, aj, False)
        a_s_rel = jMf.act_inv_motion(fw1.a[jid])
        a_base = -bMs.act_motion(a_s_rel)
        return oMb.R, oMb.p, v_base, a_base

    def rooted_state(self, stance: Side, qj, vj, aj, gravity=None) -> RootedState:
        """Whole-body passes of the model rooted at the ``stance`` sole (its frame fixed at the
        world origin, flat). ``gravity``: the gravity vector in that frame [m/s^2] (an
        expression; default the model's, along -z): on a slope it leans along the sole
        (:func:`~wpsynth.model.terrain.slope_gravity`).
        """
        R, p, vb, ab = self.stance_rooted(stance, ca.DM.eye(3), ca.DM.zeros(3), qj, vj, aj)
        kin = self._forward(R, p, vb, ab, qj, vj, aj, False)
        dyn = self._forward(R, p, vb, ab, qj, vj, aj, True, gravity)
        return RootedState(R, p, vb, ab, kin, dyn)

    def frame_kinematics(self, st: RootedState, frame_id: int, point=None):
        """World position, velocity, acceleration of ``point`` (default origin) of a frame, and
        the frame's world rotation.
        """
        jid, jMf, oMf = self._frame(st.kin, frame_id)
        pt = ca.DM.zeros(3) if point is None else ca.DM(point)
        pos, vel, acc = self._point_kin(st.kin, jid, jMf, pt)
        return pos, vel, acc, oMf.R

    def com_and_momentum_rate(self, st: RootedState):
        """CoM and momentum / momentum rate about the world origin of a state rooted at the stance
        sole.
        """
        return self._com_momentum(st.kin, st.kin)

    def rooted_inverse_dynamics(self, st: RootedState, qj, wrenches: dict[Side, object]):
        """``(base residual (6), joint torques)`` of a state rooted at the stance sole under sole
        wrenches.

        ``wrenches[side]`` is the world wrench [force; moment about the world origin] the floor
        applies to that foot.
        """
        ext: dict[int, object] = {}
        for side, w in wrenches.items():
            fid = self.biped.sole_frame_ids[side]
            jid = self.model.frames[fid].parentJoint
            ext[jid] = ext[jid] + w if jid in ext else w
        return self._backward(st.dyn, qj, ext)

    def total_wrench(self, st: RootedState, qj):
        """World ground wrench (force, moment about the origin) the motion requires."""
        f1, _ = self._backward(st.dyn, qj, {})
        w = st.dyn.oMi[1].act_force(f1)
        return w


@dataclass
class RootedState:
    """Symbolic whole-body state of the model rooted at the stance sole (fixed at the world origin).

    ``kin``: forward pass without gravity (true accelerations); ``dyn``: with gravity, ready
    for the RNEA backward pass; base quantities as in :meth:`SymbolicBiped.stance_rooted`.
    """

    R_base: object
    p_base: object
    v_base: object
    a_base: object
    kin: _Pass
    dyn: _Pass


def rotation_to_rpy(R: np.ndarray) -> np.ndarray:
    """Roll-pitch-yaw (ZYX) of a rotation matrix (numeric)."""
    return np.asarray(pin.rpy.matrixToRpy(np.asarray(R)))
