"""wpsynth.synthesis.postures: boundary postures re-verified with pinocchio, cache, failure."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import base_on_sole

from wpsynth.errors import SynthesisFailed
from wpsynth.model.dynamics import SymbolicBiped
from wpsynth.model.robot import Biped, Side
from wpsynth.model.zmp import zmp_pinocchio
from wpsynth.motion.flags import PostureFlag, Weight
from wpsynth.synthesis.postures import (
    POSTURE_LIMIT_MARGIN,
    PostureSolver,
    cache_dir,
    fcom_target,
    other_sole_target,
    stance_of,
)

TOL = 1e-8
DX = 0.1
FLAG_KINDS = ("stand", "front_left_rear", "front_right_front")


def nominal_track_width(b: Biped) -> float:
    """|y_left - y_right| of the sole frames at the nominal joints, base at identity."""
    data = b.model.createData()
    pin.framesForwardKinematics(b.model, data, b.configuration(b.nominal_joints))
    yl = data.oMf[b.sole_frame_ids[Side.LEFT]].translation[1]
    yr = data.oMf[b.sole_frame_ids[Side.RIGHT]].translation[1]
    return float(abs(yl - yr))


def make_flag(b: Biped, kind: str, dx: float = DX) -> PostureFlag:
    tw = nominal_track_width(b)
    if b.name == "tulip":
        assert abs(tw - 0.16) < 1e-12, f"robot='tulip' nominal track width {tw=}"
    if kind == "stand":
        return PostureFlag(tw)
    if kind == "front_left_rear":
        return PostureFlag(tw, Side.LEFT, dx, Weight.REAR)
    if kind == "front_right_front":
        return PostureFlag(tw, Side.RIGHT, dx, Weight.FRONT)
    raise ValueError(kind)


# expected by hand: (stance = loaded foot or left at stand, other sole target / (dx, tw) factors)
EXPECTED = {
    "stand": (Side.LEFT, (0.0, -1.0)),  # right sole beside the left one, at -y
    "front_left_rear": (Side.RIGHT, (1.0, 1.0)),  # left (front) sole ahead, at +y
    "front_right_front": (Side.RIGHT, (-1.0, 1.0)),  # left (rear) sole behind, at +y
}


@pytest.fixture(scope="module", params=["tulip", "talos"])
def solver(request: pytest.FixtureRequest) -> PostureSolver:
    sym: SymbolicBiped = request.getfixturevalue(f"sym_{request.param}")
    return PostureSolver(sym.biped, sym)


def _sole_centre(b: Biped, side: Side) -> np.ndarray:
    """Centre of the contact rectangle in the sole frame, by hand from the foot sizes."""
    f = b.foot
    x = 0.5 * (f.toe - f.heel)
    # the inner edge faces the other foot: -y for the left foot, +y for the right foot
    y = 0.5 * (f.outer - f.inner) * (1.0 if side is Side.LEFT else -1.0)
    return np.array([x, y])


@pytest.mark.parametrize("kind", FLAG_KINDS)
def test_posture_statically_stable_by_pinocchio(
    solver: PostureSolver, kind: str, wpsynth_cache: Path
) -> None:
    b = solver.biped
    robot = b.name
    flag = make_flag(b, kind)
    post = solver.posture(flag)
    flag_c = flag.canonical()
    tw, dx = flag_c.track_width, flag_c.dx
    stance, (fx, fy) = EXPECTED[kind]
    assert post.stance is stance and stance_of(flag_c) is stance, f"{robot=} {flag=} {post.stance=}"
    assert post.flag == flag_c, f"{robot=} {post.flag=}"
    target = np.array([fx * dx, fy * tw, 0.0])
    assert np.array_equal(other_sole_target(flag_c, stance), target), f"{robot=} {flag=}"
    # FCoM target: loaded sole centre, or midway between the sole centres at stand
    c_stance = _sole_centre(b, stance)
    if kind == "stand":
        fcom_ref = 0.5 * (c_stance + target[:2] + _sole_centre(b, stance.other))
    else:
        fcom_ref = c_stance
    fcom_wp = fcom_target(b, flag_c, stance)
    assert np.max(np.abs(fcom_wp - fcom_ref)) < 1e-15, f"{robot=} {flag=} {fcom_wp=} {fcom_ref=}"

    # pinocchio only from here: stance sole at the origin, flat
    qj = post.q_joints
    model = b.model
    data = model.createData()
    q = base_on_sole(b, qj, stance)
    pin.framesForwardKinematics(model, data, q)
    M_stance = data.oMf[b.sole_frame_ids[stance]]
    err = np.max(np.abs(M_stance.homogeneous - np.eye(4)))
    assert err < 1e-12, f"{robot=} {flag=} quantity='stance sole at origin' {err=}"
    M_other = data.oMf[b.sole_frame_ids[stance.other]]
    err = np.max(np.abs(M_other.translation - target))
    assert err < TOL, f"{robot=} {flag=} quantity='other sole position' {err=}"
    err = np.max(np.abs(M_other.rotation - np.eye(3)))
    assert err < TOL, f"{robot=} {flag=} quantity='other sole flat, along x' {err=}"
    com = pin.centerOfMass(model, data, q)
    err = np.max(np.abs(com[:2] - fcom_ref))
    assert err < TOL, f"{robot=} {flag=} quantity='FCoM' {err=}"
    assert com[2] > 0.3, f"{robot=} {flag=} CoM below the hips? {com=}"
    # the posture's own record agrees
    assert np.max(np.abs(post.com - com)) < 1e-10, f"{robot=} {flag=} {post.com=} {com=}"
    assert np.max(np.abs(post.other_sole_position - M_other.translation)) < 1e-10, f"{robot=}"
    # joints within the limits (and the margin, up to Ipopt's bound relaxation)
    lo, hi = b.limits.lower, b.limits.upper
    assert np.all((qj > lo) & (qj < hi)), f"{robot=} {flag=} {qj=}"
    slack = 1e-6
    assert np.all(qj >= lo + POSTURE_LIMIT_MARGIN - slack), f"{robot=} {flag=} margin {qj - lo=}"
    assert np.all(qj <= hi - POSTURE_LIMIT_MARGIN + slack), f"{robot=} {flag=} margin {hi - qj=}"
    # statically stable: ZMP at rest = FCoM, inside the support (feet flat and axis-aligned)
    zero = np.zeros(model.nv)
    zmp = zmp_pinocchio(model, data, q, zero, zero)
    assert np.max(np.abs(zmp - com[:2])) < 1e-10, f"{robot=} {flag=} {zmp=} {com=}"
    loaded = [stance] if kind != "stand" else [Side.LEFT, Side.RIGHT]
    xs, ys = [], []
    for side in loaded:
        M = data.oMf[b.sole_frame_ids[side]]
        for vx, vy in b.foot.vertices(side):
            p = M.act(np.array([vx, vy, 0.0]))
            xs.append(p[0])
            ys.append(p[1])
    margin = min(zmp[0] - min(xs), max(xs) - zmp[0], zmp[1] - min(ys), max(ys) - zmp[1])
    assert margin > 0.01, f"{robot=} {flag=} quantity='static margin' {margin=}"
    # cached on disk, in the test cache directory
    assert cache_dir() == wpsynth_cache
    files = list((wpsynth_cache / "postures").glob(f"{b.name}-*.json"))
    cached = [json.loads(f.read_text()).get(str(flag_c)) for f in files]
    assert any(c == qj.tolist() for c in cached), f"{robot=} {flag=} not cached in {files=}"


@pytest.mark.parametrize("kind", FLAG_KINDS)
def test_second_solver_reads_identical_posture_from_cache(solver: PostureSolver, kind: str) -> None:
    b = solver.biped
    robot = b.name
    flag = make_flag(b, kind)
    first = solver.posture(flag)
    again = PostureSolver(b, solver.sym)

    def no_solve(*args, **kwargs):
        raise AssertionError(f"{robot=} {flag=}: re-solved instead of reading the cache")

    again._solve = no_solve  # type: ignore[method-assign]
    second = again.posture(flag)
    assert second is not first
    assert second.q_joints.dtype == first.q_joints.dtype == np.float64
    assert second.q_joints.tobytes() == first.q_joints.tobytes(), (
        f"{robot=} {flag=} quantity='cached joints' diff={second.q_joints - first.q_joints}"
    )
    assert np.array_equal(second.com, first.com) and second.stance is first.stance


def test_memo_and_canonical_flag(solver: PostureSolver) -> None:
    b = solver.biped
    flag = make_flag(b, "front_left_rear")
    p1 = solver.posture(flag)
    assert solver.posture(flag) is p1, "memoised posture not returned"
    nudged = PostureFlag(flag.track_width + 2e-5, flag.front, flag.dx + 3e-5, flag.weight)
    assert solver.posture(nudged) is p1, f"robot={b.name!r} non-canonical flag re-solved"


def test_mirrored_flags_give_mirrored_postures(tulip: Biped, sym_tulip: SymbolicBiped) -> None:
    """TULip is mirror symmetric (nominal included): the ds posture with the left foot in front
    and the weight on the rear foot is the mirror image of the one with the right foot in front."""
    solver = PostureSolver(tulip, sym_tulip)
    ql = solver.posture(PostureFlag(0.16, Side.LEFT, DX, Weight.REAR)).q_joints
    qr = solver.posture(PostureFlag(0.16, Side.RIGHT, DX, Weight.REAR)).q_joints
    err = np.max(np.abs(tulip.mirror_joints(ql) - qr))
    assert err < 1e-6, f"robot='tulip' quantity='mirrored posture' {err=}"


def test_unreachable_flag_raises(solver: PostureSolver, wpsynth_cache: Path) -> None:
    b = solver.biped
    robot = b.name
    flag = make_flag(b, "front_right_front", dx=2.0)
    with pytest.raises(SynthesisFailed) as info:
        solver.posture(flag)
    msg = str(info.value)
    assert "posture" in msg and str(flag.canonical()) in msg, f"{robot=} {msg=}"
    assert info.value.status, f"{robot=} no solver status in {msg=}"
    # nothing cached for the failed flag
    for f in (wpsynth_cache / "postures").glob(f"{b.name}-*.json"):
        assert str(flag.canonical()) not in json.loads(f.read_text()), f"{robot=} cached failure"
