"""wpsynth's equivalent of Crocoddyl's two-step Talos walk, timed and measured.

Runs in wpsynth's own venv. Per step length L, three primitives of ``problems/talos/``:
``start_right_L*.toml`` (weight onto the left foot, right half step of L/2),
``zmp_shift_to_right_L*.toml`` (weight from the left, rear, foot onto the right, front, one) and
``step_L*.toml`` (left step of L). A length without its own files is derived from the L = 0.20 m
specifications (``step_length`` and ``to_step_length`` replaced) and flagged ``derived``.

Times: ``cold`` is the median Ipopt call from wpsynth's own initial guess; ``build`` the NLP
graph plus the Ipopt instance (once per structure, shared by every length); ``warm`` a re-solve
started from the primitive's own optimum (primal and dual), ``warm_nb`` (``--warm-neighbour``)
from the previous length's optimum of the same primitive, continued (``Neighbour``). Measures
come from the verified samples (``prim.sample(biped)``: contact_wrench_left/right) with the
yardsticks of ``metrics.py``.

Prints one JSON document on stdout, or writes it to ``--json``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

from wpsynth.check.verify import verify  # noqa: E402
from wpsynth.model.robot import Side, load_robot  # noqa: E402
from wpsynth.motion.primitive import rooted_base_state  # noqa: E402
from wpsynth.synthesis.solve import Neighbour  # noqa: E402
from wpsynth.synthesis.spec import load_spec  # noqa: E402
from wpsynth.synthesis.synthesizer import PrimitiveSynthesizer  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import metrics  # noqa: E402

TALOS = Path(__file__).resolve().parents[2] / "problems" / "talos"
PRIMITIVES = ("start_right", "zmp_shift_to_right", "step")  # file stems before _L<length>
FLOOR_TOL = 1e-3  # [m] a sole corner this close to the floor is in contact


def spec_for(stem: str, length: float):
    """The specification file of ``stem`` at ``length``, or one derived from L = 0.20 m."""
    path = TALOS / f"{stem}_L{length:.2f}.toml"
    if path.is_file():
        return load_spec(path), False
    spec = load_spec(TALOS / f"{stem}_L0.20.toml")
    return spec.with_changes(step_length=length, to_step_length=length), True


def measure(prim, biped, samples: dict) -> dict:
    """ZMP margin against the 0.2 x 0.1 m soles, double-support normal forces, torque ratio."""
    model = biped.model
    data = model.createData()
    t = samples["t"]
    phase = prim.joints.phase_of(t)
    wrench = {s: samples[f"contact_wrench_{s.value}"] for s in Side}
    margins, fz_ds = [], {s: [] for s in Side}
    for i in range(t.size):
        q, _, _ = rooted_base_state(
            biped,
            prim.stance,
            samples["joint_position"][i],
            np.zeros(biped.n_joints),
            np.zeros(biped.n_joints),
        )
        pin.framesForwardKinematics(model, data, q)
        both = len(prim.contacts[phase[i]].other_vertices) > 0
        feet = [prim.stance, prim.other] if both else [prim.stance]
        pts = []
        for side in feet:
            M = data.oMf[biped.sole_frame_ids[side]]
            c = metrics.rectangle_in_world(M.rotation, M.translation, metrics.SOLE_HALF)
            pts.append(c[c[:, 2] <= FLOOR_TOL])  # a rolling foot: the edge on the floor
            if both:
                fz_ds[side].append(float(wrench[side][i, 2]))
        W = wrench[Side.LEFT][i] + wrench[Side.RIGHT][i]
        zmp = metrics.zmp_on_floor(W, 0.0)
        margins.append(metrics.polygon_margin(metrics.convex_hull_2d(np.vstack(pts)), zmp))
    ratio = np.abs(samples["joint_torque"]) / biped.limits.effort[None, :]
    return {
        "zmp_margin_sole": metrics.nanmin(margins),
        "min_fz_ds_left": metrics.nanmin(fz_ds[Side.LEFT]),
        "min_fz_ds_right": metrics.nanmin(fz_ds[Side.RIGHT]),
        "max_torque_ratio": float(ratio.max()),
    }


def bench_primitive(syn, spec, repeats: int, neighbour=None) -> tuple[dict, object]:
    """Cold solves (median), warm re-solves, verification and measures of one spec."""
    biped = syn.biped
    t0 = time.perf_counter()
    syn.boundary(spec)
    t_post = time.perf_counter() - t0
    t0 = time.perf_counter()
    built = syn.prepare(spec)  # the NLP (if not built yet) and its cold Ipopt instance
    t_graph = time.perf_counter() - t0
    cold, res = [], None
    for _ in range(repeats):
        prim, res = syn.solve(spec)
        cold.append(res.solve_time)
    row = {
        "name": spec.name,
        "status": res.status,
        "found": res.found,
        "iterations": res.iterations,
        "cold_times": cold,
        "cold": statistics.median(cold),
        "postures": t_post,
        "graph": t_graph,
        "build_total": built.build_time + built.compile_time,  # once per structure
        "build_here": t_graph,  # here: the NLP if new, and the cold Ipopt instance
        "duration": float(prim.duration),
        "phases": dict(zip(prim.phase_names, np.diff(prim.phase_times).tolist(), strict=True)),
        "n_variables": built.nx,
        "n_constraints": built.ng,
    }
    t0 = time.perf_counter()
    syn.prepare(spec, warm=True)
    row["build_warm_instance"] = time.perf_counter() - t0  # WARM_IPOPT options
    _, rw = syn.solve(spec, warm_start=res)
    row.update(warm=rw.solve_time, iterations_warm=rw.iterations, status_warm=rw.status)
    if neighbour is not None:
        _, rn = syn.solve(spec, warm_start=neighbour)
        row.update(
            warm_nb=rn.solve_time, iterations_warm_nb=rn.iterations, status_warm_nb=rn.status
        )
    samples = prim.sample(biped)
    report = verify(prim, biped, samples)
    row.update(
        verified=report.passed,
        failures=report.failures(),
        energy=report.mechanical_energy,
        verify_zmp_margin=report.min_zmp_margin,
        verify_time=report.verify_time,
    )
    row.update(measure(prim, biped, samples))
    return row, res


def main(argv: list[str] | None = None) -> int:
    """Run every length; print or write the JSON rows."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--lengths", default="0.2,0.4,0.6")
    ap.add_argument("--repeats", type=int, default=5, help="cold solves per primitive")
    ap.add_argument("--only", default=",".join(PRIMITIVES), help="primitive stems to run")
    ap.add_argument(
        "--warm-neighbour",
        action="store_true",
        help="also re-solve warm-started from the previous length's optimum",
    )
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    stems = args.only.split(",")
    biped = load_robot(TALOS / "robot.toml")
    syn = PrimitiveSynthesizer(biped)
    rows, previous = [], {}
    for L in (float(x) for x in args.lengths.split(",")):
        for stem in stems:
            spec, derived = spec_for(stem, L)
            print(f"[wpsynth] L={L:.2f} {spec.name} ...", file=sys.stderr, flush=True)
            t0 = time.perf_counter()
            try:
                row, res = bench_primitive(
                    syn, spec, args.repeats, previous.get(stem) if args.warm_neighbour else None
                )
            except Exception as exc:  # a failure is reported, not hidden
                row, res = {"name": spec.name, "error": f"{type(exc).__name__}: {exc}"}, None
            row.update(side="wpsynth", primitive=stem, L=L, derived=derived)
            row["wall"] = time.perf_counter() - t0
            if res is not None and res.found:
                previous[stem] = Neighbour(spec, res)
            print(
                f"[wpsynth]   {row.get('status', row.get('error'))}, cold "
                f"{row.get('cold', float('nan')):.2f} s, verified {row.get('verified')}, "
                f"{row['wall']:.0f} s wall",
                file=sys.stderr,
                flush=True,
            )
            rows.append(row)
    metrics.emit_json(
        {"robot_mass": float(biped.mass), "n_joints": biped.n_joints, "rows": rows}, args.json
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
