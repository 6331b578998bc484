"""The task space of the report's inverse-differential-kinematics baseline (:mod:`.ik`, report
§4.3 and Appendix B): the reference trajectories of the swing tip and the ZMP, the rooted
kinematics with its Jacobians, the resolved acceleration and the support-polygon barrier.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from ..check.standard import STANDARD
from ..model.robot import Biped, Side
from ..model.trajectory import QuinticSegment
from ..model.zmp import zmp_pinocchio
from ..motion.primitive import Primitive, rooted_base_state

LWA = pin.LOCAL_WORLD_ALIGNED
BARRIER_EDGE = 0.05  # G1 is continued linearly from this fraction of the width off its edges
VIRTUAL_HALF_WIDTH = (0.02, 0.02)  # [m] virtual support polygon of the ZMP shift (x, y)
DIVERGED_SPEED = 1e3  # [rad/s] the integration is stopped (diverged) beyond this joint speed
FD_STEP = 1e-6  # central differences of the ZMP in q [rad], qd [rad/s], qdd [rad/s^2]


@dataclass(frozen=True)
class ApexQuintic:
    """Tip position: a quintic in x and y, and in z two rest-to-rest quintics through an apex at
    mid-phase (the spec's clearance where the report's single quintic stays below it).
    """

    planar: QuinticSegment
    rise: QuinticSegment
    fall: QuinticSegment

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at ``t``."""
        p, v, a = (x.copy() for x in self.planar(t))
        z = self.rise(t) if t < self.rise.t1 else self.fall(t)
        p[2], v[2], a[2] = z[0][0], z[1][0], z[2][0]
        return p, v, a


# -- task reference -------------------------------------------------------------------------------
@dataclass(frozen=True)
class TipPhase:
    """Reference of the tip (toe of the swing foot, or the front sole) during one phase.

    Attributes
    ----------
    rpy: Quintic of the tip frame's roll, pitch, yaw [rad] (``R = Rz(y) Ry(p) Rx(r)``).
    position: Quintic of the tip position in the world [m]; or None and then
    pivot: a fixed world point [m] about which the tip frame rotates rigidly, with
    offset: the tip position relative to the pivot in the tip frame [m].
    """

    rpy: QuinticSegment
    position: QuinticSegment | ApexQuintic | None = None
    pivot: np.ndarray | None = None
    offset: np.ndarray | None = None


@dataclass(frozen=True)
class TaskReference:
    """Piecewise reference of the tip pose, x_ref of report eq. (5.1)."""

    phase_times: np.ndarray
    phases: tuple[TipPhase, ...]

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Tip position p [m], rotation R, velocity (v, w) and classical acceleration (a, wd)
        in the world at time ``t`` [s].
        """
        k = int(
            np.clip(np.searchsorted(self.phase_times, t, side="right") - 1, 0, len(self.phases) - 1)
        )
        ph = self.phases[k]
        r, rd, rdd = ph.rpy(t)
        R = pin.rpy.rpyToMatrix(r)
        E = pin.rpy.computeRpyJacobian(r, pin.WORLD)
        Ed = pin.rpy.computeRpyJacobianTimeDerivative(r, rd, pin.WORLD)
        w = E @ rd
        wd = E @ rdd + Ed @ rd
        if ph.position is not None:
            p, v, a = ph.position(t)
        else:
            arm = R @ ph.offset
            p = ph.pivot + arm
            v = np.cross(w, arm)
            a = np.cross(wd, arm) + np.cross(w, np.cross(w, arm))
        return p, R, np.concatenate([v, w]), np.concatenate([a, wd])


# -- kinematics of the tree rooted at the stance sole ---------------------------------------------
@dataclass(frozen=True)
class TaskState:
    """The tip at one state of the tree rooted at the stance sole.

    Attributes
    ----------
    q, v: Pinocchio configuration and velocity (stance sole fixed at the world origin).
    position, rotation: World placement of the tip frame.
    jacobian: (6, n) map from joint velocities to the tip's (linear, angular) world velocity.
    drift: (6,) ``Jdot qd`` of report eq. (4.31): tip acceleration at zero joint acceleration.
    base_map: (6, n) base velocity per joint velocity (``v_base = base_map @ qd``).
    base_drift: (6,) base acceleration at zero joint acceleration.
    """

    q: np.ndarray
    v: np.ndarray
    position: np.ndarray
    rotation: np.ndarray
    jacobian: np.ndarray
    drift: np.ndarray
    base_map: np.ndarray
    base_drift: np.ndarray

    def full_acceleration(self, qdd: np.ndarray) -> np.ndarray:
        """Pinocchio acceleration (base + joints) for joint accelerations ``qdd``."""
        return np.concatenate([self.base_drift + self.base_map @ qdd, qdd])


class RootedKinematics:
    """Kinematics of a biped rooted at the stance sole (fixed, flat, at the world origin).

    The model is a copy of the biped's with one extra frame ``ik_tip`` on the other foot at
    ``tip_in_sole`` (sole-frame coordinates [m]): the end-effector of report §4.3.
    """

    def __init__(self, biped: Biped, stance: Side, tip_in_sole: np.ndarray) -> None:
        self.biped = biped
        self.stance = stance
        self.n = biped.n_joints
        self.model = pin.Model(biped.model)
        sole_id = biped.sole_frame_ids[stance.other]
        sole = self.model.frames[sole_id]
        placement = sole.placement * pin.SE3(np.eye(3), np.asarray(tip_in_sole, float))
        self.tip_id = self.model.addFrame(
            pin.Frame("ik_tip", sole.parentJoint, sole_id, placement, pin.FrameType.OP_FRAME),
            False,
        )
        self.stance_id = biped.sole_frame_ids[stance]
        self.data = self.model.createData()

    def configuration(self, qj: np.ndarray) -> np.ndarray:
        """Pinocchio configuration with the stance sole frame at the world origin."""
        m, d = self.model, self.data
        q = self.biped.configuration(qj)
        pin.framesForwardKinematics(m, d, q)
        oMb = d.oMf[self.stance_id].inverse()
        return self.biped.configuration(qj, oMb.translation, pin.Quaternion(oMb.rotation).coeffs())

    def evaluate(self, qj: np.ndarray, vj: np.ndarray) -> TaskState:
        """Tip placement, task Jacobian and ``Jdot qd`` at joint state (qj, vj)."""
        m, d = self.model, self.data
        q = self.configuration(qj)
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        Js = pin.getFrameJacobian(m, d, self.stance_id, LWA)
        Jt = pin.getFrameJacobian(m, d, self.tip_id, LWA)
        B = -np.linalg.solve(Js[:, :6], Js[:, 6:])
        v = np.concatenate([B @ vj, vj])
        pin.computeJointJacobiansTimeVariation(m, d, q, v)
        dJs = pin.getFrameJacobianTimeVariation(m, d, self.stance_id, LWA)
        dJt = pin.getFrameJacobianTimeVariation(m, d, self.tip_id, LWA)
        a_b = -np.linalg.solve(Js[:, :6], dJs @ v)
        oMt = d.oMf[self.tip_id]
        return TaskState(
            q=q,
            v=v,
            position=oMt.translation.copy(),
            rotation=oMt.rotation.copy(),
            jacobian=Jt[:, 6:] + Jt[:, :6] @ B,
            drift=dJt @ v + Jt[:, :6] @ a_b,
            base_map=B,
            base_drift=a_b,
        )

    def zmp(self, qj: np.ndarray, vj: np.ndarray, aj: np.ndarray) -> np.ndarray:
        """ZMP (x, y) [m] from pinocchio's centroidal momentum rate at the rooted state."""
        q, v, a = rooted_base_state(self.biped, self.stance, qj, vj, aj)
        return zmp_pinocchio(self.model, self.data, q, v, a)

    def zmp_jacobian(
        self, qj: np.ndarray, vj: np.ndarray, aj: np.ndarray, h: float = FD_STEP
    ) -> tuple[np.ndarray, np.ndarray]:
        """ZMP and its (2, 3n) derivative w.r.t. (q, qd, qdd) by central differences."""
        n = self.n
        x = np.concatenate([qj, vj, aj])
        D = np.zeros((2, 3 * n))
        for i in range(3 * n):
            xp, xm = x.copy(), x.copy()
            xp[i] += h
            xm[i] -= h
            zp = self.zmp(xp[:n], xp[n : 2 * n], xp[2 * n :])
            zm = self.zmp(xm[:n], xm[n : 2 * n], xm[2 * n :])
            D[:, i] = (zp - zm) / (2 * h)
        return self.zmp(qj, vj, aj), D


# -- the IK step (report eq. 4.39) ----------------------------------------------------------------
def ik_acceleration(
    jacobian: np.ndarray,
    drift: np.ndarray,
    task_acceleration: np.ndarray,
    qdd_alpha: np.ndarray | None = None,
) -> np.ndarray:
    """Joint accelerations of report eq. (4.32)/(4.39).

    ``qdd = J# (task_acceleration - Jdot qd) + (I - J# J) qdd_alpha`` with the right
    pseudo-inverse ``J#`` (eq. 4.21); ``task_acceleration`` is ``xdd_ref + K_d e_dot + K_p e``.
    """
    Jp = np.linalg.pinv(jacobian)
    qdd = Jp @ (task_acceleration - drift)
    if qdd_alpha is not None:
        qdd = qdd + qdd_alpha - Jp @ (jacobian @ qdd_alpha)
    return qdd


def _barrier(u: float, lo: float, hi: float) -> tuple[float, float]:
    """Report eq. (4.26) in one coordinate and its derivative, continued linearly near the
    edges (see the module docstring).
    """
    w = hi - lo
    eps = BARRIER_EDGE * w

    def f(x):
        g = (hi - x) * (x - lo)
        gp = hi + lo - 2 * x
        c = w * w / 4
        return c / g, -c * gp / g**2, c * (2 * gp**2 + 2 * g) / g**3

    if lo + eps <= u <= hi - eps:
        val, d1, _ = f(u)
        return val, d1
    x0 = lo + eps if u < lo + eps else hi - eps
    val, d1, _ = f(x0)
    return val + d1 * (u - x0), d1


def support_penalty(zmp: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[float, np.ndarray]:
    """G1 of report eq. (4.26) on the rectangle [lo, hi] (x, y) and its gradient in the ZMP."""
    vals = [_barrier(float(zmp[i]), float(lo[i]), float(hi[i])) for i in range(2)]
    return sum(v for v, _ in vals), np.array([d for _, d in vals])


# -- gains and result -----------------------------------------------------------------------------
@dataclass(frozen=True)
class IKGains:
    """Gains of report eq. (4.39) and App. B.

    Attributes
    ----------
    task: Natural frequency of the task-space error dynamics (eq. 4.35) [rad/s]:
        ``K_p = task^2 I``, ``K_d = 2 task I``.
    k1, k2, k3: Weights of G1 (ZMP), G2 (posture), G3 (joint speed) in G (eq. 5.4).
    kappa3: Gain on dG/dqdd (App. B's third gain).
    posture: Natural frequency w_p [rad/s] of the posture regulator that G2 and G3 make:
        App. B's first two gains are ``kappa1 = w_p^2 / 2``, ``kappa2 = w_p``.
    dt: Integration step [s].
    """

    task: float = 30.0
    k1: float = 1e-3
    k2: float = 1.0
    k3: float = 1.0
    kappa3: float = 200.0
    posture: float = 4.0
    dt: float = 1e-3


@dataclass
class IKResult:
    """Outcome of the baseline on one primitive.

    Attributes
    ----------
    primitive: The trajectory as a :class:`~wpsynth.motion.primitive.Primitive` (verify it).
    t: Step times [s] (N+1); q, qd: joint positions/velocities there; qdd: acceleration of the
        step ending there (qdd[0] = 0).
    zmp: ZMP [m] at each step time with the previous step's acceleration (App. B's).
    support: (N+1, 4) rectangle [x_lo, y_lo, x_hi, y_hi] of G1 [m].
    task_error: (N+1, 6) tip position [m] and orientation [rad] error.
    postures: Q0..Q3 (step) or Q0, Q1 (shift), joint vectors [rad].
    end_position_error: max |q(T) - Q_end| [rad]; end_velocity: max |qd(T)| [rad/s].
    compute_time: Wall time of the method [s] (Q0/Q3 solved beforehand, verification excluded).
    diverged_at: Time [s] where the integration blew up (joint speed > 1e3 rad/s), or None.
    extras: Settings used (gains, theta, ...).
    """

    primitive: Primitive
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    zmp: np.ndarray
    support: np.ndarray
    task_error: np.ndarray
    postures: dict[str, np.ndarray]
    end_position_error: float
    end_velocity: float
    compute_time: float
    diverged_at: float | None = None
    extras: dict[str, Any] = field(default_factory=dict)

    @property
    def reaches_end(self) -> bool:
        """Ends at its end posture, at rest, within the verifier's continuity tolerances."""
        return self.end_position_error <= STANDARD.continuity_q_max and (
            self.end_velocity <= STANDARD.continuity_v_max
        )


# -- postures -------------------------------------------------------------------------------------
