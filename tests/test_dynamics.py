"""Tests of wpsynth.model.dynamics (CasADi RNEA and kinematics) against pinocchio, state by state.

Besides the two shipped robots, a "twisted" TULip is used: every joint origin gets a rotation,
several joint axes become unaligned (``JointModelRevoluteUnaligned``) and the sole frames are
rotated in their parent link. The shipped robots have axis-aligned joints with rotation-free
joint placements, so this variant is the one that exercises the rotation bookkeeping.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterable
from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
from conftest import TULIP_URDF, tulip_toml_text

from wpsynth.model.dynamics import SymbolicBiped
from wpsynth.model.robot import Biped, Side, load_robot
from wpsynth.model.zmp import zmp_from_wrench, zmp_pinocchio

N_STATES = 20
TOL = 1e-8
TOL_ROOTED = 1e-9
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
LOCAL = pin.ReferenceFrame.LOCAL
DYN_ROBOTS = ("tulip", "talos", "twisted")


# ---------------------------------------------------------------------------------------------
# fixtures
# ---------------------------------------------------------------------------------------------
def _twist_urdf(src: Path, dst: Path, seed: int, unaligned: bool) -> None:
    """TULip URDF with a random rotation in every joint origin (the sole joints included);
    with ``unaligned``, every other revolute axis becomes a random unit vector and one is
    negated (pinocchio parses both as ``JointModelRevoluteUnaligned``)."""
    rng = np.random.default_rng(seed)
    tree = ET.parse(src)
    revolute = 0
    for j in tree.getroot().findall("joint"):
        origin = j.find("origin")
        if origin is None:
            origin = ET.SubElement(j, "origin", xyz="0 0 0")
        origin.set("rpy", " ".join(repr(float(x)) for x in rng.uniform(-0.6, 0.6, 3)))
        if j.get("type") == "revolute":
            revolute += 1
            if unaligned and revolute % 2 == 0:
                axis = rng.normal(size=3)
                axis /= np.linalg.norm(axis)
                j.find("axis").set("xyz", " ".join(repr(float(x)) for x in axis))
            elif unaligned and revolute == 1:
                j.find("axis").set("xyz", "0 0 -1")
    tree.write(dst)


def _twisted_biped(d: Path, name: str, unaligned: bool) -> Biped:
    urdf = d / f"{name}.urdf"
    _twist_urdf(TULIP_URDF, urdf, seed=11, unaligned=unaligned)
    text = tulip_toml_text().replace(TULIP_URDF.as_posix(), str(urdf))
    (d / f"{name}.toml").write_text(text.replace('name = "tulip"', f'name = "{name}"', 1))
    return load_robot(d / f"{name}.toml")


@pytest.fixture(scope="session")
def sym_twisted(tmp_path_factory: pytest.TempPathFactory) -> SymbolicBiped:
    """The twisted TULip: rotated joint origins and sole frames; joint axes still along x, y
    or z."""
    b = _twisted_biped(tmp_path_factory.mktemp("twisted"), "twisted", unaligned=False)
    rotated = [
        j
        for j in range(2, b.model.njoints)
        if not np.allclose(b.model.jointPlacements[j].rotation, np.eye(3))
    ]
    assert len(rotated) == b.n_joints, f"twisted model: only joints {rotated} rotated"
    return SymbolicBiped(b)


@pytest.fixture(scope="module", params=DYN_ROBOTS)
def dsym(request: pytest.FixtureRequest) -> SymbolicBiped:
    return request.getfixturevalue(f"sym_{request.param}")


@pytest.fixture(scope="module")
def states(dsym: SymbolicBiped) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    return random_states(dsym.biped, N_STATES, seed=1234)


def random_states(biped: Biped, n: int, seed: int) -> list[tuple[np.ndarray, ...]]:
    """Seeded (q, v, a): q uniform in the joint limits, base position in [-1, 1]^3 and a random
    unit quaternion; v, a ~ N(0, 1)."""
    model = biped.model
    lo, hi = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
    lo[:7], hi[:7] = -1.0, 1.0
    pin.seed(seed)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q = pin.randomConfiguration(model, lo, hi)
        assert abs(np.linalg.norm(q[3:7]) - 1.0) < 1e-12
        out.append((q, rng.normal(size=model.nv), rng.normal(size=model.nv)))
    return out


def _np(x) -> np.ndarray:
    return np.array(x, dtype=float).ravel()


def _err(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a, float) - np.asarray(b, float))))


def _rel_err(a, b) -> float:
    """Max abs error, relative to max(1, |b|_inf) (torques of Talos reach ~1e3)."""
    b = np.asarray(b, float)
    return _err(a, b) / max(1.0, float(np.max(np.abs(b))))


def _sole_frames(b: Biped) -> list[str]:
    return [b.sole_frame_names[Side.LEFT], b.sole_frame_names[Side.RIGHT]]


def _fext(model: pin.Model, data: pin.Data, q, wrenches: Iterable[tuple[int, np.ndarray]]) -> list:
    """pinocchio fext (local joint frames) of (joint id, world wrench about the origin) pairs;
    the wrenches on one joint add up."""
    pin.forwardKinematics(model, data, q)
    fext = [pin.Force.Zero() for _ in range(model.njoints)]
    for jid, w in wrenches:
        fext[jid] = fext[jid] + data.oMi[jid].actInv(pin.Force(w))
    return fext


def _tau_error(
    sym: SymbolicBiped, frames: list[str], states, draw: Callable[[], list[np.ndarray]]
) -> float:
    """Largest relative error, over ``states``, of ``sym``'s inverse dynamics with the world
    wrenches ``draw()`` (one per frame, drawn anew for each state) at ``frames`` against
    pinocchio's RNEA with them as external forces on the frames' joints."""
    model = sym.model
    data = model.createData()
    fun = sym.inverse_dynamics_fun(frames)
    jids = [model.frames[model.getFrameId(f)].parentJoint for f in frames]
    worst = 0.0
    for q, v, a in states:
        ws = draw()
        tau = _np(fun(q, v, a, *ws))
        ref = pin.rnea(model, data, q, v, a, _fext(model, data, q, zip(jids, ws, strict=True)))
        worst = max(worst, _rel_err(tau, ref))
    return worst


# ---------------------------------------------------------------------------------------------
# inverse dynamics
# ---------------------------------------------------------------------------------------------
def test_inverse_dynamics_matches_rnea(dsym: SymbolicBiped, states) -> None:
    robot = dsym.biped.name
    zero = np.zeros(6)
    worst = _tau_error(dsym, _sole_frames(dsym.biped), states, lambda: [zero, zero])
    assert worst < TOL, f"{robot=} quantity='tau (no contact)' err={worst}"


def test_inverse_dynamics_with_contact_wrenches(dsym: SymbolicBiped, states) -> None:
    robot = dsym.biped.name
    frames = _sole_frames(dsym.biped)
    rng = np.random.default_rng(7)

    def draw() -> list[np.ndarray]:
        return [np.concatenate([rng.normal(0, 50, 3), rng.normal(0, 10, 3)]) for _ in frames]

    worst = _tau_error(dsym, frames, states, draw)
    assert worst < TOL, f"{robot=} quantity='tau (sole wrenches)' err={worst}"


def test_inverse_dynamics_two_wrenches_on_one_body(dsym: SymbolicBiped, states) -> None:
    """Two contact frames on the same joint: their wrenches add up."""
    b, model = dsym.biped, dsym.model
    robot = b.name
    sole = b.sole_frame_names[Side.LEFT]
    jid = model.frames[model.getFrameId(sole)].parentJoint
    other = next(f.name for f in model.frames if f.parentJoint == jid and f.name != sole)
    rng = np.random.default_rng(8)

    def draw() -> list[np.ndarray]:
        return [rng.normal(0, 20, 6), rng.normal(0, 20, 6)]

    worst = _tau_error(dsym, [sole, other], states[:5], draw)
    assert worst < TOL, f"{robot=} quantity='tau (2 wrenches, 1 body)' err={worst}"


def test_inverse_dynamics_static_balance(sym: SymbolicBiped) -> None:
    """Standing still with the weight carried at the CoM: zero base residual (hand balance)."""
    b, model = sym.biped, sym.model
    robot = b.name
    data = model.createData()
    q = b.standing_base_on_soles(b.nominal_joints)
    com = pin.centerOfMass(model, data, q)
    weight = b.mass * b.gravity
    # world wrench about the origin of a vertical force m g through the CoM, all on the left foot
    f = np.array([0.0, 0.0, weight])
    w = np.concatenate([f, np.cross(com, f)])
    fun = sym.inverse_dynamics_fun(_sole_frames(b))
    zero_v = np.zeros(model.nv)
    tau = _np(fun(q, zero_v, zero_v, w, np.zeros(6)))
    err = float(np.max(np.abs(tau[:6])))
    assert err < 1e-9 * weight, f"{robot=} quantity='static base residual' {err=}"


# ---------------------------------------------------------------------------------------------
# centroidal quantities, ground wrench, ZMP
# ---------------------------------------------------------------------------------------------
def test_centroidal_matches_pinocchio(dsym: SymbolicBiped, states) -> None:
    b, model = dsym.biped, dsym.model
    robot = b.name
    data = model.createData()
    fun = dsym.centroidal_fun()
    worst: dict[str, float] = {}
    for q, v, a in states:
        com, P, H, dP, dH = (_np(x) for x in fun(q, v, a))
        dhg = pin.computeCentroidalMomentumTimeVariation(model, data, q, v, a)
        hg = data.hg
        c = np.array(data.com[0])
        ref = {
            "com": c,
            "P": hg.linear,
            "H": hg.angular + np.cross(c, hg.linear),
            "dP": dhg.linear,
            "dH": dhg.angular + np.cross(c, dhg.linear),
        }
        got = {"com": com, "P": P, "H": H, "dP": dP, "dH": dH}
        for k in ref:
            worst[k] = max(worst.get(k, 0.0), _rel_err(got[k], ref[k]))
    for quantity, err in worst.items():
        assert err < TOL, f"{robot=} {quantity=} {err=}"


def test_ground_wrench_matches_rnea_root(dsym: SymbolicBiped, states) -> None:
    b, model = dsym.biped, dsym.model
    robot = b.name
    data = model.createData()
    fun = dsym.ground_wrench_fun()
    worst_f = worst_m = 0.0
    for q, v, a in states:
        force, moment = (_np(x) for x in fun(q, v, a))
        tau = pin.rnea(model, data, q, v, a)
        pin.forwardKinematics(model, data, q)
        w = data.oMi[1].act(pin.Force(tau[:6]))
        worst_f = max(worst_f, _rel_err(force, w.linear))
        worst_m = max(worst_m, _rel_err(moment, w.angular))
    assert worst_f < TOL, f"{robot=} quantity='ground force' err={worst_f}"
    assert worst_m < TOL, f"{robot=} quantity='ground moment' err={worst_m}"


def test_ground_wrench_at_rest_is_weight(sym: SymbolicBiped) -> None:
    b = sym.biped
    robot = b.name
    q = b.standing_base_on_soles(b.nominal_joints)
    zero = np.zeros(sym.nv)
    force, moment = (_np(x) for x in sym.ground_wrench_fun()(q, zero, zero))
    com = pin.centerOfMass(sym.model, sym.model.createData(), q)
    weight = b.mass * b.gravity
    assert _err(force, [0, 0, weight]) < 1e-9, f"{robot=} quantity='static force' {force=}"
    ref_m = np.cross(com, [0, 0, weight])
    assert _err(moment, ref_m) < 1e-9, f"{robot=} quantity='static moment' {moment=}"


def test_zmp_from_ground_wrench_matches_zmp_pinocchio(dsym: SymbolicBiped) -> None:
    b, model = dsym.biped, dsym.model
    robot = b.name
    data = model.createData()
    fun = dsym.ground_wrench_fun()
    weight = b.mass * b.gravity
    checked, worst = 0, 0.0
    for q, v, a in random_states(b, 3 * N_STATES, seed=99):
        force, moment = (_np(x) for x in fun(q, v, a))
        if force[2] < 0.2 * weight:  # ZMP ill-defined for a small vertical force
            continue
        zmp = np.asarray(zmp_from_wrench(force, moment))
        hand = np.array([-moment[1] / force[2], moment[0] / force[2]])
        ref = zmp_pinocchio(model, data, q, v, a)
        worst = max(worst, _err(zmp, ref), _err(hand, ref))
        checked += 1
    assert checked >= N_STATES, f"{robot=} only {checked} states with F_z >= 0.2 m g"
    assert worst < TOL, f"{robot=} quantity='zmp' err={worst}"


# ---------------------------------------------------------------------------------------------
# kinematics
# ---------------------------------------------------------------------------------------------
def _test_frames(model: pin.Model, b: Biped) -> list[str]:
    """Sole frames, plus a few frames with a rotated placement and the last frame."""
    names = _sole_frames(b)
    rotated = [
        f.name
        for f in model.frames
        if not np.allclose(f.placement.rotation, np.eye(3)) and f.name not in names
    ]
    names += rotated[:: max(1, len(rotated) // 4)][:4]
    if model.frames[model.nframes - 1].name not in names:
        names.append(model.frames[model.nframes - 1].name)
    return names


def test_frame_placement_matches_pinocchio(dsym: SymbolicBiped, states) -> None:
    b, model = dsym.biped, dsym.model
    robot = b.name
    data = model.createData()
    frames = _test_frames(model, b)
    funs = {f: dsym.frame_placement_fun(f) for f in frames}
    worst = {f: 0.0 for f in frames}
    for q, _, _ in states:
        pin.framesForwardKinematics(model, data, q)
        for f, fun in funs.items():
            p, R = (np.array(x) for x in fun(q))
            M = data.oMf[model.getFrameId(f)]
            worst[f] = max(worst[f], _err(p.ravel(), M.translation), _err(R, M.rotation))
    for frame, err in worst.items():
        assert err < TOL, f"{robot=} quantity='placement' {frame=} {err=}"


def _points(b: Biped, side: Side) -> dict[str, np.ndarray]:
    toe = b.foot.vertices(side)[1]
    heel = b.foot.vertices(side)[3]
    return {
        "toe_corner": np.array([toe[0], toe[1], 0.0]),
        "heel_corner": np.array([heel[0], heel[1], 0.0]),
        "offset": np.array([0.03, -0.02, 0.05]),
    }


@pytest.mark.parametrize("side", list(Side))
def test_point_kinematics_matches_pinocchio(dsym: SymbolicBiped, states, side: Side) -> None:
    b, model = dsym.biped, dsym.model
    robot = b.name
    data = model.createData()
    frame = b.sole_frame_names[side]
    fr = model.frames[model.getFrameId(frame)]
    jid = fr.parentJoint
    for label, point in _points(b, side).items():
        fun = dsym.point_kinematics_fun(frame, point, f"pk_{label}")
        placement = fr.placement * pin.SE3(np.eye(3), point)  # joint -> point frame
        worst = {"position": 0.0, "velocity": 0.0, "acceleration": 0.0}
        for q, v, a in states:
            pos, vel, acc = (_np(x) for x in fun(q, v, a))
            pin.forwardKinematics(model, data, q, v, a)
            ref_p = (data.oMi[jid] * placement).translation
            ref_v = pin.getFrameVelocity(model, data, jid, placement, LWA).linear
            ref_a = pin.getFrameClassicalAcceleration(model, data, jid, placement, LWA).linear
            worst["position"] = max(worst["position"], _err(pos, ref_p))
            worst["velocity"] = max(worst["velocity"], _err(vel, ref_v))
            worst["acceleration"] = max(worst["acceleration"], _rel_err(acc, ref_a))
        for quantity, err in worst.items():
            assert err < TOL, f"{robot=} {side=} point={label} {quantity=} {err=}"


def test_point_kinematics_by_finite_differences(dsym: SymbolicBiped) -> None:
    """velocity = d position/dt and acceleration = d velocity/dt along the path
    q(t) = integrate(q0, [v_b t, v_j t + a_j t^2/2]), v(t) = [v_b, v_j + a_j t] (constant base
    twist, so the base acceleration is 0): independent of pinocchio's frame algorithms."""
    b, model = dsym.biped, dsym.model
    robot = b.name
    side = Side.RIGHT
    point = _points(b, side)["toe_corner"]
    fun = dsym.point_kinematics_fun(b.sole_frame_names[side], point, "pk_fd")
    h = 1e-5
    worst_v = worst_a = 0.0
    for q0, v0, a0 in random_states(b, 5, seed=5):
        a = a0.copy()
        a[:6] = 0.0

        def at(t, q0=q0, v0=v0, a=a):
            qt = pin.integrate(model, q0, v0 * t + 0.5 * a * t * t)
            return [_np(x) for x in fun(qt, v0 + a * t, a)]

        p_m, v_m, _ = at(-h)
        p_p, v_p, _ = at(h)
        _, vel, acc = at(0.0)
        worst_v = max(worst_v, _rel_err((p_p - p_m) / (2 * h), vel))
        worst_a = max(worst_a, _rel_err((v_p - v_m) / (2 * h), acc))
    assert worst_v < 1e-6, f"{robot=} quantity='velocity vs fd' err={worst_v}"
    assert worst_a < 1e-6, f"{robot=} quantity='acceleration vs fd' err={worst_a}"


# ---------------------------------------------------------------------------------------------
# stance-rooted kinematics
# ---------------------------------------------------------------------------------------------
def _rooted_fun(sym: SymbolicBiped, side: Side) -> ca.Function:
    n = sym.n
    R, p = ca.SX.sym("R", 3, 3), ca.SX.sym("p", 3)
    qj, vj, aj = ca.SX.sym("qj", n), ca.SX.sym("vj", n), ca.SX.sym("aj", n)
    out = sym.stance_rooted(side, R, p, qj, vj, aj)
    return ca.Function(f"rooted_{side.value}", [R, p, qj, vj, aj], list(out))


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    return pin.Quaternion(quat[3], *quat[:3]).toRotationMatrix()


def _full_state(R_b, p_b, v_b, a_b, qj, vj, aj):
    quat = pin.Quaternion(np.asarray(R_b)).coeffs()
    q = np.concatenate([_np(p_b), quat, qj])
    return q, np.concatenate([_np(v_b), vj]), np.concatenate([_np(a_b), aj])


@pytest.mark.parametrize("side", list(Side))
def test_stance_rooted_fixes_the_sole(dsym: SymbolicBiped, side: Side) -> None:
    b, model = dsym.biped, dsym.model
    robot = b.name
    data = model.createData()
    fun = _rooted_fun(dsym, side)
    fid = b.sole_frame_ids[side]
    rng = np.random.default_rng(21 + (side is Side.RIGHT))
    worst = {"placement": 0.0, "velocity": 0.0, "acceleration": 0.0, "R_base orthonormal": 0.0}
    for k in range(N_STATES):
        R = np.eye(3) if k == 0 else _random_rotation(rng)
        p = np.zeros(3) if k == 0 else rng.uniform(-1, 1, 3)
        qj = rng.uniform(b.limits.lower, b.limits.upper)
        vj, aj = rng.normal(size=b.n_joints), rng.normal(size=b.n_joints)
        R_b, p_b, v_b, a_b = (np.array(x) for x in fun(R, p, qj, vj, aj))
        worst["R_base orthonormal"] = max(worst["R_base orthonormal"], _err(R_b.T @ R_b, np.eye(3)))
        q, v, a = _full_state(R_b, p_b, v_b, a_b, qj, vj, aj)
        pin.forwardKinematics(model, data, q, v, a)
        pin.updateFramePlacements(model, data)
        M = data.oMf[fid]
        worst["placement"] = max(worst["placement"], _err(M.rotation, R), _err(M.translation, p))
        worst["velocity"] = max(
            worst["velocity"], float(np.max(np.abs(pin.getFrameVelocity(model, data, fid, LOCAL))))
        )
        worst["acceleration"] = max(
            worst["acceleration"],
            float(np.max(np.abs(pin.getFrameAcceleration(model, data, fid, LOCAL)))),
        )
    for quantity, err in worst.items():
        assert err < TOL_ROOTED, f"{robot=} {side=} {quantity=} {err=}"


def test_rooted_state_helpers_match_pinocchio(dsym: SymbolicBiped) -> None:
    """rooted_state + frame_kinematics / com_and_momentum_rate / rooted_inverse_dynamics /
    total_wrench (the building blocks of the NLPs) against pinocchio at the rooted state."""
    b, model = dsym.biped, dsym.model
    robot = b.name
    data = model.createData()
    n = b.n_joints
    stance = Side.LEFT
    qj, vj, aj = ca.SX.sym("qj", n), ca.SX.sym("vj", n), ca.SX.sym("aj", n)
    wl, wr = ca.SX.sym("wl", 6), ca.SX.sym("wr", 6)
    st = dsym.rooted_state(stance, qj, vj, aj)
    other_fid = b.sole_frame_ids[stance.other]
    point = _points(b, stance.other)["toe_corner"]
    pos, vel, acc, R_o = dsym.frame_kinematics(st, other_fid, point)
    com, h, dh = dsym.com_and_momentum_rate(st)
    base_res, tau_j = dsym.rooted_inverse_dynamics(st, qj, {Side.LEFT: wl, Side.RIGHT: wr})
    w_tot = dsym.total_wrench(st, qj)
    fun = ca.Function(
        "rooted_all",
        [qj, vj, aj, wl, wr],
        [
            st.R_base,
            st.p_base,
            st.v_base,
            st.a_base,
            pos,
            vel,
            acc,
            R_o,
            com,
            h,
            dh,
            base_res,
            tau_j,
            w_tot,
        ],
    )
    rng = np.random.default_rng(31)
    fr = model.frames[other_fid]
    placement = fr.placement * pin.SE3(np.eye(3), point)
    worst: dict[str, float] = {}

    def upd(k: str, e: float) -> None:
        worst[k] = max(worst.get(k, 0.0), e)

    for _ in range(10):
        qjv = rng.uniform(b.limits.lower, b.limits.upper)
        vjv, ajv = rng.normal(size=n), rng.normal(size=n)
        wlv, wrv = rng.normal(0, 30, 6), rng.normal(0, 30, 6)
        out = [np.array(x) for x in fun(qjv, vjv, ajv, wlv, wrv)]
        R_b, p_b, v_b, a_b, pos_v, vel_v, acc_v, R_ov, com_v, h_v, dh_v, res_v, tau_v, w_v = out
        q, v, a = _full_state(R_b, p_b, v_b, a_b, qjv, vjv, ajv)
        pin.forwardKinematics(model, data, q, v, a)
        pin.updateFramePlacements(model, data)
        M_stance = data.oMf[b.sole_frame_ids[stance]]
        upd("stance sole at origin", _err(M_stance.homogeneous, np.eye(4)))
        jid = fr.parentJoint
        upd("point position", _err(pos_v.ravel(), (data.oMi[jid] * placement).translation))
        upd(
            "point velocity",
            _err(vel_v.ravel(), pin.getFrameVelocity(model, data, jid, placement, LWA).linear),
        )
        upd(
            "point acceleration",
            _rel_err(
                acc_v.ravel(),
                pin.getFrameClassicalAcceleration(model, data, jid, placement, LWA).linear,
            ),
        )
        upd("other sole rotation", _err(R_ov, data.oMf[other_fid].rotation))
        dhg = pin.computeCentroidalMomentumTimeVariation(model, data, q, v, a)
        c = np.array(data.com[0])
        upd("com", _err(com_v.ravel(), c))
        h_ref = np.concatenate([data.hg.linear, data.hg.angular + np.cross(c, data.hg.linear)])
        dh_ref = np.concatenate([dhg.linear, dhg.angular + np.cross(c, dhg.linear)])
        upd("momentum", _rel_err(h_v.ravel(), h_ref))
        upd("momentum rate", _rel_err(dh_v.ravel(), dh_ref))
        ext = [
            (model.frames[b.sole_frame_ids[s]].parentJoint, w)
            for s, w in ((Side.LEFT, wlv), (Side.RIGHT, wrv))
        ]
        tau_ref = pin.rnea(model, data, q, v, a, _fext(model, data, q, ext))
        upd(
            "rooted inverse dynamics",
            _rel_err(np.concatenate([res_v.ravel(), tau_v.ravel()]), tau_ref),
        )
        tau0 = pin.rnea(model, data, q, v, a)
        pin.forwardKinematics(model, data, q)
        w_ref = data.oMi[1].act(pin.Force(tau0[:6])).vector
        upd("total wrench", _rel_err(w_v.ravel(), w_ref))
    for quantity, err in worst.items():
        assert err < TOL, f"{robot=} {quantity=} {err=}"


# ---------------------------------------------------------------------------------------------
# unaligned joint axes
# ---------------------------------------------------------------------------------------------
def test_unaligned_axes_match_rnea(tmp_path: Path) -> None:
    b = _twisted_biped(tmp_path, "unaligned", unaligned=True)
    model = b.model
    shorts = {model.joints[j].shortname() for j in range(2, model.njoints)}
    assert "JointModelRevoluteUnaligned" in shorts, f"{shorts=}"
    rng = np.random.default_rng(3)
    states = random_states(b, 5, seed=3)

    def draw() -> list[np.ndarray]:
        return [rng.normal(0, 20, 6), rng.normal(0, 20, 6)]

    worst = _tau_error(SymbolicBiped(b), _sole_frames(b), states, draw)
    assert worst < TOL, f"robot='unaligned' quantity='tau' err={worst}"
