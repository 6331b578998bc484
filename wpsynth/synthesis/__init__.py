"""From a specification to a solved primitive: specs, boundary postures, the compiled per-sample
functions, the polynomial-coefficient NLP and its Ipopt solve (report §4.2).
"""

from .compiled import CompiledRobot
from .nlp import SolveResult, StepSynthesizer, primitive_flags
from .postures import Posture, PostureSolver
from .spec import PhaseSpec, PrimitiveKind, StepSpec, Weights, load_spec, parse_spec

__all__ = [
    "CompiledRobot",
    "PhaseSpec",
    "Posture",
    "PostureSolver",
    "PrimitiveKind",
    "SolveResult",
    "StepSpec",
    "StepSynthesizer",
    "Weights",
    "load_spec",
    "parse_spec",
    "primitive_flags",
]
