"""Primitive specifications: derived fields follow the fields they derive from."""

from __future__ import annotations

from conftest import PROBLEMS

from wpsynth.motion.flags import PostureFlag
from wpsynth.synthesis.layouts import primitive_flags
from wpsynth.synthesis.spec import load_spec


def test_changing_a_steps_length_changes_both_ends():
    spec = load_spec(PROBLEMS / "tulip" / "step_L0.20.toml").with_changes(step_length=0.3)
    assert spec.name == "step_left_L0.300" and spec.to_length == 0.3
    start, end = primitive_flags(spec)
    assert start == PostureFlag.parse(str(start)) and start.dx == end.dx == 0.15


def test_a_transition_keeps_its_two_lengths():
    spec = load_spec(PROBLEMS / "tulip" / "transition_left_L0.20_to_L0.25.toml")
    assert (spec.step_length, spec.to_length) == (0.2, 0.25)
    start, end = primitive_flags(spec)
    assert (start.dx, end.dx) == (0.1, 0.125)
