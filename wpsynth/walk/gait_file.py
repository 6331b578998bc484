"""Walk files: a placed walk (``/gaits/<name>``, docs/format.md) written into an HDF5 file
with its samples and verification, as CSV, and read back.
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
from ..errors import GaitError, VerificationFailed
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

# a join: both sides of it must agree (the boundary postures are exact)
from .gait import Gait, build_gait, planar_pose  # noqa: F401

GAIT_ATTRS = ("distance", "duration", "mechanical_energy", "min_zmp_margin", "verified", "dt")


def write_gait(
    path: str | Path,
    gait: Gait,
    source: str | Path,
    samples: dict[str, np.ndarray],
    report: VerificationReport,
) -> None:
    """Write ``gait`` as a complete ``wpsynth.primitives`` file, atomically (``docs/format.md``).

    The file holds the root attributes, ``/robot`` and, under ``/primitives``, a copy of every
    primitive the gait uses (from the database ``source``), and the gait under
    ``/gaits/<name>``. A gait whose report did not pass is refused; an existing ``path`` is
    replaced only once the new file is complete (temporary file, fsync, ``os.replace``).
    """
    path = Path(path)
    source = Path(source)
    if not report.passed:
        raise VerificationFailed(f"{path}: gait {gait.name!r} failed verification; not written")
    if path.exists() and source.exists() and os.path.samefile(path, source):
        raise GaitError(f"{path}: is the database itself; write the gait to another file")
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_replace(path, GaitError) as tmp:
        with h5py.File(tmp, "w", libver=LIBVER) as f, h5py.File(source, "r") as src:
            write_root(f)
            write_robot(f, gait.biped)
            prims = f.create_group("primitives")
            for n in dict.fromkeys(gait.names):
                src.copy(src["primitives"][n], prims, name=n)
            g = f.create_group("gaits").create_group(gait.name)
            _write_gait_group(g, gait, samples, report)
            f.flush()


def _write_gait_group(
    g: h5py.Group, gait: Gait, samples: dict[str, np.ndarray], report: VerificationReport
) -> None:
    plan = gait.plan
    g.attrs["distance"] = float(gait.distance)
    g.attrs["requested_distance"] = float(
        plan.requested if plan is not None and plan.requested is not None else np.nan
    )
    g.attrs["duration"] = float(gait.duration)
    g.attrs["start_pose"] = np.array(planar_pose(gait.start_pose))
    g.attrs["end_pose"] = np.array(planar_pose(gait.end_pose))
    g.attrs["mechanical_energy"] = float(report.mechanical_energy)
    g.attrs["min_zmp_margin"] = float(report.min_zmp_margin)
    g.attrs["verified"] = bool(report.passed)
    g.attrs["verification"] = json.dumps(report.to_dict(), sort_keys=True, default=float)
    g.attrs["dt"] = float(samples["t"][1] - samples["t"][0])
    g.attrs["notes"] = json.dumps(plan.notes if plan is not None else [])
    if plan is not None and plan.goal is not None:  # a walk to a goal pose (walk/goal.py)
        from .obstacles import write_obstacles

        g.attrs["goal"] = np.array(plan.goal, float)
        g.attrs["achieved"] = np.array(plan.achieved, float)
        if plan.obstacles is not None:
            write_obstacles(g, plan.obstacles)
    from .._version import __version__

    g.attrs["wpsynth_version"] = __version__
    s = g.create_group("samples")
    for k, (_, units, columns) in SAMPLE_FIELDS.items():
        write_dataset(s, k, samples[k], units, columns=columns)
    s["t"].attrs["columns"] = "time since the start of the walk"
    q = g.create_group("sequence")
    segs = gait.segments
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
    steps = gait.footsteps
    write_dataset(fs, "side", np.array([x.side.value for x in steps], dtype=object))
    write_dataset(fs, "position", np.array([x.position for x in steps]), "m", columns="x y z")
    write_dataset(fs, "yaw", np.array([x.yaw for x in steps]), "rad")
    write_dataset(fs, "t_from", np.array([x.t_from for x in steps]), "s")
    write_dataset(fs, "t_to", np.array([x.t_to for x in steps]), "s")
    write_dataset(fs, "primitive", np.array([x.primitive for x in steps], dtype=object))


def write_gait_csv(path: str | Path, biped: Biped, samples: dict[str, np.ndarray]) -> None:
    """The gait samples as CSV: one row per sample, a header ``name [unit]`` per column."""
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
    with atomic_replace(path, GaitError) as tmp, tmp.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for row in np.hstack(data):
            w.writerow([f"{x:.9g}" for x in row])


@dataclass
class GaitFile:
    """A gait read back from a file (see :func:`read_gait`)."""

    path: Path
    name: str
    attrs: dict[str, Any]
    samples: dict[str, np.ndarray]
    sequence: dict[str, np.ndarray]
    footsteps: dict[str, np.ndarray]
    notes: list[str] = field(default_factory=list)


def gait_names(path: str | Path) -> list[str]:
    """Names of the gaits stored in a file (empty for a plain primitive database)."""
    with open_database(path) as db:
        g = db._file.get("gaits")
        return sorted(g.keys()) if g is not None else []


def read_gait_samples(path: str | Path, name: str) -> dict[str, np.ndarray]:
    """Only the datasets of ``/gaits/<name>/samples`` (a primitive's samples layout): what a
    replay needs, also of a file that holds nothing else.
    """
    import h5py

    with h5py.File(path, "r") as f:
        key = f"gaits/{name}/samples"
        if key not in f:
            have = ", ".join(sorted(f["gaits"].keys())) if "gaits" in f else "none"
            raise GaitError(f"{path}: no gait {name!r} (have: {have})")
        g = f[key]
        return {k: np.asarray(g[k][()]) for k in g}


#: Datasets of ``/gaits/<name>/sequence`` renamed since (old name -> new name): gait files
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


def read_gait(path: str | Path, name: str | None = None, samples: bool = True) -> GaitFile:
    """Read gait ``name`` (default: the only one) of a gait file (``samples=False``: attributes,
    sequence and footsteps only).
    """
    path = Path(path)
    with open_database(path) as db:
        f = db._file
        g = f.get("gaits")
        names = sorted(g.keys()) if g is not None else []
        if not names:
            raise GaitError(
                f"{path}: no /gaits group (not a gait file; plan one with wpsynth plan)"
            )
        if name is None:
            if len(names) > 1:
                raise GaitError(f"{path}: several gaits, name one: {', '.join(names)}")
            name = names[0]
        if name not in names:
            raise GaitError(f"{path}: no gait {name!r} (have: {', '.join(names)})")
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
            return GaitFile(
                path,
                name,
                attrs,
                read(gg["samples"]) if samples else {},
                _sequence_names(read(gg["sequence"])),
                read(gg["footsteps"]),
                json.loads(str(attrs.get("notes", "[]"))),
            )
        except GaitError:
            raise
        except Exception as exc:
            raise GaitError(f"{path}: gait {name!r} is unreadable: {one_line(exc)}") from exc


def load_gait(path: str | Path, name: str | None = None) -> Gait:
    """Rebuild the :class:`Gait` of a gait file from its own ``/primitives`` and placements."""
    from ..model.robot import load_robot_from_hdf5

    gf = read_gait(path, name)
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
    return Gait(gf.name, biped, prims, None, pl)


__all__ = [
    "GAIT_ATTRS",
    "GaitFile",
    "gait_names",
    "load_gait",
    "read_gait",
    "read_gait_samples",
    "write_gait",
    "write_gait_csv",
]
