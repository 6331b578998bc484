"""A walk: planned primitives placed in the world, concatenated, verified and exported.

**Placement.** Each primitive is stored in the frame of its stance sole. A walk places primitive
*i* by the world pose ``M_i`` of that sole, known from the accumulated foot placements: the walk
begins at ``stand`` with its *stand frame* (:func:`stand_frame`: origin midway between the two
sole frames, x along their mean heading, z up, floor z = 0) at the world pose ``start``
(``(x, y, yaw)``; by default the world origin, x forward); after each primitive the pose of
the foot it moved becomes ``M_i * T_i(T)``, with ``T_i(t)`` the pose of the non-stance sole in
the stance sole frame (pinocchio forward kinematics of the stored joints). Before a primitive is
placed, ``M_i * T_i(0)`` must equal the pose the other foot already has (1e-6 m / 1e-6 rad),
otherwise the sequence is refused.

**World samples.** A primitive's samples (:func:`..motion.primitive.sample_at`) are mapped with
``M = (R, o)``: positions ``R p + o``, orientations ``R · Q``, velocities and accelerations
``R v``, the ZMP as a point of the floor, and the contact wrenches ``f' = R f``,
``m' = R m + o × f'`` (moments about the world origin).

**Grid.** The walk is sampled on one uniform grid of step ``dt <= 5 ms`` that holds every join
instant exactly once: ``dt`` is the largest ``5 ms / k`` (k = 1 … 50) of which every primitive's
duration is an integer multiple; a sample at a join belongs to the later primitive (its state
equals the earlier one's end, which the verification checks).

**Verification** (:func:`verify_walk`) recomputes, independently of the primitives' own frames,
the whole walk in the world frame with pinocchio on a 1 kHz grid: the ground wrench the motion
needs (rnea of the world-frame state), the ZMP and the support polygon of the contact vertices
(placed by forward kinematics in the world), contact-vertex slip over every contiguous contact
interval *across joins* (a foot that stays down through several primitives must not move),
penetration, the torques (rnea with the contact wrenches) against the limits, per-foot normal
force, friction and CoP, and the state at every join (joint position, velocity, acceleration,
torque, contact wrenches and base pose on both sides). The stored 5 ms samples are checked as
data against the same recomputation (``stored.`` checks).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..check.standard import MM, STANDARD
from ..check.verify import Recomputation, VerificationReport
from ..check.walk import join_checks, walk_checks
from ..errors import WalkError
from ..library.database import (
    PrimitiveDatabase,
)
from ..model.robot import Biped, Side
from ..model.terrain import leaning_gravity, slope_gravity
from ..motion.primitive import (
    SAMPLE_DT,
    Primitive,
    mechanical_energy,
    positive_work,
    rooted_base_state,
    sample_at,
)
from .planner import Plan
from .poses import mid_frame

# a join: both sides of it must agree (the boundary postures are exact)


@dataclass(frozen=True)
class Footstep:
    """Where a foot stands during part of the walk.

    Attributes
    ----------
    index: Running number (0 and 1: the initial standing feet).
    side: The foot.
    position: World position of its sole frame origin [m].
    yaw: Heading of the sole frame about z [rad].
    t_from, t_to: The foot is on the floor there from ``t_from`` (touch-down) to ``t_to``
        (lift-off, or the end of the walk) [s].
    primitive: The primitive that placed it ('' for the initial feet).
    """

    index: int
    side: Side
    position: np.ndarray
    yaw: float
    t_from: float
    t_to: float
    primitive: str = ""


@dataclass(frozen=True)
class Segment:
    """One placed primitive: ``primitive`` runs from ``t0``, its stance sole at ``placement``."""

    primitive: Primitive
    t0: float
    placement: pin.SE3

    @property
    def t1(self) -> float:
        """End time [s]."""
        return self.t0 + self.primitive.duration


def _other_sole_pose(prim: Primitive, biped: Biped, t: float) -> pin.SE3:
    """Pose of the non-stance sole in the stance sole frame at time ``t`` (pinocchio FK)."""
    qj = prim.joints.evaluate([t])[0]
    z = np.zeros_like(qj)
    q, _, _ = rooted_base_state(biped, prim.stance, qj, z, z)
    d = biped.model.createData()
    pin.framesForwardKinematics(biped.model, d, q)
    return d.oMf[biped.sole_frame_ids[prim.other]].copy()


def _yaw(M: pin.SE3) -> float:
    R = M.rotation
    return float(np.arctan2(R[1, 0], R[0, 0]))


def floor_pose(x: float, y: float, yaw: float) -> pin.SE3:
    """The pose of a frame on the floor at ``(x, y)`` [m], turned by ``yaw`` [rad] about z."""
    return pin.SE3(pin.utils.rotate("z", float(yaw)), np.array([float(x), float(y), 0.0]))


def planar_pose(M: pin.SE3) -> tuple[float, float, float]:
    """``(x, y, yaw)`` [m, m, rad] of a pose on the floor (the inverse of :func:`floor_pose`)."""
    return float(M.translation[0]), float(M.translation[1]), _yaw(M)


def stand_frame(left: pin.SE3, right: pin.SE3) -> pin.SE3:
    """The frame of a pair of feet (:func:`.poses.mid_frame`): origin midway between the sole
    frames, on the floor plane of the soles' mean height, x along their mean heading.
    """
    x, y, yaw = mid_frame(planar_pose(left), planar_pose(right))
    z = 0.5 * (left.translation[2] + right.translation[2])
    return pin.SE3(pin.utils.rotate("z", yaw), np.array([x, y, z]))


def to_world(samples: dict[str, np.ndarray], M: pin.SE3) -> dict[str, np.ndarray]:
    """Map samples of a primitive (stance sole frame) to the world by the stance sole pose ``M``."""
    R, o = M.rotation, M.translation
    out = dict(samples)
    out["base_position"] = samples["base_position"] @ R.T + o
    qR = pin.Quaternion(R)
    out["base_quaternion"] = np.array(
        [(qR * pin.Quaternion(np.asarray(qq, float))).coeffs() for qq in samples["base_quaternion"]]
    ).reshape(-1, 4)
    for k in (
        "base_linear_velocity",
        "base_angular_velocity",
        "base_linear_acceleration",
        "base_angular_acceleration",
    ):
        out[k] = samples[k] @ R.T
    out["com"] = samples["com"] @ R.T + o
    z = np.column_stack([samples["zmp"], np.zeros(len(samples["zmp"]))])
    out["zmp"] = (z @ R.T + o)[:, :2]
    for s in Side:
        w = samples[f"contact_wrench_{s.value}"]
        f = w[:, :3] @ R.T
        m = w[:, 3:] @ R.T + np.cross(o, f)
        out[f"contact_wrench_{s.value}"] = np.column_stack([f, m])
    if o[2] != 0.0:
        # a stance sole above the floor (a tread): a walk's ZMP is on the world floor plane
        # z = 0, as its recomputation's (the primitive's is on its stance sole's plane)
        W = sum(out[f"contact_wrench_{s.value}"] for s in Side)
        with np.errstate(divide="ignore", invalid="ignore"):
            out["zmp"] = np.column_stack([-W[:, 4] / W[:, 2], W[:, 3] / W[:, 2]])
    return out


class Walk:
    """A walk: placed primitives, sampled in the world frame (module docstring).

    Attributes
    ----------
    name: Walk name (the ``/walks/<name>`` group).
    biped: The robot.
    segments: The placed primitives in order.
    footsteps: Every foot placement with the interval it is on the floor.
    plan: The plan it came from (None if built from a sequence).
    start_pose: World pose of the stand frame of the first posture (:func:`stand_frame`).
    """

    def __init__(
        self,
        name: str,
        biped: Biped,
        primitives: Sequence[Primitive],
        plan: Plan | None = None,
        placements: Sequence[pin.SE3] | None = None,
        start: pin.SE3 | tuple[float, float, float] | None = None,
    ) -> None:
        if not primitives:
            raise WalkError("a walk needs at least one primitive")
        for a, b in zip(primitives, primitives[1:], strict=False):
            if a.end_flag != b.start_flag:  # a static posture or a moving join: one flag
                raise WalkError(
                    f"{a.name} ends at {a.end_flag} but {b.name} starts at {b.start_flag}"
                )
        slopes = sorted({p.slope for p in primitives})
        if len(slopes) > 1:
            raise WalkError(f"a walk stands on one slope, these primitives on {slopes} deg")
        self.name = name
        self.biped = biped
        #: [deg] the slope the whole walk stands on (its primitives' flags name it): its world
        #: frame is the slope's plane, x up the slope, under gravity that leans in it
        #: (:func:`~..model.terrain.slope_gravity`); 0 on level ground
        self.slope = slopes[0]
        self.plan = plan
        self._cache: dict[tuple[str, bytes], dict[str, np.ndarray]] = {}
        self.segments: list[Segment] = []
        self.footsteps: list[Footstep] = []
        if placements is not None and start is not None:
            raise WalkError("give the start pose or the placements, not both")
        if start is not None and not isinstance(start, pin.SE3):
            start = floor_pose(*start)
        self._place(list(primitives), placements, start)

    # -- construction ----------------------------------------------------------------------
    def _place(
        self,
        prims: list[Primitive],
        placements: Sequence[pin.SE3] | None,
        start: pin.SE3 | None,
    ) -> None:
        b = self.biped
        first = prims[0]
        T0 = _other_sole_pose(first, b, 0.0)
        if placements is None:
            # the stand frame of the first posture at ``start`` (default: the world origin)
            sides = {first.stance: pin.SE3.Identity(), first.other: T0}
            mid = stand_frame(sides[Side.LEFT], sides[Side.RIGHT])
            stance_pose = (start or pin.SE3.Identity()) * mid.inverse()
        else:
            stance_pose = placements[0]
        poses = {first.stance: stance_pose, first.other: stance_pose * T0}
        self.start_pose = stand_frame(poses[Side.LEFT], poses[Side.RIGHT])
        steps: dict[Side, Footstep] = {}
        for i, s in enumerate((first.stance, first.other)):
            steps[s] = Footstep(i, s, poses[s].translation.copy(), _yaw(poses[s]), 0.0, 0.0)
        done: list[Footstep] = []
        t = 0.0
        for k, p in enumerate(prims):
            M = poses[p.stance] if placements is None else placements[k]
            if placements is not None:
                err = np.abs(M.translation - poses[p.stance].translation).max()
                if err > STANDARD.placement_tol:
                    raise WalkError(f"{p.name}: stored placement is {err:.2e} m off its foot")
            start = M * _other_sole_pose(p, b, 0.0)
            dev = pin.log6(poses[p.other].actInv(start)).vector
            if np.abs(dev).max() > STANDARD.placement_tol:
                prev = self.segments[-1].primitive.name if self.segments else "the start"
                raise WalkError(
                    f"{p.name} does not continue {prev}: its {p.other.value} foot would start "
                    f"{np.abs(dev).max():.2e} m/rad away from where it stands"
                )
            self.segments.append(Segment(p, t, M))
            end = M * _other_sole_pose(p, b, p.duration)
            moved = (
                np.linalg.norm(pin.log6(poses[p.other].actInv(end)).vector) > STANDARD.placement_tol
            )
            if moved:
                lift, land = _swing_times(p)
                old = steps[p.other]
                done.append(_with_times(old, old.t_from, t + lift))
                steps[p.other] = Footstep(
                    0, p.other, end.translation.copy(), _yaw(end), t + land, 0.0, p.name
                )
            poses[p.other] = end
            t += p.duration
        done += [_with_times(s, s.t_from, t) for s in steps.values()]
        done.sort(key=lambda s: (s.t_from, s.side.value))
        self.footsteps = [
            Footstep(i, s.side, s.position, s.yaw, s.t_from, s.t_to, s.primitive)
            for i, s in enumerate(done)
        ]
        self._final_poses = poses

    # -- timing ------------------------------------------------------------------------------
    @property
    def duration(self) -> float:
        """Total duration [s]."""
        return self.segments[-1].t1

    @property
    def join_times(self) -> np.ndarray:
        """Instants where one primitive ends and the next begins [s]."""
        return np.array([s.t0 for s in self.segments[1:]])

    @property
    def names(self) -> list[str]:
        """The primitive sequence."""
        return [s.primitive.name for s in self.segments]

    @property
    def end_pose(self) -> pin.SE3:
        """World pose of the stand frame (:func:`stand_frame`) of the feet at the end."""
        return stand_frame(self._final_poses[Side.LEFT], self._final_poses[Side.RIGHT])

    @property
    def displacement(self) -> tuple[float, float, float]:
        """``(dx, dy, dyaw)`` [m, m, rad] of the end stand frame in the start stand frame."""
        return planar_pose(self.start_pose.actInv(self.end_pose))

    @property
    def distance(self) -> float:
        """Forward displacement of the feet (the stand frame, midway between them) from start to
        end, along the start heading [m].
        """
        return self.displacement[0]

    def grid_step(self, dt: float = SAMPLE_DT) -> float:
        """Largest ``dt / k`` (k <= 50) dividing every primitive duration (module docstring)."""
        for k in range(1, 51):
            h = dt / k
            n = [s.primitive.duration / h for s in self.segments]
            if all(abs(x - round(x)) < 1e-6 for x in n):
                return h
        raise WalkError(
            f"no grid step <= {dt} s holds every join (durations "
            f"{sorted({round(s.primitive.duration, 6) for s in self.segments})})"
        )

    def grid(self, dt: float = SAMPLE_DT) -> np.ndarray:
        """The uniform time grid of step :meth:`grid_step` (0 and the end included)."""
        h = self.grid_step(dt)
        n = int(round(self.duration / h))
        return np.arange(n + 1) * h

    def segment_of(self, t: np.ndarray) -> np.ndarray:
        """Segment index of each time (a join belongs to the later segment)."""
        starts = np.array([s.t0 for s in self.segments])
        idx = np.searchsorted(starts, np.asarray(t) + 1e-9, side="right") - 1
        return np.clip(idx, 0, len(self.segments) - 1)

    # -- sampling ----------------------------------------------------------------------------
    def _local(self, prim: Primitive, tau: np.ndarray) -> dict[str, np.ndarray]:
        key = (prim.name, np.round(tau * 1e9).astype(np.int64).tobytes())
        hit = self._cache.get(key)
        if hit is None:
            hit = sample_at(prim, self.biped, tau)
            self._cache[key] = hit
        return hit

    def sample_at(self, t: np.ndarray) -> dict[str, np.ndarray]:
        """World-frame samples (the HDF5 ``samples`` datasets) at walk times ``t`` [s]."""
        t = np.atleast_1d(np.asarray(t, float))
        seg = self.segment_of(t)
        parts = []
        for i in np.unique(seg):
            s = self.segments[i]
            m = seg == i
            tau = np.clip(t[m] - s.t0, 0.0, s.primitive.duration)
            w = to_world(self._local(s.primitive, tau), s.placement)
            w["t"] = t[m]
            parts.append((np.flatnonzero(m), w))
        out = {}
        for k in parts[0][1]:
            arr = np.zeros((t.size, *np.shape(parts[0][1][k])[1:]))
            for ix, w in parts:
                arr[ix] = w[k]
            out[k] = arr
        out["t"] = t
        return out

    def sample(self, dt: float = SAMPLE_DT) -> dict[str, np.ndarray]:
        """Samples on :meth:`grid` (``dt`` <= 5 ms by default)."""
        return self.sample_at(self.grid(dt))

    def contact_groups(self, t: np.ndarray) -> list[tuple[np.ndarray, dict[Side, tuple[int, ...]]]]:
        """The times ``t`` grouped by (primitive, phase): per group the sample indices and the
        indices of each foot's sole corners scheduled on the floor (stance: all four).
        """
        t = np.atleast_1d(np.asarray(t, float))
        seg = self.segment_of(t)
        out = []
        for i in np.unique(seg):
            s = self.segments[i]
            p = s.primitive
            m = np.flatnonzero(seg == i)
            ph = p.joints.phase_of(np.clip(t[m] - s.t0, 0.0, p.duration))
            for k in np.unique(ph):
                sel = m[ph == k]
                out.append(
                    (sel, {p.stance: (0, 1, 2, 3), p.other: tuple(p.contacts[k].other_vertices)})
                )
        return out


def _with_times(fs: Footstep, t_from: float, t_to: float) -> Footstep:
    return Footstep(fs.index, fs.side, fs.position, fs.yaw, t_from, t_to, fs.primitive)


def _swing_times(p: Primitive) -> tuple[float, float]:
    """Lift-off and touch-down of the moving foot (start and end of its airborne phases)."""
    air = [k for k, c in enumerate(p.contacts) if c.airborne]
    if not air:
        return 0.0, p.duration
    T = p.phase_times
    return float(T[air[0]]), float(T[air[-1] + 1])


def build_walk(
    db: PrimitiveDatabase,
    plan: Plan | Sequence[str],
    name: str = "walk",
    start: pin.SE3 | tuple[float, float, float] | None = None,
) -> Walk:
    """Place and concatenate the primitives of ``plan`` (a :class:`Plan` or a name list), the
    first standing posture's stand frame at the world pose ``start`` (``(x, y, yaw)`` [m, m,
    rad] or an SE3; default the world origin, x forward).
    """
    from ..model.robot import load_robot_from_hdf5

    names = plan.names if isinstance(plan, Plan) else list(plan)
    biped = load_robot_from_hdf5(db.path)
    cache: dict[str, Primitive] = {}
    prims = []
    for n in names:
        if n not in cache:
            cache[n] = db.primitive(n)
        prims.append(cache[n])
    return Walk(name, biped, prims, plan if isinstance(plan, Plan) else None, start=start)


# -------------------------------------------------------------------------------------------------
# verification
# -------------------------------------------------------------------------------------------------
def _join_states(walk: Walk) -> list[tuple[float, dict[str, np.ndarray], dict[str, np.ndarray]]]:
    """Both sides of every join: (t, end of the earlier, start of the later), placed by the
    walk's placements but expressed in the later primitive's stance sole frame (moments about its
    origin), so that what is compared does not depend on where in the world the join is.
    """
    out = []
    for a, b in zip(walk.segments, walk.segments[1:], strict=False):
        a_in_b = b.placement.actInv(a.placement)
        A = to_world(walk._local(a.primitive, np.array([a.primitive.duration])), a_in_b)
        B = to_world(walk._local(b.primitive, np.array([0.0])), pin.SE3.Identity())
        out.append((b.t0, A, B))
    return out


def verify_walk(
    walk: Walk, samples: dict[str, np.ndarray] | None = None, dt: float = 1e-3
) -> VerificationReport:
    """Dense world-frame verification of a whole walk (module docstring); on a slope in its
    plane's frame, under the gravity that leans there (:attr:`Walk.slope`).
    """
    g = slope_gravity(walk.slope, walk.biped.gravity) if walk.slope else None
    with leaning_gravity(walk.biped.model, g):
        return _verify_walk(walk, samples, dt)


def _verify_walk(
    walk: Walk, samples: dict[str, np.ndarray] | None, dt: float
) -> VerificationReport:
    t0 = time.perf_counter()
    t = walk.grid(dt)
    dense = walk.sample_at(t)
    E = Recomputation(walk.biped, dense)
    scene = getattr(walk.plan, "scene", None)
    ground = None if scene is None or scene.is_flat else scene.ground  # its treads
    blocks = () if scene is None else tuple(scene.blocks())  # its solids
    checks = walk_checks(walk.biped, walk.contact_groups(E.t), dense, E, "", ground, blocks)
    checks.update(join_checks(_join_states(walk)))
    margins = [checks["zmp_margin"].worst / MM]
    n_stored = 0
    if samples is not None:
        ES = Recomputation(walk.biped, samples)
        n_stored = ES.t.size
        groups = walk.contact_groups(ES.t)
        checks.update(walk_checks(walk.biped, groups, samples, ES, "stored.", ground, blocks))
        margins.append(checks["stored.zmp_margin"].worst / MM)
    mech = mechanical_energy(t, E.tau, dense["joint_velocity"])
    pos = positive_work(t, E.tau, dense["joint_velocity"])
    dist = walk.distance
    mg = walk.biped.mass * walk.biped.gravity
    return VerificationReport(
        passed=all(c.passed for c in checks.values()),
        checks=checks,
        mechanical_energy=mech,
        positive_work=pos,
        cost_of_transport=mech / (mg * dist) if dist > 1e-3 else None,
        min_zmp_margin=float(min(margins)),
        dt=float(t[1] - t[0]),
        n_dense=t.size,
        n_stored=n_stored,
        verify_time=time.perf_counter() - t0,
        extras={
            "distance": dist,
            # along the start heading, like the distance
            "com_displacement": float(walk.start_pose.rotation[:, 0] @ (E.com[-1] - E.com[0])),
        },
    )


# -------------------------------------------------------------------------------------------------
# export
# -------------------------------------------------------------------------------------------------


__all__ = [
    "Footstep",
    "Walk",
    "WalkError",
    "Segment",
    "build_walk",
    "floor_pose",
    "planar_pose",
    "stand_frame",
    "to_world",
    "verify_walk",
]
