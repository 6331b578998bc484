"""Cyclic gaits: periodic cycles, moving flags and their joins, stops from every join, a walk
that changes speed twice, and a broken moving join refused.

One small moving library (the shipped TULip moving phases, gaits of 0.20 and 0.30 m, no static
family) is built once for the module; every check reads it back from the HDF5 file and
recomputes what it checks (Bezier evaluation, pinocchio through the dense verifier), never what
the build reported.
"""

from __future__ import annotations

import shutil
import tomllib

import h5py
import numpy as np
import pytest

from problems import PROBLEMS
from wpsynth.check.standard import STANDARD
from wpsynth.check.verify import verify
from wpsynth.errors import WalkError
from wpsynth.library.build import build_library, expand_library
from wpsynth.library.database import open_database
from wpsynth.library.graph import FlagGraph, gait_speeds
from wpsynth.model.robot import Side, load_robot_from_hdf5
from wpsynth.motion.flags import Join, MovingFlag, is_moving, parse_flag
from wpsynth.motion.primitive import sample_at
from wpsynth.walk.planner import plan_distance, plan_step_lengths
from wpsynth.walk.walk import Walk, build_walk, to_world, verify_walk

pytestmark = [pytest.mark.xdist_group("cyclic"), pytest.mark.slow]

LENGTHS = (0.20, 0.30)
TURN = 12.0  # [deg] the turn while walking at 0.20 m (an opening and a closing per side)
OPEN = "walk_transition_{}_L0.200_to_L0.200_yaw+0.0_to_yaw{:+.1f}"
CLOSE = "walk_transition_{}_L0.200_to_L0.200_yaw{:+.1f}_to_yaw+0.0"


def _library_toml() -> str:
    data = tomllib.loads((PROBLEMS / "tulip" / "library.toml").read_text())
    mv = data["moving"]["phases"]
    lines = [
        'robot = "robot.toml"',
        "step_lengths = [0.2]",
        "kinds = []",
        f"track_width = {data['track_width']}",
        f"clearance = {data['clearance']}",
        f"zmp_margin = {data['zmp_margin']}",
    ]
    for name, ph in data["phases"].items():
        lines += [f"[phases.{name}]", *(f"{k} = {v}" for k, v in ph.items())]
    lines += ["[weights]", *(f"{k} = {v}" for k, v in data["weights"].items())]
    lines += ["[moving]", f"step_lengths = {list(LENGTHS)}"]
    for name, ph in mv.items():
        lines += [f"[moving.phases.{name}]", *(f"{k} = {v}" for k, v in ph.items())]
    # the soles' rest rows hold to Ipopt's constraint tolerance, and so does the split of the
    # ground wrench across a join that changes the stance foot: 3e-6 N at the default 1e-7, below
    # 1e-9 N at 1e-9 (the shipped library keeps the default, see docs/benchmarks.md)
    ipopt = data["moving"].get("ipopt", {}) | {"constr_viol_tol": 1e-9}
    lines += ["[moving.ipopt]", *(f"{k} = {v!r}" for k, v in ipopt.items())]
    lines += ["[moving.turning]", f"step_length = {LENGTHS[0]}", f"yaws = [{TURN}]"]
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def moving_db(tmp_path_factory):
    folder = tmp_path_factory.mktemp("moving_lib")
    for f in ("robot.toml", "tulip.urdf"):
        shutil.copy(PROBLEMS / "tulip" / f, folder / f)
    (folder / "library.toml").write_text(_library_toml())
    out = folder / "moving.h5"
    rows = build_library(folder, out, workers=2, log=lambda m: None)
    bad = [(r.name, r.status) for r in rows if r.status not in ("verified", "stored")]
    assert not bad, bad
    return out


@pytest.fixture(scope="module")
def db(moving_db):
    with open_database(moving_db) as d:
        yield d


def _state(prim, t: float) -> np.ndarray:
    return np.vstack([prim.joints.evaluate(np.array([t]), r)[0] for r in range(3)])


def test_cycle_end_is_the_mirror_of_its_start(db, tulip):
    b = load_robot_from_hdf5(db.path)
    # the file holds the robot file's mirror map
    assert np.array_equal(b.mirror_permutation, tulip.mirror_permutation)
    assert np.array_equal(b.mirror_signs, tulip.mirror_signs)
    for L in LENGTHS:
        step = db.primitive(f"walk_step_left_L{L:.3f}")
        shift = db.primitive(f"walk_zmp_shift_to_left_L{L:.3f}")
        start = _state(step, 0.0)
        end = _state(shift, shift.duration)
        assert np.abs(end - b.mirror_joints(start)).max() < 1e-9
        # it moves: the join is not a static posture
        assert np.abs(start[1]).max() > 0.05
        # the step ends where the shift starts
        assert np.abs(_state(step, step.duration) - _state(shift, 0.0)).max() < 1e-9


def test_every_moving_join_is_exact_in_state_split_and_torque(db):
    assert _exact_joins(db) >= 8


def _exact_joins(db) -> int:
    """Check every moving join of ``db`` (state, split, torques; HDF5 round trip); returns
    how many joins it checked.
    """
    b = load_robot_from_hdf5(db.path)
    entries = db.entries()
    by_start: dict[str, list] = {}
    for e in entries:
        by_start.setdefault(e.start_flag, []).append(e)
    n = 0
    with h5py.File(db.path, "r") as f:
        stored = {k: {x: f["flags"][k][x][()] for x in "qva"} for k in f["flags"]}
    for e in entries:
        if not is_moving(e.end_flag):
            continue
        a = db.primitive(e.name)
        # the HDF5 round trip: the stored flag state equals the primitive's end
        end = _state(a, a.duration)
        assert np.abs(end - np.vstack([stored[e.end_flag][x] for x in "qva"])).max() < 1e-9
        for nxt in by_start.get(e.end_flag, []):
            p = db.primitive(nxt.name)
            assert np.abs(end - _state(p, 0.0)).max() < 1e-9, (e.name, nxt.name)
            # the split between the feet and the torques on both sides of the join, in the
            # world frame of a two-primitive gait (the later primitive may be rooted at the
            # other foot): each side evaluated in its own primitive
            g = Walk("join", b, [a, p])
            A = to_world(sample_at(a, b, np.array([a.duration])), g.segments[0].placement)
            B = to_world(sample_at(p, b, np.array([0.0])), g.segments[1].placement)
            for side in ("left", "right"):
                k = f"contact_wrench_{side}"
                assert np.abs(A[k] - B[k]).max() < 1e-6, (e.name, nxt.name, side)
            assert np.abs(A["joint_torque"] - B["joint_torque"]).max() < 1e-6, (e.name, nxt.name)
            assert np.abs(A["base_position"] - B["base_position"]).max() < 1e-9
            n += 1
    return n


def test_asymmetric_robot_solves_both_halves_of_its_gait(tmp_path):
    """A robot whose dynamics are not mirror-symmetric (TULip with 1 % more mass on its left
    knee): the right half of the gait is solved, not mirrored (a mirror image's stored forces
    are another robot's), it joins the cycle at both lift-offs, and every moving join of the
    library, mirror images that were kept included, is exact in state, split and torques.
    """
    urdf = (PROBLEMS / "tulip" / "tulip.urdf").read_text()
    knee = urdf.index('<link name="left_knee_link">')
    at = urdf.index('<mass value="0.75"/>', knee)
    urdf = urdf[:at] + '<mass value="0.7575"/>' + urdf[at + len('<mass value="0.75"/>') :]
    (tmp_path / "tulip.urdf").write_text(urdf)
    shutil.copy(PROBLEMS / "tulip" / "robot.toml", tmp_path / "robot.toml")
    text = _library_toml().split("[moving.turning]")[0]
    text = text.replace(f"step_lengths = {list(LENGTHS)}", "step_lengths = [0.2]")
    (tmp_path / "library.toml").write_text(text)
    # the gait, its start and its stop from lift-off as explicit specifications (the stop from
    # touch-down adds two full-size solves and nothing this test checks)
    for spec in expand_library(tmp_path / "library.toml"):
        if spec.join is not Join.TOUCHDOWN:
            (tmp_path / f"{spec.name}.toml").write_text(spec.to_toml())
    (tmp_path / "library.toml").unlink()
    out = tmp_path / "asym.h5"
    rows = build_library(tmp_path, out, workers=2, log=lambda m: None)
    bad = [(r.name, r.status) for r in rows if r.status not in ("verified", "stored")]
    assert not bad, bad
    with open_database(out) as d:
        assert not load_robot_from_hdf5(d.path).is_mirror_symmetric
        names = {e.name for e in d.entries()}
        for n in ("walk_step_right_L0.200", "walk_zmp_shift_to_right_L0.200"):
            assert n in names, sorted(names)
            assert d.primitive(n).mirrored_from is None, n
        assert {"walk_start_right_L0.200", "walk_stop_right_L0.200"} <= names
        assert _exact_joins(d) >= 6
        # the periodic walk verifies densely (both halves, joins included)
        graph = FlagGraph.from_database(d, "moving")
        gait = build_walk(d, plan_distance(graph, 1.0, 0.2), "asym")
        rep = verify_walk(gait)
        assert rep.passed, rep.summary()


def test_every_moving_flag_has_a_verified_stop(db):
    b = load_robot_from_hdf5(db.path)
    graph = FlagGraph.from_database(db, "moving")
    moving = [f for f in graph.flags if is_moving(f)]
    turned = [f for f in moving if parse_flag(f).yaw]
    assert len(moving) - len(turned) == 4 * len(LENGTHS)  # two joins, either foot in front
    assert len(turned) == 2  # the turned lift-off join, either way
    for f in moving:
        stops = [e for e in graph.out_edges[f] if e.kind == "stop"]
        assert stops, f
        for e in stops:
            # recomputed here on the dense grid, not read from the stored verdict
            assert verify(db.primitive(e.name), b).passed, e.name
            assert parse_flag(e.end).is_stand
    joins = {parse_flag(f).at for f in moving}
    assert joins == {Join.LIFTOFF, Join.TOUCHDOWN}


def test_gait_speeds_are_the_cycle_periods(db):
    graph = FlagGraph.from_database(db, "moving")
    speeds = gait_speeds(graph)
    for L in LENGTHS:
        step = db.entry(f"walk_step_left_L{L:.3f}")
        shift = db.entry(f"walk_zmp_shift_to_left_L{L:.3f}")
        T = step.duration + shift.duration
        assert speeds[round(L, 4)] == pytest.approx(L / (2 * T), rel=1e-3)


def test_a_walk_that_changes_speed_twice_verifies_densely(db):
    graph = FlagGraph.from_database(db, "moving")
    plan = plan_step_lengths(graph, [0.2, 0.2, 0.3, 0.3, 0.2])
    names = plan.names
    assert any("transition" in n and "L0.200_to_L0.300" in n for n in names)
    assert any("transition" in n and "L0.300_to_L0.200" in n for n in names)
    assert all(n.startswith("walk_") for n in names)
    gait = build_walk(db, plan, "speeds")
    report = verify_walk(gait)
    assert report.passed, report.failures()
    assert report.checks["join_torque_jump"].worst <= STANDARD.join_tau_max


def test_a_moving_walk_keeps_the_gait_speed(db):
    # 1 m at the 0.30 m gait: its average speed, start and stop included, recomputed from the
    # placed gait, lies between the start's and the periodic speed L / (2 T)
    graph = FlagGraph.from_database(db, "moving")
    plan = plan_distance(graph, 1.05, 0.3)
    gait = build_walk(db, plan, "fast")
    first = gait.footsteps[0].position[0] + gait.footsteps[1].position[0]
    last = gait.footsteps[-1].position[0] + gait.footsteps[-2].position[0]
    travelled = 0.5 * (last - first)
    assert travelled == pytest.approx(1.05, abs=1e-6)
    periodic = gait_speeds(graph)[0.3]
    assert 0.5 * periodic < travelled / gait.duration < periodic


def test_a_broken_moving_join_is_refused(db):
    start = db.primitive("walk_start_left_L0.200")
    # the start ends at the lift-off of the 0.20 m gait; the 0.30 m step starts at another one
    wrong = db.primitive("walk_step_right_L0.300")
    assert isinstance(parse_flag(start.end_flag), MovingFlag)
    b = load_robot_from_hdf5(db.path)
    with pytest.raises(WalkError, match="ends at walk.* but walk_step_right_L0.300 starts at walk"):
        Walk("broken", b, [start, wrong])


def test_a_stored_gait_is_restored_into_an_empty_cache(moving_db, db, tulip, wpsynth_cache):
    from wpsynth.library.build import folder_specs
    from wpsynth.library.worker import restore_cycle
    from wpsynth.synthesis.cycle import canonical_cycle, gait_flags, gait_states, is_cycle_cached

    cycles = [s for s in folder_specs(moving_db.parent) if s.kind.value == "cycle"]
    for f in (wpsynth_cache / "gaits").glob("cycle_*.npz"):
        f.unlink()
    with h5py.File(moving_db, "r") as f:
        stored = {k: np.vstack([f["flags"][k][x][()] for x in "qva"]) for k in f["flags"]}
    for spec in cycles:
        canon = canonical_cycle(spec, spec.step_length)
        assert not is_cycle_cached(canon)
        restore_cycle(moving_db, tulip, spec)
        states = gait_states(tulip, canon)
        for flag in (str(x) for x in gait_flags(spec, spec.step_length)):
            s = states.state(tulip, parse_flag(flag))
            want = stored[flag]
            got = np.vstack([s.q_joints, s.v_joints, s.a_joints])
            assert np.abs(got - want).max() < 1e-9, flag


def test_turn_while_walking_joins_exactly(db, tulip):
    """The opening of a left turn ends where its closing starts (the turned join, solved with the
    closing as one NLP), to 1e-9 in
    q, q', q'' by Bezier evaluation; the turned join is the mirror image of the canonical
    closing's free start; the soles are at rest there and the left foot lands turned by 12 deg
    (pinocchio forward kinematics of the stored joints).
    """
    import pinocchio as pin

    from wpsynth.motion.primitive import rooted_base_state

    opening = db.primitive(OPEN.format("left", TURN))
    closing = db.primitive(CLOSE.format("right", TURN))  # the mirror of the canonical closing
    canonical = db.primitive(CLOSE.format("left", -TURN))
    assert opening.end_flag == closing.start_flag and parse_flag(opening.end_flag).yaw == TURN
    # the canonical closing was solved with its (right) opening as one NLP, and kept
    start_of = db.attribute(CLOSE.format("left", -TURN), "solver_start", "")
    assert start_of == "solved with " + OPEN.format("right", -TURN), start_of
    end, start = _state(opening, opening.duration), _state(closing, 0.0)
    for a, b in zip(end, start, strict=True):
        assert np.abs(a - b).max() <= STANDARD.flag_state_max
    for a, b in zip(start, _state(canonical, 0.0), strict=True):
        assert np.abs(a - tulip.mirror_joints(b)).max() <= STANDARD.flag_state_max
    assert np.abs(end[1]).max() > 1e-2  # the joints move through the join
    qj = end[0]
    q, _, _ = rooted_base_state(tulip, opening.stance, qj, 0 * qj, 0 * qj)
    d = tulip.model.createData()
    pin.framesForwardKinematics(tulip.model, d, q)
    M = d.oMf[tulip.sole_frame_ids[opening.stance]].actInv(d.oMf[tulip.sole_frame_ids[Side.LEFT]])
    assert np.degrees(np.arctan2(M.rotation[1, 0], M.rotation[0, 0])) == pytest.approx(TURN)
    assert abs(M.rotation[2, 2] - 1.0) < 1e-9 and abs(M.translation[2]) < 1e-9  # flat


@pytest.mark.parametrize("side", ["left", "right"])
def test_moving_turns_walk_a_curve(db, side):
    """Three turns while walking, either way, between a start and a stop: the walk verifies
    densely in the world frame and its heading ends turned by three times the yaw.
    """
    other = "right" if side == "left" else "left"
    sign = 1.0 if side == "left" else -1.0
    seq = [f"walk_start_{side}_L0.200", f"walk_step_{other}_L0.200",
           f"walk_zmp_shift_to_{other}_L0.200"]  # fmt: skip
    seq += [OPEN.format(side, sign * TURN), CLOSE.format(other, sign * TURN)] * 3
    seq += [f"walk_stop_{side}_L0.200"]
    gait = Walk("curve", load_robot_from_hdf5(db.path), [db.primitive(n) for n in seq])
    yaw = np.degrees(np.arctan2(gait.end_pose.rotation[1, 0], gait.end_pose.rotation[0, 0]))
    assert yaw == pytest.approx(sign * 3 * TURN, abs=1e-6)
    rep = verify_walk(gait, gait.sample())
    assert rep.passed, rep.failures()


def test_a_cached_turn_closing_is_not_solved_again(moving_db):
    """The canonical closing defines its turned join: once cached, a build takes it from the
    cache (as a cycle), so the openings pinned to that state keep joining it.
    """
    from wpsynth.library.build import expand_library, synthesise_in_worker
    from wpsynth.synthesis.cycle import load_cycle

    folder = moving_db.parent
    spec = next(s for s in expand_library(folder / "library.toml")
                if s.name == CLOSE.format("left", -TURN))  # fmt: skip
    canon = spec.turn_closing_spec(spec.step_length, spec.from_yaw)
    cached = load_cycle(canon)
    assert cached is not None
    rec = synthesise_in_worker(spec, False)[0]
    assert rec.stats["status"] == "cached turn closing" and rec.report.passed
    for a, b in zip(rec.prim.joints.coefficients, cached.joints.coefficients, strict=True):
        assert np.array_equal(a, b)


def test_join_check_sees_stored_forces_that_are_not_the_robots(db, tulip):
    """At the end of a moving ZMP shift the stance (rear) sole is unloaded and the front foot's
    stored forces carry the weight: 1 % less stored force leaves ~1.5 N on the unloaded sole
    (the sampled split is the feasible one nearest the stored forces), which the build's join
    check refuses, as it does a mirror image of an asymmetric robot.
    """
    from dataclasses import replace

    from wpsynth.library.solving import unloaded_at_join

    shift = db.primitive("walk_zmp_shift_to_left_L0.200")
    end = parse_flag(shift.end_flag)
    assert unloaded_at_join(shift, tulip, shift.duration, end)
    lighter = replace(
        shift, other_forces=[None if f is None else 0.99 * f for f in shift.other_forces]
    )
    assert not unloaded_at_join(lighter, tulip, shift.duration, end)
