"""A primitive or a walk as a ROS 2 bag, written with ``rosbags`` (pure Python, no ROS install).

Topics (message definitions of ROS 2 Jazzy; every stamp is the sample time, from 0 s):

* ``/joint_trajectory`` — ``trajectory_msgs/msg/JointTrajectory``, one message at t = 0: the URDF
  names of the actuated joints (``/robot/joint_names``) and one point per stored sample with
  positions, velocities, accelerations, efforts and ``time_from_start`` = t;
* ``/joint_states`` — ``sensor_msgs/msg/JointState`` at every stored sample (the stored rate):
  position, velocity, effort;
* ``/tf`` — ``tf2_msgs/msg/TFMessage`` at every stored sample: the floating base, frame
  :data:`WORLD_FRAME` to the URDF's root link (``base_position``, ``base_quaternion``);
* ``/footsteps`` — ``visualization_msgs/msg/MarkerArray``, one message at t = 0: a flat ``CUBE``
  per footprint (namespace ``footsteps``, id = its index, pose = centre of the sole rectangle,
  scale = foot length x width x :data:`FOOTSTEP_THICKNESS`, left blue, right red);
* ``/robot_description`` — ``std_msgs/msg/String``, one message at t = 0: the stored URDF.

With a ROS 2 installation: ``ros2 bag play DIR --clock`` and nodes on ``use_sim_time``;
``robot_state_publisher`` with the URDF turns ``/joint_states`` into the links' transforms.
"""

from __future__ import annotations

import os
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ViewError
from ..model.robot import Side
from .motion import Motion

WORLD_FRAME = "world"
"""Frame id of the world: the primitive's stance sole frame, or the walk's world frame."""

FOOTSTEP_THICKNESS = 0.004
"""Height of a footstep marker [m] (it lies on the floor: its centre at half that height)."""

TOPICS = {
    "/joint_trajectory": "trajectory_msgs/msg/JointTrajectory",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/footsteps": "visualization_msgs/msg/MarkerArray",
    "/robot_description": "std_msgs/msg/String",
}
"""The topics a bag holds and their message types."""

STORAGES = ("mcap", "sqlite3")

SIDE_RGBA = {Side.LEFT: (0.12, 0.47, 0.71, 0.8), Side.RIGHT: (0.84, 0.15, 0.16, 0.8)}


def typestore() -> Any:
    """The rosbags type store of the message definitions used (ROS 2 Jazzy)."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def root_link(urdf_text: str) -> str:
    """The URDF's root link: the one link that is no joint's child."""
    root = ET.fromstring(urdf_text)
    children = {j.find("child").get("link") for j in root.findall("joint")}
    roots = [link.get("name") for link in root.findall("link") if link.get("name") not in children]
    if len(roots) != 1:
        raise ViewError(f"URDF: expected one root link, found {len(roots)} ({', '.join(roots)})")
    return roots[0]


def nanoseconds(t: np.ndarray) -> np.ndarray:
    """Times [s] as integer nanoseconds (rounded)."""
    return np.rint(np.asarray(t, float) * 1e9).astype(np.int64)


def _time(ts: Any, ns: int, kind: str = "Time") -> Any:
    return ts.types[f"builtin_interfaces/msg/{kind}"](sec=int(ns // 10**9), nanosec=int(ns % 10**9))


def footstep_pose(motion: Motion, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Centre (3) and orientation (x y z w) of footprint ``k``'s sole rectangle, world frame."""
    import pinocchio as pin

    fp = motion.footprints[k]
    centre = fp.corners.mean(axis=0) + [0.0, 0.0, FOOTSTEP_THICKNESS / 2]
    x = fp.corners[1] - fp.corners[0]  # heel-right -> toe-right: the sole's x axis
    y = fp.corners[3] - fp.corners[0]  # heel-right -> heel-left: its y axis
    x, y = x / np.linalg.norm(x), y / np.linalg.norm(y)
    R = np.column_stack([x, y, np.cross(x, y)])
    return centre, pin.Quaternion(R).coeffs()


def _messages(motion: Motion, ts: Any) -> dict[str, list[tuple[int, Any]]]:
    T = ts.types
    s = motion.samples
    biped = motion.biped
    stamps = nanoseconds(motion.t - motion.t[0])
    names = list(biped.joint_names)
    q, v = np.asarray(s["joint_position"], float), np.asarray(s["joint_velocity"], float)
    a, tau = np.asarray(s["joint_acceleration"], float), np.asarray(s["joint_torque"], float)
    p, quat = np.asarray(s["base_position"], float), np.asarray(s["base_quaternion"], float)

    def header(ns: int) -> Any:
        return T["std_msgs/msg/Header"](stamp=_time(ts, ns), frame_id=WORLD_FRAME)

    points = [
        T["trajectory_msgs/msg/JointTrajectoryPoint"](
            positions=q[i],
            velocities=v[i],
            accelerations=a[i],
            effort=tau[i],
            time_from_start=_time(ts, int(stamps[i]), "Duration"),
        )
        for i in range(len(stamps))
    ]
    traj = T["trajectory_msgs/msg/JointTrajectory"](
        header=header(0), joint_names=names, points=points
    )
    states = [
        (
            int(ns),
            T["sensor_msgs/msg/JointState"](
                header=T["std_msgs/msg/Header"](stamp=_time(ts, int(ns)), frame_id=""),
                name=names,
                position=q[i],
                velocity=v[i],
                effort=tau[i],
            ),
        )
        for i, ns in enumerate(stamps)
    ]
    base = root_link(biped.urdf_text)
    tf = [
        (
            int(ns),
            T["tf2_msgs/msg/TFMessage"](
                transforms=[
                    T["geometry_msgs/msg/TransformStamped"](
                        header=header(int(ns)),
                        child_frame_id=base,
                        transform=T["geometry_msgs/msg/Transform"](
                            translation=T["geometry_msgs/msg/Vector3"](*p[i]),
                            rotation=T["geometry_msgs/msg/Quaternion"](*quat[i]),
                        ),
                    )
                ]
            ),
        )
        for i, ns in enumerate(stamps)
    ]
    markers = []
    Marker = T["visualization_msgs/msg/Marker"]
    for k, fp in enumerate(motion.footprints):
        centre, qk = footstep_pose(motion, k)
        markers.append(
            Marker(
                header=header(0),
                ns="footsteps",
                id=k,
                type=Marker.CUBE,
                action=Marker.ADD,
                pose=T["geometry_msgs/msg/Pose"](
                    position=T["geometry_msgs/msg/Point"](*centre),
                    orientation=T["geometry_msgs/msg/Quaternion"](*qk),
                ),
                scale=T["geometry_msgs/msg/Vector3"](
                    biped.foot.length, biped.foot.width, FOOTSTEP_THICKNESS
                ),
                color=T["std_msgs/msg/ColorRGBA"](*SIDE_RGBA[fp.side]),
                lifetime=_time(ts, 0, "Duration"),
                frame_locked=False,
                points=[],
                colors=[],
                texture_resource="",
                texture=T["sensor_msgs/msg/CompressedImage"](
                    header=header(0), format="", data=np.zeros(0, np.uint8)
                ),
                uv_coordinates=[],
                text=f"{fp.side.value} {fp.t_from:.3f}-{fp.t_to:.3f} s",
                mesh_resource="",
                mesh_file=T["visualization_msgs/msg/MeshFile"](
                    filename="", data=np.zeros(0, np.uint8)
                ),
                mesh_use_embedded_materials=False,
            )
        )
    return {
        "/joint_trajectory": [(0, traj)],
        "/joint_states": states,
        "/tf": tf,
        "/footsteps": [(0, T["visualization_msgs/msg/MarkerArray"](markers=markers))],
        "/robot_description": [(0, T["std_msgs/msg/String"](data=biped.urdf_text))],
    }


def write_ros2_bag(motion: Motion, out: str | Path, storage: str = "mcap") -> Path:
    """Write ``motion`` as a ROS 2 bag folder ``out`` (which must not exist; see the module
    docstring); written into a temporary folder beside it and renamed when complete.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer

    out = Path(out)
    if storage not in STORAGES:
        raise ViewError(f"--storage: {storage!r} is not one of {', '.join(STORAGES)}")
    if out.exists():
        raise ViewError(f"{out}: exists already; give a new folder for the bag")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp-{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    ts = typestore()
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    try:
        with Writer(tmp, version=8, storage_plugin=plugin) as writer:
            for topic, msgs in _messages(motion, ts).items():
                conn = writer.add_connection(topic, TOPICS[topic], typestore=ts)
                for ns, msg in msgs:
                    writer.write(conn, ns, ts.serialize_cdr(msg, TOPICS[topic]))
        # rosbags names the storage file after the folder: give it the final name
        for f in tmp.iterdir():
            if f.name.startswith(tmp.name):
                f.rename(tmp / (out.name + f.name[len(tmp.name) :]))
        meta = tmp / "metadata.yaml"
        meta.write_text(meta.read_text().replace(tmp.name, out.name))
        tmp.rename(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out


def read_ros2_bag(path: str | Path) -> dict[str, list[tuple[int, Any]]]:
    """Every message of a bag, per topic, as ``(timestamp ns, message)`` in time order."""
    from rosbags.rosbag2 import Reader

    ts = typestore()
    out: dict[str, list[tuple[int, Any]]] = {}
    with Reader(Path(path)) as reader:
        for conn, stamp, raw in reader.messages():
            out.setdefault(conn.topic, []).append((stamp, ts.deserialize_cdr(raw, conn.msgtype)))
    return out
