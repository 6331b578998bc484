"""``wpsynth library init``: a ``library.toml`` for a new robot, scaled from TULip's.

Scaling (dynamic similarity at equal Froude number ``v^2 / (g l)``): with ``l`` the leg length
(hip height above the soles with straight legs, at the robot file's zero posture), every
length of TULip's library (step lengths, clearance, side steps) is multiplied by
``s = l / l_TULip`` and every duration by ``sqrt(s)`` (same gravity), so walking speeds scale
by ``sqrt(s)`` and the Froude number is TULip's. Lengths are rounded to 1 cm (clearance to
1 mm), durations to 10 ms. Exceptions: the track width is the robot file's nominal one; the
ZMP margin scales with the foot's width (TULip: 0.01 m in a 0.09 m foot), not its leg;
degrees, samples per phase and weights are TULip's (the same shapes, sampled as finely per
phase). TULip's library is the calibration: all of it builds and verifies
(``problems/tulip/library.toml``).

Step lengths are then capped by what the legs can hold still (:func:`static_torque_share`):
every static primitive of a length starts or ends at rest in a posture with the whole weight
on one foot, the other one ``L / 2`` behind or ahead, so at rest the NLP's torques are the gravity
torques of those two postures, and a torque at its limit there makes the whole NLP infeasible.
A length is kept when, in both postures (solved as the build solves them, the other foot
unloaded), no joint needs more than :data:`TORQUE_SHARE` of its effort limit; the cap applies
to both families (a moving stop ends in the same posture). Chosen from the robots at hand:
TULip's and Talos' libraries build and verify with at most 0.31 and 0.59 of a limit there
(TULip's hip roll at 0.30 m, Talos' knee at 0.60 m); Romeo's 0.35 m static primitives were
all ``Infeasible_Problem_Detected`` with its hip yaws at 1.02 of their limit, while its 0.29 m
ones, at 0.90 of the knee's, solved. A length whose posture cannot be solved is dropped too.

The static ZMP shift's duration is then raised, where needed, to what the linear inverted
pendulum allows (:func:`shift_time_bound`): the shift moves the CoM at rest from above one
sole to above the other, across the track, while the ZMP stays within half the foot's width
(less the margin) of the loaded sole's centre. G1's 5 cm wide feet made TULip's scaled 1.74 s
too short: its static shifts took 1000 iterations or were infeasible (the side step's, across
0.297 m, from every start), and all of them solve at the bound, 2.08 s.

Turning angles are not scaled (angles are dimensionless) but capped by what the hip yaw joints
allow (:func:`turning_yaws`): Romeo's hip yaws turn +-0.26 rad at 0.32 rad/s, so TULip's 20 and
30 degree turns would need more than its joints can give.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SpecError
from ..model.robot import Biped, Side, load_robot

TULIP_LEG = 0.58  # [m] TULip's straight-leg hip height (problems/tulip/tulip.urdf)
TULIP_FOOT_WIDTH = 0.09  # [m]
TULIP_STEPS = (0.10, 0.15, 0.20, 0.25, 0.30)  # [m] static and moving step lengths
#: [m] TULip's backward lengths: the two shortest forward ones, walked back (the same postures)
TULIP_BACK_STEPS = (-0.15, -0.10)
TULIP_STATIC = {  # phase: (duration [s], degree, samples)
    "pre_swing": (0.3, 6, 8),
    "swing": (0.6, 7, 16),
    "post_swing": (0.3, 6, 8),
    "zmp_shift": (1.6, 9, 16),
    "stand_shift": (1.0, 8, 12),
}
TULIP_MOVING = {
    "pre_swing": (0.08, 5, 8),
    "swing": (0.5, 7, 14),
    "post_swing": (0.1, 5, 9),
    "shift": (0.06, 6, 9),
    "stand_shift": (0.8, 8, 12),
}
TULIP_CLEARANCE = 0.03  # [m]
TULIP_ZMP_MARGIN = 0.01  # [m]
TULIP_TURN_STEP = 0.20  # [m]
TULIP_STAIRS = (0.25, (0.04, 0.08), 0.30)  # [m] tread, risers, the flat gait a flight joins
TULIP_STAIRS_PHASES = {  # phase: (duration [s], degree, samples), problems/tulip/library.toml
    "pre_swing": (0.4, 7, 10),
    "swing": (0.8, 8, 18),
    "post_swing": (0.4, 6, 8),
    "zmp_shift": (1.6, 9, 16),
}
#: [m] the depth and heights of TULip's boxes stepped over, the flat gait the steps over join
TULIP_STEP_OVER = (0.06, (0.04,), 0.30)
#: [deg] TULip's slope angles, [m] its step lengths on them (problems/tulip/library.toml)
TULIP_SLOPES = ([-10.0, -5.0, 5.0, 10.0], (0.20,))
#: TULip's creases: the angles [deg], the step across, the floor's and the slopes' gaits [m]
TULIP_CREASES = ([-10.0, 10.0], 0.44, 0.30, 0.20)
TULIP_CREASES_PHASES = {  # problems/tulip/library.toml
    "pre_swing": (0.4, 8, 14),
    "swing": (0.8, 8, 24),
    "post_swing": (0.4, 6, 8),
    "zmp_shift": (1.6, 9, 16),
}
#: [m] TULip's room either side of the box between the soles (10 mm of the planner's
#: tolerance, 12 mm of gap, 8 mm for the feet's roll): its steps over are 2 x (sole length +
#: depth + 2 x this) = 0.56 m long
STEP_OVER_SIDE = 0.03
TULIP_STEP_OVER_PHASES = {  # problems/tulip/library.toml
    "pre_swing": (0.4, 8, 14),
    "swing": (0.8, 8, 18),
    "post_swing": (0.4, 6, 8),
}
TULIP_SIDE_STEP = (0.10, 0.05)  # [m] side-step length, lateral move


TORQUE_SHARE = 0.92  #: of a joint's effort limit, in the static postures of a step length


def static_torque_share(
    b: Biped, step_length: float, track_width: float, postures: Any = None
) -> tuple[float, str]:
    """The largest ``|tau_i| / effort_i`` of the gravity torques, and that joint's name, in the
    two static postures of a step of ``step_length`` [m] at ``track_width`` [m]: the left foot
    ``step_length / 2`` in front, as between the steps of a walk, and the whole weight on it or
    on the rear foot (solved and cached as the build does,
    :class:`~..synthesis.postures.PostureSolver`). The loaded sole carries the whole wrench
    that balances gravity (the other foot unloaded, the bound a static primitive meets at rest).
    ``(inf, reason)`` when a posture has no solution within the joint limits. ``postures``: a
    :class:`~..synthesis.postures.PostureSolver` of ``b`` to reuse (its NLPs are built once).
    """
    from ..errors import SynthesisFailed
    from ..model.robot_init_file import static_torque_shares
    from ..motion.flags import PostureFlag, Weight
    from ..motion.primitive import rooted_base_state
    from ..synthesis.postures import PostureSolver, stance_of

    solver = postures or PostureSolver(b)
    zero = np.zeros(b.n_joints)
    worst = (0.0, "")
    for weight in (Weight.FRONT, Weight.REAR):
        flag = PostureFlag(track_width, Side.LEFT, 0.5 * step_length, weight)
        stance = stance_of(flag.canonical())
        try:
            qj = solver.posture(flag).q_joints
        except SynthesisFailed:
            return math.inf, f"no {weight.value}-loaded posture within the joint limits"
        q, _, _ = rooted_base_state(b, stance, qj, zero, zero)
        share = static_torque_shares(b, q, stance)
        k = int(np.argmax(share))
        if share[k] > worst[0]:
            worst = (float(share[k]), b.joint_names[k])
    return worst


def capped_step_lengths(
    b: Biped, lengths: list[float], track_width: float
) -> tuple[list[float], list[str]]:
    """``lengths`` [m] without those beyond :data:`TORQUE_SHARE` (:func:`static_torque_share`),
    and one line per length saying its share and joint.
    """
    from ..synthesis.postures import PostureSolver

    postures = PostureSolver(b)
    kept, notes = [], []
    for L in lengths:
        share, joint = static_torque_share(b, L, track_width, postures)
        ok = share <= TORQUE_SHARE
        what = joint if math.isinf(share) else f"{share:.2f} of {joint}'s effort limit"
        notes.append(f"{L} m: {what}{'' if ok else ', dropped'}")
        if ok:
            kept.append(L)
    return kept, notes


#: Of the pendulum's fastest shift (:func:`shift_time_bound`), the shortest static ZMP shift
#: written: Romeo's and iCub's scaled shifts, which build, are 1.05 and 1.02 times it across
#: their widest tracks; G1's, at 0.84, were infeasible, and at 1.0 solve (61 iterations)
SHIFT_TIME_RATIO = 1.0


def shift_time_bound(b: Biped, distance: float, margin: float) -> float:
    """[s] The fastest rest-to-rest move of the CoM by ``distance`` [m] sideways that the linear
    inverted pendulum allows with the ZMP at most ``e = foot width / 2 - margin`` from the CoM
    (its largest acceleration ``g e / h`` at the nominal CoM height ``h``, bang-bang):
    ``2 sqrt(distance h / (g e))``. A static ZMP shift is such a move across the track, both
    ends at rest with the CoM above a sole's centre.
    """
    h = float(b.summary()["com"][2])
    reach = 0.5 * b.foot.width - margin
    if reach <= 0:
        return math.inf
    return 2.0 * math.sqrt(distance * h / (b.gravity * reach))


def leg_length(b: Biped) -> float:
    """Hip height above the soles [m] with every leg joint at zero (the left sole on the floor)."""
    q = b.standing_base_on_soles(np.zeros(b.n_joints))
    import pinocchio as pin

    pin.forwardKinematics(b.model, b.data, q)
    return float(np.mean([b.data.oMi[b.leg_chains[s][1]].translation[2] for s in Side]))


#: share of a hip yaw joint's position range (from the nominal posture) and velocity limit that a
#: turn may plan for: the rest is left to the other motions of the step
YAW_SHARE = 0.8
#: peak over mean speed of a rest-to-rest quintic (15/8): the swing's yaw profile
QUINTIC_PEAK = 1.875
TULIP_YAWS = (10.0, 20.0, 30.0)  # [deg] static turning steps
TULIP_MOVING_YAWS = (12.0,)  # [deg] turns while walking


def hip_yaw_columns(b: Biped) -> dict[Side, int]:
    """Per leg, the column of the joint nearest the base whose axis is vertical (within 25 deg)
    with the legs straight (every joint at zero, as URDFs are drawn): the hip yaw. Not at the
    nominal posture: G1's hip pitch comes before its yaw and is bent by 0.49 rad there, which
    tilts the yaw axis by 28 deg.
    """
    import pinocchio as pin

    q = b.standing_base_on_soles(np.zeros(b.n_joints))
    pin.computeJointJacobians(b.model, b.data, q)
    out = {}
    for side, chain in b.leg_chains.items():
        for jid in chain[1:]:
            iv = b.model.joints[jid].idx_v
            J = pin.getJointJacobian(b.model, b.data, jid, pin.LOCAL_WORLD_ALIGNED)
            axis = J[3:, iv]  # the joint's axis in the world (any URDF axis, aligned or not)
            if abs(axis[2]) > math.cos(math.radians(25)) * np.linalg.norm(axis):
                out[side] = b.joint_index(b.model.names[jid])
                break
    return out


def turning_yaws(b: Biped, yaws: tuple[float, ...], swing: float) -> list[float]:
    """The yaws [deg] of ``yaws`` that both hip yaw joints can turn within a swing of ``swing``
    seconds: each hip takes half the relative yaw of the feet, within :data:`YAW_SHARE` of its
    range from the nominal posture, and at a quintic's peak speed (:data:`QUINTIC_PEAK` times
    the mean) within that share of its velocity limit. If none of ``yaws`` fits, the largest
    whole number of degrees (at least 2) that does; none if not even 2 degrees fit (a robot
    without hip yaw: no turning primitives).
    """
    cols = hip_yaw_columns(b)
    if len(cols) < 2:
        return []
    lim = b.limits
    half = min(
        min(lim.upper[c] - b.nominal_joints[c], b.nominal_joints[c] - lim.lower[c])
        for c in cols.values()
    )
    speed = min(lim.velocity[c] for c in cols.values())
    max_half = YAW_SHARE * min(half, speed * swing / QUINTIC_PEAK)  # [rad] per hip
    max_yaw = math.degrees(2 * max_half)
    keep = [y for y in yaws if y <= max_yaw + 1e-9]
    if keep:
        return keep
    return [float(math.floor(max_yaw))] if max_yaw >= 2.0 else []


def _phases(table: str, phases: dict, t: float) -> list[str]:
    out = []
    for name, (dur, deg, n) in phases.items():
        out += [
            f"[{table}.{name}]",
            f"duration = {round(dur * t, 2)!r}",
            f"degree = {deg}",
            f"samples = {n}",
        ]
    return out


def library_text(folder: str | Path) -> str:
    """The ``library.toml`` of the robot folder ``folder`` (its ``robot.toml``)."""
    folder = Path(folder)
    robot = folder / "robot.toml"
    if not robot.is_file():
        raise SpecError(
            folder, "robot.toml", "no robot file in the folder (wpsynth robot init first)"
        )
    b = load_robot(robot)
    s_len = leg_length(b) / TULIP_LEG
    s_time = math.sqrt(s_len)
    track = float(b.summary()["track_width"])
    scaled = [round(L * s_len, 2) for L in TULIP_STEPS]
    steps, torque_notes = capped_step_lengths(b, scaled, track)
    if len(steps) < 2:
        raise SpecError(
            folder / "robot.toml", "nominal",
            f"the legs cannot hold still at rest with one foot {scaled[1] / 2} m ahead within "
            f"{TORQUE_SHARE} of their effort limits ({'; '.join(torque_notes[:2])}): straighten "
            "the nominal posture (robot init --hip-height-ratio nearer 1) or raise the limits",
        )  # fmt: skip
    # backwards: the scaled backward lengths whose forward twins were kept (they stand in the
    # same postures, so the torque cap is theirs)
    back = [L for L in (round(B * s_len, 2) for B in TULIP_BACK_STEPS) if -L in steps]
    turn_step = min(round(TULIP_TURN_STEP * s_len, 2), steps[-1])
    if turn_step not in steps:
        turn_step = max(L for L in steps if L <= turn_step)
    margin = round(TULIP_ZMP_MARGIN * b.foot.width / TULIP_FOOT_WIDTH, 3)
    static_yaws = turning_yaws(b, TULIP_YAWS, TULIP_STATIC["swing"][0] * s_time)
    moving_yaws = turning_yaws(b, TULIP_MOVING_YAWS, TULIP_MOVING["swing"][0] * s_time)
    side_step = round(TULIP_SIDE_STEP[1] * s_len, 2)
    static, shift_note = dict(TULIP_STATIC), []
    bound = SHIFT_TIME_RATIO * shift_time_bound(b, track + side_step, margin)
    scaled_shift = round(TULIP_STATIC["zmp_shift"][0] * s_time, 2)
    if bound > scaled_shift:
        shift = math.ceil(bound * 100.0 - 1e-9) / 100.0
        static["zmp_shift"] = (shift / s_time, *TULIP_STATIC["zmp_shift"][1:])
        shift_note = [
            f"# The static ZMP shift takes {shift} s, not the scaled {scaled_shift} s: the linear",
            "# inverted pendulum's fastest rest-to-rest move across the widest track,",
            f"# {track + side_step:.3f} m, with the ZMP within {0.5 * b.foot.width - margin:.4f} m"
            f" of the CoM (wpsynth.library.scaling.shift_time_bound).",
        ]
    lines = [
        f"# Primitive library of {b.name}, written by `wpsynth library init`",
        "# (wpsynth.library.scaling).",
        "# Scaled from TULip's problems/tulip/library.toml (which builds and verifies) at equal",
        f"# Froude number: leg length {leg_length(b):.4f} m against TULip's {TULIP_LEG} m, so",
        f"# lengths x {s_len:.3f} (rounded to 1 cm), durations x sqrt = {s_time:.3f} (10 ms);",
        "# track width from the robot file's nominal posture; ZMP margin x foot width",
        f"# {b.foot.width:.4f} / {TULIP_FOOT_WIDTH} m; degrees, samples and weights are TULip's;",
        "# TULip's yaws kept where the hip yaw joints' range and speed allow them",
        f"# (wpsynth.library.scaling.turning_yaws: static {static_yaws}, moving {moving_yaws}).",
        f"# Step lengths {scaled} m scaled; kept where the static postures need at most",
        f"# {TORQUE_SHARE} of an effort limit (wpsynth.library.scaling.static_torque_share):",
        *[f"#   {n}" for n in torque_notes],
        *shift_note,
        f"# Backwards: {back} m, the shortest lengths walked back (they share the postures).",
        'robot = "robot.toml"',
        f"step_lengths = [{', '.join(map(repr, back + steps))}]   # [m] (< 0: backwards)",
        f"track_width = {round(track, 4)!r}   # [m]",
        f"clearance = {round(TULIP_CLEARANCE * s_len, 3)!r}   # [m]",
        f"zmp_margin = {margin!r}   # [m]",
        "",
        *_phases("phases", static, s_time),
        "",
        "[weights]",
        "power = 1.0",
        "acceleration = 1e-4",
        "force = 1e-7",
        "",
        "# The moving family: per step length a cycle, a start, stops from both joins and",
        "# transitions to the neighbouring lengths (see problems/tulip/library.toml).",
        "[moving]",
        f"step_lengths = [{', '.join(map(repr, back + steps))}]   # [m] (< 0: backwards)",
        *_phases("moving.phases", TULIP_MOVING, s_time),
        "",
        "[turning]",
        f"step_length = {turn_step!r}   # [m]",
        f"yaws = {static_yaws!r}   # [deg]",
        f"side_step_length = {round(TULIP_SIDE_STEP[0] * s_len, 2)!r}   # [m]",
        f"side_steps = [{side_step!r}]   # [m]",
        "",
        "[moving.turning]",
        f"step_length = {turn_step!r}   # [m] one of moving.step_lengths",
        f"yaws = {moving_yaws!r}   # [deg]",
        "",
        *_stairs_block(s_len, s_time, steps),
        "",
        *_step_over_block(b.foot.length, s_len, s_time, steps),
        "",
        *_slopes_block(s_len, steps),
        "",
        *_creases_block(s_len, s_time, steps),
    ]
    return "\n".join(lines) + "\n"


def _creases_block(s_len: float, s_time: float, steps: list[float]) -> list[str]:
    """TULip's ``[creases]`` scaled, commented out like the stairs: its angles, the step
    across a crease by the leg length, the floor's and the slopes' gaits the nearest of
    ``steps``.
    """
    angles, across, flat, slope = TULIP_CREASES
    body = [
        "[creases]",
        f"angles = {angles!r}   # [deg]",
        f"step_length = {round(across * s_len, 2)!r}   # [m] across a crease",
        f"flat_step_length = {min(steps, key=lambda L: abs(L - round(flat * s_len, 2)))!r}",
        f"slope_step_length = {min(steps, key=lambda L: abs(L - round(slope * s_len, 2)))!r}",
        *_phases("creases.phases", TULIP_CREASES_PHASES, s_time),
    ]
    return [
        "# Between the floor and a slope (static family; see problems/tulip/library.toml):",
        "# TULip's scaled, opt-in with the slopes (uncomment both to build them).",
        *[f"# {ln}" if ln else "#" for ln in body],
    ]


def _slopes_block(s_len: float, steps: list[float]) -> list[str]:
    """TULip's ``[slopes]``, commented out like the stairs: the same angles (a Froude scaling
    keeps angles), the step length by the leg length (the nearest of ``steps``).
    """
    angles, lengths = TULIP_SLOPES
    scaled = sorted({min(steps, key=lambda L, x=x: abs(L - round(x * s_len, 2))) for x in lengths})
    body = [
        "[slopes]",
        f"angles = {angles!r}   # [deg] (> 0: up)",
        f"step_lengths = {scaled!r}   # [m] on the slopes",
    ]
    return [
        "# Slopes up and down (static family; see problems/tulip/library.toml): TULip's angles,",
        "# opt-in for a new robot (uncomment to build them).",
        *[f"# {ln}" if ln else "#" for ln in body],
    ]


def _stairs_block(s_len: float, s_time: float, steps: list[float]) -> list[str]:
    """TULip's ``[stairs]`` scaled, commented out: opt-in for a new robot (Talos' steps up do
    not verify yet, problems/talos/terrain/stairs.toml), uncommented it builds like TULip's.
    """
    tread, risers, flat = TULIP_STAIRS
    flat = min(steps, key=lambda L: abs(L - round(flat * s_len, 2)))
    body = [
        "[stairs]",
        f"tread = {round(tread * s_len, 2)!r}   # [m]",
        f"risers = {[round(h * s_len, 2) for h in risers]!r}   # [m], up and down",
        f"flat_step_length = {flat!r}   # [m] one of step_lengths",
        *_phases("stairs.phases", TULIP_STAIRS_PHASES, s_time),
    ]
    return [
        "# Stairs (static family; see problems/tulip/library.toml): TULip's scaled, opt-in for",
        "# a new robot (uncomment to build them; the guide's Stairs section says what they need).",
        *[f"# {ln}" if ln else "#" for ln in body],
    ]


def _step_over_block(sole: float, s_len: float, s_time: float, steps: list[float]) -> list[str]:
    """TULip's ``[step_over]`` scaled, commented out like the stairs: the box's depth and
    height by the leg length, the step from the robot's sole length ``sole`` [m] so that the
    box has TULip's room either side (:data:`STEP_OVER_SIDE`, scaled).
    """
    depth, heights, flat = TULIP_STEP_OVER
    depth = round(depth * s_len, 2)
    flat = min(steps, key=lambda L: abs(L - round(flat * s_len, 2)))
    step = round(2.0 * (sole + depth + 2.0 * STEP_OVER_SIDE * s_len), 2)
    body = [
        "[step_over]",
        f"step_over_depth = {depth!r}   # [m] of the boxes along the walk",
        f"heights = {[round(h * s_len, 2) for h in heights]!r}   # [m]",
        f"step_length = {step!r}   # [m] the steps over",
        f"flat_step_length = {flat!r}   # [m] one of step_lengths",
        *_phases("step_over.phases", TULIP_STEP_OVER_PHASES, s_time),
    ]
    return [
        "# Stepping over a box across the path (static family; see problems/tulip/library.toml):",
        "# TULip's scaled, opt-in (the guide's section on stepping over says what it needs).",
        *[f"# {ln}" if ln else "#" for ln in body],
    ]
