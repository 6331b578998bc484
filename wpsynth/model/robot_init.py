"""``wpsynth robot init``: work out a robot file from a URDF (its legs, soles, foot rectangle,
mirror map, locked joints, nominal posture and limits).

What is guessed, and how (each guess is printed with its reason, and every one can be
overridden by a flag of :class:`InitOptions` or by editing the written file):

* **Legs.** At the URDF's zero posture the lowest body frame ends one leg (the chain of joints
  from the base to its parent joint); the lowest body frame whose joint is not in that chain
  and lies within :data:`FOOT_LEVEL` of it ends the other. Joints above the point where the
  two chains part (a waist) are not leg joints. Left and right come from the joint names
  (``left``/``right``, ``l``/``r``, ``L``/``R`` as a separate token), else from the base frame's
  +y.
* **Soles.** A frame on the ankle joint whose name contains ``sole`` is used if it is level
  (z up within 1 mrad at zero) and within :data:`SOLE_PLANE` of the foot's lowest face; else a
  new frame is added on the foot link, level, on the lowest face straight below the last leg
  joint, x along the base's x (turned round if the foot reaches further behind the ankle).
  The rectangle is :mod:`.footprint`'s; the written one is the smaller of the two feet's.
* **Mirror map.** A leg joint's partner is the other leg's joint whose name differs by the side
  token (else the joint at the same place in the other chain whose origin is the mirror image
  of its own within 1 mm). The sign is that of ``b . (-S a)`` for the joints' world axes a, b
  at zero and the reflection S in the plane half-way between the feet (a rotation about a
  reflects to one about ``-S a``). It is then checked: at seeded random leg configurations, the
  joint origins and sole placements of the mirrored configuration are the reflected ones.
* **Locked joints.** Every joint that is not a leg joint, at the SRDF's ``half_sitting`` (or
  its first reference posture) where the URDF has an SRDF beside it, else at zero. Locked
  values that are not the mirror image of their partner's are reported; ``--mirror-locked``
  puts right and centre joints at the mirror image of the left ones (Romeo's SRDF gives both
  wrists the same roll -0.4, iCub's a torso yaw of -0.052).
* **Nominal posture.** Both soles level on the floor at the track width (the soles' distance
  at zero), base yaw and pitch as at zero, the whole-body CoM above the centre of the two
  feet's rectangles, the hips at :data:`HIP_HEIGHT_RATIO` (TULip's 0.953) of their height
  with straight legs, or lower if the SRDF's posture is lower (Talos: 0.921), the posture its
  own mirror image as far as the robot allows: bounded least squares (scipy, pinocchio's
  Jacobians) within the joint limits. Reported with it: the static torque share of holding
  the weight on one leg at that height (Romeo's hip roll: 0.79 of its 46.6 N m).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import SpecError
from .footprint import FootFace, contact_rectangle, foot_face
from .robot import Biped, FootGeometry, LimitOverride, RobotSpec, Side, SoleSpec

FOOT_LEVEL = 0.05  # [m] the two feet's lowest frames at zero are this close in height
MIN_LEG_JOINTS = 3  # a leg has at least this many joints below the branch point
SOLE_PLANE = 3e-3  # [m] an existing sole frame this close to the lowest face is used
LEVEL_TOL = 1e-3  # [rad] an existing sole frame this close to level is used
HIP_HEIGHT_RATIO = 0.953  # nominal hip height / straight-leg hip height: TULip's (0.5528/0.58)
MIRROR_TOL = 1e-9  # [m] mirror check of a symmetric robot
SNAP_TOL = 1e-5  # [rad] the robot file's snap_angles when snapping makes the legs symmetric
PARTNER_TOL = 1e-3  # [m] a positional mirror partner's origin this close to the mirror image


@dataclass(frozen=True)
class InitOptions:
    """Overrides of ``wpsynth robot init`` (None: guess)."""

    name: str | None = None
    srdf: str | None = None  # a path, or "" for none
    feet: tuple[str, str] | None = None  # (left foot link, right foot link)
    sole_frames: tuple[str, str] | None = None
    sole_from_geometry: bool = False
    inset: float | None = None  # [m] of the foot rectangle
    pairs: dict[str, str] = field(default_factory=dict)  # left joint -> right joint
    lock: dict[str, float] = field(default_factory=dict)
    mirror_locked: bool = False  # right/centre locked joints at the mirror of the left's
    track_width: float | None = None  # [m]
    hip_height_ratio: float | None = None
    limits: dict[str, LimitOverride] = field(default_factory=dict)
    friction: float = 0.7
    snap_angles: float | None = None  # [rad]; None: SNAP_TOL where it makes the legs symmetric


@dataclass
class Leg:
    """One leg: joints from hip to ankle (names), the ankle joint id and the foot link."""

    side: Side
    joints: list[str]
    ankle_id: int
    foot_link: str
    why_side: str


@dataclass
class RobotInit:
    """What ``robot init`` worked out: a robot file's content plus the reasons (``notes``)."""

    source: str
    urdf_path: Path
    spec: RobotSpec
    legs: dict[Side, Leg]
    faces: dict[Side, FootFace]
    notes: dict[str, list[str]] = field(default_factory=dict)
    biped: Biped | None = None  # the robot the written file describes
    track: float = 0.0  # [m] nominal track width

    def note(self, topic: str, line: str) -> None:
        """Add a line to the report under ``topic``."""
        self.notes.setdefault(topic, []).append(line)


# ---------------------------------------------------------------------------------------------
# model, SRDF (the source URDF is found by robot_file.resolve_urdf)
# ---------------------------------------------------------------------------------------------
def full_model(urdf: Path) -> pin.Model:
    """The URDF's floating-base model; a :class:`SpecError` if pinocchio cannot read it."""
    try:
        return pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
    except Exception as exc:  # pinocchio raises ValueError/RuntimeError on a bad URDF
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise SpecError(urdf, "urdf", f"pinocchio cannot read it: {msg}") from exc


def find_srdf(urdf: Path) -> Path | None:
    """The SRDF of a URDF: ``<stem>.srdf`` beside it or in a sibling ``srdf`` folder, else the
    one SRDF there, else the one whose stem begins the URDF's (talos_reduced -> talos).
    """
    dirs = [urdf.parent, urdf.parent.parent / "srdf", urdf.parent / "srdf"]
    found = sorted({p for d in dirs if d.is_dir() for p in d.glob("*.srdf")})
    for p in found:
        if p.stem == urdf.stem:
            return p
    if len(found) == 1:
        return found[0]
    pref = [p for p in found if urdf.stem.startswith(p.stem)]
    return max(pref, key=lambda p: len(p.stem)) if pref else None


def reference_posture(model: pin.Model, srdf: Path | None) -> tuple[np.ndarray, str]:
    """The SRDF's ``half_sitting`` (else its first reference posture) of the full model, and
    where it came from; the zero posture if there is none.
    """
    q0 = pin.neutral(model)
    if srdf is None:
        return q0, "zero (no SRDF)"
    try:
        pin.loadReferenceConfigurations(model, str(srdf), False)
    except Exception as exc:  # a malformed SRDF
        raise SpecError(srdf, "srdf", f"pinocchio cannot read it: {exc}") from exc
    refs = model.referenceConfigurations
    names = [str(e.key()) for e in refs]  # pinocchio's map: entries with key() and data()
    if not names:
        return q0, f"zero ({srdf.name} has no reference posture)"
    name = "half_sitting" if "half_sitting" in names else names[0]
    return np.array(refs[name]), f'{srdf.name} "{name}"'


# ---------------------------------------------------------------------------------------------
# legs and names
# ---------------------------------------------------------------------------------------------
_SIDE_TOKENS = (  # (left token, right token, regex of a left one, regex of a right one)
    ("left", "right", r"left", r"right"),
    ("Left", "Right", r"Left", r"Right"),
    ("LEFT", "RIGHT", r"LEFT", r"RIGHT"),
    ("l", "r", r"(?<![A-Za-z])l(?=[^a-z]|$)", r"(?<![A-Za-z])r(?=[^a-z]|$)"),
    ("L", "R", r"(?<![A-Za-z])L(?=[^a-z]|$)", r"(?<![A-Za-z])R(?=[^a-z]|$)"),
)


def name_side(name: str) -> Side | None:
    """The side a name's token says (``leg_left_1``, ``l_knee``, ``LKneePitch``), or None."""
    for _, _, left, right in _SIDE_TOKENS:
        if re.search(left, name):
            return Side.LEFT
        if re.search(right, name):
            return Side.RIGHT
    return None


def swapped_names(name: str) -> list[str]:
    """The name with its side tokens swapped (left <-> right), one token kind at a time."""
    out = []
    for lt, rt, left, right in _SIDE_TOKENS:
        if re.search(left, name):
            out.append(re.sub(left, rt, name))
        if re.search(right, name):
            out.append(re.sub(right, lt, name))
    return out


def _chain(model: pin.Model, jid: int) -> list[int]:
    """Joint ids from the first joint below the floating base down to ``jid``."""
    out = []
    while jid > 1:
        out.append(int(jid))
        jid = model.parents[jid]
    return out[::-1]


def _body_frames(model: pin.Model) -> list[int]:
    return [
        i for i, f in enumerate(model.frames) if f.type == pin.FrameType.BODY and f.parentJoint > 1
    ]


def _legs_from_feet(model: pin.Model, feet: tuple[int, int], where: str) -> list[list[int]]:
    chains = [_chain(model, model.frames[f].parentJoint) for f in feet]
    common = 0
    while common < min(map(len, chains)) and chains[0][common] == chains[1][common]:
        common += 1
    legs = [c[common:] for c in chains]
    for f, c in zip(feet, legs, strict=True):
        if len(c) < MIN_LEG_JOINTS:
            raise SpecError(
                where,
                "legs",
                f"no two leg chains: the chain to {model.frames[f].name} has "
                f"{len(c)} joint(s) of its own (need at least {MIN_LEG_JOINTS})",
            )
    return legs


def find_legs(model: pin.Model, where: str, opts: InitOptions) -> dict[Side, Leg]:
    """The two legs of the full model (see the module docstring); ``where`` names the URDF."""
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    if opts.feet is not None:
        ids = []
        for link in opts.feet:
            if not model.existFrame(link):
                raise SpecError(where, "legs", f"--feet: no link {link!r} in the URDF")
            ids.append(model.getFrameId(link))
        feet = (ids[0], ids[1])
        why_feet = "given by --feet"
    else:

        def chain(f: int) -> list[int]:
            return _chain(model, model.frames[f].parentJoint)

        # lowest first; among links at one height (1 mm) the one deepest in the tree
        bodies = sorted(
            _body_frames(model),
            key=lambda f: (round(float(data.oMf[f].translation[2]), 3), -len(chain(f))),
        )
        if not bodies:
            raise SpecError(where, "legs", "no two leg chains: the URDF has no moving link")
        f1, c1 = bodies[0], chain(bodies[0])
        z1 = data.oMf[f1].translation[2]

        def own(c: list[int]) -> tuple[int, int]:
            k = 0
            while k < min(len(c), len(c1)) and c[k] == c1[k]:
                k += 1
            return len(c1) - k, len(c) - k

        others = [f for f in bodies[1:] if min(own(chain(f))) >= MIN_LEG_JOINTS]
        if not others or data.oMf[others[0]].translation[2] - z1 > FOOT_LEVEL:
            what = (
                f"the lowest other is {model.frames[others[0]].name} "
                f"{data.oMf[others[0]].translation[2] - z1:.3f} m higher"
                if others
                else "none has a chain of its own"
            )
            raise SpecError(
                where,
                "legs",
                f"no two leg chains: the lowest link at zero is {model.frames[f1].name}, and no "
                f"link on another branch of at least {MIN_LEG_JOINTS} joints is within "
                f"{FOOT_LEVEL} m of its height ({what})",
            )
        feet = (f1, others[0])
        why_feet = "the lowest link at zero and the lowest one on another branch"
    chains = _legs_from_feet(model, feet, where)
    names = [[model.names[j] for j in c] for c in chains]
    sides = []
    for nm in names:
        votes = {name_side(n) for n in nm} - {None}
        sides.append(votes.pop() if len(votes) == 1 else None)
    if sides[0] is not None and sides[1] is not None and sides[0] != sides[1]:
        why = "by the joint names"
        first = sides[0]
    else:
        y = [data.oMi[c[0]].translation[1] for c in chains]
        first = Side.LEFT if y[0] > y[1] else Side.RIGHT
        why = "by position (the leg at the base's +y is the left one; the names do not say)"
    legs = {}
    for k, (c, nm) in enumerate(zip(chains, names, strict=True)):
        side = first if k == 0 else first.other
        legs[side] = Leg(side, nm, c[-1], model.frames[feet[k]].name, f"{why}; feet: {why_feet}")
    return legs


# ---------------------------------------------------------------------------------------------
# soles and the foot rectangle
# ---------------------------------------------------------------------------------------------
def _link_of_joint(model: pin.Model, jid: int) -> str:
    """The link a joint moves (its body frame with the identity placement, else the first)."""
    cands = [f for f in model.frames if f.parentJoint == jid and f.type == pin.FrameType.BODY]
    for f in cands:
        if f.placement.isIdentity(1e-12):
            return f.name
    return cands[0].name


def _existing_sole(model: pin.Model, jid: int, given: str | None) -> str | None:
    if given is not None:
        return given
    for f in model.frames:
        if f.parentJoint == jid and f.type == pin.FrameType.BODY and "sole" in f.name.lower():
            return f.name
    return None


def choose_soles(
    model: pin.Model,
    geom: pin.GeometryModel,
    legs: dict[Side, Leg],
    where: str,
    opts: InitOptions,
    init_notes: list[str],
) -> tuple[dict[Side, SoleSpec], dict[Side, FootFace]]:
    """Sole frames and lowest faces of both feet (see the module docstring)."""
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    soles, faces = {}, {}
    for side, leg in legs.items():
        jid = leg.ankle_id
        oMj = data.oMi[jid]
        given = opts.sole_frames[0 if side is Side.LEFT else 1] if opts.sole_frames else None
        name = None if opts.sole_from_geometry else _existing_sole(model, jid, given)
        if name is not None:
            if not model.existFrame(name):
                raise SpecError(where, f"soles.{side.value}", f"no frame {name!r} in the URDF")
            oMs = data.oMf[model.getFrameId(name)]
            face = foot_face(geom, jid, oMj, oMs, where)
            tilt = float(np.arccos(np.clip(oMs.rotation[2, 2], -1.0, 1.0)))
            if given is not None or (tilt < LEVEL_TOL and abs(face.z_low) < SOLE_PLANE):
                soles[side], faces[side] = SoleSpec(frame=name), face
                init_notes.append(
                    f"{side.value}: the URDF's frame {name} ({'given' if given else 'found'}; "
                    f"{1000 * face.z_low:+.2f} mm to the lowest face, tilt {tilt:.1e} rad)"
                )
                continue
            init_notes.append(
                f"{side.value}: {name} not used (tilt {tilt:.1e} rad, {1000 * face.z_low:+.2f} "
                "mm to the lowest face): a new frame on the lowest face instead"
            )
        soles[side], faces[side] = _sole_from_geometry(model, data, geom, leg, where, init_notes)
    return soles, faces


def _sole_from_geometry(model, data, geom, leg: Leg, where: str, init_notes: list[str]):
    """A new level sole frame on the lowest face straight below the ankle joint."""
    jid = leg.ankle_id
    oMj = data.oMi[jid]
    x = data.oMi[1].rotation[:, 0].copy()
    x[2] = 0.0
    x /= np.linalg.norm(x)
    R = np.column_stack([x, np.cross([0.0, 0.0, 1.0], x), [0.0, 0.0, 1.0]])
    oMs = pin.SE3(R, oMj.translation.copy())
    face = foot_face(geom, jid, oMj, oMs, where)
    turned = ""
    if -face.points[:, 0].min() > face.points[:, 0].max():  # reaches further behind: turn
        oMs = pin.SE3(R @ np.diag([-1.0, -1.0, 1.0]), oMs.translation)
        face = foot_face(geom, jid, oMj, oMs, where)
        turned = ", x turned round (the foot reaches further behind the ankle than ahead)"
    oMs.translation[2] += face.z_low
    face = foot_face(geom, jid, oMj, oMs, where)
    parent = _link_of_joint(model, jid)
    lMs = data.oMf[model.getFrameId(parent)].actInv(oMs)
    frame = f"{leg.side.value}_sole"
    if model.existFrame(frame):
        frame = f"{leg.side.value}_sole_wpsynth"
    init_notes.append(
        f"{leg.side.value}: new frame {frame} on {parent}, "
        f"{oMj.translation[2] - oMs.translation[2]:.4f} m "
        f"straight below {model.names[jid]}, on the lowest face{turned}"
    )
    xyz = tuple(float(round(v, 9)) for v in lMs.translation)
    rpy = tuple(float(round(v, 9)) for v in pin.rpy.matrixToRpy(lMs.rotation))
    return SoleSpec(frame=frame, parent=parent, xyz=xyz, rpy=rpy), face  # type: ignore[arg-type]


def foot_rectangle(
    faces: dict[Side, FootFace], inset: float | None, where: str, notes: list[str]
) -> FootGeometry:
    """The contact rectangle both feet hold (the smaller toe/heel/inner/outer of the two)."""
    per = {}
    for side, face in faces.items():
        x0, x1, y0, y1 = contact_rectangle(face, inset)
        inner, outer = (-y0, y1) if side is Side.LEFT else (y1, -y0)
        per[side] = (x1, -x0, inner, outer)
        notes.append(
            f"{side.value}: lowest face of {', '.join(face.sources)}: "
            f"toe {x1:.4f} heel {-x0:.4f} inner {inner:.4f} outer {outer:.4f} m "
            f"({'exact face' if face.exact else 'mesh, hull inset'} "
            f"{1000 * (inset if inset is not None else (0.0 if face.exact else 3e-3)):.1f} mm)"
        )
    vals = [min(per[Side.LEFT][k], per[Side.RIGHT][k]) for k in range(4)]
    diff = max(abs(per[Side.LEFT][k] - per[Side.RIGHT][k]) for k in range(4))
    notes.append(f"the feet's rectangles differ by {1000 * diff:.2f} mm at most; the smaller kept")
    for k, v in zip(("toe", "heel", "inner", "outer"), vals, strict=True):
        if v <= 0.0:
            raise SpecError(
                where, f"foot.{k}", f"the sole origin is not inside the foot's face ({k} {v:.4f} m)"
            )
    return FootGeometry(*(float(round(v, 6)) for v in vals))


# ---------------------------------------------------------------------------------------------
# mirror map
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Reflection:
    """The sagittal reflection ``p -> c + S (p - c)`` (plane half-way between the feet)."""

    S: np.ndarray
    c: np.ndarray

    def point(self, p: np.ndarray) -> np.ndarray:
        """Mirror image of a point."""
        return self.c + self.S @ (p - self.c)


def reflection(model: pin.Model, legs: dict[Side, Leg]) -> Reflection:
    """The vertical plane half-way between the two legs' first joints and ankles at zero."""
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    ids = {s: (model.getJointId(leg.joints[0]), leg.ankle_id) for s, leg in legs.items()}
    n = sum(
        data.oMi[ids[Side.LEFT][k]].translation - data.oMi[ids[Side.RIGHT][k]].translation
        for k in (0, 1)
    )
    n[2] = 0.0  # the sagittal plane is vertical (the feet may differ in height)
    n = n / np.linalg.norm(n)
    c = 0.5 * (data.oMi[ids[Side.LEFT][0]].translation + data.oMi[ids[Side.RIGHT][0]].translation)
    return Reflection(np.eye(3) - 2.0 * np.outer(n, n), c)


def world_axes(model: pin.Model, names: list[str]) -> dict[str, np.ndarray]:
    """Rotation axes (world, at zero) of 1-DoF joints (their Jacobian's angular column)."""
    data = model.createData()
    q = pin.neutral(model)
    pin.computeJointJacobians(model, data, q)
    out = {}
    for n in names:
        jid = model.getJointId(n)
        J = pin.getJointJacobian(model, data, jid, pin.ReferenceFrame.WORLD)
        out[n] = J[3:, model.joints[jid].idx_v].copy()
    return out


def mirror_sign(refl: Reflection, a: np.ndarray, b: np.ndarray) -> float:
    """``b . (-S a)``: +1 if a rotation about ``a`` mirrors to one about ``b`` with the same
    angle, -1 if with the opposite angle (other values: the axes are not mirror images).
    """
    return float(b @ (-refl.S @ a))


def pair_joints(
    model: pin.Model,
    legs: dict[Side, Leg],
    refl: Reflection,
    where: str,
    opts: InitOptions,
    notes: list[str],
) -> dict[str, tuple[str, int]]:
    """The mirror map of the leg joints (an involution with signs)."""
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    left, right = legs[Side.LEFT].joints, legs[Side.RIGHT].joints
    origin = {n: data.oMi[model.getJointId(n)].translation for n in left + right}
    axes = world_axes(model, left + right)
    mirror: dict[str, tuple[str, int]] = {}
    taken: set[str] = set()
    for k, j in enumerate(left):
        names = [opts.pairs[j]] if j in opts.pairs else [n for n in swapped_names(j) if n in right]
        how = "--pair" if j in opts.pairs else "name"
        if not names and k < len(right):
            cand = right[k]
            if np.linalg.norm(refl.point(origin[j]) - origin[cand]) < PARTNER_TOL:
                names, how = [cand], "position"
        if not names or names[0] not in right or names[0] in taken:
            looked = ", ".join(swapped_names(j)) or "no side token in the name"
            raise SpecError(
                where,
                f"mirror.{j}",
                f"the mirror map does not close: {j} has no partner in the right leg "
                f"({', '.join(right)}); looked for {looked} and for the joint at the mirror "
                f"image of its origin (give --pair {j}=<joint>)",
            )
        r = names[0]
        taken.add(r)
        d = mirror_sign(refl, axes[j], axes[r])
        sign = 1 if d > 0 else -1
        if abs(abs(d) - 1.0) > 1e-6:
            notes.append(f"{j} / {r}: axes are not mirror images (|b.(-Sa)| = {abs(d):.6f})")
        mirror[j] = (r, sign)
        notes.append(f"{j} <-> {r} by {how}, sign {sign:+d} (b.(-Sa) = {d:+.6f})")
    mirror.update({r: (j, sg) for j, (r, sg) in list(mirror.items())})  # left rows first
    spare = [r for r in right if r not in taken]
    if spare:
        raise SpecError(
            where,
            f"mirror.{spare[0]}",
            f"the mirror map does not close: {spare[0]} has no "
            f"partner in the left leg ({', '.join(left)})",
        )
    return mirror


def origin_mirror_error(
    model: pin.Model,
    legs: dict[Side, Leg],
    mirror: dict[str, tuple[str, int]],
    refl: Reflection,
    seeds: int = 5,
) -> float:
    """Largest distance [m] between the reflected leg-joint origins of seeded random leg
    configurations of the URDF's model (joints uniform in [-1, 1] rad) and the origins of the
    mirrored configurations: :func:`mirror_error` before there are soles.
    """
    data = model.createData()
    rng = np.random.default_rng(0)
    names = legs[Side.LEFT].joints + legs[Side.RIGHT].joints
    idx = {n: model.joints[model.getJointId(n)].idx_q for n in names}
    worst = 0.0
    for _ in range(seeds):
        q = pin.neutral(model)
        for n in names:
            q[idx[n]] = rng.uniform(-1.0, 1.0)
        qm = q.copy()
        for n in names:
            other, sign = mirror[n]
            qm[idx[other]] = sign * q[idx[n]]
        pin.forwardKinematics(model, data, q)
        pos = {n: data.oMi[model.getJointId(n)].translation.copy() for n in names}
        pin.forwardKinematics(model, data, qm)
        for n in names:
            there = data.oMi[model.getJointId(mirror[n][0])].translation
            worst = max(worst, float(np.linalg.norm(refl.point(pos[n]) - there)))
    return worst


def mirror_error(biped: Biped, refl: Reflection, seeds: int = 5) -> float:
    """Largest distance [m] (rotations as chord of the sole frames' axes) between the
    reflected leg-joint origins and sole placements of seeded random configurations (base at
    the origin, joints uniform in their limits) and those of the mirrored configurations.
    """
    m, d = biped.model, biped.model.createData()
    rng = np.random.default_rng(0)
    legs = [j for cols in biped.leg_joint_columns.values() for j in cols]
    jids = [m.getJointId(biped.joint_names[c]) for c in legs]
    mirror_of = {
        m.getJointId(biped.joint_names[c]): m.getJointId(
            biped.joint_names[biped.mirror_permutation[c]]
        )
        for c in legs
    }
    worst = 0.0
    for _ in range(seeds):
        qj = rng.uniform(biped.limits.lower, biped.limits.upper)
        pin.framesForwardKinematics(m, d, biped.configuration(qj))
        pos = {j: d.oMi[j].translation.copy() for j in jids}
        sole = {s: d.oMf[biped.sole_frame_ids[s]].copy() for s in Side}
        pin.framesForwardKinematics(m, d, biped.configuration(biped.mirror_joints(qj)))
        for j in jids:
            worst = max(
                worst, float(np.linalg.norm(refl.point(pos[j]) - d.oMi[mirror_of[j]].translation))
            )
        for s in Side:
            M = d.oMf[biped.sole_frame_ids[s.other]]
            worst = max(
                worst,
                float(np.linalg.norm(refl.point(sole[s].translation) - M.translation)),
                float(np.abs(refl.S @ sole[s].rotation @ refl.S - M.rotation).max()),
            )
    return worst


# ---------------------------------------------------------------------------------------------
# locked joints, limits
# ---------------------------------------------------------------------------------------------
def locked_joints(
    model: pin.Model, legs: dict[Side, Leg], q_ref: np.ndarray, where: str, opts: InitOptions
) -> dict[str, float]:
    """Every joint that is not a leg joint, at ``q_ref`` (or ``--lock``), in model order."""
    leg = {n for lg in legs.values() for n in lg.joints}
    out = {}
    for jid in range(2, model.njoints):
        n = model.names[jid]
        if n in leg:
            continue
        jm = model.joints[jid]
        if jm.nq != 1:
            raise SpecError(
                where, f"locked.{n}", f"only 1-DoF joints can be locked ({jm.shortname()})"
            )
        out[n] = float(opts.lock.get(n, q_ref[jm.idx_q]))
    if opts.mirror_locked:
        refl = reflection(model, legs)
        axes = world_axes(model, list(out))
        for n in out:
            if n in opts.lock or name_side(n) is Side.LEFT:
                continue
            partner = next((p for p in swapped_names(n) if p in out), n)
            d = mirror_sign(refl, axes[partner], axes[n])
            if abs(abs(d) - 1.0) < 1e-6:
                out[n] = 0.0 if partner == n and d < 0 else float(np.sign(d) * out[partner])
    for n in opts.lock:
        if n not in out:
            raise SpecError(where, f"locked.{n}", "--lock: not a joint outside the legs")
    return out


def check_limits(
    model: pin.Model, legs: dict[Side, Leg], where: str, opts: InitOptions, notes: list[str]
) -> None:
    """Leg joints need finite position, velocity and effort limits (from the URDF or the
    overrides); joints without an effort limit are reported (refused if they are leg joints).
    """
    leg = [n for lg in legs.values() for n in lg.joints]
    missing = []
    for jid in range(2, model.njoints):
        n, jm = model.names[jid], model.joints[jid]
        if jm.nv != 1:
            continue
        o = opts.limits.get(n, LimitOverride())
        eff = o.effort if o.effort is not None else float(model.effortLimit[jm.idx_v])
        if not (np.isfinite(eff) and eff > 0):
            missing.append(n)
        if n not in leg:
            continue
        lo, hi = o.position or (
            model.lowerPositionLimit[jm.idx_q],
            model.upperPositionLimit[jm.idx_q],
        )
        vel = o.velocity if o.velocity is not None else float(model.velocityLimit[jm.idx_v])
        for what, ok, flag in (
            ("position", np.isfinite(lo) and np.isfinite(hi) and lo < hi, f"--position {n}=LO,HI"),
            ("velocity", np.isfinite(vel) and vel > 0, f"--velocity {n}=RAD_S"),
            ("effort", np.isfinite(eff) and eff > 0, f"--effort {n}=NM"),
        ):
            if not ok:
                raise SpecError(
                    where,
                    f"limits.{n}.{what}",
                    f"leg joint has no {what} limit in the URDF (give {flag})",
                )
    if missing:
        notes.append(f"no effort limit in the URDF: {', '.join(missing)} (locked, not used)")
    for n, o in opts.limits.items():
        if not model.existJointName(n):
            raise SpecError(where, f"limits.{n}", "no such joint in the URDF")
        notes.append(f"{n}: override {o}")
