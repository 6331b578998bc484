"""Walks: the step-sequence planner over the flag graph and the concatenated, verified gait
(report §6.1.2).
"""

from .goal import plan_goal
from .obstacles import Disc, Obstacles, Rectangle, load_obstacles
from .planner import FootPose, Plan, plan_distance, plan_step_lengths
from .walk import Walk, build_walk, verify_walk
from .walk_file import load_walk, read_walk

__all__ = [
    "Disc",
    "FootPose",
    "Obstacles",
    "Plan",
    "Rectangle",
    "Walk",
    "build_walk",
    "load_obstacles",
    "load_walk",
    "plan_distance",
    "plan_goal",
    "plan_step_lengths",
    "read_walk",
    "verify_walk",
]
