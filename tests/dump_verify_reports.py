"""Dump the verifier's report of every entry of a primitive database to JSON, or diff two dumps.

Used to show that a change of the verifier's code leaves its verdicts alone: run the dump once
with the code before and once with the code after (each side's own checkout and interpreter),
then diff::

    python tests/dump_verify_reports.py dump DB.h5 before.json [--walks]
    python tests/dump_verify_reports.py diff before.json after.json

A dump holds, per primitive, ``VerificationReport.to_dict()`` without the wall time (pass/fail,
every check's worst value, limit, time and detail, in report order, the energy figures) of
``verify(prim, biped, stored samples)``, the call ``wpsynth verify`` makes. ``--walks`` adds the
reports of walks planned on the database (``verify_walk`` with their 5 ms samples) under
``walk:<name>``. ``diff`` compares exactly (floats round-trip through JSON) and prints every
difference; with ``--common`` a walk's checks are compared only where both sides have them.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

WALKS = {"walk_1m": ("moving", 1.0), "walk_static_0.6m": ("static", 0.6)}


def _report(rep) -> dict:
    d = rep.to_dict()
    d.pop("verify_time", None)
    return d


def _walks(path: str, db, out: dict) -> None:
    from wpsynth.library.graph import FlagGraph
    from wpsynth.walk.planner import plan_distance
    from wpsynth.walk.walk import build_walk, verify_walk

    full = FlagGraph.from_database(db)
    for name, (family, dist) in WALKS.items():
        if family not in full.families():
            continue
        plan = plan_distance(full.restricted(family), dist)
        gait = build_walk(db, plan, name=name)
        out[f"walk:{name}"] = {
            "plan": list(plan.names),
            **_report(verify_walk(gait, gait.sample())),
        }


def dump(path: str, target: str, walks: bool) -> None:
    import wpsynth
    from wpsynth.check.verify import verify
    from wpsynth.library.database import open_database
    from wpsynth.model.robot import load_robot_from_hdf5

    print(f"wpsynth from {wpsynth.__file__}")
    t0 = time.perf_counter()
    out: dict = {}
    with open_database(path) as db:
        biped = load_robot_from_hdf5(path)
        for name in db.names():
            out[name] = _report(verify(db.primitive(name), biped, db.samples(name)))
        if walks:
            _walks(path, db, out)
    with open(target, "w") as f:
        json.dump(out, f, indent=1)
    n_pass = sum(1 for v in out.values() if v["passed"])
    print(f"{len(out)} reports ({n_pass} passed) -> {target} in {time.perf_counter() - t0:.0f} s")


def _diff(a, b, where: str, out: list[str], common: bool) -> None:
    if isinstance(a, dict) and isinstance(b, dict):
        if list(a) != list(b) and not common:
            out.append(f"{where}: keys {list(a)} != {list(b)}")
        for k in a:
            if k in b:
                _diff(a[k], b[k], f"{where}.{k}", out, common)
            elif not common:
                out.append(f"{where}.{k}: only before")
        if not common:
            out += [f"{where}.{k}: only after" for k in b if k not in a]
    elif a != b or type(a) is not type(b):
        out.append(f"{where}: {a!r} != {b!r}")


def diff(before: str, after: str, common: bool) -> int:
    with open(before) as f:
        A = json.load(f)
    with open(after) as f:
        B = json.load(f)
    out: list[str] = []
    for name in sorted(set(A) | set(B)):
        if name not in A or name not in B:
            out.append(f"{name}: only {'before' if name in A else 'after'}")
            continue
        walk = name.startswith("walk:")
        a, b = A[name], B[name]
        if walk and common:  # a walk's own failure lines name the checks it has
            a, b = dict(a), dict(b)
            a.pop("failures"), b.pop("failures")
        _diff(a, b, name, out, common and walk)
    prims = [n for n in A if not n.startswith("walk:")]
    print(f"{len(prims)} primitives, {len(A) - len(prims)} walks compared; {len(out)} differences")
    for line in out:
        print("  " + line)
    return 1 if out else 0


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    d = sub.add_parser("dump")
    d.add_argument("db")
    d.add_argument("target")
    d.add_argument("--walks", action="store_true")
    c = sub.add_parser("diff")
    c.add_argument("before")
    c.add_argument("after")
    c.add_argument("--common", action="store_true")
    args = p.parse_args()
    if args.cmd == "dump":
        dump(args.db, args.target, args.walks)
        return 0
    return diff(args.before, args.after, args.common)


if __name__ == "__main__":
    sys.exit(main())
