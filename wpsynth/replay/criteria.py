"""What a replay must show: the contacts the stored motion expects and the pass criteria.

Contacts the motion expects are read off the samples themselves (so a concatenated gait, whose
world frame is not a sole, works as well as a primitive): a stored sole corner is *in contact*
when its height (pinocchio forward kinematics of the stored configuration) is within 1 mm of the
floor and its foot's stored normal force exceeds ``1e-3 m g``; a foot *should be flat* when all
four of its corners are in contact ("flat-loaded").

Measures and pass criteria (:class:`ReplayReport`, one :class:`Criterion` each):

* ``base_tilt``: angle between the simulated base z axis and the vertical (against the model's
  gravity, which leans on a slope) < 0.5 rad; and
  ``base_height_drop``: (stored - simulated) base height / stored base height < 30 %
  (either one ends the run early: the robot fell);
* ``sole_lift``: highest corner of a flat-loaded sole <= 2 mm above the floor (up to 1 mm of it
  may be the stored motion itself: a stored corner within 1 mm of the floor counts as down);
* ``sole_slip``: largest horizontal displacement of a corner of a flat-loaded sole from where it
  was when the sole became flat-loaded (landing or first load) <= 2 mm;
* ``cop_outside_support``: distance of the measured total CoP (all contact forces of both soles,
  ``mj_contactForce``) outside the stored support polygon (convex hull of the in-contact stored
  corners) <= 1 mm. The contact wrench is averaged over 5 ms (the stored sample step) first: a
  soft-contact solver drops a lightly loaded corner for single 0.5 ms steps when it rises by a
  few micrometres, which makes the one-step CoP jump by centimetres without any effect on the
  motion. Instants are skipped when the measured normal force is below 5 % of the weight (the
  CoP is then ill-defined, e.g. during an impact bounce), within 10 ms of the start (the contact
  forces build up from zero in the first steps) and within 10 ms of a change of the stored
  contact set: at a switch the stored polygon jumps while the simulated contact set follows the
  tracked feet continuously, a few ms early or late;
* ``final_base_error``: distance between the simulated and stored base positions at the end
  <= 10 mm;
* ``scene_contact`` (only in a model built with a scene's geometry, :mod:`.mjcf`): time [s]
  during which any non-sole robot geom (a leg's thigh, shank or foot box) touches a scene geom,
  limit 0, at the time of the first such contact; its detail names the geom pairs and when each
  first touched. A sole on a box (standing on a tread) is an ordinary foot contact.

Ground. Heights are measured from the ground under each point (:func:`ground_height`): the
highest top of a scene box, step-over or slope containing the point's (x, y) (a slope: its
plane there), else the floor z = 0. So a stored corner on a tread is in contact, a sole on a
tread is lifted by its height over the tread, and the CoPs are those on the plane of the ground
under the loaded feet (:func:`cop_of_wrench`). Without a scene the ground is z = 0 everywhere and
every measure is computed as before, bit for bit. ``base_height_drop`` stays relative to the
stored base height over z = 0 (a fall from a tread is detected by the tilt or a smaller drop).

Informational measures without a limit (diagnosis): measured CoP vs stored ZMP and per-foot
normal-force error (both on the CoP instants), base orientation error, joint tracking error,
time the torques spend at the effort limit and the peak applied torque relative to the effort.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ..model.robot import Biped, Side
from ..model.support import convex_hull
from .mjcf import SimulationParameters

if TYPE_CHECKING:
    from ..walk.scene import Scene

# pass limits
MAX_TILT = 0.5  # [rad]
MAX_HEIGHT_DROP = 0.30  # [1] fraction of the stored base height
MAX_SOLE_LIFT = 2e-3  # [m]
MAX_SOLE_SLIP = 2e-3  # [m]
COP_SLACK = 1e-3  # [m]
MAX_FINAL_BASE_ERROR = 10e-3  # [m]


# -------------------------------------------------------------------------------------------------
# stored contacts
# -------------------------------------------------------------------------------------------------
@dataclass
class StoredContacts:
    """The contacts a sampled motion expects, per sample (inferred from its kinematics and forces).

    Attributes
    ----------
    corners: (N, 2, 4, 3) world positions of the sole corners (foot order left, right) [m].
    in_contact: (N, 2, 4) corner within ``contact_height`` of the floor on a loaded foot.
    loaded: (N, 2) stored normal force above ``load_fraction`` of the weight.
    flat: (N, 2) all four corners of the foot in contact.
    normal_force: (N, 2) stored fz per foot [N].
    """

    corners: np.ndarray
    in_contact: np.ndarray
    loaded: np.ndarray
    flat: np.ndarray
    normal_force: np.ndarray

    def support_polygon(self, i: int):
        """Convex hull of the in-contact corners at sample ``i`` (None if there are none)."""
        pts = self.corners[i][self.in_contact[i]][:, :2]
        return convex_hull(pts) if len(pts) else None

    def switch_indices(self) -> np.ndarray:
        """Samples at which the set of in-contact corners differs from the previous sample's."""
        c = self.in_contact.reshape(len(self.in_contact), -1)
        return np.flatnonzero(np.any(c[1:] != c[:-1], axis=1)) + 1


FEET = (Side.LEFT, Side.RIGHT)


def ground_height(scene: Scene | None, xy: np.ndarray) -> np.ndarray:
    """Height [m] of the ground under each point ``xy`` (..., 2) (:meth:`Scene.ground`); zeros
    without a scene.
    """
    xy = np.asarray(xy, float)
    if scene is None:
        return np.zeros(xy.shape[:-1])
    return scene.ground(xy)


def infer_contacts(
    biped: Biped,
    samples: Mapping[str, np.ndarray],
    params: SimulationParameters | None = None,
    scene: Scene | None = None,
) -> StoredContacts:
    """Stored contact state of every sample, see the module docstring (corner heights over the
    ground of ``scene``, :func:`ground_height`).
    """
    p = params or SimulationParameters()
    m, d = biped.model, biped.model.createData()
    P, Q, J = samples["base_position"], samples["base_quaternion"], samples["joint_position"]
    N = len(P)
    corners = np.zeros((N, 2, 4, 3))
    verts = {s: np.column_stack([biped.foot.vertices(s), np.zeros(4)]) for s in FEET}
    for i in range(N):
        q = biped.configuration(J[i], P[i], Q[i] / np.linalg.norm(Q[i]))
        pin.framesForwardKinematics(m, d, q)
        for k, s in enumerate(FEET):
            oMs = d.oMf[biped.sole_frame_ids[s]]
            corners[i, k] = verts[s] @ oMs.rotation.T + oMs.translation
    fz = np.column_stack(
        [
            np.asarray(samples["contact_wrench_left"])[:, 2],
            np.asarray(samples["contact_wrench_right"])[:, 2],
        ]
    )
    loaded = fz > p.load_fraction * biped.mass * biped.gravity
    height = (
        corners[..., 2]
        if scene is None
        else corners[..., 2] - ground_height(scene, corners[..., :2])
    )
    in_contact = (np.abs(height) <= p.contact_height) & loaded[:, :, None]
    return StoredContacts(corners, in_contact, loaded, in_contact.all(axis=2), fz)


# -------------------------------------------------------------------------------------------------
# report
# -------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Criterion:
    """One measured quantity of a replay: its worst value, the limit and when it occurred.

    Attributes
    ----------
    name: Identifier (``sole_slip``, ...).
    worst: Worst value over the run (in ``unit``); NaN when never evaluated.
    limit: Pass limit (worst <= limit), None for informational measures.
    time: Time of the worst value [s] (NaN if none).
    unit: Unit of ``worst`` and ``limit``.
    description: What it measures.
    detail: What was found, when there is more to say than the worst value (``scene_contact``:
        the geoms that touched); empty otherwise.
    """

    name: str
    worst: float
    limit: float | None
    time: float
    unit: str
    description: str
    detail: str = ""

    @property
    def passed(self) -> bool:
        """Within the limit (informational measures and never-evaluated ones always pass)."""
        if self.limit is None or math.isnan(self.worst):
            return True
        return self.worst <= self.limit

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python form (``detail`` only when there is one)."""
        out = {
            "name": self.name,
            "worst": self.worst,
            "limit": self.limit,
            "time": self.time,
            "unit": self.unit,
            "passed": self.passed,
            "description": self.description,
        }
        if self.detail:
            out["detail"] = self.detail
        return out


@dataclass
class ReplayTrace:
    """Time series recorded during a replay (at every timestep, forces at the step's start).

    Attributes
    ----------
    t: (K,) times [s].
    qpos: (K, nq) MuJoCo positions.
    base_position: (K, 3) simulated base origin [m].
    base_tilt: (K,) angle of the base z axis from the vertical [rad].
    corners: (K, 2, 4, 3) simulated sole corners (left, right) [m].
    foot_force: (K, 2, 3) floor force on each foot, world frame [N].
    foot_moment: (K, 2, 3) its moment about the world origin [N m].
    foot_cop: (K, 2, 2) CoP of each foot (NaN when unloaded) [m], of the wrench averaged over
        ``force_window``.
    cop: (K, 2) CoP of the total ground reaction, likewise (NaN when unloaded) [m].
    joint_error: (K, n) q_ref - q [rad].
    torque: (K, n) applied (clamped) joint torques [N m].
    saturated: (K, n) the PD + feed-forward command exceeded the effort limit.
    scene_contacts: Every contact of a leg collision geom with a scene geom, as ``(time [s],
        leg geom, scene geom, penetration [m])``; None when the model has no scene (nothing
        was checked).
    """

    t: np.ndarray
    qpos: np.ndarray
    base_position: np.ndarray
    base_tilt: np.ndarray
    corners: np.ndarray
    foot_force: np.ndarray
    foot_moment: np.ndarray
    foot_cop: np.ndarray
    cop: np.ndarray
    joint_error: np.ndarray
    torque: np.ndarray
    saturated: np.ndarray
    scene_contacts: list[tuple[float, str, str, float]] | None = None


# -------------------------------------------------------------------------------------------------
# measures
# -------------------------------------------------------------------------------------------------
def cubic_hermite(ts: np.ndarray, y: np.ndarray, dy: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Cubic Hermite interpolation of samples ``y`` with slopes ``dy`` at times ``t``."""
    i = np.clip(np.searchsorted(ts, t, side="right") - 1, 0, len(ts) - 2)
    h = (ts[i + 1] - ts[i])[:, None]
    s = ((t - ts[i]) / (ts[i + 1] - ts[i]))[:, None]
    h00 = 2 * s**3 - 3 * s**2 + 1
    h10 = s**3 - 2 * s**2 + s
    h01 = -2 * s**3 + 3 * s**2
    h11 = s**3 - s**2
    return h00 * y[i] + h10 * h * dy[i] + h01 * y[i + 1] + h11 * h * dy[i + 1]


def linear_interpolant(ts: np.ndarray, y: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Columns of ``y`` (sampled at ``ts``) linearly interpolated at ``t``."""
    return np.column_stack([np.interp(t, ts, y[:, j]) for j in range(y.shape[1])])


def window_mean(x: np.ndarray, window: float, dt: float) -> np.ndarray:
    """Centred moving average along the first axis over ``window`` [s] (ends: shorter)."""
    n = max(1, int(round(window / dt)) // 2 * 2 + 1)
    if n == 1 or len(x) < 2:
        return x.copy()
    c = np.cumsum(np.concatenate([np.zeros((1, *x.shape[1:])), x]), axis=0)
    k = np.arange(len(x))
    lo, hi = np.clip(k - n // 2, 0, len(x)), np.clip(k + n // 2 + 1, 0, len(x))
    shape = (-1,) + (1,) * (x.ndim - 1)
    return (c[hi] - c[lo]) / (hi - lo).reshape(shape)


def cop_of_wrench(
    force: np.ndarray, moment: np.ndarray, min_fz: float, height: np.ndarray | None = None
) -> np.ndarray:
    """CoP (x, y) of ground wrenches (moments about the world origin) on the plane
    z = ``height`` (broadcast over the wrenches; None: the floor z = 0), the point about which
    the moment has no horizontal part; NaN where ``fz < min_fz``.
    """
    fz = force[..., 2]
    with np.errstate(invalid="ignore", divide="ignore"):
        if height is None:
            cop = np.stack([-moment[..., 1] / fz, moment[..., 0] / fz], axis=-1)
        else:
            mx = moment[..., 0] + height * force[..., 1]
            my = moment[..., 1] - height * force[..., 0]
            cop = np.stack([-my / fz, mx / fz], axis=-1)
    cop[fz <= min_fz] = np.nan
    return cop


def scene_contact(contacts: list[tuple[float, str, str, float]], dt: float) -> Criterion:
    """The ``scene_contact`` criterion of a trace's leg-scene contacts (module docstring): the
    time in contact (distinct timesteps x ``dt``), the first contact's time, and a detail naming
    each touching pair (first three, in the order they first touched) with the deepest
    penetration.
    """
    desc = "time a leg geom touches a scene geom"
    if not contacts:
        return Criterion("scene_contact", 0.0, 0.0, math.nan, "s", desc)
    first: dict[tuple[str, str], float] = {}
    for tc, leg, obj, _ in contacts:
        first.setdefault((leg, obj), tc)
    pairs = [f"{leg} on {obj} from t = {tc:.3f} s" for (leg, obj), tc in first.items()]
    more = f" and {len(pairs) - 3} more pair(s)" if len(pairs) > 3 else ""
    deepest = max(c[3] for c in contacts)
    return Criterion(
        "scene_contact",
        len({c[0] for c in contacts}) * dt,
        0.0,
        min(first.values()),
        "s",
        desc,
        f"{', '.join(pairs[:3])}{more}; deepest {deepest * 1e3:.1f} mm",
    )


def _worst(values: np.ndarray, t: np.ndarray) -> tuple[float, float]:
    ok = np.isfinite(values)
    if not ok.any():
        return math.nan, math.nan
    i = int(np.nanargmax(np.where(ok, values, -np.inf)))
    return float(values[i]), float(t[i])


def _lift_and_slip(tr: ReplayTrace, contacts: StoredContacts, idx: np.ndarray, scene):
    """Per instant the highest corner of a flat-loaded sole over the ground under it, and how
    far its corners drifted since it became flat-loaded (NaN where no sole is) [m].
    """
    t = tr.t
    lift = np.full(len(t), np.nan)
    slip = np.full(len(t), np.nan)
    heights = (
        tr.corners[..., 2]
        if scene is None
        else tr.corners[..., 2] - ground_height(scene, tr.corners[..., :2])
    )
    for j in range(2):
        flat = contacts.flat[idx, j]
        ref = None
        for k in range(len(t)):
            if not flat[k]:
                ref = None
                continue
            xy = tr.corners[k, j, :, :2]
            if ref is None:
                ref = xy.copy()
            lift[k] = np.nanmax([lift[k], heights[k, j].max()])
            sl = float(np.linalg.norm(xy - ref, axis=1).max())
            slip[k] = np.nanmax([slip[k], sl])
    return lift, slip


def evaluate_criteria(
    biped: Biped,
    s: dict[str, np.ndarray],
    ts: np.ndarray,
    contacts: StoredContacts,
    tr: ReplayTrace,
    p: SimulationParameters,
    fell: bool,
    scene: Scene | None = None,
) -> tuple[Criterion, ...]:
    """The pass criteria of a replay, evaluated on its samples (see the module docstring;
    sole heights over the ground of ``scene``, ``scene_contact`` when the trace recorded the
    scene's contacts).
    """
    t = tr.t
    weight = biped.mass * biped.gravity
    # nearest stored sample (the grid need not be uniform)
    idx = np.clip(np.searchsorted(ts, t), 0, len(ts) - 1)
    prev = np.clip(idx - 1, 0, len(ts) - 1)
    idx = np.where(np.abs(ts[prev] - t) < np.abs(ts[idx] - t), prev, idx)
    crit: list[Criterion] = []
    # falls
    base_z = np.interp(t, ts, s["base_position"][:, 2])
    drop = (base_z - tr.base_position[:, 2]) / base_z
    w, wt = _worst(tr.base_tilt, t)
    crit.append(Criterion("base_tilt", w, MAX_TILT, wt, "rad", "base z axis from vertical"))
    w, wt = _worst(drop, t)
    crit.append(
        Criterion("base_height_drop", w, MAX_HEIGHT_DROP, wt, "1", "stored - sim base height, rel.")
    )
    # flat-loaded soles: lift and slip
    lift, slip = _lift_and_slip(tr, contacts, idx, scene)
    w, wt = _worst(lift, t)
    crit.append(
        Criterion("sole_lift", w, MAX_SOLE_LIFT, wt, "m", "max corner height, flat-loaded sole")
    )
    w, wt = _worst(slip, t)
    crit.append(Criterion("sole_slip", w, MAX_SOLE_SLIP, wt, "m", "corner drift since flat-loaded"))
    # CoP in the stored support polygon
    switches = np.concatenate([[0.0], ts[contacts.switch_indices()]])
    near_switch = (
        np.min(np.abs(t[:, None] - switches[None, :]), axis=1) <= p.switch_window
        if len(switches)
        else np.zeros(len(t), bool)
    )
    fz_avg = window_mean(tr.foot_force[:, :, 2], p.force_window, p.timestep)
    fz = fz_avg.sum(axis=1)
    check = (fz > p.cop_min_force_fraction * weight) & ~near_switch & np.isfinite(tr.cop[:, 0])
    outside = np.full(len(t), np.nan)
    hulls: dict[int, Any] = {}
    for k in np.flatnonzero(check):
        i = int(idx[k])
        if i not in hulls:
            hulls[i] = contacts.support_polygon(i)
        h = hulls[i]
        if h is not None:
            outside[k] = -h.margin(tr.cop[k])
    w, wt = _worst(outside, t)
    crit.append(
        Criterion(
            "cop_outside_support", w, COP_SLACK, wt, "m", "measured CoP outside stored polygon"
        )
    )
    # final base position
    if fell:
        err, te = math.inf, float(t[-1])
    else:
        err = float(np.linalg.norm(tr.base_position[-1] - s["base_position"][-1]))
        te = float(t[-1])
    crit.append(
        Criterion("final_base_error", err, MAX_FINAL_BASE_ERROR, te, "m", "|base sim - stored|")
    )
    if tr.scene_contacts is not None:
        crit.append(scene_contact(tr.scene_contacts, p.timestep))
    # informational
    zmp = linear_interpolant(ts, s["zmp"], t)
    dz = np.linalg.norm(tr.cop - zmp, axis=1)
    dz[~check] = np.nan
    w, wt = _worst(dz, t)
    crit.append(Criterion("cop_vs_zmp", w, None, wt, "m", "|measured CoP - stored ZMP|"))
    fz_ref = np.column_stack(
        [linear_interpolant(ts, s[f"contact_wrench_{f.value}"][:, 2:3], t)[:, 0] for f in FEET]
    )
    fz_err = np.abs(fz_avg - fz_ref).max(axis=1) / weight
    fz_err[near_switch] = np.nan
    w, wt = _worst(fz_err, t)
    crit.append(Criterion("foot_fz_error", w, None, wt, "1", "max |fz sim - stored| / weight"))
    q_sim = tr.qpos[:, [4, 5, 6, 3]]  # MuJoCo w x y z -> x y z w
    dots = np.abs(np.sum(q_sim * s["base_quaternion"][idx], axis=1))
    dots /= np.linalg.norm(q_sim, axis=1) * np.linalg.norm(s["base_quaternion"][idx], axis=1)
    w, wt = _worst(2.0 * np.arccos(np.clip(dots, -1.0, 1.0)), t)
    crit.append(Criterion("base_rotation_error", w, None, wt, "rad", "sim vs stored base"))
    w, wt = _worst(np.abs(tr.joint_error).max(axis=1), t)
    crit.append(Criterion("joint_error", w, None, wt, "rad", "max |q_ref - q|"))
    sat = tr.saturated.any(axis=1)
    crit.append(
        Criterion(
            "torque_saturated",
            float(sat.mean()),
            None,
            float(t[np.argmax(sat)]) if sat.any() else math.nan,
            "1",
            "fraction of time any torque is clamped",
        )
    )
    w, wt = _worst((np.abs(tr.torque) / biped.limits.effort).max(axis=1), t)
    crit.append(Criterion("torque_peak", w, None, wt, "1", "max |tau| / effort limit"))
    return tuple(crit)
