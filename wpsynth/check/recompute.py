"""The dense recomputation: every quantity the checks judge, rebuilt with pinocchio from a
samples dict alone (independently of the NLP graph).

The pinocchio state ``(q, v, a)`` is rebuilt from the base pose, the world-frame base
velocities/accelerations (``v_lin = R^T v_world``, ``w = R^T w_world``,
``a_lin = R^T a_world - w x v_lin``, ``wd = R^T wd_world``) and the joints. The ground wrench the
motion needs is the rnea base wrench mapped to the world (about the origin) with the placements
of a fresh forward kinematics (``pin.rnea`` does not update ``data.oMi``). Torques come from rnea
with the contact wrenches as external forces (``fext[j] = oMi[j].actInv(wrench)`` on each sole's
parent joint).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..model.robot import Biped, Side
from ..motion.primitive import Primitive, apply_rotations, quaternion_matrices

__all__ = ["REQUIRED_KEYS", "PrimitiveRecomputation", "Recomputation", "cross"]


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


def cross(p: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Cross product along the last axis (np.cross is slow on small arrays)."""
    x = p[..., 1] * f[..., 2] - p[..., 2] * f[..., 1]
    y = p[..., 2] * f[..., 0] - p[..., 0] * f[..., 2]
    z = p[..., 0] * f[..., 1] - p[..., 1] * f[..., 0]
    return np.stack([x, y, z], axis=-1)


class Recomputation:
    """Quantities recomputed with pinocchio from one samples dict (N points), in whatever world
    frame the samples are expressed (a primitive's stance sole frame, or a walk's world).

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
        al = apply_rotations(Rt, Aw) - cross(wl, vl)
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
        self.sole_position, self.sole_rotation = p_sole, R_sole
        if moving_sole is not None:
            rs = r[moving_sole]
            w_, al_ = motion[:, None, 3:6], motion[:, None, 9:12]
            pv = motion[:, None, :3] + cross(w_, rs)
            pa = motion[:, None, 6:9] + cross(al_, rs) + cross(w_, cross(w_, rs))
            self.corner_speed = np.linalg.norm(pv, axis=2).max(axis=1)
            self.corner_accel = np.linalg.norm(pa, axis=2).max(axis=1)
        self.W_residual = self.W - self.wrench[Side.LEFT] - self.wrench[Side.RIGHT]
        Fz = self.W[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            self.zmp = np.column_stack([-self.W[:, 4] / Fz, self.W[:, 3] / Fz])


class PrimitiveRecomputation(Recomputation):
    """:class:`Recomputation` of a primitive's samples (stance sole at the origin) with the stance
    sole's corner motion, plus each sample's phase.
    """

    def __init__(self, prim: Primitive, biped: Biped, S: dict[str, np.ndarray]) -> None:
        super().__init__(biped, S, moving_sole=prim.stance)
        self.phase = prim.joints.phase_of(self.t)
