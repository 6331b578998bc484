"""wpsynth: walking-primitive synthesis for ZMP-stable biped walking."""

from .errors import (
    DatabaseError,
    RobotModelError,
    SpecError,
    SynthesisFailed,
    VerificationFailed,
    WpsynthError,
)
from .robot import Biped, FootGeometry, Side, load_robot

__version__ = "0.1.0"

# after __version__: database writes it into files
from .database import PrimitiveDatabase, open_database  # noqa: E402
from .gait import Gait, GaitError, build_gait, load_gait, read_gait, verify_gait  # noqa: E402
from .planner import FlagGraph, Plan, PlanningError, plan_distance, plan_step_lengths  # noqa: E402

__all__ = [
    "Biped",
    "DatabaseError",
    "FlagGraph",
    "FootGeometry",
    "Gait",
    "GaitError",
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
    "load_robot",
    "open_database",
    "plan_distance",
    "plan_step_lengths",
    "read_gait",
    "verify_gait",
]
