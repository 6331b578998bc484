"""Biped description: a robot file (TOML) + URDF -> a reduced, floating-base pinocchio model.

A robot file ``problems/<robot>/robot.toml`` names everything wpsynth needs to know about a biped
that the URDF does not say: which frames are the soles, the contact rectangle of a sole, which
joints are locked (a full humanoid is reduced to its legs plus a rigid upper body with
``pinocchio.buildReducedModel``), the left/right mirror map, a nominal standing posture, optional
joint-limit overrides and the friction coefficient. The format::

    name = "tulip"
    urdf = "tulip.urdf"   # relative to this file, absolute, or "example-robot-data:<path>"
    friction = 0.7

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
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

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


def _resolve_urdf(path: Path, value: str) -> Path:
    if value.startswith(ERD_PREFIX):
        try:
            base = example_robot_data_dir()
        except FileNotFoundError as exc:
            raise SpecError(path, "urdf", str(exc)) from exc
        p = base / value[len(ERD_PREFIX) :]
    else:
        p = Path(value)
        if not p.is_absolute():
            p = path.parent / p
    if not p.is_file():
        raise SpecError(path, "urdf", f"URDF file not found: {p}")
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
    known = {"name", "urdf", "friction", "soles", "foot", "locked", "mirror", "nominal", "limits"}
    for key in data:
        if key not in known:
            raise SpecError(path, key, f"unknown field (allowed: {', '.join(sorted(known))})")
    name = data.get("name")
    if not isinstance(name, str) or not name:
        raise SpecError(path, "name", "expected a non-empty string")
    urdf = data.get("urdf")
    if not isinstance(urdf, str) or not urdf:
        raise SpecError(path, "urdf", "expected a path string")
    urdf_path = _resolve_urdf(path, urdf)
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


def prepare_urdf(spec: RobotSpec) -> str:
    """URDF text with the sole links and limit overrides of ``spec`` written into it."""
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


@dataclass(frozen=True)
class JointLimits:
    """Limits of the actuated joints, in the order of :attr:`Biped.joint_names`."""

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


def _locking(spec: RobotSpec, full_model: pin.Model) -> tuple[list[int], np.ndarray]:
    """The (sorted) ids of the joints the robot file locks, and a configuration of the full model
    that holds them at their locked positions (what ``pinocchio.buildReducedModel`` takes).
    """
    names = list(full_model.names)
    for j in spec.locked:
        if j not in names:
            raise SpecError(spec.path, f"locked.{j}", f"no joint {j!r} in the model")
    q_ref = pin.neutral(full_model)
    lock_ids = []
    for j, val in spec.locked.items():
        jid = full_model.getJointId(j)
        jm = full_model.joints[jid]
        if jm.nq != 1:
            raise SpecError(
                spec.path, f"locked.{j}", f"only 1-DoF joints can be locked ({jm.shortname()})"
            )
        q_ref[jm.idx_q] = val
        lock_ids.append(jid)
    return sorted(lock_ids), q_ref


class Biped:
    """A biped ready for synthesis: reduced floating-base model plus what the robot file says.

    The model's configuration is pinocchio's: ``q = [base position (3), base quaternion xyzw (4),
    actuated joints (n)]``, ``v = [base linear, base angular velocity in the base frame, joint
    velocities]``. Actuated joints are the model's 1-DoF revolute joints, in model order.
    """

    def __init__(self, spec: RobotSpec, urdf_text: str, full_model: pin.Model) -> None:
        self.spec = spec
        self.urdf_text = urdf_text
        path = spec.path
        lock_ids, q_ref = _locking(spec, full_model)
        self.locked_joint_names = list(spec.locked)
        self.locked_joint_positions = np.array([spec.locked[j] for j in self.locked_joint_names])
        model = pin.buildReducedModel(full_model, lock_ids, q_ref) if lock_ids else full_model
        self.model: pin.Model = model
        if model.joints[1].shortname() != "JointModelFreeFlyer":
            raise SpecError(path, "urdf", "model root is not a free flyer")
        self.joint_names: list[str] = []
        for jid in range(2, model.njoints):
            jm = model.joints[jid]
            if jm.nq != 1 or jm.nv != 1:
                raise SpecError(
                    path,
                    "locked",
                    f"joint {model.names[jid]!r} ({jm.shortname()}) is not 1-DoF; "
                    "lock it or use a revolute joint",
                )
            self.joint_names.append(model.names[jid])
        self.n_joints = len(self.joint_names)
        idx = {n: i for i, n in enumerate(self.joint_names)}
        # frames
        self.sole_frame_names = {s: spec.soles[s].frame for s in Side}
        self.sole_frame_ids: dict[Side, int] = {}
        for s in Side:
            fname = self.sole_frame_names[s]
            if not model.existFrame(fname):
                raise SpecError(path, f"soles.{s.value}.frame", f"no frame {fname!r} in the model")
            self.sole_frame_ids[s] = model.getFrameId(fname)
        # mirror map: permutation + signs, an involution
        perm = np.zeros(self.n_joints, dtype=int)
        signs = np.zeros(self.n_joints)
        for j in self.joint_names:
            if j not in spec.mirror:
                raise SpecError(path, f"mirror.{j}", "actuated joint has no mirror entry")
        for j, (other, sign) in spec.mirror.items():
            if j not in idx:
                raise SpecError(path, f"mirror.{j}", f"{j!r} is not an actuated joint")
            if other not in idx:
                raise SpecError(path, f"mirror.{j}", f"mirrored joint {other!r} is not actuated")
            perm[idx[j]] = idx[other]
            signs[idx[j]] = sign
        for j, (other, sign) in spec.mirror.items():
            back, back_sign = spec.mirror.get(other, (None, 0))
            if back != j or back_sign != sign:
                raise SpecError(
                    path,
                    f"mirror.{j}",
                    f"map is not an involution: {j} -> {other} ({sign:+d}) but {other} -> "
                    f"{back} ({back_sign:+d})",
                )
        self.mirror_permutation = perm
        self.mirror_signs = signs
        # limits (the model already holds the URDF's, overrides included)
        iq = [model.joints[model.getJointId(n)].idx_q for n in self.joint_names]
        iv = [model.joints[model.getJointId(n)].idx_v for n in self.joint_names]
        self.limits = JointLimits(
            lower=model.lowerPositionLimit[iq].copy(),
            upper=model.upperPositionLimit[iq].copy(),
            velocity=model.velocityLimit[iv].copy(),
            effort=model.effortLimit[iv].copy(),
        )
        for k, n in enumerate(self.joint_names):
            lo, hi = self.limits.lower[k], self.limits.upper[k]
            if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                raise SpecError(
                    path, f"limits.{n}.position", f"need finite lower < upper, got [{lo}, {hi}]"
                )
            for what in ("velocity", "effort"):
                val = getattr(self.limits, what)[k]
                if not (np.isfinite(val) and val > 0):
                    raise SpecError(
                        path, f"limits.{n}.{what}", f"need a finite value > 0, got {val}"
                    )
        nominal = np.zeros(self.n_joints)
        for j, val in spec.nominal.items():
            if j not in idx:
                raise SpecError(path, f"nominal.{j}", f"{j!r} is not an actuated joint")
            nominal[idx[j]] = val
        bad = (nominal < self.limits.lower) | (nominal > self.limits.upper)
        if bad.any():
            j = self.joint_names[int(np.argmax(bad))]
            raise SpecError(path, f"nominal.{j}", "outside the joint's position limits")
        self.nominal_joints = nominal
        self.foot = spec.foot
        self.friction = spec.friction
        self.name = spec.name
        self.data = model.createData()

    # -- derived quantities -------------------------------------------------------------------
    @cached_property
    def mass(self) -> float:
        """Total mass [kg]."""
        return float(pin.computeTotalMass(self.model))

    @property
    def gravity(self) -> float:
        """Magnitude of gravity [m/s^2] (pinocchio's model gravity, along -z)."""
        return float(-self.model.gravity.linear[2])

    def joint_index(self, name: str) -> int:
        """Column of joint ``name`` in joint arrays."""
        return self.joint_names.index(name)

    @cached_property
    def leg_chains(self) -> dict[Side, list[int]]:
        """Joint ids from the floating base (id 1) down to the sole's parent joint, per leg."""
        chains: dict[Side, list[int]] = {}
        for side in Side:
            jid = self.model.frames[self.sole_frame_ids[side]].parentJoint
            chain = []
            while jid > 0:
                chain.append(int(jid))
                jid = self.model.parents[jid]
            chains[side] = chain[::-1]
        return chains

    @cached_property
    def leg_joint_columns(self) -> dict[Side, list[int]]:
        """Columns of the actuated joints of each leg in joint arrays, from hip to ankle."""
        names = self.model.names
        return {
            side: [self.joint_index(names[j]) for j in chain if names[j] in self.joint_names]
            for side, chain in self.leg_chains.items()
        }

    def mirror_joints(self, q_joints: np.ndarray) -> np.ndarray:
        """Left/right mirror image of joint arrays (last axis = joints)."""
        q_joints = np.asarray(q_joints)
        return q_joints[..., self.mirror_permutation] * self.mirror_signs

    @cached_property
    def mirror_dynamics_error(self) -> float:
        """How far the robot is from mirror symmetry [N m]: the largest difference, over three
        seeded random states (joint q in the limits, standard normal joint and base velocities
        and accelerations, base at the origin), between pinocchio's inverse dynamics of the
        mirrored state and the mirror image of the inverse dynamics (joint torques and the base
        wrench reflected in the sagittal plane). 3e-14 N m for TULip, 2.5 N m for Talos.

        The base moves too: a base body whose inertia is not mirror-symmetric (Romeo's trunk,
        products of inertia of -3e-3 kg m^2) is seen only through the base's own motion; with
        the base at rest Romeo measured 6e-14 N m, with it 0.022 N m, and the mirror image of
        its 0.29 m gait's ZMP shift then put 0.50 N on its unloaded foot at lift-off.
        """
        m, d = self.model, self.model.createData()
        rng = np.random.default_rng(0)
        reflect = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])  # a body twist or wrench
        worst = 0.0
        for _ in range(3):
            qj = rng.uniform(self.limits.lower, self.limits.upper)
            vj, aj = rng.normal(size=(2, self.n_joints))
            vb, ab = rng.normal(size=(2, 6))
            tau = []
            for x, r in (
                ((qj, vj, aj), np.ones(6)),
                (tuple(self.mirror_joints(y) for y in (qj, vj, aj)), reflect),
            ):
                q = self.configuration(x[0])
                tau.append(pin.rnea(m, d, q, np.r_[r * vb, x[1]], np.r_[r * ab, x[2]]).copy())
            worst = max(
                worst,
                float(np.abs(self.mirror_joints(tau[0][6:]) - tau[1][6:]).max()),
                float(np.abs(reflect * tau[0][:6] - tau[1][:6]).max()),
            )
        return worst

    @property
    def is_mirror_symmetric(self) -> bool:
        """Whether mirror images of this robot's motions are its own motions, torques
        included (:attr:`mirror_dynamics_error` within 1e-10 of the weight times 1 m).
        """
        return self.mirror_dynamics_error <= 1e-10 * self.mass * self.gravity

    def configuration(
        self, q_joints: np.ndarray, base_position=(0.0, 0.0, 0.0), base_quaternion=(0, 0, 0, 1)
    ) -> np.ndarray:
        """Pinocchio configuration from base pose (quaternion x y z w) and joint positions."""
        return np.concatenate(
            [
                np.asarray(base_position, float),
                np.asarray(base_quaternion, float),
                np.asarray(q_joints, float),
            ]
        )

    def sole_placement(self, q: np.ndarray, side: Side) -> pin.SE3:
        """World placement of the sole frame of ``side`` at configuration ``q``."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.sole_frame_ids[side]].copy()

    def standing_base_on_soles(self, q_joints: np.ndarray) -> np.ndarray:
        """Configuration with the base placed so the left sole is flat at its current xy/yaw.

        Used for summaries: puts the left sole frame on the floor (z = 0) with its x axis along
        world x, and returns the full configuration.
        """
        q = self.configuration(q_joints)
        oMs = self.sole_placement(q, Side.LEFT)
        target = pin.SE3(np.eye(3), np.array([oMs.translation[0], oMs.translation[1], 0.0]))
        oMb = target * oMs.inverse()
        quat = pin.Quaternion(oMb.rotation).coeffs()
        return self.configuration(q_joints, oMb.translation, quat)

    def visual_model(self) -> pin.GeometryModel:
        """The URDF's visual geometry (meshes where it names them, boxes, cylinders and spheres
        otherwise) attached to :attr:`model`: rebuilt from :attr:`urdf_text` and reduced like the
        model. ``package://`` meshes are looked up in example-robot-data's ``share`` folder and
        relative ones beside the robot's file; a mesh that cannot be found is a ``SpecError``.
        """
        full = pin.buildModelFromXML(self.urdf_text, pin.JointModelFreeFlyer())
        dirs = [str(self.spec.urdf_path.parent), str(self.spec.path.parent)]
        try:
            dirs.append(str(example_robot_data_dir().parent.parent))
        except FileNotFoundError:  # pragma: no cover - a dependency
            pass
        try:
            geom = pin.buildGeomFromUrdfString(full, self.urdf_text, pin.VISUAL, package_dirs=dirs)
        except Exception as exc:  # pinocchio raises ValueError/RuntimeError on a missing mesh
            msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise SpecError(
                self.spec.path, "urdf", f"cannot load the visual geometry: {msg}"
            ) from exc
        lock_ids, q_ref = _locking(self.spec, full)
        if lock_ids:
            _, (geom,) = pin.buildReducedModel(full, [geom], lock_ids, q_ref)
        return geom

    def _visual_tops(self) -> list[float]:
        """Approximate tops [m] of box/cylinder/sphere visuals at the current ``self.data``."""
        tops = []
        root = ET.fromstring(self.urdf_text)
        for link in root.findall("link"):
            name = link.get("name")
            if not self.model.existFrame(name):
                continue
            oMf = self.data.oMf[self.model.getFrameId(name)]
            for vis in link.findall("visual"):
                org = vis.find("origin")
                xyz = np.array(
                    [
                        float(x)
                        for x in (org.get("xyz", "0 0 0") if org is not None else "0 0 0").split()
                    ]
                )
                geo = vis.find("geometry")
                half = 0.0
                if geo is not None and geo.find("box") is not None:
                    half = 0.5 * float(geo.find("box").get("size").split()[2])
                elif geo is not None and geo.find("cylinder") is not None:
                    half = 0.5 * float(geo.find("cylinder").get("length"))
                elif geo is not None and geo.find("sphere") is not None:
                    half = float(geo.find("sphere").get("radius"))
                else:
                    continue
                tops.append(float(oMf.act(xyz)[2]) + half)
        return tops

    def summary(self) -> dict[str, Any]:
        """Mass, height, DoF, foot size, CoM and static stability of the nominal posture."""
        from .support import convex_hull

        q = self.standing_base_on_soles(self.nominal_joints)
        pin.framesForwardKinematics(self.model, self.data, q)
        com = pin.centerOfMass(self.model, self.data, q)
        pts = []
        tilt = 0.0
        for s in Side:
            oMs = self.data.oMf[self.sole_frame_ids[s]]
            tilt = max(tilt, float(np.arccos(np.clip(oMs.rotation[2, 2], -1, 1))))
            for v in self.foot.vertices(s):
                pts.append((oMs.act(np.array([v[0], v[1], 0.0])))[:2])
        z_soles = [float(self.data.oMf[self.sole_frame_ids[s]].translation[2]) for s in Side]
        hull = convex_hull(np.array(pts))
        margin = float(hull.margin(com[:2]))
        zs = [float(f.translation[2]) for f in self.data.oMf] + self._visual_tops()
        return {
            "name": self.name,
            "mass": self.mass,
            "height": max(zs),
            "n_joints": self.n_joints,
            "leg_dof": {s.value: len(self.leg_joint_columns[s]) for s in Side},
            "foot_size": (self.foot.length, self.foot.width),
            "com": com,
            "sole_z": z_soles,
            "sole_tilt": tilt,
            "track_width": float(
                abs(
                    self.data.oMf[self.sole_frame_ids[Side.LEFT]].translation[1]
                    - self.data.oMf[self.sole_frame_ids[Side.RIGHT]].translation[1]
                )
            ),
            "static_margin": margin,
            "statically_stable": margin > 0.0 and max(abs(z) for z in z_soles) < 1e-3,
        }


def load_robot(path: str | Path) -> Biped:
    """Load a robot file (``problems/<robot>/robot.toml``) into a :class:`Biped`; errors name
    the file and the field (:func:`load_robot_from_hdf5` rebuilds one from a wpsynth file).
    """
    spec = parse_robot_file(path)
    text = prepare_urdf(spec)
    try:
        full = pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
    except Exception as exc:  # pinocchio raises ValueError/RuntimeError on bad URDF
        raise SpecError(
            spec.path, "urdf", f"pinocchio cannot build {spec.urdf_path}: {exc}"
        ) from exc
    return Biped(spec, text, full)


def load_robot_from_hdf5(path: str | Path) -> Biped:
    """Rebuild the :class:`Biped` stored in the ``/robot`` group of a wpsynth HDF5 file.

    Uses only what the file states (URDF text with the limits used, locked joints, sole frames,
    foot polygons, friction, the mirror map), so a stored primitive can be verified without its
    robot file. Files written before the mirror map was stored give the identity map; the
    rebuilt biped has a zero nominal posture.
    """
    import h5py

    path = Path(path)
    with h5py.File(path, "r") as f:
        g = f["robot"]
        text = g["urdf"][()]
        text = text.decode() if isinstance(text, bytes) else str(text)
        names = [n.decode() if isinstance(n, bytes) else str(n) for n in g["joint_names"][()]]
        locked_names = [
            n.decode() if isinstance(n, bytes) else str(n) for n in g["locked_joint_names"][()]
        ]
        locked_pos = np.asarray(g["locked_joint_positions"][()], float).ravel()
        left_frame = str(g.attrs["left_sole_frame"])
        right_frame = str(g.attrs["right_sole_frame"])
        left_poly = np.asarray(g["left_foot_polygon"][()], float)
        friction = float(g.attrs.get("friction", 0.7))
        name = str(g.attrs.get("name", path.stem))
        mirror = {n: (n, 1) for n in names}  # files written before the map was stored
        if "mirror_joint_names" in g and "mirror_signs" in g:
            other = [
                m.decode() if isinstance(m, bytes) else str(m) for m in g["mirror_joint_names"][()]
            ]
            signs = np.asarray(g["mirror_signs"][()], float)
            mirror = {n: (o, int(round(sg))) for n, o, sg in zip(names, other, signs, strict=True)}
    foot = FootGeometry(
        toe=float(left_poly[:, 0].max()),
        heel=float(-left_poly[:, 0].min()),
        inner=float(-left_poly[:, 1].min()),
        outer=float(left_poly[:, 1].max()),
    )
    spec = RobotSpec(
        path=path,
        name=name,
        urdf_path=path,
        friction=friction,
        soles={Side.LEFT: SoleSpec(left_frame), Side.RIGHT: SoleSpec(right_frame)},
        foot=foot,
        locked=dict(zip(locked_names, locked_pos.tolist(), strict=True)),
        mirror=mirror,
        nominal={},
        limits={},
    )
    try:
        full = pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
    except Exception as exc:
        raise SpecError(path, "robot/urdf", f"stored URDF cannot be built: {exc}") from exc
    biped = Biped(spec, text, full)
    if biped.joint_names != names:
        raise SpecError(path, "robot/joint_names", "stored joint order differs from the model's")
    return biped
