"""Primitive kinds as phase layouts (report §4.2.1, §4.2.2, §5.2.2, Fig. 5.5).

Every kind is a sequence of phases, each naming what the non-stance foot touches and
which loads vanish at its ends: a step is pre-swing (toe edge), swing (air) and post-swing
(heel edge); a start adds a flat weight shift before, a stop one after; a ZMP shift is one flat
phase. The flags of a primitive (its boundary postures) follow from its kind and lengths.

**Walking backwards** (a negative step length; report §4.2.1 lists it, and is silent on its
contacts): the same phases. The swing foot, ahead of the stance foot, rolls onto its toe edge,
swings back and lands on its heel edge at rest. People walking backwards land toe first, the
time reverse of a forward step; a toe landing here would need rest rows of the toe edge, which
the compiled per-sample functions do not have (:data:`~.compiled.REST_ROWS` hold the heel
edge), so the forward sequence is kept and the optimiser chooses how far each edge rolls (its
pitch is free). TULip's static backward steps take 1.28 and 1.66 J at 0.10 and 0.15 m, against
1.27 and 1.54 J forward; its moving backward steps 0.87 and 1.88 J, against 0.88 and 1.01 J.
The flags name backward postures with the forward foot names
(:meth:`..motion.flags.PostureFlag.placed`), so both directions share them.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from functools import partial
from typing import Any

import numpy as np

from ..model.robot import HEEL_VERTICES, TOE_VERTICES, Side
from ..model.terrain import crease_pose
from ..model.trajectory import PiecewiseBezier, bernstein_matrix
from ..motion.flags import Flag, Join, MovingFlag, PostureFlag, Weight, parse_flag, relative_height
from ..motion.primitive import PhaseContact, Primitive, PrimitiveKind, phase_flags
from ..motion.primitive import other_pitches as primitive_other_pitches
from .spec import PrimitiveSpec


class Contact(str, Enum):
    """What the non-stance foot touches in a phase."""

    AIR = "air"
    TOE = "toe"  # toe edge on the floor, the foot rotates about it
    HEEL = "heel"  # heel edge on the floor
    FLAT = "flat"  # whole sole flat on the floor


CONTACT_VERTICES = {
    Contact.AIR: (),
    Contact.TOE: TOE_VERTICES,
    Contact.HEEL: HEEL_VERTICES,
    Contact.FLAT: (0, 1, 2, 3),
}
# Coordinates held per contact vertex (index into CONTACT_VERTICES): a rolling edge keeps one
# corner fixed and the other's x and z (its y follows from the rigid edge; holding it too would
# give a zero Jacobian row); a flat sole adds the z of a third corner: 5 and 6 equations.
CONTACT_ROWS = {
    Contact.AIR: (),
    Contact.TOE: ((0, (0, 1, 2)), (1, (0, 2))),
    Contact.HEEL: ((0, (0, 1, 2)), (1, (0, 2))),
    Contact.FLAT: ((0, (0, 1, 2)), (3, (0, 2)), (1, (2,))),
}


@dataclass(frozen=True)
class PhaseLayout:
    """One phase of a primitive kind: its name, the other foot's contact, and the load
    conditions at its ends (other foot unloaded at the start / end, stance foot unloaded at the
    end).
    """

    name: str
    contact: Contact
    other_zero_start: bool = False
    other_zero_end: bool = False
    stance_zero_end: bool = False
    other_half_start: bool = False  # `stand`: each foot carries half the weight, centred
    other_half_end: bool = False
    stance_zero_start: bool = False  # the stance foot unloaded at the start (it has just landed)
    rest_end: bool = False  # the other sole at rest at the end (a soft touch-down)

    def stance_share(self, s: np.ndarray) -> np.ndarray:
        """Fraction of the weight on the stance foot along the phase (for the initial guess)."""
        a = 0.5 if self.other_half_start else 0.0 if self.stance_zero_start else 1.0
        b = 0.0 if self.stance_zero_end else 0.5 if self.other_half_end else 1.0
        if self.contact is not Contact.FLAT:
            a = b = 1.0
        return a + (b - a) * np.asarray(s)


_STEP_LAYOUT = (
    PhaseLayout("pre_swing", Contact.TOE, other_zero_start=True, other_zero_end=True),
    PhaseLayout("swing", Contact.AIR),
    PhaseLayout("post_swing", Contact.HEEL, other_zero_start=True, other_zero_end=True),
)
LAYOUTS: dict[PrimitiveKind, tuple[PhaseLayout, ...]] = {
    PrimitiveKind.STEP: _STEP_LAYOUT,
    PrimitiveKind.TRANSITION: _STEP_LAYOUT,
    # start: from `stand` the weight moves onto the stance foot, then the other makes a half step
    PrimitiveKind.START: (
        PhaseLayout("shift", Contact.FLAT, other_half_start=True, other_zero_end=True),
        *_STEP_LAYOUT,
    ),
    # stop: the rear foot makes a half step beside the stance foot, then the weight is centred
    PrimitiveKind.STOP: (
        *_STEP_LAYOUT,
        PhaseLayout("shift", Contact.FLAT, other_zero_start=True, other_half_end=True),
    ),
    # ZMP shift (report §5.4): the weight goes from the stance (rear) foot to the front one
    PrimitiveKind.ZMP_SHIFT: (
        PhaseLayout("shift", Contact.FLAT, other_zero_start=True, stance_zero_end=True),
    ),
}


# moving gaits (cyclic, report §4.2.1): the step, then the double-support shift that moves the
# weight onto the front foot and ends with the stance (rear) foot unloaded, ready to lift off
_SHIFT_TO_FRONT = PhaseLayout("shift", Contact.FLAT, other_zero_start=True, stance_zero_end=True)
# a moving step lands softly: the swing sole at rest when its heel touches down, and at rest
# again when it is flat (its velocity would otherwise make a fast gait's landing slip)
_MOVING_STEP = (
    _STEP_LAYOUT[0],
    PhaseLayout("swing", Contact.AIR, rest_end=True),
    PhaseLayout("post_swing", Contact.HEEL, other_zero_start=True, other_zero_end=True,
                rest_end=True),
)  # fmt: skip
_CYCLE_LAYOUT = (*_MOVING_STEP, _SHIFT_TO_FRONT)
_STAND_TO_STANCE = PhaseLayout(
    "stand_shift", Contact.FLAT, other_half_start=True, other_zero_end=True
)
_STANCE_TO_STAND = PhaseLayout(
    "stand_shift", Contact.FLAT, other_zero_start=True, other_half_end=True
)
MOVING_LAYOUTS: dict[PrimitiveKind, tuple[PhaseLayout, ...]] = {
    PrimitiveKind.CYCLE: _CYCLE_LAYOUT,
    PrimitiveKind.STEP: _MOVING_STEP,
    PrimitiveKind.ZMP_SHIFT: (_SHIFT_TO_FRONT,),
    PrimitiveKind.TRANSITION: _CYCLE_LAYOUT,
    PrimitiveKind.START: (_STAND_TO_STANCE, *_CYCLE_LAYOUT),
    PrimitiveKind.STOP: (*_MOVING_STEP, _STANCE_TO_STAND),
}
# a stop from a touch-down: the stance foot is the front foot that has just landed unloaded; the
# weight moves onto it, then the rear foot steps beside it and the weight is centred
_STOP_FROM_TOUCHDOWN = (
    PhaseLayout("shift", Contact.FLAT, stance_zero_start=True, other_zero_end=True),
    *_MOVING_STEP,
    _STANCE_TO_STAND,
)


def layout_of(spec: PrimitiveSpec) -> tuple[PhaseLayout, ...]:
    """The phases of ``spec``'s primitive."""
    if not spec.moving:
        return LAYOUTS[spec.kind]
    if spec.kind is PrimitiveKind.STOP and spec.join is Join.TOUCHDOWN:
        return _STOP_FROM_TOUCHDOWN
    return MOVING_LAYOUTS[spec.kind]


def moving_flag(
    spec: PrimitiveSpec, front: Side, step_length: float, at: Join, yaw: float = 0.0
) -> MovingFlag:
    """The moving flag of ``spec``'s gait of ``step_length`` (its cycle period) at ``at``, the
    front foot turned by ``yaw`` [deg] (a join in the middle of a turn).
    """
    return MovingFlag(
        spec.track_width, front, step_length / 2.0, step_length, spec.period, at, yaw
    ).canonical()


def primitive_flags(spec: PrimitiveSpec) -> tuple[Flag, Flag]:
    """Start and end flags of a primitive.

    Step (and transition L1 -> L2): from the stance foot L1/2 ahead carrying the weight to the
    swing foot L2/2 ahead, the weight still on the stance foot (now the rear one); a turning
    step names the relative yaws at both ends, a side step the track width at the end. ZMP
    shift: the front foot stays ahead by L/2 and the weight moves from the rear foot onto it.
    """
    w = spec.track_width
    half = spec.step_length / 2.0
    sl = spec.slope  # on a slope every flag names it (both soles on its plane)
    put = partial(PostureFlag.placed, slope=sl)  # a backward primitive's negative dx names
    # the other front foot
    if spec.moving:
        return _moving_flags(spec)
    stand = PostureFlag(w, slope=sl).canonical()
    if spec.kind is PrimitiveKind.START:
        return stand, put(w, front=spec.swing, dx=half, weight=Weight.REAR)
    if spec.kind is PrimitiveKind.STOP:
        return put(w, front=spec.stance, dx=half, weight=Weight.FRONT), stand
    if spec.crease is not None:
        return _crease_flags(spec, put)
    a, b = spec.from_yaw, spec.to_yaw
    za, zb = spec.from_rise, spec.to_rise  # on stairs: the front foot above the rear one
    if spec.kind is PrimitiveKind.ZMP_SHIFT:
        start = put(w, front=spec.front, dx=half, weight=Weight.REAR, yaw=a, dz=za)
        end = put(w, front=spec.front, dx=half, weight=Weight.FRONT, yaw=b, dz=zb)
    else:
        # a turning step: the front (stance) foot at yaw a relative to the rear (swing) one,
        # the swing foot lands at yaw b relative to the stance foot: it turns by a + b
        start = put(w, front=spec.stance, dx=half, weight=Weight.FRONT, yaw=a, dz=za)
        end = put(
            spec.to_track_width, front=spec.swing, dx=spec.to_step_length / 2.0,
            weight=Weight.REAR, yaw=b, dz=zb,
        )  # fmt: skip
    return start, end


def _crease_flags(spec: PrimitiveSpec, put) -> tuple[Flag, Flag]:
    """Flags of a primitive at a crease (:func:`~wpsynth.model.terrain.crease_pose`): the feet
    of a posture across it ``L / 2`` apart along their planes, the crease ``spec.crease``
    ahead of the rear sole frame; an entry (``to_pitch``) ends across it, an exit
    (``from_pitch``) starts across it and ends on the plane beyond, a ZMP shift is across it.
    """
    w, sl = spec.track_width, spec.slope

    def across(L: float, pitch: float, front: Side, weight: Weight) -> Flag:
        dx, dz = crease_pose(L / 2.0, spec.crease, pitch)
        return put(w, front=front, dx=dx, weight=weight, dz=dz, pitch=pitch)

    L0, L1 = spec.step_length, spec.to_step_length
    if spec.kind is PrimitiveKind.ZMP_SHIFT:
        th = spec.to_pitch
        return across(L0, th, spec.front, Weight.REAR), across(L0, th, spec.front, Weight.FRONT)
    if spec.to_pitch:  # an entry: from one plane onto the crease
        start = put(w, front=spec.stance, dx=L0 / 2.0, weight=Weight.FRONT)
        return start, across(L1, spec.to_pitch, spec.swing, Weight.REAR)
    beyond = put(w, front=spec.swing, dx=L1 / 2.0, weight=Weight.REAR, slope=sl + spec.from_pitch)
    return across(L0, spec.from_pitch, spec.stance, Weight.FRONT), beyond


def _moving_flags(spec: PrimitiveSpec) -> tuple[Flag, Flag]:
    """Flags of the moving kinds (see :mod:`..motion.flags`): a cycle goes from the lift-off
    join with the stance foot in front to the mirrored one; its step ends at the touch-down of
    the swing foot, its shift (``swing`` = the front foot) starts there.
    """
    L0, L1 = spec.step_length, spec.to_step_length
    st, sw = spec.stance, spec.swing
    lift, down = Join.LIFTOFF, Join.TOUCHDOWN
    k = spec.kind
    if k is PrimitiveKind.TRANSITION:  # a turn opens (to_yaw) or closes (from_yaw) too
        return (
            moving_flag(spec, st, L0, lift, spec.from_yaw),
            moving_flag(spec, sw, L1, lift, spec.to_yaw),
        )
    if k is PrimitiveKind.CYCLE:
        return moving_flag(spec, st, L0, lift), moving_flag(spec, sw, L1, lift)
    if k is PrimitiveKind.STEP:
        return moving_flag(spec, st, L0, lift), moving_flag(spec, sw, L0, down)
    if k is PrimitiveKind.ZMP_SHIFT:
        return moving_flag(spec, sw, L0, down), moving_flag(spec, sw, L0, lift)
    stand = PostureFlag(spec.track_width).canonical()
    if k is PrimitiveKind.START:
        return stand, moving_flag(spec, sw, L0, lift)
    # a stop: from lift-off the stance foot is the front foot; from a touch-down too (it has
    # just landed) and the rear foot steps beside it
    return moving_flag(spec, st, L0, spec.join or lift, spec.from_yaw), stand


def other_heights(spec: PrimitiveSpec) -> tuple[float, ...]:
    """Per phase the height [m] of the other foot's surface above the stance sole (0 on flat
    ground): on stairs the rear foot of a step's pre-swing stands ``from_rise`` below the
    stance (front) foot, the landed foot of its post-swing ``to_rise`` above it, and a ZMP
    shift's front foot ``rise`` above its rear (stance) foot.
    """
    if spec.crease is not None:  # the other sole frame's height along the stance normal
        f0, f3 = (str(f) for f in primitive_flags(spec))
        air = [lay.contact is Contact.AIR for lay in layout_of(spec)]
        return tuple(
            0.0 if f is None else relative_height(parse_flag(f), spec.stance) + 0.0
            for f in phase_flags(f0, f3, air)
        )
    out = []
    for lay in layout_of(spec):
        if lay.contact is Contact.AIR or spec.tread is None:
            out.append(0.0)
        elif spec.kind is PrimitiveKind.ZMP_SHIFT:
            out.append(spec.to_rise)
        else:
            out.append(-spec.from_rise if lay.contact is Contact.TOE else spec.to_rise)
    return tuple(h + 0.0 for h in out)


def other_pitches(spec: PrimitiveSpec) -> tuple[float, ...]:
    """Per phase the pitch [rad] of the other sole's plane relative to the stance sole (two
    planes at a crease; 0 on one plane): :func:`~..motion.primitive.other_pitches` of its flags.
    """
    f0, f3 = primitive_flags(spec)
    air = [lay.contact is Contact.AIR for lay in layout_of(spec)]
    return primitive_other_pitches(str(f0), str(f3), spec.stance, air)


def noncoplanar(spec: PrimitiveSpec) -> tuple[bool, ...]:
    """Per phase whether both feet carry load on two planes (stairs, a crease): there each
    foot's CoP is held inside its own sole (:mod:`.nlp`), not the ZMP inside the hull of both.
    """
    pitches = other_pitches(spec) if spec.crease is not None else (0.0,) * len(layout_of(spec))
    return tuple(h != 0.0 or p != 0.0 for h, p in zip(other_heights(spec), pitches, strict=True))


def sample_kinds(spec: PrimitiveSpec) -> list[tuple[Side, int]]:
    """The compiled per-sample functions ``(stance, k)`` that ``spec``'s NLP needs (``(stance,
    k, True)``: with the base tilt rows, a stair NLP's).
    """
    kinds = [(spec.stance, len(CONTACT_VERTICES[lay.contact])) for lay in layout_of(spec)]
    return [(*kd, True) for kd in kinds] if spec.on_terrain else kinds


class PhaseStructure:
    """One phase of a built NLP: its layout, degree, samples (``s`` in [0, 1]), Bernstein
    matrices of the samples, trapezoid weights and the instants where contacts are held.
    """

    def __init__(
        self,
        layout: PhaseLayout,
        degree: int,
        samples: int,
        prev: Contact | None,
        nxt: Contact | None,
        first: bool | None = None,
        rest_start: bool = False,
        rest_end: bool = False,
        rest_first: bool = False,
        other_pitch: float = 0.0,
    ):
        # prev / nxt None: the phase starts / ends at a pinned boundary state (a posture or a
        # moving flag's state); ``first``: the phase owns its start sample (the first phase; a
        # cycle's first phase has the cyclic predecessor ``prev`` and still owns it)
        first = prev is None if first is None else first
        last = nxt is None
        c = layout.contact
        # the contact at the phase start is already held (C2 continuity with a posture or with
        # a phase holding the same foot flat), or held at the previous phase's last sample
        # ``rest_end``: the other sole is held at rest (position, velocity and acceleration) at
        # the last sample, as where a moving join changes the stance foot; ``rest_start``: the
        # previous phase did so at its end. Either pins that end of the contact.
        # a heel edge lands at rest (the swing holds its velocity and acceleration at zero)
        pinned_start = (
            prev is None or (prev is Contact.FLAT and c is Contact.TOE) or rest_start
            or (prev is Contact.AIR and c is Contact.HEEL)
        )  # fmt: skip
        touchdown_before = (
            prev is Contact.AIR or (prev is Contact.HEEL and c is Contact.FLAT)
        ) and not pinned_start
        # a heel edge followed by a flat sole is held at its end by the flat phase
        pinned_end = last or (c is Contact.HEEL and nxt is Contact.FLAT) or rest_end
        self.rest_end = rest_end
        #: [rad] the other sole's plane relative to the stance sole (two planes; 0: one)
        self.other_pitch = float(other_pitch)
        # the other sole at rest, and flat, at the first sample (a free start): its toe edge
        # held there and one heel corner on the floor; with its rest rows that is as many rows
        # as a pinned start, so ``pinned_start`` counts it
        if rest_first and c is not Contact.TOE:
            raise ValueError(f"a free start needs a toe phase first, not {c.value}")
        self.rest_first = rest_first
        self.flat_touchdown_after = c is Contact.HEEL and nxt is Contact.FLAT
        self.layout = layout
        self.name = layout.name
        self.contact = layout.contact
        self.degree = degree
        s = np.linspace(0.0, 1.0, samples)
        if c is Contact.AIR and not np.any(np.isclose(s, 0.5)):
            # the clearance is specified at mid-swing: make mid-swing a sample (an even number
            # of samples would hold it only at the nearest one, ~3 mm lower for TULip)
            s = np.sort(np.append(s, 0.5))
        self.s = s if first else s[1:]
        self.n_other = len(CONTACT_VERTICES[layout.contact])
        self.B = [bernstein_matrix(degree, self.s, r) for r in range(3)]
        # trapezoid weights on [0, 1] over the samples that belong to this phase
        w = np.zeros(len(s))
        h = np.diff(s)
        w[:-1] += h / 2
        w[1:] += h / 2
        if not first:  # the first sample belongs to the previous phase: give it its share there
            w = w[1:]
            w[0] += h[0] / 2
        self.quad = w
        # Instants where the other foot's contact is held. A polynomial of degree d whose three
        # end rows are pinned (by a boundary posture) at one end is constant iff its d - 2 other
        # rows equal the pinned ones (d - 5 with both ends pinned), so holding the contact at
        # more instants makes the constraints (nearly) linearly dependent and Ipopt's
        # multipliers explode. Hold it at exactly that many instants, counting a touch-down
        # instant held by the previous phase, spread over the samples not fixed by a posture.
        m = degree + 1 - 3 * int(pinned_start) - 3 * int(pinned_end) - int(touchdown_before)
        cand = np.arange(len(self.s))[(self.s > 0) & ((self.s < 1) | (not pinned_end))]
        pick = np.unique(np.round(np.linspace(0, len(cand) - 1, max(min(m, len(cand)), 0))))
        self.contact_idx = [int(cand[int(i)]) for i in pick] if m > 0 else []


def assemble_primitive(
    spec: PrimitiveSpec,
    phase_times: np.ndarray,
    joint_coefficients: list[np.ndarray],
    other_forces: list[np.ndarray | None],
    contacts: list[PhaseContact],
    stats: dict[str, Any],
    terrain: Any = None,
) -> Primitive:
    """The one way a synthesised primitive is made from a solution (the NLP's, or a baseline's):
    Bezier pieces between ``phase_times`` [s], their joint coefficients and other-foot force
    coefficients, the flags of ``spec``.
    """
    f0, f3 = primitive_flags(spec)
    return Primitive(
        name=spec.name,
        kind=spec.kind,
        stance=spec.stance,
        joints=PiecewiseBezier(np.asarray(phase_times, float), tuple(joint_coefficients)),
        other_forces=list(other_forces),
        contacts=list(contacts),
        start_flag=str(f0),
        end_flag=str(f3),
        spec_text=spec.to_toml(),
        spec_hash=spec.spec_hash,
        stats=dict(stats),
        terrain=terrain,
    )
