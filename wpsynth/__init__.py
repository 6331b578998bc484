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

__all__ = [
    "Biped",
    "DatabaseError",
    "FootGeometry",
    "RobotModelError",
    "Side",
    "SpecError",
    "SynthesisFailed",
    "VerificationFailed",
    "WpsynthError",
    "__version__",
    "load_robot",
]
