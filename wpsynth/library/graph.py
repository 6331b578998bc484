"""The flag graph of a primitive library: flags (boundary posture classes) as nodes, stored
primitives as edges (start flag -> end flag); two primitives may follow each other exactly when
the end flag of one is the start flag of the other (report §4.2.1).

**Advance.** Every primitive moves at most one foot (its non-stance foot). From the flags alone
the forward position of that foot relative to the stance foot is known at both ends (``+dx`` when
it is the front foot, ``-dx`` when it is the rear one, ``0`` at ``stand``), so its forward
displacement is ``advance = x_end - x_start`` (a step of length L: ``L/2 - (-L/2) = L``; a start
or stop: ``L/2``; a ZMP shift: 0).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from ..errors import PlanningError
from ..model.robot import Side
from ..model.terrain import SwingProfile
from ..motion.flags import (
    RESOLUTION,
    Flag,
    MovingFlag,
    PostureFlag,
    Weight,
    is_moving,
    is_straight,
    parse_flag,
)
from ..motion.flags import advance as flag_advance
from .database import PrimitiveDatabase, PrimitiveEntry


def advance(entry: PrimitiveEntry) -> float:
    """Forward displacement [m] of the foot that primitive ``entry`` moves (see module doc)."""
    return flag_advance(entry.start_flag, entry.end_flag, entry.stance)


def gait_length(flag: Flag) -> float | None:
    """Step length L [m] of the cyclic gait a double-support flag belongs to (2 dx)."""
    return None if flag.front is None else 2.0 * flag.dx


FAMILIES = ("static", "moving")


def in_family(entry: PrimitiveEntry | Edge, family: str | None) -> bool:
    """Whether a primitive belongs to ``family`` (None: every primitive): a moving one names
    a moving flag at one end at least; a static one names none.
    """
    if family is None:
        return True
    if family not in FAMILIES:
        raise PlanningError(f"unknown family {family!r} (have: {', '.join(FAMILIES)})")
    edge = entry if isinstance(entry, Edge) else Edge.of(entry)
    moving = is_moving(edge.start) or is_moving(edge.end)
    return moving if family == "moving" else not moving


def gait_speeds(graph: FlagGraph) -> dict[float, float]:
    """Step length L [m] -> average forward speed [m/s] of each moving gait of ``graph`` over
    its periodic part: a cycle (one step and its shift, period T) moves the feet by L/2 on
    average, so ``v = L / (2 T)``.
    """
    out = {}
    for f in graph.flags:
        p = parse_flag(f)
        if isinstance(p, MovingFlag):
            out[round(p.step_length, 4)] = p.step_length / (2.0 * p.period)
    return dict(sorted(out.items()))


@dataclass(frozen=True)
class Edge:
    """A primitive as an edge of the flag graph."""

    name: str
    kind: str
    start: str
    end: str
    stance: Side
    advance: float  # [m]
    energy: float  # [J]
    duration: float  # [s]
    terrain: SwingProfile | None = None  # the ground it was made for (stairs, a box)

    @classmethod
    def of(cls, e: PrimitiveEntry) -> Edge:
        """The edge of a stored primitive."""
        return cls(
            e.name, e.kind, e.start_flag, e.end_flag, e.stance, advance(e),
            e.mechanical_energy, e.duration, e.terrain,
        )  # fmt: skip

    @property
    def level(self) -> bool:
        """Walks on level ground: neither flag names a height (``dz``, stairs) or a slope and it
        was made for no terrain (a box stepped over has flat flags); the planners of flat
        ground use only these edges, the terrain planners the others too.
        """
        return self.terrain is None and self.stair is None and self.slope == 0.0 and not self.crease

    @property
    def slope(self) -> float:
        """[deg] the slope both feet stand on (its flags name it, :mod:`~..motion.flags`; 0 on
        level ground and for the moving family).
        """
        return float(getattr(parse_flag(self.start), "slope", 0.0))

    @property
    def stair(self) -> tuple[float, float] | None:
        """``(rise, tread)`` [m] of a stair edge: the height ``dz`` and lead ``dx`` of the first
        of its flags that names a height without a pitch (rounded to 0.1 mm), else None.
        """
        for f in (parse_flag(self.start), parse_flag(self.end)):
            if getattr(f, "dz", 0.0) != 0.0 and getattr(f, "pitch", 0.0) == 0.0:
                return round(f.dz, 4), round(f.dx, 4)
        return None

    @property
    def crease(self) -> bool:
        """At a crease between two planes: one of its flags names a pitch."""
        return any(getattr(parse_flag(f), "pitch", 0.0) for f in (self.start, self.end))

    @property
    def step_over(self) -> tuple[float, float, float] | None:
        """``(x, depth, height)`` of the box it steps over (centre ahead of its stance sole,
        :func:`~wpsynth.model.terrain.step_over_x`), else None.
        """
        t = self.terrain
        if t is None or not t.obstacle:
            return None
        a, b = t.edges
        return 0.5 * (a + b), b - a, t.heights[1]

    @property
    def straight(self) -> bool:
        """Walks straight ahead: both flags have parallel feet and one track width (no turning
        or side step); the straight-walk planners use only these edges.
        """
        a, b = parse_flag(self.start), parse_flag(self.end)
        return is_straight(a) and is_straight(b) and a.track_width == b.track_width

    @property
    def direction(self) -> int:
        """+1 for an edge that walks forward, -1 backward, 0 for one of both directions: by its
        advance, else (no foot moves) by its flags: a backward gait's moving flags have a
        negative ``dx``, and a static ZMP shift serves the direction whose next step it
        prepares (the weight onto the front foot: forward; onto the rear foot: backward).
        """
        if abs(self.advance) > 0.5 * RESOLUTION:
            return 1 if self.advance > 0 else -1
        a, b = parse_flag(self.start), parse_flag(self.end)
        for f in (a, b):
            if isinstance(f, MovingFlag):
                return -1 if f.dx < 0 else 1
        if a.weight is Weight.REAR and b.weight is Weight.FRONT:
            return 1
        if a.weight is Weight.FRONT and b.weight is Weight.REAR:
            return -1
        return 0


class FlagGraph:
    """The flag graph of a set of primitives (see the module docstring).

    Attributes
    ----------
    edges: Every primitive, by name.
    out_edges: Flag -> primitives starting there.
    in_edges: Flag -> primitives ending there.
    """

    def __init__(self, entries: Iterable[PrimitiveEntry | Edge]) -> None:
        self.edges: dict[str, Edge] = {}
        self.out_edges: dict[str, list[Edge]] = defaultdict(list)
        self.in_edges: dict[str, list[Edge]] = defaultdict(list)
        for e in entries:
            edge = e if isinstance(e, Edge) else Edge.of(e)
            self.edges[e.name] = edge
            self.out_edges[edge.start].append(edge)
            self.in_edges[edge.end].append(edge)
        for lst in (*self.out_edges.values(), *self.in_edges.values()):
            lst.sort(key=lambda x: x.name)
        self._one_way: dict[int, FlagGraph] = {}
        self._level: FlagGraph | None = None

    @classmethod
    def from_database(cls, db: PrimitiveDatabase, family: str | None = None) -> FlagGraph:
        """The flag graph of the primitives stored in ``db``: every one, or one family
        (``"static"``: those between static postures, the report's stop-after-every-primitive
        walk; ``"moving"``: those that join the cyclic gaits, with their starts and stops).
        """
        return cls(e for e in (db.entry(n) for n in db.names()) if in_family(e, family))

    def families(self) -> list[str]:
        """The families present (``static``, ``moving``)."""
        out = []
        for fam in ("static", "moving"):
            if any(in_family(e, fam) for e in self.edges.values()):
                out.append(fam)
        return out

    def restricted(self, family: str) -> FlagGraph:
        """The graph of one family's edges."""
        return FlagGraph(e for e in self.edges.values() if in_family(e, family))

    def level(self) -> FlagGraph:
        """The graph of the edges on level ground (:attr:`Edge.level`); the graph itself when
        it has no stairs, and one graph per graph (the goal search caches per graph).
        """
        if self._level is None:
            kept = [e for e in self.edges.values() if e.level]
            self._level = self if len(kept) == len(self.edges) else FlagGraph(kept)
        return self._level

    def on_slope(self, slope: float) -> FlagGraph:
        """The graph of the edges on the slope of ``slope`` [deg] (within 0.005 deg,
        :attr:`Edge.slope`); :meth:`level` for 0.
        """
        if slope == 0.0:
            return self.level()
        return FlagGraph(e for e in self.edges.values() if abs(e.slope - slope) < 0.005)

    def slopes(self) -> tuple[float, ...]:
        """The slope angles [deg] the graph's edges stand on (0 excluded), increasing."""
        return tuple(sorted({round(e.slope, 2) for e in self.edges.values() if e.slope}))

    def straight(self) -> FlagGraph:
        """The graph of the edges that walk straight ahead (:attr:`Edge.straight`)."""
        return FlagGraph(e for e in self.edges.values() if e.straight)

    def directed(self, sign: float) -> FlagGraph:
        """The graph of the edges of one direction (:attr:`Edge.direction`), forward
        (``sign`` > 0) or backward, and of those that serve both; the graph itself when none
        walks the other way. One graph per direction and graph, so what the planners cache
        per graph (the goal search's macro edges) is built once.
        """
        s = 1 if sign > 0 else -1
        if s not in self._one_way:
            kept = [e for e in self.edges.values() if e.direction in (0, s)]
            self._one_way[s] = self if len(kept) == len(self.edges) else FlagGraph(kept)
        return self._one_way[s]

    @property
    def flags(self) -> list[str]:
        """Every flag (node), sorted."""
        return sorted(set(self.out_edges) | set(self.in_edges))

    def stand_flags(self) -> list[str]:
        """The ``stand`` flags of the graph."""
        return [f for f in self.flags if parse_flag(f).is_stand]

    def successors(self, name: str) -> list[Edge]:
        """Primitives that may follow primitive ``name`` (start flag = its end flag)."""
        if name not in self.edges:
            raise PlanningError(f"no primitive {name!r} in the flag graph")
        return list(self.out_edges.get(self.edges[name].end, []))

    def predecessors(self, name: str) -> list[Edge]:
        """Primitives that may precede primitive ``name``."""
        if name not in self.edges:
            raise PlanningError(f"no primitive {name!r} in the flag graph")
        return list(self.in_edges.get(self.edges[name].start, []))

    def filter(
        self, kind: str | None = None, start: str | None = None, end: str | None = None
    ) -> list[Edge]:
        """Primitives of a kind and/or with a given start or end flag."""
        return [
            e
            for e in self.edges.values()
            if (kind is None or e.kind == kind)
            and (start is None or e.start == start)
            and (end is None or e.end == end)
        ]

    def lengths(self) -> list[float]:
        """Step lengths [m] of the gaits present (from the double-support flags)."""
        out = set()
        for f in self.flags:
            L = gait_length(parse_flag(f))
            if L is not None:
                out.add(round(L, 4))
        return sorted(out)


def flag_entry(
    name: str,
    kind: str,
    stance: Side,
    start: PostureFlag,
    end: PostureFlag,
    energy: float,
    duration: float = 1.0,
) -> PrimitiveEntry:
    """A primitive known by its flags only (no trajectory): for planning what-ifs and tests."""
    return PrimitiveEntry(
        name=name,
        kind=kind,
        start_flag=str(start),
        end_flag=str(end),
        stance=stance,
        duration=duration,
        mechanical_energy=energy,
        min_zmp_margin=float("nan"),
        solver_status="",
        iterations=-1,
        spec_hash="",
        mirrored_from=None,
        verified=False,
        positive_work=float("nan"),
        cost_of_transport=float("nan"),
        solve_time=float("nan"),
        build_time=float("nan"),
        phase_names=(),
        phase_times=(0.0, duration),
    )


STATIC_DURATIONS = {"start": 2.2, "stop": 2.2, "step": 1.2, "transition": 1.2, "zmp_shift": 1.6}
"""Durations [s] of the default TULip static primitives per kind (``problems/tulip/library.toml``:
a swing of 0.3 + 0.6 + 0.3 s, a ZMP shift of 1.6 s, a start or stop adds a 1.0 s shift)."""


def flags_only_library(
    lengths: Sequence[float],
    track_width: float = 0.16,
    transitions: bool = True,
    energy=None,
    *,
    duration=None,
    turns: Sequence[float] = (),
    turn_length: float = 0.20,
    side_steps: Sequence[float] = (),
    side_length: float = 0.10,
) -> list[PrimitiveEntry]:
    """Entries shaped like the default library, both feet: start, ZMP shift, step and stop at
    every length (a negative one walks backwards) and transitions between neighbouring lengths
    of one direction. ``energy(kind, L, L2=None)``
    gives each one's energy [J] (default ``1 + L``, transitions 0.3 J more); ``duration(kind)``
    each one's duration [s] (default 1 s; :data:`STATIC_DURATIONS` is the real library's).

    With ``turns`` (relative yaws [deg] > 0) at step length ``turn_length`` (one of ``lengths``)
    and per foot ``s`` (a left turn opens with the left foot, a right turn with the right one):
    an opening step of ``s`` from the gait posture with the other foot in front carrying the
    weight, landing turned by ``+-psi`` (``yaw=+-psi`` on the end flag), its ZMP shift, and the
    closing step of the other foot that lands parallel again (a ``turn_length`` step). With
    ``side_steps`` (lateral displacements [m] > 0) at ``side_length``: a widening step of ``s``
    that lands ``d`` further out (end flag ``w + d``), its ZMP shift, and the narrowing step of
    the other foot back to ``w`` (the walk moves ``d`` towards ``s``). Their energies are the
    straight step's times ``1 + |psi| / 100`` and ``1 + d / 0.1``.
    """
    energy = energy or (
        lambda kind, L, L2=None: 1.0 + abs(L) + (0.3 if kind == "transition" else 0)
    )
    duration = duration or (lambda kind: 1.0)
    stand = PostureFlag(track_width)

    def ds(front: Side, L: float, weight: Weight, w: float = track_width, yaw: float = 0.0):
        # a negative (backward) L names the posture as its primitives do (PostureFlag.placed)
        return PostureFlag.placed(w, front, L / 2, weight, yaw)

    def entry(name: str, kind: str, stance: Side, a: PostureFlag, b: PostureFlag, en: float):
        return flag_entry(name, kind, stance, a, b, en, duration(kind))

    def pair(s: Side, words: tuple[str, str, str], tag: str, L: float, extra: float, **moved):
        """The two steps and the shift between them of a turn or side move: the ``s`` foot
        lands at the ``moved`` flag change, the other foot brings it back.
        """
        o = s.other
        apart = (ds(s, L, Weight.REAR, **moved), ds(s, L, Weight.FRONT, **moved))
        e = energy("step", L) * (1 + extra)
        a, b, c = (f"{w}_{s.value}_{tag}" for w in words)
        return [
            entry(a, "step", o, ds(o, L, Weight.FRONT), apart[0], e),
            entry(b, "zmp_shift", s, *apart, energy("zmp_shift", L)),
            entry(c, "step", s, apart[1], ds(o, L, Weight.REAR), e),
        ]

    out = []
    for s in Side:
        o = s.other
        for i, L in enumerate(lengths):
            rear, front = ds(o, L, Weight.REAR), ds(o, L, Weight.FRONT)
            # start (stance s): o makes the half step, ending in front with the weight rear, on s
            out.append(entry(f"start_{o.value}_{L}", "start", s, stand, rear, energy("start", L)))
            e_shift = energy("zmp_shift", L)
            out.append(entry(f"shift_to_{o.value}_{L}", "zmp_shift", o, rear, front, e_shift))
            # from o in front carrying the weight: s steps past it, or comes beside it
            out.append(
                entry(f"step_{s.value}_{L}", "step", o, front, ds(s, L, Weight.REAR),
                      energy("step", L))
            )  # fmt: skip
            out.append(entry(f"stop_{s.value}_{L}", "stop", o, front, stand, energy("stop", L)))
            for j in (i - 1, i + 1) if transitions else ():
                if 0 <= j < len(lengths) and (lengths[j] < 0) == (L < 0):
                    L2 = lengths[j]
                    out.append(
                        entry(
                            f"transition_{s.value}_{L}_to_{L2}", "transition", o, front,
                            ds(s, L2, Weight.REAR), energy("transition", L, L2),
                        )
                    )  # fmt: skip

        for psi in turns:
            words = ("turn_open", "turn_shift", "turn_close")
            yaw = s.lateral_sign * abs(psi)
            out += pair(s, words, f"{abs(psi):g}", turn_length, abs(psi) / 100, yaw=yaw)
        for d in side_steps:
            words = ("side_widen", "side_shift", "side_narrow")
            w2 = track_width + abs(d)
            out += pair(s, words, f"{abs(d):g}", side_length, abs(d) / 0.1, w=w2)
    return out
