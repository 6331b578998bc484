r"""The report's inverse-differential-kinematics trajectory generator as a baseline.

Report §4.3.4 eq. (4.39), §5.2 and Appendix B: at every integration step

.. math::

    \ddot q = J^\# (\ddot x_{ref} - \dot J \dot q + K_d \dot e + K_p e)
              + (I - J^\# J) \ddot q_\alpha, \qquad
    \ddot q_\alpha = -(\kappa_1 \partial G/\partial q + \kappa_2 \partial G/\partial \dot q
                        + \kappa_3 \partial G/\partial \ddot q)^T,

with :math:`G = k_1 G_1 + k_2 G_2 + k_3 G_3` (report eq. 5.4): :math:`G_1` the ZMP-in-support
penalty (eq. 4.26), :math:`G_2 = (Q - q)^T (Q - q)` towards the end posture of the current phase
(eq. 4.27), :math:`G_3 = \dot q^T \dot q` (eq. 5.3); then Euler integration. The base of the
kinematic chain is the stance sole, the tip the *toe* of the swing foot (report §5.2.2),
6-D task; for the ZMP shift in double support (report §5.4) the tip is the front sole, held
still, and :math:`G_1` uses a "virtual" support polygon that moves along the ideal ZMP path.

The result is a :class:`wpsynth.motion.primitive.Primitive` (one quadratic Bezier segment per
integration step: the exact trajectory of the integrator, see below), so the *same* dense
verifier (:func:`wpsynth.check.verify.verify`) and the same metrics apply to it as to wpsynth's own
primitives. Numerics are pinocchio's: frame Jacobians (``LOCAL_WORLD_ALIGNED``) and their time
variation (``getFrameJacobianTimeVariation``), the ZMP from the centroidal momentum rate
(:func:`wpsynth.model.zmp.zmp_pinocchio`), the base state of the tree rooted at the stance sole from
:func:`wpsynth.motion.primitive.rooted_base_state` (the verifier's own).

Where the report is vague or inconsistent, and what is done here:

* **Boundary postures.** Q0 and Q3 are wpsynth's cached static postures for the spec's flags
  (``PrimitiveSynthesizer.boundary``), so both methods start and end at the identical joint vector.
  The report's intermediate postures Q1 (toe edge of the swing foot on the floor where it stood,
  end of pre-swing) and Q2 (heel edge where it lands, end of swing) are "statically stable" but
  their foot angles are not given (Fig. 5.2 only pictures them). Here: the swing sole pitched by
  the same angle ``theta`` at both (heel up at Q1, toe up at Q2), yaw and roll 0, FCoM at the
  stance-sole centre, closest to the nominal posture (as wpsynth's postures), solved with
  pinocchio by Newton steps on the constraints with a null-space step to the nominal. ``theta``
  is the one angle for which the report's quintic reaches the spec's clearance: rest-to-rest
  quintics put the flat foot at mid-swing with its toe at half the Q2 toe height, so
  ``sin(theta) = 2 clearance / foot length`` (0.384 rad for 0.03 m and a 0.16 m foot); every
  sole corner is then exactly at the clearance at mid-swing and above the floor throughout.
  A variant (``toe_off`` below that angle) keeps the quintic in x, y and the angles and lifts
  the toe through a rest apex at the clearance at mid-swing (two quintics in z).
* **Reference (report eq. 5.1, Fig. 5.3-5.4).** Quintic interpolation between the postures,
  rest to rest at t0..t3 (zero velocity and acceleration at each posture: they are static). The
  report interpolates the toe position even in post-swing, where the *heel* is on the floor
  (Fig. 5.3: "the heel positions are derived"): that moves the heel by mm. In the rolling phases
  the quintic is applied to the angle and the toe follows the rigid rotation about the contact
  edge (pre-swing: the toe itself, which is the report's reference; post-swing: the heel
  centre). Orientation is tracked with the rotation-vector error ``log3(R_ref R^T)`` and the
  angular velocity (report App. B subtracts roll-pitch-yaw angles but compares their rates with
  ``J qd``, an angular velocity; the two agree only for small angles).
* **J-dot.** App. B differentiates J by a backward difference; here pinocchio's exact
  ``getFrameJacobianTimeVariation``, with the stance-sole constraint (base velocity and
  acceleration from ``J_stance v = 0`` and ``J_stance a + Jdot_stance v = 0``) folded into J and
  Jdot q.
* **Penalty gradient.** App. B writes ``qdd_alpha = -(k_a1 dG/dq + k_a2 dG/dqd + k_a3 dG/dqdd)``
  with ``dG/dq`` the element-wise ratio of the changes of G and q between the last two steps,
  which is undefined for a joint that did not move. Here the true partial derivatives, at the
  state and acceleration of the previous step as in App. B (``ZMP(q(k-1), qd(k-1), qdd(k-1))``):
  analytic for G2 and G3, the ZMP's by central finite differences of pinocchio's centroidal ZMP.
  App. B's G2 and G3 are sums of absolute values, eqs. (4.27) and (5.3) are the squares used
  here (differentiable). G2's target Q is the end posture of the current phase (report: "to
  reach the final postures of each phase"). G1 is eq. (4.26) as written (App. B divides the
  squared widths by 4 as well; it is 1 at the centre of the polygon), on the stance sole's
  rectangle during the whole step (report: "the ZMP is constrained to be always within this
  stance foot"), and on the virtual rectangle of §5.4 for the ZMP shift. Eq. (4.26) turns
  negative outside the polygon (its gradient then points outwards); it is continued linearly
  (its slope there) from 5 % of the width off either edge on, a relaxed barrier that keeps
  pushing inwards with a bounded gradient.
* **ZMP shift (report §5.4).** Ideal ZMP path: quintic from the FCoM of the start posture to
  that of the end posture; the virtual support polygon: that point +-2 cm in x and y ("chosen
  close to this path"). The tip (front sole) reference is its constant pose (eq. 5.5). With
  the ZMP outside that narrow window most of the time, G1's (bounded) gradient acts like a
  bang-bang push: the ZMP ends 0.28 m from the path's end point (the report's failure, Fig.
  5.15). Without G1 (``k_1 = 0``: a plain posture regulator in the null space) the ZMP leaves the
  feet only at t = 0, where the regulator's acceleration jumps from 0 to ``w_p^2 (Q1 - Q0)``.
* **Gains** (report: "tuning parameters", none given). Task: ``K_p = w^2 I, K_d = 2 w I``,
  ``w = 30 rad/s`` (tip tracking error stays below 0.03 mm and 2e-4 rad). Null space:
  ``k_2 = k_3 = 1``, ``kappa_1 = w_p^2 / 2``, ``kappa_2 = w_p``: G2 and G3 then make a
  critically damped regulator of natural frequency ``w_p`` to the phase's end posture.
  ``w_p = 4 rad/s``, ``k_1 = 1e-3``, ``kappa_3 = 200`` (:class:`IKGains`) are the best minimum
  ZMP margin of a small hand sweep on the step (``k_1`` in {0, 1e-3, 1e-2, 3e-2, 0.1},
  ``kappa_3 k_1`` in {0.05 .. 2}, ``w_p`` in {1, 2, 4, 8, 12} rad/s); the ZMP shift uses the
  same. Every setting left the ZMP some 0.4 m outside the stance sole (smaller toe-off angles
  with the apex variant: 0.17-0.25 m); ``k_1 >= 0.03``, or
  ``kappa_3 k_1`` beyond ~0.5, or ``w_p >= 8`` with ``k_1 = 0.01`` make the integration
  diverge: the gradient is taken at the previous step's acceleration, so the ZMP terms are a
  fixed-gain iteration on a barrier, stable only for small gains, and a stiffer posture
  regulator jumps the acceleration by ``w_p^2 (Q_next - Q)`` wherever G2's target changes.
* **Integration.** Euler on the velocity (report eq. 4.12 applied to ``qd``), the trapezoidal
  rule on the position, i.e. the exact integration of an acceleration held constant over each
  step (the report's ``q(k) = q(k-1) + dt qd(k)`` differs by ``dt^2 qdd / 2``). The joint
  trajectory is then exactly a C1 piecewise quadratic, stored as one Bezier segment per step
  (each segment a "phase" of the primitive carrying its phase's contacts; the verifier's
  per-phase ``swing_clearance`` report then means the lift-off instant, so
  :mod:`wpsynth.compare` measures mid-swing itself); the reference and the Jacobians are
  evaluated at the step's start. dt = 1 ms.
* **Contact forces** are not part of the report's kinematic method. The primitive carries zero
  other-foot forces in the rolling phases of a step (the ZMP is meant to stay in the stance
  sole) and, in the ZMP shift, the vertical share of the ideal ZMP path (the front foot carries
  ``s(t) m g``); the verifier's ``split_ground_wrench`` keeps the split nearest to them that the
  ground wrench admits.
* **Success** = the dense verifier passes *and* the primitive ends at its end posture at rest
  within the verifier's joint-continuity tolerances (1e-6 rad, 1e-4 rad/s): otherwise it cannot
  be concatenated with the next primitive (report §5.4: "the required end-posture is not
  reached"). The end errors are reported either way.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import SynthesisFailed
from ..model.robot import HEEL_VERTICES, TOE_VERTICES, Biped, Side
from ..model.trajectory import QuinticSegment
from ..motion.primitive import PhaseContact, Primitive, PrimitiveKind
from ..synthesis.layouts import assemble_primitive, primitive_flags
from ..synthesis.postures import POSTURE_LIMIT_MARGIN, PostureSolver, sole_centre
from ..synthesis.spec import PrimitiveSpec
from .ik_tasks import (  # noqa: F401 (the task space, from here too)
    BARRIER_EDGE,
    DIVERGED_SPEED,
    FD_STEP,
    LWA,
    VIRTUAL_HALF_WIDTH,
    ApexQuintic,
    IKGains,
    IKResult,
    RootedKinematics,
    TaskReference,
    TaskState,
    TipPhase,
    ik_acceleration,
    support_penalty,
)


def solve_posture(
    kin: RootedKinematics,
    tip_position: np.ndarray,
    tip_rotation: np.ndarray,
    fcom: np.ndarray,
    q_start: np.ndarray,
    q_nominal: np.ndarray,
    tol: float = 1e-11,
    max_iter: int = 200,
) -> np.ndarray:
    """Static posture with the tip at (tip_position, tip_rotation) and the FCoM at ``fcom``,
    locally closest to ``q_nominal`` (Newton steps plus a null-space step to the nominal).
    """
    m, d = kin.model, kin.data
    qj = np.array(q_start, float)
    n = kin.n
    lo = kin.biped.limits.lower + POSTURE_LIMIT_MARGIN
    hi = kin.biped.limits.upper - POSTURE_LIMIT_MARGIN
    err = np.inf
    for _ in range(max_iter):
        st = kin.evaluate(qj, np.zeros(n))
        com = pin.centerOfMass(m, d, st.q)
        Jc = pin.jacobianCenterOfMass(m, d, st.q)[:2]
        Jc = Jc[:, 6:] + Jc[:, :6] @ st.base_map
        c = np.concatenate(
            [
                tip_position - st.position,
                pin.log3(tip_rotation @ st.rotation.T),
                fcom - com[:2],
            ]
        )
        A = np.vstack([st.jacobian, Jc])
        Ap = np.linalg.pinv(A)
        null = (q_nominal - qj) - Ap @ (A @ (q_nominal - qj))
        err = float(np.abs(c).max())
        if err < tol and np.abs(null).max() < 1e-8:
            break
        qj = qj + Ap @ c + 0.5 * null
    if err > 1e-9:
        raise SynthesisFailed("IK baseline posture", "no convergence", why=f"residual {err:.2e}")
    if np.any(qj < lo) or np.any(qj > hi):
        j = int(np.argmax(np.maximum(lo - qj, qj - hi)))
        raise SynthesisFailed(
            "IK baseline posture",
            "joint limits",
            why=f"{kin.biped.joint_names[j]} = {qj[j]:.3f} rad outside [{lo[j]:.3f}, {hi[j]:.3f}]",
        )
    return qj


def _sole_corners(kin: RootedKinematics, qj: np.ndarray, side: Side) -> np.ndarray:
    """World corners (4 x 3) of ``side``'s sole at the static rooted posture ``qj``."""
    m, d = kin.model, kin.data
    pin.framesForwardKinematics(m, d, kin.configuration(qj))
    oMs = d.oMf[kin.biped.sole_frame_ids[side]]
    return np.array([oMs.act(np.array([v[0], v[1], 0.0])) for v in kin.biped.foot.vertices(side)])


def _rpy(R: np.ndarray) -> np.ndarray:
    return pin.rpy.matrixToRpy(R)


# -- integration ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Phase:
    name: str
    duration: float
    target: np.ndarray  # G2's posture
    support: Any  # t -> (lo, hi)
    contact: PhaseContact
    share: Any = None  # t -> vertical share of the other foot (None: no force)


def _integrate(
    kin: RootedKinematics,
    ref: TaskReference,
    phases: list[_Phase],
    q0: np.ndarray,
    gains: IKGains,
    until: float | None = None,
) -> dict[str, np.ndarray]:
    n = kin.n
    kp, kd = gains.task**2, 2.0 * gains.task
    times, phase_of = [0.0], []
    for ip, ph in enumerate(phases):
        steps = max(1, int(round(ph.duration / gains.dt)))
        t0 = times[-1]
        times += list(t0 + ph.duration * np.arange(1, steps + 1) / steps)
        phase_of += [ip] * steps
    t = np.array(times)
    if until is not None:
        keep = int(np.searchsorted(t, until - 1e-12)) + 1
        t, phase_of = t[:keep], phase_of[: keep - 1]
    N = t.size - 1
    q = np.zeros((N + 1, n))
    qd = np.zeros((N + 1, n))
    qdd = np.zeros((N + 1, n))
    zmp = np.zeros((N + 1, 2))
    support = np.zeros((N + 1, 4))
    err = np.zeros((N + 1, 6))
    q[0] = q0
    diverged = None
    for k in range(1, N + 1):
        ph = phases[phase_of[k - 1]]
        tk = t[k - 1]
        h = t[k] - tk
        st = kin.evaluate(q[k - 1], qd[k - 1])
        p_ref, R_ref, v_ref, a_ref = ref(tk)
        e = np.concatenate([p_ref - st.position, pin.log3(R_ref @ st.rotation.T)])
        ed = v_ref - st.jacobian @ qd[k - 1]
        err[k - 1] = e
        # null-space term at the previous step's state and acceleration (App. B)
        wp = gains.posture
        kappa1, kappa2 = 0.5 * wp**2, wp
        z, Dz = kin.zmp_jacobian(q[k - 1], qd[k - 1], qdd[k - 1])
        lo, hi = ph.support(tk)
        _, dg1 = support_penalty(z, lo, hi)
        g1 = dg1 @ Dz
        dG_dq = gains.k1 * g1[:n] - 2.0 * gains.k2 * (ph.target - q[k - 1])
        dG_dqd = gains.k1 * g1[n : 2 * n] + 2.0 * gains.k3 * qd[k - 1]
        dG_dqdd = gains.k1 * g1[2 * n :]
        alpha = -(kappa1 * dG_dq + kappa2 * dG_dqd + gains.kappa3 * dG_dqdd)
        zmp[k - 1] = z
        support[k - 1] = np.concatenate([lo, hi])
        qdd[k] = ik_acceleration(st.jacobian, st.drift, a_ref + kd * ed + kp * e, alpha)
        qd[k] = qd[k - 1] + h * qdd[k]
        q[k] = q[k - 1] + 0.5 * h * (qd[k - 1] + qd[k])
        if not (np.all(np.isfinite(q[k])) and np.abs(qd[k]).max() < DIVERGED_SPEED):
            diverged = float(t[k])
            N = k - 1
            t, q, qd, qdd = t[: N + 1], q[: N + 1], qd[: N + 1], qdd[: N + 1]
            zmp, support, err, phase_of = zmp[: N + 1], support[: N + 1], err[: N + 1], phase_of[:N]
            break
    st = kin.evaluate(q[N], qd[N])
    p_ref, R_ref, _, _ = ref(t[N])
    err[N] = np.concatenate([p_ref - st.position, pin.log3(R_ref @ st.rotation.T)])
    zmp[N] = kin.zmp(q[N], qd[N], qdd[N])
    lo, hi = phases[phase_of[-1] if phase_of else 0].support(t[N])
    support[N] = np.concatenate([lo, hi])
    return {
        "t": t,
        "q": q,
        "qd": qd,
        "qdd": qdd,
        "zmp": zmp,
        "support": support,
        "task_error": err,
        "phase_of": np.array(phase_of, int),
        "diverged_at": diverged,
    }


def _primitive(
    spec: PrimitiveSpec, biped: Biped, phases: list[_Phase], run: dict[str, np.ndarray], stats: dict
) -> Primitive:
    """The integrator's exact trajectory: one quadratic Bezier segment per step."""
    t, q, qd = run["t"], run["q"], run["qd"]
    h = np.diff(t)
    coeffs = tuple(np.vstack([q[k], q[k] + 0.5 * h[k] * qd[k], q[k + 1]]) for k in range(len(h)))
    mg = biped.mass * biped.gravity
    contacts, forces = [], []
    t_phase = np.concatenate([[0.0], np.cumsum([p.duration for p in phases])])
    for k, ip in enumerate(run["phase_of"]):
        ph = phases[ip]
        contacts.append(ph.contact)
        k_pts = len(ph.contact.other_vertices)
        if not k_pts:
            forces.append(None)
            continue
        C = np.zeros((2, 3 * k_pts))
        if ph.share is not None:
            for r, tt in enumerate((t[k], t[k + 1])):
                C[r, 2::3] = ph.share(tt - t_phase[ip]) * mg / k_pts
        forces.append(C)
    return assemble_primitive(spec, t, list(coeffs), forces, contacts, stats)


def _rectangle(lo: np.ndarray, hi: np.ndarray):
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return lambda _t: (lo, hi)


def _stance_rectangle(biped: Biped, stance: Side) -> tuple[np.ndarray, np.ndarray]:
    v = biped.foot.vertices(stance)
    return v.min(axis=0), v.max(axis=0)


def toe_off_angle(biped: Biped, clearance: float) -> float:
    """Pitch [rad] of the swing sole at Q1 and Q2 for which the rest-to-rest quintic puts every
    sole corner at ``clearance`` at mid-swing (see the module docstring).
    """
    ratio = 2.0 * clearance / biped.foot.length
    if not 0.0 < ratio < 1.0:
        raise SynthesisFailed(
            "IK baseline", "clearance", why=f"2 clearance / foot length = {ratio}"
        )
    return float(np.arcsin(ratio))


def _finish(spec, biped, phases, run, postures, q_end, t_start, extras) -> IKResult:
    compute_time = time.perf_counter() - t_start
    diverged = run["diverged_at"]
    stats = {
        "status": "integrated" if diverged is None else f"diverged at t = {diverged:.3f} s",
        "found": diverged is None,
        "iterations": int(run["t"].size - 1),
        "build_time": 0.0,
        "solve_time": compute_time,
        "method": "inverse differential kinematics (report §4.3.4, App. B)",
    }
    prim = _primitive(spec, biped, phases, run, stats)
    return IKResult(
        primitive=prim,
        t=run["t"],
        q=run["q"],
        qd=run["qd"],
        qdd=run["qdd"],
        zmp=run["zmp"],
        support=run["support"],
        task_error=run["task_error"],
        postures=postures,
        end_position_error=float(np.abs(run["q"][-1] - q_end).max()),
        end_velocity=float(np.abs(run["qd"][-1]).max()),
        compute_time=compute_time,
        diverged_at=diverged,
        extras=extras,
    )


def _begin(
    spec: PrimitiveSpec,
    biped: Biped,
    postures: PostureSolver | None,
    gains: IKGains | None,
    kinds: tuple[PrimitiveKind, ...],
) -> tuple[IKGains, np.ndarray, np.ndarray, float]:
    """Check the kind; the gains, the boundary postures' joints and the start time."""
    if spec.kind not in kinds:
        want = " or ".join(k.value for k in kinds)
        raise ValueError(f"the IK baseline of a {want} got a {spec.kind.value}")
    postures = postures or PostureSolver(biped)
    f0, f1 = primitive_flags(spec)
    Q0, Q1 = postures.posture(f0).q_joints, postures.posture(f1).q_joints
    return gains or IKGains(), Q0, Q1, time.perf_counter()


# -- the two primitives ---------------------------------------------------------------------------
def step_baseline(
    spec: PrimitiveSpec,
    biped: Biped,
    postures: PostureSolver | None = None,
    gains: IKGains | None = None,
    until: float | None = None,
    toe_off: float | None = None,
) -> IKResult:
    """The report's left step (§5.2) by inverse differential kinematics.

    ``until`` [s]: stop the integration there (a truncated primitive, for tests).
    ``toe_off`` [rad]: pitch of the swing sole at Q1 and Q2, at most :func:`toe_off_angle`
    (the default, where the report's single quintic gives exactly the clearance); below it the
    swing height goes through an apex at the clearance (:class:`ApexQuintic`), a variant.
    """
    gains, Q0, Q3, t_start = _begin(
        spec, biped, postures, gains, (PrimitiveKind.STEP, PrimitiveKind.TRANSITION)
    )
    stance, swing = spec.stance, spec.swing
    foot = biped.foot
    yc = float(sole_centre(biped, swing)[1])
    toe_local = np.array([foot.toe, yc, 0.0])
    heel_local = np.array([-foot.heel, yc, 0.0])
    kin = RootedKinematics(biped, stance, toe_local)
    theta_c = toe_off_angle(biped, spec.clearance)
    theta = theta_c if toe_off is None else min(float(toe_off), theta_c)
    # tip (toe) placements at the four postures
    st0 = kin.evaluate(Q0, np.zeros(kin.n))
    st3 = kin.evaluate(Q3, np.zeros(kin.n))
    rpy0, rpy3 = _rpy(st0.rotation), _rpy(st3.rotation)
    R1 = pin.rpy.rpyToMatrix(np.array([0.0, theta, 0.0]))
    R2 = pin.rpy.rpyToMatrix(np.array([0.0, -theta, 0.0]))
    toe1 = st0.position
    heel3 = st3.position + st3.rotation @ (heel_local - toe_local)
    toe2 = heel3 + R2 @ (toe_local - heel_local)
    fcom = sole_centre(biped, stance)
    Q1 = solve_posture(kin, toe1, R1, fcom, Q0, biped.nominal_joints)
    Q2 = solve_posture(kin, toe2, R2, fcom, Q3, biped.nominal_joints)
    T = np.array([spec.phases[p].duration for p in ("pre_swing", "swing", "post_swing")])
    tp = np.concatenate([[0.0], np.cumsum(T)])
    r1, r2 = np.array([0.0, theta, 0.0]), np.array([0.0, -theta, 0.0])
    swing_path = QuinticSegment.rest_to_rest(tp[1], tp[2], toe1, toe2)
    if theta < theta_c - 1e-12:  # the flat foot at mid-swing: its toe at the clearance
        tm = 0.5 * (tp[1] + tp[2])
        apex = [spec.clearance]
        swing_path = ApexQuintic(
            swing_path,
            QuinticSegment.rest_to_rest(tp[1], tm, toe1[2:], apex),
            QuinticSegment.rest_to_rest(tm, tp[2], apex, toe2[2:]),
        )
    ref = TaskReference(
        tp,
        (
            TipPhase(
                QuinticSegment.rest_to_rest(tp[0], tp[1], rpy0, r1), pivot=toe1, offset=np.zeros(3)
            ),
            TipPhase(QuinticSegment.rest_to_rest(tp[1], tp[2], r1, r2), position=swing_path),
            TipPhase(
                QuinticSegment.rest_to_rest(tp[2], tp[3], r2, rpy3),
                pivot=heel3,
                offset=toe_local - heel_local,
            ),
        ),
    )
    c0 = _sole_corners(kin, Q0, swing)
    c3 = _sole_corners(kin, Q3, swing)
    rect = _rectangle(*_stance_rectangle(biped, stance))
    phases = [
        _Phase(
            "pre_swing",
            T[0],
            Q1,
            rect,
            PhaseContact("pre_swing", TOE_VERTICES, c0[list(TOE_VERTICES)]),
        ),
        _Phase("swing", T[1], Q2, rect, PhaseContact("swing", (), np.zeros((0, 3)))),
        _Phase(
            "post_swing",
            T[2],
            Q3,
            rect,
            PhaseContact("post_swing", HEEL_VERTICES, c3[list(HEEL_VERTICES)]),
        ),
    ]
    run = _integrate(kin, ref, phases, Q0, gains, until)
    extras = {"theta": theta, "gains": gains, "tip": "toe centre of the swing sole"}
    return _finish(
        spec, biped, phases, run, {"Q0": Q0, "Q1": Q1, "Q2": Q2, "Q3": Q3}, Q3, t_start, extras
    )


def shift_baseline(
    spec: PrimitiveSpec,
    biped: Biped,
    postures: PostureSolver | None = None,
    gains: IKGains | None = None,
    until: float | None = None,
) -> IKResult:
    """The report's ZMP shift in double support (§5.4) by inverse differential kinematics.

    ``until`` [s]: stop the integration there (a truncated primitive, for tests).
    """
    gains, Q0, Q1, t_start = _begin(spec, biped, postures, gains, (PrimitiveKind.ZMP_SHIFT,))
    stance, front = spec.stance, spec.swing
    kin = RootedKinematics(biped, stance, np.zeros(3))
    st0 = kin.evaluate(Q0, np.zeros(kin.n))
    T = spec.phases["shift"].duration
    rpy0 = _rpy(st0.rotation)
    ref = TaskReference(
        np.array([0.0, T]),
        (
            TipPhase(
                QuinticSegment.rest_to_rest(0.0, T, rpy0, rpy0),
                position=QuinticSegment.rest_to_rest(0.0, T, st0.position, st0.position),
            ),
        ),
    )
    # ideal ZMP path: FCoM of the start posture -> FCoM of the end posture (report §5.4)
    fc0 = kin.zmp(Q0, np.zeros(kin.n), np.zeros(kin.n))
    fc1 = kin.zmp(Q1, np.zeros(kin.n), np.zeros(kin.n))
    path = QuinticSegment.rest_to_rest(0.0, T, fc0, fc1)
    blend = QuinticSegment.rest_to_rest(0.0, T, [0.0], [1.0])
    half = np.array(VIRTUAL_HALF_WIDTH)

    def virtual(t):
        c = path(t)[0]
        return c - half, c + half

    c0 = _sole_corners(kin, Q0, front)
    phases = [
        _Phase(
            "shift",
            T,
            Q1,
            virtual,
            PhaseContact("shift", (0, 1, 2, 3), c0),
            share=lambda t: float(blend(t)[0][0]),
        )
    ]
    run = _integrate(kin, ref, phases, Q0, gains, until)
    ideal = np.array([path(tt)[0] for tt in run["t"]])
    extras = {
        "gains": gains,
        "tip": f"{front.value} sole frame (held still)",
        "zmp_path_error_end": float(np.linalg.norm(run["zmp"][-1] - fc1)),
        "zmp_path_error_max": float(np.linalg.norm(run["zmp"] - ideal, axis=1).max()),
        "ideal_zmp": ideal,
    }
    return _finish(spec, biped, phases, run, {"Q0": Q0, "Q1": Q1}, Q1, t_start, extras)


def run_ik_baseline(
    spec: PrimitiveSpec,
    biped: Biped,
    postures: PostureSolver | None = None,
    gains: IKGains | None = None,
) -> IKResult:
    """The report's IK method on ``spec`` (a step or a ZMP shift)."""
    if spec.kind is PrimitiveKind.ZMP_SHIFT:
        return shift_baseline(spec, biped, postures, gains)
    return step_baseline(spec, biped, postures, gains)
