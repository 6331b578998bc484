r"""Footstep planning to a goal pose over the flag graph, around obstacles (A*, report §6.1.2).

**Frames.** Poses are ``(x, y, yaw)`` in the world frame of the walk (:mod:`.walk`): the origin
midway between the two sole frames of the first standing posture, x forward. The *mid-frame* of
a posture lies midway between the two sole frames, its heading midway between theirs
(``yaw_l + wrap(yaw_r - yaw_l) / 2``; the feet of a flag are at most 90° apart). The goal is the
mid-frame of the final ``stand`` posture.

**States and edges.** A state is a flag and the world poses of both soles (the right one follows
from the left one and the flag, :func:`..motion.flags.relative_pose`). A primitive keeps its
``stance`` sole in place and moves the other one from ``relative_pose(start, stance)`` to
``relative_pose(end, stance)`` in the stance sole frame. Primitives that move no foot (ZMP
shifts) are folded into *macro edges* as in :mod:`.planner`: a foot-moving primitive followed by
the cheapest chain of such primitives to each flag it can reach (kept when a foot-moving
primitive leaves that flag, or it is ``stand``). Duplicates are detected on a quantised key
(flag, left sole position on a ``resolution[0]`` grid, its yaw on a ``resolution[1]`` grid):
two states in one cell are taken as the same state, so the search is exact up to that grid.

**Cost** of a walk: its duration [s] plus 1e-3 s per joule of the stored primitives' mechanical
energy (the soonest arrival; the energy breaks ties between walks of equal duration, as the
static steps of the default library all last 1.2 s).

**Heuristic** (admissible and consistent). Let ``D`` be the distance of the mid-frame from the
goal position and ``Φ = |wrap(heading - goal yaw)|``. A macro edge ``i`` of duration ``d_i``
moves one sole by ``Δp_i`` and turns it by ``Δψ_i`` in the stance frame, so it moves the
mid-frame by ``t_i = |Δp_i| / 2`` and turns its heading by ``r_i = |Δψ_i| / 2``, wherever it is
placed. For any ``(a, b) >= 0`` with ``a t_i + b r_i <= d_i`` for every macro edge,

.. math::  h_{a,b} = a \max(D - ε_p, 0) + b \max(Φ - ε_ψ, 0)

(``ε`` the goal tolerances) changes by at most ``a t_i + b r_i <= d_i <= cost_i`` along edge
``i`` (``D`` and ``Φ`` change by at most ``t_i`` and ``r_i``, triangle inequality): it is
consistent, and it is 0 at every goal state, hence admissible. ``h`` is the maximum of
``h_{a,b}`` over the vertices of that polygon of ``(a, b)`` (the dual of the linear programme
"least time that translates by ``D`` and turns by ``Φ``"), a maximum of consistent heuristics
and so consistent: A* expands each state once, with its least cost.

**Search.** Weighted A* on ``f = g + w h``: with ``w = 1`` it is A* and returns a cheapest
walk (exact up to the key grid); with ``w > 1`` the walk costs at most ``w`` times the cheapest
and far fewer states are expanded (the default 1.5: a 1 cm goal is a needle in the lattice of
poses the library's quanta reach, and plain A* must expand every state of ``f`` below the
optimum before it stops). The goal test is a ``stand`` state within ``tolerance`` (1 cm, 1°).
To find one, a backward Dijkstra from the goal ``stand`` first collects ``perimeter`` states
with their cost to go; a forward state that *meets* one (same flag and sole yaw cell, left sole
within one 1 cm cell, and the completed walk within the tolerance, recomputed from the poses)
enters the open list as a solution of cost ``g + cost to go``, taken when it is popped: popped
entries are in ``f`` order, so with ``w = 1`` no open state could still lead to a cheaper one
through the same meeting, and the solution is a cheapest walk; a walk that reaches the goal
directly is the meeting with the goal state itself.

**Bounds.** The search stays in a box (the start and goal mid-frames, ``margin`` around) and
expands at most ``max_expansions`` states. If it ends without a solution, the nearest standing
pose found (smallest ``position error + 0.2 m/rad × yaw error``) is planned instead and the
error reported in ``Plan.notes``, provided it is within ``accept`` (5 cm, 5°); otherwise a
:class:`PlanningError`.

**Obstacles** (:mod:`.obstacles`): a footprint or swing sweep (convex hull of the swing sole's
corners at its two poses) closer than the clearance to an obstacle is not generated. Before the
search, a goal whose soles collide is refused, and so is a goal that no sole can reach: a sole
rectangle holds the disc of radius ``r = min(toe, heel, inner, outer)`` about its origin, so a
clear sweep keeps the segment between a sole's two origins at least ``clearance + r`` from every
obstacle. A flood fill (8-connected) of the grid cells of the box that are not wholly inside an
obstacle inflated by ``clearance + r`` is therefore a necessary condition: when a sole's start
and goal origins fall in different components, no walk exists in the box.
"""

from __future__ import annotations

import heapq
import math
import time
import weakref
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import PlanningError
from ..library.graph import Edge, FlagGraph
from ..model.robot import FootGeometry, Side
from ..model.support import convex_hull, place_sole
from ..motion.flags import parse_flag, relative_pose
from .obstacles import Obstacles
from .planner import FootPose, Plan, make_plan, standing_flag
from .poses import TWO_PI, Pose, compose, mid_frame, relative_to
from .poses import wrap as _wrap

ENERGY_WEIGHT = 1e-3  # [s/J] energy tie-break in the cost
NEAREST_RADIUS = 0.2  # [m/rad] yaw error's weight when choosing the nearest standing pose


def _stand_soles(flag: str, mid: Pose) -> dict[Side, Pose]:
    """Sole poses of a ``stand`` flag whose mid-frame is ``mid``."""
    _, y, _ = relative_pose(parse_flag(flag), Side.LEFT)  # the right sole, y < 0
    half = 0.5 * y
    return {Side.LEFT: compose(mid, (0.0, -half, 0.0)), Side.RIGHT: compose(mid, (0.0, half, 0.0))}


def walk_footsteps(graph: FlagGraph, names: Sequence[str]) -> tuple[list[FootPose], Pose]:
    """World poses of every foot placement of a walk from the first ``stand`` (the two
    initial soles, then one per primitive that moves a foot) and the final mid-frame.
    """
    edges = [graph.edges[n] for n in names]
    if not edges or not parse_flag(edges[0].start).is_stand:
        raise PlanningError("a walk to a goal begins at a 'stand' posture")
    poses = _stand_soles(edges[0].start, (0.0, 0.0, 0.0))
    steps = [FootPose(s, *poses[s], "") for s in Side]
    for e in edges:
        moved = e.stance.other
        new = compose(poses[e.stance], relative_pose(parse_flag(e.end), e.stance))
        if _moves(e):
            steps.append(FootPose(moved, *new, e.name))
        poses[moved] = new
    return steps, mid_frame(poses[Side.LEFT], poses[Side.RIGHT])


def _moves(e: Edge) -> bool:
    a = relative_pose(parse_flag(e.start), e.stance)
    b = relative_pose(parse_flag(e.end), e.stance)
    return math.hypot(b[0] - a[0], b[1] - a[1]) > 1e-9 or abs(_wrap(b[2] - a[2])) > 1e-9


@dataclass(frozen=True)
class _Macro:
    """A foot-moving primitive and the chain of primitives that move no foot after it."""

    names: tuple[str, ...]
    start: str
    end: str
    stance: Side
    rel_start: Pose  # the moved sole in the stance sole frame at the start
    rel_end: Pose  # ... and at the end
    cost: float
    duration: float
    translation: float  # t_i: mid-frame translation [m]
    rotation: float  # r_i: mid-frame heading change [rad]
    hull: np.ndarray | None  # swing sweep in the stance frame (k x 2), with foot geometry
    hull_center: tuple[float, float]
    hull_radius: float


def _cost(e: Edge | Plan) -> float:
    """The search's cost of an edge or a planned walk: its duration plus the energy tie-break."""
    return e.duration + ENERGY_WEIGHT * e.energy


_MACROS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _cached_macros(graph: FlagGraph, foot: FootGeometry | None) -> list[_Macro]:
    """:func:`_macros`, computed once per graph and sole geometry (graphs are not changed
    after they are built).
    """
    per_graph = _MACROS.setdefault(graph, {})
    if foot not in per_graph:
        per_graph[foot] = _macros(graph, foot)
    return per_graph[foot]


def _macros(graph: FlagGraph, foot: FootGeometry | None) -> list[_Macro]:
    moving = {n: _moves(e) for n, e in graph.edges.items()}
    has_move = {f for f in graph.flags if any(moving[e.name] for e in graph.out_edges.get(f, []))}
    out = []
    for e in graph.edges.values():
        if not moving[e.name]:
            continue
        a = relative_pose(parse_flag(e.start), e.stance)
        b = relative_pose(parse_flag(e.end), e.stance)
        hull, hc, hr = None, (0.0, 0.0), 0.0
        if foot is not None:
            v = foot.vertices(e.stance.other)
            pts = np.vstack([place_sole(v, a[:2], a[2]), place_sole(v, b[:2], b[2])])
            hull = convex_hull(pts).vertices
            hc = tuple(0.5 * (pts.min(axis=0) + pts.max(axis=0)))
            hr = float(np.max(np.linalg.norm(pts - np.asarray(hc), axis=1)))
        # the cheapest chains of non-moving primitives after e (Dijkstra over their cost)
        best: dict[str, tuple[float, float, tuple[str, ...]]] = {}
        heap = [(_cost(e), e.duration, 0, e.end, (e.name,))]
        tie = 0
        while heap:
            c, d, _, f, path = heapq.heappop(heap)
            if f in best:
                continue
            best[f] = (c, d, path)
            if parse_flag(f).is_stand:
                continue
            for z in graph.out_edges.get(f, []):
                if not moving[z.name] and z.end not in best:
                    tie += 1
                    nxt = (c + _cost(z), d + z.duration, tie, z.end, (*path, z.name))
                    heapq.heappush(heap, nxt)
        for f, (c, d, path) in best.items():
            if f in has_move or parse_flag(f).is_stand:
                out.append(
                    _Macro(path, e.start, f, e.stance, a, b, c, d,
                           0.5 * math.hypot(b[0] - a[0], b[1] - a[1]),
                           0.5 * abs(_wrap(b[2] - a[2])), hull, hc, hr)
                )  # fmt: skip
    return out


def heuristic_weights(macros: Sequence[_Macro]) -> list[tuple[float, float]]:
    """Vertices ``(a [s/m], b [s/rad])`` of ``{a, b >= 0: a t_i + b r_i <= d_i}`` (module
    docstring), slightly shrunk against rounding; ``b`` is inf when no macro edge turns.
    """
    rows = [(m.translation, m.rotation, m.duration) for m in macros]
    a_max = min((d / t for t, r, d in rows if t > 0), default=math.inf)
    b_max = min((d / r for t, r, d in rows if r > 0), default=math.inf)
    cands = [(a_max, 0.0), (0.0, b_max)]
    for i, (t1, r1, d1) in enumerate(rows):
        for t2, r2, d2 in rows[i + 1 :]:
            det = t1 * r2 - t2 * r1
            if abs(det) < 1e-15:
                continue
            a = (d1 * r2 - d2 * r1) / det
            b = (t1 * d2 - t2 * d1) / det
            if a >= 0 and b >= 0 and all(a * t + b * r <= d * (1 + 1e-12) for t, r, d in rows):
                cands.append((a, b))
    shrink = 1.0 - 1e-9
    uniq = sorted({(round(a * shrink, 12), round(b * shrink, 12)) for a, b in cands})
    # drop dominated vertices
    return [p for p in uniq if not any(q != p and q[0] >= p[0] and q[1] >= p[1] for q in uniq)]


def heuristic(
    weights: Sequence[tuple[float, float]], mid: Pose, goal: Pose, tolerance: tuple[float, float]
) -> float:
    """The A* heuristic [s] of a state with mid-frame ``mid`` (module docstring)."""
    D = max(math.hypot(mid[0] - goal[0], mid[1] - goal[1]) - tolerance[0], 0.0)
    F = max(abs(_wrap(mid[2] - goal[2])) - tolerance[1], 0.0)
    h = 0.0
    for a, b in weights:
        v = (a * D if D > 0 else 0.0) + (b * F if F > 0 else 0.0)
        h = v if v > h else h
    return h


def _box(goal: Pose, margin: float) -> tuple[float, float, float, float]:
    return (min(0.0, goal[0]) - margin, max(0.0, goal[0]) + margin,
            min(0.0, goal[1]) - margin, max(0.0, goal[1]) + margin)  # fmt: skip


def reachable_by_soles(
    obstacles: Obstacles,
    foot: FootGeometry,
    box: tuple[float, float, float, float],
    pairs: Sequence[tuple[tuple[float, float], tuple[float, float]]],
    cell: float = 0.02,
) -> bool:
    """Whether each (start, goal) sole origin pair lies in one component of the free cells of
    ``box`` (module docstring: a necessary condition for a walk).
    """
    from scipy import ndimage

    r = obstacles.clearance + min(foot.toe, foot.heel, foot.inner, foot.outer)
    x0, x1, y0, y1 = box
    nx, ny = int(math.ceil((x1 - x0) / cell)), int(math.ceil((y1 - y0) / cell))
    gx = x0 + cell * np.arange(nx + 1)
    gy = y0 + cell * np.arange(ny + 1)
    P = np.stack(np.meshgrid(gx, gy, indexing="ij"), axis=-1)  # cell corners
    blocked = np.zeros((nx, ny), dtype=bool)
    for sh in obstacles.shapes:
        inside = sh.point_distance(P) < r - 1e-9
        blocked |= inside[:-1, :-1] & inside[1:, :-1] & inside[:-1, 1:] & inside[1:, 1:]
    labels, _ = ndimage.label(~blocked, structure=np.ones((3, 3), dtype=int))

    def cell_of(p: tuple[float, float]) -> int:
        i = min(max(int((p[0] - x0) / cell), 0), nx - 1)
        j = min(max(int((p[1] - y0) / cell), 0), ny - 1)
        return int(labels[i, j])

    return all(cell_of(a) != 0 and cell_of(a) == cell_of(b) for a, b in pairs)


def plan_goal(
    graph: FlagGraph,
    goal: tuple[float, float, float],
    obstacles: Obstacles | None = None,
    **options,
) -> Plan:
    """Plan a walk from standing at the origin to standing at ``goal`` (:func:`plan_one_way`
    gives the parameters). A walk keeps one direction from ``stand`` to ``stand``, as in
    :func:`.planner.plan_distance`: forward, with the turning and side steps (the edges of
    :func:`.planner.directed` forward), and, when the library walks backwards and the goal lies
    straight behind (within the tolerance of the start's line and heading, the only poses
    straight backward steps reach), backwards too; the cheaper walk that reaches the goal wins.
    Searched together, the backward steps and shifts multiply the states of every goal search
    (the 2 m, 1 m, 90 deg goal of the default library: 100 000 expansions without a solution,
    against 40 forward only).
    """
    graph = graph.level()  # on level ground: no stair primitive (the stairs planner's)
    fwd = graph.directed(1.0)
    if fwd is graph:  # nothing walks back
        return plan_one_way(graph, goal, obstacles, **options)
    tol = options.get("tolerance", (0.01, 1.0))
    gx, gy, gyaw = (float(v) for v in goal)
    behind = gx < 0 and abs(gy) <= tol[0] and abs(_wrap(math.radians(gyaw))) <= math.radians(tol[1])
    plans, errors = [], []
    bound = None  # the backward walk's cost, once found: no forward walk above it is searched
    for g in (graph.directed(-1.0), fwd) if behind else (fwd,):
        try:
            plans.append(plan_one_way(g, goal, obstacles, cost_bound=bound, **options))
        except PlanningError as exc:
            errors.append(exc)
            continue
        if not plans[-1].notes:
            bound = _cost(plans[-1])
    if not plans:
        raise errors[0]
    exact = [p for p in plans if not p.notes] or plans
    best = min(exact, key=_cost)
    best.plan_time = sum(p.plan_time for p in plans)
    return best


def plan_one_way(
    graph: FlagGraph,
    goal: tuple[float, float, float],
    obstacles: Obstacles | None = None,
    *,
    foot: FootGeometry | None = None,
    stand: str | None = None,
    tolerance: tuple[float, float] = (0.01, 1.0),
    accept: tuple[float, float] = (0.05, 5.0),
    weight: float | None = None,
    perimeter: int = 2000,
    resolution: tuple[float, float] = (0.005, 0.1),
    margin: float = 1.0,
    max_expansions: int = 100_000,
    first_pass: tuple[float, int] | None = (2.0, 300),
    cost_bound: float | None = None,
) -> Plan:
    """Plan a walk from standing at the origin to standing at ``goal`` (module docstring).

    Parameters
    ----------
    graph
        The library's flag graph (every edge is used: straight, turning and side steps).
    goal
        ``(x [m], y [m], yaw [deg])`` of the final standing mid-frame in the walk's world frame.
    obstacles
        Floor obstacles to keep clear of (needs ``foot``).
    foot
        The sole rectangle (``Biped.foot``), for the obstacles.
    stand
        The stand flag to start and end at (default: the library's only one).
    tolerance
        Goal test: position [m] and yaw [deg] errors of the final mid-frame.
    accept
        Largest errors [m, deg] of the nearest standing pose planned when no goal state is found.
    weight
        Heuristic weight ``w >= 1`` of the search: 1 is A* (a cheapest walk); above 1 the walk
        found costs at most ``w`` times the cheapest (weighted A*) and the search expands far
        fewer states. None: 1.5, after ``first_pass``.
    first_pass
        ``(weight, expansions)`` of a greedier search tried first (default ``(2.0, 300)``: most
        goals without obstacles are found in tens of expansions there, the walk within twice
        the cheapest); the search with ``weight`` runs only when it finds no goal state. None,
        or an explicit ``weight``: one search.
    perimeter
        States of the backward search around the goal (module docstring); 0: none.
    resolution
        Duplicate-detection grid: position [m] and yaw [deg] of the left sole.
    margin
        The search box extends this far [m] around the start and goal mid-frames.
    max_expansions
        Bound on the states the forward search expands.
    cost_bound
        A walk of this cost is known (:func:`plan_goal`'s backward walk): states whose cost so
        far plus the (admissible) heuristic exceed it are not searched.
    """
    t0 = time.perf_counter()
    gx, gy, gyaw = (float(v) for v in goal)
    if not all(map(math.isfinite, (gx, gy, gyaw))):
        raise PlanningError(f"the goal must be three finite numbers (x, y, yaw), got {goal}")
    passes = [(1.5 if weight is None else float(weight), int(max_expansions))]
    if weight is None and first_pass is not None:
        passes.insert(0, (float(first_pass[0]), int(first_pass[1])))
    if not all(w >= 1.0 for w, _ in passes):
        raise PlanningError(f"the heuristic weight must be >= 1, got {[w for w, _ in passes]}")
    if obstacles is not None and len(obstacles) and foot is None:
        raise PlanningError("planning around obstacles needs the sole geometry (foot=)")
    stand = standing_flag(graph, stand)
    G: Pose = (gx, gy, math.radians(gyaw))
    tol = (float(tolerance[0]), math.radians(tolerance[1]))
    obst = obstacles if obstacles is not None and len(obstacles) else None
    # the swing sweeps (the macros' hulls) are only needed around obstacles
    macros = _cached_macros(graph, foot if obst is not None else None)
    if not macros:
        raise PlanningError("the library has no primitive that moves a foot")
    box = _box(G, margin)
    start = _stand_soles(stand, (0.0, 0.0, 0.0))
    goal_soles = _stand_soles(stand, G)
    if obst is not None:
        _check_free(obst, foot, box, start, goal_soles, goal, margin)
    if not any(m.rotation > 0 for m in macros) and abs(_wrap(G[2])) > tol[1]:
        raise PlanningError("the library has no turning primitive: the goal yaw is unreachable")

    search = _Search(graph, macros, stand, box, obst, resolution)
    back = search.backward(goal_soles, perimeter)
    weights = heuristic_weights(macros)
    expansions = generated = 0
    for w, budget in passes:
        search.S = []
        found, nearest, n_exp, n_gen = search.forward(
            start, G, tol, weights, w, back, budget, cost_bound
        )
        expansions, generated = expansions + n_exp, generated + n_gen
        if found is not None:
            break
    seq = search.walk(found if found is not None else nearest, back)
    if not seq:
        if found is not None:
            raise PlanningError("the goal is the start pose: there is nothing to walk")
        raise PlanningError(
            f"no standing pose reachable near the goal ({gx:.3f}, {gy:.3f}, {gyaw:.1f} deg) "
            f"after {expansions} expansions"
        )
    plan = make_plan(graph, seq, None, time.perf_counter() - t0)
    plan.footsteps, achieved = walk_footsteps(graph, seq)
    if found is None:  # the nearest standing pose, if near enough
        # the last search stopped at its bound, or at the box's end
        why = (
            f"the search bound ({budget} expansions)"
            if n_exp >= budget
            else f"every state within {margin:.1f} m of the start and goal"
        )
        plan.notes.append(_nearest_note(goal, G, achieved, tolerance, accept, why))
    plan.goal = (gx, gy, gyaw)
    plan.achieved = (achieved[0], achieved[1], math.degrees(achieved[2]))
    plan.distance = math.hypot(achieved[0], achieved[1])
    plan.expansions, plan.generated = expansions, generated
    plan.obstacles = obst
    return plan


def _check_free(obst, foot, box, start: dict, goal_soles: dict, goal, margin: float) -> None:
    """Refuse a start or goal whose soles touch an obstacle, and a goal that obstacles enclose
    (no free path for the soles within the search box).
    """
    assert foot is not None
    for where, soles in (("start", start), ("goal", goal_soles)):
        for side, P in soles.items():
            hit = obst.blocking(place_sole(foot.vertices(side), P[:2], P[2]))
            if hit is not None:
                raise PlanningError(
                    f"the {where} pose is unreachable: its {side.value} sole is within the "
                    f"{obst.clearance:.3f} m clearance of {obst.describe(hit)}"
                )
    pairs = [(start[s][:2], goal_soles[s][:2]) for s in Side]
    if not reachable_by_soles(obst, foot, box, pairs):
        gx, gy, gyaw = goal
        raise PlanningError(
            f"the goal ({gx:.3f}, {gy:.3f}, {gyaw:.1f} deg) is enclosed by obstacles: no "
            f"free path for the soles within {margin:.1f} m of the start and goal"
        )


def _nearest_note(goal, G: Pose, achieved, tolerance, accept, why: str) -> str:
    """The note of a walk to the nearest standing pose found (no goal state within the
    tolerance); a refusal when even that is farther than ``accept``.
    """
    gx, gy, gyaw = goal
    e_pos = math.hypot(achieved[0] - G[0], achieved[1] - G[1])
    e_yaw = math.degrees(abs(_wrap(achieved[2] - G[2])))
    if e_pos > accept[0] or e_yaw > accept[1]:
        raise PlanningError(
            f"the goal ({gx:.3f}, {gy:.3f}, {gyaw:.1f} deg) is not reachable within "
            f"{tolerance[0] * 100:.0f} cm and {tolerance[1]:g} deg after {why}: the nearest "
            f"standing pose found is {e_pos:.3f} m and {e_yaw:.1f} deg away"
        )
    return (
        f"no standing pose within {tolerance[0] * 100:.0f} cm and {tolerance[1]:g} deg of "
        f"the goal after {why}; the nearest found is {e_pos * 100:.1f} cm and "
        f"{e_yaw:.2f} deg away"
    )


class _Search:
    """The state space of :func:`plan_goal`: expansion both ways, the backward perimeter, the
    forward (weighted) A* and the walk of a solution.
    """

    def __init__(self, graph, macros, stand, box, obst, resolution) -> None:
        self.flags = graph.flags
        fidx = {f: i for i, f in enumerate(self.flags)}
        self.stand = fidx[stand]
        fwd: list[list] = [[] for _ in self.flags]
        bwd: list[list] = [[] for _ in self.flags]
        for m in macros:
            left = m.stance is Side.LEFT
            fwd[fidx[m.start]].append((m, fidx[m.end], left, m.rel_end, m.cost))
            bwd[fidx[m.end]].append((m, fidx[m.start], left, m.rel_start, m.cost))
        self.fwd, self.bwd = fwd, bwd
        self.box = box
        self.obst = obst
        self.circles = (
            [(*sh.center, sh.radius + obst.clearance) for sh in obst.shapes] if obst else []
        )
        self.res_p = float(resolution[0])
        self.res_y = math.radians(resolution[1])
        self.n_yaw = max(int(round(TWO_PI / self.res_y)), 1)
        # states: flag, left, right, g, parent, macro
        self.S: list[tuple[int, Pose, Pose, float, int, _Macro | None]] = []

    def key(self, f: int, L: Pose) -> tuple[int, int, int, int]:
        r = self.res_p
        return (f, round(L[0] / r), round(L[1] / r), round(L[2] / self.res_y) % self.n_yaw)

    def successors(self, table, f: int, L: Pose, R: Pose):
        """(macro, flag, left, right) of the valid moves from a state (box, obstacles)."""
        cos, sin, hypot = math.cos, math.sin, math.hypot
        x0, x1, y0, y1 = self.box
        circles, obst = self.circles, self.obst
        for m, f2, left_stance, rel, c in table[f]:
            P = L if left_stance else R
            cp, sp = cos(P[2]), sin(P[2])
            nx = P[0] + cp * rel[0] - sp * rel[1]
            ny = P[1] + sp * rel[0] + cp * rel[1]
            if not (x0 <= nx <= x1 and y0 <= ny <= y1):
                continue
            if circles:
                hc = m.hull_center
                cx = P[0] + cp * hc[0] - sp * hc[1]
                cy = P[1] + sp * hc[0] + cp * hc[1]
                reach = m.hull_radius
                if any(hypot(cx - ox, cy - oy) < reach + ro for ox, oy, ro in circles):
                    if obst.blocking(place_sole(m.hull, P[:2], P[2])) is not None:
                        continue
            new = (nx, ny, _wrap(P[2] + rel[2]))
            yield m, f2, c, (L, new) if left_stance else (new, R)

    def improving(self, table, f: int, L: Pose, R: Pose, g: float, best: dict):
        """(macro, flag, left, right, cost) of the moves from a state that reach their key at a
        lower cost than known so far (``best`` is updated).
        """
        for m, f2, c, (L2, R2) in self.successors(table, f, L, R):
            k2 = self.key(f2, L2)
            g2 = g + c
            if g2 < best.get(k2, math.inf):
                best[k2] = g2
                yield m, f2, L2, R2, g2

    def backward(self, goal_soles: dict[Side, Pose], budget: int) -> dict:
        """Dijkstra backwards from the goal ``stand`` over ``budget`` states: per state the
        cost to the goal and the goal mid-frame in its left sole frame, hashed by (flag, left
        sole yaw, 1 cm cell of the left sole position).
        """
        L0, R0 = goal_soles[Side.LEFT], goal_soles[Side.RIGHT]
        G = mid_frame(L0, R0)
        nodes: list[tuple[int, Pose, Pose, float, int, _Macro | None]] = [
            (self.stand, L0, R0, 0.0, -1, None)
        ]
        best = {self.key(self.stand, L0): 0.0}
        closed: set = set()
        heap = [(0.0, 0)]
        n = 0
        while heap and n < budget:
            g, i = heapq.heappop(heap)
            f, L, R = nodes[i][:3]
            k = self.key(f, L)
            if k in closed:
                continue
            closed.add(k)
            n += 1
            if f == self.stand and i != 0:
                continue  # a walk does not pass through 'stand' on its last leg
            for m, f2, L2, R2, g2 in self.improving(self.bwd, f, L, R, g, best):
                nodes.append((f2, L2, R2, g2, i, m))
                heapq.heappush(heap, (g2, len(nodes) - 1))
        table: dict[tuple[int, int, int, int], list[tuple[int, Pose]]] = {}
        cell = self._cell
        for i, (f, L, _R, g, _, _) in enumerate(nodes):
            if g > best[self.key(f, L)]:
                continue
            T = relative_to(L, G)
            table.setdefault(cell(f, L), []).append((i, T))
        return {"nodes": nodes, "table": table}

    def _cell(self, f: int, L: Pose) -> tuple[int, int, int, int]:
        return (f, round(L[2] / self.res_y) % self.n_yaw, int(L[0] // 0.01), int(L[1] // 0.01))

    def forward(self, start, G, tol, weights, w, back, max_expansions, bound=None):
        """Weighted A* from the start; a state that meets the perimeter (same flag, its left
        sole within a cell of a backward state's, the completed walk within ``tol`` of the goal)
        becomes a goal entry of cost g + cost to go. Returns (found, nearest, expansions,
        generated), solutions as (forward state, backward state). ``bound``: states with
        ``g + h`` above it are not pushed (no walk through them costs less).
        """
        bound = math.inf if bound is None else float(bound)
        L0, R0 = start[Side.LEFT], start[Side.RIGHT]
        S = self.S
        S.append((self.stand, L0, R0, 0.0, -1, None))
        best = {self.key(self.stand, L0): 0.0}
        closed: set = set()
        table, nodes = back["table"], back["nodes"]
        heap: list[tuple[float, float, int, int]] = [
            (w * heuristic(weights, mid_frame(L0, R0), G, tol), 0.0, 0, -1)
        ]
        nearest, nearest_err = (0, -1), _pose_error((0.0, 0.0, 0.0), G)
        expansions = generated = 0
        hypot, wrap = math.hypot, _wrap
        while heap:
            fval, _, sid, b = heapq.heappop(heap)
            if b >= 0:
                return (sid, b), None, expansions, generated
            f, L, R, g = S[sid][:4]
            k = self.key(f, L)
            if k in closed:
                continue
            closed.add(k)
            if expansions >= max_expansions:
                break
            expansions += 1
            for m, f2, L2, R2, g2 in self.improving(self.fwd, f, L, R, g, best):
                generated += 1
                S.append((f2, L2, R2, g2, sid, m))
                sid2 = len(S) - 1
                mid = mid_frame(L2, R2)
                if f2 == self.stand:
                    err = _pose_error(mid, G)
                    if err < nearest_err:
                        nearest, nearest_err = (sid2, -1), err
                # meeting the perimeter
                cy = round(L2[2] / self.res_y) % self.n_yaw
                cx0, cy0 = int(L2[0] // 0.01), int(L2[1] // 0.01)
                for dx in (-1, 0, 1):
                    for dy in (-1, 0, 1):
                        for bi, T in table.get((f2, cy, cx0 + dx, cy0 + dy), ()):
                            end = compose(L2, T)
                            if (
                                hypot(end[0] - G[0], end[1] - G[1]) <= tol[0]
                                and abs(wrap(end[2] - G[2])) <= tol[1]
                            ):
                                total = g2 + nodes[bi][3]
                                if total <= bound:
                                    heapq.heappush(heap, (total, -total, sid2, bi))
                h = heuristic(weights, mid, G, tol)
                if g2 + h <= bound:
                    heapq.heappush(heap, (g2 + w * h, -g2, sid2, -1))
        return None, nearest, expansions, generated

    def walk(self, sol, back) -> list[str]:
        """The primitive names of a solution (forward state, backward state or -1)."""
        if sol is None:
            return []
        sid, b = sol
        seq: list[str] = []
        while sid > 0:
            m = self.S[sid][5]
            assert m is not None
            seq = list(m.names) + seq
            sid = self.S[sid][4]
        nodes = back["nodes"]
        while b > 0:
            m = nodes[b][5]
            assert m is not None
            seq += list(m.names)
            b = nodes[b][4]
        return seq


def _pose_error(mid: Pose, goal: Pose) -> float:
    return math.hypot(mid[0] - goal[0], mid[1] - goal[1]) + NEAREST_RADIUS * abs(
        _wrap(mid[2] - goal[2])
    )
