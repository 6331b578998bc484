"""``wpsynth robot init``, second half: the nominal posture (inverse kinematics), the whole run
(:func:`init_robot`) and the commented robot file it writes (:func:`robot_file_text`). The
guesses themselves are documented in :mod:`.robot_init`.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.optimize import least_squares

from ..errors import SpecError
from .robot import ERD_PREFIX, Biped, RobotSpec, Side, example_robot_data_dir, prepare_urdf
from .robot_file import resolve_urdf, snap_urdf_angles
from .robot_init import (
    HIP_HEIGHT_RATIO,
    MIRROR_TOL,
    SNAP_TOL,
    InitOptions,
    RobotInit,
    check_limits,
    choose_soles,
    find_legs,
    find_srdf,
    foot_rectangle,
    full_model,
    locked_joints,
    mirror_error,
    mirror_sign,
    origin_mirror_error,
    pair_joints,
    reference_posture,
    reflection,
    swapped_names,
    world_axes,
)

KNEE_START = 0.4  # [rad] the knees' bend the IK starts from (without an SRDF posture)
# The crouch: hips raised until holding the weight on one leg statically takes at most this
# share of the knee's effort limit. Measured: TULip 0.18 at 0.953, iCub 0.36 at 0.953 and
# Talos 0.41 at its SRDF's 0.921 solve and verify; Romeo needs 0.77 at its SRDF's 0.946,
# where its 0.18 m static step was Infeasible_Problem_Detected, and 0.27 at 0.975, where the
# same step solved (127 iterations) and verified.
KNEE_SHARE = 0.42
MAX_HIP_RATIO = 0.985


def _biped(spec: RobotSpec) -> Biped:
    text = prepare_urdf(spec)
    try:
        full = pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
    except Exception as exc:  # pragma: no cover - read once already
        raise SpecError(spec.urdf_path, "urdf", f"pinocchio cannot read it: {exc}") from exc
    return Biped(spec, text, full)


def _hip_height(b: Biped, qj: np.ndarray) -> float:
    """Mean height of the two hips (first leg joints) with the left sole on the floor."""
    q = b.standing_base_on_soles(qj)
    pin.forwardKinematics(b.model, b.data, q)
    return float(np.mean([b.data.oMi[b.leg_chains[s][1]].translation[2] for s in Side]))


def knees(b: Biped) -> dict[Side, int]:
    """Per leg, the model joint id of the knee: the leg joint whose origin is farthest from
    both the leg's first and its last joint (the larger of the two distances' minimum).
    """
    pin.forwardKinematics(b.model, b.data, b.configuration(np.zeros(b.n_joints)))
    out = {}
    for s in Side:
        chain = b.leg_chains[s][1:]
        hip, ankle = (b.data.oMi[chain[k]].translation for k in (0, -1))
        p = [b.data.oMi[j].translation for j in chain]
        dist = [min(np.linalg.norm(x - hip), np.linalg.norm(x - ankle)) for x in p]
        out[s] = chain[int(np.argmax(dist))]
    return out


def knee_start(b: Biped) -> np.ndarray:
    """Leg joints the IK starts from: zero, with each leg's knee (:func:`knees`) bent by
    :data:`KNEE_START` in the direction that moves the ankle backwards, within its limits.
    """
    qj = np.zeros(b.n_joints)
    pin.forwardKinematics(b.model, b.data, b.configuration(qj))
    pin.computeJointJacobians(b.model, b.data, b.configuration(qj))
    forward = b.standing_base_on_soles(qj)  # base rotation that makes the soles level
    R0 = pin.Quaternion(forward[3:7]).matrix()
    fwd = R0.T @ np.array([1.0, 0.0, 0.0])  # world x, seen from the base
    for s, knee in knees(b).items():
        ankle = b.data.oMi[b.leg_chains[s][-1]].translation
        J = pin.getJointJacobian(b.model, b.data, knee, pin.ReferenceFrame.WORLD)
        axis = J[3:, b.model.joints[knee].idx_v]
        sign = -1.0 if np.cross(axis, ankle - b.data.oMi[knee].translation) @ fwd > 0 else 1.0
        c = b.joint_index(b.model.names[knee])
        qj[c] = np.clip(sign * KNEE_START, b.limits.lower[c], b.limits.upper[c])
    return qj


@dataclass
class Stance:
    """A solved standing posture: base position, base rpy (from the zero posture's), joints."""

    x: np.ndarray
    miss: float  # largest residual of the soles, CoM and hips [m, rad]
    at_limit: list[str]
    evaluations: tuple[int, int]


def solve_stance(
    b: Biped, track: float, h: float | None, com_xy: np.ndarray, start: np.ndarray
) -> tuple[Stance, Callable[[np.ndarray], np.ndarray]]:
    """Both soles level on the floor at ``y = +-track/2`` (x = 0), the CoM above ``com_xy``,
    the mean hip height ``h`` (free if None); base yaw and pitch as at zero and the posture its
    own mirror
    image as far as the robot allows (weighted 1e-3, then the hard part polished alone).
    Bounded least squares within the joint limits from ``start``; returns the stance and the
    map from its vector to a pinocchio configuration.
    """
    q_zero = b.standing_base_on_soles(np.zeros(b.n_joints))
    R0 = pin.Quaternion(q_zero[3:7]).matrix()
    targets = {
        s: pin.SE3(np.eye(3), np.array([0.0, s.lateral_sign * track / 2, 0.0])) for s in Side
    }
    m, d = b.model, b.model.createData()
    legs = [c for cols in b.leg_joint_columns.values() for c in cols]

    def config(x: np.ndarray) -> np.ndarray:
        quat = pin.Quaternion(R0 @ pin.rpy.rpyToMatrix(*x[3:6])).coeffs()
        return b.configuration(x[6:], x[:3], quat)

    def hard(x: np.ndarray) -> np.ndarray:
        q = config(x)
        pin.framesForwardKinematics(m, d, q)
        com = pin.centerOfMass(m, d, q, False)
        r = [pin.log6(targets[s].actInv(d.oMf[b.sole_frame_ids[s]])).vector for s in Side]
        hips = np.mean([d.oMi[b.leg_chains[s][1]].translation[2] for s in Side])
        return np.concatenate(r + [com[:2] - com_xy] + ([[hips - h]] if h is not None else []))

    def hard_jac(x: np.ndarray) -> np.ndarray:
        """D hard / d x: pinocchio's Jacobians (in v) times d v / d x."""
        q = config(x)
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        rows = []
        for s in Side:
            M = targets[s].actInv(d.oMf[b.sole_frame_ids[s]])
            J = pin.getFrameJacobian(m, d, b.sole_frame_ids[s], pin.ReferenceFrame.LOCAL)
            rows.append(pin.Jlog6(M) @ J)
        rows.append(pin.jacobianCenterOfMass(m, d, q, False)[:2])
        if h is not None:
            hip = [
                pin.getJointJacobian(
                    m, d, b.leg_chains[s][1], pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
                )[2]
                for s in Side
            ]
            rows.append(np.mean(hip, axis=0)[None, :])
        R = pin.Quaternion(q[3:7]).matrix()
        dvdx = np.eye(m.nv)
        dvdx[:3, :3] = R.T
        dvdx[3:6, 3:6] = pin.rpy.computeRpyJacobian(x[3:6], pin.ReferenceFrame.LOCAL)
        return np.vstack(rows) @ dvdx

    mirror_rows = (
        np.eye(b.n_joints) - np.eye(b.n_joints)[b.mirror_permutation] * b.mirror_signs[:, None]
    )[legs]

    def resid(x: np.ndarray) -> np.ndarray:
        soft = np.concatenate([x[4:6], (x[6:] - b.mirror_joints(x[6:]))[legs]])
        return np.concatenate([hard(x), 1e-3 * soft])

    def resid_jac(x: np.ndarray) -> np.ndarray:
        soft = np.zeros((2 + len(legs), len(x)))
        soft[0, 4] = soft[1, 5] = 1.0
        soft[2:, 6:] = mirror_rows
        return np.vstack([hard_jac(x), 1e-3 * soft])

    lo = np.r_[np.full(6, -np.inf), b.limits.lower]
    hi = np.r_[np.full(6, np.inf), b.limits.upper]
    x0 = np.r_[q_zero[:3], np.zeros(3), np.clip(start, b.limits.lower, b.limits.upper)]
    x0[2] -= _hip_height(b, np.zeros(b.n_joints)) - (h if h is not None else _hip_height(b, start))
    tol = dict(xtol=1e-15, ftol=1e-15, gtol=1e-15)
    sol = least_squares(resid, x0, jac=resid_jac, bounds=(lo, hi), max_nfev=300, **tol)
    first = sol.nfev
    # polish the hard part alone (the soft terms pull it off by ~1e-6 on an asymmetric robot):
    # Gauss-Newton with least-norm steps, clipped to the limits
    x, polish = np.clip(sol.x, lo, hi), 0
    while polish < 50 and np.abs(hard(x)).max() >= 1e-14:
        x = np.clip(x + np.linalg.lstsq(hard_jac(x), -hard(x), rcond=None)[0], lo, hi)
        polish += 1
    sol.x, sol.nfev = x, polish
    at = [
        b.joint_names[k]
        for k in range(b.n_joints)
        if min(sol.x[6 + k] - b.limits.lower[k], b.limits.upper[k] - sol.x[6 + k]) < 1e-6
    ]
    return Stance(sol.x, float(np.abs(hard(sol.x)).max()), at, (first, sol.nfev)), config


def static_torque_shares(b: Biped, q: np.ndarray, side: Side) -> np.ndarray:
    """|joint torque| / effort limit of every joint holding configuration ``q`` at rest on the
    sole of ``side`` alone: ``g(q) = S^T tau + J^T f``, the sole wrench ``f`` from the base rows.
    """
    m, d = b.model, b.model.createData()
    g = pin.computeGeneralizedGravity(m, d, q)
    pin.computeJointJacobians(m, d, q)
    pin.updateFramePlacements(m, d)
    J = pin.getFrameJacobian(m, d, b.sole_frame_ids[side], pin.ReferenceFrame.LOCAL)
    f = np.linalg.solve(J[:, :6].T, g[:6])
    return np.abs(g[6:] - J[:, 6:].T @ f) / b.limits.effort


def nominal_posture(
    b: Biped,
    track: float,
    ratio: float,
    start: np.ndarray,
    where: str,
    notes: list[str],
    raise_hips: bool = True,
) -> np.ndarray:
    """Leg joints of the nominal posture (see :mod:`.robot_init`): :func:`solve_stance` with the
    CoM above the centre of the double-support rectangle (``x = (toe - heel) / 2``, not the
    sole origins, which may lie near the heel: iCub's are 9.4 mm from it) and the hips at
    ``ratio`` of their straight-leg height. Unless ``raise_hips`` is false (a ratio given by
    --hip-height-ratio), the hips are then raised by 0.005 of that height at a time (to
    :data:`MAX_HIP_RATIO`) while the same hip height with the CoM above the left rectangle's
    centre, right foot unloaded, needs more than :data:`KNEE_SHARE` of the knee's effort
    limit statically. A :class:`SpecError` if the soles, CoM or hips miss by more than
    1e-8.
    """
    h0 = _hip_height(b, np.zeros(b.n_joints))
    cx = 0.5 * (b.foot.toe - b.foot.heel)  # the rectangles' centre ahead of the sole origins
    cy = track / 2 + 0.5 * (b.foot.outer - b.foot.inner)  # the left one's, from the midpoint
    knee = b.joint_index(b.model.names[knees(b)[Side.LEFT]])
    while True:
        st, config = solve_stance(b, track, ratio * h0, np.array([cx, 0.0]), start)
        if st.miss > 1e-8:
            raise SpecError(
                where,
                "nominal",
                f"the nominal posture cannot be reached within the limits: soles level at "
                f"track {track:.3f} m, CoM above their rectangles' centre, hips at {ratio:.3f} "
                f"of their straight height miss by {st.miss:.2e} (at a limit: "
                f"{', '.join(st.at_limit) or 'none'}; try --hip-height-ratio or --track-width)",
            )
        one, _ = solve_stance(b, track, ratio * h0, np.array([cx, cy]), st.x[6:])
        shares = static_torque_shares(b, config(one.x), Side.LEFT)
        done = shares[knee] <= KNEE_SHARE or ratio >= MAX_HIP_RATIO or one.miss > 1e-8
        if done or not raise_hips:
            break
        notes.append(
            f"hips at {ratio:.3f}: on one leg {b.joint_names[knee]} needs {shares[knee]:.2f} "
            f"of its effort limit (> {KNEE_SHARE}), hips raised"
        )
        ratio, start = round(ratio + 0.005, 3), st.x[6:]
    asym = float(np.abs(st.x[6:] - b.mirror_joints(st.x[6:])).max())
    notes.append(
        f"IK: soles level at track {track:.4f} m, CoM above the support rectangle's centre "
        f"({cx:+.4f} m ahead of the soles), hips {ratio * h0:.4f} m ({ratio:.3f} of straight), "
        f"residual {st.miss:.1e}; base pitch {st.x[4]:+.2e} yaw {st.x[5]:+.2e} rad; mirror "
        f"asymmetry {asym:.1e} rad ({st.evaluations[0]} + {st.evaluations[1]} evaluations)"
        + (f"; at a limit: {', '.join(st.at_limit)}" if st.at_limit else "")
    )
    k = int(np.argmax(shares))
    where_com = (
        "above the left rectangle's centre"
        if one.miss <= 1e-8
        else f"as near the left rectangle's centre as the limits allow (misses by {one.miss:.1e})"
    )
    notes.append(
        f"at this hip height, CoM {where_com}: on the left leg alone, statically, "
        f"{b.joint_names[knee]} needs {shares[knee]:.2f} of its effort limit, the most loaded "
        f"{b.joint_names[k]} {shares[k]:.2f}"
    )
    return st.x[6:]


def _urdf_field(source: str, urdf: Path, out: Path) -> str:
    if source.startswith(ERD_PREFIX):
        return source
    return Path(os.path.relpath(urdf.resolve(), out.resolve().parent)).as_posix()


def _geometry(model: pin.Model, urdf: Path, kind) -> pin.GeometryModel | None:
    dirs = [str(urdf.parent), str(urdf.parent.parent)]
    try:
        dirs.append(str(example_robot_data_dir().parent.parent))
    except FileNotFoundError:  # pragma: no cover - a dependency
        pass
    try:
        return pin.buildGeomFromUrdf(model, str(urdf), kind, package_dirs=dirs)
    except Exception:  # a missing mesh: try the other kind
        return None


def _foot_geometry(
    model: pin.Model, urdf: Path, ankles: list[int]
) -> tuple[pin.GeometryModel, str]:
    """The collision geometry if it has objects on both ankle joints, else the visual one."""
    for kind, what in ((pin.COLLISION, "collision"), (pin.VISUAL, "visual")):
        g = _geometry(model, urdf, kind)
        if g is not None and all(
            any(o.parentJoint == j for o in g.geometryObjects) for j in ankles
        ):
            return g, what
    raise SpecError(
        urdf, "foot", "no collision or visual geometry on the ankle joints (or a mesh is missing)"
    )


def _locked_symmetry(model, legs, locked: dict[str, float], refl) -> list[str]:
    """Locked joints whose values are not the mirror image of their partner's (a centre
    joint is its own partner): they make the upper body asymmetric.
    """
    axes = world_axes(model, list(locked))
    out = []
    for n, v in locked.items():
        partner = next((p for p in swapped_names(n) if p in locked), n)
        d = mirror_sign(refl, axes[n], axes[partner])
        if abs(abs(d) - 1.0) < 1e-6 and abs(locked[partner] - np.sign(d) * v) > 1e-9:
            out.append(
                f"{n} = {v:g} (mirror of {partner} = {locked[partner]:g} is "
                f"{np.sign(d) * locked[partner]:g})"
            )
    return out


def _snapped_model(
    urdf: Path, model: pin.Model, legs, opts: InitOptions, notes: list[str]
) -> tuple[pin.Model, float]:
    """The model the guesses are made on, and the robot file's ``snap_angles`` (the robot
    file's docstring): given by ``--snap-angles``, else :data:`SNAP_TOL` where the legs' joint
    origins are not mirror images as written and are once the URDF's rounded angles are
    snapped, else none.
    """

    def snapped(tol: float) -> tuple[pin.Model, int]:
        root = ET.parse(urdf).getroot()
        n = snap_urdf_angles(root, tol)
        text = ET.tostring(root, encoding="unicode")
        return pin.buildModelFromXML(text, pin.JointModelFreeFlyer()), n

    if opts.snap_angles is not None:
        return (snapped(opts.snap_angles)[0] if opts.snap_angles else model), opts.snap_angles
    refl = reflection(model, legs)
    mirror = pair_joints(model, legs, refl, str(urdf), opts, [])
    err = origin_mirror_error(model, legs, mirror, refl)
    if err <= MIRROR_TOL:
        return model, 0.0
    model2, n = snapped(SNAP_TOL)
    err2 = origin_mirror_error(model2, legs, mirror, reflection(model2, legs))
    if err2 > MIRROR_TOL:
        notes.append(
            f"the legs' joint origins mirror to {err:.1e} m, and to {err2:.1e} m with the "
            f"URDF's angles snapped to multiples of pi/2: not snapped"
        )
        return model, 0.0
    notes.append(
        f"the legs' joint origins mirror to {err:.1e} m as written; {n} joint angles and axis "
        f"components lie within {SNAP_TOL:g} rad of a multiple of pi/2 (pi/2 and pi rounded), "
        f"and snapped they mirror to {err2:.1e} m: snap_angles = {SNAP_TOL:g}, and every "
        f"guess below is made on the snapped model"
    )
    return model2, SNAP_TOL


def _massive_without_inertia(urdf: Path) -> list[tuple[str, float]]:
    """The URDF's links with mass and an inertia tensor of zeros: (name, mass)."""
    out = []
    for link in ET.parse(urdf).getroot().iter("link"):
        el = link.find("inertial")
        if el is None or el.find("mass") is None or el.find("inertia") is None:
            continue
        m = float(el.find("mass").get("value", 0.0))
        tensor = [float(el.find("inertia").get(k, 0.0)) for k in
                  ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")]  # fmt: skip
        if m > 0.0 and not any(tensor):
            out.append((str(link.get("name")), m))
    return out


def init_robot(source: str, out: str | Path, opts: InitOptions | None = None) -> RobotInit:
    """Work out a robot file for the URDF ``source`` (to be written at ``out``): see
    :mod:`.robot_init`. Raises one :class:`SpecError` per refusal.
    """
    opts = opts or InitOptions()
    out = Path(out)
    urdf = resolve_urdf(source, source)  # a relative path: from the working directory
    where = str(urdf)
    model = full_model(urdf)
    srdf = find_srdf(urdf) if opts.srdf is None else (Path(opts.srdf) if opts.srdf else None)
    q_ref, ref_why = reference_posture(model, srdf)
    legs = find_legs(model, where, opts)
    snap_notes: list[str] = []
    model, snap = _snapped_model(urdf, model, legs, opts, snap_notes)
    notes: dict[str, list[str]] = {
        "legs": [],
        "soles": [],
        "foot": [],
        "mirror": [],
        "locked": [],
        "limits": [],
        "nominal": [],
    }
    for s, leg in legs.items():
        notes["legs"].append(
            f"{s.value}: {' -> '.join(leg.joints)} (foot {leg.foot_link}; side {leg.why_side})"
        )
    geom, what = _foot_geometry(model, urdf, [leg.ankle_id for leg in legs.values()])
    notes["soles"].append(f"foot geometry: the URDF's {what} geometry")
    soles, faces = choose_soles(model, geom, legs, where, opts, notes["soles"])
    foot = foot_rectangle(faces, opts.inset, where, notes["foot"])
    refl = reflection(model, legs)
    mirror = pair_joints(model, legs, refl, where, opts, notes["mirror"])
    notes["mirror"] += snap_notes
    locked = locked_joints(model, legs, q_ref, where, opts)
    notes["locked"].append(
        f"{len(locked)} joints outside the legs, at {ref_why}"
        + (f"; given by --lock: {', '.join(opts.lock)}" if opts.lock else "")
        + (
            "; right and centre joints at the mirror image of the left (--mirror-locked)"
            if opts.mirror_locked
            else ""
        )
    )
    for line in _locked_symmetry(model, legs, locked, refl):
        notes["locked"].append(f"asymmetric: {line}")
    check_limits(model, legs, where, opts, notes["limits"])
    spec = RobotSpec(
        path=out,
        name=opts.name or out.resolve().parent.name,
        urdf_path=urdf,
        friction=opts.friction,
        soles=soles,
        foot=foot,
        locked=locked,
        mirror=mirror,
        nominal={},
        limits=dict(opts.limits),
        snap_angles=snap,
    )
    lim = {
        n: (
            model.lowerPositionLimit[model.joints[model.getJointId(n)].idx_q],
            model.upperPositionLimit[model.joints[model.getJointId(n)].idx_q],
        )
        for n in mirror
    }
    for n, o in opts.limits.items():
        if n in lim and o.position is not None:
            lim[n] = o.position
    zero = {n: float(np.clip(0.0, *lim[n])) for n in mirror}  # the loader wants one in the limits
    b = _biped(replace(spec, nominal=zero))
    err = mirror_error(b, refl)
    notes["mirror"].append(
        f"checked: mirrored random leg configurations reflect joint origins and soles to "
        f"{err:.1e} m ({'symmetric' if err <= MIRROR_TOL else 'ASYMMETRIC kinematics'})"
    )
    pin.framesForwardKinematics(b.model, b.data, b.configuration(np.zeros(b.n_joints)))
    ys = [b.data.oMf[b.sole_frame_ids[s]].translation for s in Side]
    track = opts.track_width or float(np.linalg.norm((ys[0] - ys[1])[:2]))
    has_ref = srdf is not None and not ref_why.startswith("zero")
    start = knee_start(b)
    ratio = HIP_HEIGHT_RATIO
    if has_ref:
        ref_legs = np.array([q_ref[model.joints[model.getJointId(n)].idx_q] for n in b.joint_names])
        ref_ratio = _hip_height(b, ref_legs) / _hip_height(b, np.zeros(b.n_joints))
        if ref_ratio < ratio:
            start, ratio = ref_legs, ref_ratio
        notes["nominal"].append(
            f"{ref_why} has the hips at {ref_ratio:.3f} of their straight height"
        )
    if opts.hip_height_ratio is not None:
        ratio = opts.hip_height_ratio
    nominal = nominal_posture(
        b, track, ratio, start, where, notes["nominal"], opts.hip_height_ratio is None
    )
    spec = replace(
        spec, nominal={n: float(round(v, 9)) for n, v in zip(b.joint_names, nominal, strict=True)}
    )
    b = _biped(spec)
    notes["mirror"].append(
        f"inverse dynamics of mirrored states differ by {b.mirror_dynamics_error:.2e} N m"
    )
    zero = _massive_without_inertia(urdf)
    if zero:
        notes["mirror"].append(
            f"links with mass and a zero inertia tensor in the URDF: "
            f"{', '.join(f'{n} ({m:.3f} kg)' for n, m in zero)} (pinocchio takes them as "
            f"written; the MuJoCo replay floors a body's principal moments at 1e-8 kg m^2)"
        )
    return RobotInit(source, urdf, spec, legs, faces, notes, biped=b, track=track)


def _fmt(x: float) -> str:
    return repr(float(round(x, 9)) + 0.0)


def _section(lines: list[str], notes: list[str], prefix: str = "") -> None:
    """The notes as comment lines wrapped at 96 characters."""
    import textwrap

    for n in notes:
        lines += [f"# {w}" for w in textwrap.wrap(prefix + n, 94, subsequent_indent="    ")]


def robot_file_text(res: RobotInit, out: str | Path, command: str = "") -> str:
    """The commented robot file of ``res`` (the format of :mod:`.robot`), to be written at
    ``out``: every section says what was chosen and why (the lines of ``res.notes``).
    """
    spec, notes = res.spec, res.notes
    L: list[str] = [
        f"# Robot file of {spec.name}, written by `wpsynth robot init` from",
        f"# {res.source}.",
        "# Every value below is a guess the tool printed with its reason; edit it, or rerun",
        "# with the flags (wpsynth robot init --help). Check: wpsynth robot <this file>.",
    ]
    _section(L, [command] if command else [], "Command: ")
    _section(L, notes["legs"], "legs: ")
    L += [
        f'name = "{spec.name}"',
        f'urdf = "{_urdf_field(res.source, res.urdf_path, Path(out))}"',
        f"friction = {spec.friction!r}",
    ]
    if spec.snap_angles:
        L.append(f"snap_angles = {spec.snap_angles!r}  # the mirror notes below say why")
    L += [
        "",
    ]
    _section(L, notes["soles"])
    for s in Side:
        sole = spec.soles[s]
        L.append(f"[soles.{s.value}]")
        if sole.parent is None:
            L.append(f'frame = "{sole.frame}"')
        else:
            L += [
                f'frame = "{sole.frame}"',
                f'parent = "{sole.parent}"',
                f"xyz = [{', '.join(map(_fmt, sole.xyz))}]",
                f"rpy = [{', '.join(map(_fmt, sole.rpy))}]",
            ]
        L.append("")
    _section(L, notes["foot"])
    f = spec.foot
    L += [
        "[foot]",
        f"toe = {f.toe!r}",
        f"heel = {f.heel!r}",
        f"inner = {f.inner!r}",
        f"outer = {f.outer!r}",
        "",
    ]
    _section(L, notes["locked"])
    L.append("[locked]")
    L += [f"{n} = {_fmt(v)}" for n, v in spec.locked.items()]
    L.append("")
    _section(L, notes["mirror"])
    L.append("[mirror]")
    L += [f'{n} = ["{o}", {sg}]' for n, (o, sg) in spec.mirror.items()]
    L.append("")
    _section(L, notes["nominal"])
    L.append("[nominal]")
    L += [f"{n} = {_fmt(v)}" for n, v in spec.nominal.items()]
    if spec.limits:
        L.append("")
        _section(L, notes["limits"])
        for n, o in spec.limits.items():
            L.append(f"[limits.{n}]")
            if o.position is not None:
                L.append(f"position = [{_fmt(o.position[0])}, {_fmt(o.position[1])}]")
            for k in ("velocity", "effort"):
                if getattr(o, k) is not None:
                    L.append(f"{k} = {_fmt(getattr(o, k))}")
    elif notes["limits"]:
        L.append("")
        _section(L, notes["limits"], "limits: ")
    return "\n".join(L) + "\n"
