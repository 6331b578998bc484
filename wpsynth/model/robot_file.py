"""Biped description: a robot file (TOML) + URDF -> a reduced, floating-base pinocchio model.

A robot file ``problems/<robot>/robot.toml`` names everything wpsynth needs to know about a biped
that the URDF does not say: which frames are the soles, the contact rectangle of a sole, which
joints are locked (a full humanoid is reduced to its legs plus a rigid upper body with
``pinocchio.buildReducedModel``), the left/right mirror map, a nominal standing posture, optional
joint-limit overrides and the friction coefficient. The format::

    name = "tulip"
    urdf = "tulip.urdf"   # relative to this file, absolute, or "example-robot-data:<path>"
    friction = 0.7
    snap_angles = 1e-5    # optional [rad]: see below

    [soles.left]          # an existing link ...
    frame = "left_sole"
    [soles.right]         # ... or a parent link plus a fixed offset, added as a real link
    parent = "r_ankle"
    xyz = [0.0, 0.0, -0.06]
    rpy = [0.0, 0.0, 0.0]

    [foot]                # contact rectangle in the sole frame [m]
    toe = 0.10
    heel = 0.06
    inner = 0.045
    outer = 0.045

    [locked]              # joint -> locked position [rad]
    [mirror]              # joint -> [mirrored joint, sign]; an involution over the actuated joints
    [nominal]             # joint -> standing position [rad]; others 0
    [limits.left_knee]    # optional: position = [lo, hi], velocity = ..., effort = ...

``snap_angles`` repairs a URDF that writes pi/2 and pi rounded (``1.5708``, ``3.14159``): every
joint origin's roll, pitch or yaw within that tolerance of a multiple of pi/2 is set to the
multiple, and every joint-axis component within it of -1, 0 or 1 to that integer. Rounded angles
are why iCub's legs, mirror images by design, mirror only to 7.9e-5 m (up to 3.7e-6 rad per
rounded value, 110 of them); snapped, they mirror to 5e-15 m. A mirror-periodic gait needs legs that
are mirror images: otherwise its boundary state is level under the mirrored kinematics only, and
a walk that composes its steps tilts by the difference at every step. ``wpsynth robot init``
writes it when snapping makes asymmetric legs symmetric, and says so; 0 (the default) snaps
nothing.

A sole frame has its origin in the sole plane, z up into the foot and x towards the toe. Sole
frames given as parent + offset and limit overrides are written into the URDF text itself, so the
URDF stored with every result states the frames and limits that were used.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.metadata
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SpecError
from ..files import sha256_file
from .fields import number, read_toml

ERD_PREFIX = "example-robot-data:"


class Side(str, Enum):
    """A leg of the biped."""

    LEFT = "left"
    RIGHT = "right"

    @property
    def other(self) -> Side:
        """The opposite leg."""
        return Side.RIGHT if self is Side.LEFT else Side.LEFT

    @property
    def lateral_sign(self) -> float:
        """+1 for the left leg (at +y), -1 for the right one."""
        return 1.0 if self is Side.LEFT else -1.0


@dataclass(frozen=True)
class FootGeometry:
    """Rectangular sole contact in the sole frame.

    Attributes
    ----------
    toe: Distance from the sole origin to the toe edge along +x [m].
    heel: Distance from the sole origin to the heel edge along -x [m].
    inner: Half-width towards the other foot [m].
    outer: Half-width away from the other foot [m].
    """

    toe: float
    heel: float
    inner: float
    outer: float

    def vertices(self, side: Side) -> np.ndarray:
        """Sole corners (4x2, counter-clockwise, in the sole frame) of the foot on ``side``.

        Order: heel-right, toe-right, toe-left, heel-left (so indices 1, 2 are the toe edge and
        3, 0 the heel edge), see :func:`wpsynth.model.support.sole_vertices`.
        """
        from .support import sole_vertices

        return sole_vertices(self.toe, self.heel, self.inner, self.outer, side.value)

    @property
    def length(self) -> float:
        """Sole length toe to heel [m]."""
        return self.toe + self.heel

    @property
    def width(self) -> float:
        """Sole width [m]."""
        return self.inner + self.outer


TOE_VERTICES = (1, 2)  # = wpsynth.model.support.TOE
HEEL_VERTICES = (3, 0)  # = wpsynth.model.support.HEEL


@dataclass(frozen=True)
class SoleSpec:
    """Where a sole frame is: an existing link, or a new link on ``parent`` at ``xyz``/``rpy``."""

    frame: str
    parent: str | None = None
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class LimitOverride:
    """Joint-limit override: position [rad], velocity [rad/s], effort [N m]; None keeps URDF's."""

    position: tuple[float, float] | None = None
    velocity: float | None = None
    effort: float | None = None


@dataclass(frozen=True)
class RobotSpec:
    """The parsed robot file (see the module docstring)."""

    path: Path
    name: str
    urdf_path: Path
    friction: float
    soles: dict[Side, SoleSpec]
    foot: FootGeometry
    locked: dict[str, float] = field(default_factory=dict)
    mirror: dict[str, tuple[str, int]] = field(default_factory=dict)
    nominal: dict[str, float] = field(default_factory=dict)
    limits: dict[str, LimitOverride] = field(default_factory=dict)
    snap_angles: float = 0.0


SNAP_LIMIT = 1e-3  # [rad]: a larger snap_angles would move angles a URDF means


def example_robot_data_dir() -> Path:
    """The ``robots`` folder that the installed example-robot-data wheel ships."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as exc:  # pragma: no cover - dependency
        raise FileNotFoundError("example-robot-data is not installed") from exc
    for rel in ("cmeel.prefix/share/example-robot-data/robots", "share/example-robot-data/robots"):
        cand = Path(str(dist.locate_file(rel)))
        if cand.is_dir():
            return cand
    for f in dist.files or []:
        if str(f).endswith("robots/talos_data/README.md") or "example-robot-data/robots" in str(f):
            p = Path(str(dist.locate_file(f)))
            while p.name != "robots" and p != p.parent:
                p = p.parent
            if p.is_dir():
                return p
    raise FileNotFoundError("cannot find share/example-robot-data/robots in the installed wheel")


def resolve_urdf(value: str, where: str | Path, folder: Path | None = None) -> Path:
    """The URDF file ``value`` names: ``example-robot-data:<path>`` (in the installed wheel's
    ``robots`` folder) or a path, absolute or relative to ``folder`` (None: the working
    directory). A robot file's ``urdf`` (relative to the file's folder) and a ``robot init``
    SOURCE are both read here, so the two accept the same references; a missing file or wheel
    is a :class:`SpecError` of ``where``'s ``urdf``.
    """
    if value.startswith(ERD_PREFIX):
        try:
            base = example_robot_data_dir()
        except FileNotFoundError as exc:
            raise SpecError(where, "urdf", str(exc)) from exc
        p = base / value[len(ERD_PREFIX) :]
    else:
        p = Path(value) if folder is None else folder / value
    if not p.is_file():
        raise SpecError(where, "urdf", f"URDF file not found: {p}")
    return p


def _triple(path: Path, fld: str, value: Any) -> tuple[float, float, float]:
    if not isinstance(value, list) or len(value) != 3:
        raise SpecError(path, fld, f"expected a list of 3 numbers, got {value!r}")
    return tuple(number(path, f"{fld}[{i}]", v) for i, v in enumerate(value))  # type: ignore[return-value]


def _table(path: Path, data: dict, key: str, required: bool = True) -> dict:
    if key not in data:
        if required:
            raise SpecError(path, key, "missing")
        return {}
    val = data[key]
    if not isinstance(val, dict):
        raise SpecError(path, key, f"expected a table, got {type(val).__name__}")
    return val


def parse_robot_file(path: str | Path) -> RobotSpec:
    """Read and type-check a robot file (model-independent checks only)."""
    path = Path(path)
    data = read_toml(path, "robot file")
    known = {
        "name", "urdf", "friction", "soles", "foot", "locked", "mirror", "nominal", "limits",
        "snap_angles",
    }  # fmt: skip
    for key in data:
        if key not in known:
            raise SpecError(path, key, f"unknown field (allowed: {', '.join(sorted(known))})")
    name = data.get("name")
    if not isinstance(name, str) or not name:
        raise SpecError(path, "name", "expected a non-empty string")
    urdf = data.get("urdf")
    if not isinstance(urdf, str) or not urdf:
        raise SpecError(path, "urdf", "expected a path string")
    urdf_path = resolve_urdf(urdf, path, path.parent)
    friction = number(path, "friction", data.get("friction", None), 0.0, lo_open=True)

    soles_t = _table(path, data, "soles")
    soles: dict[Side, SoleSpec] = {}
    for side in Side:
        s = soles_t.get(side.value)
        fld = f"soles.{side.value}"
        if not isinstance(s, dict):
            raise SpecError(path, fld, "missing table (give frame = ..., or parent + xyz + rpy)")
        if "parent" in s:
            frame = s.get("frame", f"{side.value}_sole")
            soles[side] = SoleSpec(
                frame=str(frame),
                parent=str(s["parent"]),
                xyz=_triple(path, f"{fld}.xyz", s.get("xyz", [0.0, 0.0, 0.0])),
                rpy=_triple(path, f"{fld}.rpy", s.get("rpy", [0.0, 0.0, 0.0])),
            )
        elif isinstance(s.get("frame"), str):
            soles[side] = SoleSpec(frame=s["frame"])
        else:
            raise SpecError(path, fld, "needs frame = '<link>' or parent = '<link>' with xyz/rpy")

    foot_t = _table(path, data, "foot")
    foot = FootGeometry(
        **{
            k: number(path, f"foot.{k}", foot_t.get(k), 0.0, lo_open=True)
            for k in ("toe", "heel", "inner", "outer")
        }
    )
    locked = {
        str(k): number(path, f"locked.{k}", v)
        for k, v in _table(path, data, "locked", required=False).items()
    }
    mirror: dict[str, tuple[str, int]] = {}
    for k, v in _table(path, data, "mirror").items():
        if (
            not isinstance(v, list)
            or len(v) != 2
            or not isinstance(v[0], str)
            or v[1] not in (1, -1)
        ):
            raise SpecError(path, f"mirror.{k}", f"expected [joint_name, 1 or -1], got {v!r}")
        mirror[str(k)] = (v[0], int(v[1]))
    nominal = {
        str(k): number(path, f"nominal.{k}", v)
        for k, v in _table(path, data, "nominal", required=False).items()
    }
    limits: dict[str, LimitOverride] = {}
    for k, v in _table(path, data, "limits", required=False).items():
        fld = f"limits.{k}"
        if not isinstance(v, dict):
            raise SpecError(path, fld, "expected a table with position/velocity/effort")
        for key in v:
            if key not in ("position", "velocity", "effort"):
                raise SpecError(
                    path, f"{fld}.{key}", "unknown (allowed: position, velocity, effort)"
                )
        pos = None
        if "position" in v:
            pv = v["position"]
            if not isinstance(pv, list) or len(pv) != 2:
                raise SpecError(path, f"{fld}.position", "expected [lower, upper]")
            lo, hi = (number(path, f"{fld}.position", x) for x in pv)
            if not lo < hi:
                raise SpecError(path, f"{fld}.position", f"lower {lo} must be < upper {hi}")
            pos = (lo, hi)
        vel, eff = (
            number(path, f"{fld}.{key}", v[key], 0.0, lo_open=True) if key in v else None
            for key in ("velocity", "effort")
        )
        limits[str(k)] = LimitOverride(position=pos, velocity=vel, effort=eff)
    snap = number(path, "snap_angles", data.get("snap_angles", 0.0), 0.0, SNAP_LIMIT)
    return RobotSpec(
        path=path,
        name=name,
        urdf_path=urdf_path,
        friction=friction,
        soles=soles,
        foot=foot,
        locked=locked,
        mirror=mirror,
        nominal=nominal,
        limits=limits,
        snap_angles=snap,
    )


@functools.lru_cache(maxsize=64)
def _file_sha256(path: str, mtime_ns: int, size: int) -> str:
    return sha256_file(path)


def _cached_sha256(path: Path) -> str:
    """:func:`~..files.sha256_file`, read again only when the file's modification time or
    size changes.
    """
    st = path.stat()
    return _file_sha256(str(path.resolve()), st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=64)
def _urdf_named_by(path: str, mtime_ns: int, size: int) -> Path:
    return parse_robot_file(path).urdf_path


def robot_files_digest(path: str | Path) -> str:
    """SHA-256 of what a robot model is read from: the robot file's bytes and those of the
    URDF it names (a file of this project or of the installed example-robot-data). Part of
    every spec hash, so that editing the URDF under an unchanged robot file makes stored
    primitives and cached cycles of that robot stale. Raises :class:`SpecError` naming the
    robot file if it does not parse, or if it or its URDF cannot be read (e.g. removed after
    the specification was read).
    """
    path = Path(path)
    try:
        st = path.stat()
        robot = _file_sha256(str(path.resolve()), st.st_mtime_ns, st.st_size)
    except OSError as exc:
        raise SpecError(path, "robot", f"robot file cannot be read: {exc.strerror}") from exc
    urdf = _urdf_named_by(str(path.resolve()), st.st_mtime_ns, st.st_size)
    try:
        h = hashlib.sha256(f"robot {robot}\nurdf {_cached_sha256(urdf)}".encode())
    except OSError as exc:
        raise SpecError(path, "urdf", f"URDF file cannot be read: {urdf}: {exc.strerror}") from exc
    return h.hexdigest()


def xml_float(x: float) -> str:
    """A float as URDF/MJCF attribute text, exactly (``repr``)."""
    return repr(float(x))


def snap_urdf_angles(root: ET.Element, tol: float) -> int:
    """Snap, in place, the joint origins' roll/pitch/yaw within ``tol`` of a multiple of pi/2
    and the joint-axis components within ``tol`` of -1, 0 or 1 (module docstring); the number
    of values changed.
    """
    if tol <= 0.0:
        return 0
    changed = 0
    for joint in root.iter("joint"):
        for tag, attr, unit in (("origin", "rpy", np.pi / 2), ("axis", "xyz", 1.0)):
            el = joint.find(tag)
            if el is None or not el.get(attr):
                continue
            v = np.array(el.get(attr).split(), float)
            k = np.round(v / unit) * unit
            near = (np.abs(v - k) <= tol) & (v != k)
            if near.any():
                changed += int(near.sum())
                el.set(attr, " ".join(xml_float(x) for x in np.where(near, k, v)))
    return changed


def prepare_urdf(spec: RobotSpec) -> str:
    """URDF text with the sole links and limit overrides of ``spec`` written into it, and its
    rounded angles snapped (``snap_angles``).
    """
    try:
        tree = ET.parse(spec.urdf_path)
    except ET.ParseError as exc:
        raise SpecError(spec.path, "urdf", f"{spec.urdf_path} is not parsable XML: {exc}") from exc
    root = tree.getroot()
    if root.tag != "robot":
        raise SpecError(spec.path, "urdf", f"{spec.urdf_path} has root <{root.tag}>, not <robot>")
    links = {el.get("name") for el in root.findall("link")}
    joints = {el.get("name"): el for el in root.findall("joint")}
    for side, sole in spec.soles.items():
        fld = f"soles.{side.value}"
        if sole.parent is None:
            if sole.frame not in links:
                raise SpecError(spec.path, f"{fld}.frame", f"no link {sole.frame!r} in the URDF")
            continue
        if sole.parent not in links:
            raise SpecError(spec.path, f"{fld}.parent", f"no link {sole.parent!r} in the URDF")
        if sole.frame in links:
            raise SpecError(spec.path, f"{fld}.frame", f"link {sole.frame!r} already exists")
        ET.SubElement(root, "link", name=sole.frame)
        j = ET.SubElement(root, "joint", name=f"{sole.frame}_fixed_joint", type="fixed")
        ET.SubElement(j, "parent", link=sole.parent)
        ET.SubElement(j, "child", link=sole.frame)
        ET.SubElement(
            j,
            "origin",
            xyz=" ".join(map(xml_float, sole.xyz)),
            rpy=" ".join(map(xml_float, sole.rpy)),
        )
        links.add(sole.frame)
    snap_urdf_angles(root, spec.snap_angles)
    for jname, lim in spec.limits.items():
        el = joints.get(jname)
        if el is None:
            raise SpecError(spec.path, f"limits.{jname}", f"no joint {jname!r} in the URDF")
        le = el.find("limit")
        if le is None:
            le = ET.SubElement(el, "limit")
        if lim.position is not None:
            le.set("lower", xml_float(lim.position[0]))
            le.set("upper", xml_float(lim.position[1]))
        if lim.velocity is not None:
            le.set("velocity", xml_float(lim.velocity))
        if lim.effort is not None:
            le.set("effort", xml_float(lim.effort))
    return ET.tostring(root, encoding="unicode")
