"""Physics replay of stored primitives and gaits in MuJoCo: do they survive real contacts.

The synthesised motions are checked by the dense verifier against the *model* the NLP used
(rigid, perfectly tracked, contacts as constraints). Here the same motion is played back in an
independent rigid-body simulator with compliant, frictional contacts and joint torques limited
at the URDF efforts, and what the floor does is measured.

Model (:func:`mjcf_from_biped`). The MJCF is generated from the *reduced* pinocchio model of the
:class:`~..model.robot.Biped` (body tree, joint placements and axes, inertias): the joints that
the robot file locks (Talos' arms, torso, head) were merged into their parent bodies by
``pinocchio.buildReducedModel`` and so are welded at their locked positions with no DoF. The
base is a free joint; URDF meshes are ignored. The only collision geometry is one box per foot
whose bottom face is the foot polygon (``biped.foot.vertices(side)``) in the sole plane of the
sole frame, and the floor plane z = 0; box-plane collision puts one contact at each bottom corner
that touches the floor, i.e. exactly the corners the NLP uses. Joint ranges are the URDF's.

Contact and integration parameters (:class:`SimulationParameters`, all documented there):

* timestep 0.5 ms, ``implicitfast`` integrator (joint damping of the PD loop is integrated
  implicitly; the light foot links make explicit integration of Kd unstable at this step). On
  ``database/tulip.h5`` a 1 ms step lets the stiff PD + contact loop chatter (loaded soles slip
  up to 16 mm), 0.25 ms changes the worst measures by < 0.5 mm (slip is about halved);
* ``condim=3`` (normal + 2-D Coulomb friction, no torsional/rolling friction: with four corner
  contacts per sole the yaw moment is carried by the corner forces), elliptic friction cone,
  friction coefficient = the robot's ``friction`` on both the floor and the soles, ``impratio``
  10 (stiff friction). MuJoCo's soft friction lets a loaded contact creep; with its defaults
  (``solref`` 0.02, ``solimp`` 0.9/0.95, ``impratio`` 1) TULip's loaded soles creep 2-6 mm
  per primitive, which is a property of the contact model, not of the motion;
* ``solref = (0.005, 1)``: contact time constant 5 ms (10 timesteps, MuJoCo's stability bound is
  2), critical damping; ``solimp = (0.95, 0.99, 0.001)``: impedance 0.95 at contact growing to
  0.99 over 1 mm of penetration. A sole carrying the whole weight sinks about 0.2 mm, so the
  measured sole heights (lift) are not dominated by contact softness.

Control. Every actuated joint gets a torque actuator
``tau = tau_ff(t) + Kp (q_ref(t) - q) + Kd (qd_ref(t) - qd)`` clamped at ``+-effort`` (the URDF
effort limit, ``biped.limits.effort``); the NLP itself keeps ``|tau_ff| <= 0.98 effort``. The
reference is the stored trajectory interpolated to the timestep (cubic Hermite in position using
the stored velocities, Hermite in velocity using the stored accelerations when present, linear in
torque). Gains are per kg of robot mass: ``Kp = 25 N m/rad/kg * m``, ``Kd = 1 N m s/rad/kg * m``
by default (375 N m/rad and 15 N m s/rad for the 15 kg TULip). The run starts from the stored
initial state (base pose, world-frame base velocities converted to MuJoCo's free-joint
convention, joint positions and velocities).

Contacts the motion expects are read off the samples themselves (so a concatenated gait, whose
world frame is not a sole, works as well as a primitive): a stored sole corner is *in contact*
when its height (pinocchio forward kinematics of the stored configuration) is within 1 mm of the
floor and its foot's stored normal force exceeds ``1e-3 m g``; a foot *should be flat* when all
four of its corners are in contact ("flat-loaded").

Measures and pass criteria (:class:`ReplayReport`, one :class:`Criterion` each):

* ``base_tilt``: angle between the simulated base z axis and the vertical < 0.5 rad; and
  ``base_height_drop``: (stored - simulated) base height / stored base height < 30 %
  (either one ends the run early: the robot fell);
* ``sole_lift``: highest corner of a flat-loaded sole <= 2 mm above the floor (up to 1 mm of it
  may be the stored motion itself: a stored corner within 1 mm of the floor counts as down);
* ``sole_slip``: largest horizontal displacement of a corner of a flat-loaded sole from where it
  was when the sole became flat-loaded (landing or first load) <= 2 mm;
* ``cop_outside_support``: distance of the measured total CoP (all contact forces of both soles,
  ``mj_contactForce``) outside the stored support polygon (convex hull of the in-contact stored
  corners) <= 1 mm. The contact wrench is averaged over 5 ms (the stored sample step) first: a
  soft-contact solver drops a lightly loaded corner for single 0.5 ms steps when it rises by a
  few micrometres, which makes the one-step CoP jump by centimetres without any effect on the
  motion. Instants are skipped when the measured normal force is below 5 % of the weight (the
  CoP is then ill-defined, e.g. during an impact bounce), within 10 ms of the start (the contact
  forces build up from zero in the first steps) and within 10 ms of a change of the stored
  contact set: at a switch the stored polygon jumps while the simulated contact set follows the
  tracked feet continuously, a few ms early or late;
* ``final_base_error``: distance between the simulated and stored base positions at the end
  <= 10 mm.

Informational measures without a limit (diagnosis): measured CoP vs stored ZMP and per-foot
normal-force error (both on the CoP instants), base orientation error, joint tracking error,
time the torques spend at the effort limit and the peak applied torque relative to the effort.

Video (:func:`save_video`): MuJoCo's offscreen renderer is used when an OpenGL context can be
created (``MUJOCO_GL=egl`` works headless with Mesa; the CLI sets it unless already set);
otherwise a matplotlib stick figure of the simulated bodies is animated. GIF files are written
with Pillow, MP4 files with matplotlib's ffmpeg writer (needs ``ffmpeg`` on the PATH).
"""

from __future__ import annotations

import math
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import SimulationError
from ..model.robot import Biped, Side
from ..model.support import convex_hull

__all__ = [
    "Criterion",
    "ReplayReport",
    "ReplayTrace",
    "SimModel",
    "SimulationError",
    "SimulationParameters",
    "StoredContacts",
    "build_sim_model",
    "check_samples",
    "gait_names",
    "infer_contacts",
    "mjcf_from_biped",
    "read_gait_samples",
    "replay",
    "run_samples",
    "save_video",
    "select_runs",
    "set_state",
    "video_paths",
]

# pass limits
MAX_TILT = 0.5  # [rad]
MAX_HEIGHT_DROP = 0.30  # [1] fraction of the stored base height
MAX_SOLE_LIFT = 2e-3  # [m]
MAX_SOLE_SLIP = 2e-3  # [m]
COP_SLACK = 1e-3  # [m]
MAX_FINAL_BASE_ERROR = 10e-3  # [m]

REQUIRED_SAMPLES = (
    "t",
    "base_position",
    "base_quaternion",
    "base_linear_velocity",
    "base_angular_velocity",
    "joint_position",
    "joint_velocity",
    "joint_torque",
    "contact_wrench_left",
    "contact_wrench_right",
    "zmp",
    "com",
)


@dataclass(frozen=True)
class SimulationParameters:
    """Physics, control and contact-inference settings of a replay.

    Attributes
    ----------
    timestep: Integration step [s].
    kp_per_kg: Joint stiffness per kg of robot mass [N m/rad/kg].
    kd_per_kg: Joint damping per kg of robot mass [N m s/rad/kg].
    solref: MuJoCo contact ``solref`` (time constant [s], damping ratio [1]).
    solimp: MuJoCo contact ``solimp`` (d0, d_width [1], width [m], midpoint, power).
    condim: Contact dimensionality (3: normal + tangential friction).
    impratio: Ratio of frictional to normal constraint impedance (elliptic cones) [1].
    sole_thickness: Height of the foot collision box above the sole plane [m].
    contact_height: A stored corner within this height of the floor may be in contact [m].
    load_fraction: A foot is loaded when its stored fz exceeds this fraction of the weight [1].
    cop_min_force_fraction: CoP checked only when the measured fz exceeds this fraction of the
        weight [1].
    switch_window: CoP not checked this close to a change of the stored contact set (or to
        the start of the run) [s].
    force_window: The measured contact wrenches are averaged over this centred window before
        CoPs and force errors are computed [s] (the stored sample step).
    """

    timestep: float = 0.0005
    kp_per_kg: float = 25.0
    kd_per_kg: float = 1.0
    solref: tuple[float, float] = (0.005, 1.0)
    solimp: tuple[float, float, float, float, float] = (0.95, 0.99, 0.001, 0.5, 2.0)
    condim: int = 3
    impratio: float = 10.0
    sole_thickness: float = 0.01
    contact_height: float = 1e-3
    load_fraction: float = 1e-3
    cop_min_force_fraction: float = 0.05
    switch_window: float = 0.01
    force_window: float = 0.005


# -------------------------------------------------------------------------------------------------
# model
# -------------------------------------------------------------------------------------------------
def _fmt(x: float) -> str:
    return repr(float(x))


def _vec(v: Any) -> str:
    return " ".join(_fmt(x) for x in np.ravel(v))


def _quat_wxyz(R: np.ndarray) -> np.ndarray:
    x, y, z, w = pin.Quaternion(np.asarray(R, float)).coeffs()
    return np.array([w, x, y, z])


def _joint_axis(jm: Any) -> np.ndarray:
    """Rotation axis of a 1-DoF revolute pinocchio joint, in its joint frame."""
    jd = jm.createData()
    jm.calc(jd, np.zeros(jm.nq))
    S = np.asarray(jd.S).reshape(6, -1)[:, 0]
    if np.linalg.norm(S[:3]) > 1e-12 or abs(np.linalg.norm(S[3:]) - 1.0) > 1e-9:
        raise SimulationError(f"joint {jm.shortname()} is not a revolute joint")
    return S[3:]


def _body_names(model: pin.Model) -> dict[int, str]:
    """Joint id -> name of the link it moves (its BODY frame at the joint), else the joint."""
    names = {}
    for f in model.frames:
        if f.type == pin.FrameType.BODY and f.parentJoint not in names:
            if f.placement.isIdentity(1e-12):
                names[f.parentJoint] = f.name
    return {j: names.get(j, model.names[j]) for j in range(1, model.njoints)}


def mjcf_from_biped(biped: Biped, params: SimulationParameters | None = None) -> str:
    """MJCF text of the reduced biped: free base, hinge joints, inertias, sole boxes, floor.

    Body ``k`` of the tree is pinocchio joint ``k``'s frame; MuJoCo joint names are the
    pinocchio joint names, so qpos order follows :attr:`Biped.joint_names` (checked by
    :func:`build_sim_model`). Each actuated joint has a ``general`` actuator (gain 1, affine
    bias ``-Kp q - Kd qd``, force range ``+-effort``): its control is
    ``tau_ff + Kp q_ref + Kd qd_ref``.
    """
    p = params or SimulationParameters()
    model = biped.model
    mu = float(biped.friction)
    kp = p.kp_per_kg * biped.mass
    kd = p.kd_per_kg * biped.mass
    root = ET.Element("mujoco", model=str(biped.name))
    ET.SubElement(
        root,
        "compiler",
        angle="radian",
        autolimits="true",
        inertiafromgeom="false",
        balanceinertia="false",
    )
    ET.SubElement(
        root,
        "option",
        timestep=_fmt(p.timestep),
        integrator="implicitfast",
        cone="elliptic",
        impratio=_fmt(p.impratio),
        gravity=_vec([0.0, 0.0, -biped.gravity]),
    )
    vis = ET.SubElement(root, "visual")
    ET.SubElement(vis, "global", offwidth="640", offheight="480")
    ET.SubElement(vis, "headlight", ambient="0.5 0.5 0.5", diffuse="0.5 0.5 0.5")
    asset = ET.SubElement(root, "asset")
    ET.SubElement(
        asset,
        "texture",
        name="grid",
        type="2d",
        builtin="checker",
        width="256",
        height="256",
        rgb1="0.85 0.85 0.85",
        rgb2="0.7 0.7 0.7",
    )
    ET.SubElement(asset, "material", name="grid", texture="grid", texrepeat="10 10")
    default = ET.SubElement(root, "default")
    ET.SubElement(default, "geom", contype="0", conaffinity="0", group="1", rgba="0.3 0.45 0.8 1")
    world = ET.SubElement(root, "worldbody")
    contact_attrs = {
        "condim": str(p.condim),
        "friction": f"{_fmt(mu)} 0.005 0.0001",
        "solref": _vec(p.solref),
        "solimp": _vec(p.solimp),
    }
    ET.SubElement(
        world,
        "geom",
        name="floor",
        type="plane",
        size="0 0 0.05",
        material="grid",
        contype="1",
        conaffinity="1",
        group="0",
        rgba="1 1 1 1",
        **contact_attrs,
    )
    ET.SubElement(world, "light", pos="0 0 4", dir="0 0 -1", directional="true")
    body_names = _body_names(model)
    elems: dict[int, ET.Element] = {}
    idx = {n: k for k, n in enumerate(biped.joint_names)}
    for jid in range(1, model.njoints):
        parent = elems.get(int(model.parents[jid]), world)
        M = model.jointPlacements[jid]
        attrs = {"name": body_names[jid]}
        if jid > 1:
            attrs.update(pos=_vec(M.translation), quat=_vec(_quat_wxyz(M.rotation)))
        b = ET.SubElement(parent, "body", **attrs)
        elems[jid] = b
        jm = model.joints[jid]
        if jid == 1:
            ET.SubElement(b, "freejoint", name=model.names[jid])
        else:
            k = idx[model.names[jid]]
            ET.SubElement(
                b,
                "joint",
                name=model.names[jid],
                type="hinge",
                axis=_vec(_joint_axis(jm)),
                range=f"{_fmt(biped.limits.lower[k])} {_fmt(biped.limits.upper[k])}",
            )
        inertia = model.inertias[jid]
        if jid == 1:  # visual of the base: a sphere at its centre of mass
            ET.SubElement(b, "geom", type="sphere", size="0.05", pos=_vec(inertia.lever))
        mass = float(inertia.mass)
        rot_inertia = np.asarray(inertia.inertia)
        if mass < 1e-9:  # MuJoCo needs positive mass on moving bodies; 1 mg is negligible
            mass, rot_inertia = 1e-6, 1e-12 * np.eye(3)
        ET.SubElement(
            b,
            "inertial",
            pos=_vec(inertia.lever),
            mass=_fmt(mass),
            fullinertia=_vec(rot_inertia[[0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2]]),
        )
        # stick-figure visual from this joint to its children (no mass, no contact)
        for cid in range(jid + 1, model.njoints):
            if int(model.parents[cid]) == jid:
                off = model.jointPlacements[cid].translation
                if np.linalg.norm(off) > 1e-6:
                    ET.SubElement(
                        b, "geom", type="capsule", size="0.015", fromto=_vec([0, 0, 0, *off])
                    )
    for side in Side:
        fid = biped.sole_frame_ids[side]
        frame = model.frames[fid]
        Ms = frame.placement
        v = biped.foot.vertices(side)
        lo, hi = v.min(axis=0), v.max(axis=0)
        h = p.sole_thickness
        centre = Ms.act(np.array([0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * h]))
        b = elems[int(frame.parentJoint)]
        ET.SubElement(
            b,
            "geom",
            name=f"{side.value}_sole",
            type="box",
            size=_vec([0.5 * (hi[0] - lo[0]), 0.5 * (hi[1] - lo[1]), 0.5 * h]),
            pos=_vec(centre),
            quat=_vec(_quat_wxyz(Ms.rotation)),
            contype="1",
            conaffinity="0",
            group="0",
            rgba="0.1 0.1 0.1 1",
            **contact_attrs,
        )
        ET.SubElement(
            b,
            "site",
            name=f"{side.value}_sole",
            pos=_vec(Ms.translation),
            quat=_vec(_quat_wxyz(Ms.rotation)),
            size="0.005",
        )
    act = ET.SubElement(root, "actuator")
    for k, n in enumerate(biped.joint_names):
        e = float(biped.limits.effort[k])
        ET.SubElement(
            act,
            "general",
            name=n,
            joint=n,
            gaintype="fixed",
            gainprm="1",
            biastype="affine",
            biasprm=f"0 {_fmt(-kp)} {_fmt(-kd)}",
            ctrllimited="false",
            forcelimited="true",
            forcerange=f"{_fmt(-e)} {_fmt(e)}",
        )
    return ET.tostring(root, encoding="unicode")


@dataclass
class SimModel:
    """A compiled MuJoCo model of a biped and the indices a replay needs.

    Attributes
    ----------
    model: The ``mujoco.MjModel``.
    qpos_adr, dof_adr: qpos / qvel index of each actuated joint (biped joint order).
    actuator_ids: Actuator of each actuated joint (biped joint order).
    sole_geom_ids, sole_site_ids: Collision box and sole-frame site of each foot.
    base_body_id: The free-floating base body.
    kp, kd: Joint gains used [N m/rad], [N m s/rad].
    params: The parameters it was built with.
    xml: The MJCF text.
    """

    model: Any
    qpos_adr: np.ndarray
    dof_adr: np.ndarray
    actuator_ids: np.ndarray
    sole_geom_ids: dict[Side, int]
    sole_site_ids: dict[Side, int]
    base_body_id: int
    kp: float
    kd: float
    params: SimulationParameters
    xml: str


def build_sim_model(biped: Biped, params: SimulationParameters | None = None) -> SimModel:
    """Compile :func:`mjcf_from_biped` and look up joint, actuator, geom and site indices."""
    import mujoco

    p = params or SimulationParameters()
    xml = mjcf_from_biped(biped, p)
    try:
        m = mujoco.MjModel.from_xml_string(xml)
    except Exception as exc:
        raise SimulationError(f"MuJoCo cannot compile the model of {biped.name}: {exc}") from exc
    jt = mujoco.mjtObj.mjOBJ_JOINT
    jids = [mujoco.mj_name2id(m, jt, n) for n in biped.joint_names]
    if min(jids) < 0:
        raise SimulationError("MuJoCo model lacks actuated joints")
    hinge_order = [
        mujoco.mj_id2name(m, jt, j) for j in range(m.njnt) if m.jnt_type[j] != 0
    ]  # 0 = free
    if hinge_order != list(biped.joint_names):
        raise SimulationError(f"MuJoCo joint order {hinge_order} differs from the biped's")
    at = mujoco.mjtObj.mjOBJ_ACTUATOR
    gt, st = mujoco.mjtObj.mjOBJ_GEOM, mujoco.mjtObj.mjOBJ_SITE
    base = int(m.jnt_bodyid[[j for j in range(m.njnt) if m.jnt_type[j] == 0][0]])
    return SimModel(
        model=m,
        qpos_adr=np.array([m.jnt_qposadr[j] for j in jids]),
        dof_adr=np.array([m.jnt_dofadr[j] for j in jids]),
        actuator_ids=np.array([mujoco.mj_name2id(m, at, n) for n in biped.joint_names]),
        sole_geom_ids={s: mujoco.mj_name2id(m, gt, f"{s.value}_sole") for s in Side},
        sole_site_ids={s: mujoco.mj_name2id(m, st, f"{s.value}_sole") for s in Side},
        base_body_id=base,
        kp=p.kp_per_kg * biped.mass,
        kd=p.kd_per_kg * biped.mass,
        params=p,
        xml=xml,
    )


def set_state(
    sim: SimModel,
    data: Any,
    base_position: np.ndarray,
    base_quaternion_xyzw: np.ndarray,
    q_joints: np.ndarray,
    base_linear_velocity: np.ndarray | None = None,
    base_angular_velocity: np.ndarray | None = None,
    v_joints: np.ndarray | None = None,
) -> None:
    """Set MuJoCo ``qpos``/``qvel`` from a stored state (world-frame base velocities)."""
    x, y, z, w = np.asarray(base_quaternion_xyzw, float)
    quat = np.array([w, x, y, z]) / math.sqrt(w * w + x * x + y * y + z * z)
    data.qpos[:3] = base_position
    data.qpos[3:7] = quat
    data.qpos[sim.qpos_adr] = q_joints
    data.qvel[:] = 0.0
    if base_linear_velocity is not None:
        data.qvel[:3] = base_linear_velocity
    if base_angular_velocity is not None:
        R = pin.Quaternion(np.array([x, y, z, w]) / np.linalg.norm([x, y, z, w])).matrix()
        data.qvel[3:6] = R.T @ np.asarray(base_angular_velocity, float)  # MuJoCo: body frame
    if v_joints is not None:
        data.qvel[sim.dof_adr] = v_joints


# -------------------------------------------------------------------------------------------------
# stored contacts
# -------------------------------------------------------------------------------------------------
@dataclass
class StoredContacts:
    """The contacts a sampled motion expects, per sample (inferred from its kinematics and forces).

    Attributes
    ----------
    corners: (N, 2, 4, 3) world positions of the sole corners (foot order left, right) [m].
    in_contact: (N, 2, 4) corner within ``contact_height`` of the floor on a loaded foot.
    loaded: (N, 2) stored normal force above ``load_fraction`` of the weight.
    flat: (N, 2) all four corners of the foot in contact.
    normal_force: (N, 2) stored fz per foot [N].
    """

    corners: np.ndarray
    in_contact: np.ndarray
    loaded: np.ndarray
    flat: np.ndarray
    normal_force: np.ndarray

    def support_polygon(self, i: int):
        """Convex hull of the in-contact corners at sample ``i`` (None if there are none)."""
        pts = self.corners[i][self.in_contact[i]][:, :2]
        return convex_hull(pts) if len(pts) else None

    def switch_indices(self) -> np.ndarray:
        """Samples at which the set of in-contact corners differs from the previous sample's."""
        c = self.in_contact.reshape(len(self.in_contact), -1)
        return np.flatnonzero(np.any(c[1:] != c[:-1], axis=1)) + 1


FEET = (Side.LEFT, Side.RIGHT)


def infer_contacts(
    biped: Biped, samples: Mapping[str, np.ndarray], params: SimulationParameters | None = None
) -> StoredContacts:
    """Stored contact state of every sample, see the module docstring."""
    p = params or SimulationParameters()
    m, d = biped.model, biped.model.createData()
    P, Q, J = samples["base_position"], samples["base_quaternion"], samples["joint_position"]
    N = len(P)
    corners = np.zeros((N, 2, 4, 3))
    verts = {s: np.column_stack([biped.foot.vertices(s), np.zeros(4)]) for s in FEET}
    for i in range(N):
        q = biped.configuration(J[i], P[i], Q[i] / np.linalg.norm(Q[i]))
        pin.framesForwardKinematics(m, d, q)
        for k, s in enumerate(FEET):
            oMs = d.oMf[biped.sole_frame_ids[s]]
            corners[i, k] = verts[s] @ oMs.rotation.T + oMs.translation
    fz = np.column_stack(
        [
            np.asarray(samples["contact_wrench_left"])[:, 2],
            np.asarray(samples["contact_wrench_right"])[:, 2],
        ]
    )
    loaded = fz > p.load_fraction * biped.mass * biped.gravity
    in_contact = (np.abs(corners[..., 2]) <= p.contact_height) & loaded[:, :, None]
    return StoredContacts(corners, in_contact, loaded, in_contact.all(axis=2), fz)


# -------------------------------------------------------------------------------------------------
# report
# -------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Criterion:
    """One measured quantity of a replay: its worst value, the limit and when it occurred.

    Attributes
    ----------
    name: Identifier (``sole_slip``, ...).
    worst: Worst value over the run (in ``unit``); NaN when never evaluated.
    limit: Pass limit (worst <= limit), None for informational measures.
    time: Time of the worst value [s] (NaN if none).
    unit: Unit of ``worst`` and ``limit``.
    description: What it measures.
    """

    name: str
    worst: float
    limit: float | None
    time: float
    unit: str
    description: str

    @property
    def passed(self) -> bool:
        """Within the limit (informational measures and never-evaluated ones always pass)."""
        if self.limit is None or math.isnan(self.worst):
            return True
        return self.worst <= self.limit

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python form."""
        return {
            "name": self.name,
            "worst": self.worst,
            "limit": self.limit,
            "time": self.time,
            "unit": self.unit,
            "passed": self.passed,
            "description": self.description,
        }


@dataclass
class ReplayTrace:
    """Time series recorded during a replay (at every timestep, forces at the step's start).

    Attributes
    ----------
    t: (K,) times [s].
    qpos: (K, nq) MuJoCo positions.
    base_position: (K, 3) simulated base origin [m].
    base_tilt: (K,) angle of the base z axis from the vertical [rad].
    corners: (K, 2, 4, 3) simulated sole corners (left, right) [m].
    foot_force: (K, 2, 3) floor force on each foot, world frame [N].
    foot_moment: (K, 2, 3) its moment about the world origin [N m].
    foot_cop: (K, 2, 2) CoP of each foot (NaN when unloaded) [m], of the wrench averaged over
        ``force_window``.
    cop: (K, 2) CoP of the total ground reaction, likewise (NaN when unloaded) [m].
    joint_error: (K, n) q_ref - q [rad].
    torque: (K, n) applied (clamped) joint torques [N m].
    saturated: (K, n) the PD + feed-forward command exceeded the effort limit.
    """

    t: np.ndarray
    qpos: np.ndarray
    base_position: np.ndarray
    base_tilt: np.ndarray
    corners: np.ndarray
    foot_force: np.ndarray
    foot_moment: np.ndarray
    foot_cop: np.ndarray
    cop: np.ndarray
    joint_error: np.ndarray
    torque: np.ndarray
    saturated: np.ndarray


@dataclass
class ReplayReport:
    """Result of one physics replay.

    Attributes
    ----------
    name: Primitive or gait name.
    duration: Stored duration [s].
    simulated: Simulated duration [s] (shorter than ``duration`` after a fall).
    fell: The run stopped because the base tilted or dropped beyond the limits.
    criteria: The measures, see the module docstring.
    kp, kd: Gains used [N m/rad], [N m s/rad].
    trace: Recorded time series (not in :meth:`to_dict`).
    """

    name: str
    duration: float
    simulated: float
    fell: bool
    criteria: tuple[Criterion, ...]
    kp: float
    kd: float
    trace: ReplayTrace | None = field(default=None, repr=False)

    @property
    def passed(self) -> bool:
        """No fall and every criterion within its limit."""
        return not self.fell and all(c.passed for c in self.criteria)

    def criterion(self, name: str) -> Criterion:
        """The criterion called ``name``."""
        for c in self.criteria:
            if c.name == name:
                return c
        raise KeyError(name)

    def failures(self) -> list[str]:
        """One line per failed criterion."""
        out = [f"fell at t = {self.simulated:.3f} s"] if self.fell else []
        for c in self.criteria:
            if not c.passed:
                out.append(
                    f"{c.name} = {c.worst:.4g} {c.unit} > {c.limit:.4g} {c.unit} "
                    f"at t = {c.time:.3f} s"
                )
        return out

    def summary(self) -> str:
        """A readable table of the criteria."""
        lines = [
            f"{self.name}: {'PASSED' if self.passed else 'FAILED'}  (simulated "
            f"{self.simulated:.3f} of {self.duration:.3f} s, Kp {self.kp:.1f} N m/rad, "
            f"Kd {self.kd:.2f} N m s/rad{', FELL' if self.fell else ''})",
            f"  {'criterion':<22}{'worst':>11}{'limit':>11}  {'unit':<6}{'at t [s]':>9}  ok",
        ]
        for c in self.criteria:
            lim = "-" if c.limit is None else f"{c.limit:.4g}"
            tt = "-" if not math.isfinite(c.time) else f"{c.time:.3f}"
            ok = "-" if c.limit is None else ("yes" if c.passed else "NO")
            lines.append(f"  {c.name:<22}{c.worst:>11.4g}{lim:>11}  {c.unit:<6}{tt:>9}  {ok}")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python form (JSON-serialisable)."""
        return {
            "name": self.name,
            "duration": self.duration,
            "simulated": self.simulated,
            "fell": self.fell,
            "passed": self.passed,
            "kp": self.kp,
            "kd": self.kd,
            "criteria": {c.name: c.to_dict() for c in self.criteria},
        }


# -------------------------------------------------------------------------------------------------
# replay
# -------------------------------------------------------------------------------------------------
def _hermite(ts: np.ndarray, y: np.ndarray, dy: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Cubic Hermite interpolation of samples ``y`` with slopes ``dy`` at times ``t``."""
    i = np.clip(np.searchsorted(ts, t, side="right") - 1, 0, len(ts) - 2)
    h = (ts[i + 1] - ts[i])[:, None]
    s = ((t - ts[i]) / (ts[i + 1] - ts[i]))[:, None]
    h00 = 2 * s**3 - 3 * s**2 + 1
    h10 = s**3 - 2 * s**2 + s
    h01 = -2 * s**3 + 3 * s**2
    h11 = s**3 - s**2
    return h00 * y[i] + h10 * h * dy[i] + h01 * y[i + 1] + h11 * h * dy[i + 1]


def _linear(ts: np.ndarray, y: np.ndarray, t: np.ndarray) -> np.ndarray:
    return np.column_stack([np.interp(t, ts, y[:, j]) for j in range(y.shape[1])])


def check_samples(biped: Biped, samples: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The sample arrays as float arrays, after checking names, shapes and the time grid."""
    missing = [k for k in REQUIRED_SAMPLES if k not in samples]
    if missing:
        raise SimulationError(f"samples lack {', '.join(missing)}")
    s = {k: np.asarray(v, float) for k, v in samples.items()}
    t = s["t"]
    if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
        raise SimulationError("samples 't' must be increasing with >= 2 times")
    n = biped.n_joints
    cols = {"base_quaternion": 4, "zmp": 2, "contact_wrench_left": 6, "contact_wrench_right": 6}
    for k in REQUIRED_SAMPLES[1:]:
        want = (t.size, n if k.startswith("joint_") else cols.get(k, 3))
        if s[k].shape != want:
            raise SimulationError(f"samples {k!r} has shape {s[k].shape}, expected {want}")
    for k, v in s.items():
        if not np.all(np.isfinite(v)):
            raise SimulationError(f"samples {k!r} are not all finite")
    return s


def _window_mean(x: np.ndarray, window: float, dt: float) -> np.ndarray:
    """Centred moving average along the first axis over ``window`` [s] (ends: shorter)."""
    n = max(1, int(round(window / dt)) // 2 * 2 + 1)
    if n == 1 or len(x) < 2:
        return x.copy()
    c = np.cumsum(np.concatenate([np.zeros((1, *x.shape[1:])), x]), axis=0)
    k = np.arange(len(x))
    lo, hi = np.clip(k - n // 2, 0, len(x)), np.clip(k + n // 2 + 1, 0, len(x))
    shape = (-1,) + (1,) * (x.ndim - 1)
    return (c[hi] - c[lo]) / (hi - lo).reshape(shape)


def _foot_cop(force: np.ndarray, moment: np.ndarray, min_fz: float) -> np.ndarray:
    fz = force[..., 2]
    with np.errstate(invalid="ignore", divide="ignore"):
        cop = np.stack([-moment[..., 1] / fz, moment[..., 0] / fz], axis=-1)
    cop[fz <= min_fz] = np.nan
    return cop


def replay(
    biped: Biped,
    samples: Mapping[str, np.ndarray],
    *,
    name: str = "",
    params: SimulationParameters | None = None,
    sim: SimModel | None = None,
    base_offset: np.ndarray | None = None,
) -> ReplayReport:
    """Play the sampled motion back in MuJoCo under PD + feed-forward torque control.

    Parameters
    ----------
    biped
        The robot (e.g. :func:`wpsynth.model.robot.load_robot_from_file`).
    samples
        Datasets of an HDF5 ``samples`` group (primitive or gait), see ``docs/format.md``.
    name
        Name used in the report.
    params
        Physics/control settings (default :class:`SimulationParameters`); ignored when ``sim``
        is given (its own parameters are used).
    sim
        A model from :func:`build_sim_model` to reuse across replays.
    base_offset
        Added to the stored initial base position [m] (a perturbation for tests).

    Returns
    -------
    ReplayReport
        The criteria of the module docstring and the recorded :class:`ReplayTrace`.
    """
    import mujoco

    s = check_samples(biped, samples)
    sim = sim or build_sim_model(biped, params)
    p = sim.params
    m = sim.model
    d = mujoco.MjData(m)
    ts = s["t"] - s["t"][0]
    T = float(ts[-1])
    dt = p.timestep
    n_steps = int(round(T / dt))
    t_sim = np.arange(n_steps + 1) * dt
    t_sim[-1] = min(t_sim[-1], T)
    # reference at every timestep
    qd_ref = (
        _hermite(ts, s["joint_velocity"], s["joint_acceleration"], t_sim)
        if "joint_acceleration" in s
        else _linear(ts, s["joint_velocity"], t_sim)
    )
    q_ref = _hermite(ts, s["joint_position"], s["joint_velocity"], t_sim)
    tau_ff = _linear(ts, s["joint_torque"], t_sim)
    ctrl = tau_ff + sim.kp * q_ref + sim.kd * qd_ref
    effort = biped.limits.effort

    contacts = infer_contacts(biped, s, p)
    weight = biped.mass * biped.gravity
    base0 = s["base_position"][0] + (0.0 if base_offset is None else np.asarray(base_offset))
    set_state(
        sim,
        d,
        base0,
        s["base_quaternion"][0],
        s["joint_position"][0],
        s["base_linear_velocity"][0],
        s["base_angular_velocity"][0],
        s["joint_velocity"][0],
    )
    mujoco.mj_forward(m, d)

    K = n_steps + 1
    nq = m.nq
    rec_qpos = np.zeros((K, nq))
    rec_base = np.zeros((K, 3))
    rec_tilt = np.zeros(K)
    rec_corners = np.zeros((K, 2, 4, 3))
    rec_force = np.zeros((K, 2, 3))
    rec_moment = np.zeros((K, 2, 3))
    rec_qerr = np.zeros((K, biped.n_joints))
    rec_tau = np.zeros((K, biped.n_joints))
    rec_sat = np.zeros((K, biped.n_joints), bool)
    verts = {s_: np.column_stack([biped.foot.vertices(s_), np.zeros(4)]) for s_ in FEET}
    geom_foot = {sim.sole_geom_ids[f]: k for k, f in enumerate(FEET)}
    base_ref_z = np.interp(t_sim, ts, s["base_position"][:, 2])
    f6 = np.zeros(6)
    fell = False
    k_end = K - 1

    def measure(k: int) -> None:
        """Record the state of ``d`` (positions and contacts computed at time t_sim[k])."""
        rec_base[k] = d.xpos[sim.base_body_id]
        rec_tilt[k] = math.acos(max(-1.0, min(1.0, d.xmat[sim.base_body_id][8])))
        for j, f in enumerate(FEET):
            sid = sim.sole_site_ids[f]
            R = d.site_xmat[sid].reshape(3, 3)
            rec_corners[k, j] = verts[f] @ R.T + d.site_xpos[sid]
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom[0]), int(c.geom[1])
            if g2 in geom_foot:
                j, sign = geom_foot[g2], 1.0  # the normal points from geom1 to geom2
            elif g1 in geom_foot:
                j, sign = geom_foot[g1], -1.0
            else:
                continue
            mujoco.mj_contactForce(m, d, i, f6)
            fw = sign * (c.frame.reshape(3, 3).T @ f6[:3])
            rec_force[k, j] += fw
            rec_moment[k, j] += np.cross(c.pos, fw)

    for k in range(K):
        rec_qpos[k] = d.qpos
        q = d.qpos[sim.qpos_adr].copy()
        qd = d.qvel[sim.dof_adr].copy()
        d.ctrl[sim.actuator_ids] = ctrl[min(k, K - 1)]
        cmd = ctrl[k] - sim.kp * q - sim.kd * qd
        rec_sat[k] = np.abs(cmd) > effort
        rec_tau[k] = np.clip(cmd, -effort, effort)
        rec_qerr[k] = q_ref[k] - q
        if k < K - 1:
            mujoco.mj_step(m, d)  # forward at t_k (contacts, xpos) then integrate to t_k+1
        else:
            mujoco.mj_forward(m, d)
        measure(k)
        drop = (base_ref_z[k] - rec_base[k, 2]) / max(base_ref_z[k], 1e-9)
        if rec_tilt[k] >= MAX_TILT or drop >= MAX_HEIGHT_DROP or not np.all(np.isfinite(d.qpos)):
            fell = True
            k_end = k
            break
    sl = slice(0, k_end + 1)
    trace_t = t_sim[sl]
    avg_f, avg_m = (_window_mean(x[sl], p.force_window, dt) for x in (rec_force, rec_moment))
    foot_cop = _foot_cop(avg_f, avg_m, 1e-3 * weight)
    cop = _foot_cop(avg_f.sum(axis=1), avg_m.sum(axis=1), 1e-3 * weight)
    trace = ReplayTrace(
        t=trace_t,
        qpos=rec_qpos[sl],
        base_position=rec_base[sl],
        base_tilt=rec_tilt[sl],
        corners=rec_corners[sl],
        foot_force=rec_force[sl],
        foot_moment=rec_moment[sl],
        foot_cop=foot_cop,
        cop=cop,
        joint_error=rec_qerr[sl],
        torque=rec_tau[sl],
        saturated=rec_sat[sl],
    )
    criteria = _evaluate(biped, s, ts, contacts, trace, p, fell)
    return ReplayReport(
        name=name,
        duration=T,
        simulated=float(trace_t[-1]),
        fell=fell,
        criteria=criteria,
        kp=sim.kp,
        kd=sim.kd,
        trace=trace,
    )


def _worst(values: np.ndarray, t: np.ndarray) -> tuple[float, float]:
    ok = np.isfinite(values)
    if not ok.any():
        return math.nan, math.nan
    i = int(np.nanargmax(np.where(ok, values, -np.inf)))
    return float(values[i]), float(t[i])


def _evaluate(
    biped: Biped,
    s: dict[str, np.ndarray],
    ts: np.ndarray,
    contacts: StoredContacts,
    tr: ReplayTrace,
    p: SimulationParameters,
    fell: bool,
) -> tuple[Criterion, ...]:
    t = tr.t
    weight = biped.mass * biped.gravity
    # nearest stored sample (the grid need not be uniform)
    idx = np.clip(np.searchsorted(ts, t), 0, len(ts) - 1)
    prev = np.clip(idx - 1, 0, len(ts) - 1)
    idx = np.where(np.abs(ts[prev] - t) < np.abs(ts[idx] - t), prev, idx)
    crit: list[Criterion] = []
    # falls
    base_z = np.interp(t, ts, s["base_position"][:, 2])
    drop = (base_z - tr.base_position[:, 2]) / base_z
    w, wt = _worst(tr.base_tilt, t)
    crit.append(Criterion("base_tilt", w, MAX_TILT, wt, "rad", "base z axis from vertical"))
    w, wt = _worst(drop, t)
    crit.append(
        Criterion("base_height_drop", w, MAX_HEIGHT_DROP, wt, "1", "stored - sim base height, rel.")
    )
    # flat-loaded soles: lift and slip
    lift = np.full(len(t), np.nan)
    slip = np.full(len(t), np.nan)
    for j in range(2):
        flat = contacts.flat[idx, j]
        ref = None
        for k in range(len(t)):
            if not flat[k]:
                ref = None
                continue
            xy = tr.corners[k, j, :, :2]
            if ref is None:
                ref = xy.copy()
            lift[k] = np.nanmax([lift[k], tr.corners[k, j, :, 2].max()])
            sl = float(np.linalg.norm(xy - ref, axis=1).max())
            slip[k] = np.nanmax([slip[k], sl])
    w, wt = _worst(lift, t)
    crit.append(
        Criterion("sole_lift", w, MAX_SOLE_LIFT, wt, "m", "max corner height, flat-loaded sole")
    )
    w, wt = _worst(slip, t)
    crit.append(Criterion("sole_slip", w, MAX_SOLE_SLIP, wt, "m", "corner drift since flat-loaded"))
    # CoP in the stored support polygon
    switches = np.concatenate([[0.0], ts[contacts.switch_indices()]])
    near_switch = (
        np.min(np.abs(t[:, None] - switches[None, :]), axis=1) <= p.switch_window
        if len(switches)
        else np.zeros(len(t), bool)
    )
    fz_avg = _window_mean(tr.foot_force[:, :, 2], p.force_window, p.timestep)
    fz = fz_avg.sum(axis=1)
    check = (fz > p.cop_min_force_fraction * weight) & ~near_switch & np.isfinite(tr.cop[:, 0])
    outside = np.full(len(t), np.nan)
    hulls: dict[int, Any] = {}
    for k in np.flatnonzero(check):
        i = int(idx[k])
        if i not in hulls:
            hulls[i] = contacts.support_polygon(i)
        h = hulls[i]
        if h is not None:
            outside[k] = -h.margin(tr.cop[k])
    w, wt = _worst(outside, t)
    crit.append(
        Criterion(
            "cop_outside_support", w, COP_SLACK, wt, "m", "measured CoP outside stored polygon"
        )
    )
    # final base position
    if fell:
        err, te = math.inf, float(t[-1])
    else:
        err = float(np.linalg.norm(tr.base_position[-1] - s["base_position"][-1]))
        te = float(t[-1])
    crit.append(
        Criterion("final_base_error", err, MAX_FINAL_BASE_ERROR, te, "m", "|base sim - stored|")
    )
    # informational
    zmp = _linear(ts, s["zmp"], t)
    dz = np.linalg.norm(tr.cop - zmp, axis=1)
    dz[~check] = np.nan
    w, wt = _worst(dz, t)
    crit.append(Criterion("cop_vs_zmp", w, None, wt, "m", "|measured CoP - stored ZMP|"))
    fz_ref = np.column_stack(
        [_linear(ts, s[f"contact_wrench_{f.value}"][:, 2:3], t)[:, 0] for f in FEET]
    )
    fz_err = np.abs(fz_avg - fz_ref).max(axis=1) / weight
    fz_err[near_switch] = np.nan
    w, wt = _worst(fz_err, t)
    crit.append(Criterion("foot_fz_error", w, None, wt, "1", "max |fz sim - stored| / weight"))
    q_sim = tr.qpos[:, [4, 5, 6, 3]]  # MuJoCo w x y z -> x y z w
    dots = np.abs(np.sum(q_sim * s["base_quaternion"][idx], axis=1))
    dots /= np.linalg.norm(q_sim, axis=1) * np.linalg.norm(s["base_quaternion"][idx], axis=1)
    w, wt = _worst(2.0 * np.arccos(np.clip(dots, -1.0, 1.0)), t)
    crit.append(Criterion("base_rotation_error", w, None, wt, "rad", "sim vs stored base"))
    w, wt = _worst(np.abs(tr.joint_error).max(axis=1), t)
    crit.append(Criterion("joint_error", w, None, wt, "rad", "max |q_ref - q|"))
    sat = tr.saturated.any(axis=1)
    crit.append(
        Criterion(
            "torque_saturated",
            float(sat.mean()),
            None,
            float(t[np.argmax(sat)]) if sat.any() else math.nan,
            "1",
            "fraction of time any torque is clamped",
        )
    )
    w, wt = _worst((np.abs(tr.torque) / biped.limits.effort).max(axis=1), t)
    crit.append(Criterion("torque_peak", w, None, wt, "1", "max |tau| / effort limit"))
    return tuple(crit)


# -------------------------------------------------------------------------------------------------
# gait files
# -------------------------------------------------------------------------------------------------
def gait_names(path: str | Path) -> list[str]:
    """Names of the groups under ``/gaits`` of a file (sorted; empty if there is none)."""
    import h5py

    with h5py.File(path, "r") as f:
        g = f.get("gaits")
        return sorted(g.keys()) if g is not None else []


def read_gait_samples(path: str | Path, name: str) -> dict[str, np.ndarray]:
    """The datasets of ``/gaits/<name>/samples`` (same layout as a primitive's samples)."""
    import h5py

    with h5py.File(path, "r") as f:
        key = f"gaits/{name}/samples"
        if key not in f:
            have = ", ".join(sorted(f["gaits"].keys())) if "gaits" in f else "none"
            raise SimulationError(f"{path}: no gait {name!r} (have: {have})")
        g = f[key]
        return {k: np.asarray(g[k][()]) for k in g}


# -------------------------------------------------------------------------------------------------
# video
# -------------------------------------------------------------------------------------------------
def save_video(
    sim: SimModel, report: ReplayReport, path: str | Path, fps: int = 30, size=(480, 360)
) -> str:
    """Write the replay as a GIF or MP4; returns ``"mujoco"`` or ``"matplotlib"`` (the renderer).

    MuJoCo's offscreen renderer needs an OpenGL context (``MUJOCO_GL=egl`` headless); when it
    cannot be created, a matplotlib stick figure of the simulated bodies is drawn instead.
    """
    path = Path(path)
    ext = path.suffix.lower()
    if ext not in (".gif", ".mp4"):
        raise SimulationError(f"{path}: video must be .gif or .mp4")
    tr = report.trace
    if tr is None or len(tr.t) == 0:
        raise SimulationError("the report has no trace to render")
    step = max(1, int(round(1.0 / (fps * sim.params.timestep))))
    frames_k = list(range(0, len(tr.t), step))
    try:
        with warnings.catch_warnings():  # GLFW warns before failing without a display
            warnings.simplefilter("ignore")
            frames = _render_mujoco(sim, tr, frames_k, size)
        _write_frames(frames, path, fps)
        return "mujoco"
    except SimulationError:
        raise
    except Exception:  # no OpenGL context: fall back to matplotlib
        _render_matplotlib(sim, tr, frames_k, path, fps)
        return "matplotlib"


def _render_mujoco(sim: SimModel, tr: ReplayTrace, frames_k: list[int], size) -> list[np.ndarray]:
    import mujoco

    m = sim.model
    d = mujoco.MjData(m)
    renderer = mujoco.Renderer(m, size[1], size[0])
    cam = mujoco.MjvCamera()
    cam.distance, cam.elevation, cam.azimuth = 1.8 * _height(tr), -15.0, 120.0
    frames = []
    try:
        for k in frames_k:
            d.qpos[:] = tr.qpos[k]
            mujoco.mj_kinematics(m, d)
            cam.lookat[:] = [tr.base_position[k, 0], tr.base_position[k, 1], 0.5 * _height(tr)]
            renderer.update_scene(d, camera=cam)
            frames.append(renderer.render().copy())
    finally:
        renderer.close()
    return frames


def _height(tr: ReplayTrace) -> float:
    return max(0.5, float(np.max(tr.base_position[:, 2])) + 0.3)


def _write_frames(frames: list[np.ndarray], path: Path, fps: int) -> None:
    if path.suffix.lower() == ".gif":
        from PIL import Image

        imgs = [Image.fromarray(f) for f in frames]
        imgs[0].save(path, save_all=True, append_images=imgs[1:], duration=int(1000 / fps), loop=0)
        return
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.animation as animation
    import matplotlib.pyplot as plt

    if not animation.FFMpegWriter.isAvailable():
        raise SimulationError(f"{path}: writing MP4 needs ffmpeg on the PATH (use .gif)")
    fig = plt.figure(figsize=(frames[0].shape[1] / 100, frames[0].shape[0] / 100), dpi=100)
    ax = fig.add_axes([0, 0, 1, 1])
    ax.axis("off")
    im = ax.imshow(frames[0])
    writer = animation.FFMpegWriter(fps=fps)
    with writer.saving(fig, str(path), dpi=100):
        for f in frames:
            im.set_data(f)
            writer.grab_frame()
    plt.close(fig)


def _render_matplotlib(
    sim: SimModel, tr: ReplayTrace, frames_k: list[int], path: Path, fps: int
) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.animation as animation
    import matplotlib.pyplot as plt
    import mujoco

    m = sim.model
    d = mujoco.MjData(m)
    parents = [int(m.body_parentid[b]) for b in range(m.nbody)]
    fig = plt.figure(figsize=(6, 4.5))
    ax = fig.add_subplot(projection="3d")
    lines = [ax.plot([], [], [], "o-", color="C0", lw=2, ms=3)[0] for _ in range(1, m.nbody)]
    soles = [ax.plot([], [], [], "-", color="k", lw=2)[0] for _ in range(2)]
    lo = tr.base_position.min(axis=0) - 0.6
    hi = tr.base_position.max(axis=0) + 0.6
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(0.0, _height(tr))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    title = ax.set_title("")

    def draw(k: int):
        d.qpos[:] = tr.qpos[k]
        mujoco.mj_kinematics(m, d)
        for b, ln in zip(range(1, m.nbody), lines, strict=True):
            pb = parents[b]
            seg = np.array([d.xpos[pb] if pb > 0 else d.xpos[b], d.xpos[b]])
            ln.set_data(seg[:, 0], seg[:, 1])
            ln.set_3d_properties(seg[:, 2])
        for j, ln in enumerate(soles):
            c = tr.corners[k, j][[0, 1, 2, 3, 0]]
            ln.set_data(c[:, 0], c[:, 1])
            ln.set_3d_properties(c[:, 2])
        title.set_text(f"t = {tr.t[k]:.2f} s")
        return [*lines, *soles, title]

    anim = animation.FuncAnimation(fig, draw, frames=frames_k, blit=False)
    if path.suffix.lower() == ".gif":
        writer = animation.PillowWriter(fps=fps)
    else:
        if not animation.FFMpegWriter.isAvailable():
            plt.close(fig)
            raise SimulationError(f"{path}: writing MP4 needs ffmpeg on the PATH (use .gif)")
        writer = animation.FFMpegWriter(fps=fps)
    anim.save(str(path), writer=writer)
    plt.close(fig)


# -------------------------------------------------------------------------------------------------
# files (used by ``wpsynth simulate``)
# -------------------------------------------------------------------------------------------------
def select_runs(
    path: str | Path,
    names: list[str] | tuple[str, ...] = (),
    gaits: list[str] | tuple[str, ...] = (),
) -> list[tuple[str, str]]:
    """``(kind, name)`` pairs to replay from a file, ``kind`` being ``"primitive"`` or ``"gait"``.

    The given primitive ``names`` and ``gaits``; with neither, every gait of ``/gaits`` if the
    file has one, else every primitive. Unknown names are a :class:`SimulationError` naming the
    file; an unreadable or foreign file a :class:`~wpsynth.errors.DatabaseError`.
    """
    from ..library.database import open_database

    with open_database(path) as db:
        have = db.names()
    have_gaits = gait_names(path)
    for n in names:
        if n not in have:
            raise SimulationError(f"{path}: no primitive {n!r} (have: {', '.join(have) or 'none'})")
    for g in gaits:
        if g not in have_gaits:
            raise SimulationError(
                f"{path}: no gait {g!r} (have: {', '.join(have_gaits) or 'none'})"
            )
    if names or gaits:
        return [("primitive", n) for n in names] + [("gait", g) for g in gaits]
    if have_gaits:
        return [("gait", g) for g in have_gaits]
    if not have:
        raise SimulationError(f"{path}: no primitives and no gaits to replay")
    return [("primitive", n) for n in have]


def run_samples(path: str | Path, kind: str, name: str) -> dict[str, np.ndarray]:
    """The samples of a primitive or gait of :func:`select_runs`."""
    if kind == "gait":
        return read_gait_samples(path, name)
    from ..library.database import open_database

    with open_database(path) as db:
        return db.samples(name)


def video_paths(video: str | Path, names: list[str]) -> dict[str, Path]:
    """Output file per run: ``video`` itself for one run, ``<stem>-<name><ext>`` for several.

    Checked before any replay: the suffix must be ``.gif`` or ``.mp4`` (MP4 needs ffmpeg).
    """
    video = Path(video)
    ext = video.suffix.lower()
    if ext not in (".gif", ".mp4"):
        raise SimulationError(f"{video}: video must be .gif or .mp4")
    if ext == ".mp4":
        import matplotlib.animation as animation

        if not animation.FFMpegWriter.isAvailable():
            raise SimulationError(f"{video}: writing MP4 needs ffmpeg on the PATH (use .gif)")
    if len(names) == 1:
        return {names[0]: video}
    return {n: video.with_name(f"{video.stem}-{n}{video.suffix}") for n in names}
