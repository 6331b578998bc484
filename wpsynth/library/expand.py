"""A library file becomes specifications: ``library.toml`` (and a folder's ``moving.toml`` and
``turning.toml``) expanded into the left-foot specs of a robot's library (the right-foot ones
are their mirror images, :meth:`~..synthesis.spec.PrimitiveSpec.mirrored`).

Every spec is built by the spec's constructor from one template spec of the file (robot, track
width, clearance, ZMP margin, weights): no text is generated and parsed again. The library
file's fields are read by the declarations that specification files use
(:data:`~..synthesis.spec.SPEC_FIELDS`, :data:`~..synthesis.spec.PHASE_FIELDS`,
:data:`~..synthesis.spec.WEIGHT_FIELDS`) and its own (:data:`LIBRARY_FIELDS`,
:data:`MOVING_FIELDS`, :data:`TURNING_FIELDS`, :data:`MOVING_TURNING_FIELDS`), so a bad value is
one error naming the library file and its field. Unknown fields are errors in every table.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from ..errors import SpecError
from ..model.fields import Field, fields_by_key, read_table, read_toml
from ..model.robot import Side
from ..model.robot_file import parse_robot_file
from ..model.terrain import crease_offset, step_over_x
from ..motion.flags import Join
from ..motion.primitive import PrimitiveKind
from ..synthesis.spec import (
    CYCLE_PHASES,
    MAX_SLOPE,
    MAX_TURN,
    MIN_DEGREE,
    SPEC_FIELDS,
    WEIGHT_FIELDS,
    PhaseSpec,
    PrimitiveSpec,
    Weights,
    load_spec,
    nonzero_step_length,
    phase_spec,
)

__all__ = [
    "LIBRARY_FIELDS",
    "MOVING_FIELDS",
    "MOVING_PHASES",
    "MOVING_TURNING_FIELDS",
    "STAIRS_FIELDS",
    "STATIC_PHASES",
    "TURNING_FIELDS",
    "expand_library",
    "folder_specs",
]

_KINDS = tuple(k.value for k in PrimitiveKind)
#: signed, as a spec's ``step_length``: negative lengths walk backwards (no transition joins a
#: forward and a backward length; a walk changes direction through ``stand``)
_LENGTHS = Field("step_lengths", list, "step lengths (< 0: backwards) [m]", -2.0, 2.0)
#: The top-level fields of a library file.
LIBRARY_FIELDS = fields_by_key(
    SPEC_FIELDS["robot"],
    replace(_LENGTHS, doc="step lengths of the static family [m]", default=None),
    Field("kinds", list, "the static kinds", items=str, choices=_KINDS, default=list(_KINDS)),
    SPEC_FIELDS["track_width"],
    SPEC_FIELDS["clearance"],
    SPEC_FIELDS["zmp_margin"],
    SPEC_FIELDS["swing_height"],
    Field("phases", dict, "the static family's phase tables", default={}),
    SPEC_FIELDS["weights"],
    Field("moving", dict, "the moving family", default=None),
    Field("turning", dict, "turning and side steps (static family)", default=None),
    Field("stairs", dict, "stairs up and down (static family)", default=None),
    Field("step_over", dict, "stepping over boxes (static family)", default=None),
    Field("slopes", dict, "walking up and down slopes (static family)", default=None),
    Field("creases", dict, "steps between the floor and a slope (static family)", default=None),
)
#: A library file's ``[phases]`` tables: name -> the degree its phase needs at least (the
#: shift of a static ZMP shift, start or stop: one more, :func:`~..synthesis.spec.phase_spec`).
STATIC_PHASES = {
    "pre_swing": MIN_DEGREE,
    "swing": MIN_DEGREE,
    "post_swing": MIN_DEGREE,
    "zmp_shift": MIN_DEGREE + 1,  # the ``shift`` of a ZMP shift between two steps
    "stand_shift": MIN_DEGREE + 1,  # the ``shift`` of a start and a stop
}
_STEP = ("pre_swing", "swing", "post_swing")
#: The phases of the moving family (``[moving.phases.<name>]``, every one needed).
MOVING_PHASES = ("pre_swing", "swing", "post_swing", "shift", "stand_shift")
#: ``[moving]``.
MOVING_FIELDS = fields_by_key(
    _LENGTHS,
    Field("phases", dict, f"one table per phase: {', '.join(MOVING_PHASES)}", default={}),
    Field("start", dict, "the starts' own phase tables ([moving.start.phases])", default={}),
    Field("ipopt", dict, "Ipopt options of the moving family", default={}),
    Field("turning", dict, "turns while walking", default=None),
)
_YAWS = Field("yaws", list, "heading changes per pair of steps [deg]", 0.0, MAX_TURN, True, [])
_SIDE_LENGTH = replace(SPEC_FIELDS["step_length"], key="side_step_length", default=None)
#: ``[turning]``: turning and side steps of the static family.
TURNING_FIELDS = fields_by_key(
    replace(SPEC_FIELDS["step_length"], doc="step length of the turning steps [m]", default=0.2),
    _YAWS,
    replace(_SIDE_LENGTH, doc="step length of the side steps [m] (default: step_length)"),
    Field("side_steps", list, "lateral moves per pair of steps [m]", 0.0, 0.5, True, []),
)
#: ``[stairs]``: stair primitives of the static family (:func:`_stairs`).
STAIRS_FIELDS = fields_by_key(
    replace(SPEC_FIELDS["tread"], default=None, lo_open=True),
    Field("risers", list, "riser heights, each climbed and descended [m]", 0.0, 0.5, True),
    replace(
        SPEC_FIELDS["step_length"],
        key="flat_step_length",
        doc="the flat gait a flight is entered from and left to [m]",
    ),  # fmt: skip
    Field("phases", dict, "phase tables: pre_swing, swing, post_swing, zmp_shift", default={}),
)
#: ``[step_over]``: boxes stepped over (static family).
STEP_OVER_FIELDS = fields_by_key(
    replace(SPEC_FIELDS["step_over_depth"], default=None),
    Field("heights", list, "the heights of the boxes stepped over [m]", 0.0, 0.5, True),
    replace(SPEC_FIELDS["step_length"], doc="the steps over the box [m]"),
    replace(
        SPEC_FIELDS["step_length"],
        key="flat_step_length",
        doc="the flat gait the steps over are entered from and left to [m]",
    ),  # fmt: skip
    Field("phases", dict, "phase tables: pre_swing, swing, post_swing", default={}),
)
#: ``[slopes]``: the static family on inclined planes (:func:`_slopes`).
SLOPES_FIELDS = fields_by_key(
    Field("angles", list, "slope angles [deg] (> 0: up, < 0: down)", -MAX_SLOPE, MAX_SLOPE),
    replace(_LENGTHS, doc="step lengths on the slopes [m]", default=None),
    Field("phases", dict, "phase tables (default: the static family's)", default={}),
)
#: ``[creases]``: the steps between the floor and a slope (:func:`_creases`).
CREASES_FIELDS = fields_by_key(
    Field("angles", list, "slopes walked onto and off [deg] (> 0: up)", -MAX_SLOPE, MAX_SLOPE),
    replace(SPEC_FIELDS["step_length"], doc="the step across a crease [m]"),
    replace(SPEC_FIELDS["step_length"], key="flat_step_length", doc="the floor's gait [m]"),
    replace(SPEC_FIELDS["step_length"], key="slope_step_length", doc="the slopes' gait [m]"),
    Field("phases", dict, "phase tables: pre_swing, swing, post_swing, zmp_shift", default={}),
)
#: ``[moving.turning]``: turns while walking.
MOVING_TURNING_FIELDS = fields_by_key(
    replace(SPEC_FIELDS["step_length"], doc="a gait of moving.step_lengths [m]"),
    _YAWS,
)


def folder_specs(folder: str | Path) -> list[PrimitiveSpec]:
    """The specifications a robot folder defines: ``library.toml``, else its ``*.toml``
    specifications, the backward walking of its ``backward.toml``, the stairs of its
    ``stairs.toml`` and the slopes of its ``slopes.toml`` (library files), the moving
    family of its ``moving.toml`` (a library file with only the
    common fields and a ``[moving]`` table) and the turning steps of its ``turning.toml`` (the
    common fields, the step and ZMP-shift phases and a ``[turning]`` table).
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise SpecError(folder, "<folder>", "not a directory")
    lib = folder / "library.toml"
    if lib.is_file():
        return expand_library(lib)
    # library files beside the explicit specs
    families = ("moving.toml", "turning.toml", "backward.toml", "stairs.toml", "slopes.toml")
    specs = [
        load_spec(f)
        for f in sorted(folder.glob("*.toml"))
        if f.name not in ("robot.toml", *families)
    ]
    for name in families:
        if (folder / name).is_file():
            specs += expand_library(folder / name)
    if not specs:
        raise SpecError(folder, "<folder>", "no primitive specifications (*.toml) found")
    return specs


def expand_library(path: str | Path) -> list[PrimitiveSpec]:
    """The left-foot specifications that a ``library.toml`` describes (rights are mirrored), in
    the order: per step length of the static family its step, ZMP shift, start and stop;
    its transitions; the moving family; the turning steps.
    """
    path = Path(path)
    data = read_table(path, read_toml(path, "library file"), LIBRARY_FIELDS)
    lengths = data["step_lengths"]
    # a moving family or turning steps alone (moving.toml, turning.toml beside explicit specs)
    only_family = lengths is None and any(
        data[k] is not None
        for k in ("moving", "turning", "stairs", "step_over", "slopes", "creases")
    )
    if only_family:
        lengths = []
    elif not lengths:
        raise SpecError(path, "step_lengths", "expected a non-empty list of step lengths [m]")
    _nonzero_lengths(path, "step_lengths", lengths)
    needed = tuple(STATIC_PHASES)
    if only_family:
        needed = ("pre_swing", "swing", "post_swing", "zmp_shift") if data["turning"] else ()
    ph = _phase_tables(path, data["phases"], "phases", STATIC_PHASES, needed)
    robot = Path(data["robot"])
    base = PrimitiveSpec(
        path=path,
        robot_path=robot if robot.is_absolute() else path.parent / robot,
        swing=Side.LEFT,
        step_length=1.0,  # every spec below sets its own
        track_width=data["track_width"],
        clearance=data["clearance"],
        zmp_margin=data["zmp_margin"],
        swing_height=data["swing_height"],
        phases={},
        weights=Weights(**read_table(path, data["weights"], WEIGHT_FIELDS, "weights")),
    )
    if not base.robot_path.is_file():
        raise SpecError(path, "robot", f"robot file not found: {base.robot_path}")
    step = {n: ph[n] for n in _STEP if n in ph}
    specs: list[PrimitiveSpec] = []
    K = PrimitiveKind
    for L in lengths:
        if "step" in data["kinds"]:
            specs.append(base.with_changes(step_length=L, phases=step))
        if "zmp_shift" in data["kinds"]:
            shift = {"shift": ph["zmp_shift"]}
            specs.append(base.with_changes(kind=K.ZMP_SHIFT, step_length=L, phases=shift))
        for kind in (K.START, K.STOP):
            if kind.value in data["kinds"]:
                phases = {"shift": ph["stand_shift"], **step}
                specs.append(base.with_changes(kind=kind, step_length=L, phases=phases))
    if "transition" in data["kinds"]:
        specs += _transitions(base.with_changes(phases=step), lengths)
    specs += _moving(path, data["moving"], base)
    if data["turning"] is not None:
        specs += _turning(path, data["turning"], base, step, ph.get("zmp_shift"))
    if data["stairs"] is not None:
        specs += _stairs(path, data["stairs"], base, lengths)
    if data["step_over"] is not None:
        specs += _step_over(path, data["step_over"], base, lengths, ph.get("zmp_shift"))
    if data["slopes"] is not None:
        specs += _slopes(path, data["slopes"], base, lengths, ph)
    if data["creases"] is not None:
        specs += _creases(path, data["creases"], base)
    return specs


def _creases(path: Path, table: dict[str, Any], base: PrimitiveSpec) -> list[PrimitiveSpec]:
    """The steps between the floor and each slope of a ``library.toml`` (its ``[creases]``
    table; left-foot specs; :mod:`wpsynth.synthesis.crease`). Per angle, onto the slope from
    the floor (its crease is the plane's pitch ``a``) and off it onto the floor (``-a``): the
    *entry* from the gait behind the crease onto it (the feet ``step_length / 2`` apart along
    their planes, the crease midway between the rear toe and the front heel,
    :func:`~wpsynth.model.terrain.crease_offset`), the ZMP shift across it, and the *exit*
    into the gait beyond it. Every boundary posture is statically stable.
    """
    t = read_table(path, table, CREASES_FIELDS, "creases")
    angles = t["angles"]
    if not angles or any(a == 0.0 for a in angles):
        raise SpecError(path, "creases.angles", f"{angles}: a non-empty list of non-zero angles")
    Lc, Lf, Ls = t["step_length"], t["flat_step_length"], t["slope_step_length"]
    for key, L in (("step_length", Lc), ("flat_step_length", Lf), ("slope_step_length", Ls)):
        if L <= 0:
            raise SpecError(path, f"creases.{key}", f"{L}: a forward step length [m]")
    allowed = {k: v for k, v in STATIC_PHASES.items() if k != "stand_shift"}
    ph = _phase_tables(path, t["phases"], "creases.phases", allowed, tuple(allowed))
    foot = parse_robot_file(base.robot_path).foot
    crease = round(crease_offset(foot.toe, foot.heel, Lc / 2.0), 6)
    step = base.with_changes(phases={n: ph[n] for n in _STEP}, crease=crease)
    K = PrimitiveKind
    out = []
    for a in angles:
        for slope, pitch, before, after in ((0.0, a, Lf, Ls), (a, -a, Ls, Lf)):
            body = step.with_changes(slope=slope)
            out += [
                body.with_changes(kind=K.TRANSITION, step_length=before, to_step_length=Lc,
                                  to_pitch=pitch),
                body.with_changes(kind=K.ZMP_SHIFT, step_length=Lc, phases={"shift":
                                  ph["zmp_shift"]}, from_pitch=pitch, to_pitch=pitch),
                body.with_changes(kind=K.TRANSITION, step_length=Lc, to_step_length=after,
                                  from_pitch=pitch),
            ]  # fmt: skip
    return out


def _slopes(
    path: Path, table: dict[str, Any], base: PrimitiveSpec, lengths, flat: dict[str, PhaseSpec]
) -> list[PrimitiveSpec]:
    """The static family on each slope of a ``library.toml`` (its ``[slopes]`` table; left-foot
    specs): per angle and step length the step, the ZMP shift, the start and the stop, and the
    transitions between neighbouring lengths, with both soles on the slope's plane (the flags
    name it, :mod:`wpsynth.motion.flags`). A positive angle walks up, a negative one down.
    """
    t = read_table(path, table, SLOPES_FIELDS, "slopes")
    angles = t["angles"]
    if not angles or any(a == 0.0 for a in angles):
        raise SpecError(path, "slopes.angles", f"{angles}: a non-empty list of non-zero angles")
    Ls = t["step_lengths"] if t["step_lengths"] is not None else lengths
    if not Ls or any(L <= 0 for L in Ls):
        raise SpecError(path, "slopes.step_lengths", f"{Ls}: forward step lengths [m]")
    ph = dict(flat)
    ph.update(_phase_tables(path, t["phases"], "slopes.phases", STATIC_PHASES, ()))
    missing = [k for k in STATIC_PHASES if k not in ph]
    if missing:
        raise SpecError(path, f"slopes.phases.{missing[0]}", "missing table (and no static one)")
    step = {n: ph[n] for n in _STEP}
    K = PrimitiveKind
    out = []
    for angle in angles:
        body = base.with_changes(slope=angle, phases=step)
        for L in Ls:
            out += [
                body.with_changes(step_length=L),
                body.with_changes(kind=K.ZMP_SHIFT, step_length=L,
                                  phases={"shift": ph["zmp_shift"]}),
                body.with_changes(kind=K.START, step_length=L,
                                  phases={"shift": ph["stand_shift"], **step}),
                body.with_changes(kind=K.STOP, step_length=L,
                                  phases={"shift": ph["stand_shift"], **step}),
            ]  # fmt: skip
        out += _transitions(body, sorted(Ls))
    return out


def _stairs(path: Path, table: dict[str, Any], base: PrimitiveSpec, lengths) -> list[PrimitiveSpec]:
    """The stair primitives of a ``library.toml`` (its ``[stairs]`` table; left-foot specs).

    Per riser ``h`` and direction (up ``+h``, down ``-h``) with treads ``T``: the *entry*
    transition from the flat gait of ``flat_step_length`` onto the first tread, the stair
    *step* (length ``2 T``: the feet one tread apart), the ZMP shift between two treads, and
    the *exit* transition off the last tread onto the level beyond, back into the flat gait.
    Every boundary posture is statically stable: the robot may stop on any tread.
    """
    t = read_table(path, table, STAIRS_FIELDS, "stairs")
    if t["tread"] is None:
        raise SpecError(path, "stairs.tread", "missing: the tread length [m]")
    if not t["risers"]:
        raise SpecError(path, "stairs.risers", "expected a non-empty list of riser heights [m]")
    Lf = t["flat_step_length"]
    if Lf <= 0 or (lengths and Lf not in lengths):  # a family file beside explicit specs: any
        raise SpecError(
            path, "stairs.flat_step_length",
            f"{Lf}: a forward length of step_lengths (the gait the flights join)",
        )  # fmt: skip
    allowed = {k: v for k, v in STATIC_PHASES.items() if k != "stand_shift"}
    ph = _phase_tables(path, t["phases"], "stairs.phases", allowed, tuple(allowed))
    T = t["tread"]
    step = base.with_changes(phases={n: ph[n] for n in _STEP}, tread=T)
    K = PrimitiveKind
    out = []
    for h in t["risers"]:
        for rise in (h, -h):
            out += [
                step.with_changes(kind=K.TRANSITION, step_length=Lf, to_step_length=2 * T,
                                  to_rise=rise),
                step.with_changes(step_length=2 * T, from_rise=rise, to_rise=rise),
                step.with_changes(kind=K.ZMP_SHIFT, step_length=2 * T, phases={"shift":
                                  ph["zmp_shift"]}, from_rise=rise, to_rise=rise),
                step.with_changes(kind=K.TRANSITION, step_length=2 * T, to_step_length=Lf,
                                  from_rise=rise),
            ]  # fmt: skip
    return out


def _step_over(
    path: Path, table: dict[str, Any], base: PrimitiveSpec, lengths, shift: PhaseSpec | None
) -> list[PrimitiveSpec]:
    """The steps over boxes of a ``library.toml`` (its ``[step_over]`` table; left-foot specs).

    The box lies across the path, so both feet step over it: from the flat gait of
    ``flat_step_length`` a flat *transition* to the steps over's ``step_length`` (and its ZMP
    shift, unless the static family has that length), the *first* foot over (the box ahead of
    the stance foot) and the *second* (the box behind it), each box centred in the room between
    the soles (:func:`~wpsynth.model.terrain.step_over_x`), and the transition back. Every
    boundary posture is a flat statically stable one: the robot may stop astride the box.
    """
    t = read_table(path, table, STEP_OVER_FIELDS, "step_over")
    depth = t["step_over_depth"]
    if depth is None:
        raise SpecError(path, "step_over.step_over_depth", "missing: the boxes' depth [m]")
    if not t["heights"]:
        raise SpecError(path, "step_over.heights", "expected a non-empty list of heights [m]")
    Lf, Ls = t["flat_step_length"], t["step_length"]
    for key, L in (("flat_step_length", Lf), ("step_length", Ls)):
        if L <= 0:
            raise SpecError(path, f"step_over.{key}", f"{L}: a forward step length [m]")
    if lengths and Lf not in lengths:
        raise SpecError(
            path, "step_over.flat_step_length", f"{Lf}: a length of step_lengths (the gait)"
        )  # fmt: skip
    allowed = {k: v for k, v in STATIC_PHASES.items() if k not in ("stand_shift", "zmp_shift")}
    ph = _phase_tables(path, t["phases"], "step_over.phases", allowed, tuple(allowed))
    foot = parse_robot_file(base.robot_path).foot
    step = base.with_changes(phases=ph)
    K = PrimitiveKind
    out = [step.with_changes(kind=K.TRANSITION, step_length=Lf, to_step_length=Ls)]
    if Ls not in lengths and shift is not None:
        out.append(step.with_changes(kind=K.ZMP_SHIFT, step_length=Ls, phases={"shift": shift}))
    for height in t["heights"]:
        for first in (True, False):
            x = round(step_over_x(foot.toe, foot.heel, Ls, first), 6)
            out.append(step.with_changes(step_length=Ls, step_over=(x, depth, height)))
    out.append(step.with_changes(kind=K.TRANSITION, step_length=Ls, to_step_length=Lf))
    return out


def _phase_tables(
    path: Path, table: dict[str, Any], name: str, allowed: dict[str, int], needed: tuple
) -> dict[str, PhaseSpec]:
    """The phase tables ``name.<phase>`` of a library file, each read by the spec's phase
    fields (``allowed``: phase -> least degree); every one of ``needed`` must be there.
    """
    for key in needed:
        if not isinstance(table.get(key), dict):
            raise SpecError(path, f"{name}.{key}", "missing table (duration, degree, samples)")
    out = {}
    for key, t in table.items():
        if key not in allowed:
            raise SpecError(path, f"{name}.{key}", f"unknown phase (allowed: {', '.join(allowed)})")
        out[key] = phase_spec(path, f"{name}.{key}", t, allowed[key])
    return out


def _nonzero_lengths(path: Path, name: str, lengths: list[float]) -> None:
    """Every length of a list forward or backward (:func:`~.spec.nonzero_step_length`)."""
    for i, L in enumerate(lengths):
        nonzero_step_length(path, f"{name}[{i}]", L)


def _transitions(body: PrimitiveSpec, lengths: list[float]) -> list[PrimitiveSpec]:
    """The left-foot transitions like ``body`` between neighbouring ``lengths`` of one
    direction (forward or backward), both ways.
    """
    return [
        body.with_changes(kind=PrimitiveKind.TRANSITION, step_length=L1, to_step_length=L2)
        for a, b in zip(lengths, lengths[1:], strict=False)
        if (a < 0) == (b < 0)
        for L1, L2 in ((a, b), (b, a))
    ]


def _turn_pair(body: PrimitiveSpec, psi: float) -> list[PrimitiveSpec]:
    """The left-foot opening (yaw 0 to +psi) and closing (-psi to 0) like ``body``."""
    return [body.with_changes(from_yaw=a, to_yaw=b) for a, b in ((0.0, psi), (-psi, 0.0))]


def _turning(
    path: Path, table: dict[str, Any], base: PrimitiveSpec, step: dict, zmp: PhaseSpec | None
) -> list[PrimitiveSpec]:
    """Turning and side steps of a ``library.toml`` (its ``[turning]`` table; static family).

    Per yaw psi (left-foot specifications; the mirror images turn the other way): the
    *opening* step, whose swing foot lands turned by +psi (a left turn starts with the left
    foot), the ZMP shift between the turned feet, and the *closing* step that brings the rear
    foot parallel again (as a left-foot step it closes a right turn, from yaw -psi; its mirror
    closes the left turn): two steps turn the robot by psi. Per lateral move d: a step that
    widens the track by d, the ZMP shift at the wide track, and a step that narrows it back (as
    a left-foot step from the wide track; its mirror follows the widening left step): the
    robot moves sideways by d per pair.
    """
    t = read_table(path, table, TURNING_FIELDS, "turning")
    if len(step) < len(_STEP) or zmp is None:
        raise SpecError(path, "phases", "turning needs phases.pre_swing/swing/post_swing/zmp_shift")
    L, Ls = t["step_length"], t["side_step_length"] or t["step_length"]
    steps = base.with_changes(step_length=L, phases=step)
    shifts = base.with_changes(kind=PrimitiveKind.ZMP_SHIFT, phases={"shift": zmp})
    out = []
    for psi in t["yaws"]:
        out += _turn_pair(steps, psi)
        out.append(shifts.with_changes(step_length=L, from_yaw=psi, to_yaw=psi))
    w = base.track_width
    width = SPEC_FIELDS["to_track_width"]
    for i, d in enumerate(t["side_steps"]):
        wide = width.check(path, f"turning.side_steps[{i}]", round(w + d, 4))
        out.append(steps.with_changes(step_length=Ls, to_track_width=wide))
        name = f"zmp_shift_to_left_L{Ls:.3f}_w{wide:.3f}"
        out.append(shifts.with_changes(step_length=Ls, track_width=wide, explicit_name=name))
        out.append(steps.with_changes(step_length=Ls, track_width=wide, to_track_width=w))
    return out


def _moving(path: Path, table: Any, base: PrimitiveSpec) -> list[PrimitiveSpec]:
    """The moving family of a ``library.toml`` (its ``[moving]`` table): per step length a
    cycle (stored as its moving step and ZMP shift), a start from ``stand``, a stop from each
    join (lift-off, touch-down); transitions between neighbouring lengths both ways.

    ``[moving.start.phases.<name>]`` gives the starts their own discretisation of a phase (e.g.
    a denser final double-support shift); they then name the gait's in their ``gait_phases``,
    so they join the same gaits as every other primitive.
    """
    if table is None:
        return []
    m = read_table(path, table, MOVING_FIELDS, "moving")
    lengths = m["step_lengths"]
    if not lengths:
        raise SpecError(path, "moving.step_lengths", "expected a non-empty list of lengths [m]")
    _nonzero_lengths(path, "moving.step_lengths", lengths)
    allowed = dict.fromkeys(MOVING_PHASES, MIN_DEGREE)
    ph = _phase_tables(path, m["phases"], "moving.phases", allowed, MOVING_PHASES)
    start = m["start"]
    if set(start) - {"phases"}:
        raise SpecError(path, "moving.start", "expected a table with a phases table")
    if not isinstance(start.get("phases", {}), dict):
        raise SpecError(path, "moving.start.phases", "expected a table of phases")
    own = _phase_tables(path, start.get("phases", {}), "moving.start.phases", allowed, ())
    head = base.with_changes(moving=True, phases=ph, ipopt=m["ipopt"])
    # the gait's own discretisation of the cycle phases the starts sample differently
    start_head = head.with_changes(
        kind=PrimitiveKind.START, phases={**ph, **own},
        gait_phases={n: ph[n] for n in CYCLE_PHASES if n in own},
    )  # fmt: skip
    K = PrimitiveKind
    out = []
    for L in lengths:
        out.append(head.with_changes(kind=K.CYCLE, step_length=L))
        out.append(start_head.with_changes(step_length=L))
        for join in (Join.LIFTOFF, Join.TOUCHDOWN):
            out.append(head.with_changes(kind=K.STOP, join=join, step_length=L))
    out += _transitions(head, lengths)
    out += _moving_turns(path, m["turning"], head, lengths)
    return out


def _moving_turns(
    path: Path, table: Any, head: PrimitiveSpec, lengths: list[float]
) -> list[PrimitiveSpec]:
    """Turns while walking (``[moving.turning]``: ``step_length`` of a gait of the family,
    ``yaws`` [deg]): per yaw the opening (the left foot lands turned) and the closing (as a
    left-foot step it closes a right turn, from yaw -psi; its mirror image closes the left
    turn; its start defines the turned join, so it is solved first), and a stop from the
    turned join (every moving flag stops within one step). Mirror images turn the other way.
    """
    if table is None:
        return []
    t = read_table(path, table, MOVING_TURNING_FIELDS, "moving.turning")
    L = t["step_length"]
    if not any(abs(L - x) < 1e-9 for x in lengths):
        raise SpecError(
            path, "moving.turning.step_length", f"{L} is not a gait of moving.step_lengths"
        )
    K = PrimitiveKind
    turn = head.with_changes(kind=K.TRANSITION, step_length=L, to_step_length=L)
    out = []
    for psi in t["yaws"]:
        out += _turn_pair(turn, psi)
        # the emergency stop from the turned join (as a left-foot stop: of a right turn)
        out.append(head.with_changes(kind=K.STOP, join=Join.LIFTOFF, step_length=L,
                                     from_yaw=-psi))  # fmt: skip
    return out
