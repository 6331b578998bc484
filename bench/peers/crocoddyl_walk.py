"""Crocoddyl's two-step Talos walk (``SimpleBipedGaitProblem``, FDDP), timed and measured.

Runs in ``.venv-peers`` (crocoddyl, pin, example-robot-data), never in wpsynth's venv. From
half-sitting: double support (``supportKnots``), right step of L/2 (``stepKnots`` + impulse),
double support, left step of L (+ impulse), as ``crocoddyl/examples/bipedal_gaits_fwddyn.py``
builds it (timeStep 0.03 s, 15 step knots, 4 support knots, stepHeight 0.1 m: 1.14 s).

Robots: ``talos_legs`` is the example's robot (example-robot-data's legs-only model, the upper
body *removed*, 48.7 kg); ``talos_locked`` is the model wpsynth uses (``talos_reduced.urdf``, arms,
torso and head locked at half-sitting, 90.3 kg), so the numbers compare like with like.

Prints one JSON document (a list of rows) on stdout, or writes it to ``--json``.
"""

from __future__ import annotations

import argparse
import functools
import statistics
import sys
import time
from pathlib import Path

import crocoddyl
import example_robot_data
import numpy as np
import pinocchio as pin
from crocoddyl.utils.biped import SimpleBipedGaitProblem

sys.path.insert(0, str(Path(__file__).resolve().parent))
import metrics  # noqa: E402

RIGHT, LEFT = "right_sole_link", "left_sole_link"
TIME_STEP = 0.03  # [s]
STEP_KNOTS = 15
SUPPORT_KNOTS = 4
STEP_HEIGHT = 0.1  # [m] as in crocoddyl's bipedal examples
MAX_ITER = 100
TH_STOP = 1e-7  # as in crocoddyl's bipedal examples


@functools.cache
def talos_model(name: str) -> pin.Model:
    """The legs-only example model or the full Talos with the upper body locked."""
    if name == "talos_legs":
        return example_robot_data.load("talos_legs").model
    full = example_robot_data.load("talos").model
    q_half = full.referenceConfigurations["half_sitting"].copy()
    lock = [
        full.getJointId(n) for n in full.names[1:] if n != "root_joint" and not n.startswith("leg_")
    ]
    model = pin.buildReducedModel(full, lock, q_half)
    q = pin.neutral(model)
    for j in range(1, model.njoints):
        jn = model.names[j]
        if jn == "root_joint":
            q[:7] = q_half[:7]
        else:
            jf = full.getJointId(jn)
            q[model.idx_qs[j]] = q_half[full.idx_qs[jf]]
    model.referenceConfigurations["half_sitting"] = q
    return model


def build(model: pin.Model, length: float, threads: int):
    """A fresh gait problem (``createWalkingProblem`` mutates its ``firstStep``), solver, guess."""
    gait = SimpleBipedGaitProblem(model, RIGHT, LEFT)
    x0 = model.defaultState.copy()
    problem = gait.createWalkingProblem(
        x0, length, STEP_HEIGHT, TIME_STEP, STEP_KNOTS, SUPPORT_KNOTS
    )
    problem.nthreads = threads
    solver = crocoddyl.SolverFDDP(problem)
    solver.th_stop = TH_STOP
    xs = [x0] * (problem.T + 1)
    us = problem.quasiStatic([x0] * problem.T)
    return gait, problem, solver, xs, us


def measure(model: pin.Model, solver) -> dict:
    """Energy, ZMP / CoP margins and double-support normal forces of the solution."""
    problem = solver.problem
    xs, us = list(solver.xs), list(solver.us)
    problem.calc(xs, us)  # datas at the returned solution, not at the last trial
    data = model.createData()
    nq = model.nq
    q0 = xs[0][:nq]
    pin.framesForwardKinematics(model, data, q0)
    fid = {"right": model.getFrameId(RIGHT), "left": model.getFrameId(LEFT)}
    floor_z = float(np.mean([data.oMf[f].translation[2] for f in fid.values()]))
    lim = model.effortLimit[6:]
    # right half step (DS + swing), left step (DS + swing): tau_k . qd_k (knot-start velocity,
    # the literal sum over the solver's us and xs) and, as a check, tau_k . mean(qd_k, qd_k+1)
    energy_segments = [0.0, 0.0]
    energy_mean_v = 0.0
    segment = 0
    # forward displacement of the midpoint of the soles (as wpsynth's walks count distance):
    # at the start, at the first touch-down impulse (end of the right half step) and at the end
    midpoints = [_sole_midpoint_x(model, data, q0, fid)]
    t_impulse = None
    zmp_sole, zmp_box, cop_box = [], [], []
    fz_ds = {"left": [], "right": []}
    torque_ratio = 0.0
    t = 0.0
    for k, (m, d) in enumerate(zip(problem.runningModels, problem.runningDatas, strict=True)):
        if not hasattr(m, "differential"):  # impulse (touch-down) knot: dt = 0
            if segment == 0:
                midpoints.append(_sole_midpoint_x(model, data, xs[k][:nq], fid))
                t_impulse = t
            segment = 1
            continue
        dt = m.dt
        v = xs[k][nq + 6 :]
        energy_segments[segment] += float(np.sum(np.abs(us[k] * v)) * dt)
        v_mean = 0.5 * (v + xs[k + 1][nq + 6 :])
        energy_mean_v += float(np.sum(np.abs(us[k] * v_mean)) * dt)
        torque_ratio = max(torque_ratio, float(np.max(np.abs(us[k]) / lim)))
        t += dt
        q = xs[k][:nq]
        pin.framesForwardKinematics(model, data, q)
        contacts = d.differential.multibody.contacts.contacts
        wrenches = {}
        for side, f in fid.items():
            name = model.frames[f].name + "_contact"
            if name in contacts.todict():
                c = contacts[name]
                jid = model.frames[f].parentJoint
                wrenches[side] = data.oMi[jid].act(c.fext).vector  # fext: joint frame
        total = sum(wrenches.values())
        zmp = metrics.zmp_on_floor(total, floor_z)
        sole_pts, box_pts = [], []
        for side, w in wrenches.items():
            M = data.oMf[fid[side]]
            sole_pts.append(
                metrics.rectangle_in_world(M.rotation, M.translation, metrics.SOLE_HALF)
            )
            box_pts.append(
                metrics.rectangle_in_world(M.rotation, M.translation, metrics.CROC_BOX_HALF)
            )
            cop, fz = metrics.cop_in_sole(w, M.rotation, M.translation)
            cop_box.append(metrics.box_margin(cop, metrics.CROC_BOX_HALF))
            if len(wrenches) == 2:
                fz_ds[side].append(fz)
        zmp_sole.append(metrics.polygon_margin(metrics.convex_hull_2d(np.vstack(sole_pts)), zmp))
        zmp_box.append(metrics.polygon_margin(metrics.convex_hull_2d(np.vstack(box_pts)), zmp))
    midpoints.append(_sole_midpoint_x(model, data, xs[-1][:nq], fid))
    distance = midpoints[-1] - midpoints[0]
    weight = float(pin.computeTotalMass(model)) * float(np.linalg.norm(model.gravity.linear))
    return {
        "duration": t,
        # the families row of wpsynth's docs/benchmarks.md: distance, speed over the whole walk (it starts
        # at rest and ends at the left touch-down, not at rest), the speed of its second step
        # (a full stride L; the closest it has to a periodic part) and E / (m g d)
        "feet_displacement": distance,
        "speed": distance / t,
        "second_step_speed": (midpoints[-1] - midpoints[1]) / (t - t_impulse),
        "cost_of_transport": sum(energy_segments) / (weight * distance),
        "energy_segments": energy_segments,
        "energy_total": sum(energy_segments),
        "energy_total_mean_v": energy_mean_v,
        "zmp_margin_sole": metrics.nanmin(zmp_sole),
        "zmp_margin_box": metrics.nanmin(zmp_box),
        "cop_margin_box": metrics.nanmin(cop_box),
        "min_fz_ds_left": metrics.nanmin(fz_ds["left"]),
        "min_fz_ds_right": metrics.nanmin(fz_ds["right"]),
        "max_torque_ratio": torque_ratio,
    }


def _sole_midpoint_x(model: pin.Model, data: pin.Data, q: np.ndarray, fid: dict) -> float:
    """Forward (x) position of the midpoint of the two sole frames at configuration ``q``."""
    pin.framesForwardKinematics(model, data, q)
    return float(np.mean([data.oMf[f].translation[0] for f in fid.values()]))


def bench(robot: str, length: float, repeats: int, threads: list[int]) -> dict:
    """Cold solves from the quasi-static guess (median per thread count), warm re-solves from
    the solver's own solution, measures.
    """
    model = talos_model(robot)
    by_threads, builds = {}, []
    for nt in threads:
        cold = []
        for _ in range(repeats):
            tb = time.perf_counter()
            _, problem, solver, xs, us = build(model, length, nt)
            builds.append(time.perf_counter() - tb)
            ts = time.perf_counter()
            converged = solver.solve(xs, us, MAX_ITER, False)
            cold.append(time.perf_counter() - ts)
        by_threads[str(problem.nthreads)] = cold
    row = {
        "side": "crocoddyl",
        "robot": robot,
        "mass": float(pin.computeTotalMass(model)),
        "L": length,
        "threads": int(problem.nthreads),
        "converged": bool(converged),
        "iterations": int(solver.iter),
        "cost": float(solver.cost),
        "stop": float(solver.stop),
        "feasible": bool(solver.isFeasible),
        "cold_times": by_threads,
        "cold": statistics.median(by_threads[str(problem.nthreads)]),
        "cold_by_threads": {k: statistics.median(v) for k, v in by_threads.items()},
        "build": statistics.median(builds),
    }
    warm = []
    for _ in range(repeats):
        xs_w, us_w = list(solver.xs), list(solver.us)
        ts = time.perf_counter()
        solver.solve(xs_w, us_w, MAX_ITER, False)
        warm.append(time.perf_counter() - ts)
    row["warm"] = statistics.median(warm)
    row["iterations_warm"] = int(solver.iter)
    row.update(measure(model, solver))
    return row


def main(argv: list[str] | None = None) -> int:
    """Run every (robot, length); print or write the JSON rows."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--lengths", default="0.2,0.4,0.6")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--threads", default="1,2", help="thread counts; the last one is reported")
    ap.add_argument("--robots", default="talos_locked,talos_legs")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    rows = [
        bench(robot, float(L), args.repeats, [int(n) for n in args.threads.split(",")])
        for robot in args.robots.split(",")
        for L in args.lengths.split(",")
    ]
    meta = {"crocoddyl": crocoddyl.__version__, "pinocchio": pin.__version__}
    metrics.emit_json({"versions": meta, "rows": rows}, args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
