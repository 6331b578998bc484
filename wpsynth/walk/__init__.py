"""Walks: the step-sequence planner over the flag graph and the concatenated, verified gait
(report §6.1.2).
"""

from .gait import Gait, build_gait, load_gait, read_gait, verify_gait
from .planner import Plan, plan_distance, plan_step_lengths

__all__ = [
    "Gait",
    "Plan",
    "build_gait",
    "load_gait",
    "plan_distance",
    "plan_step_lengths",
    "read_gait",
    "verify_gait",
]
