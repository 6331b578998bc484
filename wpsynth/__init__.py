"""wpsynth: walking-primitive synthesis for ZMP-stable biped walking.

The pipeline, in the order a user meets it (each name is importable from ``wpsynth``)::

    robot     load_robot, Biped, Side, FootGeometry
    spec      load_spec, parse_spec, PrimitiveSpec, PrimitiveKind
    solve     PrimitiveSynthesizer, synthesizer_for, Neighbour, SolveResult
    verify    verify, VerificationReport
    store     write_primitives, open_database, PrimitiveDatabase
    build     build_library, expand_library
    plan      FlagGraph, plan_distance, plan_step_lengths, plan_goal, Plan, load_obstacles,
              build_walk, verify_walk, load_walk, read_walk, Walk
    simulate  replay

The names are loaded on first use (PEP 562), so ``import wpsynth`` stays light: CasADi and
MuJoCo are imported only by the parts that need them.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

from ._version import __version__
from .errors import (
    CompileError,
    DatabaseError,
    PlanningError,
    RobotModelError,
    SpecError,
    SynthesisFailed,
    VerificationFailed,
    WalkError,
    WpsynthError,
)

#: public name -> the module that defines it
_LAZY = {
    "Biped": ".model.robot",
    "FootGeometry": ".model.robot",
    "Side": ".model.robot",
    "load_robot": ".model.robot",
    "PrimitiveKind": ".motion.primitive",
    "Primitive": ".motion.primitive",
    "PrimitiveSpec": ".synthesis.spec",
    "load_spec": ".synthesis.spec",
    "parse_spec": ".synthesis.spec",
    "Neighbour": ".synthesis.solve",
    "SolveResult": ".synthesis.solve",
    "PrimitiveSynthesizer": ".synthesis.synthesizer",
    "synthesizer_for": ".synthesis.synthesizer",
    "VerificationReport": ".check.verify",
    "verify": ".check.verify",
    "PrimitiveDatabase": ".library.database",
    "open_database": ".library.database",
    "write_primitives": ".library.store",
    "FlagGraph": ".library.graph",
    "build_library": ".library.build",
    "expand_library": ".library.build",
    "Walk": ".walk.walk",
    "build_walk": ".walk.walk",
    "load_walk": ".walk.walk_file",
    "read_walk": ".walk.walk_file",
    "verify_walk": ".walk.walk",
    "plan_goal": ".walk.goal",
    "Obstacles": ".walk.obstacles",
    "load_obstacles": ".walk.obstacles",
    "Plan": ".walk.planner",
    "plan_distance": ".walk.planner",
    "plan_step_lengths": ".walk.planner",
    "replay": ".replay.replay",
}


#: names before "one word per concept" (a placed walk was a "gait"), kept until
#: :data:`wpsynth.deprecation.REMOVED_IN` with a warning
_RENAMED = {
    "Gait": "wpsynth.walk.walk:Walk",
    "GaitError": "wpsynth.errors:WalkError",
    "build_gait": "wpsynth.walk.walk:build_walk",
    "verify_gait": "wpsynth.walk.walk:verify_walk",
    "load_gait": "wpsynth.walk.walk_file:load_walk",
    "read_gait": "wpsynth.walk.walk_file:read_walk",
}


def __getattr__(name: str) -> Any:
    """Load a public name of the pipeline on first use."""
    if name in _RENAMED:
        from .deprecation import module_getattr

        return module_getattr(__name__, _RENAMED)(name)
    where = _LAZY.get(name)
    if where is None:
        raise AttributeError(f"module 'wpsynth' has no attribute {name!r}")
    value = getattr(import_module(where, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "Biped",
    "CompileError",
    "DatabaseError",
    "FlagGraph",
    "FootGeometry",
    "Neighbour",
    "Obstacles",
    "Plan",
    "PlanningError",
    "Primitive",
    "PrimitiveDatabase",
    "PrimitiveKind",
    "PrimitiveSpec",
    "PrimitiveSynthesizer",
    "RobotModelError",
    "Side",
    "SolveResult",
    "SpecError",
    "SynthesisFailed",
    "VerificationFailed",
    "VerificationReport",
    "Walk",
    "WalkError",
    "WpsynthError",
    "__version__",
    "build_library",
    "build_walk",
    "expand_library",
    "load_obstacles",
    "load_robot",
    "load_spec",
    "load_walk",
    "open_database",
    "parse_spec",
    "plan_distance",
    "plan_goal",
    "plan_step_lengths",
    "read_walk",
    "replay",
    "synthesizer_for",
    "verify",
    "verify_walk",
    "write_primitives",
]
