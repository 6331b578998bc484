"""The field tables of specification and library files (one declarative table per file part:
type, range, default, doc), the phases of every kind, and the formulation version that every
specification's hash includes. :mod:`.spec` reads files with them; a library file's fields are
the same ones (:mod:`wpsynth.library.expand`).
"""

from __future__ import annotations

from dataclasses import replace

from ..model.fields import Field, fields_by_key
from ..model.robot import Side
from ..motion.flags import Join
from ..motion.primitive import PrimitiveKind

MIN_DEGREE = 5  # position, velocity, acceleration fixed at both ends of a phase chain
#: [m] the default ``swing_height``: every swing sole corner this far above the floor at the
#: swing samples (:meth:`~.rows.SampleRows._swing`), the verifier's landing band
SWING_HEIGHT = 1e-3
#: [rad] on stairs, the base's tilt from the vertical about each horizontal axis of the stance
#: sole at most, in the boundary postures (:mod:`.postures`) and at every NLP sample
#: (:mod:`.rows`; ``|sin|`` of it bounds each horizontal component of the base's z axis):
#: without it TULip's postures a tread apart tilted the base by 0.33-0.46 rad and its
#: minimum-power steps down a flight by up to 0.51 rad, past the replay's fall criterion (0.5)
STAIR_BASE_TILT = 0.3
#: [rad] the same for a step over a box (flat ground): its long step pitches the base (TULip's
#: 0.56 m flat step by 0.43 rad), which 0.3 made infeasible; below the replay's fall criterion
STEP_OVER_BASE_TILT = 0.45
#: [deg] largest relative yaw of the feet a specification may name
MAX_TURN = 45.0
#: [deg] the steepest slope a specification may name
MAX_SLOPE = 30.0
#: [rad] on a slope, the base's tilt bound is this beyond the slope's own angle (the base leans
#: against gravity, not against the sole)
SLOPE_BASE_TILT = 0.3
#: Version of the NLP formulation (wpsynth.synthesis.nlp), part of every spec hash: bump it when a
#: change alters solutions, so that a resumed ``wpsynth build`` re-solves stored entries.
#: 2: mid-swing is a sample of every swing phase (the clearance holds exactly there).
#: 3: compiled per-sample functions; lifted torques and other-foot forces (the same feasible
#:    set and objective, another path of Ipopt and so other local optima).
#: 4: the moving family (cycles, moving flags, soft touch-downs; rest rows in the compiled
#:    functions); the static family's NLP is unchanged.
#: 5: turning and side steps: the collision rows are a separating line per swing sample
#:    (the same feasible set for parallel feet).
#: 6: landings and held contacts (issues 25, 27): swing corners 1 mm up, the heel over its
#:    footprint before and at rest at the touch-down; held coordinates in a band.
#:    (Stairs, issue 26, add rows only to specs with a rise: the flat ones are unchanged.)
FORMULATION_VERSION = 6

# ---------------------------------------------------------------------------------------------
# the field table (specification files and library files alike)
# ---------------------------------------------------------------------------------------------
_SIDES = tuple(s.value for s in Side)
#: [m] the shortest step a spec may name (a flag's length resolution, ``flags.RESOLUTION``)
MIN_STEP = 1e-4
#: signed: a negative step walks backwards (its swing sole moves back, see ``layouts``)
_LENGTH = Field("step_length", float, "forward move of the swing sole (< 0: backwards) [m]",
                -2.0, 2.0)  # fmt: skip
_YAW = Field("yaw", float, "yaw of the front foot to the rear [deg]", -MAX_TURN, MAX_TURN)
_YAW = replace(_YAW, default=0.0)
_NAME = r"[A-Za-z][A-Za-z0-9_.+-]*"
_JOINS = tuple(j.value for j in Join)
#: The top-level fields of a specification file. A library file reads ``robot``,
#: ``track_width``, ``clearance``, ``zmp_margin`` and its lengths with the same fields.
SPEC_FIELDS = fields_by_key(
    Field("kind", str, "the primitive's kind", choices=tuple(k.value for k in PrimitiveKind)),
    Field("robot", str, "the path of a robot file, relative to this file"),
    Field("swing", str, "the swing foot", choices=_SIDES),
    Field("front", str, "a ZMP shift's front foot, which receives the weight", choices=_SIDES),
    _LENGTH,
    replace(_LENGTH, key="from_step_length", doc="step length of the gait it leaves [m]"),
    replace(_LENGTH, key="to_step_length", doc="step length of the gait it joins [m]"),
    Field("track_width", float, "lateral distance of the sole frames [m]", 0.0, 1.0, True),
    Field("clearance", float, "swing sole height at mid-swing [m]", 0.0, 0.5, True, 0.03),
    Field("zmp_margin", float, "ZMP inside the support polygon [m]", 0.0, 0.2, False, 0.01),
    Field(
        "swing_height",
        float,
        "swing sole corners above the floor at the swing samples [m]",
        0.0,
        0.05,
        False,
        SWING_HEIGHT,
    ),  # fmt: skip
    Field("name", str, "a name of letters, digits and _.+-", default=None, pattern=_NAME),
    Field("moving", bool, "whether it joins a moving gait (default: a cycle's)", default=False),
    Field("join", str, "the join a moving stop starts from", default="liftoff", choices=_JOINS),
    replace(_YAW, key="from_yaw", doc="yaw of the front foot to the rear at the start [deg]"),
    replace(_YAW, key="to_yaw", doc="yaw of the front foot to the rear at the end [deg]"),
    _YAW,
    Field("to_track_width", float, "track width at the end [m]", 0.0, 1.0, True, None),
    Field(
        "tread", float, "tread length of the stairs it climbs or descends [m]", 0.0, 2.0, True, None
    ),  # fmt: skip
    Field(
        "rise", float, "a ZMP shift's front foot above the rear one [m]", -0.5, 0.5, default=0.0
    ),  # fmt: skip
    Field(
        "from_rise",
        float,
        "the front foot above the rear one at the start [m]",
        -0.5,
        0.5,
        default=0.0,
    ),  # fmt: skip
    Field(
        "to_rise", float, "the front foot above the rear one at the end [m]", -0.5, 0.5, default=0.0
    ),  # fmt: skip
    Field(
        "step_over_x",
        float,
        "centre of the box stepped over, ahead of the stance sole [m]",
        -2.0,
        2.0,
        True,
        None,
    ),  # fmt: skip
    Field("step_over_depth", float, "its depth along the walk [m]", 0.0, 1.0, True, None),
    Field("step_over_height", float, "its height [m]", 0.0, 0.5, True, None),
    Field(
        "slope",
        float,
        "pitch of the plane both soles stand on (> 0: up ahead) [deg]",
        -MAX_SLOPE,
        MAX_SLOPE,
        default=0.0,
    ),
    Field(
        "pitch",
        float,
        "a ZMP shift's front sole pitched to the rear one, across a crease [deg]",
        -MAX_SLOPE,
        MAX_SLOPE,
        default=0.0,
    ),  # fmt: skip
    Field(
        "from_pitch",
        float,
        "the front sole pitched to the rear one at the start [deg]",
        -MAX_SLOPE,
        MAX_SLOPE,
        default=0.0,
    ),  # fmt: skip
    Field(
        "to_pitch",
        float,
        "the front sole pitched to the rear one at the end [deg]",
        -MAX_SLOPE,
        MAX_SLOPE,
        default=0.0,
    ),  # fmt: skip
    Field(
        "crease",
        float,
        "the crease between two planes, ahead of the rear sole frame [m]",
        0.0,
        2.0,
        True,
        None,
    ),  # fmt: skip
    Field("phases", dict, "one table per phase: duration, degree, samples"),
    Field("weights", dict, "objective weights", default={}),
    Field("ipopt", dict, "Ipopt options, passed through", default={}),
    Field("gait", dict, "the phases of the gait a moving primitive joins", default=None),
)
#: The fields of a phase table (``[phases.<name>]``; a library file's phase tables alike). A
#: static shift phase needs degree >= 6 (:func:`phase_spec`).
PHASE_FIELDS = fields_by_key(
    Field("duration", float, "phase duration [s]", 0.0, 10.0, lo_open=True),
    Field("degree", int, "degree of the joint polynomials", MIN_DEGREE, 20),
    Field("samples", int, "constraint samples, both ends included", 3, 200),
)
#: The fields of ``[weights]`` (a library file's alike).
WEIGHT_FIELDS = fields_by_key(
    Field("power", float, "on the integral of |mechanical power| [1/J]", 0.0, 1e6, default=1.0),
    Field("acceleration", float, "on the integral of |q''|^2", 0.0, 1e6, default=1e-4),
    Field("force", float, "on the squared contact forces", 0.0, 1e6, default=1e-7),
)


STEP_PHASES = ("pre_swing", "swing", "post_swing")
SHIFT_PHASES = ("shift",)
PHASES_OF = {
    PrimitiveKind.STEP: STEP_PHASES,
    PrimitiveKind.TRANSITION: STEP_PHASES,
    PrimitiveKind.ZMP_SHIFT: SHIFT_PHASES,
    PrimitiveKind.START: SHIFT_PHASES + STEP_PHASES,
    PrimitiveKind.STOP: STEP_PHASES + SHIFT_PHASES,
}
#: the cycle of a moving gait: a step and the double-support shift after it
CYCLE_PHASES = STEP_PHASES + SHIFT_PHASES
#: phases of the moving kinds (the cycle's four, and ``stand_shift`` for start and stop); the
#: stored step and ZMP shift of a gait are the two parts of its solved cycle
MOVING_PHASES_OF = {
    PrimitiveKind.CYCLE: CYCLE_PHASES,
    PrimitiveKind.TRANSITION: CYCLE_PHASES,
    PrimitiveKind.START: ("stand_shift",) + CYCLE_PHASES,
    PrimitiveKind.STOP: STEP_PHASES + ("stand_shift",),  # from lift-off
}


def phase_names(kind: PrimitiveKind, moving: bool, join: Join | None) -> tuple[str, ...]:
    """The phases of a primitive of ``kind`` (static, or moving from ``join``), in order."""
    if not moving:
        return PHASES_OF[kind]
    if kind is PrimitiveKind.STOP and join is Join.TOUCHDOWN:
        return SHIFT_PHASES + STEP_PHASES + ("stand_shift",)
    return MOVING_PHASES_OF[kind]
