"""wpsynth: walking-primitive synthesis for ZMP-stable biped walking."""

from ._version import __version__
from .errors import (
    CompileError,
    DatabaseError,
    GaitError,
    PlanningError,
    RobotModelError,
    SpecError,
    SynthesisFailed,
    VerificationFailed,
    WpsynthError,
)
from .library.database import PrimitiveDatabase, open_database
from .library.graph import FlagGraph
from .model.robot import Biped, FootGeometry, Side, load_robot
from .walk.gait import Gait, build_gait, load_gait, read_gait, verify_gait
from .walk.goal import plan_goal
from .walk.obstacles import Obstacles, load_obstacles
from .walk.planner import Plan, plan_distance, plan_step_lengths

__all__ = [
    "Biped",
    "CompileError",
    "DatabaseError",
    "FlagGraph",
    "FootGeometry",
    "Gait",
    "GaitError",
    "Obstacles",
    "Plan",
    "PlanningError",
    "PrimitiveDatabase",
    "RobotModelError",
    "Side",
    "SpecError",
    "SynthesisFailed",
    "VerificationFailed",
    "WpsynthError",
    "__version__",
    "build_gait",
    "load_gait",
    "load_obstacles",
    "load_robot",
    "open_database",
    "plan_distance",
    "plan_goal",
    "plan_step_lengths",
    "read_gait",
    "verify_gait",
]
