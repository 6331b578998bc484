"""Planning to a goal pose (wpsynth.walk.goal) and obstacles (wpsynth.walk.obstacles).

The search is checked against brute force: a cost-bounded enumeration of every primitive
sequence from ``stand`` (no merging of states, its own SE(2) matrices), on small flags-only
libraries with turning and side steps, with and without obstacles. The obstacle distances are
checked against dense point sampling; the heuristic against every suffix the brute force finds.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from wpsynth.errors import PlanningError, SpecError
from wpsynth.library.graph import STATIC_DURATIONS, FlagGraph, flags_only_library
from wpsynth.model.robot import FootGeometry, Side
from wpsynth.motion.flags import parse_flag, relative_pose
from wpsynth.walk.goal import ENERGY_WEIGHT, _macros, heuristic, heuristic_weights, plan_goal
from wpsynth.walk.obstacles import Disc, Obstacles, Rectangle, load_obstacles

W = 0.16
FOOT = FootGeometry(0.10, 0.06, 0.045, 0.045)  # TULip's sole
TOL = (0.01, math.radians(1.0))


def small_library(turns=(30,), side_steps=(0.05,), lengths=(0.2,)):
    """One gait length, turns and side steps at it, real-library durations."""

    def energy(kind, L, L2=None):
        return {"start": 0.6, "stop": 0.6, "zmp_shift": 0.3}.get(kind, 0.45 + 5 * L)

    return FlagGraph(
        flags_only_library(
            list(lengths), W, energy=energy, duration=lambda k: STATIC_DURATIONS[k],
            turns=turns, turn_length=lengths[0], side_steps=side_steps, side_length=lengths[0],
        )
    )  # fmt: skip


# -------------------------------------------------------------------------------------------------
# an independent walk: SE(2) matrices, the flags' relative poses
# -------------------------------------------------------------------------------------------------
def se2(x, y, a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, x], [s, c, y], [0.0, 0.0, 1.0]])


def pose_of(M):
    return M[0, 2], M[1, 2], math.atan2(M[1, 0], M[0, 0])


def initial_soles(graph):
    stand = graph.stand_flags()[0]
    w = parse_flag(stand).track_width
    return {Side.LEFT: se2(0, w / 2, 0), Side.RIGHT: se2(0, -w / 2, 0)}


def step(graph, soles, name):
    """Soles after primitive ``name``, and (moved side, start and end matrices)."""
    e = graph.edges[name]
    o = e.stance.other
    start = soles[e.stance] @ se2(*relative_pose(parse_flag(e.start), e.stance))
    assert np.abs(start - soles[o]).max() < 1e-9, f"{name} does not continue the walk"
    end = soles[e.stance] @ se2(*relative_pose(parse_flag(e.end), e.stance))
    out = dict(soles)
    out[o] = end
    return out, (o, start, end)


def mid(soles):
    xl, yl, al = pose_of(soles[Side.LEFT])
    xr, yr, ar = pose_of(soles[Side.RIGHT])
    d = (ar - al + math.pi) % (2 * math.pi) - math.pi
    return 0.5 * (xl + xr), 0.5 * (yl + yr), al + d / 2


def pose_error(p, goal):
    dyaw = (p[2] - goal[2] + math.pi) % (2 * math.pi) - math.pi
    return math.hypot(p[0] - goal[0], p[1] - goal[1]), abs(dyaw)


def cost(graph, names):
    return sum(graph.edges[n].duration + ENERGY_WEIGHT * graph.edges[n].energy for n in names)


def footprint(side, M):
    v = FOOT.vertices(side)
    return v @ M[:2, :2].T + M[:2, 2]


def sweep_hull(side, A, B):
    from scipy.spatial import ConvexHull

    pts = np.vstack([footprint(side, A), footprint(side, B)])
    return pts[ConvexHull(pts).vertices]  # counter-clockwise


def brute_force(graph, goal, bound, obstacles=None):
    """Every primitive sequence from stand of cost <= ``bound``: the cheapest that ends at a
    stand within the tolerance of ``goal`` (x, y, yaw rad), and every goal-reaching sequence.
    """
    stand = graph.stand_flags()[0]
    best = [math.inf, None]
    found = []

    def dfs(flag, soles, names, c):
        if names and flag == stand:
            e = pose_error(mid(soles), goal)
            if e[0] <= TOL[0] and e[1] <= TOL[1]:
                found.append((c, list(names)))
                if c < best[0]:
                    best[:] = [c, list(names)]
        for e in graph.out_edges.get(flag, []):
            c2 = c + e.duration + ENERGY_WEIGHT * e.energy
            if c2 > bound + 1e-9:
                continue
            s2, (side, A, B) = step(graph, soles, e.name)
            if obstacles is not None and obstacles.blocking(sweep_hull(side, A, B)) is not None:
                continue
            dfs(e.end, s2, [*names, e.name], c2)

    dfs(stand, initial_soles(graph), [], 0.0)
    return best, found


def walk_end(graph, names):
    soles = initial_soles(graph)
    sweeps = []
    for n in names:
        soles, sw = step(graph, soles, n)
        sweeps.append(sw)
    return mid(soles), sweeps


# goals reached by a known sequence: the brute force finds the cheapest one within tolerance
def _seq(graph, *parts):
    return [n for p in parts for n in p]


START_L = ["start_right_0.2", "shift_to_right_0.2"]
STEP_L = ["step_left_0.2", "shift_to_left_0.2"]
STEP_R = ["step_right_0.2", "shift_to_right_0.2"]
TURN_L = ["turn_open_left_30", "turn_shift_left_30", "turn_close_left_30", "shift_to_right_0.2"]
SIDE_L = ["side_widen_left_0.05", "side_shift_left_0.05", "side_narrow_left_0.05",
          "shift_to_right_0.2"]  # fmt: skip
STOP_L = ["stop_left_0.2"]

SEQUENCES = {
    "turn left": START_L + TURN_L + STOP_L,
    "two turns": START_L + TURN_L + TURN_L + STOP_L,
    "side step": START_L + SIDE_L + STOP_L,
    "walk, turn, walk": START_L + STEP_L + STEP_R + TURN_L + STEP_L + STEP_R + STOP_L,
}


@pytest.mark.parametrize("label", sorted(SEQUENCES))
@pytest.mark.parametrize("perimeter", [0, 300])
def test_goal_plan_matches_brute_force(label, perimeter):
    g = small_library()
    names = SEQUENCES[label]
    end, _ = walk_end(g, names)
    goal = (end[0], end[1], math.degrees(end[2]))
    (c_bf, n_bf), found = brute_force(g, end, cost(g, names))
    assert n_bf is not None
    plan = plan_goal(g, goal, weight=1.0, perimeter=perimeter, resolution=(1e-4, 0.01))
    assert not plan.notes, plan.notes
    # the cheapest, recomputed from the primitives (not from what the planner reports)
    assert cost(g, plan.names) == pytest.approx(c_bf, abs=1e-9), (plan.names, n_bf)
    got, _ = walk_end(g, plan.names)
    e = pose_error(got, end)
    assert e[0] <= TOL[0] and e[1] <= TOL[1]
    assert plan.achieved == pytest.approx((got[0], got[1], math.degrees(got[2])), abs=1e-9)
    # the footsteps the plan carries are where the independent walk puts the feet
    soles = initial_soles(g)
    steps = [(s, pose_of(soles[s])) for s in Side]
    for n in plan.names:
        soles, (side, A, B) = step(g, soles, n)
        if np.abs(A - B).max() > 1e-12:
            steps.append((side, pose_of(B)))
    assert [(f.side, (f.x, f.y, f.yaw)) for f in plan.footsteps] == [
        (s, pytest.approx(p, abs=1e-9)) for s, p in steps
    ]
    assert plan.expansions > 0 and plan.generated >= plan.expansions - 1
    # the heuristic never overestimates: at every prefix of every goal-reaching sequence it is
    # at most the cost of the rest of that sequence
    weights = heuristic_weights(_macros(g, None))
    G = (end[0], end[1], end[2])
    for c_total, seq in found:
        soles, c = initial_soles(g), 0.0
        for n in seq:
            assert heuristic(weights, mid(soles), G, TOL) <= c_total - c + 1e-9
            soles, _ = step(g, soles, n)
            c += cost(g, [n])


def test_weighted_search_is_within_its_bound():
    g = small_library()
    names = SEQUENCES["walk, turn, walk"]
    end, _ = walk_end(g, names)
    (c_bf, _), _ = brute_force(g, end, cost(g, names))
    for w in (1.5, 3.0):
        plan = plan_goal(g, (end[0], end[1], math.degrees(end[2])), weight=w)
        assert cost(g, plan.names) <= w * c_bf + 1e-9
        e = pose_error(walk_end(g, plan.names)[0], end)
        assert e[0] <= TOL[0] and e[1] <= TOL[1]


@pytest.mark.slow
def test_goal_plan_around_an_obstacle_matches_brute_force():
    """A box beside the right foot's straight path: the cheapest walk that side-steps before it
    (brute force with the same sweep test, on its own walk), and every sweep clear by sampling.
    """
    g = small_library(turns=(), side_steps=(0.05,))
    goal = (0.6, 0.05, 0.0)  # a side step to the left and 0.6 m ahead
    obst = Obstacles(0.02, (Rectangle((0.35, -0.16), (0.06, 0.06)),))
    bound = 32.0
    (c_bf, n_bf), valid = brute_force(g, goal, bound, obst)
    (c_free, _), every = brute_force(g, goal, bound)
    assert n_bf is not None and len(valid) < len(every)  # the box rules walks out
    blocked = [n for _, n in every if n not in [v for _, v in valid]]
    for perimeter in (0, 200):
        plan = plan_goal(g, goal, obst, foot=FOOT, weight=1.0, perimeter=perimeter,
                         resolution=(1e-4, 0.01))  # fmt: skip
        assert cost(g, plan.names) == pytest.approx(c_bf, abs=1e-9)
        assert plan.names not in blocked
        end, sweeps = walk_end(g, plan.names)
        e = pose_error(end, goal)
        assert e[0] <= TOL[0] and e[1] <= TOL[1]
        for side, A, B in sweeps:
            d = _sampled_distance(sweep_hull(side, A, B), obst.rectangles[0])
            assert d >= 0.02 - 1e-3, (side, d)
    # without the box a blocked walk would do: the planner keeps clear of it because of it
    assert any(cost(g, n) <= c_bf + 1e-9 for n in blocked)


def test_unreachable_goals_are_errors():
    g = small_library()
    box = Obstacles(0.05, (Rectangle((1.0, 0.0), (0.3, 0.3)),))
    with pytest.raises(PlanningError, match=r"goal pose is unreachable.*rectangle\[0\]"):
        plan_goal(g, (1.0, 0.05, 0.0), box, foot=FOOT)
    # a closed ring of walls around the goal
    walls = Obstacles(
        0.02,
        (
            Rectangle((1.0, 0.6), (1.2, 0.1)), Rectangle((1.0, -0.6), (1.2, 0.1)),
            Rectangle((0.4, 0.0), (0.1, 1.3)), Rectangle((1.6, 0.0), (0.1, 1.3)),
        ),
    )  # fmt: skip
    with pytest.raises(PlanningError, match="enclosed"):
        plan_goal(g, (1.0, 0.0, 0.0), walls, foot=FOOT)
    # a gap wide enough for the flood fill but too narrow for a sweep: the bounded search
    # ends, and the nearest standing pose is too far to be offered
    gap = Obstacles(
        0.02,
        (
            Rectangle((0.6, 0.45), (0.1, 0.7)), Rectangle((0.6, -0.45), (0.1, 0.7)),
            Rectangle((0.6, 0.0), (0.1, 0.08)),
        ),
    )  # fmt: skip
    with pytest.raises(PlanningError, match="not reachable|enclosed"):
        plan_goal(g, (1.2, 0.0, 0.0), gap, foot=FOOT, max_expansions=3000, margin=0.3)
    with pytest.raises(PlanningError, match="sole geometry"):
        plan_goal(g, (1.0, 0.0, 0.0), box)
    with pytest.raises(PlanningError, match="finite"):
        plan_goal(g, (float("nan"), 0.0, 0.0))
    no_turns = small_library(turns=())
    with pytest.raises(PlanningError, match="no turning primitive"):
        plan_goal(no_turns, (1.0, 0.0, 90.0))


def test_unreachable_within_quanta_gives_the_nearest_and_reports_it():
    g = small_library(turns=(), side_steps=())
    # straight walks of 0.2 m steps reach multiples of 0.1 m; 0.43 m is not within 1 cm
    plan = plan_goal(g, (0.43, 0.0, 0.0), max_expansions=5000, margin=0.3)
    got, _ = walk_end(g, plan.names)
    assert abs(got[0] - 0.4) < 1e-9 and abs(got[1]) < 1e-9
    assert plan.goal_error == pytest.approx((0.03, 0.0), abs=1e-9)
    assert any("nearest" in n and "3.0 cm" in n for n in plan.notes), plan.notes


# -------------------------------------------------------------------------------------------------
# obstacles: distances against dense sampling, the file format
# -------------------------------------------------------------------------------------------------
def _rect_point_distance(rect, pts):
    a = math.radians(rect.yaw)
    d = pts - np.asarray(rect.center)
    u = d @ np.array([math.cos(a), math.sin(a)])
    v = d @ np.array([-math.sin(a), math.cos(a)])
    du = np.maximum(np.abs(u) - rect.size[0] / 2, 0)
    dv = np.maximum(np.abs(v) - rect.size[1] / 2, 0)
    return np.hypot(du, dv)


def _polygon_points(P, h):
    """Points on the boundary of polygon ``P`` every ``h`` and on a grid inside it."""
    pts = []
    for a, b in zip(P, np.roll(P, -1, axis=0), strict=True):
        n = max(int(np.linalg.norm(b - a) / h), 1)
        pts.append(a + np.linspace(0, 1, n + 1)[:, None] * (b - a))
    lo, hi = P.min(axis=0), P.max(axis=0)
    gx, gy = np.meshgrid(np.arange(lo[0], hi[0], h), np.arange(lo[1], hi[1], h))
    grid = np.column_stack([gx.ravel(), gy.ravel()])
    e = np.roll(P, -1, axis=0) - P
    inside = np.all(
        e[None, :, 0] * (grid[:, None, 1] - P[None, :, 1])
        - e[None, :, 1] * (grid[:, None, 0] - P[None, :, 0])
        >= 0,
        axis=1,
    )
    return np.vstack([*pts, grid[inside]])


def _sampled_distance(P, shape, h=5e-4):
    pts = _polygon_points(P, h)
    if isinstance(shape, Rectangle):
        d = _rect_point_distance(shape, pts).min()
        corners = shape.corners()  # a rectangle inside the polygon
        e = np.roll(P, -1, axis=0) - P
        for c in corners:
            if np.all(e[:, 0] * (c[1] - P[:, 1]) - e[:, 1] * (c[0] - P[:, 0]) >= 0):
                return 0.0
        return float(d)
    d = np.linalg.norm(pts - np.asarray(shape.center), axis=1).min() - shape.radius
    return float(max(d, 0.0))


def test_obstacle_distances_against_sampling():
    rng = np.random.default_rng(7)
    for _ in range(60):
        A = se2(*rng.uniform(-0.3, 0.3, 2), rng.uniform(-np.pi, np.pi))
        B = A @ se2(*rng.uniform(-0.3, 0.3, 2), rng.uniform(-0.6, 0.6))
        side = Side.LEFT if rng.random() < 0.5 else Side.RIGHT
        P = sweep_hull(side, A, B) if rng.random() < 0.5 else footprint(side, A)
        shape = (
            Rectangle(tuple(rng.uniform(-0.5, 0.5, 2)), tuple(rng.uniform(0.02, 0.4, 2)),
                      float(rng.uniform(-180, 180)))
            if rng.random() < 0.6
            else Disc(tuple(rng.uniform(-0.5, 0.5, 2)), float(rng.uniform(0.02, 0.3)))
        )  # fmt: skip
        d, ref = shape.distance(P), _sampled_distance(P, shape)
        assert abs(d - ref) <= 1e-3, (d, ref, shape)


def test_obstacle_file(tmp_path):
    f = tmp_path / "room.toml"
    f.write_text(
        "clearance = 0.04\n"
        "[[rectangle]]\ncenter = [1.0, 0.0]\nsize = [0.3, 0.2]\nyaw = 30\n"
        "[[disc]]\ncenter = [2, -0.5]\nradius = 0.2\n"
    )
    o = load_obstacles(f)
    assert o.clearance == 0.04 and len(o) == 2
    assert o.rectangles == (Rectangle((1.0, 0.0), (0.3, 0.2), 30.0),)
    assert o.discs == (Disc((2.0, -0.5), 0.2),)
    assert load_obstacles(_write(tmp_path, "")).clearance == 0.05  # the default


def _write(tmp_path, text, name="bad.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize(
    "text, field, why",
    [
        ("clearance = -0.1\n", "clearance", ">= 0"),
        ("clearance = 'a'\n", "clearance", "expected a number"),
        ("[[rectangle]]\nsize = [0.3, 0.3]\n", "rectangle[0].center", "missing"),
        ("[[rectangle]]\ncenter = [1, 0]\nsize = [0.3]\n", "rectangle[0].size", "2 numbers > 0"),
        ("[[rectangle]]\ncenter = [1, 0]\nsize = [0.3, 0]\n", "rectangle[0].size[1]", "> 0"),
        ("[[rectangle]]\ncenter = [1, 0]\nsize = [1, 1]\nyaw = 400\n", "rectangle[0].yaw",
         "outside"),
        ("[[disc]]\ncenter = [1, 0]\nradius = 0\n", "disc[0].radius", "> 0"),
        ("[[disc]]\ncenter = [1, 0]\nradius = 1\ncolour = 'red'\n", "disc[0].colour", "unknown"),
        ("boxes = 1\n", "boxes", "unknown"),
        ("rectangle = 3\n", "rectangle", "array of tables"),
        ("clearance = \n", "<file>", "not valid TOML"),
    ],
)  # fmt: skip
def test_obstacle_file_errors(tmp_path, text, field, why):
    p = _write(tmp_path, text)
    with pytest.raises(SpecError) as exc:
        load_obstacles(p)
    msg = str(exc.value)
    assert exc.value.field == field and why in msg and str(p) in msg and "\n" not in msg
    with pytest.raises(SpecError, match="cannot read"):
        load_obstacles(tmp_path / "missing.toml")


# -------------------------------------------------------------------------------------------------
# the CLI on a small real library (straight steps only: a goal straight ahead)
# -------------------------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.xdist_group("walk")
def test_plan_goal_cli(walk_db, tmp_path, capsys):
    import h5py

    from wpsynth.cli import main
    from wpsynth.walk.walk_file import read_walk

    room = _write(tmp_path, "clearance = 0.05\n[[disc]]\ncenter = [0.3, 0.6]\nradius = 0.1\n"
                  "[[rectangle]]\ncenter = [0.2, -0.5]\nsize = [0.2, 0.1]\nyaw = 20\n",
                  "room.toml")  # fmt: skip
    out = tmp_path / "goal.h5"
    rc = main(["plan", str(walk_db), "--goal", "0.4,0,0", "--obstacles", str(room), "-o", str(out)])
    text = capsys.readouterr().out
    assert rc == 0, text
    assert "achieved" in text and "expanded" in text and "error" in text
    gf = read_walk(out, samples=False)
    assert np.allclose(gf.attrs["goal"], [0.4, 0.0, 0.0])
    assert np.abs(gf.attrs["achieved"] - [0.4, 0.0, 0.0]).max() < 1e-3
    # the placed feet (pinocchio, stored footsteps) stand at the goal
    last = {str(s): p for s, p in zip(gf.footsteps["side"], gf.footsteps["position"], strict=True)}
    assert abs(0.5 * (last["left"][0] + last["right"][0]) - 0.4) < 0.01
    with h5py.File(out) as f:
        o = f["walks/walk/obstacles"]
        assert o.attrs["clearance"] == 0.05 and o["discs"].shape == (1, 3)
        assert o["rectangles"].shape == (1, 5)
    assert main(["plot", str(out), "-o", str(tmp_path / "figs")]) == 0
    assert (tmp_path / "figs" / "walk_path.png").stat().st_size > 10_000
    capsys.readouterr()
    # --start: the goal and the room in the world frame of a turned start pose give the same
    # walk, placed there (the room moved by hand: p -> R(30 deg) p + (1, 2))
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))

    def move(x, y):
        return f"[{c * x - s * y + 1.0!r}, {s * x + c * y + 2.0!r}]"

    moved_room = _write(tmp_path, f"clearance = 0.05\n[[disc]]\ncenter = {move(0.3, 0.6)}\n"
                        f"radius = 0.1\n[[rectangle]]\ncenter = {move(0.2, -0.5)}\n"
                        "size = [0.2, 0.1]\nyaw = 50\n", "moved.toml")  # fmt: skip
    goal = (1.0 + 0.4 * c, 2.0 + 0.4 * s, 30.0)
    out2 = tmp_path / "goal_start.h5"
    rc = main(["plan", str(walk_db), "--goal", ",".join(map(repr, goal)), "--start", "1,2,30",
               "--obstacles", str(moved_room), "-o", str(out2)])  # fmt: skip
    text = capsys.readouterr().out
    assert rc == 0, text
    g2 = read_walk(out2, samples=False)
    assert list(g2.sequence["name"]) == list(gf.sequence["name"])
    assert np.abs(g2.attrs["achieved"][:2] - goal[:2]).max() < 1e-2
    assert np.abs(g2.attrs["goal"] - goal).max() < 1e-12
    feet = {str(s_): p for s_, p in zip(g2.footsteps["side"], g2.footsteps["position"],
                                        strict=True)}  # fmt: skip
    mid = 0.5 * (feet["left"][:2] + feet["right"][:2])
    assert np.abs(mid - goal[:2]).max() < 0.01
    # errors: one line, exit 2, nothing written
    bad = tmp_path / "bad.h5"
    inside = _write(tmp_path, "[[disc]]\ncenter = [0.4, 0.0]\nradius = 0.05\n", "inside.toml")
    broken = _write(tmp_path, "[[disc]]\ncenter = [0.4]\nradius = 0.05\n", "broken.toml")
    for argv, needle in (
        (["--goal", "0.4,0"], "--goal"),
        (["--goal", "a,b,c"], "--goal"),
        (["--goal", "0.4,0,0", "--distance", "1"], "exactly one"),
        (["--distance", "1", "--obstacles", str(room)], "needs --goal"),
        (["--goal", "0.4,0,0", "--obstacles", str(inside)], "unreachable"),
        (["--goal", "0.4,0,0", "--obstacles", str(broken)], "disc[0].center"),
    ):
        assert main(["plan", str(walk_db), *argv, "-o", str(bad)]) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and needle in err[0], (argv, err)
        assert not bad.exists()


def test_cheap_obstacle_bounds_agree_with_the_exact_distance():
    """``blocking`` decides with separating-axis bounds where it can: on random sweeps near
    random rectangles and discs it must give the verdict of the exact distances.
    """
    from wpsynth.model.support import convex_hull
    from wpsynth.walk.obstacles import Disc, Obstacles, Rectangle

    rng = np.random.default_rng(7)
    decided = 0
    for _ in range(400):
        shapes = (
            Rectangle(tuple(rng.uniform(-0.3, 0.3, 2)), tuple(rng.uniform(0.05, 0.4, 2)),
                      float(rng.uniform(-90, 90))),
            Disc(tuple(rng.uniform(-0.3, 0.3, 2)), float(rng.uniform(0.02, 0.2))),
        )  # fmt: skip
        obst = Obstacles(clearance=float(rng.uniform(0.0, 0.08)), rectangles=(shapes[0],),
                         discs=(shapes[1],))  # fmt: skip
        pts = rng.uniform(-0.12, 0.12, (8, 2)) + rng.uniform(-0.6, 0.6, 2)
        poly = convex_hull(pts).vertices
        exact = [sh.distance(poly) for sh in obst.shapes]
        want = next((sh for sh, d in zip(obst.shapes, exact, strict=True)
                     if d < obst.clearance), None)  # fmt: skip
        assert obst.blocking(poly) == want
        for sh, d in zip(obst.shapes, exact, strict=True):
            lo = sh.edge_gap([tuple(p) for p in poly])
            assert lo <= d + 1e-12  # a lower bound of the distance
        decided += want is None
    assert 50 < decided < 350  # both verdicts were exercised


def test_moved_obstacles_keep_their_distances():
    from wpsynth.model.support import convex_hull

    rng = np.random.default_rng(3)
    room = Obstacles(0.05, (Rectangle((0.3, -0.2), (0.3, 0.1), 25.0),), (Disc((-0.4, 0.5), 0.1),))
    x, y, a = 1.5, -0.7, math.radians(140.0)
    moved = room.moved(x, y, a)
    c, s = math.cos(a), math.sin(a)
    for _ in range(50):
        poly = convex_hull(rng.uniform(-0.8, 0.8, (6, 2))).vertices
        poly2 = poly @ np.array([[c, s], [-s, c]]) + [x, y]
        for sh, sh2 in zip(room.shapes, moved.shapes, strict=True):
            assert sh2.distance(poly2) == pytest.approx(sh.distance(poly), abs=1e-12)
    back = moved.moved(-(c * x + s * y), s * x - c * y, -a)
    for sh, sh2 in zip(room.shapes, back.shapes, strict=True):
        assert np.allclose(sh.center, sh2.center, atol=1e-12)


def test_a_goal_behind_is_walked_to_backwards_and_matches_brute_force():
    """With backward steps in the library, a goal 0.3 m behind is the cheapest walk found by
    brute force over every sequence (the independent SE(2) walk of the flags), and it walks
    back: no turn, every foot-moving primitive moves its foot backwards."""
    g = small_library(turns=(30,), side_steps=(), lengths=(0.2, -0.2))
    back = [n for n in g.edges if "-0.2" in n]
    assert back, "the library walks backwards"
    goal = (-0.3, 0.0, 0.0)
    plan = plan_goal(g, goal, weight=1.0, perimeter=300, resolution=(1e-4, 0.01))
    got, _ = walk_end(g, plan.names)
    e = pose_error(got, (goal[0], goal[1], 0.0))
    assert e[0] <= TOL[0] and e[1] <= TOL[1]
    (c_bf, n_bf), _ = brute_force(g, (goal[0], goal[1], 0.0), cost(g, plan.names))
    assert n_bf is not None and cost(g, plan.names) == pytest.approx(c_bf, abs=1e-9)
    assert not any("turn" in n for n in plan.names)
    assert all(g.edges[n].advance <= 1e-9 for n in plan.names)


def test_a_cost_bound_prunes_only_walks_that_cost_more():
    """plan_one_way(cost_bound=c): with c the cheapest walk's cost (brute force) the same walk
    is found; below it no walk reaches the goal (the heuristic is admissible, so nothing
    cheaper is cut)."""
    from wpsynth.walk.goal import plan_one_way

    g = small_library()
    names = SEQUENCES["turn left"]
    end, _ = walk_end(g, names)
    goal = (end[0], end[1], math.degrees(end[2]))
    (c_bf, _), _ = brute_force(g, end, cost(g, names))
    opts = {"weight": 1.0, "perimeter": 0, "resolution": (1e-4, 0.01)}
    plan = plan_one_way(g, goal, cost_bound=c_bf + 1e-9, **opts)
    assert not plan.notes and cost(g, plan.names) == pytest.approx(c_bf, abs=1e-9)
    try:
        cut = plan_one_way(g, goal, cost_bound=c_bf - 0.1, **opts)
    except PlanningError:
        return
    assert cut.notes  # only a nearest pose, not the goal
