"""Step-sequence planning over the flag graph of a primitive database (report §1.3, §4.2.1).

The **flag graph** (:mod:`..library.graph`) has the flags as nodes and the stored primitives
as edges, each with its *advance*, the forward displacement of the foot it moves. A walk from
``stand`` to ``stand`` moves both feet by the same amount, so the *distance* walked (forward
displacement of the feet from the first standing posture to the last) is half the sum of the
advances: with a start of L, k steps of L and a stop, ``D = (k + 1) L / 2``.

**Search.** The walk is planned as a shortest path over states (flag, accumulated advance).
Advances are integers in units of the greatest common divisor of all advances of the library
(at the flags' 0.1 mm resolution; 25 mm for the default TULip library), so the search is exact
and small. The cost is lexicographic:

1. the distance error ``|D_achieved - D|`` (the closest achievable distance wins, and is
   reported);
2. the deviation from the requested step length, ``sum |L_i - L_req|`` over the gait postures
   the walk passes through (L_i = twice the ``dx`` of the flag; transitions are used to change
   length only when the distance cannot be met otherwise);
3. the mechanical energy of the stored primitives (the tie-break among equals);
4. the number of primitives.

It is a dynamic programme over the advance. Primitives that move no foot (ZMP shifts) are
folded into *macro edges* (a foot-moving primitive followed by the cheapest chain of shifts to
each flag it can reach), so every edge of the programme advances; the states of a block of
``b`` consecutive advance values (``b`` = the smallest advance of an edge not leaving
``stand``) depend only on earlier ones and are computed together with numpy. Planning a
100-step walk takes a few milliseconds (``make bench``).

**Backwards.** A negative distance (or negative step lengths) walks backwards: the search runs
on the backward edges (:meth:`..library.graph.FlagGraph.directed`: those that move a foot back,
and the ZMP shifts that put the weight on the rear foot) with their advances negated, so the
same programme applies. Forward and backward primitives share their static postures
(:meth:`..motion.flags.PostureFlag.placed`); a walk keeps one direction from ``stand`` to
``stand`` (changing direction is a stop and a start the other way), so no edge of the other
direction is offered to it.

Both plan straight walks: edges that turn or change the track width (:attr:`..library.graph.
Edge.straight` false) are left out, so a library with turning and side steps plans the same
straight walks (:mod:`.goal` plans to a pose with them).

With an explicit list of step lengths the planner follows it instead: ``start`` with half the
first length, then per listed length a step (or the transition from the previous length), each
followed by its ZMP shift, and a ``stop``; where the library has no direct transition between two
listed lengths the route through intermediate lengths (fewest primitives) is taken and reported.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import PlanningError
from ..library.graph import Edge, FlagGraph, gait_length
from ..model.robot import Side
from ..motion.flags import RESOLUTION, Weight, parse_flag
from .obstacles import Obstacles


@dataclass(frozen=True)
class FootPose:
    """A planned foot placement: the world pose of a sole frame (gait world frame).

    Attributes
    ----------
    side: The foot.
    x, y: Position of the sole frame origin [m].
    yaw: Heading of the sole frame about z [rad].
    primitive: The primitive that placed it ('' for the initial feet).
    """

    side: Side
    x: float
    y: float
    yaw: float
    primitive: str = ""


@dataclass
class Plan:
    """A planned walk.

    Attributes
    ----------
    names: The primitive sequence.
    distance: Distance walked [m] (half the sum of the advances; to a goal: the straight-line
        displacement of the mid-frame).
    requested: The requested distance [m] (None for a list of step lengths).
    energy: Sum of the stored primitives' mechanical energies [J].
    duration: Sum of their durations [s].
    step_lengths: Gait step length [m] of each double-support posture the walk passes through.
    plan_time: Wall time of the search [s].
    notes: What the planner had to change (closest distance, inserted transitions, the
        nearest standing pose instead of the goal).
    goal: The requested final mid-frame ``(x [m], y [m], yaw [deg])`` (:func:`.goal.plan_goal`;
        None for straight walks).
    achieved: The planned final mid-frame, same units (None for straight walks).
    footsteps: World poses of the foot placements (initial soles first; goal plans only).
    expansions, generated: States the goal search expanded and generated.
    obstacles: The obstacles the walk was planned around (None: none).
    scene: The scene it was planned through (``wpsynth plan --scene``; None: none).
    """

    names: list[str]
    distance: float
    requested: float | None
    energy: float
    duration: float
    step_lengths: list[float]
    plan_time: float
    notes: list[str] = field(default_factory=list)
    goal: tuple[float, float, float] | None = None
    achieved: tuple[float, float, float] | None = None
    footsteps: list[FootPose] = field(default_factory=list)
    expansions: int = 0
    generated: int = 0
    obstacles: Obstacles | None = None
    scene: Any = None  # a .scene.Scene

    @property
    def goal_error(self) -> tuple[float, float] | None:
        """Position [m] and yaw [deg] errors of the achieved pose (None without a goal)."""
        if self.goal is None or self.achieved is None:
            return None
        dyaw = (self.achieved[2] - self.goal[2] + 180.0) % 360.0 - 180.0
        return (
            math.hypot(self.achieved[0] - self.goal[0], self.achieved[1] - self.goal[1]),
            abs(dyaw),
        )

    @property
    def n_steps(self) -> int:
        """Primitives that move a foot (start, steps, transitions, stop)."""
        return len([n for n in self.names if "zmp_shift" not in n])


def _moves_some_foot(graph: FlagGraph, sign: float) -> None:
    """One clear error when straight primitives walk, but none the way asked."""
    adv = [sign * e.advance for e in graph.edges.values()]
    if any(a < -0.5 * RESOLUTION for a in adv) and not any(a > 0.5 * RESOLUTION for a in adv):
        way = "forward" if sign > 0 else "backwards"
        raise PlanningError(f"no straight primitive of this library walks {way}")


def advance_units(graph: FlagGraph, sign: float = 1.0) -> tuple[float, dict[str, int]]:
    """Advance quantum [m] and each edge's advance (times ``sign``) in quanta."""
    raw = {n: int(round(sign * e.advance / RESOLUTION)) for n, e in graph.edges.items()}
    g = 0
    for v in raw.values():
        g = math.gcd(g, abs(v))
    g = g or 1
    return g * RESOLUTION, {n: v // g for n, v in raw.items()}


def _deviation(flag: str, L_req: float | None) -> float:
    if L_req is None:
        return 0.0
    L = gait_length(parse_flag(flag))  # a posture's is unsigned: compare magnitudes
    return 0.0 if L is None else abs(abs(L) - abs(L_req))


# cost weights of the lexicographic order: deviation [m] >> energy [J] >> primitive count
_W_DEV = 1e7
W_COUNT = 1e-6


def standing_flag(graph: FlagGraph, stand: str | None) -> str:
    """The standing flag a walk starts and ends at: ``stand``, else the library's only one (on
    level ground, where it also stands on slopes: their stand flags name them).
    """
    stands = graph.stand_flags()
    if not stands:
        raise PlanningError("the library has no 'stand' posture (no start or stop primitive)")
    if stand is None:
        level = [f for f in stands if parse_flag(f).slope == 0.0]
        if len(stands) > 1 and len(level) == 1:
            return level[0]
        if len(stands) > 1:
            raise PlanningError(f"several stand postures, choose one: {', '.join(stands)}")
        return stands[0]
    if stand not in stands:
        raise PlanningError(f"no stand posture {stand!r} (have: {', '.join(stands)})")
    return stand


def _on_slope(graph: FlagGraph, slope: float) -> FlagGraph:
    """The edges on ``slope`` [deg] (:meth:`~..library.graph.FlagGraph.on_slope`), or one
    :class:`~..errors.PlanningError` naming the slopes the library has.
    """
    out = graph.on_slope(slope)
    if slope != 0.0 and not out.edges:
        have = ", ".join(f"{a:+.1f}" for a in graph.slopes()) or "none"
        raise PlanningError(
            f"the library has no primitives on a {slope:+.1f} deg slope (its slopes: {have} deg)"
        )
    return out


def zero_closure(
    graph: FlagGraph, adv: dict[str, int], c: dict[str, float]
) -> dict[str, dict[str, tuple[float, tuple[str, ...]]]]:
    """Per flag, the flags reachable by primitives that move no foot (ZMP shifts), with the
    cheapest such chain (cost, names); every flag reaches itself by the empty chain.
    """
    import heapq

    out = {}
    for f in graph.flags:
        best: dict[str, tuple[float, tuple[str, ...]]] = {}
        heap: list[tuple[float, int, str, tuple[str, ...]]] = [(0.0, 0, f, ())]
        tie = 0
        while heap:
            cost, _, g, path = heapq.heappop(heap)
            if g in best:
                continue
            best[g] = (cost, path)
            for e in graph.out_edges.get(g, []):
                if adv[e.name] == 0 and e.end not in best:
                    tie += 1
                    heapq.heappush(heap, (cost + c[e.name], tie, e.end, (*path, e.name)))
        out[f] = best
    return out


def plan_distance(
    graph: FlagGraph,
    distance: float,
    step_length: float | None = None,
    *,
    stand: str | None = None,
    start_side: Side | None = None,
    slope: float = 0.0,
) -> Plan:
    """Plan a straight walk of ``distance`` [m] from standing to standing (module docstring).

    Parameters
    ----------
    graph
        The library's flag graph.
    distance
        Desired forward displacement of the feet [m] (> 0).
    step_length
        Preferred step length [m]; None: any (energy decides).
    stand
        The stand flag to start and end at (default: the library's only one).
    start_side
        Only starts whose stance (loaded) foot is this side; None: either.
    slope
        The slope [deg] the whole walk stands on (its primitives' flags name it; 0: level
        ground); ``distance`` is then measured along the slope's plane.
    """
    t0 = time.perf_counter()
    if not np.isfinite(distance) or distance == 0.0:
        raise PlanningError(
            f"distance must be a non-zero number of metres (< 0: backwards), got {distance}"
        )
    sign = 1.0 if distance > 0 else -1.0
    if step_length is not None and (
        not np.isfinite(step_length) or step_length == 0.0 or (step_length > 0) != (sign > 0)
    ):
        raise PlanningError(
            f"step length must be a non-zero number of metres in the walk's direction "
            f"({'forward, > 0' if sign > 0 else 'backward, < 0'}), got {step_length}"
        )
    # turns and side steps: plan_goal; stairs: .stairs
    straight = _on_slope(graph, slope).straight()
    _moves_some_foot(straight, sign)
    graph = straight.directed(sign)
    stand = standing_flag(graph, stand)
    quantum, adv = advance_units(graph, sign)
    target = 2.0 * abs(distance) / quantum  # in quanta of total advance
    U = int(math.ceil(target)) + max(adv.values(), default=0) + 1
    flags = graph.flags
    idx = {f: i for i, f in enumerate(flags)}
    F = len(flags)
    # edge costs: energy, plus the deviation of the gait posture reached from the request
    c = {
        n: e.energy + W_COUNT + _W_DEV * _deviation(e.end, step_length)
        for n, e in graph.edges.items()
    }
    closure = zero_closure(graph, adv, c)
    macros = macro_edges(graph, adv, c, closure, stand, idx, start_side)
    M = AdvanceProgramme(macros, idx[stand], F)
    cost, back = M.costs(U)
    u, j = M.best_end(cost, target, stand)
    seq = M.trace(back, u, j)
    plan = make_plan(graph, seq, distance, time.perf_counter() - t0)
    _note_inexact(plan, distance, step_length)
    return plan


def macro_edges(
    graph: FlagGraph, adv: dict, c: dict, closure: dict, stand: str, idx: dict, start_side
) -> list[tuple[int, int, int, float, tuple[str, ...]]]:
    """Macro edges ``(src, dst, quanta, cost, names)``: one primitive that moves a foot, then
    a chain of ZMP shifts (maybe empty); the dynamic programme over the advance then has no
    zero-advance edges left.
    """
    macros = []
    for e in graph.edges.values():
        if adv[e.name] == 0:
            continue
        if start_side is not None and _is_bad_start(e, start_side):
            continue
        if e.end == stand:
            macros.append((idx[e.start], idx[stand], adv[e.name], c[e.name], (e.name,)))
            continue
        for g, (cz, chain) in closure[e.end].items():
            if g == stand:
                continue
            macros.append((idx[e.start], idx[g], adv[e.name], c[e.name] + cz, (e.name, *chain)))
    if not macros:
        raise PlanningError("the library has no primitive that moves a foot")
    return macros


class AdvanceProgramme:
    """The dynamic programme of :func:`plan_distance` over the advance (in quanta) and the
    flags, on arrays of the macro edges.
    """

    def __init__(self, macros: list, s_idx: int, F: int, start_idx: int | None = None) -> None:
        # ``s_idx``: stand, where the walk ends; ``start_idx``: where it begins (default stand;
        # a gait posture, where a walk is continued, may be passed again)
        self.macros, self.s_idx, self.F = macros, s_idx, F
        self.start_idx = s_idx if start_idx is None else start_idx
        self.reenter = self.start_idx != s_idx
        self.src = np.array([m[0] for m in macros], dtype=np.int64)
        self.dst = np.array([m[1] for m in macros], dtype=np.int64)
        self.k = np.array([m[2] for m in macros], dtype=np.int64)
        self.cm = np.array([m[3] for m in macros])
        into = self.dst == s_idx
        self.walk = np.flatnonzero(~into)
        self.stops = np.flatnonzero(into & (self.src != s_idx))

    def costs(self, U: int) -> tuple[np.ndarray, np.ndarray]:
        """``cost[u, f]``: the least cost of reaching flag f after u quanta from stand (pull
        formulation: the min over macro edges j into f of ``cost[u - k_j, src_j] + c_j``), and
        the edge it came by.
        """
        F, s_idx, k, src, cm, walk = self.F, self.s_idx, self.k, self.src, self.cm, self.walk
        incoming = [walk[self.dst[walk] == f] for f in range(F)]
        D = max((len(x) for x in incoming), default=0) or 1
        PAD = np.zeros((F, D), dtype=np.int64)
        VALID = np.zeros((F, D), dtype=bool)
        for f, js in enumerate(incoming):
            PAD[f, : len(js)] = js
            VALID[f, : len(js)] = True
        K, SRC = k[PAD], src[PAD]
        C = np.where(VALID, cm[PAD], np.inf)
        FS = SRC == s_idx  # edges out of stand only begin the walk (from u = 0)
        if self.reenter:
            FS = np.zeros_like(FS)
        rows = np.arange(F)
        cost = np.full((U + 1, F), np.inf)
        back = np.full((U + 1, F), -1, dtype=np.int64)
        cost[0, self.start_idx] = 0.0
        k_max = int(K.max())
        for u in range(1, min(U, k_max) + 1):  # the first rows: starts from stand only at u = k
            prev = u - K
            ok = (prev >= 0) & (~FS | (prev == 0)) & (FS | (prev > 0) | self.reenter)
            cand = np.where(ok, cost[np.maximum(prev, 0), SRC] + C, np.inf)
            slot = np.argmin(cand, axis=1)
            cost[u] = cand[rows, slot]
            back[u] = PAD[rows, slot]
        flat = cost.reshape(-1)  # a view: row u of cost is flat[u F : (u + 1) F]
        OFF = SRC - K * F
        CW = np.where(FS, np.inf, C)
        PADR = PAD[rows, :]
        # the bulk: rows u .. u + b - 1 depend only on rows before u when every edge (other
        # than those out of stand) advances by >= b quanta: one gather, add and argmin per block
        live = VALID & ~FS
        b = int(K[live].min()) if live.any() else 1
        for u0 in range(k_max + 1, U + 1, b):
            us = np.arange(u0, min(u0 + b, U + 1))
            cand = np.take(flat, OFF[None] + (us * F)[:, None, None]) + CW[None]
            slot = cand.argmin(axis=2)
            cost[us] = np.take_along_axis(cand, slot[..., None], axis=2)[..., 0]
            back[us] = np.take_along_axis(
                np.broadcast_to(PADR, cand.shape), slot[..., None], axis=2
            )[..., 0]
        return cost, back

    def best_end(self, cost: np.ndarray, target: float, stand: str) -> tuple[int, int]:
        """The advance ``u`` nearest ``target`` (the cheapest among equals) at which a stop ends
        the walk (``final[u]``: the min over stops of ``cost[u - k_s, src_s] + c_s``), and that
        stop's macro edge.
        """
        stops, U = self.stops, cost.shape[0] - 1
        ks, ss, cs = self.k[stops], self.src[stops], self.cm[stops]
        uu = np.arange(U + 1)[:, None] - ks[None, :]
        first = 0 if self.reenter else 1  # from a gait posture a stop may come first
        vs = np.where(uu >= first, cost[np.maximum(uu, 0), ss[None, :]] + cs[None, :], np.inf)
        if vs.shape[1] == 0:
            vs = np.full((U + 1, 1), np.inf)
        final_edge = stops[np.argmin(vs, axis=1)] if stops.size else np.full(U + 1, -1)
        final = vs.min(axis=1)
        reach = np.flatnonzero(np.isfinite(final))
        if reach.size == 0:
            raise PlanningError(
                f"no walk from {stand} back to it exists in this library (start, shifts, steps, "
                "stop)"
            )
        err = np.abs(reach - target)
        cands = reach[err <= err.min() + 1e-9]
        u = int(cands[np.argmin(final[cands])])
        return u, int(final_edge[u])

    def trace(self, back: np.ndarray, u: int, j: int) -> list[str]:
        """The primitives' names from stand to the stop ``j`` ending at ``u``."""
        k, src = self.k, self.src
        seq: list[str] = list(self.macros[j][4])
        u -= int(k[j])
        f = int(src[j])
        while u > 0:
            j = int(back[u, f])
            if j < 0:  # pragma: no cover - the search guarantees a predecessor
                raise PlanningError("internal error: broken back-pointer chain")
            seq = list(self.macros[j][4]) + seq
            u -= int(k[j])
            f = int(src[j])
        if f != self.start_idx:  # pragma: no cover
            raise PlanningError("internal error: the walk does not begin where it should")
        return seq

    def trace_to(self, back: np.ndarray, u: int, f: int) -> list[str]:
        """The primitives' names from the start to the state ``(u, f)``."""
        seq: list[str] = []
        while u > 0:
            j = int(back[u, f])
            if j < 0:  # pragma: no cover - the search guarantees a predecessor
                raise PlanningError("internal error: broken back-pointer chain")
            seq = list(self.macros[j][4]) + seq
            u -= int(self.k[j])
            f = int(self.src[j])
        return seq


def _note_inexact(plan: Plan, distance: float, step_length: float | None) -> None:
    """Notes where the plan misses the distance, or needs other step lengths than asked for."""
    if abs(plan.distance - distance) > 0.5 * RESOLUTION:
        plan.notes.append(
            f"{distance:.4f} m cannot be walked exactly with this library's primitives; "
            f"the closest is {plan.distance:.4f} m"
        )
    if step_length is not None:
        off = sorted({L for L in plan.step_lengths if abs(L - step_length) > 0.5 * RESOLUTION})
        if off:
            plan.notes.append(
                f"step lengths other than the requested {step_length:.3f} m were needed: "
                + ", ".join(f"{L:.3f}" for L in off)
            )


def _is_bad_start(e: Edge, side: Side) -> bool:
    return parse_flag(e.start).is_stand and e.stance is not side


def plan_step_lengths(
    graph: FlagGraph,
    lengths: Sequence[float],
    *,
    stand: str | None = None,
    start_side: Side | None = None,
    slope: float = 0.0,
) -> Plan:
    """Plan a walk through the gait postures of the listed step lengths (module docstring), on
    the slope of ``slope`` [deg] (0: level ground) as :func:`plan_distance`.
    """
    t0 = time.perf_counter()
    if not lengths:
        raise PlanningError("the list of step lengths is empty")
    for L in lengths:
        if not np.isfinite(L) or L == 0.0:
            raise PlanningError(f"step lengths must be non-zero numbers of metres, got {L}")
    sign = 1.0 if lengths[0] > 0 else -1.0
    if any((L > 0) != (sign > 0) for L in lengths):
        raise PlanningError(
            "step lengths must all walk one way (all > 0 or all < 0): a walk changes direction "
            f"only through stand, got {list(lengths)}"
        )
    straight = _on_slope(graph, slope).straight()
    _moves_some_foot(straight, sign)
    graph = straight.directed(sign)
    stand = standing_flag(graph, stand)
    # a posture flag's length is unsigned, a backward gait's moving flag's negative
    have = sorted({sign * abs(h) for h in graph.lengths()})

    def snap(L: float) -> float:
        for h in have:
            if abs(h - L) <= 0.5 * RESOLUTION:
                return h
        raise PlanningError(
            f"no gait of step length {L:.4f} m in this library (have: "
            + ", ".join(f"{h:.3f}" for h in have)
            + ")"
        )

    want = [snap(L) for L in lengths]
    notes: list[str] = []
    seq: list[str] = []
    # start: from stand to a weight-front posture of the first length (start + shift)
    flag = stand
    path = _route(graph, flag, lambda f: _is_front(f, want[0]), start_side, first=True)
    if path is None:
        raise PlanningError(f"no start primitive into the {want[0]:.3f} m gait")
    seq += [e.name for e in path]
    flag = path[-1].end
    for i, L in enumerate(want[1:], 1):
        path = _route(graph, flag, lambda f, L=L: _is_front(f, L), None)
        if path is None:
            raise PlanningError(f"cannot reach the {L:.3f} m gait from {flag}")
        moves = [e for e in path if e.advance > 0]
        if len(moves) > 1:
            notes.append(
                f"step {i}: no direct transition {want[i - 1]:.3f} -> {L:.3f} m; "
                f"went through {len(moves)} primitives"
            )
        seq += [e.name for e in path]
        flag = path[-1].end
    path = _route(graph, flag, lambda f: f == stand, None)
    if path is None:
        raise PlanningError(f"no stop primitive from {flag} back to {stand}")
    seq += [e.name for e in path]
    plan = make_plan(graph, seq, None, time.perf_counter() - t0)
    plan.notes += notes
    return plan


def _is_front(flag: str, L: float) -> bool:
    p = parse_flag(flag)
    return p.weight is Weight.FRONT and abs(2 * abs(p.dx) - abs(L)) <= 0.5 * RESOLUTION


def _route(graph: FlagGraph, start: str, goal, start_side: Side | None, first: bool = False):
    """Fewest foot-moving primitives, then least energy, from ``start`` to a flag satisfying
    ``goal``, never through ``stand`` (Dijkstra on (count, energy)).
    """
    import heapq

    heap: list[tuple[int, float, int, str, tuple[Edge, ...]]] = [(0, 0.0, 0, start, ())]
    seen: dict[str, tuple[int, float]] = {}
    tie = 0
    while heap:
        n, en, _, f, path = heapq.heappop(heap)
        if path and goal(f):
            return list(path)
        if f in seen:
            continue
        seen[f] = (n, en)
        if path and parse_flag(f).is_stand:
            continue
        for e in graph.out_edges.get(f, []):
            if first and start_side is not None and e.stance is not start_side:
                continue
            tie += 1
            heapq.heappush(heap, (n + (e.advance > 0), en + e.energy, tie, e.end, (*path, e)))
    return None


def make_plan(graph: FlagGraph, seq: list[str], requested: float | None, dt: float) -> Plan:
    """The :class:`Plan` of the primitive names ``seq`` of ``graph``."""
    edges = [graph.edges[n] for n in seq]
    sign = -1.0 if sum(e.advance for e in edges) < 0 else 1.0  # a backward walk's are < 0
    lengths = []
    for e in edges:
        p = parse_flag(e.end)
        if p.weight is Weight.FRONT:
            lengths.append(round(sign * abs(2 * p.dx), 4))
    return Plan(
        names=seq,
        distance=0.5 * sum(e.advance for e in edges),
        requested=requested,
        energy=sum(e.energy for e in edges),
        duration=sum(e.duration for e in edges),
        step_lengths=lengths,
        plan_time=dt,
    )
