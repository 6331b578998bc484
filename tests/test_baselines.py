"""The report's IK baseline (wpsynth.baselines.ik) against independent references."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import PROBLEMS, TULIP_TOML

from wpsynth.baselines.ik import (
    ApexQuintic,
    IKGains,
    QuinticSegment,
    RootedKinematics,
    ik_acceleration,
    shift_baseline,
    step_baseline,
    support_penalty,
    toe_off_angle,
)
from wpsynth.model.robot import Side, load_robot
from wpsynth.motion.primitive import rooted_base_state, sample_at
from wpsynth.synthesis.postures import PostureSolver
from wpsynth.synthesis.spec import load_spec

LWA = pin.LOCAL_WORLD_ALIGNED


@pytest.fixture(scope="module")
def tulip():
    return load_robot(TULIP_TOML)


@pytest.fixture(scope="module")
def postures(tulip):
    return PostureSolver(tulip)


def _random_state(biped, seed):
    rng = np.random.default_rng(seed)
    qj = biped.nominal_joints + 0.15 * rng.standard_normal(biped.n_joints)
    return qj, rng.standard_normal(biped.n_joints), rng.standard_normal(biped.n_joints)


def _toe_kinematics(biped, stance=Side.RIGHT):
    return RootedKinematics(biped, stance, np.array([biped.foot.toe, 0.0, 0.0]))


def _tip_velocity(kin, qj, vj):
    """World (linear, angular) velocity of the tip from pinocchio FK at the rooted state."""
    q, v, _ = rooted_base_state(kin.biped, kin.stance, qj, vj, np.zeros_like(qj))
    pin.forwardKinematics(kin.model, kin.data, q, v)
    return pin.getFrameVelocity(kin.model, kin.data, kin.tip_id, LWA).vector


# -- quintic reference ---------------------------------------------------------------------------
def test_quintic_boundary_conditions():
    rng = np.random.default_rng(1)
    x0, v0, a0, x1, v1, a1 = rng.standard_normal((6, 3))
    seg = QuinticSegment.from_boundary(0.4, 1.1, x0, v0, a0, x1, v1, a1)
    for t, want in ((0.4, (x0, v0, a0)), (1.1, (x1, v1, a1))):
        for got, ref, what in zip(seg(t), want, ("x", "v", "a"), strict=True):
            err = np.abs(got - ref).max()
            assert err < 1e-9, f"{t=} {what=} {err=}"
    # the vectorised positions (the warm start's displacement) are the same polynomial
    t = np.linspace(0.4, 1.1, 9)
    assert np.abs(seg.positions(t) - np.array([seg(ti)[0] for ti in t])).max() < 1e-12


def test_rest_to_rest_quintic_is_the_closed_form():
    x0, x1, t0, t1 = np.array([0.1, -0.2]), np.array([0.5, 0.3]), 0.3, 0.9
    seg = QuinticSegment.rest_to_rest(t0, t1, x0, x1)
    T = t1 - t0
    for t in np.linspace(t0, t1, 7):
        s = (t - t0) / T
        x, v, a = seg(t)
        d = x1 - x0
        ref = (
            x0 + d * (10 * s**3 - 15 * s**4 + 6 * s**5),
            d * (30 * s**2 - 60 * s**3 + 30 * s**4) / T,
            d * (60 * s - 180 * s**2 + 120 * s**3) / T**2,
        )
        for got, r, what in zip((x, v, a), ref, "xva", strict=True):
            assert np.abs(got - r).max() < 1e-9, f"{t=} {what=}"


def test_toe_off_angle_gives_the_clearance(tulip):
    theta = toe_off_angle(tulip, 0.03)
    # mid-swing: flat foot, toe at half its height at Q2 (heel on the floor, toe up by theta)
    assert abs(0.5 * tulip.foot.length * np.sin(theta) - 0.03) < 1e-12


# -- kinematics of the tree rooted at the stance sole ---------------------------------------------
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rooted_state_matches_the_verifiers(tulip, seed):
    kin = _toe_kinematics(tulip)
    qj, vj, aj = _random_state(tulip, seed)
    st = kin.evaluate(qj, vj)
    q, v, a = rooted_base_state(tulip, Side.RIGHT, qj, vj, aj)
    for name, got, ref in (("q", st.q, q), ("v", st.v, v), ("a", st.full_acceleration(aj), a)):
        err = np.abs(got - ref).max()
        assert err < 1e-10, f"{seed=} {name=} {err=}"


@pytest.mark.parametrize("seed", [0, 1])
def test_task_jacobian_against_finite_differences_of_fk(tulip, seed):
    kin = _toe_kinematics(tulip)
    qj, vj, _ = _random_state(tulip, seed)
    st = kin.evaluate(qj, vj)
    h = 1e-6

    def placement(x):
        pin.framesForwardKinematics(kin.model, kin.data, kin.configuration(x))
        return kin.data.oMf[kin.tip_id].copy()

    p, m = placement(qj + h * vj), placement(qj - h * vj)
    lin = (p.translation - m.translation) / (2 * h)
    ang = pin.log3(p.rotation @ m.rotation.T) / (2 * h)
    err = np.abs(np.concatenate([lin, ang]) - st.jacobian @ vj).max()
    assert err < 1e-6, f"{seed=} {err=}"


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_ik_step_reproduces_the_commanded_task_acceleration(tulip, seed):
    """J qdd + Jdot qd = commanded acceleration, checked two ways: pinocchio's classical frame
    acceleration at the rooted state, and central differences of the FK tip velocity along the
    trajectory (independent of getFrameJacobianTimeVariation).
    """
    kin = _toe_kinematics(tulip)
    qj, vj, _ = _random_state(tulip, seed)
    rng = np.random.default_rng(10 + seed)
    xdd = rng.standard_normal(6)
    st = kin.evaluate(qj, vj)
    qdd = ik_acceleration(st.jacobian, st.drift, xdd, rng.standard_normal(tulip.n_joints))
    q, v, a = rooted_base_state(tulip, Side.RIGHT, qj, vj, qdd)
    pin.forwardKinematics(kin.model, kin.data, q, v, a)
    acc = pin.getFrameClassicalAcceleration(kin.model, kin.data, kin.tip_id, LWA).vector
    err = np.abs(acc - xdd).max()
    assert err < 1e-9, f"{seed=} pinocchio {err=}"
    h = 1e-5
    vp = _tip_velocity(kin, qj + h * vj + 0.5 * h**2 * qdd, vj + h * qdd)
    vm = _tip_velocity(kin, qj - h * vj + 0.5 * h**2 * qdd, vj - h * qdd)
    err = np.abs((vp - vm) / (2 * h) - xdd).max()
    assert err < 1e-5, f"{seed=} finite differences {err=}"


@pytest.mark.parametrize("seed", [0, 1])
def test_null_space_term_leaves_the_primary_task(tulip, seed):
    kin = _toe_kinematics(tulip)
    qj, vj, _ = _random_state(tulip, seed)
    rng = np.random.default_rng(20 + seed)
    st = kin.evaluate(qj, vj)
    xdd = rng.standard_normal(6)
    base = ik_acceleration(st.jacobian, st.drift, xdd)
    with_alpha = ik_acceleration(st.jacobian, st.drift, xdd, 50.0 * rng.standard_normal(12))
    assert np.abs(with_alpha - base).max() > 1.0  # the term does act ...
    err = np.abs(st.jacobian @ (with_alpha - base)).max()
    assert err < 1e-9, f"{seed=} {err=}"  # ... only in the null space of J


def test_centroidal_zmp_matches_the_ground_wrench(tulip):
    """kin.zmp (centroidal momentum rate) against the ZMP of rnea's base wrench (sample_at)."""
    kin = _toe_kinematics(tulip)
    qj, vj, aj = _random_state(tulip, 3)
    C = np.vstack([qj, qj + 0.5 * 0.01 * vj, qj + 0.01 * vj + 0.5 * 0.01**2 * aj])
    from wpsynth.model.trajectory import PiecewiseBezier
    from wpsynth.motion.primitive import PhaseContact, Primitive

    prim = Primitive(
        "probe",
        "step",
        Side.RIGHT,
        PiecewiseBezier(np.array([0.0, 0.01]), (C,)),
        [None],
        [PhaseContact("swing", (), np.zeros((0, 3)))],
        "",
        "",
    )
    ref = sample_at(prim, tulip, np.array([0.0]))["zmp"][0]
    err = np.abs(kin.zmp(qj, vj, aj) - ref).max()
    assert err < 1e-9, f"{err=}"


# -- penalty G1 -----------------------------------------------------------------------------------
def test_support_penalty_is_the_report_formula_inside_and_pushes_inwards_outside():
    lo, hi = np.array([-0.06, -0.045]), np.array([0.10, 0.045])
    g, d = support_penalty(np.array([0.02, 0.0]), lo, hi)
    assert abs(g - 2.0) < 1e-12 and np.abs(d).max() < 1e-12  # report eq. 4.26: 1 + 1 at centre
    z = np.array([0.07, 0.02])
    ref = sum(
        (hi[i] - lo[i]) ** 2 / 4 / ((hi[i] - z[i]) * (z[i] - lo[i])) for i in range(2)
    )  # eq. 4.26 as written
    assert abs(support_penalty(z, lo, hi)[0] - ref) < 1e-12
    h = 1e-7
    for z in (np.array([0.07, 0.02]), np.array([0.3, -0.2]), np.array([0.0985, 0.0])):
        _, d = support_penalty(z, lo, hi)
        fd = [
            (support_penalty(z + h * e, lo, hi)[0] - support_penalty(z - h * e, lo, hi)[0])
            / (2 * h)
            for e in np.eye(2)
        ]
        assert np.allclose(d, fd, rtol=1e-5, atol=1e-3), f"{z=}"
    _, d = support_penalty(np.array([0.3, -0.2]), lo, hi)
    assert d[0] > 0 and d[1] < 0  # descent moves the ZMP back inside


# -- the baseline on short runs -------------------------------------------------------------------
def _stance_and_other_corners(biped, prim, S, i):
    q = np.concatenate([S["base_position"][i], S["base_quaternion"][i], S["joint_position"][i]])
    pin.framesForwardKinematics(biped.model, biped.data, q)
    out = {}
    for side in Side:
        oMs = biped.data.oMf[biped.sole_frame_ids[side]]
        v = biped.foot.vertices(side)
        out[side] = oMs.translation + v @ oMs.rotation[:, :2].T
    return out


def test_short_step_run_keeps_the_stance_foot_and_the_toe_in_place(tulip, postures):
    spec = load_spec(PROBLEMS / "tulip" / "step_L0.20.toml")
    res = step_baseline(spec, tulip, postures, IKGains(), until=0.04)
    prim = res.primitive
    assert abs(prim.duration - 0.04) < 1e-12 and res.diverged_at is None
    assert np.abs(res.q[0] - res.postures["Q0"]).max() == 0.0
    # the trajectory is the integrator's, exactly
    err = np.abs(prim.joints.evaluate(res.t) - res.q).max()
    assert err < 1e-12, f"{err=}"
    err = np.abs(prim.joints.evaluate(res.t[:-1], 1) - res.qd[:-1]).max()
    assert err < 1e-9, f"{err=}"
    S = prim.sample(tulip, 0.002)
    stance = tulip.foot.vertices(Side.RIGHT)
    toe0 = None
    for i in range(len(S["t"])):
        c = _stance_and_other_corners(tulip, prim, S, i)
        err = np.abs(c[Side.RIGHT] - np.column_stack([stance, np.zeros(4)])).max()
        assert err < 1e-12, f"stance sole moved by {err} m at t={S['t'][i]}"
        toe = c[Side.LEFT][[1, 2]]  # toe corners of the swing foot: pre-swing contact
        toe0 = toe if toe0 is None else toe0
        err = np.abs(toe - toe0).max()
        assert err < 2e-4, f"swing toe moved by {err} m at t={S['t'][i]}"
        assert abs(toe[:, 2]).max() < 2e-4


def test_q1_q2_postures_are_static_and_place_the_swing_foot(tulip, postures):
    spec = load_spec(PROBLEMS / "tulip" / "step_L0.20.toml")
    res = step_baseline(spec, tulip, postures, IKGains(), until=0.002)
    theta = res.extras["theta"]
    kin = _toe_kinematics(tulip)
    z = np.zeros(tulip.n_joints)
    fcom = tulip.foot.vertices(Side.RIGHT).mean(axis=0)
    for name, pitch in (("Q1", theta), ("Q2", -theta)):
        q, _, _ = rooted_base_state(tulip, Side.RIGHT, res.postures[name], z, z)
        pin.framesForwardKinematics(tulip.model, tulip.data, q)
        oMs = tulip.data.oMf[tulip.sole_frame_ids[Side.LEFT]]
        rpy = pin.rpy.matrixToRpy(oMs.rotation)
        assert np.abs(rpy - [0.0, pitch, 0.0]).max() < 1e-9, f"{name=} {rpy=}"
        edge = (1, 2) if name == "Q1" else (3, 0)
        corners = oMs.translation + tulip.foot.vertices(Side.LEFT) @ oMs.rotation[:, :2].T
        assert np.abs(corners[list(edge), 2]).max() < 1e-9, f"{name=} edge not on the floor"
        com = pin.centerOfMass(tulip.model, tulip.data, q)
        assert np.abs(com[:2] - fcom).max() < 1e-9, f"{name=} FCoM {com[:2]}"
        assert kin.zmp(res.postures[name], z, z) == pytest.approx(fcom, abs=1e-9)


def test_short_shift_run_keeps_both_feet(tulip, postures):
    spec = load_spec(PROBLEMS / "tulip" / "zmp_shift_to_left_L0.20.toml")
    res = shift_baseline(spec, tulip, postures, IKGains(), until=0.03)
    prim = res.primitive
    assert res.diverged_at is None and prim.contacts[0].other_vertices == (0, 1, 2, 3)
    S = prim.sample(tulip, 0.002)
    c0 = _stance_and_other_corners(tulip, prim, S, 0)
    for i in range(len(S["t"])):
        c = _stance_and_other_corners(tulip, prim, S, i)
        for side in Side:
            err = np.abs(c[side] - c0[side]).max()
            assert err < 2e-4, f"{side.value} sole moved by {err} m at t={S['t'][i]}"


def test_apex_variant_reaches_the_clearance_at_rest(tulip, postures):
    spec = load_spec(PROBLEMS / "tulip" / "step_L0.20.toml")
    res = step_baseline(spec, tulip, postures, IKGains(), until=0.002, toe_off=0.05)
    assert res.extras["theta"] == 0.05 and res.diverged_at is None

    rng = np.random.default_rng(4)
    toe1, toe2 = rng.uniform(0, 0.02, 3), rng.uniform(0, 0.02, 3)
    planar = QuinticSegment.rest_to_rest(0.3, 0.9, toe1, toe2)
    path = ApexQuintic(
        planar,
        QuinticSegment.rest_to_rest(0.3, 0.6, toe1[2:], [0.03]),
        QuinticSegment.rest_to_rest(0.6, 0.9, [0.03], toe2[2:]),
    )
    for t, z in ((0.3, toe1[2]), (0.6, 0.03), (0.9, toe2[2])):
        p, v, a = path(t)
        assert abs(p[2] - z) < 1e-12 and abs(v[2]) < 1e-12 and abs(a[2]) < 1e-9, f"{t=}"
        assert np.abs(p[:2] - planar(t)[0][:2]).max() < 1e-15
