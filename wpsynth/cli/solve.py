"""``wpsynth solve|verify|plot|build|cache|compile``: primitives and their library."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .common import log


def _solve_one(spec_path: str | Path):
    from ..library.build import solve_verified
    from ..synthesis.spec import load_spec
    from ..synthesis.synthesizer import synthesizer_for

    spec = load_spec(spec_path)
    syn = synthesizer_for(spec)
    log(f"[wpsynth] {spec.name}: boundary postures ...")
    syn.boundary(spec)
    log(f"[wpsynth] {spec.name}: building the NLP ...")
    syn.build(spec)
    log(f"[wpsynth] {spec.name}: solving with Ipopt and verifying ...")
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
    from ..library.store import write_primitives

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
    """Re-run the dense verification on the primitives (and walks) of a file."""
    from ..check.verify import verify
    from ..library.database import open_database
    from ..model.robot import load_robot_from_hdf5
    from ..walk.walk import verify_walk
    from ..walk.walk_file import load_walk, read_walk, walk_names

    worst = 0
    walks = walk_names(args.file)
    with open_database(args.file) as db:
        biped = load_robot_from_hdf5(args.file)
        if args.name is None:
            names = db.names()
        else:
            names = [] if args.name in walks else [args.name]
        for name in names:
            prim = db.primitive(name)
            rep = verify(prim, biped, db.samples(name))
            print(f"{name}: {'PASSED' if rep.passed else 'FAILED'}")
            print(rep.summary())
            if not rep.passed:
                worst = 3
    for g in walks:
        if args.name is not None and g != args.name:
            continue
        walk = load_walk(args.file, g)
        rep = verify_walk(walk, read_walk(args.file, g).samples)
        print(f"walk {g}: {'PASSED' if rep.passed else 'FAILED'}")
        print(rep.summary())
        if not rep.passed:
            worst = 3
    return worst


def cmd_plot(args: argparse.Namespace) -> int:
    """Draw the report-style figures of a primitive."""
    from ..library.database import open_database
    from ..model.robot import load_robot_from_hdf5
    from ..replay.plotting import save_primitive_figures
    from ..walk.walk_file import walk_names

    walks = walk_names(args.file)
    if walks and (args.name is None or args.name in walks):
        return _plot_walk(args, args.name or walks[0])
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


def _plot_walk(args: argparse.Namespace, name: str) -> int:
    from ..model.robot import load_robot_from_hdf5
    from ..replay.plotting import save_walk_figures
    from ..walk.walk_file import read_walk, read_walk_obstacles, read_walk_scene

    gf = read_walk(args.file, name)
    biped = load_robot_from_hdf5(args.file)
    out = Path(args.output or ".")
    obst = read_walk_obstacles(args.file, name)
    scene = read_walk_scene(args.file, name)
    for p in save_walk_figures(biped, gf.samples, gf.footsteps, gf.sequence, out, name, obst):
        print(p)
    if scene is not None and not scene.is_flat:  # a walk over stairs: its side view
        from ..replay.side_view import save_side_view

        print(save_side_view(biped, gf.samples, scene, gf.sequence, out, name))
    return 0


def cmd_build(args: argparse.Namespace) -> int:
    """Synthesise a robot folder's library into one database (parallel, resumable)."""
    from ..library.build import build_library

    rows = build_library(
        args.folder,
        args.output,
        workers=args.workers,
        scheduler=args.scheduler,
        mirror=not args.no_mirror,
        continuation=args.continue_,
        reuse=not args.fresh,
        families=None if args.families is None else args.families.split(","),
    )
    w = max([44] + [len(r.name) + 2 for r in rows])  # a turning name is 60 characters
    print(f"{'primitive':<{w}}{'status':<22}{'iter':>6}{'time s':>8}{'energy J':>10}{'ZMP mm':>8}")
    for r in rows:
        it = "" if r.iterations is None else str(r.iterations)
        sec = "" if r.seconds is None else f"{r.seconds:.1f}"
        en = "" if r.energy is None else f"{r.energy:.2f}"
        zm = "" if r.margin is None else f"{1000 * r.margin:.1f}"
        print(f"{r.name:<{w}}{r.status:<22}{it:>6}{sec:>8}{en:>10}{zm:>8}")
    bad = [r for r in rows if r.status not in ("verified", "stored")]
    print(f"{len(rows) - len(bad)} of {len(rows)} primitives verified and stored in {args.output}")
    return 3 if bad else 0


def cmd_compile(args: argparse.Namespace) -> int:
    """Compile (or find in the cache) the per-sample functions a folder or spec needs."""
    from ..library.build import folder_specs
    from ..model.robot import load_robot
    from ..synthesis.compiled import CompiledRobot
    from ..synthesis.layouts import sample_kinds
    from ..synthesis.spec import load_spec

    path = Path(args.path)
    specs = folder_specs(path) if path.is_dir() else [load_spec(path)]
    biped = load_robot(specs[0].robot_path)
    kinds = sorted({k for s in specs for k in sample_kinds(s)}, key=str)
    if args.both_sides:
        kinds = sorted(
            {(side, *rest) for _, *rest in kinds for side in (kinds[0][0], kinds[0][0].other)},
            key=str,
        )
    comp = CompiledRobot(biped)
    dt = comp.ensure(kinds)
    for stance, k, *rest in kinds:
        folder, _ = comp.folder(stance, k, bool(rest and rest[0]))
        tilt = ", with the stairs' tilt rows" if rest and rest[0] else ""
        print(f"{biped.name} stance {stance.value}, {k} contact points{tilt}: {folder}")
    print(f"{'compiled in ' + format(dt, '.1f') + ' s' if dt else 'all cached'}")
    return 0


def cmd_cache(args: argparse.Namespace) -> int:
    """What the caches hold; ``--prune`` deletes the entries this code can never use."""
    from ..library.caches import cache_usage, prune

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


def add_parsers(sub) -> None:
    """``solve``, ``verify``, ``plot``, ``build``, ``cache`` and ``compile``."""
    s = sub.add_parser("solve", help="synthesise, verify and store one primitive")
    s.add_argument("spec", help="primitive specification (TOML)")
    s.add_argument("-o", "--output", help="HDF5 file to write (only if verified)")
    s.set_defaults(func=cmd_solve)
    v = sub.add_parser("verify", help="dense verification of stored primitives and walks")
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
        "--families",
        metavar="LIST",
        help="build only these families, comma-separated: static, moving, terrain (stairs, "
        "steps over a box, with the flat primitives they are entered from); default all",
    )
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
