"""``make compare``: wpsynth against the report's inverse-kinematics method (TULip step, ZMP shift).

Both methods start and end at the same cached boundary postures and are judged by the same
dense verifier (:func:`wpsynth.check.verify.verify`, with the stored-sample grid of the CLI) and the
same metrics: success, minimum ZMP margin in the support polygon, mechanical energy
``int sum |tau qd| dt`` (dense 1 kHz grid), peak joint torque (same grid) and wall time (boundary
postures solved beforehand for both, verification excluded). The baseline is
:mod:`wpsynth.baselines.ik`; its success also needs the end posture reached (see there). Besides
its defaults, one variant per primitive (``--no-variants`` skips them): the step with a small
toe-off angle and a swing apex at the clearance, the ZMP shift without the ZMP penalty G1.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"
SPECS = (
    PROBLEMS / "tulip" / "step_L0.20.toml",
    PROBLEMS / "tulip" / "zmp_shift_to_left_L0.20.toml",
)
DENSE_DT = 1e-3  # [s] the verifier's dense grid
MAX_FAILURES = 6  # failed checks listed per row


@dataclass
class Row:
    """One line of the comparison table."""

    method: str
    primitive: str
    success: bool
    min_zmp_margin: float  # [m]
    mechanical_energy: float  # [J]
    peak_torque: float  # [N m]
    wall_time: float  # [s]
    notes: list[str] = field(default_factory=list)


def machine() -> str:
    """Cores and CPU model of this machine (from ``/proc/cpuinfo``)."""
    model = platform.processor() or "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    threads = os.environ.get("OMP_NUM_THREADS", "unset")
    return (
        f"machine: {os.cpu_count()} cores ({usable} usable), {model}; "
        f"Python {platform.python_version()}, pinocchio {pin.__version__}, "
        f"OMP_NUM_THREADS={threads}"
    )


def peak_torque(prim, biped) -> tuple[float, str]:
    """Largest |tau| [N m] on the verifier's dense grid, and its joint."""
    from .motion.primitive import sample_at

    n = int(np.ceil(prim.duration / DENSE_DT - 1e-9)) + 1
    tau = np.abs(sample_at(prim, biped, np.linspace(0.0, prim.duration, n))["joint_torque"])
    j = int(np.argmax(tau.max(axis=0)))
    return float(tau.max()), biped.joint_names[j]


def mid_swing_clearance(prim, biped) -> float | None:
    """Lowest swing-sole corner at the middle of the swing phase [m] (None without one)."""
    from .motion.primitive import rooted_base_state

    names = prim.phase_names
    if "swing" not in names:
        return None
    idx = [i for i, nm in enumerate(names) if nm == "swing"]
    tm = 0.5 * (prim.phase_times[idx[0]] + prim.phase_times[idx[-1] + 1])
    qj = prim.joints.evaluate(np.array([tm]))[0]
    z = np.zeros_like(qj)
    q, _, _ = rooted_base_state(biped, prim.stance, qj, z, z)
    pin.framesForwardKinematics(biped.model, biped.data, q)
    oMs = biped.data.oMf[biped.sole_frame_ids[prim.other]]
    verts = biped.foot.vertices(prim.other)
    return float((oMs.translation + verts @ oMs.rotation[:, :2].T)[:, 2].min())


def _judged(prim, biped):
    from .check.verify import verify

    samples = prim.sample(biped)
    return verify(prim, biped, samples)


def _common_notes(prim, biped, report) -> list[str]:
    notes = []
    c = mid_swing_clearance(prim, biped)
    if c is not None:
        notes.append(f"lowest swing-sole corner at mid-swing {1e3 * c:.1f} mm")
    fails = report.failures()
    if fails:
        notes.append(f"verifier: {len(fails)} of {len(report.checks)} checks fail:")
        notes += [f"  {f}" for f in fails[:MAX_FAILURES]]
        if len(fails) > MAX_FAILURES:
            rest = [f.split(":")[0] for f in fails[MAX_FAILURES:]]
            notes.append(f"  also failing: {', '.join(rest)}")
    else:
        notes.append(f"verifier: all {len(report.checks)} checks pass")
    return notes


def run_wpsynth(spec, biped, syn) -> Row:
    """wpsynth: build and solve the NLP (``wpsynth solve``'s calls), verify densely."""
    t0 = time.perf_counter()
    syn.build(spec)
    prim, res = syn.solve(spec)
    wall = time.perf_counter() - t0
    report = _judged(prim, biped)
    tau, joint = peak_torque(prim, biped)
    notes = [
        f"Ipopt {res.status}, {res.iterations} iterations; build {res.build_time:.2f} s, "
        f"solve {res.solve_time:.2f} s",
        f"peak torque at {joint}",
        *_common_notes(prim, biped, report),
    ]
    return Row(
        "wpsynth",
        prim.name,
        bool(res.found and report.passed),
        report.min_zmp_margin,
        report.mechanical_energy,
        tau,
        wall,
        notes,
    )


def variants(spec) -> list[tuple[str, dict]]:
    """Variants of the baseline run besides its defaults (labels and keyword arguments)."""
    from .baselines.ik import IKGains
    from .motion.primitive import PrimitiveKind

    if spec.kind is PrimitiveKind.ZMP_SHIFT:
        return [("IK, no G1", {"gains": IKGains(k1=0.0)})]
    return [("IK, apex 0.05", {"toe_off": 0.05})]


def run_baseline(spec, biped, postures, label: str = "IK (report)", **options) -> Row:
    """The report's IK method (:mod:`wpsynth.baselines.ik`), verified densely; ``options`` go
    to :func:`~wpsynth.baselines.ik.step_baseline` / :func:`~wpsynth.baselines.ik.shift_baseline`.
    """
    from .baselines.ik import shift_baseline, step_baseline
    from .motion.primitive import PrimitiveKind

    run = shift_baseline if spec.kind is PrimitiveKind.ZMP_SHIFT else step_baseline
    res = run(spec, biped, postures, **options)
    prim = res.primitive
    report = _judged(prim, biped)
    tau, joint = peak_torque(prim, biped)
    end = "reached" if res.reaches_end else "NOT reached"
    notes = [
        f"options {options or 'defaults'}",
        f"{res.t.size - 1} Euler steps of {1e3 * (res.t[1] - res.t[0]):.1f} ms"
        + ("" if res.diverged_at is None else f", DIVERGED at t = {res.diverged_at:.3f} s"),
        f"end posture {end}: max |q(T) - Q_end| = {res.end_position_error:.2e} rad, "
        f"max |qd(T)| = {res.end_velocity:.2e} rad/s (tolerances 1e-06 rad, 1e-04 rad/s)",
        f"max tip tracking error {1e3 * np.abs(res.task_error[:, :3]).max():.2f} mm, "
        f"{np.abs(res.task_error[:, 3:]).max():.2e} rad",
        f"peak torque at {joint}",
    ]
    if "theta" in res.extras:
        notes.append(f"swing-sole pitch at Q1 and Q2: {res.extras['theta']:.3f} rad")
    if "zmp_path_error_max" in res.extras:
        notes.append(
            f"ZMP vs the ideal path: max {1e3 * res.extras['zmp_path_error_max']:.1f} mm, "
            f"at the end {1e3 * res.extras['zmp_path_error_end']:.1f} mm"
        )
    notes += _common_notes(prim, biped, report)
    return Row(
        label,
        prim.name,
        bool(report.passed and res.reaches_end and res.diverged_at is None),
        report.min_zmp_margin,
        report.mechanical_energy,
        tau,
        res.compute_time,
        notes,
    )


def table(rows: list[Row]) -> str:
    """The comparison table (one line per method and primitive)."""
    head = (
        f"{'method':<14} {'primitive':<26} {'success':<8} {'min ZMP margin [mm]':>20} "
        f"{'mech. energy [J]':>17} {'peak |tau| [N m]':>17} {'time [s]':>9}"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(
            f"{r.method:<14} {r.primitive:<26} {'yes' if r.success else 'NO':<8} "
            f"{1e3 * r.min_zmp_margin:>20.2f} {r.mechanical_energy:>17.3f} "
            f"{r.peak_torque:>17.2f} {r.wall_time:>9.2f}"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run both methods on the shipped TULip step and ZMP shift; print the table."""
    ap = argparse.ArgumentParser(prog="python -m wpsynth.compare", description=__doc__)
    ap.add_argument("specs", nargs="*", type=Path, default=list(SPECS), help="spec files")
    ap.add_argument(
        "--no-variants", action="store_true", help="only the baseline's defaults, no variants"
    )
    args = ap.parse_args(argv)
    from .synthesis.spec import load_spec
    from .synthesis.synthesizer import synthesizer_for

    rows: list[Row] = []
    for path in args.specs:
        spec = load_spec(path)
        syn = synthesizer_for(spec)
        biped = syn.biped
        syn.boundary(spec)  # cached static postures, shared by both methods: not timed
        print(f"[compare] {spec.name}: wpsynth ...", flush=True)
        rows.append(run_wpsynth(spec, biped, syn))
        print(f"[compare] {spec.name}: IK baseline ...", flush=True)
        rows.append(run_baseline(spec, biped, syn.postures))
        for label, options in [] if args.no_variants else variants(spec):
            print(f"[compare] {spec.name}: {label} ...", flush=True)
            rows.append(run_baseline(spec, biped, syn.postures, label, **options))
    print()
    print(machine())
    print(table(rows))
    print()
    for r in rows:
        print(f"{r.method} / {r.primitive}:")
        for n in r.notes:
            print(f"  {n}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
