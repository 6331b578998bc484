"""``wpsynth plan``: a walk planned over a library, verified densely and written."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

from ..errors import WpsynthError
from .common import log


def _pose(text: str | None, flag: str) -> tuple[float, float, float] | None:
    """``X,Y,YAW`` (m, m, deg) of ``--goal`` or ``--start``; None when not given."""
    if text is None:
        return None
    try:
        x, y, yaw = (float(v) for v in text.split(","))
    except ValueError:
        raise WpsynthError(f"{flag}: expected X,Y,YAW (m, m, deg), got {text!r}") from None
    return x, y, yaw


def _check_flags(args: argparse.Namespace) -> None:
    """One of ``--distance``, ``--step-lengths`` and ``--goal``; the output not the database."""
    goal = args.goal if args.scene is None else "the scene's"
    given = [a for a in (args.distance, args.step_lengths, goal) if a is not None]
    if len(given) != 1:
        raise WpsynthError("give exactly one of --distance, --step-lengths and --goal (or --scene)")
    if args.slope and (args.goal is not None or args.scene is not None):
        raise WpsynthError("--slope walks --distance or --step-lengths on one slope")
    if args.obstacles is not None and args.goal is None:
        raise WpsynthError("--obstacles needs --goal")
    if args.obstacles is not None and args.scene is not None:
        raise WpsynthError("--obstacles and --scene: a scene names its keep-out regions itself")
    out = Path(args.output)
    if out.exists() and Path(args.db).exists() and os.path.samefile(out, args.db):
        raise WpsynthError(f"{out}: is the database itself; write the walk elsewhere")


def _gait_length(args: argparse.Namespace, graph) -> float | None:
    """The step length asked for: ``--step-length``, or the gait nearest ``--speed``."""
    from ..library.graph import gait_speeds

    if args.speed is None:
        return args.step_length
    speeds = gait_speeds(graph)
    if not speeds:
        raise WpsynthError(f"--speed: {args.db} has no moving gait (build the [moving] family)")
    L = min(speeds, key=lambda L: abs(speeds[L] - args.speed))
    have = ", ".join(f"{v:.3f}" for v in sorted(speeds.values()))
    print(
        f"gait             L = {L:.3f} m at {speeds[L]:.3f} m/s "
        f"(requested {args.speed:.3f} m/s; have {have})"
    )
    return L


def _plan(args: argparse.Namespace, graph, goal, start, step_length: float | None, scene=None):
    """The plan of the one of ``--goal``, ``--distance`` and ``--step-lengths`` given."""
    from ..walk.planner import plan_distance, plan_step_lengths

    if scene is not None and (scene.boxes or scene.step_overs):  # a straight walk over them
        from ..model.robot import load_robot_from_hdf5
        from ..walk.stairs import plan_stairs

        foot = load_robot_from_hdf5(args.db).foot
        return plan_stairs(graph, scene, scene.start, scene.goal, foot)
    if goal is not None:
        return _plan_goal(args, graph, goal, start, scene)
    if args.distance is not None:
        return plan_distance(graph, args.distance, step_length, slope=args.slope)
    try:
        lengths = [float(x) for x in args.step_lengths.split(",") if x.strip()]
    except ValueError:
        raise WpsynthError(
            f"--step-lengths: expected comma-separated metres, got {args.step_lengths!r}"
        ) from None
    return plan_step_lengths(graph, lengths, slope=args.slope)


def _print_plan(plan) -> None:
    """The plan's summary lines."""
    req = "" if plan.requested is None else f" (requested {plan.requested:.4f} m)"
    print(
        f"plan             {len(plan.names)} primitives, {plan.n_steps} that move a foot, "
        f"{plan.duration:.2f} s, planned in {1e3 * plan.plan_time:.1f} ms"
    )
    if plan.goal is not None and plan.achieved is not None and plan.goal_error is not None:
        gx, gy, gyaw = plan.goal
        ax, ay, ayaw = plan.achieved
        print(f"goal             ({gx:+.4f}, {gy:+.4f}) m, {gyaw:+.2f} deg")
        print(f"achieved         ({ax:+.4f}, {ay:+.4f}) m, {ayaw:+.2f} deg")
        print(f"error            {1e3 * plan.goal_error[0]:.1f} mm, {plan.goal_error[1]:.2f} deg")
        print(f"search           {plan.expansions} expanded, {plan.generated} generated")
    else:
        print(f"distance         {plan.distance:.4f} m{req}")
    lengths = ", ".join(f"{L:.3f}" for L in dict.fromkeys(plan.step_lengths))
    print(f"step lengths     {lengths} m")
    print(f"energy           {plan.energy:.2f} J (sum of the stored primitives)")
    for note in plan.notes:
        print(f"note             {note}")


def _print_segments(walk) -> None:
    """One line per placed primitive: its start time, duration and stance sole's pose."""
    from ..walk.walk import planar_pose

    print(f"{'#':>4}  {'primitive':<34}{'t start':>9}{'duration':>9}  stance sole at (x, y, yaw)")
    for i, sgm in enumerate(walk.segments):
        x, y, yaw = planar_pose(sgm.placement)
        deg = round(np.degrees(yaw), 2) + 0.0  # in (-180, 180], no "-0.00"
        deg = deg + 360.0 if deg <= -180.0 else deg
        print(
            f"{i:>4}  {sgm.primitive.name:<34}{sgm.t0:>9.3f}{sgm.primitive.duration:>9.3f}  "
            f"{sgm.primitive.stance.value:<5} ({x:+.4f}, {y:+.4f}, {deg:+.2f} deg)"
        )


def cmd_plan(args: argparse.Namespace) -> int:
    """Plan a walk over a database, verify it densely, export it (HDF5 + CSV)."""
    from ..library.database import open_database
    from ..library.graph import FlagGraph
    from ..walk.walk import build_walk, verify_walk
    from ..walk.walk_file import write_walk, write_walk_csv

    _check_flags(args)
    goal = _pose(args.goal, "--goal")
    start = _pose(args.start, "--start")
    scene = _scene(args, goal, start)
    if scene is not None:  # --goal and --start override the scene's own (checked there)
        from dataclasses import replace

        goal, start = goal or scene.goal, start or scene.start
        scene = replace(scene, start=start, goal=goal)
    if start is not None:
        start = (start[0], start[1], float(np.radians(start[2])))
    with open_database(args.db) as db:
        full = FlagGraph.from_database(db)
        family = "moving" if "moving" in full.families() and not args.static else "static"
        if goal is not None or args.slope:
            family = "static"  # the turning and side steps, the slopes: static primitives
        graph = full.restricted(family)
        if scene is not None:
            _serve(scene, graph, args.db)  # the stand flag's track width, the robot's foot
        step_length = _gait_length(args, graph)
        on = f", on a {args.slope:+.1f} deg slope" if args.slope else ""
        print(f"family           {family}{on}")
        plan = _plan(args, graph, goal, start, step_length, scene)
        plan.scene = scene
        _print_plan(plan)
        walk = build_walk(db, plan, args.name, start=start)
    _print_segments(walk)
    log(f"[wpsynth] sampling the walk on a {1e3 * walk.grid_step():.1f} ms grid ...")
    samples = walk.sample()
    if args.no_verify:
        print("verification     skipped (--no-verify): nothing written", file=sys.stderr)
        return 0
    log(f"[wpsynth] dense 1 kHz verification of {walk.duration:.1f} s ...")
    report = verify_walk(walk, samples)
    print(report.summary() if args.verbose else report.summary().splitlines()[-1])
    if not report.passed:
        for f in report.failures():
            print(f"  fails: {f}", file=sys.stderr)
        print("error: the walk fails the dense verification; nothing written", file=sys.stderr)
        return 3
    out = Path(args.output)
    write_walk(out, walk, args.db, samples, report)
    csv_path = Path(args.csv) if args.csv else out.with_suffix(".csv")
    write_walk_csv(csv_path, walk.biped, samples)
    print(f"written          {out}:/walks/{walk.name} ({samples['t'].size} samples), {csv_path}")
    return 0


def _scene(args: argparse.Namespace, goal, start):
    """The scene of ``--scene`` (checked on its own), or None; it must name a goal when
    ``--goal`` does not.
    """
    if args.scene is None:
        return None
    from ..walk.scene import load_scene

    scene = load_scene(args.scene)
    if goal is None and scene.goal is None:
        raise WpsynthError(f"{args.scene}: the scene names no [goal]; give --goal X,Y,YAW")
    print(
        f"scene            {len(scene.boxes)} boxes, {len(scene.slopes)} slopes, "
        f"{len(scene.step_overs)} step-overs, {len(scene.keep_out)} keep-out regions "
        f"({args.scene})"
    )
    return scene


def _serve(scene, graph, db: str) -> None:
    """The scene checked for the robot of ``db`` and served by ``graph`` (one line if not)."""
    from ..model.robot import load_robot_from_hdf5
    from ..motion.flags import parse_flag
    from ..walk.planner import standing_flag
    from ..walk.scene import Terrain, serve
    from ..walk.stairs import stair_terrain, step_over_terrain

    w = parse_flag(standing_flag(graph, None)).track_width
    terrain = Terrain(
        risers=tuple(sorted({abs(h) for h, _ in stair_terrain(graph)})),
        slopes=tuple(sorted({abs(a) for a in graph.slopes()})),
        step_overs=step_over_terrain(graph),
    )
    serve(scene, load_robot_from_hdf5(db).foot, w, terrain)


def _plan_goal(args: argparse.Namespace, graph, goal: tuple[float, ...], start=None, scene=None):
    """The plan of ``wpsynth plan --goal`` (with ``--obstacles``). With ``--start`` the goal
    and the obstacles are in the world frame of the start pose, like the walk: they are planned
    in the frame of the first standing posture and the plan's goal, achieved pose and obstacles
    are mapped back.
    """
    import math

    from ..model.robot import load_robot_from_hdf5
    from ..walk.goal import plan_goal
    from ..walk.obstacles import load_obstacles
    from ..walk.poses import compose, relative_to

    obstacles = load_obstacles(args.obstacles) if args.obstacles is not None else None
    if scene is not None and len(scene.keep_out):  # its keep-out regions
        obstacles = scene.keep_out
    foot = load_robot_from_hdf5(args.db).foot
    if obstacles is not None:
        print(
            f"obstacles        {len(obstacles.rectangles)} rectangles, {len(obstacles.discs)} "
            f"discs, clearance {obstacles.clearance:.3f} m ({obstacles.source})"
        )
    if start is None:
        return plan_goal(graph, goal, obstacles, foot=foot)
    # the goal and the obstacles in the frame of the start pose, the achieved pose back
    gx, gy, gyaw = relative_to(start, (goal[0], goal[1], math.radians(goal[2])))
    inner = None if obstacles is None else obstacles.moved(*relative_to(start, (0.0, 0.0, 0.0)))
    plan = plan_goal(graph, (gx, gy, math.degrees(gyaw)), inner, foot=foot)
    ax, ay, ayaw = compose(start, (*plan.achieved[:2], math.radians(plan.achieved[2])))
    plan.goal = tuple(float(v) for v in goal)
    plan.achieved = (ax, ay, math.degrees(ayaw))
    plan.obstacles = obstacles
    return plan


def add_parsers(sub) -> None:
    """``plan``."""
    pn = sub.add_parser("plan", help="plan, verify and export a walk (a distance or a goal pose)")
    pn.add_argument("db", help="primitive database (wpsynth build)")
    pn.add_argument(
        "--distance", type=float, help="forward displacement of the feet [m] (< 0: backwards)"
    )
    pn.add_argument(
        "--goal",
        metavar="X,Y,YAW",
        help="stand at this pose (m, m, deg; world frame of the first standing posture), "
        "static family",
    )
    pn.add_argument("--obstacles", metavar="FILE", help="--goal: obstacles (TOML) to walk around")
    pn.add_argument(
        "--scene",
        metavar="FILE",
        help="a scene (TOML: boxes, slopes, step-overs, keep-out regions, start, goal) to plan "
        "through; --goal and --start override its own",
    )
    pn.add_argument(
        "--slope",
        type=float,
        default=0.0,
        help="walk on a slope of this angle [deg] (> 0: up; the library's [slopes]); the walk's "
        "frame is the slope's plane, and --distance is measured along it",
    )
    pn.add_argument("--step-length", type=float, help="preferred step length [m]")
    pn.add_argument(
        "--step-lengths",
        help="explicit step lengths [m], comma-separated (backwards: --step-lengths=-0.1,-0.15)",
    )
    pn.add_argument(
        "--speed", type=float, help="walk the moving gait whose average speed is closest [m/s]"
    )
    pn.add_argument(
        "--static",
        action="store_true",
        help="the static family: stop in a statically stable posture after every primitive",
    )
    pn.add_argument(
        "--start",
        metavar="X,Y,YAW",
        help="world pose of the first standing posture (midway between the feet) [m, m, deg]",
    )
    pn.add_argument("-o", "--output", default="walk.h5", help="walk file (default: walk.h5)")
    pn.add_argument("--csv", help="CSV file (default: the output with suffix .csv)")
    pn.add_argument("--name", default="walk", help="walk name in the file (default: walk)")
    pn.add_argument("--no-verify", action="store_true", help="plan only; write nothing")
    pn.add_argument("-v", "--verbose", action="store_true", help="print every check")
    pn.set_defaults(func=cmd_plan)
