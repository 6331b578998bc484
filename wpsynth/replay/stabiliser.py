"""Opt-in foot-placement re-anchoring for the physics replay (``wpsynth simulate --stabilise``).

Why. The open-loop PD + feed-forward replay has no notion of where the robot is in the world:
a foot lands where the joints put it relative to the (slightly wrong) body, and every later
step is built on that foot. Foot placement is therefore a neutral (integrating) mode of the
replayed walk, and on Talos' 4 m walk a lateral sway of the body about the stance ankle
(ankle/hip roll, locked to the gait period, the base leaning outward over the stance foot by
up to 7 mm at mid stance) tilts and lifts the swing foot, which then lands up to 90 ms late,
tilted and forward; the landing errors accumulate to ~15 mm (open loop at 0.5 ms: sole lift
5.8 mm, slip 2.7 mm, CoP 11.9 mm outside, final base error 16.5 mm; re-anchored: 1.3 mm,
0.3 mm, 10.1 mm inside, 0.3 mm). Doubling Kd (or Kp) also removes the sway, i.e. the mode is a
lightly damped one the PD gains alone do not hold down on a 90 kg robot.

What. The standard remedy of walking controllers (footstep re-targeting in the world / odometry
frame, e.g. Kajita et al., *Introduction to Humanoid Robotics*, 2014, ch. 4; Englsberger et al.,
2015, foot placement in the world frame) in joint-reference form. Each leg's reference
relative pose base -> sole (forward kinematics of ``q_ref``) is replaced by

* swing (stored foot unloaded): ``T_wb_sim^-1 * T_wf_ref``, the sole follows its *stored world*
  trajectory whatever the base does (lands where and when planned, flat);
* stance (stored foot loaded): ``T_wb_ref^-1 * T_wf_sim``, the base is carried to its stored
  world pose from where the sole actually is (re-anchored at touch-down);

blended in the tangent space with the foot's *stored share of the load*
``w = fz_foot / (fz_left + fz_right)`` (stored normal forces; 1 in single support, 0 in swing,
moving with the ZMP in double support). The change of relative pose (6-D, sole frame) is mapped
to the leg's joints with the leg Jacobian at ``q_ref`` (damped least squares). No gain: the
correction is kinematic and the joint PD gains stay the replay's own. The default replay does
not use it.

Why the load share and not the loaded/unloaded switch. The stance target assumes that the floor
holds the sole where it is. A sole the floor does not hold (in the air, bouncing, or touching
with a load too small for friction to resist the leg) has ``T_wf_sim = T_wb_sim * FK(q)``: the
stance target then follows the leg's own motion, the PD stiffness of that leg cancels and the
base error is integrated into the sole pose at about ``Kp/Kd = 25 /s`` times the base error. A
binary weight (stance as soon as the stored fz exceeds ``1e-3 m g``, ramped over 30 ms) makes
that the rule on TULip's static walk: after each heel strike the stored foot carries 0.1-2 % of
the weight for ~0.3 s while the ZMP waits, the simulated sole bounced (measured fz 0 for
~250 ms at 0.5 ms steps) and drifted by up to 8 mm and 16 mrad of yaw before it settled; the
next footprint inherited the drift, the base error it caused drove the next landing, and the
footprint error grew by ~1.3x per step (left-foot yaw 0.9, 1.5, 2.9, ... 20 mrad) until the
robot fell at 56.4 s. With the load share an unloaded or lightly loaded sole keeps (1 - w) of
its full stiffness towards its stored world pose (in the fixed point of the free-sole loop the
sole error is ``w / (1 - w)`` times the base error instead of unbounded), and a foot anchors
the body in proportion to the load it actually carries. The weight changes as fast as the
stored load and no faster (largest change of a share between 5 ms samples: 0.11 on TULip's
static walk, 0.19 on its moving walk, 0.54 in Talos' ~50 ms double support), so no separate
blend time is needed.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pinocchio as pin

from ..model.robot import Biped
from ..motion.primitive import continuous_quaternions
from .criteria import FEET, StoredContacts, cubic_hermite

_DAMPING = 1e-6  # damped least squares [1] (the legs are far from singular when walking)


class FootAnchoring:
    """Joint-reference offsets that re-anchor the legs to the world, see the module docstring.

    Parameters
    ----------
    biped: The robot.
    samples: Checked samples (``check_samples``).
    contacts: :func:`~.criteria.infer_contacts` of the samples.
    t_sim: Simulation times [s] (from 0).
    q_ref: (K, n) joint references at ``t_sim``.
    """

    def __init__(
        self,
        biped: Biped,
        samples: Mapping[str, np.ndarray],
        contacts: StoredContacts,
        t_sim: np.ndarray,
        q_ref: np.ndarray,
    ) -> None:
        self.biped = biped
        self.model = biped.model
        self.data = biped.model.createData()
        ts = samples["t"] - samples["t"][0]
        self.q_ref = q_ref
        self.base_p = cubic_hermite(
            ts, samples["base_position"], samples["base_linear_velocity"], t_sim
        )
        Q = continuous_quaternions(samples["base_quaternion"])  # interpolated the short way
        Q /= np.linalg.norm(Q, axis=1)[:, None]
        self.base_q = np.column_stack([np.interp(t_sim, ts, Q[:, i]) for i in range(4)])
        self.base_q /= np.linalg.norm(self.base_q, axis=1)[:, None]
        # stance weight per foot: its stored share of the load (module docstring)
        self.stance = np.column_stack([np.interp(t_sim, ts, w) for w in load_share(contacts).T])
        # each leg's columns in joint arrays; the model's velocity columns are 6 further on
        self.leg_joints = [np.array(biped.leg_joint_columns[f]) for f in FEET]

    def offset(self, k: int, base_sim: pin.SE3, soles_sim: tuple[pin.SE3, pin.SE3]) -> np.ndarray:
        """Joint-reference offset [rad] at step ``k`` given the simulated base and sole poses."""
        m, d = self.model, self.data
        q = self.biped.configuration(self.q_ref[k], self.base_p[k], self.base_q[k])
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        base_ref = d.oMi[1]
        dq = np.zeros(self.biped.n_joints)
        for j, s in enumerate(FEET):
            fid = self.biped.sole_frame_ids[s]
            sole_ref = d.oMf[fid]
            rel_ref = base_ref.actInv(sole_ref)
            w = self.stance[k, j]
            # swing target and stance target of the relative pose, blended in the tangent space
            swing = base_sim.actInv(sole_ref)
            stance = base_ref.actInv(soles_sim[j])
            e = (1.0 - w) * pin.log6(rel_ref.actInv(swing)).vector + w * pin.log6(
                rel_ref.actInv(stance)
            ).vector
            J = pin.getFrameJacobian(m, d, fid, pin.ReferenceFrame.LOCAL)[:, 6 + self.leg_joints[j]]
            # J maps leg joint velocities to the sole twist relative to the (fixed) base, in
            # the sole frame, which is the tangent of ``rel`` at ``rel_ref``
            A = J.T @ J + _DAMPING * np.eye(J.shape[1])
            dq[self.leg_joints[j]] = np.linalg.solve(A, J.T @ e)
        return dq


def load_share(contacts: StoredContacts) -> np.ndarray:
    """(N, 2) stored share of the normal load per foot, ``fz_j / (fz_left + fz_right)``.

    Feet that are not loaded (stored fz at most ``load_fraction`` of the weight, see
    :func:`~.criteria.infer_contacts`) count as 0; both are 0 when neither foot is loaded.
    """
    fz = np.where(contacts.loaded, np.clip(contacts.normal_force, 0.0, None), 0.0)
    total = fz.sum(axis=1, keepdims=True)
    return np.divide(fz, total, out=np.zeros_like(fz), where=total > 0)
