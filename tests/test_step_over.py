"""Stepping over a box (issue 26): the spec's fields and their errors, the box between the
soles, the planner through a scene on a synthetic library, and a solved step over that clears
the box on the verifier's dense grid (its own forward kinematics, not the NLP's)."""

from __future__ import annotations

import numpy as np
import pytest

from problems import PROBLEMS
from wpsynth.errors import PlanningError, SpecError
from wpsynth.library.graph import Edge, FlagGraph
from wpsynth.model.robot import Side, load_robot
from wpsynth.model.terrain import (
    STEP_OVER_CLEARANCE,
    STEP_OVER_GAP,
    STEP_OVER_TOLERANCE,
    SwingProfile,
    corner_bounds,
    step_over_x,
)
from wpsynth.motion.flags import advance, parse_flag
from wpsynth.motion.primitive import PrimitiveKind
from wpsynth.synthesis.layouts import primitive_flags
from wpsynth.synthesis.spec import PhaseSpec, PrimitiveSpec, parse_spec
from wpsynth.synthesis.stairs import step_over_profile

ROBOT = PROBLEMS / "tulip" / "robot.toml"
TOE, HEEL = 0.10, 0.06  # TULip's sole frame to its toe and heel [m]
STEP = {"pre_swing": PhaseSpec(0.4, 8, 14), "swing": PhaseSpec(0.8, 8, 18),
        "post_swing": PhaseSpec(0.4, 6, 8)}  # fmt: skip
L = 0.56


def _spec_text(extra: str, kind: str = "step") -> str:
    return (
        f'kind = "{kind}"\nrobot = "{ROBOT.as_posix()}"\nswing = "left"\nstep_length = {L}\n'
        "track_width = 0.16\nclearance = 0.03\nzmp_margin = 0.01\n" + extra
        + "".join(
            f"[phases.{n}]\nduration = {p.duration}\ndegree = {p.degree}\nsamples = {p.samples}\n"
            for n, p in STEP.items()
        )
    )  # fmt: skip


def test_a_spec_names_its_box_and_bad_boxes_are_one_error(tmp_path):
    box = "step_over_x = 0.16\nstep_over_depth = 0.06\nstep_over_height = 0.04\n"
    spec = parse_spec(_spec_text(box), tmp_path / "s.toml")
    assert spec.step_over == (0.16, 0.06, 0.04) and spec.on_terrain
    assert spec.name == "step_left_L0.560_over0.040x0.060_at+0.1600"
    assert parse_spec(spec.to_toml(), tmp_path / "s.toml") == spec
    assert spec.mirrored().step_over == spec.step_over
    bad = {
        "step_over_height": "step_over_x = 0.16\nstep_over_depth = 0.06\n",
        "step_over_x": "step_over_x = 0.3\nstep_over_depth = 0.06\nstep_over_height = 0.04\n",
    }
    for field, text in bad.items():
        with pytest.raises(SpecError, match=field):
            parse_spec(_spec_text(text), tmp_path / "s.toml")


def test_the_box_lies_between_the_soles_with_room_or_is_refused():
    """The library's box sits in the middle of the room between the soles beside it, the room
    on each side its tolerance and gap at least; a box too deep for the step names the room."""
    biped = load_robot(ROBOT)
    base = PrimitiveSpec(robot_path=ROBOT, swing=Side.LEFT, step_length=L, track_width=0.16,
                         clearance=0.03, zmp_margin=0.01, phases=STEP)  # fmt: skip
    for first in (True, False):
        x = step_over_x(TOE, HEEL, L, first)
        prof = step_over_profile(biped, base.with_changes(step_over=(x, 0.06, 0.04)))
        a, b = prof.edges
        soles = [(-HEEL, TOE), (L / 2 - HEEL, L / 2 + TOE)] if first else \
            [(-L / 2 - HEEL, -L / 2 + TOE), (-HEEL, TOE)]  # fmt: skip
        assert a - soles[0][1] == pytest.approx(soles[1][0] - b)  # centred
        assert a - soles[0][1] >= STEP_OVER_TOLERANCE + STEP_OVER_GAP - 1e-12
        assert prof.heights == (0.0, 0.04, 0.0) and prof.obstacle
    with pytest.raises(SpecError, match="step_over_x.*room for a box"):
        step_over_profile(biped, base.with_changes(step_over=(0.16, 0.12, 0.04)))


def test_over_the_box_the_swing_keeps_its_clearance_until_the_landing():
    """The rows of an obstacle: behind the box until the crossing, then at least the clearance
    above its top, beyond it from the second crossing, and the clearance above the floor until
    the landing starts (no glide towards the landing, which a stair tread allows)."""
    prof = SwingProfile((0.13, 0.19), (0.0, 0.04, 0.0), STEP_OVER_TOLERANCE, obstacle=True)
    s = np.linspace(0.0, 1.0, 18)
    last = 15
    x_lo, x_hi, z_lo, ground = corner_bounds(prof, s, -0.18, 0.38, last, 1e-3, 0.03)
    up = int(np.flatnonzero(np.isfinite(x_hi))[-1])  # the crossing of the rear face
    down = int(np.flatnonzero(np.isfinite(x_lo))[0])
    assert up < down < last
    assert np.all(x_hi[: up + 1] <= 0.13 - STEP_OVER_TOLERANCE - STEP_OVER_GAP + 1e-12)
    assert np.all(x_lo[down:] >= 0.19 + STEP_OVER_TOLERANCE + STEP_OVER_GAP - 1e-12)
    assert np.all(z_lo[up:last] >= ground[up:last] + 0.03 - 1e-12)
    assert np.all(z_lo[up:down] >= 0.04 + 0.03 - 1e-12)
    assert z_lo[last] < 0.03  # the landing descends


# -- the planner on a synthetic library --------------------------------------------------------
def _edge(spec: PrimitiveSpec) -> Edge:
    a, b = primitive_flags(spec)
    terrain = None
    if spec.step_over is not None:
        x, d, h = spec.step_over
        terrain = SwingProfile((x - d / 2, x + d / 2), (0.0, h, 0.0), STEP_OVER_TOLERANCE, True)
    return Edge(spec.name, spec.kind.value, str(a), str(b), spec.stance,
                advance(a, b, spec.stance), 1.0, 1.0, terrain)  # fmt: skip


def _library() -> FlagGraph:
    flat = dict(STEP)
    base = PrimitiveSpec(robot_path=ROBOT, swing=Side.LEFT, step_length=0.2, track_width=0.16,
                         clearance=0.03, zmp_margin=0.01, phases=flat)  # fmt: skip
    K = PrimitiveKind
    shift = {"shift": PhaseSpec(1.6, 9, 16)}
    specs = []
    lengths = (0.10, 0.15, 0.20, 0.25, 0.30)
    for Ls in lengths:
        specs += [base.with_changes(step_length=Ls),
                  base.with_changes(kind=K.ZMP_SHIFT, step_length=Ls, phases=shift)]  # fmt: skip
        stand = {"shift": PhaseSpec(1.0, 8, 12), **flat}
        specs += [
            base.with_changes(kind=k, step_length=Ls, phases=stand) for k in (K.START, K.STOP)
        ]
    for a, b in [*zip(lengths, lengths[1:], strict=False), (0.30, L)]:
        for L1, L2 in ((a, b), (b, a)):
            specs += [base.with_changes(kind=K.TRANSITION, step_length=L1, to_step_length=L2)]
    specs += [base.with_changes(kind=K.ZMP_SHIFT, step_length=L, phases=shift)]
    for first in (True, False):
        x = step_over_x(TOE, HEEL, L, first)
        specs += [base.with_changes(step_length=L, step_over=(x, 0.06, 0.04))]
    specs += [s.mirrored() for s in specs]
    return FlagGraph(_edge(s) for s in specs)


def _scene(x: float, height: float = 0.04):
    from wpsynth.walk.scene import parse_scene

    data = {"goal": {"x": 2.0}, "step_over": [{"center": [x, 0.0], "size": [0.06, 0.8, height]}]}
    return parse_scene(data)


@pytest.mark.parametrize("box_x", [0.6, 0.9])
def test_a_walk_over_a_box_is_planned_from_the_scene(box_x):
    """Both feet step over the box, each sole clear of it by the gap wherever a foot stands
    (the feet placed from the plan's flags, independently of the planner's own sums)."""
    from wpsynth.walk.stairs import plan_stairs

    graph = _library()
    scene = _scene(box_x)
    plan = plan_stairs(graph, scene, (0.0, 0.0, 0.0), (2.0, 0.0, 0.0), load_robot(ROBOT).foot)
    overs = [n for n in plan.names if "_over" in n]
    assert len(overs) == 2 and "at+" in overs[0] and "at-" in overs[1]
    a, b = box_x - 0.03, box_x + 0.03
    feet = {Side.LEFT: 0.0, Side.RIGHT: 0.0}
    for n in plan.names:
        e = graph.edges[n]
        other = e.stance.other
        rel = parse_flag(e.end)
        feet[other] = feet[e.stance] + (
            0.0 if rel.front is None else rel.dx if rel.front is other else -rel.dx
        )
        for x in feet.values():  # every standing sole clear of the box
            assert x + TOE <= a - STEP_OVER_GAP + 1e-9 or x - HEEL >= b + STEP_OVER_GAP - 1e-9
    assert min(feet.values()) > b  # both beyond it in the end
    assert abs(plan.distance - 2.0) <= 0.03


def test_a_box_the_library_cannot_step_over_is_one_clear_error():
    from wpsynth.walk.stairs import plan_stairs

    with pytest.raises(PlanningError, match=r"step_over\[0\].*0\.080 x 0\.060.*0\.040 x 0\.060"):
        plan_stairs(_library(), _scene(0.6, 0.08), (0, 0, 0), (2.0, 0, 0), load_robot(ROBOT).foot)


# -- a step over solved ------------------------------------------------------------------------
def test_a_solved_step_over_clears_the_box_by_its_clearance():
    """The first foot over a 0.04 x 0.06 m box, solved at the library's phases and verified
    densely: it passes, and on the verifier's 1 kHz grid every corner of the swing sole that is
    over the box (within the tolerance) is at least the clearance above its top."""
    from wpsynth.check.recompute import PrimitiveRecomputation
    from wpsynth.check.verify import verify
    from wpsynth.synthesis.synthesizer import synthesizer_for

    spec = PrimitiveSpec(robot_path=ROBOT, swing=Side.LEFT, step_length=L, track_width=0.16,
                         clearance=0.03, zmp_margin=0.01, phases=STEP,
                         step_over=(step_over_x(TOE, HEEL, L, True), 0.06, 0.04))  # fmt: skip
    syn = synthesizer_for(spec)
    prim, res = syn.solve(spec)
    assert res.found, res.status
    rep = verify(prim, syn.biped)
    assert rep.passed, rep.failures()
    E = PrimitiveRecomputation(prim, syn.biped, prim.sample(syn.biped, 1e-3))
    V = E.vertices[Side.LEFT]  # the swing sole's corners (N x 4 x 3), stance sole frame
    a, b = prim.terrain.edges
    over = (V[..., 0] >= a - STEP_OVER_TOLERANCE) & (V[..., 0] <= b + STEP_OVER_TOLERANCE)
    assert over.any()
    assert V[..., 2][over].min() >= 0.04 + STEP_OVER_CLEARANCE
