"""Tests of wpsynth.model.robot: the shipped robots, mirror symmetry, and every robot-file error."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import TULIP_TOML, TULIP_URDF, tulip_toml_text

from wpsynth.errors import SpecError
from wpsynth.model.robot import Biped, Side, load_robot

LEG_DOF = 6
MASS = {"tulip": (15.0, 0.1), "talos": (90.0, 1.0)}  # expected [kg], tolerance [kg]
Y_MIRROR = np.diag([1.0, -1.0, 1.0])


# ---------------------------------------------------------------------------------------------
# shipped robots
# ---------------------------------------------------------------------------------------------
def test_shipped_robot_structure(biped: Biped) -> None:
    robot = biped.name
    assert biped.n_joints == 2 * LEG_DOF, f"{robot=} {biped.n_joints=}"
    assert biped.model.nq == 7 + 2 * LEG_DOF, f"{robot=} {biped.model.nq=}"
    assert biped.model.nv == 6 + 2 * LEG_DOF, f"{robot=} {biped.model.nv=}"
    assert biped.model.joints[1].shortname() == "JointModelFreeFlyer", f"{robot=}"
    for side in Side:
        on_leg = [n for n in biped.joint_names if side.value in n]
        assert len(on_leg) == LEG_DOF, f"{robot=} {side=} {on_leg=}"
        fid = biped.sole_frame_ids[side]
        assert biped.model.frames[fid].name == biped.sole_frame_names[side], f"{robot=} {side=}"
    summary = biped.summary()
    assert summary["n_joints"] == 2 * LEG_DOF, f"{robot=} {summary['n_joints']=}"
    assert summary["leg_dof"] == {"left": LEG_DOF, "right": LEG_DOF}, f"{robot=} {summary=}"
    lim = biped.limits
    assert np.all(lim.lower < lim.upper), f"{robot=} {lim=}"
    assert np.all(lim.velocity > 0) and np.all(lim.effort > 0), f"{robot=} {lim=}"


def test_shipped_robot_mass(biped: Biped) -> None:
    robot = biped.name
    expected, tol = MASS[robot]
    mass_pin = sum(biped.model.inertias[j].mass for j in range(biped.model.njoints))
    assert abs(biped.mass - mass_pin) < 1e-12, f"{robot=} {biped.mass=} {mass_pin=}"
    assert abs(biped.mass - expected) < tol, f"{robot=} {biped.mass=} {expected=}"
    assert abs(biped.summary()["mass"] - biped.mass) < 1e-12, f"{robot=}"


def test_mirror_map_is_involution(biped: Biped) -> None:
    robot = biped.name
    perm, signs = biped.mirror_permutation, biped.mirror_signs
    assert sorted(perm.tolist()) == list(range(biped.n_joints)), f"{robot=} {perm=}"
    assert np.all(perm[perm] == np.arange(biped.n_joints)), f"{robot=} {perm=}"
    assert set(np.abs(signs).tolist()) == {1.0}, f"{robot=} {signs=}"
    rng = np.random.default_rng(0)
    q = rng.normal(size=(5, biped.n_joints))
    err = np.max(np.abs(biped.mirror_joints(biped.mirror_joints(q)) - q))
    assert err == 0.0, f"{robot=} {err=}"
    # left joints map onto right joints
    for k, name in enumerate(biped.joint_names):
        other = biped.joint_names[perm[k]]
        expect = name.replace("left", "@").replace("right", "left").replace("@", "right")
        assert other == expect, f"{robot=} {name=} {other=}"


def test_mirror_map_respects_limits(biped: Biped) -> None:
    """Mirrored limits: [lo, hi] of a joint maps onto the mirror joint's (sign flips swap)."""
    robot = biped.name
    lo, hi = biped.limits.lower, biped.limits.upper
    perm, signs = biped.mirror_permutation, biped.mirror_signs
    mlo = np.where(signs > 0, lo[perm], -hi[perm])
    mhi = np.where(signs > 0, hi[perm], -lo[perm])
    err = max(np.max(np.abs(mlo - lo)), np.max(np.abs(mhi - hi)))
    assert err < 1e-6, f"{robot=} {err=}"


def test_nominal_posture_statically_stable(biped: Biped) -> None:
    robot = biped.name
    s = biped.summary()
    assert s["statically_stable"], f"{robot=} {s=}"
    assert s["static_margin"] > 0.02, f"{robot=} {s['static_margin']=}"
    assert max(abs(z) for z in s["sole_z"]) < 1e-3, f"{robot=} {s['sole_z']=}"
    assert s["sole_tilt"] < 1e-2, f"{robot=} {s['sole_tilt']=}"
    lim = biped.limits
    q = biped.nominal_joints
    assert np.all((q >= lim.lower) & (q <= lim.upper)), f"{robot=} {q=}"


def test_nominal_summary_against_pinocchio(biped: Biped) -> None:
    """The summary's CoM and track width, recomputed from scratch with pinocchio."""
    robot = biped.name
    model = biped.model
    data = model.createData()
    q = biped.standing_base_on_soles(biped.nominal_joints)
    pin.framesForwardKinematics(model, data, q)
    oMl = data.oMf[model.getFrameId(biped.sole_frame_names[Side.LEFT])]
    oMr = data.oMf[model.getFrameId(biped.sole_frame_names[Side.RIGHT])]
    assert abs(oMl.translation[2]) < 1e-12, f"{robot=} left sole z={oMl.translation[2]}"
    err = np.max(np.abs(oMl.rotation - np.eye(3)))
    assert err < 1e-12, f"{robot=} left sole rotation {err=}"
    com = pin.centerOfMass(model, data, q)
    s = biped.summary()
    err = np.max(np.abs(s["com"] - com))
    assert err < 1e-12, f"{robot=} quantity='com' {err=}"
    tw = abs(oMl.translation[1] - oMr.translation[1])
    assert abs(s["track_width"] - tw) < 1e-12, f"{robot=} {tw=} {s['track_width']=}"
    # FCoM inside the support rectangle spanned by the two soles (both flat, axis aligned)
    xs, ys = [], []
    for side, oMs in ((Side.LEFT, oMl), (Side.RIGHT, oMr)):
        for vx, vy in biped.foot.vertices(side):
            p = oMs.act(np.array([vx, vy, 0.0]))
            xs.append(p[0])
            ys.append(p[1])
    assert min(xs) < com[0] < max(xs), f"{robot=} {com=} {xs=}"
    assert min(ys) < com[1] < max(ys), f"{robot=} {com=} {ys=}"


def test_tulip_track_width(tulip: Biped) -> None:
    s = tulip.summary()
    assert abs(s["track_width"] - 0.16) < 1e-12, f"robot='tulip' {s['track_width']=}"


def _y_mirror(M: pin.SE3) -> tuple[np.ndarray, np.ndarray]:
    """Placement mirrored in the world xz plane (y -> -y), with the sole frame's y axis flipped
    so that it stays a right-handed rotation: R' = S R S, p' = S p."""
    return Y_MIRROR @ M.rotation @ Y_MIRROR, Y_MIRROR @ M.translation


@pytest.mark.parametrize("robot", ["tulip", "talos"])
def test_mirror_symmetry_of_sole_placements(robot: str, request: pytest.FixtureRequest) -> None:
    b: Biped = request.getfixturevalue(robot)
    pin.seed(3)
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(20):
        qj = rng.uniform(b.limits.lower, b.limits.upper)
        mq = b.mirror_joints(qj)
        for side in Side:
            M = b.sole_placement(b.configuration(qj), side)
            Mm = b.sole_placement(b.configuration(mq), side.other)
            R_ref, p_ref = _y_mirror(Mm)
            err = max(np.max(np.abs(M.rotation - R_ref)), np.max(np.abs(M.translation - p_ref)))
            worst = max(worst, err)
    assert worst < 1e-12, f"{robot=} quantity='mirrored sole placement' err={worst}"


def test_tulip_mirror_symmetric_nominal(tulip: Biped) -> None:
    err = np.max(np.abs(tulip.mirror_joints(tulip.nominal_joints) - tulip.nominal_joints))
    assert err == 0.0, f"robot='tulip' {err=}"


def test_mirror_dynamics_symmetry(tmp_path: Path, tulip: Biped, talos: Biped) -> None:
    """TULip's dynamics are exactly mirror-symmetric, Talos' are not (its URDF's legs differ),
    and 1 % more mass on one TULip knee is detected: the mirror image of a motion is then not
    the robot's own, so the moving family solves both feet.
    """
    assert tulip.is_mirror_symmetric, f"{tulip.mirror_dynamics_error=}"
    assert tulip.mirror_dynamics_error < 1e-10, f"{tulip.mirror_dynamics_error=}"
    assert not talos.is_mirror_symmetric and talos.mirror_dynamics_error > 0.1
    urdf = TULIP_URDF.read_text()
    knee = urdf.index('<link name="left_knee_link">')
    at = urdf.index('<mass value="0.75"/>', knee)
    (tmp_path / "tulip.urdf").write_text(
        urdf[:at] + '<mass value="0.7575"/>' + urdf[at + len('<mass value="0.75"/>') :]
    )
    (tmp_path / "robot.toml").write_text(TULIP_TOML.read_text())
    heavy = load_robot(tmp_path / "robot.toml")
    assert abs(heavy.mass - tulip.mass - 0.0075) < 1e-12
    assert not heavy.is_mirror_symmetric, f"{heavy.mirror_dynamics_error=}"


def test_an_asymmetric_trunk_inertia_is_not_mirror_symmetric(tmp_path: Path, tulip: Biped) -> None:
    """A product of inertia of the base body (Romeo's trunk has -3e-3 kg m^2) acts only when the
    base itself turns: TULip with ``ixy`` = 1e-3 on its base link is not mirror-symmetric, while
    with the base at rest (what the check used to try) the inverse dynamics of a state and of its
    mirror image still agree, joint torques and base wrench.
    """
    urdf = TULIP_URDF.read_text()
    base = urdf.index('<link name="base_link">')
    at = urdf.index('ixy="0"', base)
    (tmp_path / "tulip.urdf").write_text(urdf[:at] + 'ixy="0.001"' + urdf[at + len('ixy="0"') :])
    (tmp_path / "robot.toml").write_text(TULIP_TOML.read_text())
    skewed = load_robot(tmp_path / "robot.toml")
    assert skewed.model.inertias[1].inertia[0, 1] == pytest.approx(1e-3)
    assert not skewed.is_mirror_symmetric, f"{skewed.mirror_dynamics_error=}"
    # the joints alone do not see it: the base at rest, every joint moving
    m, d = skewed.model, skewed.model.createData()
    rng = np.random.default_rng(3)
    qj = rng.uniform(skewed.limits.lower, skewed.limits.upper)
    vj, aj = rng.normal(size=(2, skewed.n_joints))
    z = np.zeros(6)
    tau = pin.rnea(m, d, skewed.configuration(qj), np.r_[z, vj], np.r_[z, aj])
    mq, mv, ma = (skewed.mirror_joints(x) for x in (qj, vj, aj))
    tau_m = pin.rnea(m, d, skewed.configuration(mq), np.r_[z, mv], np.r_[z, ma])
    assert np.abs(skewed.mirror_joints(tau[6:]) - tau_m[6:]).max() < 1e-9
    reflect = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
    assert np.abs(reflect * tau[:6] - tau_m[:6]).max() < 1e-9


# ---------------------------------------------------------------------------------------------
# broken robot files
# ---------------------------------------------------------------------------------------------
def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "robot.toml"
    path.write_text(text)
    return path


def _sub(text: str, old: str, new: str) -> str:
    assert text.count(old) == 1, f"{old!r} occurs {text.count(old)} times in the robot file"
    return text.replace(old, new)


def _expect_spec_error(path: Path, field: str, why: str | None = None) -> SpecError:
    with pytest.raises(SpecError) as info:
        load_robot(path)
    exc = info.value
    msg = str(exc)
    assert exc.field == field, f"{field=} {exc.field=} {msg=}"
    assert str(path) in msg, f"message does not name the file: {msg=}"
    assert field in msg, f"message does not name the field {field!r}: {msg=}"
    if why is not None:
        assert re.search(why, msg), f"{why=} not in {msg=}"
    return exc


def test_unmodified_copy_loads(tmp_path: Path, tulip: Biped) -> None:
    b = load_robot(_write(tmp_path, tulip_toml_text()))
    assert b.joint_names == tulip.joint_names
    assert np.array_equal(b.nominal_joints, tulip.nominal_joints)
    assert b.urdf_text == tulip.urdf_text


def test_error_robot_file_missing(tmp_path: Path) -> None:
    _expect_spec_error(tmp_path / "nope.toml", "<file>", "not found")


def test_error_robot_file_not_toml(tmp_path: Path) -> None:
    _expect_spec_error(_write(tmp_path, "name = [unterminated\n"), "<file>", "TOML")


def test_error_urdf_missing(tmp_path: Path) -> None:
    missing = tmp_path / "missing.urdf"
    text = _sub(tulip_toml_text(), TULIP_URDF.as_posix(), missing.as_posix())
    _expect_spec_error(_write(tmp_path, text), "urdf", "not found")


def test_error_urdf_unparsable(tmp_path: Path) -> None:
    garbage = tmp_path / "garbage.urdf"
    garbage.write_text("<robot name='x'><link name='a'></robot")
    text = _sub(tulip_toml_text(), TULIP_URDF.as_posix(), garbage.as_posix())
    exc = _expect_spec_error(_write(tmp_path, text), "urdf", "pars")
    assert str(garbage) in str(exc), f"message does not name the URDF: {exc}"


def test_error_urdf_not_a_robot(tmp_path: Path) -> None:
    other = tmp_path / "other.urdf"
    other.write_text("<model name='x'/>")
    text = _sub(tulip_toml_text(), TULIP_URDF.as_posix(), other.as_posix())
    _expect_spec_error(_write(tmp_path, text), "urdf", "robot")


def test_error_unknown_sole_frame(tmp_path: Path) -> None:
    text = _sub(tulip_toml_text(), 'frame = "left_sole"', 'frame = "no_such_sole"')
    _expect_spec_error(_write(tmp_path, text), "soles.left.frame", "no_such_sole")


def test_error_unknown_sole_parent(tmp_path: Path) -> None:
    text = _sub(
        tulip_toml_text(),
        'frame = "right_sole"',
        'frame = "right_contact"\nparent = "no_such_link"\nxyz = [0.0, 0.0, -0.06]',
    )
    _expect_spec_error(_write(tmp_path, text), "soles.right.parent", "no_such_link")


def test_error_sole_frame_missing(tmp_path: Path) -> None:
    text = _sub(tulip_toml_text(), '[soles.right]\nframe = "right_sole"\n', "")
    _expect_spec_error(_write(tmp_path, text), "soles.right")


def test_error_unknown_locked_joint(tmp_path: Path) -> None:
    text = _sub(tulip_toml_text(), "[locked]\n", "[locked]\nx = 0.0\n")
    _expect_spec_error(_write(tmp_path, text), "locked.x", "no joint")


def test_error_mirror_not_involution_sign(tmp_path: Path) -> None:
    text = _sub(
        tulip_toml_text(), 'right_knee = ["left_knee", 1]', 'right_knee = ["left_knee", -1]'
    )
    exc = _expect_spec_error(_write(tmp_path, text), "mirror.left_knee", "involution")
    assert exc.field.startswith("mirror."), f"{exc.field=}"


def test_error_mirror_not_involution_target(tmp_path: Path) -> None:
    text = _sub(
        tulip_toml_text(), 'left_knee = ["right_knee", 1]', 'left_knee = ["right_hip_pitch", 1]'
    )
    with pytest.raises(SpecError) as info:
        load_robot(_write(tmp_path, text))
    msg = str(info.value)
    assert info.value.field.startswith("mirror."), f"{info.value.field=} {msg=}"
    assert info.value.field in msg and "involution" in msg, f"{msg=}"
    assert str(tmp_path / "robot.toml") in msg, f"{msg=}"


def test_error_mirror_entry_missing(tmp_path: Path) -> None:
    text = _sub(tulip_toml_text(), 'left_knee = ["right_knee", 1]\n', "")
    _expect_spec_error(_write(tmp_path, text), "mirror.left_knee", "no mirror entry")


def test_error_mirror_entry_malformed(tmp_path: Path) -> None:
    text = _sub(tulip_toml_text(), 'left_knee = ["right_knee", 1]', 'left_knee = ["right_knee", 2]')
    _expect_spec_error(_write(tmp_path, text), "mirror.left_knee", "expected")


def test_error_mirror_of_unknown_joint(tmp_path: Path) -> None:
    text = _sub(tulip_toml_text(), "[mirror]\n", '[mirror]\nfoo = ["foo", 1]\n')
    _expect_spec_error(_write(tmp_path, text), "mirror.foo", "not an actuated joint")


@pytest.mark.parametrize(
    ("key", "old", "new"),
    [
        ("toe", "toe = 0.10", "toe = 0"),
        ("inner", "inner = 0.045", "inner = -0.01"),
        ("heel", "heel = 0.06", "heel = 0.0"),
        ("outer", "outer = 0.045", 'outer = "wide"'),
    ],
)
def test_error_foot_size_not_positive(tmp_path: Path, key: str, old: str, new: str) -> None:
    text = _sub(tulip_toml_text(), old, new)
    why = "expected a number" if '"' in new else "must be > 0"
    _expect_spec_error(_write(tmp_path, text), f"foot.{key}", why)


def test_error_unknown_top_level_field(tmp_path: Path) -> None:
    text = _sub(tulip_toml_text(), 'name = "tulip"', 'name = "tulip"\ncolour = "red"')
    _expect_spec_error(_write(tmp_path, text), "colour", "unknown field")


@pytest.mark.parametrize("value", ["0", "0.0", "-0.5", "nan", "true"])
def test_error_friction_not_positive(tmp_path: Path, value: str) -> None:
    text = _sub(tulip_toml_text(), "friction = 0.7", f"friction = {value}")
    _expect_spec_error(_write(tmp_path, text), "friction")


def test_error_friction_missing(tmp_path: Path) -> None:
    text = _sub(tulip_toml_text(), "friction = 0.7\n", "")
    _expect_spec_error(_write(tmp_path, text), "friction")


def test_error_limit_override_unknown_joint(tmp_path: Path) -> None:
    text = tulip_toml_text() + "\n[limits.no_such_joint]\nposition = [-1.0, 1.0]\n"
    _expect_spec_error(_write(tmp_path, text), "limits.no_such_joint", "no joint")


@pytest.mark.parametrize(
    ("body", "field"),
    [
        ("position = [1.0, -1.0]", "limits.left_knee.position"),
        ("position = [0.0]", "limits.left_knee.position"),
        ("velocity = 0.0", "limits.left_knee.velocity"),
        ("stiffness = 3.0", "limits.left_knee.stiffness"),
    ],
)
def test_error_limit_override_malformed(tmp_path: Path, body: str, field: str) -> None:
    text = tulip_toml_text() + f"\n[limits.left_knee]\n{body}\n"
    _expect_spec_error(_write(tmp_path, text), field)


def test_error_nominal_outside_limits(tmp_path: Path) -> None:
    text = _sub(tulip_toml_text(), "left_knee = 0.65", "left_knee = 3.0")
    _expect_spec_error(_write(tmp_path, text), "nominal.left_knee", "outside")


def test_error_nominal_outside_overridden_limits(tmp_path: Path) -> None:
    text = tulip_toml_text() + "\n[limits.left_knee]\nposition = [0.7, 2.0]\n"
    _expect_spec_error(_write(tmp_path, text), "nominal.left_knee", "outside")


def test_error_nominal_unknown_joint(tmp_path: Path) -> None:
    text = _sub(tulip_toml_text(), "[nominal]\n", "[nominal]\nfoo = 0.1\n")
    _expect_spec_error(_write(tmp_path, text), "nominal.foo", "not an actuated joint")


# ---------------------------------------------------------------------------------------------
# sole given as parent + offset, limit overrides
# ---------------------------------------------------------------------------------------------
def test_sole_from_parent_and_offset(tmp_path: Path, tulip: Biped) -> None:
    text = _sub(
        tulip_toml_text(),
        '[soles.right]\nframe = "right_sole"',
        '[soles.right]\nframe = "right_contact"\nparent = "right_ankle_roll_link"\n'
        "xyz = [0.0, 0.0, -0.06]\nrpy = [0.0, 0.0, 0.0]",
    )
    b = load_robot(_write(tmp_path, text))
    assert b.sole_frame_names[Side.RIGHT] == "right_contact"
    assert b.model.existFrame("right_contact"), "new sole frame missing from the model"
    fid = b.model.getFrameId("right_contact")
    assert b.sole_frame_ids[Side.RIGHT] == fid
    # a real link in the URDF text, with its fixed joint to the parent
    root = ET.fromstring(b.urdf_text)
    assert [el for el in root.findall("link") if el.get("name") == "right_contact"], "no <link>"
    joints = [el for el in root.findall("joint") if el.find("child").get("link") == "right_contact"]
    assert len(joints) == 1 and joints[0].get("type") == "fixed", f"{joints=}"
    assert joints[0].find("parent").get("link") == "right_ankle_roll_link"
    # same offset as the shipped right_sole: identical placement at random joint positions
    rng = np.random.default_rng(5)
    for _ in range(5):
        qj = rng.uniform(tulip.limits.lower, tulip.limits.upper)
        q = tulip.configuration(qj)
        M_new = b.sole_placement(q, Side.RIGHT)
        M_ref = tulip.sole_placement(q, Side.RIGHT)
        err = np.max(np.abs((M_new.inverse() * M_ref).homogeneous - np.eye(4)))
        assert err < 1e-12, f"quantity='right_contact placement' {err=}"


def test_sole_from_parent_with_rotation(tmp_path: Path) -> None:
    """A rotated offset: placement of the new frame = parent placement * offset (pinocchio)."""
    xyz, rpy = np.array([0.01, -0.02, -0.06]), np.array([0.1, -0.2, 0.3])
    text = _sub(
        tulip_toml_text(),
        '[soles.left]\nframe = "left_sole"',
        '[soles.left]\nframe = "left_contact"\nparent = "left_ankle_roll_link"\n'
        f"xyz = {xyz.tolist()}\nrpy = {rpy.tolist()}",
    )
    b = load_robot(_write(tmp_path, text))
    fid = b.sole_frame_ids[Side.LEFT]
    parent_fid = b.model.getFrameId("left_ankle_roll_link")
    offset = pin.SE3(pin.rpy.rpyToMatrix(rpy), xyz)
    q = b.configuration(b.nominal_joints)
    pin.framesForwardKinematics(b.model, b.data, q)
    M_ref = b.data.oMf[parent_fid] * offset
    err = np.max(np.abs(b.data.oMf[fid].homogeneous - M_ref.homogeneous))
    assert err < 1e-12, f"quantity='left_contact placement' {err=}"


def test_sole_parent_frame_name_clash(tmp_path: Path) -> None:
    text = _sub(
        tulip_toml_text(),
        '[soles.right]\nframe = "right_sole"',
        '[soles.right]\nparent = "right_ankle_roll_link"\nxyz = [0.0, 0.0, -0.06]',
    )  # default frame name "right_sole" already exists
    _expect_spec_error(_write(tmp_path, text), "soles.right.frame", "already exists")


def test_limit_override_in_limits_and_urdf(tmp_path: Path, tulip: Biped) -> None:
    text = tulip_toml_text() + (
        "\n[limits.left_knee]\nposition = [0.05, 2.0]\nvelocity = 5.5\neffort = 33.0\n"
        "\n[limits.right_ankle_roll]\neffort = 12.5\n"
    )
    b = load_robot(_write(tmp_path, text))
    k = b.joint_index("left_knee")
    got = (b.limits.lower[k], b.limits.upper[k], b.limits.velocity[k], b.limits.effort[k])
    assert got == (0.05, 2.0, 5.5, 33.0), f"quantity='left_knee limits' {got=}"
    r = b.joint_index("right_ankle_roll")
    assert b.limits.effort[r] == 12.5, f"{b.limits.effort[r]=}"
    # unchanged entries keep the URDF's values
    for what in ("lower", "upper", "velocity"):
        assert getattr(b.limits, what)[r] == getattr(tulip.limits, what)[r], f"{what=}"
    others = [i for i in range(b.n_joints) if i not in (k, r)]
    for what in ("lower", "upper", "velocity", "effort"):
        a, ref = getattr(b.limits, what)[others], getattr(tulip.limits, what)[others]
        assert np.array_equal(a, ref), f"{what=}"
    # and in the URDF text itself
    root = ET.fromstring(b.urdf_text)
    lim = {el.get("name"): el.find("limit") for el in root.findall("joint")}
    knee = lim["left_knee"]
    assert float(knee.get("lower")) == 0.05 and float(knee.get("upper")) == 2.0, knee.attrib
    assert float(knee.get("velocity")) == 5.5 and float(knee.get("effort")) == 33.0, knee.attrib
    assert float(lim["right_ankle_roll"].get("effort")) == 12.5, lim["right_ankle_roll"].attrib
    # the URDF text alone rebuilds a model with the same limits
    m = pin.buildModelFromXML(b.urdf_text, pin.JointModelFreeFlyer())
    jid = m.getJointId("left_knee")
    iq, iv = m.joints[jid].idx_q, m.joints[jid].idx_v
    assert (m.lowerPositionLimit[iq], m.upperPositionLimit[iq]) == (0.05, 2.0)
    assert (m.velocityLimit[iv], m.effortLimit[iv]) == (5.5, 33.0)


def test_urdf_text_rebuilds_same_model(biped: Biped) -> None:
    """The URDF text stored with results states the model that was used."""
    robot = biped.name
    full = pin.buildModelFromXML(biped.urdf_text, pin.JointModelFreeFlyer())
    assert abs(pin.computeTotalMass(full) - biped.mass) < 1e-9, f"{robot=}"
    for side in Side:
        assert full.existFrame(biped.sole_frame_names[side]), f"{robot=} {side=}"
