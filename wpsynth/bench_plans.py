"""``make bench``'s planning sections: goal poses (:func:`bench_goal`, over the shipped library
or a flags-only TULip-shaped one, :func:`goal_library`) and the stairs scenes
(:func:`bench_stairs`); :mod:`wpsynth.bench` runs them.
"""

from __future__ import annotations

import statistics
from pathlib import Path

#: the robot folders (``make bench`` runs from a clone)
PROBLEMS = Path(__file__).resolve().parents[1] / "problems"

__all__ = ["bench_goal", "bench_stairs", "goal_library"]


def goal_library():
    """The flags-only library of ``--sections goal`` (module docstring)."""
    from .library.graph import STATIC_DURATIONS, FlagGraph, flags_only_library

    def energy(kind: str, L: float, L2: float | None = None) -> float:
        base = {"start": 0.6, "stop": 0.6, "zmp_shift": 0.3}.get(kind, 0.45 + 5.0 * L)
        return base + (0.1 if kind == "transition" else 0.0)

    return FlagGraph(
        flags_only_library(
            [0.10, 0.15, 0.20, 0.25, 0.30], 0.16, energy=energy,
            duration=lambda kind: STATIC_DURATIONS[kind], turns=(10, 20, 30), turn_length=0.20,
            side_steps=(0.05,), side_length=0.10,
        )
    )  # fmt: skip


def bench_goal(repeats: int = 20) -> dict[str, float]:
    """Median planning time [s] to the goal poses of the issue (module docstring), by case."""
    from .errors import PlanningError
    from .library.graph import FlagGraph
    from .model.robot import FootGeometry
    from .walk.goal import plan_goal
    from .walk.obstacles import load_obstacles

    shipped = Path("database/tulip.h5")
    if shipped.is_file():  # the library `make database` built: its static family
        from .library.database import open_database
        from .model.robot import load_robot_from_hdf5

        with open_database(shipped) as db:
            g = FlagGraph.from_database(db, "static")
        foot = load_robot_from_hdf5(shipped).foot
        what = f"{shipped}, static family"
    else:
        g = goal_library()
        foot = FootGeometry(0.10, 0.06, 0.045, 0.045)  # problems/tulip/robot.toml
        what = "flags-only TULip-shaped library"
    problems = Path(__file__).resolve().parents[1] / "problems" / "tulip"
    box = load_obstacles(problems / "box.toml")
    three = load_obstacles(problems / "room.toml")
    cases = [
        ("(2.0, 1.0, +90)", (2.0, 1.0, 90.0), None, 50),
        ("(-1.0, 0, 180)", (-1.0, 0.0, 180.0), None, None),
        ("(2.0, 0, 0), box 1 m ahead", (2.0, 0.0, 0.0), box, None),
        ("(2.0, 1.0, +90), 3 obstacles", (2.0, 1.0, 90.0), three, 500),
    ]
    print(f"\ngoal planning, {what} ({len(g.edges)} primitives), median of {repeats}:")
    out: dict[str, float] = {}
    for label, goal, obst, target in cases:
        ts = []
        try:
            for _ in range(repeats):
                # a fresh graph each time: its macro edges are built again, as in a
                # `wpsynth plan` run (plan_goal caches them per graph)
                p = plan_goal(FlagGraph(g.edges.values()), goal, obst, foot=foot)
                ts.append(p.plan_time)
        except PlanningError as exc:
            print(f"  {label:<30} error: {exc}")
            continue
        out[label] = statistics.median(ts)
        e_pos, e_yaw = p.goal_error
        tgt = f" (target <= {target} ms)" if target else ""
        print(
            f"  {label:<30} {1e3 * statistics.median(ts):8.1f} ms{tgt}, {p.expansions} expanded, "
            f"{p.generated} generated, error {1e3 * e_pos:.1f} mm {e_yaw:.2f} deg, "
            f"{len(p.names)} primitives, {p.duration:.1f} s"
            + (f"; {p.notes[0]}" if p.notes else "")
        )
    return out


def bench_stairs(repeats: int = 20) -> dict[str, float]:
    """Median planning time [s] of the TULip stairs scenes over ``database/tulip.h5``'s static
    family (:func:`wpsynth.walk.stairs.plan_stairs`; target <= 100 ms).
    """
    from .errors import PlanningError
    from .library.database import open_database
    from .library.graph import FlagGraph
    from .model.robot import load_robot_from_hdf5
    from .walk.scene import load_scene
    from .walk.stairs import plan_stairs

    db_path = PROBLEMS.parent / "database" / "tulip.h5"
    if not db_path.exists():
        print("\nstairs: database/tulip.h5 not built (make database)")
        return {}
    with open_database(db_path) as db:
        g = FlagGraph.from_database(db, "static")
    foot = load_robot_from_hdf5(db_path).foot
    out: dict[str, float] = {}
    print(f"\nstairs planning, {db_path.name} static family, median of {repeats}:")
    for name in ("stairs", "stairs_high", "step_over"):
        scene = load_scene(PROBLEMS / "tulip" / "scenes" / f"{name}.toml")
        try:
            ts = []
            for _ in range(repeats):
                p = plan_stairs(FlagGraph(g.edges.values()), scene, scene.start, scene.goal, foot)
                ts.append(p.plan_time)
        except PlanningError as exc:
            print(f"  {name:<12} error: {exc}")
            continue
        out[name] = statistics.median(ts)
        print(
            f"  {name:<12} {1e3 * out[name]:7.1f} ms (target <= 100 ms), {len(p.names)} "
            f"primitives, {p.duration:.1f} s, {p.distance:.3f} m"
        )
    return out
