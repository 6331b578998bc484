"""Turning and side steps: the feet's relative pose in flags, postures turned by pinocchio's
account, the separating-line collision rows, and a turning step whose mirror image turns the
other way (both verified on the dense grid).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from problems import PROBLEMS, small_step_spec
from wpsynth.check.verify import verify
from wpsynth.errors import SpecError
from wpsynth.library.build import expand_library
from wpsynth.model.robot import Side
from wpsynth.model.support import polygon_separation
from wpsynth.motion.flags import PostureFlag, Weight, parse_flag, relative_pose
from wpsynth.motion.mirror import mirror_flag, mirror_name, mirror_primitive
from wpsynth.motion.primitive import rooted_base_state
from wpsynth.synthesis.layouts import primitive_flags
from wpsynth.synthesis.postures import PostureSolver, sole_centre
from wpsynth.synthesis.separation import FOOT_GAP, separating_lines
from wpsynth.synthesis.spec import PhaseSpec, parse_spec
from wpsynth.synthesis.synthesizer import synthesizer_for


def _se2(x: float, y: float, a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, x], [s, c, y], [0.0, 0.0, 1.0]])


@pytest.mark.parametrize("front", [Side.LEFT, Side.RIGHT])
@pytest.mark.parametrize("yaw", [-30.0, -7.5, 0.0, 12.0, 30.0])
def test_relative_pose_seen_from_either_foot_is_one_placement(front, yaw):
    flag = PostureFlag(0.17, front, 0.12, Weight.REAR, yaw=yaw)
    from_left = _se2(*relative_pose(flag, Side.LEFT))  # the right sole in the left's frame
    from_right = _se2(*relative_pose(flag, Side.RIGHT))
    assert np.allclose(from_left @ from_right, np.eye(3), atol=1e-12)
    # the front foot in the rear foot's frame: (dx, +-w) and the yaw, by definition
    rear = front.other
    x, y, a = relative_pose(flag, rear)
    assert (x, y) == pytest.approx((0.12, front.lateral_sign * 0.17)) and a == pytest.approx(
        np.radians(yaw)
    )


def test_flag_strings_with_yaw():
    f = PostureFlag(0.16, Side.LEFT, 0.1, Weight.REAR, yaw=20.0)
    assert str(f) == "ds[front=left,dx=0.1000,w=0.1600,yaw=+20.00,weight=rear]"
    assert parse_flag(str(f)) == f
    assert str(PostureFlag(0.16, Side.LEFT, 0.1, Weight.REAR)) == (
        "ds[front=left,dx=0.1000,w=0.1600,weight=rear]"
    )  # straight flags keep their names
    m = mirror_flag(f)
    assert m.front is Side.RIGHT and m.yaw == -20.0
    with pytest.raises(ValueError, match="parallel"):
        PostureFlag(0.16, yaw=5.0)
    assert mirror_name("step_left_L0.200_yaw+0.0_to_yaw+20.0") == (
        "step_right_L0.200_yaw+0.0_to_yaw-20.0"
    )


def test_turned_posture_by_forward_kinematics(tulip):
    """The solved posture of a turned flag puts the other sole where the flag says (pinocchio
    forward kinematics of the joints, stance sole at the origin) and the FCoM on the loaded sole.
    """
    flag = PostureFlag(0.16, Side.LEFT, 0.1, Weight.REAR, yaw=25.0)
    post = PostureSolver(tulip).posture(flag)
    stance = post.stance
    assert stance is Side.RIGHT
    q, _, _ = rooted_base_state(tulip, stance, post.q_joints, 0 * post.q_joints, 0 * post.q_joints)
    d = tulip.model.createData()
    pin.framesForwardKinematics(tulip.model, d, q)
    M_stance = d.oMf[tulip.sole_frame_ids[stance]]
    M_other = M_stance.actInv(d.oMf[tulip.sole_frame_ids[stance.other]])
    R = M_other.rotation
    assert np.degrees(np.arctan2(R[1, 0], R[0, 0])) == pytest.approx(25.0, abs=1e-6)
    assert abs(R[2, 2] - 1.0) < 1e-9  # flat
    assert M_other.translation[:2] == pytest.approx([0.1, 0.16], abs=1e-7)
    com = pin.centerOfMass(tulip.model, d, q)
    c = M_stance.actInv(pin.SE3(np.eye(3), com)).translation
    assert c[:2] == pytest.approx(sole_centre(tulip, stance), abs=1e-7)


def test_sole_separation_closed_forms():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    # apart by 0.5 along x, overlapping by 0.25
    assert polygon_separation(sq[None], (sq + [1.5, 0])[None])[0] == pytest.approx(0.5)
    assert polygon_separation(sq[None], (sq + [0.75, 0.2])[None])[0] == pytest.approx(-0.25)
    # a diamond (the square turned 45 deg) whose left corner is 0.2 right of the square
    h = np.sqrt(0.5)
    diamond = np.array([[0, 0], [h, -h], [2 * h, 0], [h, h]]) + [1.2, 0.5]
    assert polygon_separation(sq[None], diamond[None])[0] == pytest.approx(0.2)


@pytest.mark.parametrize("a,b", [(0.0, 30.0), (-30.0, 0.0)])
def test_separating_lines_separate_the_flag_footprints(tulip, a, b):
    """The collision rows' lines at the first and last swing samples have the swing sole, at
    the start and end flags' relative poses, FOOT_GAP beyond them and the stance sole behind.
    """
    spec = small_step_spec("tulip", from_yaw=a, to_yaw=b)
    syn = synthesizer_for(spec)
    nlp = syn.build(spec)
    lines = separating_lines(nlp, tulip, spec)
    keys = sorted(lines)
    st = tulip.foot.vertices(spec.stance)
    for key, flag in ((keys[0], primitive_flags(spec)[0]), (keys[-1], primitive_flags(spec)[1])):
        n, c = lines[key]
        x, y, yaw = relative_pose(flag, spec.stance)
        cs, sn = np.cos(yaw), np.sin(yaw)
        sw = tulip.foot.vertices(spec.swing) @ np.array([[cs, sn], [-sn, cs]]) + [x, y]
        assert (sw @ n).min() >= c - 1e-12
        assert (st @ n).max() <= c - FOOT_GAP + 1e-12


def test_straight_steps_keep_the_lateral_collision_row(tulip):
    spec = small_step_spec("tulip")
    lines = separating_lines(synthesizer_for(spec).build(spec), tulip, spec)
    for n, c in lines.values():
        assert n == pytest.approx([0.0, 1.0]) and c == pytest.approx(tulip.foot.inner + FOOT_GAP)


@pytest.fixture(scope="module")
def turning_step(tulip):
    spec = small_step_spec("tulip", from_yaw=0.0, to_yaw=20.0)
    # 12 pre-swing samples: the toe edge turns the foot by 20 deg there, and with 8 its corner
    # slid 0.15 mm between them (check.contact's contact_slide holds 0.1 mm)
    pre = spec.phases["pre_swing"]
    spec = spec.with_changes(
        phases={**spec.phases, "pre_swing": PhaseSpec(pre.duration, pre.degree, 12)}
    )
    prim, res = synthesizer_for(spec).solve(spec)
    assert res.found, res.status
    return spec, prim


def _end_yaw(biped, prim) -> float:
    """Yaw [deg] of the non-stance sole in the stance sole frame at the end (pinocchio)."""
    qj = prim.joints.evaluate(np.array([prim.duration]))[0]
    q, _, _ = rooted_base_state(biped, prim.stance, qj, 0 * qj, 0 * qj)
    d = biped.model.createData()
    pin.framesForwardKinematics(biped.model, d, q)
    M = d.oMf[biped.sole_frame_ids[prim.stance]].actInv(d.oMf[biped.sole_frame_ids[prim.other]])
    return float(np.degrees(np.arctan2(M.rotation[1, 0], M.rotation[0, 0])))


def test_turning_step_turns_and_verifies(tulip, turning_step):
    spec, prim = turning_step
    assert prim.end_flag == "ds[front=left,dx=0.1000,w=0.1600,yaw=+20.00,weight=rear]"
    assert _end_yaw(tulip, prim) == pytest.approx(20.0, abs=1e-6)
    rep = verify(prim, tulip, prim.sample(tulip, 0.005))
    assert rep.passed, rep.failures()
    sep = rep.checks["foot_separation"]
    assert sep.worst > 0.0


def test_mirrored_turning_step_turns_the_other_way(tulip, turning_step):
    spec, prim = turning_step
    m = mirror_primitive(prim, tulip)
    assert m.stance is Side.LEFT
    assert m.end_flag == str(mirror_flag(prim.end_flag))
    assert m.end_flag == str(primitive_flags(_mirror_spec_of(spec))[1])
    assert _end_yaw(tulip, m) == pytest.approx(-20.0, abs=1e-6)
    rep = verify(m, tulip, m.sample(tulip, 0.005))
    assert rep.passed, rep.failures()


def _mirror_spec_of(spec):
    return spec.with_changes(
        swing=spec.swing.other, from_yaw=-spec.from_yaw + 0.0, to_yaw=-spec.to_yaw + 0.0
    )


def test_library_turning_table_and_mirror_specs():
    specs = expand_library(PROBLEMS / "tulip" / "library.toml")
    names = {s.name for s in specs}
    for psi in (10, 20, 30):
        assert f"step_left_L0.200_yaw+0.0_to_yaw+{psi}.0" in names
        assert f"step_left_L0.200_yaw-{psi}.0_to_yaw+0.0" in names
        assert f"zmp_shift_to_left_L0.200_yaw+{psi}.0" in names
    assert {"step_left_L0.100_w0.160_to_w0.210", "step_left_L0.100_w0.210_to_w0.160"} <= names
    by = {s.name: s for s in specs}
    m = by["step_left_L0.200_yaw+0.0_to_yaw+20.0"].mirrored()
    assert m.name == "step_right_L0.200_yaw+0.0_to_yaw-20.0" and m.to_yaw == -20.0
    f0, f1 = primitive_flags(m)
    assert str(f1) == str(mirror_flag(primitive_flags(by[mirror_name(m.name)])[1]))
    sh = by["zmp_shift_to_left_L0.100_w0.210"].mirrored()
    assert sh.name == "zmp_shift_to_right_L0.100_w0.210" and sh.track_width == 0.21


@pytest.mark.parametrize(
    "extra,field",
    [
        ('kind = "step"\nswing = "left"\nstep_length = 0.2\nyaw = 10.0', "yaw"),
        ('kind = "start"\nswing = "left"\nstep_length = 0.2\nto_yaw = 10.0', "to_yaw"),
        ('kind = "step"\nswing = "left"\nstep_length = 0.2\nto_yaw = 80.0', "to_yaw"),
        ('kind = "zmp_shift"\nfront = "left"\nstep_length = 0.2\nfrom_yaw = 5.0', "from_yaw"),
    ],
)
def test_bad_turning_fields(extra, field):
    base = (PROBLEMS / "tulip" / "step_L0.20.toml").read_text()
    body = "\n".join(
        ln for ln in base.splitlines() if not ln.startswith(("kind", "swing", "step_length"))
    )
    text = extra + "\n" + body
    if 'kind = "zmp_shift"' in extra or 'kind = "start"' in extra:
        text = text.replace("[phases.pre_swing]", "[phases.shift]\nduration = 1.0\ndegree = 8\n"
                            "samples = 8\n[phases.pre_swing]")  # fmt: skip
    if 'kind = "zmp_shift"' in extra:
        text = text.split("[phases.pre_swing]")[0]
    with pytest.raises(SpecError, match=field):
        parse_spec(text, PROBLEMS / "tulip" / "x.toml")


def test_an_asymmetric_robot_solves_its_right_turn_closing():
    """A moving turn of Romeo (not mirror-symmetric: its trunk's products of inertia): the left
    opening ends at the turned join with the left foot in front, which the right closing's own
    (free) start defines, not the mirror image of the left closing's; TULip's mirror-symmetric
    opening joins the left closing's mirror image. Read from the library's specs, no solve.
    """
    from wpsynth.library.expand import folder_specs
    from wpsynth.library.solving import defines_its_start
    from wpsynth.library.worker import gaits_needed
    from wpsynth.model.robot import load_robot
    from wpsynth.synthesis.cycle import canonical_closing

    for robot, symmetric in (("romeo", False), ("tulip", True)):
        specs = folder_specs(PROBLEMS / robot)
        assert load_robot(specs[0].robot_path).is_mirror_symmetric is symmetric
        closing = next(s for s in specs if s.is_turn_closing)
        opening = next(s for s in specs if s.moving and s.to_yaw > 0 and not s.is_turn_closing)
        assert defines_its_start(closing)
        assert defines_its_start(closing.mirrored()) is not symmetric
        joins = [g for g in gaits_needed(opening, symmetric, False) if g.is_turn_closing]
        assert len(joins) == 1
        # it ends with the left foot in front: the right closing, or the left one mirrored
        assert joins[0].swing is (Side.LEFT if symmetric else Side.RIGHT), robot
        assert joins[0] == canonical_closing(joins[0])
        # the task that stops from the turned join solves the mirror image too: it waits for
        # the closing of either foot (a robot that is not symmetric), or the one
        stop = next(s for s in specs if s.moving and s.kind.value == "stop" and s.from_yaw)
        closings = {g.swing for g in gaits_needed(stop, symmetric) if g.is_turn_closing}
        assert closings == ({Side.LEFT} if symmetric else {Side.LEFT, Side.RIGHT}), robot


def test_pair_link_rows_against_the_boundary_rows():
    """The rows that join an opening's end to its closing's start (synthesis.pair) vanish
    exactly where the closing's first coefficients are the opening's end state written by
    solve.boundary_rows (state read by motion.primitive.bezier_end_state), and see a change
    of any one of those coefficients; both NLPs are stubs with the same index layout.
    """
    from types import SimpleNamespace

    from wpsynth.motion.primitive import bezier_end_state
    from wpsynth.synthesis.pair import link_rows
    from wpsynth.synthesis.solve import BoundaryState, boundary_rows

    n, (da, Ta), (db, Tb) = 3, (7, 0.31), (6, 0.12)

    def stub(d: int, first: int, name: str, nx: int):
        ph = SimpleNamespace(degree=d, name=name)
        return SimpleNamespace(phases=(ph,), index={f"Cq_{name}": (first, first + n * (d + 1))},
                               nx=nx)  # fmt: skip

    a, b = stub(da, 5, "shift", 40), stub(db, 2, "pre_swing", 30)
    rng = np.random.default_rng(3)
    x = rng.normal(size=a.nx + b.nx)
    C = x[5 : 5 + n * (da + 1)].reshape(da + 1, n, order="F")
    rows = boundary_rows(BoundaryState(*bezier_end_state(C, Ta, True)), db, Tb, at_end=False)
    for j in range(n):
        x[a.nx + 2 + j * (db + 1) : a.nx + 2 + j * (db + 1) + 3] = rows[:, j]
    L = np.array(link_rows(a, Ta, b, Tb))
    assert L.shape == (3 * n, a.nx + b.nx)
    assert np.abs(L @ x).max() < 1e-12
    for k in range(3):
        for j in range(n):
            y = x.copy()
            y[a.nx + 2 + j * (db + 1) + k] += 1e-3
            assert np.abs(L @ y).max() > 1e-4


def test_opening_of_a_closing_lands_where_the_closing_starts():
    """The opening a closing is solved with: the other foot's moving transition of the same
    gait, ending in the turned join the closing starts from and starting in the straight join
    the closing ends in (flags read from both specs).
    """
    from wpsynth.library.expand import folder_specs
    from wpsynth.synthesis.layouts import primitive_flags
    from wpsynth.synthesis.pair import opening_of

    specs = folder_specs(PROBLEMS / "tulip")
    closing = next(s for s in specs if s.is_turn_closing)
    opening = opening_of(closing)
    assert opening.swing is closing.swing.other and not opening.is_turn_closing
    assert primitive_flags(opening)[1] == primitive_flags(closing)[0]
    # both ends of the turn are the gait's straight lift-off with the same foot in front
    assert primitive_flags(opening)[0] == primitive_flags(closing)[1]
    with pytest.raises(ValueError):
        opening_of(opening)
