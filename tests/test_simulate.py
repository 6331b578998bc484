"""MuJoCo replay: the model against pinocchio, replays that pass, faults that are caught."""

from __future__ import annotations

import h5py
import mujoco
import numpy as np
import pinocchio as pin
import pytest

from problems import PROBLEMS, standing_samples
from wpsynth.cli import main
from wpsynth.library.store import write_primitives
from wpsynth.model.robot import Biped, Side, load_robot_from_hdf5
from wpsynth.replay import (
    SimulationParameters,
    build_sim_model,
    infer_contacts,
    replay,
    save_video,
    set_state,
)

SAMPLE_DT = 0.005


class _Passed:
    """Stand-in verification report for writing test files (the replay does not read it)."""

    passed = True

    def to_dict(self) -> dict:
        return {"passed": True}


@pytest.fixture(scope="session")
def tulip_samples(tulip, tulip_step):
    prim, _ = tulip_step
    return prim.sample(tulip, SAMPLE_DT)


@pytest.fixture(scope="session")
def talos_samples(talos, talos_step):
    prim, _ = talos_step
    return prim.sample(talos, SAMPLE_DT)


@pytest.mark.parametrize("robot", ["tulip", "talos"])
def test_model_matches_pinocchio(robot, request):
    biped: Biped = request.getfixturevalue(robot)
    sim = build_sim_model(biped)
    m = sim.model
    d = mujoco.MjData(m)
    # joint order: qpos columns of the hinges are the biped's joint order, one actuator each
    hinges = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(1, m.njnt)]
    assert hinges == biped.joint_names, f"{robot=}"
    assert m.nu == biped.n_joints and m.nv == 6 + biped.n_joints, f"{robot=}"
    assert np.array_equal(sim.qpos_adr, 7 + np.arange(biped.n_joints)), f"{robot=}"
    # mass (locked joints welded: the reduced model's mass, no extra DoF)
    err = abs(m.body_mass.sum() - biped.mass)
    assert err < 1e-9, f"{robot=} quantity=mass {err=}"
    # CoM at the nominal posture
    q = biped.standing_base_on_soles(biped.nominal_joints)
    set_state(sim, d, q[:3], q[3:7], q[7:])
    mujoco.mj_forward(m, d)
    data = biped.model.createData()
    err = np.abs(d.subtree_com[0] - pin.centerOfMass(biped.model, data, q)).max()
    assert err < 1e-9, f"{robot=} quantity=nominal CoM {err=}"
    # sole frames and CoM at seeded random configurations
    rng = np.random.default_rng(1)
    for _ in range(5):
        qj = rng.uniform(biped.limits.lower, biped.limits.upper)
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        qq = biped.configuration(qj, rng.normal(size=3), quat)
        set_state(sim, d, qq[:3], qq[3:7], qq[7:])
        mujoco.mj_forward(m, d)
        pin.framesForwardKinematics(biped.model, data, qq)
        for s in Side:
            oMs = data.oMf[biped.sole_frame_ids[s]]
            sid = sim.sole_site_ids[s]
            err = max(
                np.abs(d.site_xpos[sid] - oMs.translation).max(),
                np.abs(d.site_xmat[sid].reshape(3, 3) - oMs.rotation).max(),
            )
            assert err < 1e-9, f"{robot=} quantity={s.value} sole placement {err=}"
        err = np.abs(d.subtree_com[0] - pin.centerOfMass(biped.model, data, qq)).max()
        assert err < 1e-9, f"{robot=} quantity=random CoM {err=}"


def _stand_samples(tulip: Biped) -> dict:
    """0.5 s of standing still on the nominal posture, torques from pinocchio statics (the
    weight shared by both soles, :func:`problems.standing_samples`)."""
    return standing_samples(tulip)


def test_static_stand_carries_the_weight(tulip):
    """Standing still: ground reaction = weight, CoP under the CoM, no slip, no fall."""
    samples = _stand_samples(tulip)
    mg = tulip.mass * tulip.gravity
    c = infer_contacts(tulip, samples)
    assert c.flat.all(), "both soles of the standing posture should be flat-loaded"
    rep = replay(tulip, samples, name="stand")
    assert rep.passed, rep.summary()
    half = len(rep.trace.t) // 2
    fz = rep.trace.foot_force[half:, :, 2].sum(axis=1)
    assert np.abs(fz / mg - 1.0).max() < 0.01, f"ground reaction {fz.min()}..{fz.max()} N"
    err = np.abs(rep.trace.cop[half:] - samples["zmp"][0]).max()
    assert err < 2e-3, f"CoP {err=} m from the CoM projection"


@pytest.mark.slow
def test_video_is_written(tmp_path, tulip):
    sim = build_sim_model(tulip)
    rep = replay(tulip, _stand_samples(tulip), name="stand", sim=sim)
    out = tmp_path / "stand.gif"
    how = save_video(sim, rep, out, fps=10, size=(160, 120))
    assert how in ("mujoco", "matplotlib")
    assert out.read_bytes()[:6] in (b"GIF89a", b"GIF87a"), f"{how=}"


@pytest.mark.parametrize("robot", ["tulip", pytest.param("talos", marks=pytest.mark.slow)])
def test_replay_of_a_step_passes(robot, request):
    biped: Biped = request.getfixturevalue(robot)
    samples = request.getfixturevalue(f"{robot}_samples")
    rep = replay(biped, samples, name=f"{robot} step")
    assert rep.passed, rep.summary()
    assert not rep.fell and rep.simulated == pytest.approx(rep.duration)
    # the CoP was actually checked, and lift/slip evaluated on flat-loaded soles
    for name in ("cop_outside_support", "sole_lift", "sole_slip"):
        assert np.isfinite(rep.criterion(name).worst), f"{robot=} {name} never evaluated"
    d = rep.to_dict()
    assert d["passed"] and set(d["criteria"]) >= {"sole_slip", "final_base_error"}
    assert "PASSED" in rep.summary()


def test_replay_detects_a_base_started_too_high(tulip, tulip_samples):
    rep = replay(tulip, tulip_samples, name="dropped", base_offset=np.array([0.0, 0.0, 0.05]))
    assert not rep.passed, rep.summary()
    lift = rep.criterion("sole_lift")
    assert not lift.passed and lift.worst > 0.04 and lift.time < 0.01, rep.summary()


def test_replay_detects_missing_torques(tulip, tulip_samples):
    broken = dict(tulip_samples, joint_torque=np.zeros_like(tulip_samples["joint_torque"]))
    params = SimulationParameters(kp_per_kg=0.5, kd_per_kg=0.05)
    rep = replay(tulip, broken, name="limp", params=params)
    assert not rep.passed and rep.fell, rep.summary()
    assert "FAILED" in rep.summary() and rep.failures()


def _yaw_shift(samples: dict, yaw: float, shift: np.ndarray) -> dict:
    """The same motion seen from another world frame: rotated by ``yaw`` and moved by ``shift``
    (the placement the walk module applies to every primitive)."""
    from wpsynth.walk.walk import to_world

    return to_world(samples, pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, yaw), shift))


@pytest.mark.slow
def test_gait_file_replays_through_the_cli(tmp_path, tulip, tulip_step, tulip_samples, capsys):
    """A walk (samples not in a sole frame) of an older file, under /gaits, is replayed."""
    prim, _ = tulip_step
    path = tmp_path / "gait.h5"
    write_primitives(path, tulip, [(prim, tulip_samples, _Passed())])
    gait = _yaw_shift(tulip_samples, 0.4, np.array([1.5, -0.7, 0.0]))
    with h5py.File(path, "a") as f:
        g = f.create_group("gaits/walk/samples")
        for k, v in gait.items():
            g.create_dataset(k, data=v)
    biped = load_robot_from_hdf5(path)
    assert main(["simulate", str(path)]) == 0
    out = capsys.readouterr().out
    assert "walk walk: PASSED" in out and "1 of 1 replays passed" in out
    # the replay really happened away from the origin
    rep = replay(biped, gait, name="walk")
    assert np.linalg.norm(rep.trace.base_position[0, :2]) > 1.0 and rep.passed, rep.summary()


def test_cli_bad_input(tmp_path, capsys):
    assert main(["simulate", str(tmp_path / "missing.h5")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "missing.h5" in err[0]


@pytest.mark.parametrize("robot", ["tulip", "talos"])
def test_damping_armature_is_in_the_mass_matrix(robot, request):
    """Euler: the mass matrix the contact solver sees is pinocchio's (CRBA) plus ``h Kd`` on
    every actuated joint, the implicit damping of the PD loop (implicitfast: pinocchio's alone).
    """
    biped: Biped = request.getfixturevalue(robot)
    rng = np.random.default_rng(3)
    qj = rng.uniform(biped.limits.lower, biped.limits.upper)
    qq = biped.configuration(qj, np.array([0.1, -0.2, 0.8]), np.array([0.1, 0.2, -0.1, 0.97]))
    qq[3:7] /= np.linalg.norm(qq[3:7])
    M_pin = pin.crba(biped.model, biped.model.createData(), qq)
    M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
    for integrator, dt in (("Euler", 0.0005), ("Euler", 0.001), ("implicitfast", 0.0005)):
        sim = build_sim_model(biped, SimulationParameters(timestep=dt, integrator=integrator))
        m, d = sim.model, mujoco.MjData(sim.model)
        set_state(sim, d, qq[:3], qq[3:7], qq[7:])
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        col = np.zeros(m.nv)
        for i in range(m.nv):  # column by column: M e_i
            mujoco.mj_mulM(m, d, col, np.ascontiguousarray(np.eye(m.nv)[i]))
            M[:, i] = col
        kd = SimulationParameters().kd_per_kg * biped.mass  # [N m s/rad]
        arm = dt * kd if integrator == "Euler" else 0.0
        # pinocchio's free-flyer velocity is (v local, w local), MuJoCo's (v world, w local):
        # compare the joint block and the joint-joint coupling only
        err = np.abs(M[6:, 6:] - (M_pin[6:, 6:] + arm * np.eye(biped.n_joints))).max()
        assert err < 1e-8 * max(1.0, np.abs(M_pin).max()), f"{robot=} {integrator=} {dt=} {err=}"


@pytest.mark.slow
def test_loaded_sole_sticks_at_1ms(tulip, tulip_samples):
    """Coulomb friction: a flat-loaded sole far inside its friction cone does not move. Under
    the default Euler scheme the stance sole of a step replayed at 1 ms stays within 0.3 mm;
    MuJoCo's implicitfast (damping applied after the contact solve) lets it drift further.
    """
    reps = {
        integ: replay(
            tulip,
            tulip_samples,
            name=integ,
            params=SimulationParameters(timestep=0.001, integrator=integ),
        )
        for integ in ("Euler", "implicitfast")
    }
    euler, old = (reps[k].criterion("sole_slip").worst for k in ("Euler", "implicitfast"))
    assert euler < 0.3e-3, reps["Euler"].summary()
    assert old > 2 * euler, f"{euler=} {old=}"
    assert reps["Euler"].passed, reps["Euler"].summary()


def test_a_link_without_inertia_gets_the_floor_and_nothing_else_changes():
    """iCub's URDF gives r_hip_1 0.754 kg and a zero inertia tensor, which MuJoCo refuses: the
    replay floors its principal moments at MIN_PRINCIPAL_INERTIA (eigenvalues by numpy), keeps
    its principal axes, and leaves a positive-definite inertia exactly as it was; the iCub model
    compiles and its total mass is pinocchio's.
    """
    from wpsynth.model.robot import load_robot
    from wpsynth.replay.mjcf import MIN_PRINCIPAL_INERTIA, positive_inertia

    inertia = np.diag([3.5e-4, 4.7e-4, 5.1e-4])
    R = pin.rpy.rpyToMatrix(0.3, -0.2, 0.9)
    assert np.array_equal(positive_inertia(R @ inertia @ R.T), R @ inertia @ R.T)
    J = positive_inertia(R @ np.diag([0.0, 2e-4, 2e-4]) @ R.T)
    assert np.allclose(np.linalg.eigvalsh(J), [MIN_PRINCIPAL_INERTIA, 2e-4, 2e-4], atol=1e-15)
    assert np.allclose(J @ R[:, 1], 2e-4 * R[:, 1], atol=1e-15)  # the axes are kept
    assert np.allclose(positive_inertia(np.zeros((3, 3))), MIN_PRINCIPAL_INERTIA * np.eye(3))
    icub = load_robot(PROBLEMS / "icub" / "robot.toml")
    sim = build_sim_model(icub)
    assert abs(sim.model.body_mass.sum() - icub.mass) < 1e-9
