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
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from ..errors import DatabaseError
from ..files import one_line
from ..model.robot import Side
from ..model.terrain import SwingProfile
from ..model.trajectory import PiecewiseBezier
from ..motion.primitive import PhaseContact, Primitive, PrimitiveKind
from .h5format import (  # noqa: F401 (the format's names, from here too)
    BASIS,
    FORMAT,
    FORMAT_VERSION,
    JOINTS,
    LIBVER,
    PRIMITIVE_ATTRS,
    ROBOT_ATTRS,
    ROBOT_DATASETS,
    SAMPLE_FIELDS,
    SUPPORTED_VERSIONS,
    as_str,
    read_robot,
    str_list,
    write_dataset,
    write_robot,
    write_root,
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
    terrain: SwingProfile | None = None  #: the ground it was made for (stairs, a box)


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
        self.wpsynth_version = as_str(f.attrs.get("wpsynth_version", ""))
        try:
            self._robot = read_robot(path, f["robot"])
        except DatabaseError:
            raise
        except Exception as exc:
            raise DatabaseError(f"{path}: /robot is unreadable: {one_line(exc)}") from exc

    @property
    def robot_record(self) -> dict[str, Any]:
        """The stored ``/robot`` as Python values (:func:`~.h5format.robot_record`'s keys)."""
        return self._robot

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

    @property
    def h5(self) -> h5py.File:
        """The open file (read-only), for the groups this reader does not model: the walks
        (:mod:`~..walk.walk_file`) and their obstacles.
        """
        return self._file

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
            missing = [k for k in PRIMITIVE_ATTRS if k not in a]
            if missing:
                raise DatabaseError(
                    f"{self.path}: primitive {name!r} lacks attributes {', '.join(missing)}"
                )
            mirrored = a.get("mirrored_from")
            return PrimitiveEntry(
                name=name,
                kind=as_str(a["kind"]),
                start_flag=as_str(a["start_flag"]),
                end_flag=as_str(a["end_flag"]),
                stance=Side(as_str(a["stance"])),
                duration=float(a["duration"]),
                mechanical_energy=float(a["mechanical_energy"]),
                min_zmp_margin=float(a["min_zmp_margin"]),
                solver_status=as_str(a["solver_status"]),
                iterations=int(a["iterations"]),
                spec_hash=as_str(a["spec_hash"]),
                mirrored_from=None if mirrored is None else as_str(mirrored),
                verified=bool(a["verified"]),
                positive_work=float(a["positive_work"]),
                cost_of_transport=float(a["cost_of_transport"]),
                solve_time=float(a["solve_time"]),
                build_time=float(a["build_time"]),
                phase_names=tuple(str_list(a["phase_names"])),
                phase_times=tuple(float(x) for x in np.atleast_1d(a["phase_times"])),
                terrain=SwingProfile.from_arrays(a),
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
                out[n] = as_str(g.attrs["spec_hash"])
            except Exception as exc:
                raise self._fail(n, exc) from exc
        return out

    def verification(self, name: str) -> dict[str, Any]:
        """Return the verification report of primitive ``name`` (parsed JSON)."""
        g = self._group(name)
        try:
            return json.loads(as_str(g.attrs["verification"]))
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
            basis = as_str(tr.attrs.get("basis", ""))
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
                spec_text=as_str(a["spec"]),
                spec_hash=e.spec_hash,
                stats={
                    "status": e.solver_status,
                    "iterations": e.iterations,
                    "build_time": e.build_time,
                    "solve_time": e.solve_time,
                    **(
                        {"objective_terms": json.loads(as_str(a["objective_terms"]))}
                        if "objective_terms" in a
                        else {}
                    ),
                    **({"start": as_str(a["solver_start"])} if "solver_start" in a else {}),
                    **({"refined": as_str(a["solver_refined"])} if "solver_refined" in a else {}),
                },
                verification=json.loads(as_str(a["verification"])),
                mirrored_from=e.mirrored_from,
                terrain=SwingProfile.from_arrays(a),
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
        if as_str(fmt) != FORMAT:
            raise DatabaseError(f"{path}: format is {as_str(fmt)!r}, not {FORMAT!r}")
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
