"""``make bench-peers``: wpsynth against Crocoddyl on the Talos two-step walk, one table.

Each side runs as a separate process in its own venv (Crocoddyl in ``.venv-peers``, wpsynth in
``.venv``), writes JSON, and this script prints the side-by-side table with the machine it ran
on. Standard library only.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]


def machine() -> str:
    """Cores, CPU model, memory and load: the context of every timing."""
    model = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = ""
    try:
        kb = int(Path("/proc/meminfo").read_text().split()[1])
        mem = f", {kb / 2**20:.0f} GiB"
    except (OSError, ValueError, IndexError):
        pass
    load = " / ".join(f"{x:.2f}" for x in os.getloadavg())
    return (
        f"{os.cpu_count()} cores, {model}{mem}; Python {platform.python_version()}; "
        f"load average (1/5/15 min) {load}"
    )


def run(cmd: list[str], env: dict[str, str], label: str) -> float:
    """Run one side; its progress goes to our stderr. Returns the wall time [s]."""
    print(f"[bench-peers] {label}: {' '.join(cmd)}", file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    subprocess.run(cmd, env=env, cwd=ROOT, check=True)
    return time.perf_counter() - t0


def _f(x, fmt: str, scale: float = 1.0) -> str:
    return "-" if x is None else format(scale * x + 0.0, fmt).replace("-0.0", "0.0")


def _forces(r: dict) -> str:
    return f"{_f(r.get('min_fz_ds_left'), '.1f')} / {_f(r.get('min_fz_ds_right'), '.1f')}"


def table(croc: dict, wp: dict, lengths: list[float], args) -> str:
    """The side-by-side table (one block per step length)."""
    hdr = (
        f"{'L m':>4}  {'solver / primitive':<34}{'T s':>6}{'cold s':>9}{'warm s':>9}{'it':>5}"
        f"{'E J':>8}  {'ZMP sole mm':>11}{'own mm':>11}  {'min Fz DS L / R N':>18}"
        f"{'tau/max':>8}  status"
    )
    out = [hdr, "-" * len(hdr)]
    for L in lengths:
        for r in (r for r in croc["rows"] if abs(r["L"] - L) < 1e-9):
            seg = " + ".join(f"{e:.1f}" for e in r["energy_segments"])
            name = f"crocoddyl {r['robot']} {r['mass']:.1f} kg"
            status = ("converged" if r["converged"] else "NOT converged") + (
                f", {r['threads']} thr; 1 thr {r['cold_by_threads'].get('1', float('nan')):.3f} s"
                if "1" in r["cold_by_threads"] and r["threads"] != 1
                else f", {r['threads']} thr"
            )
            out.append(
                f"{L:>4.2f}  {name:<34}{r['duration']:>6.2f}{r['cold']:>9.3f}{r['warm']:>9.3f}"
                f"{r['iterations']:>5}{r['energy_total']:>8.1f}  "
                f"{_f(r['zmp_margin_sole'], '.1f', 1e3):>11}"
                f"{_f(r['zmp_margin_box'], '.1f', 1e3):>11}"
                f"  {_forces(r):>18}{r['max_torque_ratio']:>8.2f}  {status}"
            )
            cop = _f(r["cop_margin_box"], ".1f", 1e3)
            out.append(
                f"{'':>4}  {'  per step (right L/2 + left L)':<34}{'':>29}{seg:>8}  "
                f"(each foot's CoP vs its own 0.1 x 0.05 box: {cop} mm)"
            )
        wrows = [r for r in wp["rows"] if abs(r["L"] - L) < 1e-9]
        for r in wrows:
            if "error" in r:
                out.append(f"{L:>4.2f}  {'wpsynth ' + r['name']:<34}  ERROR {r['error']}")
                continue
            status = ("verified" if r["verified"] else "NOT verified") + f" ({r['status']})"
            if r.get("derived"):
                status += ", derived spec"
            status += f"; warm it {r['iterations_warm']}"
            if "warm_nb" in r:
                status += f"; from prev L: {r['warm_nb']:.2f} s, it {r['iterations_warm_nb']}"
            out.append(
                f"{L:>4.2f}  {'wpsynth ' + r['name']:<34}{r['duration']:>6.2f}{r['cold']:>9.2f}"
                f"{r['warm']:>9.2f}{r['iterations']:>5}{r['energy']:>8.1f}  "
                f"{_f(r['zmp_margin_sole'], '.1f', 1e3):>11}"
                f"{_f(r['verify_zmp_margin'], '.1f', 1e3):>11}  {_forces(r):>18}"
                f"{r['max_torque_ratio']:>8.2f}  {status}"
            )
        ok = [r for r in wrows if "error" not in r]
        if len(ok) == len(wrows) == 3:
            tot = {
                "T": sum(r["duration"] for r in ok),
                "cold": sum(r["cold"] for r in ok),
                "E": sum(r["energy"] for r in ok),
                "zmp": min(r["zmp_margin_sole"] for r in ok),
                "fl": min(r["min_fz_ds_left"] for r in ok if r["min_fz_ds_left"] is not None),
                "fr": min(r["min_fz_ds_right"] for r in ok if r["min_fz_ds_right"] is not None),
                "tau": max(r["max_torque_ratio"] for r in ok),
            }
            allv = all(r["verified"] for r in ok)
            forces = f"{_f(tot['fl'], '.1f')} / {_f(tot['fr'], '.1f')}"
            out.append(
                f"{L:>4.2f}  {'wpsynth start + shift + step':<34}{tot['T']:>6.2f}"
                f"{tot['cold']:>9.2f}"
                f"{'':>9}{'':>5}{tot['E']:>8.1f}  {1e3 * tot['zmp']:>11.1f}{'':>11}  {forces:>18}"
                f"{tot['tau']:>8.2f}  {'all verified' if allv else 'NOT all verified'}"
            )
        out.append("")
    return "\n".join(out)


def family_rows(croc: dict) -> str:
    """Crocoddyl's walks in the row format of the families table of docs/benchmarks.md (``make bench``,
    section ``walks``): gait L, duration, speed, the closest to a periodic speed, cost of
    transport E / (m g d) with d the forward displacement of the midpoint of the soles, peak
    torque / limit and the ZMP margin against the 0.2 x 0.1 m soles. Crocoddyl's walk is one
    right half step and one left step from rest to the left touch-down: wpsynth's dense
    verifier and MuJoCo replay do not apply to it.
    """
    hdr = (
        f"  {'solver':<34}{'L m':>6}{'T s':>7}{'d m':>7}{'v m/s':>7}{'v_2nd':>7}{'CoT':>7}"
        f"{'tau/lim':>8}{'ZMP mm':>8}"
    )
    out = ["families-table rows (v_2nd: speed of the second step, a full stride L)", hdr]
    for r in croc["rows"]:
        if "speed" not in r:
            continue
        name = f"crocoddyl {r['robot']} {r['mass']:.1f} kg"
        out.append(
            f"  {name:<34}{r['L']:>6.2f}{r['duration']:>7.2f}{r['feet_displacement']:>7.3f}"
            f"{r['speed']:>7.3f}{r['second_step_speed']:>7.3f}{r['cost_of_transport']:>7.3f}"
            f"{r['max_torque_ratio']:>8.2f}{_f(r['zmp_margin_sole'], '.1f', 1e3):>8}"
        )
    return "\n".join(out)


def durations(croc: dict, wp: dict) -> str:
    """How the phases of the two formulations map onto each other."""
    first = {}
    for r in wp["rows"]:
        if "phases" in r:
            first.setdefault(r["primitive"], r["phases"])
    ph = {k: " + ".join(f"{n} {d:.2f}" for n, d in v.items()) for k, v in first.items()}
    s = first.get("start_right", {})
    z = first.get("zmp_shift_to_right", {})
    st = first.get("step", {})
    ds1 = s.get("shift", 0) + s.get("pre_swing", 0)
    ds2 = s.get("post_swing", 0) + z.get("shift", 0) + st.get("pre_swing", 0)
    return "\n".join(
        [
            "durations: Crocoddyl (timeStep 0.03 s) double support 0.12 s (4 knots) + right swing "
            "0.45 s (15 knots) + touch-down impulse + double support 0.12 s + left swing 0.45 s + "
            "touch-down impulse = 1.14 s, from and to moving states.",
            "  wpsynth (static postures at every primitive boundary): "
            + "; ".join(f"{k}: {v}" for k, v in ph.items())
            + ".",
            f"  map: swings 0.45 s = 0.45 s (single support matched); Crocoddyl's 1st double "
            f"support 0.12 s <-> start shift + pre_swing ({ds1:.2f} s); its 2nd 0.12 s <-> "
            f"start post_swing + ZMP shift + step pre_swing ({ds2:.2f} s); the step's post_swing "
            f"({st.get('post_swing', 0):.2f} s, heel roll down to a static posture) has no "
            "counterpart (Crocoddyl ends at the left touch-down impulse). pre/post_swing are "
            "double support on a toe/heel edge, the other foot unloaded at both ends.",
        ]
    )


def notes(croc: dict, wp: dict, args) -> str:
    """How to read the table."""
    builds = {}
    for r in wp["rows"]:
        if "error" not in r:
            builds.setdefault(r["primitive"], r["build_total"])
    croc_build = max((r["build"] for r in croc["rows"]), default=float("nan"))
    build = ", ".join(f"{k} {v:.1f} s" for k, v in builds.items())
    return "\n".join(
        [
            f"cold: median of {args.repeats} Crocoddyl solves (FDDP from the quasi-static guess, "
            f"th_stop 1e-7) / of {args.wpsynth_repeats} wpsynth Ipopt calls (from its own initial "
            "guess); warm: re-solve from the solver's own solution (wpsynth: primal and dual, "
            "WARM_IPOPT); 'from prev L': wpsynth warm-started from the previous length's optimum.",
            f"build (excluded from cold/warm): Crocoddyl problem + solver + quasi-static guess "
            f"{croc_build * 1e3:.0f} ms; wpsynth NLP assembly + its Ipopt instance (the robot's "
            f"compiled functions cached), once per structure, shared by all lengths: {build} (the "
            "warm-start "
            "options build one more Ipopt instance, also excluded).",
            "E: sum_t sum_j |tau_j qd_j| dt (Crocoddyl: us[k] . qd(xs[k]) x 0.03 s over the "
            "running knots; wpsynth: dense 1 kHz verification grid).",
            "ZMP sole: minimum signed distance of the ZMP (summed contact wrenches, floor plane) "
            "to the hull of the 0.2 x 0.1 m soles in contact (wpsynth rolling foot: its edge on "
            "the floor). own: the same against each solver's own contact model: Crocoddyl's "
            "0.1 x 0.05 m CoP boxes; wpsynth's verified Talos contact rectangle (toe 0.095 / heel "
            "0.105 / half-width 0.055 m, problems/talos/robot.toml; 1 kHz grid, NLP margin 10 mm "
            "at its samples only).",
            "min Fz DS: smallest normal force of each foot while both feet touch the floor "
            "(wpsynth unloads a foot to exactly 0 before lift-off, by construction).",
            "tau/max: largest |joint torque| / URDF effort limit (SimpleBipedGaitProblem bounds "
            "no torque; wpsynth holds 98 %).",
        ]
    )


def main(argv: list[str] | None = None) -> int:
    """Run both sides and print the table."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--lengths", default="0.2,0.4,0.6", help="step lengths L [m]")
    ap.add_argument("--repeats", type=int, default=5, help="Crocoddyl solves per median")
    ap.add_argument(
        "--wpsynth-repeats",
        type=int,
        default=2,
        help="wpsynth cold solves per median (Ipopt is deterministic: repeats only sample the "
        "timing noise). Each repeat adds 2.5-5 min for 0.2,0.4,0.6 on 2 shared cores; the rest "
        "(build, warm re-solves, verification) takes ~4-8 min",
    )
    ap.add_argument(
        "--warm-neighbour",
        action="store_true",
        help="also time wpsynth warm-started from the previous length's optimum",
    )
    ap.add_argument("--threads", default="1,2", help="Crocoddyl thread counts; the last is shown")
    ap.add_argument("--python", default=str(ROOT / ".venv/bin/python"), help="wpsynth's venv")
    ap.add_argument("--peers-python", default=str(ROOT / ".venv-peers/bin/python"))
    ap.add_argument("--out", type=Path, default=ROOT / "build" / "peers", help="JSON folder")
    ap.add_argument("--skip-wpsynth", action="store_true", help="reuse the last wpsynth JSON")
    args = ap.parse_args(argv)
    lengths = [float(x) for x in args.lengths.split(",")]
    args.out.mkdir(parents=True, exist_ok=True)
    before = machine()
    env = dict(os.environ)
    env["OMP_NUM_THREADS"] = args.threads.split(",")[-1]
    croc_json, wp_json = args.out / "crocoddyl.json", args.out / "wpsynth.json"
    croc_cmd = [args.peers_python, str(HERE / "crocoddyl_walk.py")]
    croc_cmd += ["--lengths", args.lengths, "--repeats", str(args.repeats)]
    croc_cmd += ["--threads", args.threads, "--json", str(croc_json)]
    t_croc = run(croc_cmd, env, "crocoddyl")
    t_wp = 0.0
    if not args.skip_wpsynth:
        env["OMP_NUM_THREADS"] = "1"
        wp_cmd = [args.python, str(HERE / "wpsynth_walk.py"), "--lengths", args.lengths]
        wp_cmd += ["--repeats", str(args.wpsynth_repeats), "--json", str(wp_json)]
        wp_cmd += ["--warm-neighbour"] if args.warm_neighbour else []
        t_wp = run(wp_cmd, env, "wpsynth")
    croc = json.loads(croc_json.read_text())
    wp = json.loads(wp_json.read_text())
    v = croc["versions"]
    print(f"\nmachine: {before}")
    print(f"after:   {machine()}")
    print(
        f"crocoddyl {v['crocoddyl']} (pinocchio {v['pinocchio']}), {t_croc:.0f} s wall; "
        f"wpsynth Talos {wp['robot_mass']:.1f} kg, {wp['n_joints']} joints, {t_wp:.0f} s wall\n"
    )
    print(table(croc, wp, lengths, args))
    print(family_rows(croc) + "\n")
    print(durations(croc, wp))
    print(notes(croc, wp, args))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
