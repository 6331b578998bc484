"""The vocabulary of the ``wpsynth.primitives`` HDF5 format (``docs/format.md``): its version
and attribute names, the ``samples`` datasets, and the ``/robot`` group written and read.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from ..errors import DatabaseError
from ..model.robot import Biped, Side

FORMAT = "wpsynth.primitives"
#: 2: flags of backward walking (issue 26): a moving flag's ``dx`` and ``L`` are signed
#: (negative in a backward gait); a version-1 file is a version-2 file without them
#: 3: stairs (issue 26): a static flag may name the front foot's height (``dz=``) and a stair
#: primitive stores its tread edges and heights (``terrain_edges``, ``terrain_heights``); a
#: version-2 file is a version-3 file without them
FORMAT_VERSION = 3
SUPPORTED_VERSIONS = (1, 2, 3)
BASIS = "bernstein"
# HDF5 >= 1.8 object headers (dense attribute storage: attributes of any size), nothing newer
# than HDF5 1.10 so that old h5dump/h5py builds still read the files.
LIBVER = ("v108", "v110")

STR = h5py.string_dtype("utf-8")

JOINTS = -1  # marks "one column per actuated joint" in SAMPLE_FIELDS
#: Datasets of the ``samples`` group: name -> (columns, units, columns description).
SAMPLE_FIELDS: dict[str, tuple[int, str, str]] = {
    "t": (0, "s", "time since the start of the primitive"),
    "base_position": (3, "m", "x y z"),
    "base_quaternion": (4, "1", "x y z w"),
    "base_linear_velocity": (3, "m/s", "x y z"),
    "base_angular_velocity": (3, "rad/s", "x y z"),
    "base_linear_acceleration": (3, "m/s^2", "x y z"),
    "base_angular_acceleration": (3, "rad/s^2", "x y z"),
    "joint_position": (JOINTS, "rad", "/robot/joint_names"),
    "joint_velocity": (JOINTS, "rad/s", "/robot/joint_names"),
    "joint_acceleration": (JOINTS, "rad/s^2", "/robot/joint_names"),
    "joint_torque": (JOINTS, "N m", "/robot/joint_names"),
    "zmp": (2, "m", "x y"),
    "com": (3, "m", "x y z"),
    "contact_wrench_left": (6, "N, N, N, N m, N m, N m", "fx fy fz mx my mz"),
    "contact_wrench_right": (6, "N, N, N, N m, N m, N m", "fx fy fz mx my mz"),
}

ROBOT_DATASETS = (
    "urdf",
    "joint_names",
    "locked_joint_names",
    "locked_joint_positions",
    "left_foot_polygon",
    "right_foot_polygon",
)
ROBOT_ATTRS = ("name", "left_sole_frame", "right_sole_frame", "friction", "mass")
PRIMITIVE_ATTRS = (
    "kind",
    "start_flag",
    "end_flag",
    "stance",
    "duration",
    "phase_names",
    "phase_times",
    "mechanical_energy",
    "positive_work",
    "cost_of_transport",
    "solver_status",
    "iterations",
    "solve_time",
    "build_time",
    "min_zmp_margin",
    "spec",
    "spec_hash",
    "verified",
    "verification",
)


def as_str(value: Any) -> str:
    """An HDF5 string (bytes or str) as str."""
    if isinstance(value, bytes | np.bytes_):
        return bytes(value).decode("utf-8")
    if isinstance(value, np.ndarray) and value.shape == ():
        return as_str(value[()])
    return str(value)


def str_list(values: Any) -> list[str]:
    """An HDF5 string array as a list of str."""
    return [as_str(v) for v in np.atleast_1d(np.asarray(values, dtype=object))]


def write_dataset(
    group: h5py.Group, name: str, data: Any, units: str | None = None, **attrs: Any
) -> h5py.Dataset:
    """Create one dataset (float64 unless ``data`` is text) with its ``units`` attribute."""
    if isinstance(data, str):
        ds = group.create_dataset(name, data=data, dtype=STR)
    else:
        arr = np.asarray(data)
        if arr.dtype.kind in "OUS":
            ds = group.create_dataset(name, data=np.array(arr.tolist(), dtype=STR), dtype=STR)
        else:
            ds = group.create_dataset(name, data=np.asarray(arr, dtype=float))
    if units is not None:
        ds.attrs["units"] = units
    for k, v in attrs.items():
        ds.attrs[k] = v
    return ds


def write_root(f: h5py.File) -> None:
    """Write the file's root attributes: format, format version, wpsynth version."""
    from .._version import __version__

    f.attrs["format"] = FORMAT
    f.attrs["format_version"] = np.int64(FORMAT_VERSION)
    f.attrs["wpsynth_version"] = __version__


def robot_record(biped: Biped) -> dict[str, Any]:
    """Collect what ``/robot`` stores as Python values (also compared with an existing file)."""
    return {
        "name": str(biped.name),
        "urdf": str(biped.urdf_text),
        "joint_names": list(biped.joint_names),
        "locked_joint_names": list(biped.locked_joint_names),
        "locked_joint_positions": np.asarray(biped.locked_joint_positions, dtype=float),
        "left_sole_frame": str(biped.sole_frame_names[Side.LEFT]),
        "right_sole_frame": str(biped.sole_frame_names[Side.RIGHT]),
        "left_foot_polygon": np.asarray(biped.foot.vertices(Side.LEFT), dtype=float),
        "right_foot_polygon": np.asarray(biped.foot.vertices(Side.RIGHT), dtype=float),
        "friction": float(biped.friction),
        "mass": float(biped.mass),
        "gravity": float(biped.gravity),
    }


def write_robot(f: h5py.File, biped: Biped) -> None:
    """Write the ``/robot`` group: what a reader needs to rebuild ``biped``."""
    r = robot_record(biped)
    g = f.create_group("robot")
    for k in ("name", "left_sole_frame", "right_sole_frame"):
        g.attrs[k] = r[k]
    g.attrs["friction"] = r["friction"]
    g.attrs["mass"] = r["mass"]
    g.attrs["gravity"] = r["gravity"]
    write_dataset(g, "urdf", r["urdf"])
    write_dataset(g, "joint_names", np.array(r["joint_names"], dtype=object))
    write_dataset(g, "locked_joint_names", np.array(r["locked_joint_names"], dtype=object))
    write_dataset(g, "locked_joint_positions", r["locked_joint_positions"], "rad")
    for side in ("left", "right"):
        write_dataset(
            g, f"{side}_foot_polygon", r[f"{side}_foot_polygon"], "m", frame=r[f"{side}_sole_frame"]
        )
    # the left/right mirror map (optional: older files lack it and read with the identity)
    mirrored = [biped.joint_names[int(k)] for k in biped.mirror_permutation]
    write_dataset(g, "mirror_joint_names", np.array(mirrored, dtype=object))
    write_dataset(g, "mirror_signs", np.asarray(biped.mirror_signs, dtype=float))


def read_robot(path: Path, g: h5py.Group) -> dict[str, Any]:
    """The ``/robot`` group of ``path`` as Python values (:func:`robot_record`'s keys)."""
    missing = [f"dataset {k}" for k in ROBOT_DATASETS if k not in g]
    missing += [f"attribute {k}" for k in ROBOT_ATTRS if k not in g.attrs]
    if missing:
        raise DatabaseError(f"{path}: /robot lacks {', '.join(missing)}")
    return {
        "name": as_str(g.attrs["name"]),
        "urdf": as_str(g["urdf"][()]),
        "joint_names": str_list(g["joint_names"][()]),
        "locked_joint_names": str_list(g["locked_joint_names"][()]),
        "locked_joint_positions": np.asarray(g["locked_joint_positions"][()], dtype=float),
        "left_sole_frame": as_str(g.attrs["left_sole_frame"]),
        "right_sole_frame": as_str(g.attrs["right_sole_frame"]),
        "left_foot_polygon": np.asarray(g["left_foot_polygon"][()], dtype=float),
        "right_foot_polygon": np.asarray(g["right_foot_polygon"][()], dtype=float),
        "friction": float(g.attrs["friction"]),
        "mass": float(g.attrs["mass"]),
        "gravity": float(g.attrs.get("gravity", math.nan)),
    }


def robot_mismatch(stored: dict[str, Any], new: dict[str, Any]) -> str | None:
    """Name of the first ``/robot`` field that differs, or None."""
    for k, v in new.items():
        if k == "gravity" and math.isnan(stored[k]):
            continue
        s = stored[k]
        if isinstance(v, np.ndarray):
            if s.shape != v.shape or not np.array_equal(s, v):
                return k
        elif isinstance(v, float):
            if not math.isclose(s, v, rel_tol=1e-12, abs_tol=1e-12):
                return k
        elif s != v:
            return k
    return None
