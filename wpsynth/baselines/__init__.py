"""Baselines that wpsynth is compared with (``python -m wpsynth.compare``)."""

from .ik import (
    ApexQuintic,
    IKGains,
    IKResult,
    QuinticSegment,
    RootedKinematics,
    TaskReference,
    TipPhase,
    ik_acceleration,
    run_ik_baseline,
    shift_baseline,
    solve_posture,
    step_baseline,
    support_penalty,
    toe_off_angle,
)

__all__ = [
    "ApexQuintic",
    "IKGains",
    "IKResult",
    "QuinticSegment",
    "RootedKinematics",
    "TaskReference",
    "TipPhase",
    "ik_acceleration",
    "run_ik_baseline",
    "shift_baseline",
    "solve_posture",
    "step_baseline",
    "support_penalty",
    "toe_off_angle",
]
