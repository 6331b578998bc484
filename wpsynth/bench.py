"""``make bench``: step-synthesis timings on the shipped robots (medians and ratios printed).

For each robot and step length: the median cold solve time, the median warm-started solve time
(the optimum of the nearest other length continued to this one, :class:`~.synthesis.solve.
Neighbour`, with its multipliers: the iterations saved by warm-starting each primitive from its
nearest solved neighbour), iterations, where the time
goes (compiled / virtual-machine function evaluations, Ipopt's own linear algebra and
bookkeeping, Python around the call), the dense-grid mechanical energy and minimum ZMP margin.
Build time (postures, NLP graph, Ipopt instance) is reported separately, once per robot.

``--sections library`` times ``wpsynth build`` of a TULip library with one and with two worker
processes (parallel efficiency = T1 / (2 T2)), both solving every specification
(``reuse=False``); the boundary postures are solved and cached first, so the numbers are the
synthesis itself. Then a third build into a new file takes the solutions from the cache of
solved primitives (:mod:`.library.solved`) and verifies them again: the second build with warm
caches. By default it is the steps and ZMP shifts of the five default lengths
(``--library-kinds``); ``--library-kinds all`` builds the whole default library (about 10 min
per build with one worker, 5-6 min with two, on 2 cores).

``--sections planner`` times planning walks of 10 and 100 steps over the flag graph of
``database/tulip.h5`` (if built) and of a synthetic flags-only library of the same shape.

``--sections goal`` times planning to a goal pose (:func:`wpsynth.walk.goal.plan_goal`, default
settings) on the static family of ``database/tulip.h5`` when it is built, else on a flags-only
library of the same shape (start, stop, steps of 0.10-0.30 m, transitions, ZMP shifts, turns of
+-10/20/30 deg at 0.20 m, side steps of 0.05 m at 0.10 m; the real durations): the (2.0 m,
1.0 m, +90 deg) goal (target <= 50 ms), the goal behind (-1.0 m, 0, 180 deg), the 0.3 m box 1 m
ahead of ``problems/tulip/box.toml`` on the way to (2, 0, 0), and the first goal among the three
obstacles of ``problems/tulip/room.toml`` (target <= 500 ms); medians, expansions, errors.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

from .bench_plans import PROBLEMS, bench_goal, bench_stairs  # the planning sections


def _split(res) -> tuple[float, float]:
    """(compiled function evaluations, Ipopt's own work incl. MUMPS) of one solve [s]."""
    ex = res.extras
    fun = sum(float(v) for k, v in ex.items() if k.startswith("t_wall_nlp_"))
    ipopt_total = float(ex.get("t_wall_total", res.solve_time))
    return fun, max(ipopt_total - fun, 0.0)


def factorisations(syn, spec) -> tuple[int, int]:
    """(MUMPS numerical factorisations, iterations) of one solve, from Ipopt's detailed log.

    A separate, untimed solve: the log of print level 7 is large.
    """
    import tempfile

    with tempfile.TemporaryDirectory(prefix="wpsynth-bench-") as tmp:
        log = Path(tmp) / "ipopt.log"
        opts = {**spec.ipopt, "output_file": str(log), "file_print_level": 7}
        _, res = syn.solve(spec.with_changes(ipopt=opts))
        text = log.read_text(errors="replace")
    return text.count("Calling MUMPS-2 for numerical factorization"), res.iterations


def shipped_spec_files(robot: str) -> list[Path]:
    """The explicit primitive specifications of ``problems/<robot>/``: its TOML files that name
    a ``kind`` (not the robot file, the library and family files such as ``moving.toml``, nor
    obstacle files such as ``box.toml``).
    """
    from .model.fields import read_toml

    return [
        p for p in sorted((PROBLEMS / robot).glob("*.toml")) if "kind" in read_toml(p, "TOML file")
    ]


def bench_compile(robots: list[str]) -> None:
    """Compile each robot's per-sample functions into an empty cache, then time getting an NLP
    ready (build + Ipopt instance) from the warm cache in a fresh synthesiser.
    """
    import tempfile

    from .model.robot import load_robot
    from .synthesis.layouts import sample_kinds
    from .synthesis.spec import load_spec
    from .synthesis.synthesizer import PrimitiveSynthesizer

    print("\ncompile once per robot (empty cache) and NLP ready from the cache:")
    old = os.environ.get("WPSYNTH_COMPILED_CACHE")
    with tempfile.TemporaryDirectory(prefix="wpsynth-bench-compiled-") as tmp:
        os.environ["WPSYNTH_COMPILED_CACHE"] = tmp
        try:
            for robot in robots:
                specs = [load_spec(p) for p in shipped_spec_files(robot)]
                biped = load_robot(specs[0].robot_path)
                kinds = sorted({k for s in specs for k in sample_kinds(s)}, key=str)
                syn = PrimitiveSynthesizer(biped)
                t_compile = syn.compiled.ensure(kinds)
                names = ", ".join(f"{r.value}/k{k}" for r, k in kinds)
                ready = []
                for spec in specs:
                    fresh = PrimitiveSynthesizer(biped, syn.postures)
                    fresh.boundary(spec)
                    t0 = time.perf_counter()
                    fresh.prepare(spec)
                    ready.append(time.perf_counter() - t0)
                print(
                    f"  {robot:<6} {len(kinds)} function sets ({names}) "
                    f"compiled in {t_compile:5.1f} s (target <= 60 s); NLP ready median "
                    f"{statistics.median(ready):.2f} s, max {max(ready):.2f} s over {len(specs)} "
                    "specifications (target <= 2 s)"
                )
        finally:
            if old is None:
                os.environ.pop("WPSYNTH_COMPILED_CACHE", None)
            else:
                os.environ["WPSYNTH_COMPILED_CACHE"] = old


def bench_kinds(robots: list[str]) -> None:
    """Cold solves of every shipped specification: iterations per kind, time split."""
    from .check.verify import verify
    from .model.robot import load_robot
    from .synthesis.spec import load_spec
    from .synthesis.synthesizer import PrimitiveSynthesizer

    print("\nevery shipped specification, cold from the default initial guess:")
    hdr = (
        f"  {'specification':<42}{'iter':>5}{'wall s':>8}{'fun s':>7}{'ipopt s':>8}{'py s':>6}"
        f"{'compiled':>9}{'fact/it':>8}{'verify s':>9}{'E J':>8}{'ZMP mm':>8}  verified"
    )
    print(hdr)
    per_kind: dict[str, list[int]] = {}
    for robot in robots:
        syn = None
        for path in shipped_spec_files(robot):
            spec = load_spec(path)
            syn = syn or PrimitiveSynthesizer(load_robot(spec.robot_path))
            syn.boundary(spec)  # postures solved (and cached) before the timing
            syn.prepare(spec)
            tw = time.perf_counter()
            prim, res = syn.solve(spec)
            wall = time.perf_counter() - tw
            fun, lin = _split(res)
            n_fact, its = factorisations(syn, spec)
            tv = time.perf_counter()
            rep = verify(prim, syn.biped, prim.sample(syn.biped))
            t_verify = time.perf_counter() - tv
            per_kind.setdefault(f"{robot} {spec.kind.value}", []).append(res.iterations)
            print(
                f"  {robot + '/' + path.stem:<42}{res.iterations:>5}{wall:>8.2f}{fun:>7.2f}"
                f"{lin:>8.2f}{wall - fun - lin:>6.2f}{100 * (fun + lin) / wall:>8.0f}%"
                f"{n_fact / max(its, 1):>8.2f}{t_verify:>9.2f}{rep.mechanical_energy:>8.2f}"
                f"{1e3 * rep.min_zmp_margin:>8.1f}  {'yes' if rep.passed else 'NO'}"
            )
    print(
        "  median iterations per kind (targets: <= 40 step/transition/zmp_shift, <= 80 start/stop):"
    )
    for key, its in per_kind.items():
        print(f"    {key:<22} {statistics.median(its):6.0f}  ({len(its)} specifications)")


def bench_robot(robot: str, lengths: list[float], repeats: int) -> list[dict]:
    """Time the step of ``robot`` at ``lengths``; returns one row per length."""
    from .check.verify import verify
    from .model.robot import load_robot
    from .synthesis.solve import Neighbour
    from .synthesis.spec import load_spec
    from .synthesis.synthesizer import PrimitiveSynthesizer

    spec0 = load_spec(PROBLEMS / robot / "step_L0.20.toml")
    t0 = time.perf_counter()
    biped = load_robot(spec0.robot_path)
    syn = PrimitiveSynthesizer(biped)
    for L in lengths:
        syn.boundary(spec0.with_changes(step_length=L))
    t_post = time.perf_counter() - t0
    t0 = time.perf_counter()
    syn.prepare(spec0)
    syn.prepare(spec0, warm=True)
    t_build = time.perf_counter() - t0
    print(
        f"\n{robot}: {biped.n_joints} joints, postures {t_post:.2f} s, NLP build "
        f"{t_build:.2f} s ({syn.build(spec0).nx} variables, "
        f"{syn.build(spec0).ng} constraints)"
    )
    solved = {}
    for L in lengths:  # one cold solve per length: the neighbours to warm-start from
        solved[L] = syn.solve(spec0.with_changes(step_length=L))[1]
    rows = []
    for L in lengths:
        spec = spec0.with_changes(step_length=L)
        others = [x for x in lengths if x != L and solved[x].found]
        near = min(others, key=lambda x: abs(x - L)) if others else L
        cold, warm = [], []
        for _ in range(repeats):
            tw = time.perf_counter()
            prim, res = syn.solve(spec)
            wall = time.perf_counter() - tw
            cold.append((res, wall))
            tw = time.perf_counter()
            primw, resw = syn.solve(
                spec, warm_start=Neighbour(spec0.with_changes(step_length=near), solved[near])
            )
            warm.append((resw, time.perf_counter() - tw))
        rep, repw = verify(prim, biped, None), verify(primw, biped, None)
        med = statistics.median(r.solve_time for r, _ in cold)
        medw = statistics.median(r.solve_time for r, _ in warm)
        res = cold[-1][0]
        fun, lin = _split(res)
        py = statistics.median(w - r.solve_time for r, w in cold)
        rows.append(
            {
                "robot": robot,
                "L": L,
                "status": res.status,
                "it": res.iterations,
                "cold": med,
                "it_warm": warm[-1][0].iterations,
                "from": near,
                "warm": medw,
                "fun": fun,
                "ipopt": lin,
                "python": py,
                "energy": rep.mechanical_energy,
                "margin": rep.min_zmp_margin,
                "verified": rep.passed,
                "energy_warm": repw.mechanical_energy,
                "verified_warm": repw.passed,
            }
        )
    return rows


def bench_library(kinds: str, lengths: list[float]) -> None:
    """Build a TULip library with 1 and 2 workers; print times and the parallel efficiency."""
    import tempfile

    from .library.build import build_library, expand_library
    from .model.robot import load_robot
    from .synthesis.synthesizer import PrimitiveSynthesizer

    src = (PROBLEMS / "tulip" / "library.toml").read_text()
    with tempfile.TemporaryDirectory(prefix="wpsynth-bench-") as tmp:
        folder = Path(tmp) / "tulip"
        folder.mkdir()
        text = src.replace(
            'robot = "robot.toml"', f'robot = "{(PROBLEMS / "tulip" / "robot.toml").as_posix()}"'
        )
        lines = text.splitlines()
        if kinds != "all":  # the static family's kinds only: no moving family, no turning steps
            tables = [i for i, ln in enumerate(lines) if ln.startswith(("[moving", "[turning"))]
            lines = lines[: min(tables, default=len(lines))]
            lines.insert(0, f"kinds = {[k.strip() for k in kinds.split(',')]!r}".replace("'", '"'))
        top = next(i for i, ln in enumerate(lines) if ln.startswith("step_lengths"))
        lines[top] = f"step_lengths = {lengths!r}"  # the static family's (not [moving]'s)
        (folder / "library.toml").write_text("\n".join(lines) + "\n")
        specs = expand_library(folder / "library.toml")
        t0 = time.perf_counter()
        syn = PrimitiveSynthesizer(load_robot(specs[0].robot_path))
        for spec in specs:
            syn.boundary(spec)
            syn.boundary(spec.with_changes(swing=spec.swing.other))
        t_post = time.perf_counter() - t0
        print(
            f"\nlibrary build: {len(specs)} specifications (+ mirror images), kinds {kinds}, "
            f"lengths {lengths}; postures solved and cached first in {t_post:.1f} s"
        )
        times = {}
        quiet = lambda m: None  # noqa: E731
        for w in (1, 2):  # every specification solved (not read from the cache of solved ones)
            out = Path(tmp) / f"lib{w}.h5"
            t0 = time.perf_counter()
            rows = build_library(folder, out, workers=w, reuse=False, log=quiet)
            times[w] = time.perf_counter() - t0
            ok = sum(r.status == "verified" for r in rows)
            its = sum(r.iterations or 0 for r in rows)
            print(
                f"  {w} worker{'s' if w > 1 else ' '}: {times[w]:7.1f} s, {ok}/{len(rows)} "
                f"verified, {its} Ipopt iterations (mirror rows repeat their original's count)"
            )
        eff = times[1] / (2 * times[2])
        print(
            f"  speed-up {times[1] / times[2]:.2f}x, parallel efficiency {100 * eff:.0f} % "
            "(target >= 85 %)"
        )
        t0 = time.perf_counter()
        rows = build_library(folder, Path(tmp) / "again.h5", workers=2, log=quiet)
        ok = sum(r.status == "verified" for r in rows)
        print(
            f"  second build into a new file, caches warm (the cache of solved primitives): "
            f"{time.perf_counter() - t0:.1f} s with 2 workers, {ok}/{len(rows)} verified again "
            "(target <= 60 s for the default library)"
        )


def bench_planner(repeats: int = 20) -> dict[str, dict[int, float]]:
    """Median planning time [s] of 10- and 100-step walks, per library."""
    from .library.graph import FlagGraph, flags_only_library
    from .walk.planner import plan_distance

    graphs = []
    db_path = PROBLEMS.parent / "database" / "tulip.h5"
    if db_path.exists():
        from .library.database import open_database

        with open_database(db_path) as db:
            graphs.append(("database/tulip.h5", FlagGraph.from_database(db)))
    else:
        print("\nplanner: database/tulip.h5 not built (make database); synthetic library only")
    graphs.append(("synthetic", FlagGraph(flags_only_library([0.10, 0.15, 0.20, 0.25, 0.30]))))
    print(f"\nplanner (median of {repeats}):")
    out: dict[str, dict[int, float]] = {}
    for label, g in graphs:
        for steps in (10, 100):
            D = (steps + 1) * 0.2 / 2
            ts = []
            for _ in range(repeats):
                p = plan_distance(g, D, 0.2)
                ts.append(p.plan_time)
            out.setdefault(label, {})[steps] = statistics.median(ts)
            print(
                f"  {label:<18} {steps:>4} steps of 0.20 m ({D:.1f} m, {len(p.names)} primitives): "
                f"{1e3 * statistics.median(ts):6.2f} ms (target well under 50 ms)"
            )
    return out


def bench_headline(plans: dict, goals: dict, stairs: dict | None = None) -> None:
    """Write the README's headline rows this run measured (:mod:`wpsynth.library.headline`)."""
    from .library.headline import build_row, library_row, stamp, update_readme

    db = PROBLEMS.parent / "database" / "tulip.h5"
    rows = [r for r in (build_row(db), library_row(db)) if r is not None]
    lib = plans.get("database/tulip.h5")
    if lib:
        ms = f"{1e3 * lib[10]:.1f} ms / {1e3 * lib[100]:.1f} ms"
        rows.append(("plan a 10-step / 100-step walk (database/tulip.h5)", ms, stamp()))
    a, b = goals.get("(2.0, 1.0, +90)"), goals.get("(2.0, 1.0, +90), 3 obstacles")
    if a is not None and b is not None:
        what = "plan to (2 m, 1 m, 90°) / around three obstacles"
        rows.append((what, f"{1e3 * a:.0f} ms / {1e3 * b:.0f} ms", stamp()))
    if stairs and {"stairs", "stairs_high", "step_over"} <= set(stairs):
        what = (
            "plan 3 risers up and 3 down, 0.04 m / 0.08 m; over a 0.04 x 0.06 m box "
            "(problems/tulip/scenes)"
        )
        ms = {k: f"{1e3 * v:.0f} ms" for k, v in stairs.items()}
        rows.append((what, f"{ms['stairs']} / {ms['stairs_high']}; {ms['step_over']}", stamp()))
    n = update_readme(PROBLEMS.parent / "README.md", rows)
    print(f"\nheadline: {n} rows of README.md written")


#: the replays of a walk in ``make bench``: (MuJoCo step [s], with the re-anchoring stabiliser)
WALK_REPLAYS = ((5e-4, False), (1e-3, False), (5e-4, True), (1e-3, True))


def walk_row(db, family: str, distance: float, replays=WALK_REPLAYS) -> dict | None:
    """Plan, build and verify the fastest ``distance`` walk of one family of ``db``: its
    average speed (start and stop included), periodic speed, cost of transport per metre, peak
    torque / limit, smallest ZMP margin and the MuJoCo replay's verdict for each (step,
    stabilised) of ``replays`` (``row["replay"]``, keyed by them; the open-loop replay and the
    one with :mod:`wpsynth.replay.stabiliser`).
    """
    from .library.graph import FlagGraph, gait_speeds
    from .walk.planner import plan_distance
    from .walk.walk import build_walk, verify_walk

    graph = FlagGraph.from_database(db, family)
    if not graph.edges:
        return None
    from .errors import PlanningError

    speeds = gait_speeds(graph)
    # the fastest length the library can walk (start and stop of that length included)
    order = sorted(speeds, key=speeds.get) if speeds else sorted(graph.lengths())
    plan = None
    for L in reversed(order):
        try:
            plan = plan_distance(graph, distance, L)
            break
        except PlanningError:
            continue
    if plan is None:
        return None
    gait = build_walk(db, plan, f"{family}_walk")
    rep = verify_walk(gait)
    mg = gait.biped.mass * gait.biped.gravity
    row = {
        "family": family,
        "L": L,
        "primitives": len(plan.names),
        "duration": gait.duration,
        "distance": plan.distance,
        "speed": plan.distance / gait.duration,
        "periodic": speeds.get(L, float("nan")),
        "cot": rep.mechanical_energy / (mg * plan.distance),
        "torque": rep.checks["joint_torque"].worst,
        "zmp": rep.min_zmp_margin,
        "verified": rep.passed,
        "replay": {},
    }
    from .replay.mjcf import SimulationParameters
    from .replay.replay import replay

    samples = gait.sample()
    for dt, stabilise in replays:
        params = SimulationParameters(timestep=dt, stabilise=stabilise)
        run = replay(gait.biped, samples, name=gait.name, params=params)
        row["replay"][dt, stabilise] = run.passed
    return row


def bench_walks(distance: float = 4.0, robots: tuple[str, ...] = ("tulip", "talos")) -> None:
    """The static and the moving family side by side: the fastest ``distance`` walk of each,
    for every robot whose library is in ``database/`` (``make database`` builds TULip's;
    Talos' is ``wpsynth build problems/talos -o database/talos.h5``).
    """
    from .library.database import open_database

    print(f"\nwalks: the fastest {distance:.0f} m walk of each family of database/<robot>.h5")
    hdr = (
        f"  {'robot':<7}{'family':<8}{'L m':>6}{'prims':>6}{'T s':>7}{'v m/s':>7}{'v_per':>7}"
        f"{'CoT':>7}{'tau/lim':>8}{'ZMP mm':>8}  verified  replay 0.5 ms / 1 ms: open loop;"
        " stabilised"
    )
    print(hdr)
    for robot in robots:
        db_path = PROBLEMS.parent / "database" / f"{robot}.h5"
        if not db_path.exists():
            print(f"  {robot:<7}database/{robot}.h5 not built; skipped")
            continue
        with open_database(db_path) as db:
            for family in ("static", "moving"):
                r = walk_row(db, family, distance)
                if r is None:
                    continue
                v = r["replay"]
                print(
                    f"  {robot:<7}{family:<8}{r['L']:>6.2f}{r['primitives']:>6}"
                    f"{r['duration']:>7.1f}{r['speed']:>7.3f}{r['periodic']:>7.3f}"
                    f"{r['cot']:>7.3f}{r['torque']:>8.2f}{1e3 * r['zmp']:>8.1f}  "
                    f"{str(r['verified']):<9} {v[5e-4, False]} / {v[1e-3, False]}; "
                    f"{v[5e-4, True]} / {v[1e-3, True]}"
                )


EXPECTED = Path(__file__).resolve().parents[1] / "bench" / "expected"
DATABASE = Path(__file__).resolve().parents[1] / "database"
#: the entries ``make check-bench`` re-solves (cold, from the default start, as the build did):
#: one per static kind of the TULip library, a few minutes on one core
QUICK = {
    "tulip": (
        "step_left_L0.200",
        "zmp_shift_to_left_L0.200",
        "transition_left_L0.200_to_L0.250",
        "start_left_L0.150",
    ),
}


def bench_expected(robots: list[str]) -> None:
    """Write ``bench/expected/<robot>.json`` from ``database/<robot>.h5`` where it is built
    (:mod:`.library.expected`).
    """
    from .library.expected import write_expected

    for robot in robots:
        db = DATABASE / f"{robot}.h5"
        if not db.is_file():
            print(f"\nexpected results: {db} is not built; {robot} skipped")
            continue
        out = EXPECTED / f"{robot}.json"
        n = write_expected(db, out, robot)
        print(f"\nexpected results: {n} entries of {db} written to {out}")


def check_bench(robot: str = "tulip", names: tuple[str, ...] | None = None) -> int:
    """Re-solve :data:`QUICK` (or ``names``) of ``robot``'s library cold and diff them against
    ``bench/expected/<robot>.json``; 0 if they agree, 1 if not (one line per difference).
    """
    from .check.verify import verify
    from .library.build import folder_specs
    from .library.expected import diff_records, read_expected
    from .library.store import energy_of_samples
    from .synthesis.synthesizer import synthesizer_for

    expected = read_expected(EXPECTED / f"{robot}.json")
    names = names or QUICK[robot]
    specs = {s.name: s for s in folder_specs(PROBLEMS / robot)}
    actual = {}
    for name in names:
        if name not in specs:
            print(f"check-bench: {name} is no specification of problems/{robot}")
            return 1
        t0 = time.perf_counter()
        spec = specs[name]
        syn = synthesizer_for(spec)
        prim, res = syn.solve(spec)
        samples = prim.sample(syn.biped)
        actual[name] = {
            "kind": spec.kind.value,
            "status": res.status,
            "iterations": res.iterations,
            "energy": energy_of_samples(samples),
            "verified": bool(verify(prim, syn.biped, samples).passed),
        }
        a = actual[name]
        print(
            f"  {name}: {a['status']}, {a['iterations']} it, {a['energy']:.4f} J, "
            f"{'verified' if a['verified'] else 'NOT verified'} ({time.perf_counter() - t0:.1f} s)"
        )
    lines = diff_records(expected, actual, names=list(names))
    for line in lines:
        print(f"  differs: {line}")
    print(
        f"check-bench: {len(names) - len({ln.split(':')[0] for ln in lines})} of {len(names)} "
        f"entries as in bench/expected/{robot}.json"
    )
    return 1 if lines else 0


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the table."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--robots", default="tulip,talos")
    ap.add_argument("--lengths", default="0.10,0.15,0.20,0.25,0.30")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument(
        "--sections",
        default="compile,kinds,steps,planner,goal,stairs,walks,library,expected,headline",
    )
    ap.add_argument(
        "--check", action="store_true", help="re-solve a quick subset and diff bench/expected"
    )
    ap.add_argument("--library-kinds", default="step,zmp_shift")
    args = ap.parse_args(argv)
    lengths = [float(x) for x in args.lengths.split(",")]
    sections = set(args.sections.split(","))
    robots = args.robots.split(",")
    if args.check:
        return check_bench()
    if "expected" in sections:
        bench_expected(robots)
    if "compile" in sections:
        bench_compile(robots)
    if "kinds" in sections:
        bench_kinds(robots)
    plans = bench_planner() if "planner" in sections else {}
    goals = bench_goal() if "goal" in sections else {}
    stairs = bench_stairs() if "stairs" in sections else {}
    if "headline" in sections:
        bench_headline(plans, goals, stairs)
    if "walks" in sections:
        bench_walks()
    if "library" in sections:
        bench_library(args.library_kinds, lengths)
    if "steps" not in sections:
        return 0
    rows = []
    for robot in args.robots.split(","):
        rows += bench_robot(robot, lengths, args.repeats)
    hdr = (
        f"{'robot':<7}{'L m':>6}{'iter':>6}{'cold s':>8}{'from':>6}{'iter_w':>7}{'saved':>6}"
        f"{'warm s':>8}"
        f"{'warm/cold':>10}{'fun s':>7}{'ipopt s':>8}{'py s':>6}{'E J':>8}{'E_w/E':>7}"
        f"{'ZMP mm':>8}  verified (cold, warm) / status"
    )
    print("\n" + hdr)
    print("-" * len(hdr))
    for r in rows:
        print(
            f"{r['robot']:<7}{r['L']:>6.2f}{r['it']:>6}{r['cold']:>8.2f}{r['from']:>6.2f}{r['it_warm']:>7}"
            f"{r['it'] - r['it_warm']:>6}"
            f"{r['warm']:>8.2f}{r['warm'] / r['cold']:>10.2f}{r['fun']:>7.2f}{r['ipopt']:>8.2f}"
            f"{r['python']:>6.2f}{r['energy']:>8.2f}{r['energy_warm'] / r['energy']:>7.3f}"
            f"{1000 * r['margin']:>8.1f}  {'yes' if r['verified'] else 'NO'}, "
            f"{'yes' if r['verified_warm'] else 'NO'} / {r['status']}"
        )
    print(
        "\ncold/warm: median of",
        args.repeats,
        "solves; warm: the optimum of the length in 'from' (its nearest solved neighbour) "
        "continued to this length, with its multipliers, 'saved' = iterations saved, E_w/E = "
        "the warm solve's verified energy over the cold one's; fun = NLP function and derivative "
        "evaluations (compiled per-sample functions mapped by CasADi), ipopt = Ipopt's own work "
        "(MUMPS and bookkeeping), py = Python around the call (guess, parameters; one cold "
        "solve).",
    )
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
