"""``wpsynth ls|view|export|next|simulate``: what a file holds, shown, exported, replayed."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from .common import finite, log, print_table, rate


def ls_record(path: str | Path) -> dict:
    """What ``wpsynth ls --json`` prints: the file's robot, primitives and walks."""
    from ..library.database import open_database
    from ..library.graph import in_family
    from ..walk.walk_file import read_walk, walk_names

    with open_database(path) as db:
        prims = [
            {
                "name": e.name,
                "family": "moving" if in_family(e, "moving") else "static",
                "kind": e.kind,
                "stance": e.stance.value,
                "duration": e.duration,
                "mechanical_energy": finite(e.mechanical_energy),
                "min_zmp_margin": finite(e.min_zmp_margin),
                "solver_status": e.solver_status,
                "iterations": e.iterations,
                "verified": e.verified,
                "mirrored_from": e.mirrored_from,
                "start_flag": e.start_flag,
                "end_flag": e.end_flag,
                "forward_speed": finite(db.attribute(e.name, "forward_speed")),
                "feet_cost_of_transport": finite(db.attribute(e.name, "feet_cost_of_transport")),
            }
            for e in (db.entry(n) for n in db.names())
        ]
        robot = db.robot_name
    walks = []
    for g in walk_names(path):
        gf = read_walk(path, g, samples=False)
        a = gf.attrs
        walks.append(
            {
                "name": g,
                "duration": float(a["duration"]),
                "distance": float(a["distance"]),
                "mechanical_energy": finite(a["mechanical_energy"]),
                "min_zmp_margin": finite(a["min_zmp_margin"]),
                "verified": bool(a["verified"]),
                "primitives": [str(n) for n in gf.sequence["name"]],
            }
        )
    return {"file": str(path), "robot": robot, "primitives": prims, "walks": walks}


def cmd_ls(args: argparse.Namespace) -> int:
    """List the primitives (and walks) of a file: an aligned table, or JSON (``--json``)."""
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
    for g in rec["walks"]:
        print(
            f"walk {g['name']}: {g['duration']:.2f} s, {g['distance']:.4f} m, "
            f"{num(g['mechanical_energy'], '.2f')} J, ZMP margin "
            f"{num(g['min_zmp_margin'], '.1f', 1000.0)} mm, {len(g['primitives'])} primitives, "
            f"{'verified' if g['verified'] else 'NOT verified'}"
        )
    return 0


def cmd_view(args: argparse.Namespace) -> int:
    """Write the 3-D page of a primitive or walk, or serve a whole file's pages live."""
    from ..view.motion import load_motion
    from ..view.page import write_page

    if args.serve:
        from ..view.serve import LibraryServer

        server = LibraryServer(args.file, args.host, args.port, args.name, rate(args))
        print(f"serving          {args.file} at {server.url} (Ctrl-C ends)", flush=True)
        try:
            server.serve_forever()
        finally:
            server.close()
        return 0
    motion = load_motion(args.file, args.name)
    out = Path(args.output or f"{motion.name}.html")
    log(f"[wpsynth] {motion.kind} {motion.name}: {len(motion.t)} samples, {motion.duration:.2f} s")
    write_page(motion, out, rate(args))
    print(
        f"written          {out} ({out.stat().st_size / 1e6:.1f} MB, {motion.kind} {motion.name})"
    )
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    """Export a primitive or walk for a robot: a ROS 2 bag."""
    from ..view.motion import load_motion
    from ..view.ros2 import TOPICS, write_ros2_bag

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
    from ..library.database import open_database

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
    """Replay primitives or walks of a file in MuJoCo; 0 only if every replay passes. A walk
    with a stored scene is replayed in a model with the scene's boxes and slopes (one model per
    distinct scene; the flat-ground model for primitives and walks without one).
    """
    if args.video:
        os.environ.setdefault("MUJOCO_GL", "egl")  # headless OpenGL for MuJoCo's renderer
    from dataclasses import replace

    from ..errors import SimulationError
    from ..library.database import open_database
    from ..model.robot import load_robot_from_hdf5
    from ..replay import (
        SimulationParameters,
        build_sim_model,
        replay,
        run_samples,
        save_video,
        select_runs,
        video_paths,
    )
    from ..replay.mjcf import scene_geometry
    from ..walk.walk_file import read_walk_scene, read_walk_slope

    if args.gait:
        print("note: --gait is now --walk (the old spelling goes in wpsynth 0.3)", file=sys.stderr)
    runs = select_runs(args.db, args.names, [*(args.walk or ()), *(args.gait or ())])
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
    sims = [build_sim_model(biped, params)]  # flat ground first, then one per scene and slope
    failed = 0
    for kind, name in runs:
        scene = scene_geometry(read_walk_scene(args.db, name) if kind == "walk" else None)
        if kind == "walk":
            slope = read_walk_slope(args.db, name)
        else:  # its stance sole's slope (its samples are in that sole's frame)
            with open_database(args.db) as db:
                slope = db.primitive(name).stance_slope
        sim = next((m for m in sims if m.scene == scene and m.params.slope == slope), None)
        if sim is None:
            sim = build_sim_model(biped, replace(params, slope=slope), scene)
            sims.append(sim)
        rep = replay(biped, run_samples(args.db, kind, name), name=f"{kind} {name}", sim=sim)
        print(rep.summary(), flush=True)
        if scene is not None:
            print(
                f"  scene {scene.source or '(stored)'}: {len(scene.boxes)} box(es), "
                f"{len(scene.step_overs)} step-over(s), {len(scene.slopes)} slope(s) in the model",
                flush=True,
            )
        if name in videos:
            print(f"  video {videos[name]} ({save_video(sim, rep, videos[name])})", flush=True)
        failed += not rep.passed
    print(f"{len(runs) - failed} of {len(runs)} replays passed the physics checks")
    return 3 if failed else 0


def add_parsers(sub) -> None:
    """``ls``, ``view``, ``export``, ``next`` and ``simulate``."""
    from ..replay.mjcf import INTEGRATORS

    ls = sub.add_parser("ls", help="list the primitives and walks of a file (table or --json)")
    ls.add_argument("db")
    ls.add_argument("--json", action="store_true", help="one JSON document, for scripts")
    ls.set_defaults(func=cmd_ls)
    vw = sub.add_parser("view", help="3-D page of a primitive or walk (meshcat, opens offline)")
    vw.add_argument(
        "file", help="primitive database or walk file (HDF5), or a robot file (nominal posture)"
    )
    vw.add_argument("name", nargs="?", help="primitive or walk (default: the walk, else the first)")
    vw.add_argument("-o", "--output", help="HTML page to write (default: <name>.html)")
    vw.add_argument(
        "--rate", type=float, default=50.0, help="keyframes per second (50; 0: every sample)"
    )
    vw.add_argument("--serve", action="store_true", help="serve every motion of FILE live")
    vw.add_argument("--host", default="127.0.0.1", help="--serve: address (127.0.0.1)")
    vw.add_argument("--port", type=int, default=8000, help="--serve: port (8000)")
    vw.set_defaults(func=cmd_view)
    ex = sub.add_parser("export", help="export a primitive or walk as a ROS 2 bag")
    ex.add_argument("file", help="primitive database or walk file (HDF5)")
    ex.add_argument("name", nargs="?", help="primitive or walk (default: the walk, else the first)")
    ex.add_argument("--ros2-bag", required=True, metavar="DIR", help="bag folder to create")
    ex.add_argument("--storage", choices=("mcap", "sqlite3"), default="mcap", help="(mcap)")
    ex.set_defaults(func=cmd_export)
    nx = sub.add_parser("next", help="primitives that may follow a primitive")
    nx.add_argument("db")
    nx.add_argument("name")
    nx.set_defaults(func=cmd_next)
    sm = sub.add_parser("simulate", help="replay primitives or walks in MuJoCo (physics check)")
    sm.add_argument("db", help="primitive database or walk file (HDF5)")
    sm.add_argument("names", nargs="*", metavar="NAME", help="primitives (default: all)")
    sm.add_argument("--walk", action="append", metavar="WALKNAME", help="a walk of /walks")
    # the old spelling, until wpsynth.deprecation.REMOVED_IN
    sm.add_argument("--gait", action="append", help=argparse.SUPPRESS)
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
