"""Physics replay of stored primitives and walks in MuJoCo: do they survive real contacts.

The synthesised motions are checked by the dense verifier against the *model* the NLP used
(rigid, perfectly tracked, contacts as constraints). Here the same motion is played back in an
independent rigid-body simulator with compliant, frictional contacts and joint torques limited
at the URDF efforts, and what the floor does is measured. The MJCF model is
:mod:`.mjcf`, the contacts and pass criteria :mod:`.criteria`, videos :mod:`.video`.

Control. Every actuated joint gets a torque actuator
``tau = tau_ff(t) + Kp (q_ref(t) - q) + Kd (qd_ref(t) - qd)`` clamped at ``+-effort`` (the URDF
effort limit, ``biped.limits.effort``); the NLP itself keeps ``|tau_ff| <= 0.98 effort``. The
reference is the stored trajectory interpolated to the timestep (cubic Hermite in position using
the stored velocities, Hermite in velocity using the stored accelerations when present, linear in
torque). Gains are per kg of robot mass: ``Kp = 25 N m/rad/kg * m``, ``Kd = 1 N m s/rad/kg * m``
by default (375 N m/rad and 15 N m s/rad for the 15 kg TULip), plus ``h Kd qdd_ref`` under the
default ``Euler`` integrator, whose joint armature ``h Kd`` carries the implicit damping
(:mod:`.mjcf`). The run starts from the stored
initial state (base pose, world-frame base velocities converted to MuJoCo's free-joint
convention, joint positions and velocities).

Scene. A walk planned through a scene (``wpsynth plan --scene``) stores it; ``wpsynth simulate``
builds its boxes and slopes into the model (:func:`~.mjcf.build_sim_model` with ``scene``), the
legs' collision geoms with them, measures the soles against the ground under them and fails the
replay on any leg contact with the scene (``scene_contact``, :mod:`.criteria`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import SimulationError
from ..model.robot import Biped
from ..walk.scene import Scene
from ..walk.walk_file import read_walk_samples, walk_names
from .criteria import (
    FEET,
    MAX_HEIGHT_DROP,
    MAX_TILT,
    Criterion,
    ReplayTrace,
    cop_of_wrench,
    cubic_hermite,
    evaluate_criteria,
    ground_height,
    infer_contacts,
    linear_interpolant,
    window_mean,
)
from .mjcf import (
    SimModel,
    SimulationParameters,
    build_sim_model,
    damping_armature,
    scene_geometry,
    set_state,
)
from .stabiliser import FootAnchoring

REQUIRED_SAMPLES = (
    "t",
    "base_position",
    "base_quaternion",
    "base_linear_velocity",
    "base_angular_velocity",
    "joint_position",
    "joint_velocity",
    "joint_torque",
    "contact_wrench_left",
    "contact_wrench_right",
    "zmp",
    "com",
)


@dataclass
class ReplayReport:
    """Result of one physics replay.

    Attributes
    ----------
    name: Primitive or walk name.
    duration: Stored duration [s].
    simulated: Simulated duration [s] (shorter than ``duration`` after a fall).
    fell: The run stopped because the base tilted or dropped beyond the limits.
    criteria: The measures, see the module docstring.
    kp, kd: Gains used [N m/rad], [N m s/rad].
    trace: Recorded time series (not in :meth:`to_dict`).
    """

    name: str
    duration: float
    simulated: float
    fell: bool
    criteria: tuple[Criterion, ...]
    kp: float
    kd: float
    trace: ReplayTrace | None = field(default=None, repr=False)

    @property
    def passed(self) -> bool:
        """No fall and every criterion within its limit."""
        return not self.fell and all(c.passed for c in self.criteria)

    def criterion(self, name: str) -> Criterion:
        """The criterion called ``name``."""
        for c in self.criteria:
            if c.name == name:
                return c
        raise KeyError(name)

    def failures(self) -> list[str]:
        """One line per failed criterion."""
        out = [f"fell at t = {self.simulated:.3f} s"] if self.fell else []
        for c in self.criteria:
            if not c.passed:
                out.append(
                    f"{c.name} = {c.worst:.4g} {c.unit} > {c.limit:.4g} {c.unit} "
                    f"at t = {c.time:.3f} s" + (f" ({c.detail})" if c.detail else "")
                )
        return out

    def summary(self) -> str:
        """A readable table of the criteria."""
        lines = [
            f"{self.name}: {'PASSED' if self.passed else 'FAILED'}  (simulated "
            f"{self.simulated:.3f} of {self.duration:.3f} s, Kp {self.kp:.1f} N m/rad, "
            f"Kd {self.kd:.2f} N m s/rad{', FELL' if self.fell else ''})",
            f"  {'criterion':<22}{'worst':>11}{'limit':>11}  {'unit':<6}{'at t [s]':>9}  ok",
        ]
        for c in self.criteria:
            lim = "-" if c.limit is None else f"{c.limit:.4g}"
            tt = "-" if not math.isfinite(c.time) else f"{c.time:.3f}"
            ok = "-" if c.limit is None else ("yes" if c.passed else "NO")
            lines.append(f"  {c.name:<22}{c.worst:>11.4g}{lim:>11}  {c.unit:<6}{tt:>9}  {ok}")
            if c.detail:
                lines.append(f"    {c.detail}")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python form (JSON-serialisable)."""
        return {
            "name": self.name,
            "duration": self.duration,
            "simulated": self.simulated,
            "fell": self.fell,
            "passed": self.passed,
            "kp": self.kp,
            "kd": self.kd,
            "criteria": {c.name: c.to_dict() for c in self.criteria},
        }


def check_samples(biped: Biped, samples: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The sample arrays as float arrays, after checking names, shapes and the time grid."""
    missing = [k for k in REQUIRED_SAMPLES if k not in samples]
    if missing:
        raise SimulationError(f"samples lack {', '.join(missing)}")
    s = {k: np.asarray(v, float) for k, v in samples.items()}
    t = s["t"]
    if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
        raise SimulationError("samples 't' must be increasing with >= 2 times")
    n = biped.n_joints
    cols = {"base_quaternion": 4, "zmp": 2, "contact_wrench_left": 6, "contact_wrench_right": 6}
    for k in REQUIRED_SAMPLES[1:]:
        want = (t.size, n if k.startswith("joint_") else cols.get(k, 3))
        if s[k].shape != want:
            raise SimulationError(f"samples {k!r} has shape {s[k].shape}, expected {want}")
    for k, v in s.items():
        if not np.all(np.isfinite(v)):
            raise SimulationError(f"samples {k!r} are not all finite")
    return s


def replay(
    biped: Biped,
    samples: Mapping[str, np.ndarray],
    *,
    name: str = "",
    params: SimulationParameters | None = None,
    sim: SimModel | None = None,
    base_offset: np.ndarray | None = None,
    scene: Scene | None = None,
) -> ReplayReport:
    """Play the sampled motion back in MuJoCo under PD + feed-forward torque control.

    Parameters
    ----------
    biped
        The robot (e.g. :func:`wpsynth.model.robot.load_robot_from_hdf5`).
    samples
        Datasets of an HDF5 ``samples`` group (primitive or walk), see ``docs/format.md``.
    name
        Name used in the report.
    params
        Physics/control settings (default :class:`SimulationParameters`); ignored when ``sim``
        is given (its own parameters are used).
    sim
        A model from :func:`build_sim_model` to reuse across replays.
    base_offset
        Added to the stored initial base position [m] (a perturbation for tests).
    scene
        The walk's scene (:class:`~..walk.scene.Scene`): built into the model when ``sim`` is
        not given; a given ``sim`` must have been built with it (or has its own, then this may
        be None). Keep-out regions only: flat ground.

    Returns
    -------
    ReplayReport
        The criteria of the module docstring and the recorded :class:`ReplayTrace`.
    """
    import mujoco

    s = check_samples(biped, samples)
    scene = scene_geometry(scene)
    if sim is not None and scene is not None and sim.scene != scene:
        raise SimulationError(
            f"replay {name or 'run'}: the given sim model was not built with the scene "
            f"{scene.source or '(given)'}; build it with build_sim_model(..., scene)"
        )
    sim = sim or build_sim_model(biped, params, scene)
    scene = sim.scene
    p = sim.params
    m = sim.model
    d = mujoco.MjData(m)
    ts = s["t"] - s["t"][0]
    T = float(ts[-1])
    t_sim, q_ref, ctrl = _references(biped, sim, s, ts)
    effort = biped.limits.effort
    contacts = infer_contacts(biped, s, p, scene)
    anchoring = FootAnchoring(biped, s, contacts, t_sim, q_ref) if p.stabilise else None
    base0 = s["base_position"][0] + (0.0 if base_offset is None else np.asarray(base_offset))
    set_state(
        sim,
        d,
        base0,
        s["base_quaternion"][0],
        s["joint_position"][0],
        s["base_linear_velocity"][0],
        s["base_angular_velocity"][0],
        s["joint_velocity"][0],
    )
    mujoco.mj_forward(m, d)
    K = len(t_sim)
    rec = _Recorder(biped, sim, K)
    base_ref_z = np.interp(t_sim, ts, s["base_position"][:, 2])
    fell = False
    k_end = K - 1
    for k in range(K):
        rec.qpos[k] = d.qpos
        q = d.qpos[sim.qpos_adr].copy()
        qd = d.qvel[sim.dof_adr].copy()
        ctrl_k = ctrl[k]
        if anchoring is not None:  # d.xpos/xmat: the kinematics of the previous step's start
            ctrl_k = ctrl_k + sim.kp * anchoring.offset(k, *_placements(sim, d))
        d.ctrl[sim.actuator_ids] = ctrl_k
        cmd = ctrl_k - sim.kp * q - sim.kd * qd
        rec.sat[k] = np.abs(cmd) > effort
        rec.tau[k] = np.clip(cmd, -effort, effort)
        rec.qerr[k] = q_ref[k] - q
        if k < K - 1:
            mujoco.mj_step(m, d)  # forward at t_k (contacts, xpos) then integrate to t_k+1
        else:
            mujoco.mj_forward(m, d)
        rec.measure(k, d, t_sim[k])
        drop = (base_ref_z[k] - rec.base[k, 2]) / max(base_ref_z[k], 1e-9)
        if rec.tilt[k] >= MAX_TILT or drop >= MAX_HEIGHT_DROP or not np.all(np.isfinite(d.qpos)):
            fell = True
            k_end = k
            break
    trace = rec.trace(t_sim, k_end, p, biped.mass * biped.gravity)
    criteria = evaluate_criteria(biped, s, ts, contacts, trace, p, fell, scene)
    return ReplayReport(
        name=name,
        duration=T,
        simulated=float(trace.t[-1]),
        fell=fell,
        criteria=criteria,
        kp=sim.kp,
        kd=sim.kd,
        trace=trace,
    )


def _references(
    biped: Biped, sim: SimModel, s: Mapping[str, np.ndarray], ts: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The simulation's times, the joint position references and the actuators' commands
    (feed-forward torque, plus the damping armature's share, plus the PD terms of the
    references) at every timestep.
    """
    p = sim.params
    T, dt = float(ts[-1]), p.timestep
    n_steps = int(round(T / dt))
    t_sim = np.arange(n_steps + 1) * dt
    t_sim[-1] = min(t_sim[-1], T)
    qd_ref = (
        cubic_hermite(ts, s["joint_velocity"], s["joint_acceleration"], t_sim)
        if "joint_acceleration" in s
        else linear_interpolant(ts, s["joint_velocity"], t_sim)
    )
    q_ref = cubic_hermite(ts, s["joint_position"], s["joint_velocity"], t_sim)
    tau_ff = linear_interpolant(ts, s["joint_torque"], t_sim)
    armature = damping_armature(p, biped)
    if armature and "joint_acceleration" in s:  # the integrator's inertia, not the robot's
        tau_ff = tau_ff + armature * linear_interpolant(ts, s["joint_acceleration"], t_sim)
    return t_sim, q_ref, tau_ff + sim.kp * q_ref + sim.kd * qd_ref


def _placements(sim: SimModel, d) -> tuple[pin.SE3, tuple[pin.SE3, ...]]:
    """The simulated base and sole placements (for the stabiliser's anchoring)."""
    bid = sim.base_body_id
    base = pin.SE3(d.xmat[bid].reshape(3, 3).copy(), d.xpos[bid].copy())
    soles = tuple(
        pin.SE3(
            d.site_xmat[sim.sole_site_ids[f]].reshape(3, 3).copy(),
            d.site_xpos[sim.sole_site_ids[f]].copy(),
        )
        for f in FEET
    )
    return base, soles


class _Recorder:
    """What a replay records at each of its ``K`` timesteps, and the trace it makes."""

    def __init__(self, biped: Biped, sim: SimModel, K: int) -> None:
        n = biped.n_joints
        self.sim = sim
        self.qpos = np.zeros((K, sim.model.nq))
        self.base = np.zeros((K, 3))
        self.tilt = np.zeros(K)
        self.corners = np.zeros((K, 2, 4, 3))
        self.force = np.zeros((K, 2, 3))
        self.moment = np.zeros((K, 2, 3))
        self.qerr = np.zeros((K, n))
        self.tau = np.zeros((K, n))
        self.sat = np.zeros((K, n), bool)
        self.verts = {f: np.column_stack([biped.foot.vertices(f), np.zeros(4)]) for f in FEET}
        self.geom_foot = {sim.sole_geom_ids[f]: k for k, f in enumerate(FEET)}
        self.f6 = np.zeros(6)
        self.scene_contacts: list[tuple[float, str, str, float]] = []
        # the vertical: against the model's gravity (on a slope it leans in the model's frame)
        g = np.asarray(sim.model.opt.gravity, float)
        self.up = -g / np.linalg.norm(g)

    def measure(self, k: int, d, t: float) -> None:
        """Record the state of ``d`` (positions and contacts computed at time t_sim[k] = ``t``;
        a leg geom's contact with a scene geom goes to :attr:`scene_contacts`, not to the feet).
        """
        import mujoco

        sim = self.sim
        self.base[k] = d.xpos[sim.base_body_id]
        z_axis = d.xmat[sim.base_body_id].reshape(3, 3)[:, 2]
        self.tilt[k] = math.acos(max(-1.0, min(1.0, float(z_axis @ self.up))))
        for j, f in enumerate(FEET):
            sid = sim.sole_site_ids[f]
            R = d.site_xmat[sid].reshape(3, 3)
            self.corners[k, j] = self.verts[f] @ R.T + d.site_xpos[sid]
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom[0]), int(c.geom[1])
            if g2 in self.geom_foot:
                j, sign = self.geom_foot[g2], 1.0  # the normal points from geom1 to geom2
            elif g1 in self.geom_foot:
                j, sign = self.geom_foot[g1], -1.0
            else:
                legs, objs = sim.leg_geom_ids, sim.scene_geom_ids
                for a, b in ((g1, g2), (g2, g1)):
                    if a in legs and b in objs:
                        self.scene_contacts.append((float(t), legs[a], objs[b], -float(c.dist)))
                continue
            mujoco.mj_contactForce(sim.model, d, i, self.f6)
            fw = sign * (c.frame.reshape(3, 3).T @ self.f6[:3])
            self.force[k, j] += fw
            self.moment[k, j] += np.cross(c.pos, fw)

    def trace(self, t_sim: np.ndarray, k_end: int, p, weight: float) -> ReplayTrace:
        """The recorded trace up to ``k_end`` (the CoPs of the force-window means)."""
        sl = slice(0, k_end + 1)
        avg_f = window_mean(self.force[sl], p.force_window, p.timestep)
        avg_m = window_mean(self.moment[sl], p.force_window, p.timestep)
        foot_h = total_h = None
        if self.sim.scene is not None:  # CoPs on the ground under the soles' centres
            foot_h = ground_height(self.sim.scene, self.corners[sl, :, :, :2].mean(axis=2))
            fz = np.clip(avg_f[..., 2], 0.0, None)
            w = fz.sum(axis=1)
            total_h = np.divide((fz * foot_h).sum(axis=1), w, out=np.zeros_like(w), where=w > 0)
        return ReplayTrace(
            t=t_sim[sl],
            qpos=self.qpos[sl],
            base_position=self.base[sl],
            base_tilt=self.tilt[sl],
            corners=self.corners[sl],
            foot_force=self.force[sl],
            foot_moment=self.moment[sl],
            foot_cop=cop_of_wrench(avg_f, avg_m, 1e-3 * weight, foot_h),
            cop=cop_of_wrench(avg_f.sum(axis=1), avg_m.sum(axis=1), 1e-3 * weight, total_h),
            joint_error=self.qerr[sl],
            torque=self.tau[sl],
            saturated=self.sat[sl],
            scene_contacts=list(self.scene_contacts) if self.sim.leg_geom_ids else None,
        )


# -------------------------------------------------------------------------------------------------
# files (used by ``wpsynth simulate``)
# -------------------------------------------------------------------------------------------------
def select_runs(
    path: str | Path,
    names: list[str] | tuple[str, ...] = (),
    walks: list[str] | tuple[str, ...] = (),
) -> list[tuple[str, str]]:
    """``(kind, name)`` pairs to replay from a file, ``kind`` being ``"primitive"`` or ``"walk"``.

    The given primitive ``names`` and ``walks``; with neither, every walk of ``/walks`` if the
    file has one, else every primitive. Unknown names are a :class:`SimulationError` naming the
    file; an unreadable or foreign file a :class:`~wpsynth.errors.DatabaseError`.
    """
    from ..library.database import open_database

    with open_database(path) as db:
        have = db.names()
    have_walks = walk_names(path)
    for n in names:
        if n not in have:
            raise SimulationError(f"{path}: no primitive {n!r} (have: {', '.join(have) or 'none'})")
    for g in walks:
        if g not in have_walks:
            raise SimulationError(
                f"{path}: no walk {g!r} (have: {', '.join(have_walks) or 'none'})"
            )
    if names or walks:
        return [("primitive", n) for n in names] + [("walk", g) for g in walks]
    if have_walks:
        return [("walk", g) for g in have_walks]
    if not have:
        raise SimulationError(f"{path}: no primitives and no walks to replay")
    return [("primitive", n) for n in have]


def run_samples(path: str | Path, kind: str, name: str) -> dict[str, np.ndarray]:
    """The samples of a primitive or walk of :func:`select_runs`."""
    if kind == "walk":
        return read_walk_samples(path, name)
    from ..library.database import open_database

    with open_database(path) as db:
        return db.samples(name)


def video_paths(video: str | Path, names: list[str]) -> dict[str, Path]:
    """Output file per run: ``video`` itself for one run, ``<stem>-<name><ext>`` for several.

    Checked before any replay: the suffix must be ``.gif`` or ``.mp4`` (MP4 needs ffmpeg).
    """
    video = Path(video)
    ext = video.suffix.lower()
    if ext not in (".gif", ".mp4"):
        raise SimulationError(f"{video}: video must be .gif or .mp4")
    if ext == ".mp4":
        import matplotlib.animation as animation

        if not animation.FFMpegWriter.isAvailable():
            raise SimulationError(f"{video}: writing MP4 needs ffmpeg on the PATH (use .gif)")
    if len(names) == 1:
        return {names[0]: video}
    return {n: video.with_name(f"{video.stem}-{n}{video.suffix}") for n in names}
