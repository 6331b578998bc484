"""``wpsynth library init``: a ``library.toml`` for a new robot, scaled from TULip's.

Scaling (dynamic similarity at equal Froude number ``v^2 / (g l)``): with ``l`` the leg length
(hip height above the soles with straight legs, at the robot file's zero posture), every
length of TULip's library (step lengths, clearance, side steps) is multiplied by
``s = l / l_TULip`` and every duration by ``sqrt(s)`` (same gravity), so walking speeds scale
by ``sqrt(s)`` and the Froude number is TULip's. Lengths are rounded to 1 cm (clearance to
1 mm), durations to 10 ms. Exceptions: the track width is the robot file's nominal one; the
ZMP margin scales with the foot's width (TULip: 0.01 m in a 0.09 m foot), not its leg;
degrees, samples per phase, weights and turning angles are TULip's (the same shapes, sampled
as finely per phase). TULip's library is the calibration: all of it builds and verifies
(``problems/tulip/library.toml``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import SpecError
from ..model.robot import Biped, Side, load_robot

TULIP_LEG = 0.58  # [m] TULip's straight-leg hip height (problems/tulip/tulip.urdf)
TULIP_FOOT_WIDTH = 0.09  # [m]
TULIP_STEPS = (0.10, 0.15, 0.20, 0.25, 0.30)  # [m] static and moving step lengths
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
TULIP_SIDE_STEP = (0.10, 0.05)  # [m] side-step length, lateral move


def leg_length(b: Biped) -> float:
    """Hip height above the soles [m] with every leg joint at zero (the left sole on the floor)."""
    q = b.standing_base_on_soles(np.zeros(b.n_joints))
    import pinocchio as pin

    pin.forwardKinematics(b.model, b.data, q)
    return float(np.mean([b.data.oMi[b.leg_chains[s][1]].translation[2] for s in Side]))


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
    steps = [round(L * s_len, 2) for L in TULIP_STEPS]
    margin = round(TULIP_ZMP_MARGIN * b.foot.width / TULIP_FOOT_WIDTH, 3)
    lines = [
        f"# Primitive library of {b.name}, written by `wpsynth library init`",
        "# (wpsynth.library.scaling).",
        "# Scaled from TULip's problems/tulip/library.toml (which builds and verifies) at equal",
        f"# Froude number: leg length {leg_length(b):.4f} m against TULip's {TULIP_LEG} m, so",
        f"# lengths x {s_len:.3f} (rounded to 1 cm), durations x sqrt = {s_time:.3f} (10 ms);",
        "# track width from the robot file's nominal posture; ZMP margin x foot width",
        f"# {b.foot.width:.4f} / {TULIP_FOOT_WIDTH} m; degrees, samples, weights and yaws are",
        "# TULip's.",
        'robot = "robot.toml"',
        f"step_lengths = [{', '.join(map(repr, steps))}]   # [m]",
        f"track_width = {round(track, 4)!r}   # [m]",
        f"clearance = {round(TULIP_CLEARANCE * s_len, 3)!r}   # [m]",
        f"zmp_margin = {margin!r}   # [m]",
        "",
        *_phases("phases", TULIP_STATIC, s_time),
        "",
        "[weights]",
        "power = 1.0",
        "acceleration = 1e-4",
        "force = 1e-7",
        "",
        "# The moving family: per step length a cycle, a start, stops from both joins and",
        "# transitions to the neighbouring lengths (see problems/tulip/library.toml).",
        "[moving]",
        f"step_lengths = [{', '.join(map(repr, steps))}]   # [m]",
        *_phases("moving.phases", TULIP_MOVING, s_time),
        "",
        "[turning]",
        f"step_length = {round(TULIP_TURN_STEP * s_len, 2)!r}   # [m]",
        "yaws = [10.0, 20.0, 30.0]   # [deg]",
        f"side_step_length = {round(TULIP_SIDE_STEP[0] * s_len, 2)!r}   # [m]",
        f"side_steps = [{round(TULIP_SIDE_STEP[1] * s_len, 2)!r}]   # [m]",
        "",
        "[moving.turning]",
        f"step_length = {round(TULIP_TURN_STEP * s_len, 2)!r}   # [m] one of moving.step_lengths",
        "yaws = [12.0]   # [deg]",
    ]
    return "\n".join(lines) + "\n"
