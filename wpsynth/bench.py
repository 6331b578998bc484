"""``make bench``: step-synthesis timings on the shipped robots (medians and ratios printed).

For each robot and step length: the median cold solve time, the median warm-started solve time
(from the 0.20 m optimum, primal and dual values), iterations, where the time goes (compiled /
virtual-machine function evaluations, Ipopt's own linear algebra and bookkeeping, Python around
the call), the dense-grid mechanical energy and minimum ZMP margin. Build time (postures, NLP
graph, Ipopt instance) is reported separately, once per robot.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"


def _split(res) -> tuple[float, float]:
    ex = res.extras
    fun = sum(float(v) for k, v in ex.items() if k.startswith("t_wall_nlp_"))
    ipopt_total = float(ex.get("t_wall_total", res.solve_time))
    return fun, max(ipopt_total - fun, 0.0)


def bench_robot(robot: str, lengths: list[float], repeats: int) -> list[dict]:
    """Time the step of ``robot`` at ``lengths``; returns one row per length."""
    from .robot import load_robot
    from .spec import load_spec
    from .synthesis import StepSynthesizer
    from .verify import verify

    spec0 = load_spec(PROBLEMS / robot / "step_L0.20.toml")
    t0 = time.perf_counter()
    biped = load_robot(spec0.robot_path)
    syn = StepSynthesizer(biped)
    for L in lengths:
        syn.boundary(spec0.with_changes(step_length=L))
    t_post = time.perf_counter() - t0
    t0 = time.perf_counter()
    syn.build(spec0)
    syn._solver(syn.build(spec0), {})  # noqa: SLF001 - instantiate Ipopt once for the timing
    t_build = time.perf_counter() - t0
    print(
        f"\n{robot}: {biped.n_joints} joints, postures {t_post:.2f} s, NLP build "
        f"{t_build:.2f} s ({syn.build(spec0)['nx']} variables, "
        f"{syn.build(spec0)['ng']} constraints)"
    )
    _, ref = syn.solve(spec0)
    rows = []
    for L in lengths:
        spec = spec0.with_changes(step_length=L)
        cold, warm = [], []
        for _ in range(repeats):
            tw = time.perf_counter()
            prim, res = syn.solve(spec)
            wall = time.perf_counter() - tw
            cold.append((res, wall))
            tw = time.perf_counter()
            _, resw = syn.solve(spec, warm_start=ref)
            warm.append((resw, time.perf_counter() - tw))
        rep = verify(prim, biped, None)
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
                "warm": medw,
                "fun": fun,
                "ipopt": lin,
                "python": py,
                "energy": rep.mechanical_energy,
                "margin": rep.min_zmp_margin,
                "verified": rep.passed,
            }
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the table."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--robots", default="tulip,talos")
    ap.add_argument("--lengths", default="0.10,0.15,0.20,0.25,0.30")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    lengths = [float(x) for x in args.lengths.split(",")]
    rows = []
    for robot in args.robots.split(","):
        rows += bench_robot(robot, lengths, args.repeats)
    hdr = (
        f"{'robot':<7}{'L m':>6}{'iter':>6}{'cold s':>8}{'iter_w':>7}{'warm s':>8}"
        f"{'warm/cold':>10}{'fun s':>7}{'ipopt s':>8}{'py s':>6}{'E J':>8}"
        f"{'ZMP mm':>8}  verified / status"
    )
    print("\n" + hdr)
    print("-" * len(hdr))
    for r in rows:
        print(
            f"{r['robot']:<7}{r['L']:>6.2f}{r['it']:>6}{r['cold']:>8.2f}{r['it_warm']:>7}"
            f"{r['warm']:>8.2f}{r['warm'] / r['cold']:>10.2f}{r['fun']:>7.2f}{r['ipopt']:>8.2f}"
            f"{r['python']:>6.2f}{r['energy']:>8.2f}{1000 * r['margin']:>8.1f}  "
            f"{'yes' if r['verified'] else 'NO'} / {r['status']}"
        )
    print(
        "\ncold/warm: median of",
        args.repeats,
        "solves; fun = NLP function and derivative "
        "evaluations (CasADi SX virtual machine), ipopt = Ipopt's own work (linear algebra), "
        "py = Python around the call (one cold solve).",
    )
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
