"""The biped model: a robot file (TOML, :mod:`.robot_file`) and its URDF made into a reduced,
floating-base pinocchio model (:class:`Biped`), or rebuilt from what a database stores.
The robot file's names (:class:`Side`, :class:`RobotSpec`, ...) are importable from here too.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import SpecError
from .robot_file import (  # noqa: F401 (the robot file's names, from here too)
    ERD_PREFIX,
    HEEL_VERTICES,
    TOE_VERTICES,
    FootGeometry,
    LimitOverride,
    RobotSpec,
    Side,
    SoleSpec,
    example_robot_data_dir,
    parse_robot_file,
    prepare_urdf,
    robot_files_digest,
    xml_float,
)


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
        """Magnitude of gravity [m/s^2] (pinocchio's model gravity: along -z, except within
        :func:`~wpsynth.model.terrain.leaning_gravity`, where a slope's leans).
        """
        return float(np.linalg.norm(self.model.gravity.linear))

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

    def ankle_height(self, side: Side) -> float:
        """Height [m] of the sole frame's parent joint (the ankle) over the sole plane: the top
        of the foot's solid, the box over the foot polygon that the stair rows keep off the
        risers and the replay gives the scene to touch.
        """
        frame = self.model.frames[self.sole_frame_ids[side]]
        return float(frame.placement.actInv(np.zeros(3))[2])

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
