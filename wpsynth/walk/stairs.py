"""Planning a straight walk through a scene with stairs and boxes to step over (issue 26, report
§4.2.1: "walk on stairs ... step over objects ... using three dimensional information about the
walking trail").

**Boxes stepped over** (:func:`_over`): a flat stretch to the first foot over's posture, its
stance foot where the library's box lies at the scene's (within the primitive's tolerance),
then both steps over with the ZMP shifts between.

**The walking line.** The walk goes straight along the heading of its start pose, from the
scene's ``[start]`` to its ``[goal]`` (which must lie on that line, heading the same way). Under
each foot's track (``y = +-w/2`` in the start frame, the whole sole width) the scene's boxes give
a ground profile along the line (:func:`ground_profile`): flat stretches at heights, joined by
risers. Boxes turned against the heading are refused.

**Flights.** Consecutive risers of one signed height ``h``, one tread ``T`` apart, are a flight
(:func:`flights`): the library must hold stair primitives of that riser and tread
(:func:`stair_terrain`). A flight is climbed (or descended) foot over foot, each sole centred on
its tread (:mod:`wpsynth.model.terrain`): an *entry* transition from a flat gait posture puts the
rear foot on the first tread, stair steps each put the rear foot two treads on, with the ZMP
shift at every stair posture between, and an *exit* transition brings the rear foot onto the
level above the last riser, a flat gait's half step ahead.

**Flat stretches.** Before a flight the walk must reach the entry's posture with its front
(stance) foot centred on the virtual tread before the first riser, within
:data:`~wpsynth.model.terrain.EDGE_TOLERANCE`. The flat primitives' dynamic programme over the
advance (:class:`~.planner.AdvanceProgramme`, from ``stand`` or continued from the posture an exit
left) finds the cheapest sequence whose front foot lands in that window; the last stretch ends
standing at the goal's distance (the closest the library reaches, reported).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..errors import PlanningError
from ..library.graph import FlagGraph
from ..model.terrain import EDGE_TOLERANCE
from ..motion.flags import RESOLUTION, Weight, parse_flag
from .planner import (
    W_COUNT,
    AdvanceProgramme,
    Plan,
    advance_units,
    macro_edges,
    make_plan,
    standing_flag,
    zero_closure,
)

#: [m] risers and treads of the scene and the library that differ by at most this are the same
MATCH = 1e-3


@dataclass(frozen=True)
class Flight:
    """Risers of one height one tread apart along the walking line.

    Attributes
    ----------
    edges: Distance of each riser from the start along the heading [m], increasing.
    rise: Height of each riser [m] (< 0: down).
    tread: Distance between consecutive risers [m] (NaN where there is one riser).
    """

    edges: tuple[float, ...]
    rise: float
    tread: float


def _box_interval(box, start: tuple[float, float, float], y: float) -> tuple[float, float] | None:
    """The stretch ``[a, b]`` along the walking line at lateral offset ``y`` (start frame) that
    ``box`` covers, or None; a box turned against the heading is refused.
    """
    x0, y0, yaw0 = start
    turn = (box.yaw - yaw0 + 90.0) % 180.0 - 90.0
    if abs(turn) > 0.5 and abs(abs(turn) - 90.0) > 0.5:
        raise PlanningError(
            f"a box at {box.center} is turned by {turn:.1f} deg to the walk's heading: stairs "
            "are climbed square to their risers"
        )
    c, s = math.cos(math.radians(yaw0)), math.sin(math.radians(yaw0))
    dx, dy = box.center[0] - x0, box.center[1] - y0
    u, v = c * dx + s * dy, -s * dx + c * dy  # centre in the start frame
    depth, width = (box.size[0], box.size[1]) if abs(turn) <= 0.5 else (box.size[1], box.size[0])
    if abs(y - v) > 0.5 * width + 1e-9:
        return None
    return u - 0.5 * depth, u + 0.5 * depth


def ground_profile(scene, start, y: float) -> list[tuple[float, float, float]]:
    """The ground along the walking line at lateral offset ``y``: ``(a, b, height)`` stretches
    covering ``(-inf, inf)`` in order (the highest box over each, the floor elsewhere).
    """
    spans = [(iv, b.height) for b in scene.boxes if (iv := _box_interval(b, start, y))]
    cuts = sorted({-math.inf, math.inf, *(x for (a, b), _ in spans for x in (a, b))})
    out: list[tuple[float, float, float]] = []
    for a, b in zip(cuts, cuts[1:], strict=False):
        mid = a + 1.0 if math.isinf(a) else b - 1.0 if math.isinf(b) else 0.5 * (a + b)
        h = max([hh for (p, q), hh in spans if p - 1e-9 <= mid <= q + 1e-9] or [0.0])
        if out and abs(out[-1][2] - h) <= MATCH:
            out[-1] = (out[-1][0], b, out[-1][2])
        else:
            out.append((a, b, h))
    return out


def flights(profile: list[tuple[float, float, float]]) -> list[Flight]:
    """The flights of a ground profile (module docstring): consecutive risers of one height,
    the stretches between them of one length.
    """
    risers = [(p1[1], p2[2] - p1[2]) for p1, p2 in zip(profile, profile[1:], strict=False)]
    out: list[Flight] = []
    i = 0
    while i < len(risers):
        x, h = risers[i]
        edges = [x]
        tread = math.nan
        j = i + 1
        while j < len(risers) and abs(risers[j][1] - h) <= MATCH:
            gap = risers[j][0] - edges[-1]
            if math.isnan(tread):
                tread = gap
            if abs(gap - tread) > MATCH:
                break
            edges.append(risers[j][0])
            j += 1
        out.append(Flight(tuple(edges), round(h, 4), tread))
        i = j
    return out


def stair_terrain(graph: FlagGraph) -> tuple[tuple[float, float], ...]:
    """The (signed riser, tread) pairs the stair primitives of ``graph`` climb."""
    return tuple(sorted({g for e in graph.edges.values() if (g := e.stair)}))


def step_over_terrain(graph: FlagGraph) -> tuple[tuple[float, float], ...]:
    """The (height, depth) of the boxes the steps over of ``graph`` step over."""
    return tuple(
        sorted(
            {(round(o[2], 4), round(o[1], 4)) for e in graph.edges.values() if (o := e.step_over)}
        )
    )


def _step_overs(scene, start, w: float) -> list[tuple[float, float, float]]:
    """``(a, b, height)`` of each step-over of ``scene`` along the walking line, which must
    span both feet's tracks (``w`` apart).
    """
    out = []
    for i, box in enumerate(scene.step_overs):
        spans = [_box_interval(box, start, y) for y in (-0.5 * w, 0.5 * w)]
        if spans[0] is None and spans[1] is None:
            continue
        if spans[0] is None or spans[1] is None:
            raise PlanningError(
                f"step_over[{i}] lies under one foot's track only: a box stepped over spans "
                "the path (both feet step over it)"
            )
        out.append((*spans[0], box.height))
    return sorted(out)


def _front_x(sum_x: float, flag: str) -> float:
    """Forward position of the front foot from the sum of both feet's positions."""
    p = parse_flag(flag)
    return 0.5 * (sum_x + (p.dx if p.front is not None else 0.0))


class _FlatStretch:
    """The flat primitives' dynamic programme from one flag (:class:`.planner.AdvanceProgramme`)."""

    def __init__(self, flat: FlagGraph, start: str, stand: str, U: int) -> None:
        self.quantum, adv = advance_units(flat)
        flags = flat.flags
        self.flags = flags
        idx = {f: i for i, f in enumerate(flags)}
        c = {n: e.energy + W_COUNT for n, e in flat.edges.items()}
        closure = zero_closure(flat, adv, c)
        macros = macro_edges(flat, adv, c, closure, stand, idx, None)
        self.M = AdvanceProgramme(macros, idx[stand], len(flags), idx[start])
        self.stand = stand
        self.cost, self.back = self.M.costs(U)

    def to_window(
        self, sum0: float, targets: dict[str, float], tol: float = EDGE_TOLERANCE
    ) -> tuple[list[str], str]:
        """The cheapest sequence ending at one of ``targets`` (flag -> wanted front-foot
        position) with the front foot within ``tol`` of it; ``sum0``: the sum of both feet's
        positions at the start.
        """
        best = None
        for f, want in targets.items():
            if f not in self.flags:
                continue
            j = self.flags.index(f)
            for u in np.flatnonzero(np.isfinite(self.cost[:, j])):
                x = _front_x(sum0 + u * self.quantum, f)
                if abs(x - want) <= tol + 1e-9:
                    key = (self.cost[u, j] + 10.0 * abs(x - want), int(u), j)
                    if best is None or key < best:
                        best = key
        if best is None:
            return [], ""
        _, u, j = best
        return self.M.trace_to(self.back, u, j), self.flags[j]

    def to_stand(self, sum0: float, sum_goal: float) -> list[str]:
        """The sequence ending standing with both feet nearest ``sum_goal / 2``."""
        target = (sum_goal - sum0) / self.quantum
        u, j = self.M.best_end(self.cost, target, self.stand)
        seq = list(self.M.macros[j][4])
        return self.M.trace_to(self.back, u - int(self.M.k[j]), int(self.M.src[j])) + seq


def _follow(graph: FlagGraph, flag: str, want) -> str:
    """The one edge out of ``flag`` whose end flag satisfies ``want`` (least energy)."""
    cands = [e for e in graph.out_edges.get(flag, []) if want(parse_flag(e.end))]
    if not cands:
        raise PlanningError(f"the library has no stair primitive out of {flag}")
    return min(cands, key=lambda e: e.energy).name


def plan_stairs(
    graph: FlagGraph,
    scene,
    start: tuple[float, float, float],
    goal: tuple[float, float, float],
    foot,
) -> Plan:
    """Plan the straight walk of ``scene`` from ``start`` to ``goal`` (``(x, y, yaw [deg])``,
    world) over its stairs (module docstring); ``foot``: the robot's sole geometry (where a
    sole's centre is, to centre it on a tread).
    """
    from ..model.robot import Side

    centre = float(foot.vertices(Side.LEFT).mean(axis=0)[0])
    t0 = time.perf_counter()
    c, s = math.cos(math.radians(start[2])), math.sin(math.radians(start[2]))
    gx, gy = goal[0] - start[0], goal[1] - start[1]
    along, across = c * gx + s * gy, -s * gx + c * gy
    turn = (goal[2] - start[2] + 180.0) % 360.0 - 180.0
    if abs(across) > 0.01 or abs(turn) > 0.5 or along <= 0:
        raise PlanningError(
            f"a walk over stairs goes straight ahead: the goal is {across:+.3f} m aside and "
            f"turned {turn:+.1f} deg from the start's heading ({along:+.3f} m ahead)"
        )
    straight = graph.straight().directed(1.0)
    stand = standing_flag(straight, None)
    w = parse_flag(stand).track_width
    profiles = [ground_profile(scene, start, y) for y in (-0.5 * w, 0.5 * w)]
    if profiles[0] != profiles[1]:
        raise PlanningError("the stairs differ under the two feet: the boxes must span the track")
    have = stair_terrain(straight)
    fl = flights(profiles[0])
    overs = _step_overs(scene, start, w)
    flat = straight.level()
    span = 2.0 * (along + 1.0)
    U = int(math.ceil(span / advance_units(flat)[0])) + 1
    seq: list[str] = []
    flag, sum_x = stand, 0.0  # both feet at the start's position
    notes: list[str] = []
    features = sorted([(f.edges[0], k, f) for k, f in enumerate(fl)]
                      + [(o[0], k, o) for k, o in enumerate(overs)],
                      key=lambda t: t[0])  # fmt: skip
    for _, k, f in features:
        if not isinstance(f, Flight):
            seq, flag, sum_x = _over(straight, flat, (seq, flag, sum_x), f, k, U)
            continue
        key = next(((h, t) for h, t in have if abs(h - f.rise) <= MATCH
                    and (len(f.edges) == 1 or abs(t - f.tread) <= MATCH)), None)  # fmt: skip
        if key is None:
            near = ", ".join(f"{h:+.3f} m / {t:.3f} m" for h, t in have) or "none"
            n = len(f.edges)
            what = (
                f"{n} risers of {f.rise:+.3f} m, treads {f.tread:.3f} m"
                if n > 1
                else (f"a riser of {f.rise:+.3f} m")
            )
            raise PlanningError(
                f"flight {k} ({what}, at {f.edges[0]:.3f} m along the walk) has no stair "
                f"primitives in this library (riser / tread: {near})"
            )
        rise, T = key
        seq, flag, sum_x = _flight(straight, flat, (seq, flag, sum_x), f, (rise, T, centre), U)
    dp = _FlatStretch(flat, flag, stand, U)
    seq += dp.to_stand(sum_x, 2.0 * along)
    plan = make_plan(straight, seq, along, time.perf_counter() - t0)  # its distance: the flags'
    if abs(plan.distance - along) > 0.5 * RESOLUTION:
        notes.append(
            f"the goal {along:.4f} m ahead cannot be reached exactly; the walk stands "
            f"{plan.distance:.4f} m ahead"
        )
    plan.notes += notes
    plan.goal = tuple(float(v) for v in goal)
    ax, ay = start[0] + c * plan.distance, start[1] + s * plan.distance
    plan.achieved = (ax, ay, float(start[2]))
    return plan


def _over(straight, flat, at_start, box: tuple[float, float, float], k: int, U: int):
    """The walk up to the box ``box`` = ``(a, b, height)`` (along the walking line) and over it,
    from ``at_start`` = ``(seq, flag, sum_x)`` (as :func:`_flight`): a flat stretch to the
    first foot over's posture with its stance (front) foot where the library's step puts the
    box at the box's centre (within the step's tolerance, less half the depth the library's box
    has to spare), the first foot over, the ZMP shift, the second foot over, the shift onto its
    front foot; the same triple after it.
    """
    seq, flag, sum_x = at_start
    a, b, height = box
    depth, centre = b - a, 0.5 * (a + b)
    stand = standing_flag(straight, None)
    firsts = [e for e in straight.edges.values() if (o := e.step_over) and o[0] > 0
              and o[2] >= height - MATCH and o[1] >= depth - MATCH]  # fmt: skip
    if not firsts:
        have = ", ".join(f"{h:.3f} x {d:.3f} m" for h, d in step_over_terrain(straight))
        raise PlanningError(
            f"step_over[{k}] ({height:.3f} x {depth:.3f} m, height x depth, at {centre:.3f} m "
            f"along the walk) has no step over it in this library (it steps over: "
            f"{have or 'none'})"
        )
    dp = _FlatStretch(flat, flag, stand, U)
    best = None
    for e in firsts:
        x, d, _ = e.step_over
        tol = e.terrain.tolerance + 0.5 * (d - depth)
        path, at = dp.to_window(sum_x, {e.start: centre - x}, tol)
        if at and (best is None or e.energy < best[0].energy):
            best = (e, path)
    if best is None:
        raise PlanningError(
            f"no flat walk puts a foot where a step over step_over[{k}] at {centre:.3f} m "
            "starts (within its tolerance)"
        )
    first, path = best
    names = [first.name]
    flag = first.end
    names.append(_follow(straight, flag, lambda p: p.weight is Weight.FRONT and p.dz == 0.0))
    flag = straight.edges[names[-1]].end
    o1 = first.step_over
    seconds = [e for e in straight.out_edges.get(flag, []) if (o := e.step_over) and o[0] < 0
               and abs(o[1] - o1[1]) <= MATCH and abs(o[2] - o1[2]) <= MATCH]  # fmt: skip
    if not seconds:
        raise PlanningError(f"the library has no second step over after {first.name}")
    names.append(min(seconds, key=lambda e: e.energy).name)
    flag = straight.edges[names[-1]].end
    names.append(_follow(straight, flag, lambda p: p.dz == 0.0 and p.weight is Weight.FRONT))
    flag = straight.edges[names[-1]].end
    sum_x += sum(straight.edges[n].advance for n in path + names)
    return seq + path + names, flag, sum_x


def _flight(straight, flat, at_start, f: Flight, stairs, U: int):
    """The walk up to the flight ``f``, over it and off it, from ``at_start`` = ``(seq, flag,
    sum_x)`` (the names so far, the flag reached, the sum of both feet's positions [m]) with the
    library's stairs ``(rise, tread, sole centre offset)``; the same triple after it.
    """
    seq, flag, sum_x = at_start
    rise, T, centre = stairs
    stand = standing_flag(straight, None)
    # the entry's stance (front) foot centred on the virtual tread before the first riser
    entries = {}
    for n, e in straight.edges.items():
        a, b = parse_flag(e.start), parse_flag(e.end)
        if a.front is not None and a.dz == 0.0 and getattr(b, "dz", 0.0) == rise \
                and abs(b.dx - T) <= MATCH and a.weight is Weight.FRONT:  # fmt: skip
            entries[e.start] = n
    if not entries:
        raise PlanningError(f"no entry onto {rise:+.3f} m stairs from flat ground in the library")
    want = f.edges[0] - T + (0.5 * T - centre)
    dp = _FlatStretch(flat, flag, stand, U)
    path, at = dp.to_window(sum_x, dict.fromkeys(entries, want))
    if not at:
        raise PlanningError(
            f"no flat walk puts a foot within {1e3 * EDGE_TOLERANCE:.0f} mm of {want:.3f} m, "
            f"the entry of the flight at {f.edges[0]:.3f} m"
        )
    seq = seq + path
    sum_x += sum(straight.edges[n].advance for n in path)
    flag = at
    n_risers = len(f.edges)
    names = [entries[flag]]
    flag = straight.edges[names[-1]].end
    for i in range(n_risers):
        names.append(_follow(straight, flag, lambda p: p.weight is Weight.FRONT and p.dz == rise))
        flag = straight.edges[names[-1]].end
        last = i == n_risers - 1
        if last:
            names.append(_follow(straight, flag, lambda p: p.dz == 0.0 and p.weight is Weight.REAR))
        else:
            names.append(
                _follow(straight, flag, lambda p: p.dz == rise and p.weight is Weight.REAR)
            )
        flag = straight.edges[names[-1]].end
    # the shift onto the front foot after the exit
    names.append(_follow(straight, flag, lambda p: p.dz == 0.0 and p.weight is Weight.FRONT))
    flag = straight.edges[names[-1]].end
    sum_x += sum(straight.edges[n].advance for n in names)
    return seq + names, flag, sum_x
