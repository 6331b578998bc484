"""The MuJoCo model of a biped: MJCF from the reduced pinocchio model, box soles, contact
and integration parameters.

Model (:func:`mjcf_from_biped`). The MJCF is generated from the *reduced* pinocchio model of the
:class:`~..model.robot.Biped` (body tree, joint placements and axes, inertias): the joints that
the robot file locks (Talos' arms, torso, head) were merged into their parent bodies by
``pinocchio.buildReducedModel`` and so are welded at their locked positions with no DoF. The
base is a free joint; URDF meshes are ignored. The only collision geometry is one box per foot
whose bottom face is the foot polygon (``biped.foot.vertices(side)``) in the sole plane of the
sole frame, and the floor plane z = 0; box-plane collision puts one contact at each bottom corner
that touches the floor, i.e. exactly the corners the NLP uses. Joint ranges are the URDF's.

Contact and integration parameters (:class:`SimulationParameters`, all documented there):

* timestep 0.5 ms, semi-implicit ``Euler`` integrator with the PD loop's damping in the mass
  matrix: every actuated joint gets an ``armature`` of ``timestep * Kd``. That is implicit Euler
  for the damping (``(M + h Kd) (v+ - v) / h = f - Kd v`` is the implicit update of
  ``M dv/dt = f - Kd v``, which the light foot links need at this step) written so that the
  contact solver sees it. MuJoCo's ``implicitfast`` integrates the same damping implicitly but
  *after* the constraint solve, so the contact forces are sized for the smaller inertia ``M``
  and a loaded sole drifts at a velocity proportional to ``h Kd`` (MuJoCo issue #3443): on
  ``database/tulip.h5``'s 2 m moving walk the stance soles slid ~1 mm sideways per 0.8 s stance
  at 6 % of the friction limit, independently of ``impratio`` (1, 10, 100) and
  ``noslip_iterations``, and the base ended 17 mm off; with the armature the slide is 0.05 mm
  per stance and the base ends 3.3 mm off, at 0.5 ms and at 1 ms steps alike. The replay adds
  ``h Kd qdd_ref`` to the feed-forward torque, so that the reference motion sees the robot's
  own inertia and not the integrator's (``integrator="implicitfast"`` keeps the old scheme
  for comparison, without armature or compensation);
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

Scene (:func:`mjcf_from_biped` with a :class:`~..walk.scene.Scene` that has geometry, e.g. the
scene stored with a walk by ``wpsynth plan --scene``). Each box and step-over becomes a static
box geom of the world body (``box[i]``, ``step_over[i]``: the scene file's names) standing on
the floor, each slope a box 2 cm thick (:data:`SLOPE_THICKNESS`) whose top face is the slope
plane (``slope[i]``); keep-out regions have no geometry. They carry the floor's contact
parameters (:func:`_contact_attrs`), so a sole on a tread is in the same contact as on the floor.
The robot then gets collision geoms for its legs (:func:`_leg_geoms`): per leg a capsule for the
thigh and for the shank along the joint-to-joint segments of the reduced model, of radius
:data:`LEG_RADIUS_FRACTION` of the foot width, and a box over the foot rectangle from the top of
the sole box up to the ankle. Contact bits keep them apart from everything but the scene: the
floor is ``contype 1 / conaffinity 1``, the soles ``1 / 0`` (they touch the floor and the scene,
not each other), the scene geoms ``1 / 3`` and the leg geoms ``2 / 0``: a leg geom touches a
scene geom (bit 2) and nothing else (not the floor, the soles, the other leg); the scene's geoms
and the floor share the world body and never collide. Without a scene, or with one of keep-out
regions only, the MJCF is exactly what it was without one.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ..errors import SimulationError
from ..model.robot import Biped, Side, xml_float
from ..model.terrain import slope_gravity

if TYPE_CHECKING:
    from ..walk.scene import Scene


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
    integrator: ``"Euler"`` (the PD damping as joint armature ``timestep * Kd``, default) or
        ``"implicitfast"`` (MuJoCo's implicit damping after the contact solve).
    sole_thickness: Height of the foot collision box above the sole plane [m].
    contact_height: A stored corner within this height of the floor may be in contact [m].
    load_fraction: A foot is loaded when its stored fz exceeds this fraction of the weight [1].
    cop_min_force_fraction: CoP checked only when the measured fz exceeds this fraction of the
        weight [1].
    switch_window: CoP not checked this close to a change of the stored contact set (or to
        the start of the run) [s].
    force_window: The measured contact wrenches are averaged over this centred window before
        CoPs and force errors are computed [s] (the stored sample step).
    stabilise: Re-anchor the leg references to the world (:mod:`.stabiliser`: swing soles
        follow their stored world trajectory, stance legs carry the base to its stored world
        pose from where the sole is, weighted by the stored share of the load); off by default
        (the open-loop replay).
    slope: The slope [deg] the run stands on (a walk's or primitive's, their flags name it):
        the model's floor is the slope's plane and its gravity leans in it
        (:func:`~wpsynth.model.terrain.slope_gravity`), exactly the physics of one inclined
        plane; 0 on level ground.
    """

    timestep: float = 0.0005
    kp_per_kg: float = 25.0
    kd_per_kg: float = 1.0
    solref: tuple[float, float] = (0.005, 1.0)
    solimp: tuple[float, float, float, float, float] = (0.95, 0.99, 0.001, 0.5, 2.0)
    condim: int = 3
    impratio: float = 10.0
    integrator: str = "Euler"
    sole_thickness: float = 0.01
    contact_height: float = 1e-3
    load_fraction: float = 1e-3
    cop_min_force_fraction: float = 0.05
    switch_window: float = 0.01
    force_window: float = 0.005
    stabilise: bool = False
    slope: float = 0.0


INTEGRATORS = ("Euler", "implicitfast")


def damping_armature(p: SimulationParameters, biped: Biped) -> float:
    """Armature of every actuated joint [kg m^2]: ``timestep * Kd`` under ``Euler`` (the PD
    damping integrated implicitly inside the contact solve, see the module docstring), else 0.
    """
    if p.integrator not in INTEGRATORS:
        raise SimulationError(f"integrator must be one of {INTEGRATORS}, got {p.integrator!r}")
    return p.timestep * p.kd_per_kg * biped.mass if p.integrator == "Euler" else 0.0


# -------------------------------------------------------------------------------------------------
# model
# -------------------------------------------------------------------------------------------------
def _vec(v: Any) -> str:
    return " ".join(xml_float(x) for x in np.ravel(v))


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


def scene_geometry(scene: Scene | None) -> Scene | None:
    """``scene`` if it has boxes, step-overs or slopes to build, else None (no scene, or one of
    keep-out regions only: the physics model is the flat-ground one).
    """
    return None if scene is None or scene.is_flat else scene


def mjcf_from_biped(
    biped: Biped, params: SimulationParameters | None = None, scene: Scene | None = None
) -> str:
    """MJCF text of the reduced biped: free base, hinge joints, inertias, sole boxes, floor,
    and with a ``scene`` its boxes and slopes and the legs' collision geoms (module docstring).

    Body ``k`` of the tree is pinocchio joint ``k``'s frame; MuJoCo joint names are the
    pinocchio joint names, so qpos order follows :attr:`Biped.joint_names` (checked by
    :func:`build_sim_model`). Each actuated joint has a ``general`` actuator (gain 1, affine
    bias ``-Kp q - Kd qd``, force range ``+-effort``): its control is
    ``tau_ff + Kp q_ref + Kd qd_ref``.
    """
    p = params or SimulationParameters()
    scene = scene_geometry(scene)
    root = ET.Element("mujoco", model=str(biped.name))
    world = _scene(root, biped, p)
    contact_attrs = _contact_attrs(biped, p)
    elems = _bodies(world, biped, p)
    _soles(elems, biped, p, contact_attrs)
    if scene is not None:
        _scene_geoms(world, scene, contact_attrs)
        _leg_geoms(elems, biped, p, contact_attrs)
    _actuators(root, biped, p)
    return ET.tostring(root, encoding="unicode")


def _contact_attrs(biped: Biped, p: SimulationParameters) -> dict[str, str]:
    """The contact parameters of the floor and the soles."""
    return {
        "condim": str(p.condim),
        "friction": f"{xml_float(float(biped.friction))} 0.005 0.0001",
        "solref": _vec(p.solref),
        "solimp": _vec(p.solimp),
    }


def _scene(root: ET.Element, biped: Biped, p: SimulationParameters) -> ET.Element:
    """Compiler, options, visual, assets, defaults and the floor; returns the worldbody."""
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
        timestep=xml_float(p.timestep),
        integrator=p.integrator,
        cone="elliptic",
        impratio=xml_float(p.impratio),
        gravity=_vec(
            slope_gravity(p.slope, biped.gravity) if p.slope else [0.0, 0.0, -biped.gravity]
        ),
    )
    vis = ET.SubElement(root, "visual")
    ET.SubElement(vis, "global", offwidth="640", offheight="480")
    ET.SubElement(vis, "headlight", ambient="0.5 0.5 0.5", diffuse="0.5 0.5 0.5")
    asset = ET.SubElement(root, "asset")
    grid = {"name": "grid", "type": "2d", "builtin": "checker", "width": "256", "height": "256"}
    ET.SubElement(asset, "texture", grid, rgb1="0.85 0.85 0.85", rgb2="0.7 0.7 0.7")
    ET.SubElement(asset, "material", name="grid", texture="grid", texrepeat="10 10")
    default = ET.SubElement(root, "default")
    ET.SubElement(default, "geom", contype="0", conaffinity="0", group="1", rgba="0.3 0.45 0.8 1")
    world = ET.SubElement(root, "worldbody")
    floor = {"name": "floor", "type": "plane", "size": "0 0 0.05", "material": "grid"}
    collides = {"contype": "1", "conaffinity": "1", "group": "0", "rgba": "1 1 1 1"}
    ET.SubElement(world, "geom", floor | collides, **_contact_attrs(biped, p))
    ET.SubElement(world, "light", pos="0 0 4", dir="0 0 -1", directional="true")
    return world


MIN_PRINCIPAL_INERTIA = 1e-8  # [kg m^2] the replay's floor (positive_inertia)


def positive_inertia(inertia: np.ndarray) -> np.ndarray:
    """``inertia`` with every principal moment at least :data:`MIN_PRINCIPAL_INERTIA`.

    MuJoCo refuses a body whose rotational inertia is not positive definite, and a URDF may
    give a link mass and no inertia: iCub's ``r_hip_1`` has 0.754 kg and a zero inertia tensor
    (its mirror ``l_hip_1`` 3.5e-4 to 5.1e-4 kg m^2). Pinocchio, and so the NLP and the
    verifier, take it as written; the replay floors each principal moment at 1e-8 kg m^2 (the
    0.754 kg spread over 0.2 mm), a change far below what the stick figure's armature adds.
    An inertia that already has it is returned unchanged.
    """
    inertia = np.asarray(inertia, float)
    w, V = np.linalg.eigh(0.5 * (inertia + inertia.T))
    if w.min() >= MIN_PRINCIPAL_INERTIA:
        return inertia
    return (V * np.maximum(w, MIN_PRINCIPAL_INERTIA)) @ V.T


def _bodies(world: ET.Element, biped: Biped, p: SimulationParameters) -> dict[int, ET.Element]:
    """One body per pinocchio joint (a free base, hinges), with its inertia and a stick-figure
    visual; returns the body of each joint index.
    """
    model = biped.model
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
        if jid == 1:
            ET.SubElement(b, "freejoint", name=model.names[jid])
        else:
            k = idx[model.names[jid]]
            ET.SubElement(
                b,
                "joint",
                name=model.names[jid],
                type="hinge",
                axis=_vec(_joint_axis(model.joints[jid])),
                range=f"{xml_float(biped.limits.lower[k])} {xml_float(biped.limits.upper[k])}",
                armature=xml_float(damping_armature(p, biped)),
            )
        inertia = model.inertias[jid]
        if jid == 1:  # visual of the base: a sphere at its centre of mass
            ET.SubElement(b, "geom", type="sphere", size="0.05", pos=_vec(inertia.lever))
        mass = float(inertia.mass)
        rot_inertia = np.asarray(inertia.inertia)
        if mass < 1e-9:  # MuJoCo needs positive mass on moving bodies; 1 mg is negligible
            mass, rot_inertia = 1e-6, 1e-12 * np.eye(3)
        rot_inertia = positive_inertia(rot_inertia)
        ET.SubElement(
            b,
            "inertial",
            pos=_vec(inertia.lever),
            mass=xml_float(mass),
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
    return elems


def _soles(elems: dict, biped: Biped, p: SimulationParameters, contact_attrs: dict) -> None:
    """Each sole: a box of the foot rectangle (the only geoms that touch the floor) and a site
    at the sole frame.
    """
    model = biped.model
    for side in Side:
        frame = model.frames[biped.sole_frame_ids[side]]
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


#: [m] thickness of the box that carries a slope's plane (its top face)
SLOPE_THICKNESS = 0.02
#: leg capsule radius as a fraction of the foot width (inner + outer): 22.5 mm for TULip's
#: 0.09 m foot, 27.5 mm for Talos. A stand-in for the real link volume, which the reduced model
#: does not have (URDF meshes are ignored): thin enough to stay inside the foot's width, so
#: that a shank over its own sole on a tread never reaches the tread's edge.
LEG_RADIUS_FRACTION = 0.25
#: contact bits (module docstring): floor and soles 1, leg geoms 2; scene geoms accept both
SCENE_CONTYPE, SCENE_CONAFFINITY = "1", "3"
LEG_CONTYPE, LEG_CONAFFINITY = "2", "0"
#: names of the leg segments, the last two joint-to-joint segments of a leg, hip to ankle
LEG_SEGMENTS = ("thigh", "shank")


def _yaw_quat(yaw_deg: float) -> np.ndarray:
    a = 0.5 * math.radians(yaw_deg)
    return np.array([math.cos(a), 0.0, 0.0, math.sin(a)])


def scene_geom_names(scene: Scene) -> list[str]:
    """Names of the scene's geoms in the model, in the order they are added."""
    return (
        [f"box[{i}]" for i in range(len(scene.boxes))]
        + [f"step_over[{i}]" for i in range(len(scene.step_overs))]
        + [f"slope[{i}]" for i in range(len(scene.slopes))]
    )


def _scene_geoms(world: ET.Element, scene: Scene, contact_attrs: dict) -> None:
    """Static world geoms: a box per box and step-over standing on the floor, a
    :data:`SLOPE_THICKNESS` box per slope whose top face is the slope plane through its centre
    (rotated by its yaw, then pitched by ``-angle`` about its own y so that it rises by
    ``angle`` along its x).
    """
    names = iter(scene_geom_names(scene))
    look = {"contype": SCENE_CONTYPE, "conaffinity": SCENE_CONAFFINITY, "group": "0"}
    for b in (*scene.boxes, *scene.step_overs):
        d, w, h = b.size
        ET.SubElement(
            world, "geom", look, name=next(names), type="box",
            size=_vec([0.5 * d, 0.5 * w, 0.5 * h]), pos=_vec([*b.center, 0.5 * h]),
            quat=_vec(_yaw_quat(b.yaw)), rgba="0.65 0.6 0.55 1", **contact_attrs,
        )  # fmt: skip
    for s in scene.slopes:
        R = pin.utils.rpyToMatrix(0.0, -math.radians(s.angle), math.radians(s.yaw))
        half_len = 0.5 * s.size[0] / math.cos(math.radians(s.angle))  # along the plane
        centre = np.array([*s.center, s.height]) - 0.5 * SLOPE_THICKNESS * R[:, 2]
        ET.SubElement(
            world, "geom", look, name=next(names), type="box",
            size=_vec([half_len, 0.5 * s.size[1], 0.5 * SLOPE_THICKNESS]), pos=_vec(centre),
            quat=_vec(_quat_wxyz(R)), rgba="0.6 0.65 0.55 1", **contact_attrs,
        )  # fmt: skip


def leg_geom_names() -> list[str]:
    """Names of the legs' collision geoms (``<side>_thigh``, ``<side>_shank``,
    ``<side>_foot``).
    """
    return [f"{s.value}_{n}" for s in Side for n in (*LEG_SEGMENTS, "foot")]


def _leg_geoms(elems: dict, biped: Biped, p: SimulationParameters, contact_attrs: dict) -> None:
    """Collision geoms of each leg that touch only scene geoms (module docstring).

    The segments are the offsets between consecutive joints of the leg chain below the first
    leg joint (whose offset is the pelvis, not a leg link): on every robot of this project the
    last two are hip-to-knee and knee-to-ankle. Each is a capsule of radius
    :data:`LEG_RADIUS_FRACTION` x the foot width on the body the segment's upper joint moves:
    the thigh's round ends lie beyond the hip and the knee (covering the knee), the shank's
    lower end is pulled up by the radius so that its surface ends at the ankle centre. The foot
    is a box over the sole box's rectangle (the foot polygon's bounding box) from the sole box
    top (``sole_thickness``) up to the ankle's height over the sole plane.
    """
    model = biped.model
    radius = LEG_RADIUS_FRACTION * (biped.foot.inner + biped.foot.outer)
    look = {
        "contype": LEG_CONTYPE, "conaffinity": LEG_CONAFFINITY, "group": "3",
        "rgba": "0.9 0.5 0.2 0.4",
    }  # fmt: skip
    for side in Side:
        chain = biped.leg_chains[side]
        segments = [
            (int(model.parents[c]), np.asarray(model.jointPlacements[c].translation))
            for c in chain[2:]
            if np.linalg.norm(model.jointPlacements[c].translation) > 1e-3
        ][-len(LEG_SEGMENTS) :]
        if len(segments) < len(LEG_SEGMENTS):
            raise SimulationError(
                f"{biped.name}: the {side.value} leg has {len(segments)} joint-to-joint "
                "segment(s), the scene's leg collision geoms need a thigh and a shank"
            )
        for k, (name, (body, off)) in enumerate(zip(LEG_SEGMENTS, segments, strict=True)):
            length = float(np.linalg.norm(off))
            end = off * (1.0 - radius / length) if k == len(segments) - 1 else off
            if k == len(segments) - 1 and length <= 2.0 * radius:
                raise SimulationError(
                    f"{biped.name}: the {side.value} {name} ({length:.3f} m) is shorter than "
                    f"its collision capsule's diameter ({2 * radius:.3f} m)"
                )
            ET.SubElement(
                elems[body], "geom", look, name=f"{side.value}_{name}", type="capsule",
                size=xml_float(radius), fromto=_vec([0.0, 0.0, 0.0, *end]), **contact_attrs,
            )  # fmt: skip
        frame = model.frames[biped.sole_frame_ids[side]]
        Ms = frame.placement
        ankle = biped.ankle_height(side)
        lo, hi = (f(biped.foot.vertices(side), axis=0) for f in (np.min, np.max))
        z0 = p.sole_thickness
        if ankle <= z0 + 1e-3:
            raise SimulationError(
                f"{biped.name}: the {side.value} ankle is {ankle:.3f} m over the sole plane, "
                f"not above the sole box ({z0:.3f} m): no room for the foot's collision box"
            )
        centre = Ms.act(
            np.array([0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (z0 + ankle)])
        )
        ET.SubElement(
            elems[int(frame.parentJoint)], "geom", look, name=f"{side.value}_foot", type="box",
            size=_vec([0.5 * (hi[0] - lo[0]), 0.5 * (hi[1] - lo[1]), 0.5 * (ankle - z0)]),
            pos=_vec(centre), quat=_vec(_quat_wxyz(Ms.rotation)), **contact_attrs,
        )  # fmt: skip


def _actuators(root: ET.Element, biped: Biped, p: SimulationParameters) -> None:
    """A ``general`` actuator per actuated joint: gain 1, bias ``-Kp q - Kd qd``, force range
    +-effort.
    """
    kp = p.kp_per_kg * biped.mass
    kd = p.kd_per_kg * biped.mass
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
            biasprm=f"0 {xml_float(-kp)} {xml_float(-kd)}",
            ctrllimited="false",
            forcelimited="true",
            forcerange=f"{xml_float(-e)} {xml_float(e)}",
        )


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
    scene: The scene built into it (None: flat ground, see :func:`scene_geometry`).
    scene_geom_ids: Geom id -> name of each scene geom (``box[0]``, ...).
    leg_geom_ids: Geom id -> name of each leg collision geom (``left_shank``, ...); empty
        without a scene.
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
    scene: Scene | None = None
    scene_geom_ids: dict[int, str] = field(default_factory=dict)
    leg_geom_ids: dict[int, str] = field(default_factory=dict)


def build_sim_model(
    biped: Biped, params: SimulationParameters | None = None, scene: Scene | None = None
) -> SimModel:
    """Compile :func:`mjcf_from_biped` (with the geometry of ``scene``, if it has any) and look
    up joint, actuator, geom and site indices.
    """
    import mujoco

    p = params or SimulationParameters()
    scene = scene_geometry(scene)
    xml = mjcf_from_biped(biped, p, scene)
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
    geoms = [] if scene is None else [*scene_geom_names(scene), *leg_geom_names()]
    ids = {n: mujoco.mj_name2id(m, gt, n) for n in geoms}
    legs = set(leg_geom_names())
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
        scene=scene,
        scene_geom_ids={i: n for n, i in ids.items() if n not in legs},
        leg_geom_ids={i: n for n, i in ids.items() if n in legs},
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
