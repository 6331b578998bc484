"""Command-line interface: ``wpsynth robot|solve|verify|plot|build|ls|plan|view|export|...``."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

from .errors import WpsynthError


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _pairs(values: list[str], flag: str, conv=float) -> dict:
    out = {}
    for v in values or []:
        k, sep, x = v.partition("=")
        if not sep or not k:
            raise WpsynthError(f"{flag} {v!r}: expected NAME=VALUE")
        try:
            out[k] = conv(x)
        except ValueError as exc:
            raise WpsynthError(f"{flag} {v!r}: {exc}") from exc
    return out


def _init_options(args: argparse.Namespace):
    from .model.robot import LimitOverride
    from .model.robot_init import InitOptions

    limits: dict[str, dict] = {}
    for flag, key, conv in (
        ("--position", "position", lambda x: tuple(float(y) for y in x.split(","))),
        ("--velocity", "velocity", float),
        ("--effort", "effort", float),
    ):
        for j, v in _pairs(getattr(args, key), flag, conv).items():
            limits.setdefault(j, {})[key] = v
    two = lambda v, flag: tuple(v.split(",")) if v else None  # noqa: E731
    for flag, v in (("--feet", args.feet), ("--sole-frames", args.sole_frames)):
        if v and len(v.split(",")) != 2:
            raise WpsynthError(f"{flag} {v!r}: expected LEFT,RIGHT")
    return InitOptions(
        name=args.name,
        srdf=("" if args.no_srdf else args.srdf),
        feet=two(args.feet, "--feet"),
        sole_frames=two(args.sole_frames, "--sole-frames"),
        sole_from_geometry=args.sole_from_geometry,
        inset=None if args.inset is None else args.inset / 1000.0,
        pairs=_pairs(args.pair, "--pair", str),
        lock=_pairs(args.lock, "--lock"),
        mirror_locked=args.mirror_locked,
        track_width=args.track_width,
        hip_height_ratio=args.hip_height_ratio,
        limits={j: LimitOverride(**v) for j, v in limits.items()},
        friction=args.friction,
    )


def cmd_robot_init(args: argparse.Namespace) -> int:
    """``wpsynth robot init SOURCE -o FILE``: work out and write a robot file."""
    from .model.robot_init_file import init_robot, robot_file_text

    if not args.source or not args.output:
        raise WpsynthError("usage: wpsynth robot init SOURCE -o problems/<name>/robot.toml")
    out = Path(args.output)
    if out.exists() and not args.force:
        raise WpsynthError(f"{out}: exists (give --force to overwrite)")
    res = init_robot(args.source, out, _init_options(args))
    for topic, lines in res.notes.items():
        for line in lines:
            print(f"{topic:8s} {line}")
    argv = sys.argv[3:] if sys.argv[1:3] == ["robot", "init"] else [args.source, "..."]
    command = "wpsynth robot init " + " ".join(argv)
    text = robot_file_text(res, out, command)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    print(f"wrote {out}; check it with: wpsynth robot {out}")
    return 0


def cmd_library(args: argparse.Namespace) -> int:
    """``wpsynth library init FOLDER``: write FOLDER/library.toml scaled to its robot."""
    from .library.scaling import library_text

    out = Path(args.folder) / "library.toml"
    if out.exists() and not args.force:
        raise WpsynthError(f"{out}: exists (give --force to overwrite)")
    text = library_text(args.folder)
    out.write_text(text)
    print("".join(ln[2:] + "\n" for ln in text.splitlines() if ln.startswith("# ")), end="")
    print(f"wrote {out}")
    return 0


def cmd_robot(args: argparse.Namespace) -> int:
    """Print a robot summary (``wpsynth robot init ...`` writes a robot file)."""
    from .model.robot import load_robot

    if args.robot == "init":
        return cmd_robot_init(args)
    if args.source:
        raise WpsynthError(f"wpsynth robot: unexpected argument {args.source!r}")

    b = load_robot(args.robot)
    s = b.summary()
    com = s["com"]
    print(f"robot            {s['name']}  ({args.robot})")
    print(f"mass             {s['mass']:.3f} kg")
    print(f"height           {s['height']:.3f} m (highest link origin or visual top, nominal)")
    print(
        f"leg DoF          left {s['leg_dof']['left']}, right {s['leg_dof']['right']} "
        f"({s['n_joints']} actuated joints)"
    )
    print(f"foot             {s['foot_size'][0]:.3f} x {s['foot_size'][1]:.3f} m (length x width)")
    print(f"track width      {s['track_width']:.4f} m (nominal posture)")
    print(
        f"CoM (nominal)    x {com[0]:+.4f}  y {com[1]:+.4f}  z {com[2]:.4f} m "
        "(base above the world origin, soles flat on the floor)"
    )
    verdict = "statically stable" if s["statically_stable"] else "NOT statically stable"
    print(
        f"nominal posture  {verdict}: FCoM {1000 * s['static_margin']:.1f} mm inside the "
        "double-support polygon"
    )
    print(f"friction         {b.friction}")
    return 0


def _solve_one(spec_path: str | Path):
    from .library.build import solve_verified
    from .synthesis.spec import load_spec
    from .synthesis.synthesizer import synthesizer_for

    spec = load_spec(spec_path)
    syn = synthesizer_for(spec)
    _log(f"[wpsynth] {spec.name}: boundary postures ...")
    syn.boundary(spec)
    _log(f"[wpsynth] {spec.name}: building the NLP ...")
    syn.build(spec)
    _log(f"[wpsynth] {spec.name}: solving with Ipopt and verifying ...")
    rec = solve_verified(spec)
    prim, report = rec.prim, rec.report
    if report is not None:
        prim.verification = report.to_dict()
    return spec, syn.biped, prim, rec.stats, rec.samples, report


def _print_solve_summary(prim, stats, report) -> None:
    print(f"primitive        {prim.name}  ({prim.kind}, stance {prim.stance.value})")
    print(f"flags            {prim.start_flag} -> {prim.end_flag}")
    print(f"solver           {stats['status']}, {stats['iterations']} iterations")
    print(f"time             build {stats['build_time']:.2f} s, solve {stats['solve_time']:.2f} s")
    if report is None:
        return
    print(
        f"energy           {report.mechanical_energy:.3f} J mechanical, "
        f"{report.positive_work:.3f} J positive work"
    )
    cot = report.cost_of_transport
    print(f"cost of transport {cot:.4f}" if cot is not None else "cost of transport n/a")
    print(f"min ZMP margin   {1000 * report.min_zmp_margin:.2f} mm (dense 1 kHz grid)")
    print(f"verification     {'PASSED' if report.passed else 'FAILED'}")


def cmd_solve(args: argparse.Namespace) -> int:
    """Solve one specification, verify it, write it if it passes."""
    from .library.database import write_primitives

    spec, biped, prim, stats, samples, report = _solve_one(args.spec)
    _print_solve_summary(prim, stats, report)
    if not stats["found"]:
        print(
            f"error: Ipopt did not converge ({stats['status']}); nothing written", file=sys.stderr
        )
        if stats.get("violations"):
            print(f"  largest violations at its last point: {stats['violations']}", file=sys.stderr)
        return 2
    if not report.passed:
        for f in report.failures():
            print(f"  fails: {f}", file=sys.stderr)
        print("error: the primitive fails the dense verification; nothing written", file=sys.stderr)
        return 3
    if args.output:
        write_primitives(Path(args.output), biped, [(prim, samples, report)], replace=True)
        print(f"written          {args.output}:/primitives/{prim.name}")
    return 0


def cmd_verify(args: argparse.Namespace) -> int:
    """Re-run the dense verification on the primitives (and gaits) of a file."""
    from .check.verify import verify
    from .library.database import open_database
    from .model.robot import load_robot_from_hdf5
    from .walk.gait import gait_names, load_gait, read_gait, verify_gait

    worst = 0
    gaits = gait_names(args.file)
    with open_database(args.file) as db:
        biped = load_robot_from_hdf5(args.file)
        if args.name is None:
            names = db.names()
        else:
            names = [] if args.name in gaits else [args.name]
        for name in names:
            prim = db.primitive(name)
            rep = verify(prim, biped, db.samples(name))
            print(f"{name}: {'PASSED' if rep.passed else 'FAILED'}")
            print(rep.summary())
            if not rep.passed:
                worst = 3
    for g in gaits:
        if args.name is not None and g != args.name:
            continue
        gait = load_gait(args.file, g)
        rep = verify_gait(gait, read_gait(args.file, g).samples)
        print(f"gait {g}: {'PASSED' if rep.passed else 'FAILED'}")
        print(rep.summary())
        if not rep.passed:
            worst = 3
    return worst


def cmd_plot(args: argparse.Namespace) -> int:
    """Draw the report-style figures of a primitive."""
    from .library.database import open_database
    from .model.robot import load_robot_from_hdf5
    from .replay.plotting import save_primitive_figures
    from .walk.gait import gait_names

    gaits = gait_names(args.file)
    if gaits and (args.name is None or args.name in gaits):
        return _plot_gait(args, args.name or gaits[0])
    with open_database(args.file) as db:
        biped = load_robot_from_hdf5(args.file)
        if not db.names():
            print(f"error: {args.file}: no primitives to plot", file=sys.stderr)
            return 2
        name = args.name or db.names()[0]
        prim = db.primitive(name)
        samples = db.samples(name)
    out = Path(args.output or ".")
    out.mkdir(parents=True, exist_ok=True)
    for p in save_primitive_figures(prim, biped, samples, out, name):
        print(p)
    return 0


def _plot_gait(args: argparse.Namespace, name: str) -> int:
    from .model.robot import load_robot_from_hdf5
    from .replay.plotting import save_gait_figures
    from .walk.gait import read_gait
    from .walk.obstacles import read_gait_obstacles

    gf = read_gait(args.file, name)
    biped = load_robot_from_hdf5(args.file)
    out = Path(args.output or ".")
    obst = read_gait_obstacles(args.file, name)
    for p in save_gait_figures(biped, gf.samples, gf.footsteps, gf.sequence, out, name, obst):
        print(p)
    return 0


def cmd_plan(args: argparse.Namespace) -> int:
    """Plan a straight walk over a database, verify it densely, export it (HDF5 + CSV)."""
    from .library.database import open_database
    from .library.graph import FlagGraph, gait_speeds
    from .walk.gait import build_gait, planar_pose, verify_gait, write_gait, write_gait_csv
    from .walk.planner import plan_distance, plan_step_lengths

    given = [a for a in (args.distance, args.step_lengths, args.goal) if a is not None]
    if len(given) != 1:
        print("error: give exactly one of --distance, --step-lengths and --goal", file=sys.stderr)
        return 2
    if args.obstacles is not None and args.goal is None:
        print("error: --obstacles needs --goal", file=sys.stderr)
        return 2
    goal = None
    if args.goal is not None:
        try:
            goal = tuple(float(x) for x in args.goal.split(","))
        except ValueError:
            goal = ()
        if len(goal) != 3:
            print(
                f"error: --goal: expected X,Y,YAW (m, m, deg), got {args.goal!r}", file=sys.stderr
            )
            return 2
    start = None
    if args.start is not None:
        try:
            x, y, yaw_deg = (float(v) for v in args.start.split(","))
        except ValueError:
            print(
                f"error: --start: expected X,Y,YAW (m, m, deg), got {args.start!r}", file=sys.stderr
            )
            return 2
        start = (x, y, np.radians(yaw_deg))
    out = Path(args.output)
    if out.exists() and Path(args.db).exists() and os.path.samefile(out, args.db):
        print(f"error: {out}: is the database itself; write the gait elsewhere", file=sys.stderr)
        return 2
    with open_database(args.db) as db:
        full = FlagGraph.from_database(db)
        family = "moving" if "moving" in full.families() and not args.static else "static"
        if goal is not None:
            family = "static"  # the turning and side steps are static primitives
        graph = full.restricted(family)
        step_length = args.step_length
        if args.speed is not None:
            speeds = gait_speeds(graph)
            if not speeds:
                print(
                    f"error: --speed: {args.db} has no moving gait (build the [moving] family)",
                    file=sys.stderr,
                )
                return 2
            step_length = min(speeds, key=lambda L: abs(speeds[L] - args.speed))
            print(
                f"gait             L = {step_length:.3f} m at {speeds[step_length]:.3f} m/s "
                f"(requested {args.speed:.3f} m/s; have "
                + ", ".join(f"{v:.3f}" for v in sorted(speeds.values()))
                + ")"
            )
        print(f"family           {family}")
        if goal is not None:
            plan = _plan_goal(args, graph, goal, start)
        elif args.distance is not None:
            plan = plan_distance(graph, args.distance, step_length)
        else:
            try:
                lengths = [float(x) for x in args.step_lengths.split(",") if x.strip()]
            except ValueError:
                print(
                    f"error: --step-lengths: expected comma-separated metres, got "
                    f"{args.step_lengths!r}",
                    file=sys.stderr,
                )
                return 2
            plan = plan_step_lengths(graph, lengths)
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
            print(
                f"error            {1e3 * plan.goal_error[0]:.1f} mm, {plan.goal_error[1]:.2f} deg"
            )
            print(f"search           {plan.expansions} expanded, {plan.generated} generated")
        else:
            print(f"distance         {plan.distance:.4f} m{req}")
        print(
            f"step lengths     {', '.join(f'{L:.3f}' for L in dict.fromkeys(plan.step_lengths))} m"
        )
        print(f"energy           {plan.energy:.2f} J (sum of the stored primitives)")
        for note in plan.notes:
            print(f"note             {note}")
        gait = build_gait(db, plan, args.name, start=start)
    print(f"{'#':>4}  {'primitive':<34}{'t start':>9}{'duration':>9}  stance sole at (x, y, yaw)")
    for i, sgm in enumerate(gait.segments):
        x, y, yaw = planar_pose(sgm.placement)
        deg = round(np.degrees(yaw), 2) + 0.0  # in (-180, 180], no "-0.00"
        deg = deg + 360.0 if deg <= -180.0 else deg
        print(
            f"{i:>4}  {sgm.primitive.name:<34}{sgm.t0:>9.3f}{sgm.primitive.duration:>9.3f}  "
            f"{sgm.primitive.stance.value:<5} ({x:+.4f}, {y:+.4f}, {deg:+.2f} deg)"
        )
    _log(f"[wpsynth] sampling the gait on a {1e3 * gait.grid_step():.1f} ms grid ...")
    samples = gait.sample()
    if args.no_verify:
        print("verification     skipped (--no-verify): nothing written", file=sys.stderr)
        return 0
    _log(f"[wpsynth] dense 1 kHz verification of {gait.duration:.1f} s ...")
    report = verify_gait(gait, samples)
    print(report.summary() if args.verbose else report.summary().splitlines()[-1])
    if not report.passed:
        for f in report.failures():
            print(f"  fails: {f}", file=sys.stderr)
        print("error: the gait fails the dense verification; nothing written", file=sys.stderr)
        return 3
    write_gait(out, gait, args.db, samples, report)
    csv_path = Path(args.csv) if args.csv else out.with_suffix(".csv")
    write_gait_csv(csv_path, gait.biped, samples)
    print(f"written          {out}:/gaits/{gait.name} ({samples['t'].size} samples), {csv_path}")
    return 0


def _plan_goal(args: argparse.Namespace, graph, goal: tuple[float, ...], start=None):
    """The plan of ``wpsynth plan --goal`` (with ``--obstacles``). With ``--start`` the goal
    and the obstacles are in the world frame of the start pose, like the walk: they are planned
    in the frame of the first standing posture and the plan's goal, achieved pose and obstacles
    are mapped back.
    """
    import math

    from .model.robot import load_robot_from_hdf5
    from .walk.goal import plan_goal
    from .walk.obstacles import load_obstacles
    from .walk.poses import compose, relative_to

    obstacles = load_obstacles(args.obstacles) if args.obstacles is not None else None
    foot = load_robot_from_hdf5(args.db).foot
    if obstacles is not None:
        print(
            f"obstacles        {len(obstacles.rectangles)} rectangles, {len(obstacles.discs)} "
            f"discs, clearance {obstacles.clearance:.3f} m ({args.obstacles})"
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


def cmd_build(args: argparse.Namespace) -> int:
    """Synthesise a robot folder's library into one database (parallel, resumable)."""
    from .library.build import build_library

    rows = build_library(
        args.folder,
        args.output,
        workers=args.workers,
        scheduler=args.scheduler,
        mirror=not args.no_mirror,
        continuation=args.continue_,
        reuse=not args.fresh,
    )
    print(f"{'primitive':<44}{'status':<22}{'iter':>6}{'time s':>8}{'energy J':>10}{'ZMP mm':>8}")
    for r in rows:
        it = "" if r.iterations is None else str(r.iterations)
        sec = "" if r.seconds is None else f"{r.seconds:.1f}"
        en = "" if r.energy is None else f"{r.energy:.2f}"
        zm = "" if r.margin is None else f"{1000 * r.margin:.1f}"
        print(f"{r.name:<44}{r.status:<22}{it:>6}{sec:>8}{en:>10}{zm:>8}")
    bad = [r for r in rows if r.status not in ("verified", "stored")]
    print(f"{len(rows) - len(bad)} of {len(rows)} primitives verified and stored in {args.output}")
    return 3 if bad else 0


def _finite(x: float | None) -> float | None:
    """A number for JSON: None for NaN, infinity or a missing value."""
    if x is None:
        return None
    x = float(x)
    return x if np.isfinite(x) else None


def print_table(headers: list[str], rows: list[list[str]], right: set[int] = frozenset()) -> None:
    """Print rows under headers in aligned columns (the columns of ``right`` right-aligned)."""
    widths = [max([len(h)] + [len(r[j]) for r in rows]) for j, h in enumerate(headers)]

    def line(cells: list[str]) -> str:
        return "  ".join(
            c.rjust(w) if j in right else c.ljust(w)
            for j, (c, w) in enumerate(zip(cells, widths, strict=True))
        ).rstrip()

    print(line(headers))
    for r in rows:
        print(line(r))


def ls_record(path: str | Path) -> dict:
    """What ``wpsynth ls --json`` prints: the file's robot, primitives and gaits."""
    from .library.database import open_database
    from .library.graph import in_family
    from .walk.gait import gait_names, read_gait

    with open_database(path) as db:
        prims = [
            {
                "name": e.name,
                "family": "moving" if in_family(e, "moving") else "static",
                "kind": e.kind,
                "stance": e.stance.value,
                "duration": e.duration,
                "mechanical_energy": _finite(e.mechanical_energy),
                "min_zmp_margin": _finite(e.min_zmp_margin),
                "solver_status": e.solver_status,
                "iterations": e.iterations,
                "verified": e.verified,
                "mirrored_from": e.mirrored_from,
                "start_flag": e.start_flag,
                "end_flag": e.end_flag,
                "forward_speed": _finite(db.attribute(e.name, "forward_speed")),
                "feet_cost_of_transport": _finite(db.attribute(e.name, "feet_cost_of_transport")),
            }
            for e in (db.entry(n) for n in db.names())
        ]
        robot = db.robot_name
    gaits = []
    for g in gait_names(path):
        gf = read_gait(path, g, samples=False)
        a = gf.attrs
        gaits.append(
            {
                "name": g,
                "duration": float(a["duration"]),
                "distance": float(a["distance"]),
                "mechanical_energy": _finite(a["mechanical_energy"]),
                "min_zmp_margin": _finite(a["min_zmp_margin"]),
                "verified": bool(a["verified"]),
                "primitives": [str(n) for n in gf.sequence["name"]],
            }
        )
    return {"file": str(path), "robot": robot, "primitives": prims, "gaits": gaits}


def cmd_ls(args: argparse.Namespace) -> int:
    """List the primitives (and gaits) of a file: an aligned table, or JSON (``--json``)."""
    import json

    rec = ls_record(args.db)
    if args.json:
        print(json.dumps(rec, indent=2))
        return 0

    def num(x: float | None, fmt: str, scale: float = 1.0) -> str:
        return "n/a" if x is None else format(scale * x, fmt)

    rows = [
        [
            p["name"],
            p["family"],
            p["kind"],
            p["stance"],
            num(p["duration"], ".2f"),
            num(p["mechanical_energy"], ".2f"),
            num(p["min_zmp_margin"], ".1f", 1000.0),
            p["solver_status"]
            + (f" (mirror of {p['mirrored_from']})" if p["mirrored_from"] else ""),
            f"{p['start_flag']} -> {p['end_flag']}",
        ]
        for p in rec["primitives"]
    ]
    print_table(
        [
            "name",
            "family",
            "kind",
            "stance",
            "T s",
            "energy J",
            "ZMP mm",
            "status",
            "start flag -> end flag",
        ],
        rows,
        right={4, 5, 6},
    )
    for g in rec["gaits"]:
        print(
            f"gait {g['name']}: {g['duration']:.2f} s, {g['distance']:.4f} m, "
            f"{num(g['mechanical_energy'], '.2f')} J, ZMP margin "
            f"{num(g['min_zmp_margin'], '.1f', 1000.0)} mm, {len(g['primitives'])} primitives, "
            f"{'verified' if g['verified'] else 'NOT verified'}"
        )
    return 0


def _rate(args: argparse.Namespace) -> float | None:
    """``--rate``: keyframes per second, 0 for every stored sample."""
    from .errors import ViewError

    if args.rate < 0:
        raise ViewError(
            f"--rate: need keyframes per second >= 0 (0: every sample), got {args.rate}"
        )
    return None if args.rate == 0 else args.rate


def cmd_view(args: argparse.Namespace) -> int:
    """Write the 3-D page of a primitive or gait, or serve a whole file's pages live."""
    from .view.motion import load_motion
    from .view.page import write_page

    if args.serve:
        from .view.serve import LibraryServer

        server = LibraryServer(args.file, args.host, args.port, args.name, _rate(args))
        print(f"serving          {args.file} at {server.url} (Ctrl-C ends)", flush=True)
        try:
            server.serve_forever()
        finally:
            server.close()
        return 0
    motion = load_motion(args.file, args.name)
    out = Path(args.output or f"{motion.name}.html")
    _log(f"[wpsynth] {motion.kind} {motion.name}: {len(motion.t)} samples, {motion.duration:.2f} s")
    write_page(motion, out, _rate(args))
    print(
        f"written          {out} ({out.stat().st_size / 1e6:.1f} MB, {motion.kind} {motion.name})"
    )
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    """Export a primitive or gait for a robot: a ROS 2 bag."""
    from .view.motion import load_motion
    from .view.ros2 import TOPICS, write_ros2_bag

    motion = load_motion(args.file, args.name)
    out = write_ros2_bag(motion, args.ros2_bag, args.storage)
    n = len(motion.t)
    print(f"written          {out} (ROS 2 bag, {args.storage}; {motion.kind} {motion.name})")
    for topic, kind in TOPICS.items():
        count = n if topic in ("/joint_states", "/tf") else 1
        print(f"  {topic:<20}{kind:<40}{count:>7} messages")
    return 0


def cmd_next(args: argparse.Namespace) -> int:
    """Primitives that may follow NAME (start flag = NAME's end flag)."""
    from .library.database import open_database

    with open_database(args.db) as db:
        if args.name not in db.names():
            print(f"error: {args.db}: no primitive {args.name!r}", file=sys.stderr)
            return 2
        end = db.entry(args.name).end_flag
        nxt = db.successors(args.name)
        print(f"{args.name} ends at {end}; {len(nxt)} successors:")
        for e in nxt:
            print(f"  {e.name:<36}{e.kind:<11}-> {e.end_flag}")
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    """Replay primitives or gaits of a file in MuJoCo; 0 only if every replay passes."""
    if args.video:
        os.environ.setdefault("MUJOCO_GL", "egl")  # headless OpenGL for MuJoCo's renderer
    from .errors import SimulationError
    from .model.robot import load_robot_from_hdf5
    from .replay import (
        SimulationParameters,
        build_sim_model,
        replay,
        run_samples,
        save_video,
        select_runs,
        video_paths,
    )

    runs = select_runs(args.db, args.names, args.gait or ())
    if args.kp_per_kg < 0 or args.kd_per_kg < 0:
        raise SimulationError(f"{args.db}: --kp-per-kg and --kd-per-kg must be >= 0")
    if not 0 < args.timestep <= 0.005:
        raise SimulationError(f"{args.db}: --timestep must be in (0, 0.005] s, got {args.timestep}")
    videos = video_paths(args.video, [n for _, n in runs]) if args.video else {}
    biped = load_robot_from_hdf5(args.db)
    params = SimulationParameters(
        kp_per_kg=args.kp_per_kg,
        kd_per_kg=args.kd_per_kg,
        timestep=args.timestep,
        integrator=args.integrator,
        stabilise=args.stabilise,
    )
    sim = build_sim_model(biped, params)
    failed = 0
    for kind, name in runs:
        rep = replay(biped, run_samples(args.db, kind, name), name=f"{kind} {name}", sim=sim)
        print(rep.summary(), flush=True)
        if name in videos:
            print(f"  video {videos[name]} ({save_video(sim, rep, videos[name])})", flush=True)
        failed += not rep.passed
    print(f"{len(runs) - failed} of {len(runs)} replays passed the physics checks")
    return 3 if failed else 0


def cmd_compile(args: argparse.Namespace) -> int:
    """Compile (or find in the cache) the per-sample functions a folder or spec needs."""
    from .library.build import folder_specs
    from .model.robot import load_robot
    from .synthesis.compiled import CompiledRobot
    from .synthesis.layouts import sample_kinds
    from .synthesis.spec import load_spec

    path = Path(args.path)
    specs = folder_specs(path) if path.is_dir() else [load_spec(path)]
    biped = load_robot(specs[0].robot_path)
    kinds = sorted({k for s in specs for k in sample_kinds(s)}, key=str)
    if args.both_sides:
        kinds = sorted(
            {(side, k) for _, k in kinds for side in (kinds[0][0], kinds[0][0].other)}, key=str
        )
    comp = CompiledRobot(biped)
    dt = comp.ensure(kinds)
    for stance, k in kinds:
        folder, _ = comp._folder(stance, k)  # noqa: SLF001
        print(f"{biped.name} stance {stance.value}, {k} contact points: {folder}")
    print(f"{'compiled in ' + format(dt, '.1f') + ' s' if dt else 'all cached'}")
    return 0


def cmd_cache(args: argparse.Namespace) -> int:
    """What the caches hold; ``--prune`` deletes the entries this code can never use."""
    from .library.caches import cache_usage, prune

    usage = cache_usage()
    mb = 1e-6
    print(f"{'cache':9s} {'entries':>7s} {'MB':>8s} {'unusable':>8s} {'MB':>8s}  folder")
    for u in usage:
        print(
            f"{u.name:9s} {u.entries:7d} {u.size * mb:8.1f} {len(u.unusable):8d} "
            f"{u.unusable_size * mb:8.1f}  {u.folder}"
        )
    if args.prune:
        count, freed = prune(usage)
        print(f"pruned {count} unusable entries, {freed * mb:.1f} MB freed")
    elif any(u.unusable for u in usage):
        print(
            "unusable: made by other code or versions, unreadable, or left over; "
            "--prune deletes them"
        )
    return 0


def _robot_and_library_parsers(sub) -> None:
    """``wpsynth robot [init]`` and ``wpsynth library init``."""
    r = sub.add_parser(
        "robot", help="print a robot summary, or `robot init SOURCE -o FILE` to write a robot file"
    )
    r.add_argument("robot", help="robot file (problems/<robot>/robot.toml), or `init`")
    r.add_argument("source", nargs="?", help="init: a URDF path or example-robot-data:<path>")
    _robot_init_flags(r.add_argument_group("robot init (every guess is printed; see the file)"))
    r.set_defaults(func=cmd_robot)
    li = sub.add_parser("library", help="`library init FOLDER`: a library.toml scaled to its robot")
    li.add_argument("action", choices=["init"])
    li.add_argument("folder", help="robot folder with a robot.toml (problems/<robot>)")
    li.add_argument("--force", action="store_true", help="overwrite an existing library.toml")
    li.set_defaults(func=cmd_library)


def _robot_init_flags(g) -> None:
    g.add_argument("-o", "--output", help="robot file to write (problems/<name>/robot.toml)")
    g.add_argument("--force", action="store_true", help="overwrite an existing file")
    g.add_argument("--name", help="robot name (default: the output folder's name)")
    g.add_argument("--srdf", help="SRDF with the reference posture (default: found beside)")
    g.add_argument("--no-srdf", action="store_true", help="lock at zero, ignore any SRDF")
    g.add_argument("--feet", metavar="LEFT,RIGHT", help="the links that end the two legs")
    g.add_argument("--sole-frames", metavar="LEFT,RIGHT", help="existing sole frames to use")
    g.add_argument(
        "--sole-from-geometry", action="store_true", help="new sole frames on the feet's faces"
    )
    g.add_argument(
        "--inset", type=float, metavar="MM", help="foot rectangle inset [mm] (mesh 3, box 0)"
    )
    g.add_argument("--pair", action="append", metavar="LEFT=RIGHT", help="mirror partner")
    g.add_argument("--lock", action="append", metavar="JOINT=RAD", help="locked position")
    g.add_argument(
        "--mirror-locked", action="store_true", help="right/centre locks: mirror of the left's"
    )
    g.add_argument("--track-width", type=float, metavar="M", help="nominal track width [m]")
    g.add_argument(
        "--hip-height-ratio", type=float, metavar="R", help="nominal / straight hip height (0.953)"
    )
    g.add_argument("--position", action="append", metavar="JOINT=LO,HI", help="limit override")
    g.add_argument("--velocity", action="append", metavar="JOINT=RAD_S", help="limit override")
    g.add_argument("--effort", action="append", metavar="JOINT=NM", help="limit override")
    g.add_argument("--friction", type=float, default=0.7, help="friction coefficient (0.7)")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``wpsynth``."""
    from .replay.mjcf import INTEGRATORS

    p = argparse.ArgumentParser(prog="wpsynth", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    _robot_and_library_parsers(sub)
    s = sub.add_parser("solve", help="synthesise, verify and store one primitive")
    s.add_argument("spec", help="primitive specification (TOML)")
    s.add_argument("-o", "--output", help="HDF5 file to write (only if verified)")
    s.set_defaults(func=cmd_solve)
    v = sub.add_parser("verify", help="dense verification of stored primitives and gaits")
    v.add_argument("file")
    v.add_argument("name", nargs="?")
    v.set_defaults(func=cmd_verify)
    pl = sub.add_parser("plot", help="report-style figures of a primitive")
    pl.add_argument("file")
    pl.add_argument("name", nargs="?")
    pl.add_argument("-o", "--output", help="output folder (default: .)")
    pl.set_defaults(func=cmd_plot)
    b = sub.add_parser("build", help="synthesise a robot folder's primitives into a database")
    b.add_argument("folder")
    b.add_argument("-o", "--output", required=True)
    b.add_argument("--workers", type=int, default=None, help="processes (default: cores)")
    b.add_argument("--scheduler", default=None, help="Dask distributed scheduler address")
    b.add_argument("--no-mirror", action="store_true", help="solve right primitives too")
    b.add_argument(
        "--continue",
        dest="continue_",
        action="store_true",
        help="start each step length from its neighbour's optimum, continued (the middle "
        "length of a family cold): faster, other local optima (docs/benchmarks.md)",
    )
    b.add_argument(
        "--fresh",
        action="store_true",
        help="solve every specification again, even when the cache of solved primitives has "
        "it (and refresh the cache); cached ones are verified again before they are written",
    )
    b.set_defaults(func=cmd_build)
    ca_ = sub.add_parser("cache", help="what the caches hold (--prune: delete unusable entries)")
    ca_.add_argument(
        "--prune",
        action="store_true",
        help="delete the entries this code can never use (other code or versions, unreadable, "
        "left over from interrupted writes more than an hour ago)",
    )
    ca_.set_defaults(func=cmd_cache)
    c = sub.add_parser("compile", help="compile a robot's per-sample NLP functions (cached)")
    c.add_argument("path", help="robot folder (problems/<robot>) or one specification")
    c.add_argument("--both-sides", action="store_true", help="also the mirror side's stance")
    c.set_defaults(func=cmd_compile)
    pn = sub.add_parser("plan", help="plan, verify and export a walk (a distance or a goal pose)")
    pn.add_argument("db", help="primitive database (wpsynth build)")
    pn.add_argument("--distance", type=float, help="forward displacement of the feet [m]")
    pn.add_argument(
        "--goal",
        metavar="X,Y,YAW",
        help="stand at this pose (m, m, deg; world frame of the first standing posture), "
        "static family",
    )
    pn.add_argument("--obstacles", metavar="FILE", help="--goal: obstacles (TOML) to walk around")
    pn.add_argument("--step-length", type=float, help="preferred step length [m]")
    pn.add_argument("--step-lengths", help="explicit step lengths [m], comma-separated")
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
    pn.add_argument("-o", "--output", default="gait.h5", help="gait file (default: gait.h5)")
    pn.add_argument("--csv", help="CSV file (default: the output with suffix .csv)")
    pn.add_argument("--name", default="walk", help="gait name in the file (default: walk)")
    pn.add_argument("--no-verify", action="store_true", help="plan only; write nothing")
    pn.add_argument("-v", "--verbose", action="store_true", help="print every check")
    pn.set_defaults(func=cmd_plan)
    ls = sub.add_parser("ls", help="list the primitives and gaits of a file (table or --json)")
    ls.add_argument("db")
    ls.add_argument("--json", action="store_true", help="one JSON document, for scripts")
    ls.set_defaults(func=cmd_ls)
    vw = sub.add_parser("view", help="3-D page of a primitive or gait (meshcat, opens offline)")
    vw.add_argument(
        "file", help="primitive database or gait file (HDF5), or a robot file (nominal posture)"
    )
    vw.add_argument("name", nargs="?", help="primitive or gait (default: the gait, else the first)")
    vw.add_argument("-o", "--output", help="HTML page to write (default: <name>.html)")
    vw.add_argument(
        "--rate", type=float, default=50.0, help="keyframes per second (50; 0: every sample)"
    )
    vw.add_argument("--serve", action="store_true", help="serve every motion of FILE live")
    vw.add_argument("--host", default="127.0.0.1", help="--serve: address (127.0.0.1)")
    vw.add_argument("--port", type=int, default=8000, help="--serve: port (8000)")
    vw.set_defaults(func=cmd_view)
    ex = sub.add_parser("export", help="export a primitive or gait as a ROS 2 bag")
    ex.add_argument("file", help="primitive database or gait file (HDF5)")
    ex.add_argument("name", nargs="?", help="primitive or gait (default: the gait, else the first)")
    ex.add_argument("--ros2-bag", required=True, metavar="DIR", help="bag folder to create")
    ex.add_argument("--storage", choices=("mcap", "sqlite3"), default="mcap", help="(mcap)")
    ex.set_defaults(func=cmd_export)
    nx = sub.add_parser("next", help="primitives that may follow a primitive")
    nx.add_argument("db")
    nx.add_argument("name")
    nx.set_defaults(func=cmd_next)
    sm = sub.add_parser("simulate", help="replay primitives or gaits in MuJoCo (physics check)")
    sm.add_argument("db", help="primitive database or gait file (HDF5)")
    sm.add_argument("names", nargs="*", metavar="NAME", help="primitives (default: all)")
    sm.add_argument("--gait", action="append", metavar="GAITNAME", help="a gait of /gaits")
    sm.add_argument("--kp-per-kg", type=float, default=25.0, help="N m/rad per kg (25)")
    sm.add_argument("--kd-per-kg", type=float, default=1.0, help="N m s/rad per kg (1)")
    sm.add_argument("--video", help="write the replay as out.gif or out.mp4")
    sm.add_argument(
        "--timestep", type=float, default=0.0005, help="MuJoCo integration step [s] (0.0005)"
    )
    sm.add_argument(
        "--integrator",
        choices=INTEGRATORS,
        default="Euler",
        help="Euler: PD damping as joint armature, seen by the contact solver (default); "
        "implicitfast: MuJoCo's implicit damping after the contact solve (soles drift)",
    )
    sm.add_argument(
        "--stabilise",
        action="store_true",
        help="re-anchor the leg references to the world (swing soles follow their stored world "
        "path, stance legs carry the base to its stored pose from the actual sole); default: "
        "the open-loop replay",
    )
    sm.set_defaults(func=cmd_simulate)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``wpsynth`` console script and ``python -m wpsynth``."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except WpsynthError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into `head` and closed: not an error
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
