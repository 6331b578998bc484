"""From a specification to a solved primitive: specs, boundary postures, phase layouts, the
compiled per-sample functions, the polynomial-coefficient NLP, its starting points and its Ipopt
solve (report §4.2).
"""

from ..motion.primitive import PrimitiveKind
from .compiled import CompiledRobot
from .layouts import LAYOUTS, Contact, PhaseLayout, primitive_flags
from .nlp import OBJECTIVE_TERMS, PrimitiveNLP, build_nlp
from .postures import Posture, PostureSolver
from .solve import DEFAULT_IPOPT, Neighbour, SolveResult
from .spec import PhaseSpec, PrimitiveSpec, Weights, load_spec, parse_spec
from .synthesizer import PrimitiveSynthesizer

__all__ = [
    "DEFAULT_IPOPT",
    "LAYOUTS",
    "OBJECTIVE_TERMS",
    "CompiledRobot",
    "Contact",
    "Neighbour",
    "PhaseLayout",
    "PhaseSpec",
    "Posture",
    "PostureSolver",
    "PrimitiveKind",
    "PrimitiveNLP",
    "PrimitiveSpec",
    "PrimitiveSynthesizer",
    "SolveResult",
    "Weights",
    "build_nlp",
    "load_spec",
    "parse_spec",
    "primitive_flags",
]
