"""Walk files: a placed walk (``/walks/<name>``, docs/format.md) written into an HDF5 file
with its samples and verification, as CSV, and read back.

"Walk" is a placed sequence of primitives (what ``wpsynth plan`` writes); "gait" is only ever a
cyclic moving gait of the library (docs/design.md, *Names*). Files written before that rename
keep their walks under ``/gaits``: every reader here takes either group.
"""

from __future__ import annotations

import csv
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pinocchio as pin

from ..check.verify import VerificationReport
from ..errors import VerificationFailed, WalkError
from ..files import atomic_replace, one_line
from ..library.database import (
    LIBVER,
    SAMPLE_FIELDS,
    open_database,
    write_dataset,
    write_robot,
    write_root,
)
from ..model.robot import Biped
from ..motion.primitive import (
    Primitive,
)
from .obstacles import Obstacles, read_obstacles, write_obstacles
from .walk import Walk, build_walk, planar_pose  # noqa: F401

#: the group of the walks in a file, and its name in files written before the rename
WALKS_GROUP, OLD_WALKS_GROUP = "walks", "gaits"

WALK_ATTRS = ("distance", "duration", "mechanical_energy", "min_zmp_margin", "verified", "dt")


def write_walk(
    path: str | Path,
    walk: Walk,
    source: str | Path,
    samples: dict[str, np.ndarray],
    report: VerificationReport,
) -> None:
    """Write ``walk`` as a complete ``wpsynth.primitives`` file, atomically (``docs/format.md``).

    The file holds the root attributes, ``/robot`` and, under ``/primitives``, a copy of every
    primitive the walk uses (from the database ``source``), and the walk under
    ``/walks/<name>``. A walk whose report did not pass is refused; an existing ``path`` is
    replaced only once the new file is complete (temporary file, fsync, ``os.replace``).
    """
    path = Path(path)
    source = Path(source)
    if not report.passed:
        raise VerificationFailed(f"{path}: walk {walk.name!r} failed verification; not written")
    if path.exists() and source.exists() and os.path.samefile(path, source):
        raise WalkError(f"{path}: is the database itself; write the walk to another file")
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_replace(path, WalkError) as tmp:
        with h5py.File(tmp, "w", libver=LIBVER) as f, h5py.File(source, "r") as src:
            write_root(f)
            write_robot(f, walk.biped)
            prims = f.create_group("primitives")
            for n in dict.fromkeys(walk.names):
                src.copy(src["primitives"][n], prims, name=n)
            g = f.create_group(WALKS_GROUP).create_group(walk.name)
            _write_walk_group(g, walk, samples, report)
            f.flush()


def _write_walk_group(
    g: h5py.Group, walk: Walk, samples: dict[str, np.ndarray], report: VerificationReport
) -> None:
    plan = walk.plan
    g.attrs["distance"] = float(walk.distance)
    g.attrs["requested_distance"] = float(
        plan.requested if plan is not None and plan.requested is not None else np.nan
    )
    g.attrs["duration"] = float(walk.duration)
    g.attrs["slope"] = float(walk.slope)  # [deg] its frame is the slope's plane (0: level)
    g.attrs["start_pose"] = np.array(planar_pose(walk.start_pose))
    g.attrs["end_pose"] = np.array(planar_pose(walk.end_pose))
    g.attrs["mechanical_energy"] = float(report.mechanical_energy)
    g.attrs["min_zmp_margin"] = float(report.min_zmp_margin)
    g.attrs["verified"] = bool(report.passed)
    g.attrs["verification"] = json.dumps(report.to_dict(), sort_keys=True, default=float)
    g.attrs["dt"] = float(samples["t"][1] - samples["t"][0])
    g.attrs["notes"] = json.dumps(plan.notes if plan is not None else [])
    if plan is not None and plan.goal is not None:  # a walk to a goal pose (walk/goal.py)
        g.attrs["goal"] = np.array(plan.goal, float)
        g.attrs["achieved"] = np.array(plan.achieved, float)
        if plan.obstacles is not None:
            write_obstacles(g, plan.obstacles)
    if plan is not None and plan.scene is not None:  # wpsynth plan --scene
        from .scene import write_scene

        write_scene(g, plan.scene)
    from .._version import __version__

    g.attrs["wpsynth_version"] = __version__
    s = g.create_group("samples")
    for k, (_, units, columns) in SAMPLE_FIELDS.items():
        write_dataset(s, k, samples[k], units, columns=columns)
    s["t"].attrs["columns"] = "time since the start of the walk"
    q = g.create_group("sequence")
    segs = walk.segments
    write_dataset(q, "name", np.array([x.primitive.name for x in segs], dtype=object))
    write_dataset(q, "t_start", np.array([x.t0 for x in segs]), "s")
    write_dataset(q, "t_end", np.array([x.t1 for x in segs]), "s")
    write_dataset(q, "stance", np.array([x.primitive.stance.value for x in segs], dtype=object))
    write_dataset(q, "stance_position", np.array([x.placement.translation for x in segs]), "m")
    write_dataset(
        q,
        "stance_quaternion",
        np.array([pin.Quaternion(x.placement.rotation).coeffs() for x in segs]),
        "1",
        columns="x y z w",
    )
    fs = g.create_group("footsteps")
    steps = walk.footsteps
    write_dataset(fs, "side", np.array([x.side.value for x in steps], dtype=object))
    write_dataset(fs, "position", np.array([x.position for x in steps]), "m", columns="x y z")
    write_dataset(fs, "yaw", np.array([x.yaw for x in steps]), "rad")
    write_dataset(fs, "t_from", np.array([x.t_from for x in steps]), "s")
    write_dataset(fs, "t_to", np.array([x.t_to for x in steps]), "s")
    write_dataset(fs, "primitive", np.array([x.primitive for x in steps], dtype=object))


def write_walk_csv(path: str | Path, biped: Biped, samples: dict[str, np.ndarray]) -> None:
    """The walk's samples as CSV: one row per sample, a header ``name [unit]`` per column."""
    path = Path(path)
    cols: list[str] = []
    data: list[np.ndarray] = []
    joints = list(biped.joint_names)
    for k, (_, units, columns) in SAMPLE_FIELDS.items():
        arr = np.asarray(samples[k], float)
        arr = arr[:, None] if arr.ndim == 1 else arr
        names = joints if columns == "/robot/joint_names" else columns.split()
        if k == "t":
            names = ["t"]
        unit = units.split(", ")
        for j in range(arr.shape[1]):
            u = unit[j] if len(unit) > 1 else unit[0]
            cols.append(f"{k}.{names[j]} [{u}]" if k != "t" else "t [s]")
        data.append(arr)
    with atomic_replace(path, WalkError) as tmp, tmp.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for row in np.hstack(data):
            w.writerow([f"{x:.9g}" for x in row])


@dataclass
class WalkFile:
    """A walk read back from a file (see :func:`read_walk`)."""

    path: Path
    name: str
    attrs: dict[str, Any]
    samples: dict[str, np.ndarray]
    sequence: dict[str, np.ndarray]
    footsteps: dict[str, np.ndarray]
    notes: list[str] = field(default_factory=list)


def walks_group(f: h5py.File) -> h5py.Group | None:
    """The group of the walks of an open file (``/walks``, or ``/gaits`` of an older file)."""
    g = f.get(WALKS_GROUP)
    return g if g is not None else f.get(OLD_WALKS_GROUP)


def read_walk_obstacles(path: str | Path, name: str) -> Obstacles | None:
    """The obstacles stored with walk ``name`` of a walk file (None when there are none)."""
    with h5py.File(path, "r") as f:
        walks = walks_group(f)
        g = None if walks is None else walks.get(name)
        return None if g is None else read_obstacles(g)


def read_walk_scene(path: str | Path, name: str) -> Any:
    """The scene stored with walk ``name`` (``wpsynth plan --scene``), a
    :class:`.scene.Scene`, or None when it has none.
    """
    from .scene import read_scene

    with h5py.File(path, "r") as f:
        walks = walks_group(f)
        g = None if walks is None else walks.get(name)
        return None if g is None else read_scene(g)


def read_walk_slope(path: str | Path, name: str) -> float:
    """The slope [deg] walk ``name`` stands on (its ``slope`` attribute; 0 for files before
    slopes, and on level ground).
    """
    with h5py.File(path, "r") as f:
        walks = walks_group(f)
        g = None if walks is None else walks.get(name)
        return 0.0 if g is None else float(g.attrs.get("slope", 0.0))


def walk_names(path: str | Path) -> list[str]:
    """Names of the walks stored in a file (empty for a plain primitive database); a file that
    is not a wpsynth file is a :class:`~..errors.DatabaseError` naming it.
    """
    with open_database(path) as db:
        g = walks_group(db.h5)
        return sorted(g.keys()) if g is not None else []


def read_walk_samples(path: str | Path, name: str) -> dict[str, np.ndarray]:
    """Only the datasets of ``/walks/<name>/samples`` (a primitive's samples layout): what a
    replay needs, also of a file that holds nothing else.
    """
    with h5py.File(path, "r") as f:
        walks = walks_group(f)
        if walks is None or f"{name}/samples" not in walks:
            have = ", ".join(sorted(walks.keys())) if walks is not None else "none"
            raise WalkError(f"{path}: no walk {name!r} (have: {have})")
        g = walks[f"{name}/samples"]
        return {k: np.asarray(g[k][()]) for k in g}


#: Datasets of ``/walks/<name>/sequence`` renamed since (old name -> new name): walk files
#: written before the rename are still read, under the new names.
_OLD_SEQUENCE_NAMES = {
    "root_position": "stance_position",
    "root_quaternion": "stance_quaternion",
}


def _sequence_names(sequence: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """``sequence`` under the current dataset names (older files: ``root_position`` and
    ``root_quaternion``, each segment's stance-sole world pose, read as ``stance_position`` and
    ``stance_quaternion``).
    """
    out = dict(sequence)
    for old, new in _OLD_SEQUENCE_NAMES.items():
        if old in out and new not in out:
            out[new] = out.pop(old)
    return out


def read_walk(path: str | Path, name: str | None = None, samples: bool = True) -> WalkFile:
    """Read walk ``name`` (default: the only one) of a walk file (``samples=False``: attributes,
    sequence and footsteps only).
    """
    path = Path(path)
    with open_database(path) as db:
        g = walks_group(db.h5)
        names = sorted(g.keys()) if g is not None else []
        if not names:
            raise WalkError(
                f"{path}: no /{WALKS_GROUP} group (not a walk file; plan one with wpsynth plan)"
            )
        if name is None:
            if len(names) > 1:
                raise WalkError(f"{path}: several walks, name one: {', '.join(names)}")
            name = names[0]
        if name not in names:
            raise WalkError(f"{path}: no walk {name!r} (have: {', '.join(names)})")
        try:
            gg = g[name]

            def read(group: h5py.Group) -> dict[str, np.ndarray]:
                out = {}
                for k in group:
                    v = group[k][()]
                    if isinstance(v, np.ndarray) and v.dtype.kind == "O":
                        v = np.array([x.decode() if isinstance(x, bytes) else x for x in v])
                    out[k] = v
                return out

            attrs = {k: gg.attrs[k] for k in gg.attrs}
            return WalkFile(
                path,
                name,
                attrs,
                read(gg["samples"]) if samples else {},
                _sequence_names(read(gg["sequence"])),
                read(gg["footsteps"]),
                json.loads(str(attrs.get("notes", "[]"))),
            )
        except WalkError:
            raise
        except Exception as exc:
            raise WalkError(f"{path}: walk {name!r} is unreadable: {one_line(exc)}") from exc


def load_walk(path: str | Path, name: str | None = None) -> Walk:
    """Rebuild the :class:`Walk` of a walk file from its own ``/primitives`` and placements."""
    from ..model.robot import load_robot_from_hdf5

    gf = read_walk(path, name)
    biped = load_robot_from_hdf5(path)
    with open_database(path) as db:
        cache: dict[str, Primitive] = {}
        prims = []
        for n in gf.sequence["name"]:
            n = str(n)
            if n not in cache:
                cache[n] = db.primitive(n)
            prims.append(cache[n])
    pl = [
        pin.SE3(pin.Quaternion(np.asarray(qq, float)).toRotationMatrix(), np.asarray(p, float))
        for p, qq in zip(
            gf.sequence["stance_position"], gf.sequence["stance_quaternion"], strict=True
        )
    ]
    return Walk(gf.name, biped, prims, None, pl)


__all__ = [
    "OLD_WALKS_GROUP",
    "WALKS_GROUP",
    "WALK_ATTRS",
    "WalkFile",
    "load_walk",
    "read_walk",
    "read_walk_samples",
    "read_walk_slope",
    "walk_names",
    "walks_group",
    "write_walk",
    "write_walk_csv",
]
