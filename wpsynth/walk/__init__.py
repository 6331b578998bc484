"""Walks: the step-sequence planner over the flag graph and the concatenated, verified gait
(report §6.1.2).
"""

from .gait import Gait, build_gait, verify_gait
from .gait_file import load_gait, read_gait
from .goal import plan_goal
from .obstacles import Disc, Obstacles, Rectangle, load_obstacles
from .planner import FootPose, Plan, plan_distance, plan_step_lengths

__all__ = [
    "Disc",
    "FootPose",
    "Gait",
    "Obstacles",
    "Plan",
    "Rectangle",
    "build_gait",
    "load_gait",
    "load_obstacles",
    "plan_distance",
    "plan_goal",
    "plan_step_lengths",
    "read_gait",
    "verify_gait",
]
