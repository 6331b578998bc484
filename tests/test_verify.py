"""wpsynth.check.verify: the solved steps pass the dense standard, broken ones are rejected.

The solved small steps (session fixtures ``tulip_step``/``talos_step``) are verified once per
robot (module fixture ``case``); every tampering test starts from copies of their data and
checks that the *named* check fails. Tests that tamper only with the stored samples verify on a
coarse dense grid (``dt=0.02``) to stay fast: the stored-data checks do not depend on it.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import re

import numpy as np
import pytest

from wpsynth.check.verify import CheckResult, VerificationReport, verify
from wpsynth.model.trajectory import PiecewiseBezier
from wpsynth.motion.primitive import PhaseContact, Primitive

SAMPLE_DT = 0.005  # the stored sample grid (as the CLI writes it)
COARSE = 0.02  # dense grid of the stored-data tampering tests
ROBOTS = ("tulip", "talos")


@dataclasses.dataclass
class Case:
    robot: str
    biped: object
    prim: Primitive
    samples: dict
    report: VerificationReport


@pytest.fixture(scope="module", params=["tulip", pytest.param("talos", marks=pytest.mark.slow)])
def case(request: pytest.FixtureRequest) -> Case:
    biped = request.getfixturevalue(request.param)
    prim, _res = request.getfixturevalue(f"{request.param}_step")
    samples = prim.sample(biped, SAMPLE_DT)
    report = verify(prim, biped, samples)
    return Case(request.param, biped, prim, samples, report)


def failed(report: VerificationReport) -> set[str]:
    return {n for n, c in report.checks.items() if not c.passed}


def copied(samples: dict) -> dict:
    return {k: np.array(v, copy=True) for k, v in samples.items()}


def phase_mask(c: Case, name: str, t: np.ndarray | None = None) -> np.ndarray:
    t = c.samples["t"] if t is None else t
    p = c.prim.phase_names.index(name)
    t0, t1 = c.prim.phase_times[p], c.prim.phase_times[p + 1]
    # interior samples only (the other foot's edge forces vanish at the phase ends)
    return (t > t0 + 0.2 * (t1 - t0)) & (t < t1 - 0.2 * (t1 - t0))


def stance_key(c: Case) -> str:
    return f"contact_wrench_{c.prim.stance.value}"


def other_key(c: Case) -> str:
    return f"contact_wrench_{c.prim.other.value}"


# -------------------------------------------------------------------------------------------------
# the solved steps meet the standard
# -------------------------------------------------------------------------------------------------
KEY_CHECKS = (
    "zmp_margin",
    "cop_margin",
    "wrench_cone",
    "contact_slip_xy",
    "contact_slip_z",
    "penetration",
    "swing_clearance",
    "swing_min_height",
    "joint_position",
    "joint_velocity",
    "joint_torque",
    "nlp_split_cop_margin",
    "nlp_split_deviation",
    "stored.zmp_error",
    "stored.torque_error",
    "stored.wrench_balance_force",
)


def test_solved_step_passes(case: Case, record_property) -> None:
    rep = case.report
    print(f"\n{case.robot} step ({case.prim.name}):\n{rep.summary()}")
    for name in KEY_CHECKS:
        if name in rep.checks:
            record_property(f"{case.robot}.{name}", rep.checks[name].line())
    record_property(f"{case.robot}.mechanical_energy", rep.mechanical_energy)
    record_property(f"{case.robot}.verify_time", rep.verify_time)
    assert rep.n_dense == int(round(case.prim.duration / 1e-3)) + 1
    assert rep.n_stored == case.samples["t"].size
    assert rep.passed, "\n".join(rep.failures())
    # the spec asks 10 mm at the samples; between the few samples of these small test steps the
    # dense grid sees less (Talos: -0.6 mm since mid-swing became a sample); the standard is the
    # verifier's >= -1 mm, asserted by rep.passed above
    assert rep.checks["zmp_margin"].worst >= -1.0  # mm
    assert rep.checks["swing_clearance"].worst > 10.0  # mm


def test_report_api(case: Case) -> None:
    rep = case.report
    with pytest.raises(dataclasses.FrozenInstanceError):
        rep.passed = False  # type: ignore[misc]
    assert rep.passed == all(c.passed for c in rep.checks.values())
    assert rep.failures() == [c.line() for c in rep.checks.values() if not c.passed]
    d = json.loads(json.dumps(rep.to_dict(), allow_nan=False))
    assert d["passed"] is rep.passed
    assert set(d["checks"]) == set(rep.checks)
    assert d["checks"]["zmp_margin"]["unit"] == "mm"
    for key in ("mechanical_energy", "positive_work", "cost_of_transport", "min_zmp_margin"):
        assert key in d
    text = rep.summary()
    for name in rep.checks:
        assert name in text
    assert ("PASSED" if rep.passed else "FAILED") in text
    for c in rep.checks.values():
        assert isinstance(c, CheckResult)
        if c.where is not None:
            assert -1e-9 <= c.where <= case.prim.duration + 1e-9, c.name
    # every check of the standard on both grids
    for name in ("zmp_margin", "contact_slip_xy", "joint_torque", "wrench_cone", "normal_force"):
        assert name in rep.checks and f"stored.{name}" in rep.checks
    assert rep.min_zmp_margin == pytest.approx(
        min(rep.checks["zmp_margin"].worst, rep.checks["stored.zmp_margin"].worst) / 1e3
    )


def test_energy_figures(case: Case) -> None:
    rep = case.report
    assert 0.0 < rep.positive_work <= rep.mechanical_energy
    # trapezoid of the stored torques and velocities on the 5 ms grid: the same integral
    S = case.samples
    e5 = np.trapezoid(np.abs(S["joint_torque"] * S["joint_velocity"]).sum(axis=1), S["t"])
    assert rep.mechanical_energy == pytest.approx(e5, rel=0.02)
    # both boundary postures of a step put the CoM over the stance foot: no forward CoM
    # displacement, so the cost of transport E / (m g d) is undefined
    assert abs(rep.extras["com_displacement"]) < 1e-3
    assert rep.cost_of_transport is None


def test_ground_wrench_matches_centroidal_dynamics(case: Case) -> None:
    # the verifier's ground wrench (rnea base wrench in the world) against pinocchio's centroidal
    # momentum rate: W = [dh_lin + m g e_z; dh_ang + c x F] about the origin
    import pinocchio as pin

    from wpsynth.check.verify import PrimitiveRecomputation

    b = case.biped
    S = {k: v[::20] for k, v in case.samples.items()}
    E = PrimitiveRecomputation(case.prim, b, S)
    d = b.model.createData()
    mg = b.mass * b.gravity
    for i in range(S["t"].size):
        R = pin.Quaternion(S["base_quaternion"][i]).toRotationMatrix()
        vl, wl = R.T @ S["base_linear_velocity"][i], R.T @ S["base_angular_velocity"][i]
        al = R.T @ S["base_linear_acceleration"][i] - np.cross(wl, vl)
        q = np.concatenate([S["base_position"][i], S["base_quaternion"][i], S["joint_position"][i]])
        v = np.concatenate([vl, wl, S["joint_velocity"][i]])
        a = np.concatenate(
            [al, R.T @ S["base_angular_acceleration"][i], S["joint_acceleration"][i]]
        )
        pin.computeCentroidalMomentumTimeVariation(b.model, d, q, v, a)
        F = d.dhg.linear + [0.0, 0.0, mg]
        M = d.dhg.angular + np.cross(d.com[0], F)
        np.testing.assert_allclose(E.W[i], np.concatenate([F, M]), atol=1e-8 * mg)


# -------------------------------------------------------------------------------------------------
# one registry for primitives and walks
# -------------------------------------------------------------------------------------------------
SHARED = (
    "finite",
    "penetration",
    "swing_min_height",
    "foot_separation",
    "zmp_margin",
    "ground_force",
    "ground_wrench_cone",
    "joint_position",
    "joint_velocity",
    "joint_torque",
    "normal_force",
    "cop_margin",
    "wrench_cone",
    "airborne_wrench",
    "time_grid",
    "quaternion_norm",
    "zmp_error",
    "com_error",
    "torque_error",
    "wrench_balance_force",
    "wrench_balance_moment",
)


def test_walk_grid_of_a_primitive_gives_its_checks(case: Case) -> None:
    # the primitive's samples read as a one-primitive walk (the walk's grid, schedule built by
    # the walk's own code path) give the same worst values as the primitive's verification:
    # the same check functions, whatever the subject
    from wpsynth.check.checks import run_checks
    from wpsynth.check.grid import primitive_grid, primitive_schedule, walk_grid
    from wpsynth.check.verify import PrimitiveRecomputation

    b, S = case.biped, case.samples
    E = PrimitiveRecomputation(case.prim, b, S)
    prim_checks = run_checks(primitive_grid(case.prim, b, E, S, dense=False))
    walk = run_checks(walk_grid(b, primitive_schedule(case.prim, E.phase), E, S, dense=False))
    assert set(SHARED) <= set(walk) & set(prim_checks)
    for name in SHARED:
        a, w = prim_checks[name], walk[name]
        # (the walk's cones are taken about its stance corners' centre: NNLS round-off moves)
        assert (a.worst, a.passed) == pytest.approx((w.worst, w.passed), rel=1e-9, abs=1e-12), name
    # what only one subject has
    assert {"stance_velocity", "time_span", "base_linear_velocity"} <= set(prim_checks) - set(walk)
    assert walk["contact_height"].passed and prim_checks["contact_height"].passed
    # a walk's slip is measured from where each corner went down (the primitive's: from the
    # NLP's contact points), both well inside the standard
    assert walk["contact_slip_xy"].passed and prim_checks["contact_slip_xy"].passed


def test_a_walks_checks_do_not_depend_on_where_it_is(case: Case) -> None:
    # the same samples placed 2.6 m from the world origin and turned by 30 deg: a walk's checks
    # judge them in its stance sole's frame, so the cones and margins are those at the origin
    import pinocchio as pin

    from wpsynth.check.checks import run_checks
    from wpsynth.check.grid import primitive_schedule, walk_grid
    from wpsynth.check.verify import PrimitiveRecomputation, Recomputation
    from wpsynth.walk.walk import to_world

    b, S = case.biped, {k: v[::4] for k, v in case.samples.items()}
    E = PrimitiveRecomputation(case.prim, b, S)
    groups = primitive_schedule(case.prim, E.phase)
    here = run_checks(walk_grid(b, groups, E, S, dense=False))
    M = pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, np.radians(30.0)), np.array([1.0, 2.4, 0.0]))
    SW = to_world(S, M)
    there = run_checks(walk_grid(b, groups, Recomputation(b, SW), SW, dense=False))
    for name in ("wrench_cone", "ground_wrench_cone", "zmp_margin", "cop_margin", "friction"):
        assert there[name].passed, there[name].line()
        assert there[name].worst == pytest.approx(here[name].worst, rel=1e-6, abs=2e-9), name


def test_a_registered_check_runs_where_it_applies(case: Case) -> None:
    from wpsynth.check.checks import PRIMITIVE, REGISTRY, WALK, Check, run_checks
    from wpsynth.check.grid import primitive_grid
    from wpsynth.check.verify import PrimitiveRecomputation

    seen = []

    def heel_height(g, std):
        seen.append((g.subject, g.dense))
        z = g.E.vertices[g.prim.other][:, 0, 2]
        return [CheckResult.from_series("heel_height", z, g.t, None, "mm", "max", 1e3)]

    registry = (
        *REGISTRY,
        Check("heel_height", heel_height, PRIMITIVE),
        Check("walk_only", lambda g, std: pytest.fail("ran on a primitive"), WALK),
        Check("dense_only", lambda g, std: pytest.fail("ran on stored samples"), stored=False),
    )
    b, S = case.biped, case.samples
    E = PrimitiveRecomputation(case.prim, b, S)
    out = run_checks(
        primitive_grid(case.prim, b, E, S, dense=False), prefix="stored.", registry=registry
    )
    c = out["stored.heel_height"]
    assert c.name == "stored.heel_height" and seen == [("primitive", False)]
    assert c.worst == pytest.approx(1e3 * E.vertices[case.prim.other][:, 0, 2].max())
    assert list(out)[-1] == "stored.heel_height"  # report order is registry order


def test_failure_line_format() -> None:
    c = CheckResult("zmp_margin", -3.2, -1.0, False, "mm", 0.41, kind="min")
    assert c.line() == "zmp_margin: worst -3.2 mm at t=0.410 s (limit -1 mm)"
    assert re.fullmatch(
        r"swing_clearance: worst 24 mm \(reported\)",
        CheckResult("swing_clearance", 24.0, None, True, "mm", None).line(),
    )


# -------------------------------------------------------------------------------------------------
# broken trajectories are rejected, by the right check
# -------------------------------------------------------------------------------------------------
def test_stored_zmp_far_off_is_rejected(case: Case) -> None:
    S = copied(case.samples)
    S["zmp"][:, 0] += 0.3
    rep = verify(case.prim, case.biped, S, dt=COARSE)
    assert "stored.zmp_error" in failed(rep)
    assert rep.checks["stored.zmp_error"].worst == pytest.approx(300.0, rel=0.01)
    assert rep.checks["stored.zmp_margin"].passed  # the recomputed ZMP is still fine


def test_stored_zmp_disagreeing_with_dynamics(case: Case) -> None:
    S = copied(case.samples)
    mid = phase_mask(case, "swing")
    S["zmp"][mid, 1] += 0.005
    rep = verify(case.prim, case.biped, S, dt=COARSE)
    assert failed(rep) == {"stored.zmp_error"} | failed(case.report)
    assert rep.checks["stored.zmp_error"].worst == pytest.approx(5.0, abs=0.1)
    t_worst = rep.checks["stored.zmp_error"].where
    assert mid[np.flatnonzero(np.isclose(S["t"], t_worst))[0]]
    # within the 3 mm tolerance it passes
    S["zmp"][mid, 1] -= 0.004
    assert "stored.zmp_error" not in failed(verify(case.prim, case.biped, S, dt=COARSE))


def test_shifted_com_acceleration_moves_the_real_zmp_out(case: Case) -> None:
    # the data say the whole robot accelerates 4 m/s^2 more forward: the ground wrench that this
    # needs has its ZMP ~ z_com * 4 / g behind the feet
    S = copied(case.samples)
    S["base_linear_acceleration"][:, 0] += 4.0
    rep = verify(case.prim, case.biped, S, dt=COARSE)
    bad = failed(rep)
    assert "stored.zmp_margin" in bad
    assert rep.checks["stored.zmp_margin"].worst < -50.0
    assert "stored.base_linear_acceleration" in bad  # no longer the derivative of the velocity


def test_primitive_played_too_fast_has_its_zmp_outside(case: Case) -> None:
    # the same polynomials on phases half as long: 4x the accelerations
    joints = PiecewiseBezier(case.prim.phase_times * 0.5, case.prim.joints.coefficients)
    fast = dataclasses.replace(case.prim, joints=joints)
    rep = verify(fast, case.biped, dt=5e-3)
    assert not rep.passed
    assert "zmp_margin" in failed(rep)
    assert rep.checks["zmp_margin"].worst < -50.0
    assert rep.min_zmp_margin == pytest.approx(rep.checks["zmp_margin"].worst / 1e3)
    assert any(f.startswith("zmp_margin: worst -") for f in rep.failures())


def test_sliding_stance_foot_is_rejected(case: Case) -> None:
    S = copied(case.samples)
    t = S["t"]
    S["base_position"][:, 0] += 0.005 * t / t[-1]  # the whole robot slides 5 mm forward
    rep = verify(case.prim, case.biped, S, dt=COARSE)
    c = rep.checks["stored.contact_slip_xy"]
    assert not c.passed
    assert c.worst == pytest.approx(5.0, rel=0.05)
    assert c.where == pytest.approx(t[-1])
    assert "vertex" in c.detail  # in post-swing the other foot's heel slides as well
    assert "stored.base_linear_velocity" in failed(rep)  # positions no longer match velocities


def test_sinking_robot_is_rejected(case: Case) -> None:
    S = copied(case.samples)
    S["base_position"][:, 2] -= 0.003
    bad = failed(verify(case.prim, case.biped, S, dt=COARSE))
    assert {"stored.penetration", "stored.contact_slip_z"} <= bad


def test_misplaced_edge_contact_slips(case: Case) -> None:
    # the declared toe-edge points 3 mm away from where the toe really is: the dense grid sees
    # the toe corners 3 mm off their places during pre-swing
    c0 = case.prim.contacts[0]
    moved = PhaseContact(c0.name, c0.other_vertices, c0.other_points + [0.003, 0.0, 0.0])
    prim = dataclasses.replace(case.prim, contacts=[moved, *case.prim.contacts[1:]])
    rep = verify(prim, case.biped, dt=5e-3)
    c = rep.checks["contact_slip_xy"]
    assert not c.passed
    assert c.worst == pytest.approx(3.0, abs=0.3)  # plus the toe's own (small) drift
    assert case.prim.other.value in c.detail


def test_stored_joint_past_its_limit(case: Case) -> None:
    S = copied(case.samples)
    j = 3
    S["joint_position"][100:110, j] = case.biped.limits.upper[j] + 0.01
    rep = verify(case.prim, case.biped, S, dt=COARSE)
    c = rep.checks["stored.joint_position"]
    assert not c.passed
    assert c.worst == pytest.approx(0.01, rel=1e-6)
    assert c.detail == case.biped.joint_names[j]


def test_bezier_coefficient_past_a_limit(case: Case) -> None:
    # raise an interior swing coefficient of the joint with the smallest range: mid-swing the
    # curve rises by > 1.2 x its range (Bernstein weight >= 0.27 for degree <= 8), while the
    # positions, velocities and accelerations at the phase ends are unchanged
    lim = case.biped.limits
    j = int(np.argmin(lim.upper - lim.lower))
    C = [c.copy() for c in case.prim.joints.coefficients]
    C[1][C[1].shape[0] // 2, j] += 4.5 * (lim.upper[j] - lim.lower[j])
    joints = PiecewiseBezier(case.prim.phase_times, tuple(C))
    rep = verify(dataclasses.replace(case.prim, joints=joints), case.biped, dt=5e-3)
    bad = failed(rep)
    assert "joint_position" in bad
    assert rep.checks["joint_position"].detail == case.biped.joint_names[j]
    assert "joint_continuity_position" not in bad and "joint_continuity_velocity" not in bad


def test_broken_phase_continuity(case: Case) -> None:
    C = [c.copy() for c in case.prim.joints.coefficients]
    C[1][0, 2] += 0.01  # position jump at the start of the swing
    joints = PiecewiseBezier(case.prim.phase_times, tuple(C))
    rep = verify(dataclasses.replace(case.prim, joints=joints), case.biped, dt=COARSE)
    c = rep.checks["joint_continuity_position"]
    assert not c.passed and c.worst == pytest.approx(0.01)
    assert c.where == pytest.approx(case.prim.phase_times[1])


def test_stored_torque_beyond_its_limit(case: Case) -> None:
    S = copied(case.samples)
    j = 2
    S["joint_torque"][50, j] = 1.1 * case.biped.limits.effort[j]
    bad = failed(verify(case.prim, case.biped, S, dt=COARSE))
    assert {"stored.joint_torque", "stored.torque_error"} <= bad


def test_torque_limit_on_the_dense_grid(case: Case) -> None:
    # a joint whose largest torque comes in single support (where the motion alone fixes the
    # torques: in double support the split would move load off a weakened joint), given half
    # of that torque as its limit
    tau = np.abs(case.samples["joint_torque"])
    single = np.array([len(o) == 0 for o in case.prim.other_force_at(case.samples["t"])[1]])
    peak_single, peak = tau[single].max(axis=0), tau.max(axis=0)
    usable = peak_single >= peak * (1 - 1e-9)
    j = int(np.argmax(np.where(usable, peak_single / case.biped.limits.effort, 0.0)))
    weak = copy.copy(case.biped)
    effort = case.biped.limits.effort.copy()
    effort[j] = peak_single[j] / 2.0
    weak.limits = dataclasses.replace(case.biped.limits, effort=effort)
    c = verify(case.prim, weak, dt=5e-3).checks["joint_torque"]
    assert not c.passed
    assert c.worst == pytest.approx(2.0, rel=0.02)
    assert c.detail == case.biped.joint_names[j]


def test_negative_normal_force_is_rejected(case: Case) -> None:
    # pre-swing: move 110 % of the stance foot's normal force, at its CoP, to the other foot; the
    # sum is unchanged, but the stance foot would have to pull on the floor
    S = copied(case.samples)
    m = phase_mask(case, "pre_swing")
    W = S[stance_key(case)][m]
    fz = W[:, 2] * 1.1
    cx, cy = -W[:, 4] / W[:, 2], W[:, 3] / W[:, 2]
    dW = np.column_stack([0 * fz, 0 * fz, fz, cy * fz, -cx * fz, 0 * fz])
    S[stance_key(case)][m] -= dW
    S[other_key(case)][m] += dW
    rep = verify(case.prim, case.biped, S, dt=COARSE)
    bad = failed(rep)
    assert "stored.normal_force" in bad
    assert rep.checks["stored.normal_force"].detail == case.prim.stance.value
    assert "stored.wrench_balance_force" not in bad
    assert "stored.wrench_balance_moment" not in bad


@pytest.mark.parametrize("pull, passes", [(0.5e-7, True), (2e-7, False)])
def test_normal_force_tolerance_scales_with_the_weight(case: Case, pull: float, passes: bool):
    # pre-swing: the stance foot pulls on the floor with `pull` x m g (its CoP kept, the
    # other foot takes the difference): within the standard's -1e-7 m g it passes, beyond fails
    S = copied(case.samples)
    m = phase_mask(case, "pre_swing")
    W = S[stance_key(case)][m]
    mg = case.biped.mass * case.biped.gravity
    fz = W[:, 2] + pull * mg
    cx, cy = -W[:, 4] / W[:, 2], W[:, 3] / W[:, 2]
    dW = np.column_stack([0 * fz, 0 * fz, fz, cy * fz, -cx * fz, 0 * fz])
    S[stance_key(case)][m] -= dW
    S[other_key(case)][m] += dW
    c = verify(case.prim, case.biped, S, dt=COARSE).checks["stored.normal_force"]
    assert c.worst == pytest.approx(-pull * mg, rel=1e-6)
    assert c.passed is passes


def test_cop_outside_the_foot_is_rejected(case: Case) -> None:
    # pre-swing: a 0.1 m forward CoP shift of the stance foot, compensated by the other foot (the
    # sum, hence the motion, is unchanged)
    S = copied(case.samples)
    m = phase_mask(case, "pre_swing")
    dM = np.zeros((m.sum(), 6))
    dM[:, 4] = -0.1 * S[stance_key(case)][m, 2]
    S[stance_key(case)][m] += dM
    S[other_key(case)][m] -= dM
    rep = verify(case.prim, case.biped, S, dt=COARSE)
    bad = failed(rep)
    assert {"stored.cop_margin", "stored.wrench_cone"} <= bad
    assert rep.checks["stored.cop_margin"].worst < -20.0
    assert "stored.wrench_balance_moment" not in bad


def test_yaw_moment_beyond_the_foot_is_rejected(case: Case) -> None:
    # single support: a yaw moment the sole cannot hold by friction; CoP and |F_t| untouched
    S = copied(case.samples)
    m = phase_mask(case, "swing")
    W = S[stance_key(case)]
    W[m, 5] += 2.0 * case.biped.friction * W[m, 2] * case.biped.foot.length
    rep = verify(case.prim, case.biped, S, dt=COARSE)
    bad = failed(rep)
    assert "stored.wrench_cone" in bad
    for name in ("stored.cop_margin", "stored.friction", "stored.normal_force"):
        assert name not in bad, name


def test_friction_beyond_the_cone_is_rejected(case: Case) -> None:
    S = copied(case.samples)
    m = phase_mask(case, "swing")
    S[stance_key(case)][m, 0] += 1.5 * case.biped.friction * S[stance_key(case)][m, 2]
    bad = failed(verify(case.prim, case.biped, S, dt=COARSE))
    assert {"stored.friction", "stored.wrench_cone"} <= bad


def test_load_on_the_airborne_foot_is_rejected(case: Case) -> None:
    S = copied(case.samples)
    m = phase_mask(case, "swing")
    share = 0.1 * S[stance_key(case)][m]
    S[stance_key(case)][m] -= share
    S[other_key(case)][m] += share
    bad = failed(verify(case.prim, case.biped, S, dt=COARSE))
    assert "stored.airborne_wrench" in bad
    assert "stored.wrench_balance_force" not in bad


def test_wrenches_not_summing_to_the_dynamics(case: Case) -> None:
    S = copied(case.samples)
    S[stance_key(case)][:, 2] *= 0.95
    bad = failed(verify(case.prim, case.biped, S, dt=COARSE))
    assert "stored.wrench_balance_force" in bad


def test_base_velocity_inconsistent_with_positions(case: Case) -> None:
    S = copied(case.samples)
    S["base_angular_velocity"] *= 1.5
    bad = failed(verify(case.prim, case.biped, S, dt=COARSE))
    assert "stored.base_angular_velocity" in bad


def test_non_finite_and_incomplete_samples(case: Case) -> None:
    S = copied(case.samples)
    S["com"][7, 1] = np.nan
    rep = verify(case.prim, case.biped, S, dt=COARSE)
    assert "stored.finite" in failed(rep)
    json.dumps(rep.to_dict(), allow_nan=False)  # still JSON-able
    S = copied(case.samples)
    S["t"][10] = S["t"][9]  # a repeated sample time
    assert "stored.time_grid" in failed(verify(case.prim, case.biped, S, dt=COARSE))
    del S["joint_acceleration"]
    with pytest.raises(ValueError, match="joint_acceleration"):
        verify(case.prim, case.biped, S, dt=COARSE)
