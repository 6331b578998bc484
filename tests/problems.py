"""Problem factories shared by the tests: small step specifications that solve in seconds."""

from __future__ import annotations

from pathlib import Path

from wpsynth.synthesis.spec import PhaseSpec, PrimitiveSpec, load_spec

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"

# degree 6 everywhere, few samples: a few seconds per solve, uncompiled
SMALL_PHASES = {"pre_swing": (6, 8), "swing": (6, 10), "post_swing": (6, 8)}


def small_step_spec(robot: str, **changes) -> PrimitiveSpec:
    """The shipped 0.20 m step of ``robot`` with small degrees and few samples."""
    spec = load_spec(PROBLEMS / robot / "step_L0.20.toml")
    phases = {name: PhaseSpec(p.duration, *SMALL_PHASES[name]) for name, p in spec.phases.items()}
    return spec.with_changes(phases=phases, **changes)


def small_shift_spec(robot: str, **changes) -> PrimitiveSpec:
    """The shipped ZMP shift of ``robot`` (weight rear -> front, L = 0.20 m), small degree."""
    spec = load_spec(PROBLEMS / robot / "zmp_shift_to_left_L0.20.toml")
    p = spec.phases["shift"]
    return spec.with_changes(phases={"shift": PhaseSpec(p.duration, 7, 10)}, **changes)
