"""HDF5 storage of verified walking primitives: the ``wpsynth.primitives`` format, version 1.

The format is documented in ``docs/format.md`` and is readable with plain h5py or h5dump; this
module writes and reads it.

* :func:`write_primitives` adds verified primitives to a file **atomically**: everything is written
  to a temporary file next to the target (for an existing target, a byte copy of it, opened in
  append mode), which is flushed, closed, fsynced and then moved onto the target with
  :func:`os.replace`. Any error leaves the target untouched and removes the temporary file. A
  primitive whose verification report did not pass is refused with :class:`DatabaseError`.
* :func:`open_database` opens a file read-only as a :class:`PrimitiveDatabase`, after checking
  that it is an HDF5 file of this format and version with a complete ``/robot`` group; every
  problem is a :class:`DatabaseError` with a one-line message naming the file.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from ..check.standard import STANDARD
from ..errors import DatabaseError, VerificationFailed
from ..files import atomic_replace, one_line
from ..model.robot import Biped, Side
from ..model.trajectory import PiecewiseBezier
from ..motion.flags import advance as flag_advance
from ..motion.flags import is_moving
from ..motion.primitive import SAMPLE_DT, PhaseContact, Primitive, PrimitiveKind
from ..motion.primitive import mechanical_energy as primitive_energy
from ..motion.primitive import positive_work as primitive_work

FORMAT = "wpsynth.primitives"
FORMAT_VERSION = 1
SUPPORTED_VERSIONS = (1,)
BASIS = "bernstein"
# HDF5 >= 1.8 object headers (dense attribute storage: attributes of any size), nothing newer
# than HDF5 1.10 so that old h5dump/h5py builds still read the files.
LIBVER = ("v108", "v110")

_STR = h5py.string_dtype("utf-8")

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

_ROBOT_DATASETS = (
    "urdf",
    "joint_names",
    "locked_joint_names",
    "locked_joint_positions",
    "left_foot_polygon",
    "right_foot_polygon",
)
_ROBOT_ATTRS = ("name", "left_sole_frame", "right_sole_frame", "friction", "mass")
_PRIMITIVE_ATTRS = (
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


# -------------------------------------------------------------------------------------------------
# small helpers
# -------------------------------------------------------------------------------------------------
def _as_str(value: Any) -> str:
    if isinstance(value, bytes | np.bytes_):
        return bytes(value).decode("utf-8")
    if isinstance(value, np.ndarray) and value.shape == ():
        return _as_str(value[()])
    return str(value)


def _str_list(values: Any) -> list[str]:
    return [_as_str(v) for v in np.atleast_1d(np.asarray(values, dtype=object))]


def mechanical_energy(samples: Mapping[str, np.ndarray]) -> float:
    """:func:`~..motion.primitive.mechanical_energy` of stored samples [J]."""
    return primitive_energy(samples["t"], samples["joint_torque"], samples["joint_velocity"])


def positive_work(samples: Mapping[str, np.ndarray]) -> float:
    """:func:`~..motion.primitive.positive_work` of stored samples [J]."""
    return primitive_work(samples["t"], samples["joint_torque"], samples["joint_velocity"])


def _report_get(report: Any, key: str, default: Any = None) -> Any:
    if isinstance(report, Mapping):
        return report.get(key, default)
    return getattr(report, key, default)


def _report_dict(report: Any) -> dict[str, Any]:
    if isinstance(report, Mapping):
        return dict(report)
    to_dict = getattr(report, "to_dict", None)
    if callable(to_dict):
        return dict(to_dict())
    raise TypeError(f"a verification report needs to_dict() or must be a dict, got {report!r}")


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Enum):
        return obj.value
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, set | frozenset | tuple):
        return list(obj)
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")


def _float_or_nan(value: Any) -> float:
    try:
        return float(value) if value is not None else math.nan
    except (TypeError, ValueError):
        return math.nan


# -------------------------------------------------------------------------------------------------
# writing
# -------------------------------------------------------------------------------------------------
@dataclass
class _Prepared:
    """One entry checked and reduced to what is written."""

    prim: Primitive
    samples: dict[str, np.ndarray]
    attrs: dict[str, Any]


def _check_samples(name: str, prim: Primitive, n_joints: int, samples: Mapping) -> dict:
    missing = [k for k in SAMPLE_FIELDS if k not in samples]
    if missing:
        raise DatabaseError(f"primitive {name!r}: samples lack {', '.join(missing)}")
    extra = sorted(set(samples) - set(SAMPLE_FIELDS))
    if extra:
        raise DatabaseError(f"primitive {name!r}: unknown sample fields {', '.join(extra)}")
    out = {k: np.asarray(samples[k], dtype=float) for k in SAMPLE_FIELDS}
    t = out["t"]
    if t.ndim != 1 or t.size < 2:
        raise DatabaseError(f"primitive {name!r}: samples 't' must be 1-D with >= 2 times")
    dt = np.diff(t)
    if (
        abs(t[0]) > 1e-12
        or abs(t[-1] - prim.duration) > 1e-9
        or dt.max() > SAMPLE_DT + 1e-12
        or np.ptp(dt) > 1e-9
    ):
        raise DatabaseError(
            f"primitive {name!r}: samples must be on a uniform grid of step <= {SAMPLE_DT} s "
            f"from 0 to the duration {prim.duration} s (got {t[0]}..{t[-1]} s, step "
            f"{dt.min()}..{dt.max()} s)"
        )
    for k, (cols, _, _) in SAMPLE_FIELDS.items():
        if k == "t":
            continue
        want = (t.size, n_joints if cols == JOINTS else cols)
        if out[k].shape != want:
            raise DatabaseError(
                f"primitive {name!r}: samples {k!r} has shape {out[k].shape}, expected {want}"
            )
        if not np.all(np.isfinite(out[k])):
            raise DatabaseError(f"primitive {name!r}: samples {k!r} are not all finite")
    q = prim.joints.evaluate(t)
    if not np.allclose(q, out["joint_position"], rtol=0.0, atol=1e-9):
        raise DatabaseError(
            f"primitive {name!r}: samples 'joint_position' do not match the primitive's joints"
        )
    return out


def _prepare(biped: Biped, prim: Primitive, samples: Mapping, report: Any) -> _Prepared:
    name = prim.name
    if not isinstance(name, str) or not name or "/" in name or name in (".", ".."):
        raise DatabaseError(f"invalid primitive name {name!r} (non-empty, no '/')")
    passed = _report_get(report, "passed", False) if report is not None else False
    if not bool(passed):
        raise VerificationFailed(
            f"primitive {name!r} did not pass verification; verified primitives only are stored"
        )
    n = biped.n_joints
    if prim.joints.dim != n:
        raise DatabaseError(
            f"primitive {name!r} has {prim.joints.dim} joint columns, robot {biped.name!r} has {n}"
        )
    P = len(prim.joints.coefficients)
    if len(prim.contacts) != P or len(prim.other_forces) != P:
        raise DatabaseError(
            f"primitive {name!r}: {P} joint phases but {len(prim.contacts)} contacts and "
            f"{len(prim.other_forces)} force entries"
        )
    for k, (c, f) in enumerate(zip(prim.contacts, prim.other_forces, strict=True)):
        m = len(c.other_vertices)
        if np.asarray(c.other_points).reshape(-1, 3).shape[0] != m:
            raise DatabaseError(f"primitive {name!r} phase {k}: contact points/vertices mismatch")
        if f is not None and (np.ndim(f) != 2 or np.shape(f)[1] != 3 * m):
            raise DatabaseError(
                f"primitive {name!r} phase {k}: other forces of shape {np.shape(f)} for {m} corners"
            )
    s = _check_samples(name, prim, n, samples)
    stats = prim.stats or {}
    try:
        verification = json.dumps(_report_dict(report), default=_json_default, sort_keys=True)
    except (TypeError, ValueError) as exc:
        raise DatabaseError(f"primitive {name!r}: report is not JSON serialisable: {exc}") from exc
    from .._version import __version__

    attrs: dict[str, Any] = {
        "kind": prim.kind.value if isinstance(prim.kind, Enum) else str(prim.kind),
        "start_flag": str(prim.start_flag),
        "end_flag": str(prim.end_flag),
        "stance": prim.stance.value,
        "duration": float(prim.duration),
        "phase_names": np.array(prim.phase_names, dtype=_STR),
        "phase_times": np.asarray(prim.phase_times, dtype=float),
        "mechanical_energy": mechanical_energy(s),
        "positive_work": positive_work(s),
        "cost_of_transport": _float_or_nan(_report_get(report, "cost_of_transport")),
        "solver_status": str(stats.get("status", "unknown")),
        "iterations": int(stats.get("iterations", -1)),
        "solve_time": _float_or_nan(stats.get("solve_time")),
        "build_time": _float_or_nan(stats.get("build_time")),
        "min_zmp_margin": _float_or_nan(_report_get(report, "min_zmp_margin")),
        "spec": str(prim.spec_text),
        "spec_hash": str(prim.spec_hash),
        "verified": True,
        "verification": verification,
        "wpsynth_version": __version__,
    }
    # forward speed and cost of transport per the feet: d is the forward displacement of the
    # midpoint of the two soles (half the advance of the foot the primitive moves)
    d = 0.5 * flag_advance(prim.start_flag, prim.end_flag, prim.stance)
    attrs["feet_displacement"] = float(d)
    attrs["forward_speed"] = float(d / prim.duration)
    mg = biped.mass * biped.gravity
    attrs["feet_cost_of_transport"] = (
        float(attrs["mechanical_energy"] / (mg * d)) if d > 1e-6 else float("nan")
    )
    if prim.mirrored_from is not None:
        attrs["mirrored_from"] = str(prim.mirrored_from)
    if stats.get("start"):
        attrs["solver_start"] = str(stats["start"])
    if stats.get("refined"):
        attrs["solver_refined"] = str(stats["refined"])
    if stats.get("objective_terms"):
        attrs["objective_terms"] = json.dumps(
            {str(k): float(v) for k, v in stats["objective_terms"].items()}, sort_keys=True
        )
    return _Prepared(prim, s, attrs)


def write_dataset(
    group: h5py.Group, name: str, data: Any, units: str | None = None, **attrs: Any
) -> h5py.Dataset:
    """Create one dataset (float64 unless ``data`` is text) with its ``units`` attribute."""
    if isinstance(data, str):
        ds = group.create_dataset(name, data=data, dtype=_STR)
    else:
        arr = np.asarray(data)
        if arr.dtype.kind in "OUS":
            ds = group.create_dataset(name, data=np.array(arr.tolist(), dtype=_STR), dtype=_STR)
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


def _robot_record(biped: Biped) -> dict[str, Any]:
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
    r = _robot_record(biped)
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


def _read_robot(path: Path, g: h5py.Group) -> dict[str, Any]:
    missing = [f"dataset {k}" for k in _ROBOT_DATASETS if k not in g]
    missing += [f"attribute {k}" for k in _ROBOT_ATTRS if k not in g.attrs]
    if missing:
        raise DatabaseError(f"{path}: /robot lacks {', '.join(missing)}")
    return {
        "name": _as_str(g.attrs["name"]),
        "urdf": _as_str(g["urdf"][()]),
        "joint_names": _str_list(g["joint_names"][()]),
        "locked_joint_names": _str_list(g["locked_joint_names"][()]),
        "locked_joint_positions": np.asarray(g["locked_joint_positions"][()], dtype=float),
        "left_sole_frame": _as_str(g.attrs["left_sole_frame"]),
        "right_sole_frame": _as_str(g.attrs["right_sole_frame"]),
        "left_foot_polygon": np.asarray(g["left_foot_polygon"][()], dtype=float),
        "right_foot_polygon": np.asarray(g["right_foot_polygon"][()], dtype=float),
        "friction": float(g.attrs["friction"]),
        "mass": float(g.attrs["mass"]),
        "gravity": float(g.attrs.get("gravity", math.nan)),
    }


def _robot_mismatch(stored: dict[str, Any], new: dict[str, Any]) -> str | None:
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


def _write_trajectory(g: h5py.Group, prim: Primitive) -> None:
    g.attrs["basis"] = BASIS
    g.attrs["n_phases"] = np.int64(len(prim.joints.coefficients))
    T = prim.phase_times
    for k, (C, c, F) in enumerate(
        zip(prim.joints.coefficients, prim.contacts, prim.other_forces, strict=True)
    ):
        span = {"phase_name": c.name, "t_start": float(T[k]), "t_end": float(T[k + 1])}
        write_dataset(g, f"joints_phase{k}", C, "rad", **span)
        if F is not None:
            write_dataset(g, f"other_forces_phase{k}", F, "N", **span)
        write_dataset(
            g,
            f"contact_points_phase{k}",
            np.asarray(c.other_points, dtype=float).reshape(-1, 3),
            "m",
            phase_name=c.name,
        )
        g.attrs[f"contact_vertices_phase{k}"] = np.asarray(c.other_vertices, dtype=np.int64)


def _write_samples(g: h5py.Group, samples: dict[str, np.ndarray]) -> None:
    for k, (_, units, columns) in SAMPLE_FIELDS.items():
        write_dataset(g, k, samples[k], units, columns=columns)


def _write_entry(prims: h5py.Group, e: _Prepared) -> None:
    g = prims.create_group(e.prim.name)
    for k, v in e.attrs.items():
        g.attrs[k] = v
    _write_trajectory(g.create_group("trajectory"), e.prim)
    _write_samples(g.create_group("samples"), e.samples)


def write_primitives(
    path: str | Path,
    biped: Biped,
    entries: Iterable[tuple[Primitive, Mapping[str, np.ndarray], Any]],
    *,
    replace: bool = False,
) -> list[str]:
    """Write verified primitives into the ``wpsynth.primitives`` file ``path``, atomically.

    Parameters
    ----------
    path:
        The HDF5 file. Created if missing; otherwise the primitives are added to it (its
        ``/robot`` must describe the same robot as ``biped``).
    biped:
        The robot the primitives were synthesised for (stored in ``/robot`` of a new file).
    entries:
        ``(primitive, samples, report)`` triples: ``samples`` as returned by
        :meth:`Primitive.sample` (uniform grid of step <= 5 ms including both ends), ``report``
        the verification report (an object with ``passed``, ``to_dict()``, ``min_zmp_margin`` and
        optionally ``cost_of_transport``, or a dict with those keys).
    replace:
        Replace stored primitives of the same name; without it a name clash is an error.

    Returns
    -------
    The names written.

    Raises
    ------
    DatabaseError
        A report did not pass (nothing is written, the message names the primitive), invalid
        samples, a name clash, an existing file that is not a database of the same robot, or an
        I/O error. In every case the target file is left as it was and no temporary file remains.
    """
    path = Path(path)
    prepared = [_prepare(biped, prim, samples, report) for prim, samples, report in entries]
    names = [e.prim.name for e in prepared]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise DatabaseError(f"{path}: primitive names given twice: {', '.join(dup)}")
    exists = path.exists()
    if exists:
        with open_database(path) as db:
            which = _robot_mismatch(db._robot, _robot_record(biped))
            if which is not None:
                raise DatabaseError(
                    f"{path}: stored for a different robot ({which} differs from robot "
                    f"{biped.name!r}); write to a new file"
                )
            clash = sorted(set(names) & set(db.names()))
        if clash and not replace:
            raise DatabaseError(
                f"{path}: already holds {', '.join(clash)} (pass replace=True to overwrite)"
            )
    with atomic_replace(path, copy_existing=exists) as tmp:
        with h5py.File(tmp, "a" if exists else "w", libver=LIBVER) as f:
            if exists:
                from .._version import __version__

                f.attrs["wpsynth_version"] = __version__
            else:
                write_root(f)
                write_robot(f, biped)
            prims = f.require_group("primitives")
            for e in prepared:
                if e.prim.name in prims:
                    del prims[e.prim.name]
                _write_entry(prims, e)
            _write_moving_flags(path, f, [e.prim for e in prepared])
            f.flush()
    return names


def _write_moving_flags(path: Path, f: h5py.File, prims: list[Primitive]) -> None:
    """``/flags/<moving flag>``: the joint state of every moving join, written by the first
    primitive naming it; every later one must start or end in it (``STANDARD.flag_state_max``).
    """
    flags = f.require_group("flags")
    for prim in prims:
        for flag, at_end in ((prim.start_flag, False), (prim.end_flag, True)):
            if not is_moving(flag):
                continue
            state = dict(zip("qva", prim.boundary_state(at_end), strict=True))
            if flag not in flags:
                g = flags.create_group(flag)
                for k, x in state.items():
                    write_dataset(g, k, x, units=("rad", "rad/s", "rad/s^2")["qva".index(k)])
                g.attrs["first_named_by"] = prim.name
                continue
            g = flags[flag]
            err = max(float(np.abs(g[k][()] - x).max()) for k, x in state.items())
            if err > STANDARD.flag_state_max:
                raise DatabaseError(
                    f"{path}: {prim.name} {'ends' if at_end else 'starts'} {err:.2e} away from "
                    f"the stored state of {flag} (named by {_as_str(g.attrs['first_named_by'])}); "
                    "a moving flag joins one state: write to a new file"
                )


# -------------------------------------------------------------------------------------------------
# reading
# -------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PrimitiveEntry:
    """Attributes of one stored primitive (``/primitives/<name>``)."""

    name: str
    kind: str
    start_flag: str
    end_flag: str
    stance: Side
    duration: float
    mechanical_energy: float
    min_zmp_margin: float
    solver_status: str
    iterations: int
    spec_hash: str
    mirrored_from: str | None
    verified: bool
    positive_work: float
    cost_of_transport: float
    solve_time: float
    build_time: float
    phase_names: tuple[str, ...]
    phase_times: tuple[float, ...]


class PrimitiveDatabase:
    """A ``wpsynth.primitives`` file opened read-only (use :func:`open_database`).

    Attributes
    ----------
    path: The file.
    format_version: Its format version.
    wpsynth_version: The wpsynth version that last wrote it.
    """

    def __init__(self, path: Path, f: h5py.File) -> None:
        self.path = path
        self._f: h5py.File | None = f
        self.format_version = int(f.attrs["format_version"])
        self.wpsynth_version = _as_str(f.attrs.get("wpsynth_version", ""))
        try:
            self._robot = _read_robot(path, f["robot"])
        except DatabaseError:
            raise
        except Exception as exc:
            raise DatabaseError(f"{path}: /robot is unreadable: {one_line(exc)}") from exc

    # -- context manager ---------------------------------------------------------------------
    def __enter__(self) -> PrimitiveDatabase:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Close the file (idempotent)."""
        if self._f is not None:
            self._f.close()
            self._f = None

    @property
    def _file(self) -> h5py.File:
        if self._f is None:
            raise DatabaseError(f"{self.path}: the database is closed")
        return self._f

    # -- robot ---------------------------------------------------------------------------------
    @property
    def robot_name(self) -> str:
        """``/robot`` ``name``."""
        return self._robot["name"]

    @property
    def robot_urdf(self) -> str:
        """The full URDF text the primitives were synthesised with."""
        return self._robot["urdf"]

    @property
    def joint_names(self) -> list[str]:
        """Actuated joints: the column order of every joint array."""
        return list(self._robot["joint_names"])

    @property
    def locked_joint_names(self) -> list[str]:
        """Joints locked when reducing the URDF model."""
        return list(self._robot["locked_joint_names"])

    @property
    def locked_joint_positions(self) -> np.ndarray:
        """Their positions [rad]."""
        return self._robot["locked_joint_positions"].copy()

    @property
    def sole_frame_names(self) -> dict[Side, str]:
        """Sole frame of each foot."""
        return {
            Side.LEFT: self._robot["left_sole_frame"],
            Side.RIGHT: self._robot["right_sole_frame"],
        }

    @property
    def foot_polygons(self) -> dict[Side, np.ndarray]:
        """Sole contact vertices (4x2, counter-clockwise, sole frame) of each foot [m]."""
        return {s: self._robot[f"{s.value}_foot_polygon"].copy() for s in Side}

    @property
    def friction(self) -> float:
        """Friction coefficient."""
        return self._robot["friction"]

    @property
    def mass(self) -> float:
        """Total robot mass [kg]."""
        return self._robot["mass"]

    # -- primitives ----------------------------------------------------------------------------
    def names(self) -> list[str]:
        """Names of the stored primitives, sorted."""
        g = self._file.get("primitives")
        return sorted(g.keys()) if g is not None else []

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and name in self.names()

    def __len__(self) -> int:
        return len(self.names())

    def _group(self, name: str) -> h5py.Group:
        g = self._file.get("primitives")
        if g is None or name not in g:
            raise DatabaseError(
                f"{self.path}: no primitive {name!r} (have: {', '.join(self.names()) or 'none'})"
            )
        return g[name]

    def _fail(self, name: str, exc: Exception) -> DatabaseError:
        return DatabaseError(f"{self.path}: primitive {name!r} is unreadable: {one_line(exc)}")

    def entry(self, name: str) -> PrimitiveEntry:
        """Return the attributes of primitive ``name``."""
        g = self._group(name)
        try:
            a = g.attrs
            missing = [k for k in _PRIMITIVE_ATTRS if k not in a]
            if missing:
                raise DatabaseError(
                    f"{self.path}: primitive {name!r} lacks attributes {', '.join(missing)}"
                )
            mirrored = a.get("mirrored_from")
            return PrimitiveEntry(
                name=name,
                kind=_as_str(a["kind"]),
                start_flag=_as_str(a["start_flag"]),
                end_flag=_as_str(a["end_flag"]),
                stance=Side(_as_str(a["stance"])),
                duration=float(a["duration"]),
                mechanical_energy=float(a["mechanical_energy"]),
                min_zmp_margin=float(a["min_zmp_margin"]),
                solver_status=_as_str(a["solver_status"]),
                iterations=int(a["iterations"]),
                spec_hash=_as_str(a["spec_hash"]),
                mirrored_from=None if mirrored is None else _as_str(mirrored),
                verified=bool(a["verified"]),
                positive_work=float(a["positive_work"]),
                cost_of_transport=float(a["cost_of_transport"]),
                solve_time=float(a["solve_time"]),
                build_time=float(a["build_time"]),
                phase_names=tuple(_str_list(a["phase_names"])),
                phase_times=tuple(float(x) for x in np.atleast_1d(a["phase_times"])),
            )
        except DatabaseError:
            raise
        except Exception as exc:
            raise self._fail(name, exc) from exc

    def attribute(self, name: str, key: str, default: Any = None) -> Any:
        """An attribute of primitive ``name`` that older files may lack (``default`` then)."""
        a = self._group(name).attrs
        return a[key].item() if key in a and hasattr(a[key], "item") else a.get(key, default)

    def entries(self) -> list[PrimitiveEntry]:
        """Every stored primitive's attributes, sorted by name."""
        return [self.entry(n) for n in self.names()]

    def filter(
        self,
        kind: str | None = None,
        start_flag: str | None = None,
        end_flag: str | None = None,
        stance: Side | None = None,
    ) -> list[PrimitiveEntry]:
        """The primitives of a kind, start flag, end flag and/or stance (None: any)."""
        return [
            e
            for e in self.entries()
            if (kind is None or e.kind == kind)
            and (start_flag is None or e.start_flag == start_flag)
            and (end_flag is None or e.end_flag == end_flag)
            and (stance is None or e.stance is stance)
        ]

    def successors(self, name: str) -> list[PrimitiveEntry]:
        """The primitives that may follow ``name``: their start flag is its end flag."""
        return self.filter(start_flag=self.entry(name).end_flag)

    def spec_hashes(self) -> dict[str, str]:
        """Primitive name -> hash of the specification it was solved from."""
        out = {}
        for n in self.names():
            g = self._group(n)
            try:
                out[n] = _as_str(g.attrs["spec_hash"])
            except Exception as exc:
                raise self._fail(n, exc) from exc
        return out

    def verification(self, name: str) -> dict[str, Any]:
        """Return the verification report of primitive ``name`` (parsed JSON)."""
        g = self._group(name)
        try:
            return json.loads(_as_str(g.attrs["verification"]))
        except Exception as exc:
            raise self._fail(name, exc) from exc

    def samples(self, name: str) -> dict[str, np.ndarray]:
        """Return the stored samples of primitive ``name`` (dataset name -> array)."""
        g = self._group(name)
        try:
            s = g["samples"]
            return {k: np.asarray(s[k][()]) for k in s}
        except Exception as exc:
            raise self._fail(name, exc) from exc

    def primitive(self, name: str) -> Primitive:
        """Primitive ``name`` rebuilt from its ``trajectory`` group."""
        e = self.entry(name)
        g = self._group(name)
        try:
            tr = g["trajectory"]
            basis = _as_str(tr.attrs.get("basis", ""))
            if basis != BASIS:
                raise DatabaseError(
                    f"{self.path}: primitive {name!r}: trajectory basis {basis!r} is not {BASIS!r}"
                )
            P = len(e.phase_names)
            coeffs, forces, contacts = [], [], []
            for k in range(P):
                coeffs.append(np.asarray(tr[f"joints_phase{k}"][()], dtype=float))
                key = f"other_forces_phase{k}"
                forces.append(np.asarray(tr[key][()], dtype=float) if key in tr else None)
                pts = np.asarray(tr[f"contact_points_phase{k}"][()], dtype=float).reshape(-1, 3)
                verts = tuple(int(v) for v in np.atleast_1d(tr.attrs[f"contact_vertices_phase{k}"]))
                contacts.append(PhaseContact(e.phase_names[k], verts, pts))
            a = g.attrs
            return Primitive(
                name=name,
                kind=PrimitiveKind(e.kind),
                stance=e.stance,
                joints=PiecewiseBezier(np.asarray(e.phase_times, dtype=float), tuple(coeffs)),
                other_forces=forces,
                contacts=contacts,
                start_flag=e.start_flag,
                end_flag=e.end_flag,
                spec_text=_as_str(a["spec"]),
                spec_hash=e.spec_hash,
                stats={
                    "status": e.solver_status,
                    "iterations": e.iterations,
                    "build_time": e.build_time,
                    "solve_time": e.solve_time,
                    **(
                        {"objective_terms": json.loads(_as_str(a["objective_terms"]))}
                        if "objective_terms" in a
                        else {}
                    ),
                    **({"start": _as_str(a["solver_start"])} if "solver_start" in a else {}),
                    **({"refined": _as_str(a["solver_refined"])} if "solver_refined" in a else {}),
                },
                verification=json.loads(_as_str(a["verification"])),
                mirrored_from=e.mirrored_from,
            )
        except DatabaseError:
            raise
        except Exception as exc:
            raise self._fail(name, exc) from exc


_SIGNATURE = b"\x89HDF\r\n\x1a\n"


def _has_hdf5_signature(path: Path) -> bool:
    """Whether the HDF5 signature is at offset 0, 512, 1024, 2048, ... (after a user block)."""
    try:
        size = path.stat().st_size
        with path.open("rb") as fh:
            offset = 0
            while offset + len(_SIGNATURE) <= size:
                fh.seek(offset)
                if fh.read(len(_SIGNATURE)) == _SIGNATURE:
                    return True
                offset = 512 if offset == 0 else 2 * offset
    except OSError:
        return False
    return False


def open_database(path: str | Path) -> PrimitiveDatabase:
    """Open a ``wpsynth.primitives`` file read-only.

    Raises
    ------
    DatabaseError
        One line naming the file and what is wrong: missing, not HDF5, truncated or otherwise
        unreadable, not of the ``wpsynth.primitives`` format, an unsupported format version, or an
        incomplete ``/robot`` group.
    """
    path = Path(path)
    if not path.exists():
        raise DatabaseError(f"{path}: no such file")
    if not path.is_file():
        raise DatabaseError(f"{path}: not a regular file")
    try:
        f = h5py.File(path, "r")
    except Exception as exc:
        what = "unreadable HDF5 file" if _has_hdf5_signature(path) else "not an HDF5 file"
        raise DatabaseError(f"{path}: {what} ({one_line(exc)})") from exc
    try:
        fmt = f.attrs.get("format")
        if fmt is None:
            raise DatabaseError(f"{path}: no 'format' attribute; not a {FORMAT} file")
        if _as_str(fmt) != FORMAT:
            raise DatabaseError(f"{path}: format is {_as_str(fmt)!r}, not {FORMAT!r}")
        ver = f.attrs.get("format_version")
        ok = isinstance(ver, int | np.integer) and int(ver) in SUPPORTED_VERSIONS
        if not ok:
            shown = ver.item() if isinstance(ver, np.generic) else ver
            raise DatabaseError(
                f"{path}: format_version {shown!r} is not supported (this wpsynth reads "
                f"{', '.join(map(str, SUPPORTED_VERSIONS))})"
            )
        if "robot" not in f or not isinstance(f["robot"], h5py.Group):
            raise DatabaseError(f"{path}: no /robot group")
        if "primitives" in f and not isinstance(f["primitives"], h5py.Group):
            raise DatabaseError(f"{path}: /primitives is not a group")
        return PrimitiveDatabase(path, f)
    except DatabaseError:
        f.close()
        raise
    except Exception as exc:
        f.close()
        raise DatabaseError(f"{path}: unreadable: {one_line(exc)}") from exc
