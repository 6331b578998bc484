"""Primitive specifications: TOML files parsed into typed, validated, frozen dataclasses.

A step specification (``problems/<robot>/step_L0.20.toml``)::

    kind = "step"
    robot = "robot.toml"          # robot file, relative to this file
    swing = "left"                # swing foot
    step_length = 0.20            # forward displacement of the swing sole frame [m]
    track_width = 0.16            # lateral distance between the sole frame origins [m]
    clearance = 0.03              # swing sole height at mid-swing [m]
    zmp_margin = 0.01             # ZMP distance inside the support polygon at the samples [m]

    [phases.pre_swing]            # one table per phase
    duration = 0.3                # [s]
    degree = 6                    # polynomial degree of every joint angle (>= 5)
    samples = 8                   # constraint samples in the phase (>= 3)
    [phases.swing]
    ...
    [weights]                     # objective weights
    power = 1.0                   # integral of |mechanical power| [J]
    acceleration = 1e-4           # regularisation: integral of |q''|^2
    [ipopt]                       # any Ipopt option, passed through
    max_iter = 500

Turning and side steps (static steps and transitions, :mod:`..motion.flags` for the geometry)::

    from_yaw = 0.0                # [deg] yaw of the front foot relative to the rear at the start
    to_yaw = 20.0                 # [deg] the same at the end (the swing foot turns by the sum)
    to_track_width = 0.21         # [m] track width at the end (a side step; default: unchanged)

and a ZMP shift between turned feet has ``yaw = 20.0``. ``name`` overrides the default name.
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ..errors import SpecError
from ..model.fields import integer, number, parse_toml, read_text
from ..model.robot import Side, robot_files_digest
from ..motion.flags import Join
from ..motion.primitive import PrimitiveKind

MIN_DEGREE = 5  # position, velocity, acceleration fixed at both ends of a phase chain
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
FORMULATION_VERSION = 6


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


@dataclass(frozen=True)
class PhaseSpec:
    """Time discretisation of one phase.

    Attributes
    ----------
    duration: Phase duration [s].
    degree: Degree of the joint polynomials in this phase.
    samples: Number of constraint samples (uniform, both ends included).
    """

    duration: float
    degree: int
    samples: int


@dataclass(frozen=True)
class Weights:
    """Objective weights: ``power`` on the integral of |mechanical power| [1/J], ``acceleration``
    on the integral of squared joint accelerations, ``force`` on squared contact forces.
    """

    power: float = 1.0
    acceleration: float = 1e-4
    force: float = 1e-7


@dataclass(frozen=True)
class PrimitiveSpec:
    """A step (report §4.2.2: pre-swing, swing, post-swing), a step-length transition
    ``step_length -> end_step_length`` (report Fig. 4.4, the same phases), or a ZMP shift in
    double support (report §5.4, one phase ``shift``; ``swing`` is then the front foot, which
    receives the weight).

    Attributes
    ----------
    path: The TOML file.
    text: The TOML text (stored with results).
    robot_path: The robot file.
    swing: The swing foot.
    step_length: Forward displacement of the swing sole frame [m]; the feet are L/2 apart at
        both ends (report Fig. 4.3). For a transition the length of the gait it starts from
        (feet L1/2 apart at the start, L2/2 at the end, the swing foot moves (L1 + L2)/2).
    track_width: Lateral distance between the two sole frame origins [m].
    clearance: Minimum height of every swing sole corner at mid-swing [m].
    zmp_margin: Distance of the ZMP inside the support polygon at the samples [m].
    phases: Phase name -> discretisation.
    weights: Objective weights.
    ipopt: Extra Ipopt options.
    gait_phases: A moving primitive's ``[gait.phases.<name>]``: the discretisation of a cycle
        phase of the gait it joins where it differs from this primitive's own phase of that
        name (e.g. a start whose final double-support shift is sampled more densely than the
        gait's); the gait, its cycle and its joins are those of :meth:`gait_phase`.
    """

    path: Path
    text: str
    robot_path: Path
    swing: Side
    step_length: float
    track_width: float
    clearance: float
    zmp_margin: float
    phases: dict[str, PhaseSpec]
    weights: Weights = field(default_factory=Weights)
    ipopt: dict[str, Any] = field(default_factory=dict)
    kind: PrimitiveKind = PrimitiveKind.STEP
    end_step_length: float | None = None
    moving: bool = False
    join: Join | None = None
    start_yaw: float = 0.0
    end_yaw: float = 0.0
    end_track_width: float | None = None
    explicit_name: str | None = None
    gait_phases: dict[str, PhaseSpec] = field(default_factory=dict)

    def gait_phase(self, name: str) -> PhaseSpec:
        """The discretisation of cycle phase ``name`` of the gait this spec joins."""
        return self.gait_phases.get(name) or self.phases[name]

    @property
    def to_track_width(self) -> float:
        """Track width at the end [m] (= ``track_width`` except for side steps)."""
        return self.track_width if self.end_track_width is None else self.end_track_width

    @property
    def is_turning(self) -> bool:
        """Whether the feet are turned or the track width changes (not a straight primitive)."""
        return bool(self.start_yaw or self.end_yaw or self.to_track_width != self.track_width)

    @property
    def is_turn_closing(self) -> bool:
        """A moving transition from a turned lift-off join to a straight one: its start is free
        (its start state *defines* the turned join, :mod:`.cycle`).
        """
        return (
            self.moving and self.kind is PrimitiveKind.TRANSITION
            and bool(self.start_yaw) and not self.end_yaw
        )  # fmt: skip

    @property
    def free_ends(self) -> tuple[bool, bool]:
        """Whether the start and the end are free (not pinned to a flag's state): a cycle's
        both (its periodicity ties them), a turn closing's start (it defines its turned join).
        """
        cycle = self.kind is PrimitiveKind.CYCLE
        return cycle or self.is_turn_closing, cycle

    def turn_closing_spec(self, step_length: float, yaw: float) -> PrimitiveSpec:
        """The canonical (left-foot) closing of a turn while walking the gait of
        ``step_length`` with this spec's cycle phases, from the join whose front (stance) foot
        is turned by ``yaw`` [deg]: its solution defines that turned join.
        """
        L = step_length
        text = cycle_text(self, L, turn=yaw)
        return replace(
            self,
            text=text,
            kind=PrimitiveKind.TRANSITION,
            swing=Side.LEFT,
            step_length=L,
            end_step_length=L,
            join=None,
            moving=True,
            start_yaw=float(yaw) + 0.0,
            end_yaw=0.0,
            end_track_width=None,
            explicit_name=None,
            phases={n: self.gait_phase(n) for n in CYCLE_PHASES},
            gait_phases={},
        )

    @property
    def period(self) -> float:
        """Cycle period of the moving gait(s) this spec joins [s]: its cycle phases' durations."""
        return float(sum(self.gait_phase(n).duration for n in CYCLE_PHASES))

    @property
    def name(self) -> str:
        """Default primitive name, e.g. ``step_left_L0.200``; moving kinds start with ``walk_``;
        turning steps end in ``_yaw+0.0_to_yaw+20.0``, side steps in ``_w0.160_to_w0.210``,
        ZMP shifts between turned feet in ``_yaw+20.0`` (``name`` in the file overrides it).
        """
        if self.explicit_name:
            return self.explicit_name
        if self.moving:
            static = replace(self, moving=False, join=None)
            if self.kind is PrimitiveKind.CYCLE:
                return f"cycle_{self.swing.value}_L{self.step_length:.3f}"
            tail = "_from_touchdown" if self.join is Join.TOUCHDOWN else ""
            return f"walk_{static.name}{tail}"
        if self.kind is PrimitiveKind.ZMP_SHIFT:
            tail = f"_yaw{self.end_yaw:+.1f}" if self.end_yaw else ""
            return f"zmp_shift_to_{self.swing.value}_L{self.step_length:.3f}{tail}"
        if self.kind in (PrimitiveKind.START, PrimitiveKind.STOP):
            tail = f"_yaw{self.start_yaw:+.1f}" if self.start_yaw else ""
            return f"{self.kind.value}_{self.swing.value}_L{self.step_length:.3f}{tail}"
        tail = ""
        if self.start_yaw or self.end_yaw:
            tail += f"_yaw{self.start_yaw:+.1f}_to_yaw{self.end_yaw:+.1f}"
        if self.to_track_width != self.track_width:
            tail += f"_w{self.track_width:.3f}_to_w{self.to_track_width:.3f}"
        if self.kind is PrimitiveKind.TRANSITION:
            L = f"L{self.step_length:.3f}_to_L{self.to_length:.3f}"
            return f"transition_{self.swing.value}_{L}{tail}"
        return f"step_{self.swing.value}_L{self.step_length:.3f}{tail}"

    @property
    def to_length(self) -> float:
        """Step length of the gait at the end [m] (= ``step_length`` except for transitions)."""
        return self.step_length if self.end_step_length is None else self.end_step_length

    @property
    def stance(self) -> Side:
        """The stance foot (the kinematic tree is rooted at its sole): the supporting foot of a
        step, the initially loaded (rear) foot of a ZMP shift.
        """
        return self.swing.other

    @property
    def spec_hash(self) -> str:
        """SHA-256 of the specification text, of the robot file it names and the URDF that
        file names (:func:`~..model.robot.robot_files_digest`), and of the NLP formulation
        version (:data:`FORMULATION_VERSION`).
        """
        h = hashlib.sha256(self.text.encode())
        h.update(robot_files_digest(self.robot_path).encode())
        h.update(f"formulation {FORMULATION_VERSION}".encode())
        return h.hexdigest()

    def with_changes(self, **changes: Any) -> PrimitiveSpec:
        """A copy with fields replaced (used for perturbed re-solves)."""
        return replace(self, **changes)

    def phase_names(self) -> tuple[str, ...]:
        """The phases of this spec's primitive, in order."""
        return phase_names(self.kind, self.moving, self.join)

    def cycle_spec(self, step_length: float | None = None) -> PrimitiveSpec:
        """The cycle of the moving gait of ``step_length`` (default: this spec's) with this
        spec's cycle phases, robot, track width, clearance, margin, weights and options; its
        solution defines the gait's moving flags.
        """
        L = self.step_length if step_length is None else step_length
        text = cycle_text(self, L)
        return replace(
            self,
            text=text,
            kind=PrimitiveKind.CYCLE,
            step_length=L,
            end_step_length=None,
            join=None,
            moving=True,
            phases={n: self.gait_phase(n) for n in CYCLE_PHASES},
            gait_phases={},
        )


def load_spec(path: str | Path) -> PrimitiveSpec:
    """Parse and validate a primitive specification file."""
    return parse_spec(read_text(path, "specification file"), Path(path))


def parse_spec(text: str, path: str | Path) -> PrimitiveSpec:
    """Parse and validate specification ``text``; ``path`` names it in errors and anchors the
    relative robot path.
    """
    path = Path(path)
    data = parse_toml(text, path)
    kind = data.get("kind")
    kinds = [k.value for k in PrimitiveKind]
    if kind not in kinds:
        raise SpecError(path, "kind", f"unknown kind {kind!r} (allowed: {', '.join(kinds)})")
    kind = PrimitiveKind(kind)
    moving = data.get("moving", kind is PrimitiveKind.CYCLE)
    if not isinstance(moving, bool):
        raise SpecError(path, "moving", f"expected true or false, got {moving!r}")
    if kind is PrimitiveKind.CYCLE and not moving:
        raise SpecError(path, "moving", "a cycle is always moving")
    if moving and kind not in MOVING_PHASES_OF:
        raise SpecError(
            path,
            "moving",
            f"a moving {kind.value} is the part of a solved cycle: give kind = 'cycle' "
            f"(moving kinds: {', '.join(k.value for k in MOVING_PHASES_OF)})",
        )
    join = None
    if "join" in data:
        if not (moving and kind is PrimitiveKind.STOP):
            raise SpecError(path, "join", "only a moving stop names the join it starts from")
        if data["join"] not in [j.value for j in Join]:
            got = data["join"]
            raise SpecError(path, "join", f"expected 'liftoff' or 'touchdown', got {got!r}")
        join = Join(data["join"])
    elif moving and kind is PrimitiveKind.STOP:
        join = Join.LIFTOFF
    if not moving and kind not in PHASES_OF:
        raise SpecError(
            path,
            "kind",
            f"kind {kind.value!r} is not implemented yet "
            f"(implemented: {', '.join(k.value for k in PHASES_OF)})",
        )
    allowed = {
        "kind",
        "robot",
        "swing",
        "front",
        "step_length",
        "from_step_length",
        "to_step_length",
        "track_width",
        "clearance",
        "zmp_margin",
        "phases",
        "weights",
        "ipopt",
        "name",
        "moving",
        "join",
        "from_yaw",
        "to_yaw",
        "to_track_width",
        "yaw",
        "gait",
    }
    for key in data:
        if key not in allowed:
            raise SpecError(path, key, f"unknown field (allowed: {', '.join(sorted(allowed))})")
    robot = data.get("robot")
    if not isinstance(robot, str):
        raise SpecError(path, "robot", "expected the path of a robot file")
    robot_path = (path.parent / robot) if not Path(robot).is_absolute() else Path(robot)
    if not robot_path.is_file():
        raise SpecError(path, "robot", f"robot file not found: {robot_path}")
    side_field = "front" if kind is PrimitiveKind.ZMP_SHIFT else "swing"
    wrong = "swing" if kind is PrimitiveKind.ZMP_SHIFT else "front"
    if wrong in data:  # a foot named twice: the boundary flags would be ambiguous
        raise SpecError(
            path,
            wrong,
            f"conflicts with kind {kind.value!r}, whose foot is given by {side_field!r}",
        )
    wrong_len = (
        ("step_length",)
        if kind is PrimitiveKind.TRANSITION
        else ("from_step_length", "to_step_length")
    )
    for key in wrong_len:
        if key in data:
            raise SpecError(
                path, key, f"conflicts with kind {kind.value!r} (not one of its fields)"
            )
    swing = data.get(side_field)
    if swing not in ("left", "right"):
        raise SpecError(path, side_field, f"expected 'left' or 'right', got {swing!r}")
    if kind is PrimitiveKind.TRANSITION:
        step_length = number(
            path, "from_step_length", data.get("from_step_length"), 0.0, 2.0, lo_open=True
        )
        end_length = number(
            path, "to_step_length", data.get("to_step_length"), 0.0, 2.0, lo_open=True
        )
    else:
        step_length = number(path, "step_length", data.get("step_length"), 0.0, 2.0, lo_open=True)
        end_length = step_length
    track = number(path, "track_width", data.get("track_width"), 0.0, 1.0, lo_open=True)
    start_yaw, end_yaw, end_track = _turning(path, data, kind, moving, track)
    explicit = data.get("name")
    if explicit is not None and (
        not isinstance(explicit, str) or not re.fullmatch(r"[A-Za-z][A-Za-z0-9_.+-]*", explicit)
    ):
        got = explicit
        raise SpecError(path, "name", f"expected a name of letters, digits and _.+-, got {got!r}")
    clearance = number(path, "clearance", data.get("clearance", 0.03), 0.0, 0.5, lo_open=True)
    margin = number(path, "zmp_margin", data.get("zmp_margin", 0.01), 0.0, 0.2)
    names = tuple(dict.fromkeys((CYCLE_PHASES if moving else ()) + phase_names(kind, moving, join)))
    optional = ("stand_shift",) if moving and "stand_shift" not in names else ()
    ph = data.get("phases")
    if not isinstance(ph, dict):
        raise SpecError(path, "phases", f"missing table with {', '.join(names)}")
    phases: dict[str, PhaseSpec] = {}
    for name in names + tuple(n for n in optional if n in (ph or {})):
        shift = name in ("shift", "stand_shift") or kind is PrimitiveKind.ZMP_SHIFT
        min_degree = MIN_DEGREE + 1 if shift and not moving else MIN_DEGREE
        phases[name] = _phase_spec(path, f"phases.{name}", ph.get(name), min_degree)
    for name in ph:
        if name not in names + optional:
            raise SpecError(path, f"phases.{name}", f"unknown phase (allowed: {names + optional})")
    gait_phases = _gait_phases(path, data.get("gait"), moving)
    w = data.get("weights", {})
    weights = Weights(
        power=number(path, "weights.power", w.get("power", 1.0), 0.0, 1e6),
        acceleration=number(path, "weights.acceleration", w.get("acceleration", 1e-4), 0.0, 1e6),
        force=number(path, "weights.force", w.get("force", 1e-7), 0.0, 1e6),
    )
    ipopt = data.get("ipopt", {})
    if not isinstance(ipopt, dict):
        raise SpecError(path, "ipopt", "expected a table of Ipopt options")
    return PrimitiveSpec(
        path=path,
        text=text,
        robot_path=robot_path,
        swing=Side(swing),
        step_length=step_length,
        # None except for transitions: then with_changes(step_length=L) changes both ends
        end_step_length=end_length if kind is PrimitiveKind.TRANSITION else None,
        kind=kind,
        moving=moving,
        join=join,
        track_width=track,
        clearance=clearance,
        zmp_margin=margin,
        phases=phases,
        weights=weights,
        ipopt=dict(ipopt),
        start_yaw=start_yaw,
        end_yaw=end_yaw,
        end_track_width=end_track,
        explicit_name=explicit,
        gait_phases=gait_phases,
    )


#: The fields of a phase table and their types (a library file's tables have the same).
PHASE_FIELDS = {"duration": float, "degree": int, "samples": int}


def _phase_spec(path: Path, fld: str, t: Any, min_degree: int) -> PhaseSpec:
    """One ``[phases.<name>]`` (or ``[gait.phases.<name>]``) table."""
    if not isinstance(t, dict):
        raise SpecError(path, fld, "missing table (duration, degree, samples)")
    for key in t:
        if key not in PHASE_FIELDS:
            raise SpecError(
                path, f"{fld}.{key}", f"unknown field (allowed: {', '.join(PHASE_FIELDS)})"
            )
    return PhaseSpec(
        duration=number(path, f"{fld}.duration", t.get("duration"), 0.0, 10.0, lo_open=True),
        degree=integer(path, f"{fld}.degree", t.get("degree"), min_degree, 20),
        samples=integer(path, f"{fld}.samples", t.get("samples"), 3, 200),
    )


def _gait_phases(path: Path, table: Any, moving: bool) -> dict[str, PhaseSpec]:
    """``[gait.phases.<name>]`` of a moving primitive (see ``PrimitiveSpec.gait_phases``)."""
    if table is None:
        return {}
    if not moving:
        raise SpecError(path, "gait", "only a moving primitive joins a gait")
    if not isinstance(table, dict) or set(table) - {"phases"}:
        raise SpecError(path, "gait", "expected a table with a phases table")
    ph = table.get("phases", {})
    if not isinstance(ph, dict):
        raise SpecError(path, "gait.phases", "expected a table of cycle phases")
    out = {}
    for name, t in ph.items():
        if name not in CYCLE_PHASES:
            raise SpecError(
                path, f"gait.phases.{name}", f"not a cycle phase (allowed: {CYCLE_PHASES})"
            )
        out[name] = _phase_spec(path, f"gait.phases.{name}", t, MIN_DEGREE)
    return out


def _turning(
    path: Path, data: dict, kind: PrimitiveKind, moving: bool, track: float
) -> tuple[float, float, float | None]:
    """The turning fields (``from_yaw``/``to_yaw``/``to_track_width`` of a static step or
    transition, ``yaw`` of a static ZMP shift), validated; yaws in degrees.
    """
    steps = (PrimitiveKind.STEP, PrimitiveKind.TRANSITION)
    for key in ("from_yaw", "to_yaw", "to_track_width", "yaw"):
        if key not in data:
            continue
        ok = kind is PrimitiveKind.ZMP_SHIFT if key == "yaw" else kind in steps
        if moving:  # a turn while walking: a moving transition (lift-off to lift-off), or a
            # stop from a turned lift-off join
            ok = (kind is PrimitiveKind.TRANSITION and key in ("from_yaw", "to_yaw")) or (
                kind is PrimitiveKind.STOP and key == "from_yaw"
                and data.get("join", "liftoff") == "liftoff"
            )  # fmt: skip
        if not ok:
            whose = (
                "a static ZMP shift" if key == "yaw"
                else "a static step or transition" if key == "to_track_width"
                else "a step or transition, or a moving stop from lift-off" if key == "from_yaw"
                else "a step or transition"
            )  # fmt: skip
            raise SpecError(path, key, f"only {whose} names it (kind {kind.value!r})")
    lim = MAX_TURN
    if kind is PrimitiveKind.ZMP_SHIFT and not moving:
        yaw = number(path, "yaw", data.get("yaw", 0.0), -lim, lim) + 0.0  # no -0.0
        return yaw, yaw, None
    a = number(path, "from_yaw", data.get("from_yaw", 0.0), -lim, lim) + 0.0
    b = number(path, "to_yaw", data.get("to_yaw", 0.0), -lim, lim) + 0.0
    if moving and a and b:
        raise SpecError(
            path, "to_yaw", "a moving turn opens (from_yaw 0) or closes (to_yaw 0), not both"
        )
    w1 = data.get("to_track_width")
    w1 = None if w1 is None else number(path, "to_track_width", w1, 0.0, 1.0, lo_open=True)
    return a, b, (None if w1 == track else w1)


#: [deg] largest relative yaw of the feet a specification may name
MAX_TURN = 45.0


_STANDING = (PrimitiveKind.START, PrimitiveKind.STOP)


def _phase_lines(name: str, ph: PhaseSpec) -> str:
    return (
        f"[phases.{name}]\nduration = {ph.duration!r}\ndegree = {ph.degree}\n"
        f"samples = {ph.samples}\n"
    )


def cycle_text(
    spec: PrimitiveSpec, step_length: float, turn: float | None = None, right_half: bool = False
) -> str:
    """The TOML text of the cycle of ``spec``'s moving gait of ``step_length`` (what its hash,
    and so its cached boundary states, depend on); with ``turn`` [deg] that of the canonical
    closing of a turn while walking that gait, from the front foot turned by it (a left-foot
    moving transition); with ``right_half`` that of the gait's right half (a right-foot moving
    transition from its lift-off join to itself, :func:`.cycle.right_half`).
    """
    w = spec.weights
    if turn is None and not right_half:
        head = ["# the cycle of a moving gait (generated)", 'kind = "cycle"']
        length = [f'swing = "{spec.swing.value}"', f"step_length = {step_length!r}"]
    else:
        what = (
            "the right half of a moving gait"
            if right_half
            else "the closing of a turn while walking"
        )
        head = [f"# {what} (generated)", 'kind = "transition"', "moving = true"]
        length = [
            f'swing = "{"right" if right_half else "left"}"',
            f"from_step_length = {step_length!r}",
            f"to_step_length = {step_length!r}",
            *([] if turn is None else [f"from_yaw = {float(turn) + 0.0!r}"]),
        ]
    lines = [
        *head,
        f'robot = "{spec.robot_path.resolve().as_posix()}"',
        *length,
        f"track_width = {spec.track_width!r}",
        f"clearance = {spec.clearance!r}",
        f"zmp_margin = {spec.zmp_margin!r}",
        "",
        *(_phase_lines(n, spec.gait_phase(n)) for n in CYCLE_PHASES),
        "[weights]",
        f"power = {w.power!r}",
        f"acceleration = {w.acceleration!r}",
        f"force = {w.force!r}",
        "",
        "[ipopt]",
        *(
            f"{k} = {v!r}" if not isinstance(v, str) else f'{k} = "{v}"'
            for k, v in sorted(spec.ipopt.items())
        ),  # fmt: skip
        "",
    ]
    return "\n".join(lines)
