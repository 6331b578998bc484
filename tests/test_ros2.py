"""wpsynth export --ros2-bag: the bag read back with rosbags, every message against the HDF5 samples
(the walk of the session's small library, ``xdist_group("walk")``, and one of its primitives)."""

from __future__ import annotations

import numpy as np
import pytest

from wpsynth.cli import main
from wpsynth.view.motion import load_motion, motion_names
from wpsynth.view.ros2 import TOPICS, footstep_pose, nanoseconds, read_ros2_bag, root_link
from wpsynth.walk.walk_file import read_walk

pytestmark = [pytest.mark.xdist_group("walk"), pytest.mark.slow]


@pytest.fixture(scope="module")
def walk_file(walk_db, tmp_path_factory):
    out = tmp_path_factory.mktemp("ros2") / "walk.h5"
    rc = main(["plan", str(walk_db), "--distance", "0.4", "--step-length", "0.2", "-o", str(out)])
    assert rc == 0
    return out


def _check_bag(bag, motion):
    msgs = read_ros2_bag(bag)
    assert set(msgs) == set(TOPICS)
    s, biped = motion.samples, motion.biped
    n = len(motion.t)
    ns = nanoseconds(motion.t - motion.t[0])
    names = list(biped.joint_names)
    # the trajectory: one message, one point per sample
    ((stamp, traj),) = msgs["/joint_trajectory"]
    assert stamp == 0 and traj.header.frame_id == "world" and traj.joint_names == names
    assert len(traj.points) == n
    for i, p in enumerate(traj.points):
        assert np.array_equal(p.positions, s["joint_position"][i])
        assert np.array_equal(p.velocities, s["joint_velocity"][i])
        assert np.array_equal(p.accelerations, s["joint_acceleration"][i])
        assert np.array_equal(p.effort, s["joint_torque"][i])
        assert p.time_from_start.sec * 10**9 + p.time_from_start.nanosec == ns[i]
    # joint states at the stored rate
    states = msgs["/joint_states"]
    assert [t for t, _ in states] == ns.tolist()
    for i, (t, m) in enumerate(states):
        assert m.header.stamp.sec * 10**9 + m.header.stamp.nanosec == t
        assert m.name == names
        assert np.array_equal(m.position, s["joint_position"][i])
        assert np.array_equal(m.velocity, s["joint_velocity"][i])
        assert np.array_equal(m.effort, s["joint_torque"][i])
    # the floating base
    tf = msgs["/tf"]
    assert [t for t, _ in tf] == ns.tolist()
    base = root_link(biped.urdf_text)
    for i, (_, m) in enumerate(tf):
        (x,) = m.transforms
        assert (x.header.frame_id, x.child_frame_id) == ("world", base)
        tr, r = x.transform.translation, x.transform.rotation
        assert [tr.x, tr.y, tr.z] == s["base_position"][i].tolist()
        assert [r.x, r.y, r.z, r.w] == s["base_quaternion"][i].tolist()
    # the footsteps
    ((stamp, arr),) = msgs["/footsteps"]
    assert stamp == 0 and len(arr.markers) == len(motion.footprints)
    for k, mk in enumerate(arr.markers):
        centre, q = footstep_pose(motion, k)
        assert (mk.ns, mk.id, mk.type, mk.header.frame_id) == ("footsteps", k, 1, "world")
        p, o = mk.pose.position, mk.pose.orientation
        assert np.allclose([p.x, p.y, p.z], centre, atol=1e-12)
        assert np.allclose([o.x, o.y, o.z, o.w], q, atol=1e-12)
        assert [mk.scale.x, mk.scale.y] == [biped.foot.length, biped.foot.width]
    ((_, desc),) = msgs["/robot_description"]
    assert desc.data == biped.urdf_text
    return arr


def test_walk_bag_matches_the_samples(walk_file, tmp_path, capsys):
    bag = tmp_path / "walk_bag"
    assert main(["export", str(walk_file), "--ros2-bag", str(bag)]) == 0
    assert "/joint_trajectory" in capsys.readouterr().out
    assert sorted(p.name for p in bag.iterdir()) == ["metadata.yaml", "walk_bag.mcap"]
    motion = load_motion(walk_file)
    arr = _check_bag(bag, motion)
    # the footstep markers are the walk's footsteps (sole frame origin, heading)
    fs = read_walk(walk_file).footsteps
    foot = motion.biped.foot
    for mk, p, yaw in zip(arr.markers, fs["position"], fs["yaw"], strict=True):
        o = mk.pose.orientation
        assert 2 * np.arctan2(o.z, o.w) == pytest.approx(yaw, abs=1e-9)
        assert abs(mk.pose.position.z - 0.002) < 1e-9
        # the sole rectangle's centre is (toe - heel) / 2 ahead of the sole frame origin
        ahead = np.hypot(mk.pose.position.x - p[0], mk.pose.position.y - p[1])
        assert ahead == pytest.approx(abs(foot.toe - foot.heel) / 2, abs=1e-9)
    # an existing folder is refused in one line, nothing changes
    assert main(["export", str(walk_file), "--ros2-bag", str(bag)]) == 2
    assert "exists already" in capsys.readouterr().err


def test_primitive_bag_sqlite3(walk_db, tmp_path):
    name = next(n for n in motion_names(walk_db)["primitives"] if n.startswith("step_"))
    bag = tmp_path / "step_bag"
    assert main(["export", str(walk_db), name, "--ros2-bag", str(bag), "--storage", "sqlite3"]) == 0
    assert (bag / "step_bag.db3").is_file()
    _check_bag(bag, load_motion(walk_db, name))
