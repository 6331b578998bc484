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

Stairs (static steps, transitions and ZMP shifts; :mod:`wpsynth.model.terrain` for the
geometry)::

    tread = 0.25                  # [m] tread length; the feet stand one tread apart
    from_rise = 0.08              # [m] front foot above the rear one at the start (< 0: down)
    to_rise = 0.08                # [m] the same at the end

A stair step's length is two treads (the feet are ``step_length / 2`` = one tread apart, each
sole centred on its tread); a transition onto the flight (``from_rise = 0``) or off it
(``to_rise = 0``) has the flat gait's length at that end. A ZMP shift on the stairs has
``rise``.

Stepping over a box (static steps on flat ground; :mod:`wpsynth.model.terrain`)::

    step_over_x = 0.1425          # [m] the box's centre ahead of the stance sole frame
    step_over_depth = 0.06        # [m] along the walk
    step_over_height = 0.04       # [m]

The box lies across the path between the soles: ahead of the stance foot for the first foot
over (``step_over_x > 0``), behind it for the second (``< 0``).

Every field is declared once, with its type, range, default and meaning, in :data:`SPEC_FIELDS`,
:data:`PHASE_FIELDS` and :data:`WEIGHT_FIELDS`; a library file (:mod:`..library.expand`) reads
its common fields and phase tables with the same declarations. A parsed spec is a frozen value
whose identity is its canonical data (:meth:`PrimitiveSpec.to_data`), not the file's text.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Any

from ..deprecation import renamed_attribute, renamed_keywords
from ..errors import SpecError
from ..model.fields import (
    FrozenMap,
    check_keys,
    dump_toml,
    parse_toml,
    read_table,
    read_text,
)
from ..model.robot import Side, robot_files_digest
from ..motion.flags import Join
from ..motion.mirror import mirror_name
from ..motion.primitive import PrimitiveKind

# the field and phase tables, defined in .spec_fields and read from here by the rest
from .spec_fields import (  # noqa: F401
    CYCLE_PHASES,
    FORMULATION_VERSION,
    MAX_SLOPE,
    MAX_TURN,
    MIN_DEGREE,
    MIN_STEP,
    MOVING_PHASES_OF,
    PHASE_FIELDS,
    PHASES_OF,
    SHIFT_PHASES,
    SPEC_FIELDS,
    STEP_PHASES,
    SWING_HEIGHT,
    WEIGHT_FIELDS,
    phase_names,
)
from .spec_geometry import read_crease, read_slope, read_stairs, read_step_over, read_turning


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

    def __post_init__(self) -> None:
        object.__setattr__(self, "duration", float(self.duration))

    def to_data(self) -> dict[str, Any]:
        """The phase table (:data:`PHASE_FIELDS`)."""
        return {"duration": self.duration, "degree": int(self.degree), "samples": int(self.samples)}


@dataclass(frozen=True)
class Weights:
    """Objective weights: ``power`` on the integral of |mechanical power| [1/J], ``acceleration``
    on the integral of squared joint accelerations, ``force`` on squared contact forces.
    """

    power: float = 1.0
    acceleration: float = 1e-4
    force: float = 1e-7

    def __post_init__(self) -> None:
        for key in ("power", "acceleration", "force"):
            object.__setattr__(self, key, float(getattr(self, key)))


#: the field names before "one word per concept" (the file's ``from_``/``to_`` words) -> now
_RENAMED_FIELDS = {
    "start_yaw": "from_yaw",
    "end_yaw": "to_yaw",
    "end_step_length": "to_step_length",
    "end_track_width": "to_track_width",
}


def _as_float(x: float | None) -> float | None:
    return None if x is None else float(x) + 0.0  # + 0.0: no -0.0


@dataclass(frozen=True)
class PrimitiveSpec:
    """A step (report §4.2.2: pre-swing, swing, post-swing), a step-length transition
    ``step_length -> to_step_length`` (report Fig. 4.4, the same phases), or a ZMP shift in
    double support (report §5.4, one phase ``shift``; ``swing`` is then the front foot, which
    receives the weight).

    A frozen value: two specs are equal when their fields are (``path``, where it was read,
    excepted), and its identity is its canonical data (:meth:`to_data`, :meth:`to_toml`,
    :attr:`spec_hash`), not the text of the file it came from: comments and layout of the file
    do not count. The constructor normalises (the robot path resolved, numbers as floats, the
    tables frozen, a ``to_track_width`` equal to ``track_width`` dropped), so that
    :meth:`with_changes` and the derived specs (:meth:`cycle_spec`, :meth:`mirrored`, ...) are
    the same values as the specs parsed from files that say the same.

    Attributes
    ----------
    robot_path: The robot file.
    swing: The swing foot; of a ZMP shift, its front foot (:attr:`front`, which does not swing).
    step_length: Forward displacement of the swing sole frame [m]; the feet are L/2 apart at
        both ends (report Fig. 4.3). For a transition the length of the gait it starts from
        (feet L1/2 apart at the start, L2/2 at the end, the swing foot moves (L1 + L2)/2).
    track_width: Lateral distance between the two sole frame origins [m].
    clearance: Minimum height of every swing sole corner at mid-swing [m].
    to_step_length: Step length of the gait at the end [m]: a transition's own, else (and
        when not given) ``step_length``.
    from_yaw, to_yaw: Yaw of the front foot to the rear at the start and at the end [deg].
    to_track_width: Track width at the end [m]: a side step's own, else (and when not given)
        ``track_width``.
    zmp_margin: Distance of the ZMP inside the support polygon at the samples [m].
    swing_height: Height of every swing sole corner above the floor at the swing samples
        before the landing ones [m] (:data:`~.spec_fields.SWING_HEIGHT`, the verifier's
        landing band, by default; written in :meth:`to_data` only when it differs, so the
        specs of before the field keep their hashes). The build raises it where a corner dips
        into that band between samples in mid-air (:func:`~wpsynth.library.solving.refined_spec`).
    phases: Phase name -> discretisation.
    weights: Objective weights.
    ipopt: Extra Ipopt options.
    gait_phases: A moving primitive's ``[gait.phases.<name>]``: the discretisation of a cycle
        phase of the gait it joins where it differs from this primitive's own phase of that
        name (e.g. a start whose final double-support shift is sampled more densely than the
        gait's); the gait, its cycle and its joins are those of :meth:`gait_phase`.
    path: The file it was read from (errors name it), not part of its identity.
    """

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
    to_step_length: float | None = None
    moving: bool = False
    join: Join | None = None
    from_yaw: float = 0.0
    to_yaw: float = 0.0
    to_track_width: float | None = None
    explicit_name: str | None = None
    gait_phases: dict[str, PhaseSpec] = field(default_factory=dict)
    swing_height: float = SWING_HEIGHT
    tread: float | None = None
    from_rise: float = 0.0
    to_rise: float = 0.0
    step_over: tuple[float, float, float] | None = None  #: (x, depth, height) [m] of the box
    slope: float = 0.0  #: [deg] pitch of the plane both soles stand on (> 0: it rises ahead)
    #: [deg] at a crease: the front sole's pitch relative to the rear one at the start and end
    from_pitch: float = 0.0
    to_pitch: float = 0.0
    crease: float | None = None  #: [m] the crease ahead of the rear sole frame (two planes)
    path: Path = field(default=Path("<spec>"), compare=False, repr=False)

    def __post_init__(self) -> None:
        put = object.__setattr__
        put(self, "robot_path", Path(self.robot_path).resolve())
        put(self, "path", Path(self.path))
        put(self, "swing", Side(self.swing))
        put(self, "kind", PrimitiveKind(self.kind))
        put(self, "join", None if self.join is None else Join(self.join))
        for key in ("step_length", "track_width", "clearance", "zmp_margin", "from_yaw",
                    "to_yaw", "to_step_length", "to_track_width", "swing_height", "tread",
                    "from_rise", "to_rise", "slope", "from_pitch", "to_pitch",
                    "crease"):  # fmt: skip
            put(self, key, _as_float(getattr(self, key)))
        if self.kind is not PrimitiveKind.TRANSITION or self.to_step_length is None:
            put(self, "to_step_length", self.step_length)  # only a transition changes it
        if self.to_track_width is None:
            put(self, "to_track_width", self.track_width)
        put(self, "moving", bool(self.moving))
        if self.step_over is not None:
            put(self, "step_over", tuple(_as_float(v) for v in self.step_over))
        for key in ("phases", "gait_phases", "ipopt"):
            put(self, key, FrozenMap(sorted(dict(getattr(self, key)).items())))

    # -- identity ---------------------------------------------------------------------------
    def to_data(self) -> dict[str, Any]:
        """The canonical data: the table of the specification file that says exactly this
        spec (:data:`SPEC_FIELDS`), with every default written out and only the fields its
        kind takes (a yaw only when not zero, ``join`` for a moving stop, ``name`` when
        explicit). ``parse_spec(spec.to_toml(), path) == spec`` for every spec a file or a
        library file gives (not for the internal parts of a cycle, a moving step or shift).
        """
        k = self.kind
        d: dict[str, Any] = {"kind": k.value, "robot": self.robot_path.as_posix()}
        d["front" if k is PrimitiveKind.ZMP_SHIFT else "swing"] = self.front.value
        if k is PrimitiveKind.TRANSITION:
            d["from_step_length"], d["to_step_length"] = self.step_length, self.to_step_length
        else:
            d["step_length"] = self.step_length
        d.update(track_width=self.track_width, clearance=self.clearance,
                 zmp_margin=self.zmp_margin, moving=self.moving)  # fmt: skip
        if self.moving and k is PrimitiveKind.STOP:
            d["join"] = (self.join or Join.LIFTOFF).value
        if k is PrimitiveKind.ZMP_SHIFT and not self.moving:
            if self.to_yaw:
                d["yaw"] = self.to_yaw
        else:
            if self.from_yaw:
                d["from_yaw"] = self.from_yaw
            if self.to_yaw:
                d["to_yaw"] = self.to_yaw
        if self.to_track_width != self.track_width:
            d["to_track_width"] = self.to_track_width
        if self.explicit_name:
            d["name"] = self.explicit_name
        if self.swing_height != SWING_HEIGHT:
            d["swing_height"] = self.swing_height
        if self.tread is not None:  # stairs only, so flat specs keep their hashes
            d["tread"] = self.tread
            if k is PrimitiveKind.ZMP_SHIFT:
                d["rise"] = self.to_rise
            else:
                d["from_rise"], d["to_rise"] = self.from_rise, self.to_rise
        if self.step_over is not None:  # likewise
            x, depth, height = self.step_over
            d.update(step_over_x=x, step_over_depth=depth, step_over_height=height)
        if self.slope:  # likewise
            d["slope"] = self.slope
        if self.crease is not None:  # likewise
            d["crease"] = self.crease
            if k is PrimitiveKind.ZMP_SHIFT:
                d["pitch"] = self.to_pitch
            else:
                d["from_pitch"], d["to_pitch"] = self.from_pitch, self.to_pitch
        d["phases"] = {n: p.to_data() for n, p in self.phases.items()}
        if self.gait_phases:
            d["gait"] = {"phases": {n: p.to_data() for n, p in self.gait_phases.items()}}
        d["weights"] = asdict(self.weights)
        if self.ipopt:
            d["ipopt"] = dict(self.ipopt)
        return d

    def to_toml(self) -> str:
        """The canonical TOML text of :meth:`to_data` (keys sorted, floats exact; the robot
        file as an absolute path): stored with every solved entry, and parsed back by
        :func:`parse_spec` to an equal spec.
        """
        return f"# {self.name} (canonical form)\n" + dump_toml(self.to_data())

    @cached_property
    def _identity(self) -> str:
        data = self.to_data()
        del data["robot"]  # the robot counts by its files' contents (spec_hash)
        return json.dumps(data, sort_keys=True)

    @property
    def spec_hash(self) -> str:
        """SHA-256 of the canonical data (:meth:`to_data`, the robot path left out), of the
        robot file it names and the URDF that file names
        (:func:`~..model.robot.robot_files_digest`: their contents, wherever they are), and of
        the NLP formulation version (:data:`FORMULATION_VERSION`). Comments and the layout of
        the file it was read from do not change it.
        """
        h = hashlib.sha256(self._identity.encode())
        h.update(robot_files_digest(self.robot_path).encode())
        h.update(f"formulation {FORMULATION_VERSION}".encode())
        return h.hexdigest()

    def with_changes(self, **changes: Any) -> PrimitiveSpec:
        """A copy with fields replaced (a new value: its name, canonical data and hash are its
        own, e.g. ``with_changes(step_length=0.15)`` is the spec a file with
        ``step_length = 0.15`` gives). The end follows the start where the spec does not change
        it: ``step_length`` moves ``to_step_length`` too except for a transition (whose end is
        its own), ``track_width`` moves ``to_track_width`` too except for a side step. The old
        keywords (``start_yaw``, ``end_yaw``, ``end_step_length``, ``end_track_width``) still
        work, with a :class:`DeprecationWarning`.
        """
        changes = renamed_keywords(changes, _RENAMED_FIELDS, "PrimitiveSpec.with_changes")
        # a non-transition's end is its start (__post_init__); one made a transition here
        # starts as L -> L
        if (
            "step_length" in changes
            and "to_step_length" not in changes
            and self.kind is not PrimitiveKind.TRANSITION
        ):
            changes["to_step_length"] = changes["step_length"]
        if "track_width" in changes and "to_track_width" not in changes and not self.is_side_step:
            changes["to_track_width"] = changes["track_width"]
        return replace(self, **changes)

    def mirrored(self) -> PrimitiveSpec:
        """The specification of the mirror image: the other foot, the yaws negated, an explicit
        name mirrored (:func:`~..motion.mirror.mirror_name`).
        """
        name = self.explicit_name
        return self.with_changes(
            swing=self.swing.other, from_yaw=-self.from_yaw, to_yaw=-self.to_yaw,
            explicit_name=None if name is None else mirror_name(name),
        )  # fmt: skip

    # -- derived fields ---------------------------------------------------------------------
    def gait_phase(self, name: str) -> PhaseSpec:
        """The discretisation of cycle phase ``name`` of the gait this spec joins."""
        return self.gait_phases.get(name) or self.phases[name]

    @property
    def is_side_step(self) -> bool:
        """Whether the track width changes (``to_track_width`` differs from ``track_width``)."""
        return self.to_track_width != self.track_width

    @property
    def is_turning(self) -> bool:
        """Whether the feet are turned or the track width changes (not a straight primitive)."""
        return bool(self.from_yaw or self.to_yaw or self.is_side_step)

    @property
    def is_turn_closing(self) -> bool:
        """A moving transition from a turned lift-off join to a straight one: its start is free
        (its start state *defines* the turned join, :mod:`.cycle`).
        """
        return (
            self.moving and self.kind is PrimitiveKind.TRANSITION
            and bool(self.from_yaw) and not self.to_yaw
        )  # fmt: skip

    @property
    def free_ends(self) -> tuple[bool, bool]:
        """Whether the start and the end are free (not pinned to a flag's state): a cycle's
        both (its periodicity ties them), a turn closing's start (it defines its turned join).
        """
        cycle = self.kind is PrimitiveKind.CYCLE
        return cycle or self.is_turn_closing, cycle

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
        stairs = ""
        if self.tread is not None:
            a, b = self.from_rise, self.to_rise
            stairs = f"_z{b:+.3f}" if a == b else f"_z{a:+.3f}_to_z{b:+.3f}"
        if self.step_over is not None:
            x, depth, height = self.step_over
            stairs = f"_over{height:.3f}x{depth:.3f}_at{x:+.4f}"
        if self.slope:
            stairs = f"_slope{self.slope:+.1f}"
        if self.crease is not None:
            a, b = self.from_pitch, self.to_pitch
            pitch = f"_pitch{b:+.1f}" if a == b else f"_pitch{a:+.1f}_to_pitch{b:+.1f}"
            stairs = f"_slope{self.slope:+.1f}{pitch}"
        if self.kind is PrimitiveKind.ZMP_SHIFT:
            tail = f"_yaw{self.to_yaw:+.1f}" if self.to_yaw else ""
            return f"zmp_shift_to_{self.front.value}_L{self.step_length:.3f}{tail}{stairs}"
        if self.kind in (PrimitiveKind.START, PrimitiveKind.STOP):
            tail = f"_yaw{self.from_yaw:+.1f}" if self.from_yaw else ""
            return f"{self.kind.value}_{self.swing.value}_L{self.step_length:.3f}{tail}{stairs}"
        tail = ""
        if self.from_yaw or self.to_yaw:
            tail += f"_yaw{self.from_yaw:+.1f}_to_yaw{self.to_yaw:+.1f}"
        if self.to_track_width != self.track_width:
            tail += f"_w{self.track_width:.3f}_to_w{self.to_track_width:.3f}"
        tail += stairs
        if self.kind is PrimitiveKind.TRANSITION:
            L = f"L{self.step_length:.3f}_to_L{self.to_step_length:.3f}"
            return f"transition_{self.swing.value}_{L}{tail}"
        return f"step_{self.swing.value}_L{self.step_length:.3f}{tail}"

    # -- the names before "one word per concept" (one release, then removed) -------------------
    start_yaw = renamed_attribute("from_yaw")
    end_yaw = renamed_attribute("to_yaw")
    to_length = renamed_attribute("to_step_length")
    end_step_length = renamed_attribute(
        "to_step_length",
        lambda s: s.to_step_length if s.kind is PrimitiveKind.TRANSITION else None,
    )
    end_track_width = renamed_attribute(
        "to_track_width", lambda s: s.to_track_width if s.is_side_step else None
    )

    @property
    def front(self) -> Side:
        """The foot in front at the end: a ZMP shift's front foot (its file's ``front``; the
        weight moves onto it and it does not swing), a step's swing foot (it lands in front).
        The attribute both are stored in is ``swing``, the word of every other kind.
        """
        return self.swing

    @property
    def stance(self) -> Side:
        """The stance foot (the kinematic tree is rooted at its sole): the supporting foot of a
        step, the initially loaded (rear) foot of a ZMP shift.
        """
        return self.swing.other

    @property
    def on_terrain(self) -> bool:
        """Stairs, a box stepped over or a slope: the NLP has the terrain's rows (the swing's
        clearance over the edges, the foot's top corners, the base tilt, gravity as a
        parameter) and the primitive stores its ground
        (:attr:`~..motion.primitive.Primitive.terrain`).
        """
        return (
            self.tread is not None or self.step_over is not None or self.slope != 0.0
            or self.crease is not None
        )  # fmt: skip

    @property
    def stance_slope(self) -> float:
        """[deg] the slope of the stance sole's plane: ``slope`` (the rear sole's at the start),
        plus ``from_pitch`` where the stance sole is the front one across a crease (a step or a
        transition's stance foot is in front at the start).
        """
        front = self.kind is not PrimitiveKind.ZMP_SHIFT
        return self.slope + (self.from_pitch if front else 0.0)

    def phase_names(self) -> tuple[str, ...]:
        """The phases of this spec's primitive, in order."""
        return phase_names(self.kind, self.moving, self.join)

    # -- the specs that define moving joins ---------------------------------------------------
    def cycle_spec(self, step_length: float | None = None) -> PrimitiveSpec:
        """The cycle of the moving gait of ``step_length`` (default: this spec's) with this
        spec's cycle phases, robot, track width, clearance, margin, weights and options; its
        solution defines the gait's moving flags.
        """
        L = self.step_length if step_length is None else step_length
        return self._gait_spec(PrimitiveKind.CYCLE, self.swing, L, None)

    def turn_closing_spec(self, step_length: float, yaw: float) -> PrimitiveSpec:
        """The canonical (left-foot) closing of a turn while walking the gait of
        ``step_length`` with this spec's cycle phases, from the join whose front (stance) foot
        is turned by ``yaw`` [deg]: its solution defines that turned join.
        """
        return self._gait_spec(PrimitiveKind.TRANSITION, Side.LEFT, step_length, yaw)

    def right_half_spec(self) -> PrimitiveSpec:
        """The right half of this cycle's gait (a right-foot moving transition from the gait's
        lift-off join to itself, :func:`.cycle.right_half`).
        """
        return self._gait_spec(PrimitiveKind.TRANSITION, Side.RIGHT, self.step_length, None)

    def _gait_spec(
        self, kind: PrimitiveKind, swing: Side, L: float, yaw: float | None
    ) -> PrimitiveSpec:
        """A spec of the gait of ``L`` with this spec's gait phases, robot, track width,
        clearance, margin, weights and options, and nothing else of it (no yaw, side step or
        name: every spec of the family names the same gait): its cycle, or a moving transition
        from its lift-off join (turned by ``yaw`` [deg]) to its straight one.
        """
        return self.with_changes(
            kind=kind, swing=swing, step_length=L, moving=True, join=None,
            to_step_length=L, to_track_width=self.track_width,
            from_yaw=yaw or 0.0, to_yaw=0.0, explicit_name=None,
            phases={n: self.gait_phase(n) for n in CYCLE_PHASES}, gait_phases={},
        )  # fmt: skip


# ---------------------------------------------------------------------------------------------
# specification files
# ---------------------------------------------------------------------------------------------
def load_spec(path: str | Path) -> PrimitiveSpec:
    """Parse and validate a primitive specification file."""
    return parse_spec(read_text(path, "specification file"), Path(path))


def parse_spec(text: str, path: str | Path) -> PrimitiveSpec:
    """Parse and validate specification ``text``; ``path`` names it in errors and anchors the
    relative robot path.
    """
    path = Path(path)
    return spec_from_data(parse_toml(text, path), path)


def spec_from_data(data: dict[str, Any], path: str | Path) -> PrimitiveSpec:
    """The spec of the table of a specification file (:data:`SPEC_FIELDS`), validated: one
    :class:`~..errors.SpecError` naming ``path``, the field and the reason.
    """
    path = Path(path)
    F = SPEC_FIELDS
    check_keys(path, data, F)
    kind, moving, join = _kind(path, data)
    robot = F["robot"].read(path, data)
    robot_path = (path.parent / robot) if not Path(robot).is_absolute() else Path(robot)
    if not robot_path.is_file():
        raise SpecError(path, "robot", f"robot file not found: {robot_path}")
    swing = _side(path, data, kind)
    step_length, end_length = _lengths(path, data, kind)
    track = F["track_width"].read(path, data)
    from_yaw, to_yaw, to_track = read_turning(path, data, kind, moving, track)
    tread, from_rise, to_rise = read_stairs(path, data, kind, moving, step_length, end_length)
    step_over = read_step_over(path, data, kind, moving, step_length, tread)
    slope = read_slope(path, data, kind, moving, tread, step_over)
    crease, from_pitch, to_pitch = read_crease(path, data, kind, moving, tread, step_over)
    weights = read_table(path, F["weights"].read(path, data), WEIGHT_FIELDS, "weights")
    return PrimitiveSpec(
        path=path,
        robot_path=robot_path,
        swing=Side(swing),
        step_length=step_length,
        to_step_length=end_length,  # None (= step_length) except for a transition
        kind=kind,
        moving=moving,
        join=join,
        track_width=track,
        clearance=F["clearance"].read(path, data),
        zmp_margin=F["zmp_margin"].read(path, data),
        swing_height=F["swing_height"].read(path, data),
        phases=_phases(path, data, kind, moving, join),
        weights=Weights(**weights),
        ipopt=F["ipopt"].read(path, data),
        from_yaw=from_yaw,
        to_yaw=to_yaw,
        to_track_width=to_track,
        explicit_name=F["name"].read(path, data),
        gait_phases=_gait_phases(path, data.get("gait"), moving),
        tread=tread,
        from_rise=from_rise,
        to_rise=to_rise,
        step_over=step_over,
        slope=slope,
        crease=crease,
        from_pitch=from_pitch,
        to_pitch=to_pitch,
    )


def _kind(path: Path, data: dict[str, Any]) -> tuple[PrimitiveKind, bool, Join | None]:
    """``kind``, ``moving`` and ``join``, checked against each other."""
    F = SPEC_FIELDS
    kind = PrimitiveKind(F["kind"].read(path, data))
    moving = F["moving"].read(path, data, default=kind is PrimitiveKind.CYCLE)
    if kind is PrimitiveKind.CYCLE and not moving:
        raise SpecError(path, "moving", "a cycle is always moving")
    if moving and kind not in MOVING_PHASES_OF:
        raise SpecError(
            path,
            "moving",
            f"a moving {kind.value} is the part of a solved cycle: give kind = 'cycle' "
            f"(moving kinds: {', '.join(k.value for k in MOVING_PHASES_OF)})",
        )
    stop = moving and kind is PrimitiveKind.STOP
    if "join" in data and not stop:
        raise SpecError(path, "join", "only a moving stop names the join it starts from")
    if not moving and kind not in PHASES_OF:
        raise SpecError(
            path,
            "kind",
            f"kind {kind.value!r} is not implemented yet "
            f"(implemented: {', '.join(k.value for k in PHASES_OF)})",
        )
    return kind, moving, Join(F["join"].read(path, data)) if stop else None


def _side(path: Path, data: dict[str, Any], kind: PrimitiveKind) -> str:
    """The foot: ``front`` of a ZMP shift, ``swing`` of every other kind."""
    side_field = "front" if kind is PrimitiveKind.ZMP_SHIFT else "swing"
    wrong = "swing" if kind is PrimitiveKind.ZMP_SHIFT else "front"
    if wrong in data:  # a foot named twice: the boundary flags would be ambiguous
        raise SpecError(
            path,
            wrong,
            f"conflicts with kind {kind.value!r}, whose foot is given by {side_field!r}",
        )
    return SPEC_FIELDS[side_field].read(path, data)


def _lengths(path: Path, data: dict[str, Any], kind: PrimitiveKind) -> tuple[float, float | None]:
    """``step_length`` (None), or a transition's ``from_step_length`` and ``to_step_length``."""
    transition = kind is PrimitiveKind.TRANSITION
    wrong = ("step_length",) if transition else ("from_step_length", "to_step_length")
    for key in wrong:
        if key in data:
            raise SpecError(
                path, key, f"conflicts with kind {kind.value!r} (not one of its fields)"
            )
    F = SPEC_FIELDS
    if transition:
        a, b = F["from_step_length"].read(path, data), F["to_step_length"].read(path, data)
        nonzero_step_length(path, "from_step_length", a)
        nonzero_step_length(path, "to_step_length", b)
        if (a < 0) != (b < 0):
            raise SpecError(
                path, "to_step_length",
                f"{b} walks the other way than from_step_length = {a}: a transition keeps its "
                "direction (stop, then start the other way)",
            )  # fmt: skip
        return a, b
    L = F["step_length"].read(path, data)
    nonzero_step_length(path, "step_length", L)
    return L, None


def nonzero_step_length(path: str | Path, key: str, length: float) -> None:
    """A step length is forward (> 0) or backward (< 0), at least :data:`MIN_STEP` long (a
    specification's, and each of a library file's lists).
    """
    if abs(length) < MIN_STEP:
        raise SpecError(
            path, key, f"{length} is too short: |step length| >= {MIN_STEP} m (< 0 walks back)"
        )


def _phases(
    path: Path, data: dict[str, Any], kind: PrimitiveKind, moving: bool, join: Join | None
) -> dict[str, PhaseSpec]:
    """``[phases.<name>]``: the kind's phases (a moving one's with the cycle's, and
    ``stand_shift`` optional).
    """
    names = tuple(dict.fromkeys((CYCLE_PHASES if moving else ()) + phase_names(kind, moving, join)))
    optional = ("stand_shift",) if moving and "stand_shift" not in names else ()
    ph = data.get("phases")
    if not isinstance(ph, dict):
        raise SpecError(path, "phases", f"missing table with {', '.join(names)}")
    phases: dict[str, PhaseSpec] = {}
    for name in names + tuple(n for n in optional if n in ph):
        shift = name in ("shift", "stand_shift") or kind is PrimitiveKind.ZMP_SHIFT
        min_degree = MIN_DEGREE + 1 if shift and not moving else MIN_DEGREE
        phases[name] = phase_spec(path, f"phases.{name}", ph.get(name), min_degree)
    for name in ph:
        if name not in names + optional:
            raise SpecError(path, f"phases.{name}", f"unknown phase (allowed: {names + optional})")
    return phases


def phase_spec(path: Path, fld: str, table: Any, min_degree: int = MIN_DEGREE) -> PhaseSpec:
    """One phase table ``fld`` (``[phases.<name>]``, ``[gait.phases.<name>]`` or a library
    file's) by :data:`PHASE_FIELDS`, the degree at least ``min_degree`` (6 for the shift of a
    static ZMP shift, start or stop: its rest ends and the free-CoM shift need one more).
    """
    if not isinstance(table, dict):
        raise SpecError(path, fld, "missing table (duration, degree, samples)")
    check_keys(path, table, PHASE_FIELDS, fld)
    F, prefix = PHASE_FIELDS, f"{fld}."
    return PhaseSpec(
        duration=F["duration"].read(path, table, prefix),
        degree=F["degree"].read(path, table, prefix, lo=min_degree),
        samples=F["samples"].read(path, table, prefix),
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
        out[name] = phase_spec(path, f"gait.phases.{name}", t, MIN_DEGREE)
    return out
