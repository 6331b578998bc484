"""Command-line interface: ``wpsynth robot|solve|verify|plot|build``."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from .errors import WpsynthError

SAMPLE_DT = 0.005  # [s] stored sample grid


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def cmd_robot(args: argparse.Namespace) -> int:
    """Print a robot summary."""
    from .robot import load_robot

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
    from .robot import load_robot
    from .spec import load_spec
    from .synthesis import StepSynthesizer
    from .verify import verify

    spec = load_spec(spec_path)
    biped = load_robot(spec.robot_path)
    syn = StepSynthesizer(biped)
    _log(f"[wpsynth] {spec.name}: boundary postures ...")
    syn.boundary(spec)
    _log(f"[wpsynth] {spec.name}: building the NLP ...")
    syn.build(spec)
    _log(f"[wpsynth] {spec.name}: solving with Ipopt ...")
    prim, res = syn.solve(spec)
    samples = prim.sample(biped, SAMPLE_DT)
    report = verify(prim, biped, samples)
    prim.verification = report.to_dict()
    return spec, biped, prim, res, samples, report


def _print_solve_summary(prim, res, report) -> None:
    print(f"primitive        {prim.name}  ({prim.kind}, stance {prim.root.value})")
    print(f"flags            {prim.start_flag} -> {prim.end_flag}")
    print(f"solver           {res.status}, {res.iterations} iterations")
    print(f"time             build {res.build_time:.2f} s, solve {res.solve_time:.2f} s")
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
    from .database import write_primitives

    spec, biped, prim, res, samples, report = _solve_one(args.spec)
    _print_solve_summary(prim, res, report)
    if not res.found:
        print(f"error: Ipopt did not converge ({res.status}); nothing written", file=sys.stderr)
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
    """Re-run the dense verification on the primitives of a file."""
    from .database import open_database
    from .robot import load_robot_from_file
    from .verify import verify

    worst = 0
    with open_database(args.file) as db:
        biped = load_robot_from_file(args.file)
        names = [args.name] if args.name else db.names()
        for name in names:
            prim = db.primitive(name)
            rep = verify(prim, biped, db.samples(name))
            print(f"{name}: {'PASSED' if rep.passed else 'FAILED'}")
            print(rep.summary())
            if not rep.passed:
                worst = 3
    return worst


def cmd_plot(args: argparse.Namespace) -> int:
    """Draw the report-style figures of a primitive."""
    from .database import open_database
    from .plotting import save_primitive_figures
    from .robot import load_robot_from_file

    with open_database(args.file) as db:
        biped = load_robot_from_file(args.file)
        name = args.name or db.names()[0]
        prim = db.primitive(name)
        samples = db.samples(name)
    out = Path(args.output or ".")
    out.mkdir(parents=True, exist_ok=True)
    for p in save_primitive_figures(prim, biped, samples, out, name):
        print(p)
    return 0


def cmd_build(args: argparse.Namespace) -> int:
    """Synthesise a robot folder's library into one database (parallel, resumable)."""
    from .library import build_library

    rows = build_library(
        args.folder,
        args.output,
        workers=args.workers,
        scheduler=args.scheduler,
        mirror=not args.no_mirror,
    )
    print(f"{'primitive':<36}{'status':<22}{'iter':>6}{'time s':>8}{'energy J':>10}{'ZMP mm':>8}")
    for r in rows:
        it = "" if r.iterations is None else str(r.iterations)
        sec = "" if r.seconds is None else f"{r.seconds:.1f}"
        en = "" if r.energy is None else f"{r.energy:.2f}"
        zm = "" if r.margin is None else f"{1000 * r.margin:.1f}"
        print(f"{r.name:<36}{r.status:<22}{it:>6}{sec:>8}{en:>10}{zm:>8}")
    bad = [r for r in rows if r.status not in ("verified", "stored")]
    print(f"{len(rows) - len(bad)} of {len(rows)} primitives verified and stored in {args.output}")
    return 3 if bad else 0


def cmd_ls(args: argparse.Namespace) -> int:
    """List the primitives of a database."""
    from .database import open_database

    with open_database(args.db) as db:
        print(
            f"{'name':<36}{'kind':<11}{'duration':>9}{'energy J':>10}{'ZMP mm':>8}  "
            "status / start flag -> end flag"
        )
        for name in db.names():
            e = db.entry(name)
            print(
                f"{name:<36}{e.kind:<11}{e.duration:>9.2f}{e.mechanical_energy:>10.2f}"
                f"{1000 * e.min_zmp_margin:>8.1f}  {e.solver_status}"
                f"{' (mirrored)' if e.mirrored_from else ''}"
            )
            print(f"{'':<36}{e.start_flag} -> {e.end_flag}")
    return 0


def cmd_next(args: argparse.Namespace) -> int:
    """Primitives that may follow NAME (start flag = NAME's end flag)."""
    from .database import open_database

    with open_database(args.db) as db:
        if args.name not in db.names():
            print(f"error: {args.db}: no primitive {args.name!r}", file=sys.stderr)
            return 2
        end = db.entry(args.name).end_flag
        nxt = [n for n in db.names() if db.entry(n).start_flag == end]
        print(f"{args.name} ends at {end}; {len(nxt)} successors:")
        for n in nxt:
            print(f"  {n}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``wpsynth``."""
    p = argparse.ArgumentParser(prog="wpsynth", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("robot", help="print a robot summary")
    r.add_argument("robot", help="robot file (problems/<robot>/robot.toml)")
    r.set_defaults(func=cmd_robot)
    s = sub.add_parser("solve", help="synthesise, verify and store one primitive")
    s.add_argument("spec", help="primitive specification (TOML)")
    s.add_argument("-o", "--output", help="HDF5 file to write (only if verified)")
    s.set_defaults(func=cmd_solve)
    v = sub.add_parser("verify", help="dense verification of stored primitives")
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
    b.set_defaults(func=cmd_build)
    ls = sub.add_parser("ls", help="list the primitives of a database")
    ls.add_argument("db")
    ls.set_defaults(func=cmd_ls)
    nx = sub.add_parser("next", help="primitives that may follow a primitive")
    nx.add_argument("db")
    nx.add_argument("name")
    nx.set_defaults(func=cmd_next)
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


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
