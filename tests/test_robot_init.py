"""``wpsynth robot init`` / ``library init``: the hand-written TULip and Talos robot files are
reproduced (sole placements by pinocchio FK, foot rectangles, mirror maps, locked joints), the
mesh readers agree with coal, and each refusal is one SpecError line with nothing written.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from wpsynth.cli import main
from wpsynth.errors import SpecError
from wpsynth.library.build import expand_library
from wpsynth.library.scaling import library_text
from wpsynth.model.footprint import MESH_INSET, mesh_vertices
from wpsynth.model.robot import LimitOverride, Side, load_robot
from wpsynth.model.robot_init import InitOptions, name_side, swapped_names
from wpsynth.model.robot_init_file import init_robot, robot_file_text

ROOT = Path(__file__).resolve().parents[1]
TALOS = "example-robot-data:talos_data/robots/talos_reduced.urdf"


def _written(tmp_path: Path, source: str, name: str, opts: InitOptions | None = None):
    out = tmp_path / name / "robot.toml"
    out.parent.mkdir(parents=True, exist_ok=True)
    res = init_robot(source, out, opts)
    out.write_text(robot_file_text(res, out))
    return res, load_robot(out)


def _sole_error(a, b, seeds: int = 4) -> float:
    """Largest difference of the two bipeds' sole placements at the same random joints."""
    assert a.joint_names == b.joint_names
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(seeds):
        qj = rng.uniform(a.limits.lower, a.limits.upper)
        for s in Side:
            Ma = a.sole_placement(a.configuration(qj), s)
            Mb = b.sole_placement(b.configuration(qj), s)
            worst = max(worst, float(np.abs(Ma.homogeneous - Mb.homogeneous).max()))
    return worst


@pytest.fixture(scope="module")
def tulip(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("tulip")
    return _written(tmp, str(ROOT / "problems/tulip/tulip.urdf"), "tulip"), load_robot(
        ROOT / "problems/tulip/robot.toml"
    )


@pytest.fixture(scope="module")
def talos(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("talos")
    return _written(tmp, TALOS, "talos"), load_robot(ROOT / "problems/talos/robot.toml")


def test_side_tokens():
    assert name_side("leg_left_1_joint") is Side.LEFT
    assert name_side("r_knee") is Side.RIGHT
    assert name_side("LKneePitch") is Side.LEFT
    assert name_side("RollJoint") is None and name_side("leg_1") is None
    assert "RHipYaw" in swapped_names("LHipYaw")
    assert "leg_right_4_joint" in swapped_names("leg_left_4_joint")
    assert "l_ankle_roll" in swapped_names("r_ankle_roll")


@pytest.mark.parametrize("which", ["tulip", "talos"])
def test_reproduces_hand_written_file(which, request):
    (res, new), hand = request.getfixturevalue(which)
    assert _sole_error(new, hand) < 1e-6
    assert dict(new.spec.mirror) == dict(hand.spec.mirror)
    assert list(new.spec.locked) == list(hand.spec.locked)
    assert np.allclose(list(new.spec.locked.values()), list(hand.spec.locked.values()), atol=1e-12)
    # the nominal posture: level soles at the hand-written track width, within the limits
    s = new.summary()
    # (the tilt is an arccos: resolution 2e-8 rad; the file rounds joints to 1e-9 rad)
    assert s["sole_tilt"] < 1e-7 and max(abs(z) for z in s["sole_z"]) < 1e-8
    track = {"tulip": 0.16, "talos": 0.17}[which]  # the hand files' (their soles at zero)
    assert res.track == pytest.approx(track, abs=1e-9)
    assert s["track_width"] == pytest.approx(track, abs=1e-8)
    assert s["statically_stable"]


def test_tulip_foot_and_geometry_soles(tulip, tmp_path):
    (res, new), hand = tulip
    for k in ("toe", "heel", "inner", "outer"):  # a box: its bottom face exactly
        assert getattr(new.foot, k) == pytest.approx(getattr(hand.foot, k), abs=1e-9)
    # new sole frames from the foot box's lowest face: TULip's own sole links, to 1e-6 m
    _, geo = _written(
        tmp_path,
        str(ROOT / "problems/tulip/tulip.urdf"),
        "tulip_geo",
        InitOptions(sole_from_geometry=True),
    )
    assert geo.spec.soles[Side.LEFT].parent == "left_ankle_roll_link"
    assert _sole_error(geo, hand) < 1e-6


def _hull_distance(points: np.ndarray, p: np.ndarray) -> float:
    """Signed distance of ``p`` inside the convex hull of ``points`` (scipy-free half-planes)."""
    from scipy.spatial import ConvexHull

    h = ConvexHull(points)
    return float(-(h.equations[:, :2] @ p + h.equations[:, 2]).max())


def test_talos_foot_inside_its_chamfered_footprint(talos):
    """Talos' hand rectangle (toe 0.095, heel 0.105, 0.055 each side) was shifted and rounded
    by eye from a nominal 0.2 x 0.1 m; the rule here (largest rectangle inside the 3 mm-inset
    footprint hull) gives each edge within 2.5 mm of it, with a larger area, and every corner
    3 mm inside the footprint (checked with scipy's hull, independent of footprint.py).
    """
    (res, new), hand = talos
    for k in ("toe", "heel", "inner", "outer"):
        assert abs(getattr(new.foot, k) - getattr(hand.foot, k)) < 2.5e-3
    assert new.foot.length * new.foot.width >= hand.foot.length * hand.foot.width
    for s in Side:
        for v in new.foot.vertices(s):
            assert _hull_distance(res.faces[s].points, v) >= MESH_INSET - 1e-6


def test_mesh_readers_agree_with_coal():
    """STL and Z_UP Collada vertices are coal's; Y_UP Collada ones are coal's turned onto z
    up (coal ignores <up_axis>): iCub's foot is then 15.6 cm long along x, not across.
    """
    from wpsynth.model.robot import example_robot_data_dir

    base = example_robot_data_dir()
    cases = [
        ("talos_data/meshes/v2/ankle_X_collision.stl", np.eye(3)),
        ("romeo_description/meshes/V1/collision/LAnkleRoll.dae", np.eye(3)),
        (
            "icub_description/meshes/upmc/collision/icub_simple_collision_l_foot.dae",
            np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]]),
        ),
    ]
    import coal

    for rel, R in cases:
        loader = coal.MeshLoader()
        ref = np.array(loader.load(str(base / rel)).vertices()) @ R.T
        mine = mesh_vertices(base / rel)
        from scipy.spatial import cKDTree

        assert cKDTree(ref).query(mine)[0].max() < 1e-6, rel  # every point of one in the other
        assert cKDTree(mine).query(ref)[0].max() < 1e-6, rel


# ---------------------------------------------------------------------------------------------
# refusals
# ---------------------------------------------------------------------------------------------
def _leg(
    side: str, y: float, foot: str, names=("hip", "knee", "ankle"), extra: bool = False
) -> str:
    joints, parent = [], "base"
    zs = [(0.0, y, -0.05), (0.0, 0.0, -0.25), (0.0, 0.0, -0.25)]
    all_names = list(names) + (["toe"] if extra else [])
    for k, nm in enumerate(all_names):
        link = f"{side}_{nm}_link"
        xyz = zs[k] if k < 3 else (0.0, 0.0, -0.02)
        inertial = (
            '<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" '
            'ixy="0" ixz="0" iyz="0"/></inertial>'
        )
        geom = ""
        if k == len(all_names) - 1:
            parts = foot if isinstance(foot, list) else [("0.03 0 -0.05", foot)]
            geom = "".join(
                f"<collision><origin xyz='{o}'/><geometry>{g}</geometry></collision>"
                for o, g in parts
            )
        joints.append(
            f'<link name="{link}">{inertial}{geom}</link>'
            f'<joint name="{side}_{nm}" type="revolute"><parent link="{parent}"/>'
            f'<child link="{link}"/><origin xyz="{xyz[0]} {xyz[1]} {xyz[2]}"/>'
            f'<axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="5"/></joint>'
        )
        parent = link
    return "".join(joints)


def _urdf(tmp_path: Path, legs: str) -> Path:
    p = tmp_path / "robot.urdf"
    p.write_text(
        '<robot name="t"><link name="base"><inertial><mass value="5"/><inertia ixx="0.1" '
        f'iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>{legs}</robot>'
    )
    return p


BOX = '<box size="0.16 0.08 0.02"/>'


def _refused(tmp_path: Path, urdf: Path, *flags: str) -> str:
    out = tmp_path / "new" / "robot.toml"
    assert main(["robot", "init", str(urdf), "-o", str(out), *flags]) == 2
    assert not out.exists()
    with pytest.raises(SpecError) as exc:
        init_robot(str(urdf), out)  # without the flags: the same refusal for these cases
    return str(exc.value)


def test_refuses_unreadable_urdf(tmp_path, capsys):
    p = tmp_path / "bad.urdf"
    p.write_text("<robot name='x'><link name='a'/><joint name='j' type='revolute'>")
    msg = _refused(tmp_path, p)
    assert "pinocchio cannot read it" in msg and str(p) in msg
    assert capsys.readouterr().err.count("\n") == 1  # one line


def test_refuses_one_leg(tmp_path):
    msg = _refused(tmp_path, _urdf(tmp_path, _leg("left", 0.1, BOX)))
    assert "no two leg chains" in msg and "left_ankle_link" in msg


def test_refuses_foot_without_flat_face(tmp_path):
    ball = '<sphere radius="0.04"/>'
    msg = _refused(tmp_path, _urdf(tmp_path, _leg("left", 0.1, ball) + _leg("right", -0.1, ball)))
    assert "no flat face" in msg and "sphere" in msg


def test_refuses_open_mirror_map(tmp_path):
    legs = _leg("left", 0.1, BOX) + _leg("right", -0.1, BOX, extra=True)
    msg = _refused(tmp_path, _urdf(tmp_path, legs))
    assert "mirror map does not close" in msg and "right_toe" in msg


def test_refuses_unreachable_nominal(tmp_path):
    urdf = ROOT / "problems/tulip/tulip.urdf"
    out = tmp_path / "t" / "robot.toml"
    args = ["robot", "init", str(urdf), "-o", str(out)]
    stiff = ["--position", "left_knee=0,0.01", "--position", "right_knee=0,0.01"]
    assert main(args + stiff) == 2 and not out.exists()
    knees = {j: LimitOverride(position=(0.0, 0.01)) for j in ("left_knee", "right_knee")}
    with pytest.raises(SpecError, match="cannot be reached within the limits"):
        init_robot(str(urdf), out, InitOptions(limits=knees))


def test_cli_writes_a_loadable_file(tmp_path, capsys):
    out = tmp_path / "tulip2" / "robot.toml"
    assert main(["robot", "init", str(ROOT / "problems/tulip/tulip.urdf"), "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "mirror" in printed and "IK:" in printed
    assert load_robot(out).n_joints == 12
    assert main(["robot", "init", str(ROOT / "problems/tulip/tulip.urdf"), "-o", str(out)]) == 2


def _opt_in(spec) -> bool:
    """A spec of the opt-in blocks: stairs, steps over a box and the flat primitives that join
    them (the steps over's length)."""
    return spec.on_terrain or 0.56 in (round(spec.step_length, 3), round(spec.to_step_length, 3))


def test_library_init_is_tulip_at_tulip_scale(tmp_path):
    """At TULip's own leg length the scaled library is TULip's library: the same
    specifications (their canonical data, hashed) as problems/tulip/library.toml, its stairs,
    steps over a box and slopes too once their blocks (commented out: opt-in for a new robot) are
    uncommented.
    """
    lib = ROOT / "problems/tulip/library.toml"
    gen = ROOT / "problems/tulip/_library_init_test.toml"
    text = library_text(ROOT / "problems/tulip")
    opted = text
    for table in ("stairs", "step_over", "slopes", "creases"):  # opt in: uncomment the block
        assert f"\n# [{table}]\n" in text and f"\n[{table}]" not in text
        head, block = opted.split(f"\n# [{table}]\n")
        body, _, rest = block.partition("\n\n")
        opted = head + f"\n[{table}]\n" + "\n".join(ln[2:] for ln in body.splitlines())
        opted += "\n\n" + rest if rest else "\n"
    try:
        gen.write_text(text)
        flat = sorted(s.spec_hash for s in expand_library(gen))
        gen.write_text(opted)
        a = sorted(s.spec_hash for s in expand_library(gen))
    finally:
        gen.unlink()
    specs = expand_library(lib)
    b = sorted(s.spec_hash for s in specs)
    assert a == b
    assert flat == sorted(s.spec_hash for s in specs if not _opt_in(s))


def test_mirror_check_measures_asymmetry(tulip, tmp_path):
    """The FK mirror check: 0 for TULip; a right knee 1 mm lower than the left one is found
    (the leg joints' origins move by 1 mm under the mirror) and reported, not hidden.
    """
    from wpsynth.model.robot_init import mirror_error, reflection

    (res, new), _ = tulip
    assert mirror_error(new, reflection(res.biped.model, res.legs)) < 1e-9
    legs = _leg("left", 0.1, BOX) + _leg("right", -0.1, BOX)
    knee = 'child link="right_knee_link"/><origin xyz="0.0 0.0 -0.25"'
    urdf = _urdf(tmp_path, legs.replace(knee, knee.replace("-0.25", "-0.251")))
    assert "-0.251" in urdf.read_text()
    res2 = init_robot(str(urdf), tmp_path / "a" / "robot.toml")
    err = mirror_error(res2.biped, reflection(res2.biped.model, res2.legs))
    assert 5e-4 < err < 2.5e-3
    assert any("ASYMMETRIC" in n for n in res2.notes["mirror"])


def test_snap_urdf_angles_against_the_exact_multiples():
    """Rounded pi/2, pi and 2 pi in origins and a rounded unit axis become the exact values
    (numpy's pi, not the code's arithmetic); values farther than the tolerance stay.
    """
    import xml.etree.ElementTree as ET

    from wpsynth.model.robot_file import snap_urdf_angles

    root = ET.fromstring(
        '<robot><joint name="a"><origin xyz="0.1 0.2 0.3" rpy="1.5708 -3.14159 0.3"/>'
        '<axis xyz="0 -0.9999999 6e-7"/></joint>'
        '<joint name="b"><origin rpy="6.28318 1.5706 0"/></joint></robot>'
    )
    assert snap_urdf_angles(root, 1e-5) == 5
    a, b = (root.find(f"joint[@name='{n}']") for n in "ab")
    rpy = [float(v) for v in a.find("origin").get("rpy").split()]
    assert rpy == [np.pi / 2, -np.pi, 0.3]
    assert [float(v) for v in a.find("axis").get("xyz").split()] == [0.0, -1.0, 0.0]
    assert a.find("origin").get("xyz") == "0.1 0.2 0.3"
    assert [float(v) for v in b.find("origin").get("rpy").split()] == [2 * np.pi, 1.5706, 0.0]
    assert snap_urdf_angles(root, 0.0) == 0


def test_robot_init_snaps_rounded_angles_that_break_the_mirror(tmp_path):
    """A right knee whose origin is turned by 2 pi written as 6.28318 (5.3e-6 rad short) makes
    the legs mirror only to ~1e-6 m; robot init writes snap_angles and the loaded robot's legs
    mirror to 1e-9 m (pinocchio FK of the written file), while a 1 mm offset is not snapped.
    """
    from wpsynth.model.robot_init import mirror_error, reflection

    legs = _leg("left", 0.1, BOX) + _leg("right", -0.1, BOX)
    knee = 'child link="right_knee_link"/><origin xyz="0.0 0.0 -0.25"'
    urdf = _urdf(tmp_path, legs.replace(knee, knee + ' rpy="0 6.28318 0"'))
    out = tmp_path / "snap" / "robot.toml"
    out.parent.mkdir()
    res = init_robot(str(urdf), out)
    assert res.spec.snap_angles == 1e-5
    assert any("snapped they mirror" in n for n in res.notes["mirror"])
    out.write_text(robot_file_text(res, out))
    assert "snap_angles = 1e-05" in out.read_text()
    new = load_robot(out)
    assert new.spec.snap_angles == 1e-5
    full = pin.buildModelFromXML(new.urdf_text, pin.JointModelFreeFlyer())
    assert mirror_error(new, reflection(full, res.legs)) < 1e-9
    raw = init_robot(str(urdf), out, InitOptions(snap_angles=0.0))
    assert raw.spec.snap_angles == 0.0
    assert any("ASYMMETRIC" in n for n in raw.notes["mirror"])


def test_static_torques_against_rnea_with_contact_force(tulip):
    """The one-leg static torques (from the base rows of g = S^T tau + J^T f) are those of
    pinocchio's RNEA at rest with the sole wrench applied as an external force: the base rows
    balance to zero and the joint torques agree.
    """
    from wpsynth.model.robot_init_file import solve_stance, static_torque_shares

    (res, b), _ = tulip
    st, config = solve_stance(b, 0.16, 0.55, np.array([0.02, 0.08]), b.nominal_joints)
    assert st.miss < 1e-10
    q = config(st.x)
    m, d = b.model, b.model.createData()
    shares = static_torque_shares(b, q, Side.LEFT)
    g = pin.computeGeneralizedGravity(m, d, q)
    pin.computeJointJacobians(m, d, q)
    pin.updateFramePlacements(m, d)
    fid = b.sole_frame_ids[Side.LEFT]
    J = pin.getFrameJacobian(m, d, fid, pin.ReferenceFrame.LOCAL)
    f = np.linalg.solve(J[:, :6].T, g[:6])  # the sole wrench, sole frame
    assert f[2] == pytest.approx(b.mass * b.gravity, rel=1e-9)  # it carries the weight
    fext = [pin.Force.Zero() for _ in range(m.njoints)]
    fext[m.frames[fid].parentJoint] = m.frames[fid].placement.act(pin.Force(f))
    tau = pin.rnea(m, d, q, np.zeros(m.nv), np.zeros(m.nv), fext)
    assert np.abs(tau[:6]).max() < 1e-9
    assert np.allclose(np.abs(tau[6:]) / b.limits.effort, shares, atol=1e-9)


def test_four_spheres_make_a_sole(tmp_path):
    """A foot of four contact spheres (as G1's): the sole is level at the spheres' lowest
    points, straight below the ankle, and the rectangle has the spheres' centres as corners.
    """
    r, z = 0.01, -0.04
    corners = [(0.12, 0.03), (0.12, -0.03), (-0.05, 0.03), (-0.05, -0.03)]
    foot = [(f"{x} {y} {z}", f'<sphere radius="{r}"/>') for x, y in corners]
    res = init_robot(
        str(_urdf(tmp_path, _leg("left", 0.1, foot) + _leg("right", -0.1, foot))),
        tmp_path / "s" / "robot.toml",
    )
    sole = res.spec.soles[Side.LEFT]
    assert sole.parent == "left_ankle_link"
    assert np.allclose(sole.xyz, (0.0, 0.0, z - r), atol=1e-12)
    f = res.spec.foot
    assert (f.toe, f.heel, f.inner, f.outer) == pytest.approx((0.12, 0.05, 0.03, 0.03), abs=1e-9)


def test_turning_yaws_fit_the_hip_yaw_joints():
    """Romeo's hip yaws (+-0.262 rad, 0.32 rad/s): each kept yaw, split over the two hips as a
    rest-to-rest quintic over the swing, stays within the share of the range and of the speed
    limit (peak speed measured on a dense grid, not the 15/8 the code uses); TULip keeps all."""
    from wpsynth.library.scaling import YAW_SHARE, turning_yaws
    from wpsynth.model.robot import load_robot

    romeo = load_robot(ROOT / "problems" / "romeo" / "robot.toml")
    for swing in (0.4, 0.62, 1.0):
        yaws = turning_yaws(romeo, (10.0, 20.0, 30.0), swing)
        assert yaws, swing
        for y in yaws:
            amp = np.radians(y) / 2
            s = np.linspace(0.0, 1.0, 20001)
            pos = amp * (10 * s**3 - 15 * s**4 + 6 * s**5)
            peak = np.max(np.abs(np.gradient(pos, s * swing)))
            assert amp <= YAW_SHARE * 0.262 + 1e-9
            assert peak <= YAW_SHARE * 0.32 * (1 + 1e-6), (swing, y, peak)
        if len(yaws) == 1 and yaws[0] not in (10.0, 20.0, 30.0):  # the largest whole degree
            amp = np.radians(yaws[0] + 1) / 2
            assert 1.875 * amp / swing > YAW_SHARE * 0.32 or amp > YAW_SHARE * 0.262
    tulip = load_robot(ROOT / "problems" / "tulip" / "robot.toml")
    assert turning_yaws(tulip, (10.0, 20.0, 30.0), 0.6) == [10.0, 20.0, 30.0]


def test_library_init_caps_step_lengths_by_static_torques():
    """TULip keeps all its lengths (0.31 of a limit at most); with the joint that works hardest
    at 0.30 m weakened to just above the cap there, 0.30 m goes and its note says why.
    """
    from dataclasses import replace

    from wpsynth.library.scaling import TORQUE_SHARE, capped_step_lengths, static_torque_share

    b = load_robot(ROOT / "problems/tulip/robot.toml")  # its own copy: the limits change
    lengths = [0.1, 0.2, 0.3]
    kept, notes = capped_step_lengths(b, lengths, 0.16)
    assert kept == lengths and len(notes) == 3
    share, joint = static_torque_share(b, 0.3, 0.16)
    assert 0.0 < share < TORQUE_SHARE
    effort = b.limits.effort.copy()
    k = b.joint_names.index(joint)
    effort[k] *= share / (0.5 * (TORQUE_SHARE + 1.0))  # 0.96 of its limit at 0.30 m now
    b.limits = replace(b.limits, effort=effort)
    assert static_torque_share(b, 0.3, 0.16)[0] == pytest.approx(0.5 * (TORQUE_SHARE + 1.0))
    kept, notes = capped_step_lengths(b, lengths, 0.16)
    assert 0.3 not in kept and notes[-1].endswith(", dropped") and joint in notes[-1]


def test_library_init_refuses_legs_that_cannot_hold_still(monkeypatch, tmp_path):
    """With the cap below every length's share, no two lengths are left: one line naming the
    robot file's nominal posture, and no library file written."""
    import wpsynth.library.scaling as scaling

    monkeypatch.setattr(scaling, "TORQUE_SHARE", 0.1)  # TULip needs 0.29-0.31 at rest
    folder = ROOT / "problems/tulip"
    with pytest.raises(SpecError, match="nominal") as err:
        scaling.library_text(folder)
    assert "robot.toml" in str(err.value) and "effort limit" in str(err.value)
    assert len(str(err.value).splitlines()) == 1


def test_library_init_lengthens_a_static_shift_the_pendulum_cannot_make(monkeypatch, tmp_path):
    """The static ZMP shift is at least SHIFT_TIME_RATIO times the linear inverted pendulum's
    fastest rest-to-rest move across the widest track (recomputed here from pinocchio's CoM at
    the nominal posture and the robot file's foot): with the ratio at 2, TULip's 1.6 s shift is
    too short and is written longer, with a note; the other phases are TULip's."""
    import math
    import tomllib

    import pinocchio as pin

    import wpsynth.library.scaling as scaling
    from wpsynth.model.robot import load_robot

    monkeypatch.setattr(scaling, "SHIFT_TIME_RATIO", 2.0)
    folder = ROOT / "problems/tulip"
    text = scaling.library_text(folder)
    data = tomllib.loads(text)
    b = load_robot(folder / "robot.toml")
    q = b.standing_base_on_soles(b.nominal_joints)
    h = pin.centerOfMass(b.model, b.data, q)[2]
    D = data["track_width"] + data["turning"]["side_steps"][0]
    e = 0.5 * b.foot.width - data["zmp_margin"]
    fastest = 2.0 * math.sqrt(D * h / (9.81 * e))
    T = data["phases"]["zmp_shift"]["duration"]
    assert 2.0 * fastest <= T < 2.0 * fastest + 0.01 + 1e-9
    assert "pendulum" in text and f"takes {T} s" in text
    for name, (dur, deg, n) in scaling.TULIP_STATIC.items():
        if name != "zmp_shift":
            assert data["phases"][name] == {"duration": dur, "degree": deg, "samples": n}
