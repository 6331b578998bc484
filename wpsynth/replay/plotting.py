"""Report-style figures of a walking primitive (matplotlib, no display needed).

Every function takes a :class:`~..motion.primitive.Primitive`, its :class:`~..model.robot.Biped`
and the samples of :meth:`Primitive.sample` (or of the HDF5 ``samples`` group) and returns a new
:class:`matplotlib.figure.Figure`; nothing is shown and nothing is registered with pyplot, so a
figure is freed when its last reference goes away (:func:`save_primitive_figures` writes PNGs).

* :func:`plot_zmp` -- top view of the sole outlines at the phase boundaries, the support polygon
  of each phase, the ZMP path (coloured by phase) and the floor projection of the CoM (FCoM,
  dashed), as in report Figs. 5.9 and 5.10; plus x(t) and y(t) of ZMP and FCoM against the
  x / y extent of each phase's support polygon, as in report Fig. 6.1.
* :func:`plot_joints` -- joint angles, velocities and torques against time per leg, with the
  limits and the phase boundaries, as in report Fig. 5.11.
* :func:`plot_stick` -- stick figure of the motion in a sagittal (x-z) and a 3-D view, as in
  report Figs. 5.6-5.8.

The primitive lives in the frame of its stance sole: world origin at the stance sole frame, x
forward, y left, z up, floor z = 0. Lengths are in m, times in s, angles in rad.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib as mpl
import numpy as np
import pinocchio as pin
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the "3d" projection)

from ..deprecation import module_getattr
from ..model.robot import Biped, Side
from ..model.support import ConvexPolygon, convex_hull
from ..motion.primitive import Primitive
from .floor import draw_obstacles

__all__ = [
    "PHASE_COLORS",
    "SIDE_COLORS",
    "phase_sample_bounds",
    "plot_joints",
    "plot_stick",
    "plot_walk_joints",
    "plot_walk_path",
    "plot_zmp",
    "save_walk_figures",
    "save_primitive_figures",
    "support_polygons",
]

PHASE_COLORS: tuple[str, ...] = (
    "tab:orange",
    "tab:green",
    "tab:purple",
    "tab:brown",
    "tab:pink",
    "tab:olive",
    "tab:cyan",
)
"""Colours of the phases, in phase order (cycled)."""

SIDE_COLORS: dict[Side, str] = {Side.LEFT: "tab:blue", Side.RIGHT: "tab:red"}
"""Colour of each leg / sole."""

_SIDE_CMAPS: dict[Side, str] = {Side.LEFT: "Blues", Side.RIGHT: "Reds"}
_LIMIT_RANGE_FACTOR = 1.5
DPI = 120


# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------
def _phase_color(p: int) -> str:
    return PHASE_COLORS[p % len(PHASE_COLORS)]


def configuration_of(samples: dict[str, np.ndarray], i: int) -> np.ndarray:
    """Pinocchio configuration ``[base position, quaternion (x y z w), joints]`` of sample i."""
    return np.concatenate(
        [
            np.asarray(samples["base_position"][i], float),
            np.asarray(samples["base_quaternion"][i], float),
            np.asarray(samples["joint_position"][i], float),
        ]
    )


def phase_sample_bounds(t: np.ndarray, phase_times: np.ndarray) -> list[tuple[int, int]]:
    """Per phase, the inclusive sample index range ``(first, last)`` that draws it.

    Phase p starts at the first sample at or after its start time and ends at the first sample
    of phase p + 1 (the last sample for the last phase), so consecutive ranges share one sample
    and the drawn segments join up; concatenating them with that shared sample dropped gives
    back every sample exactly once.
    """
    t = np.asarray(t, float)
    n = len(t)
    starts = [int(np.searchsorted(t, tp - 1e-9)) for tp in phase_times[:-1]]
    starts = [min(s, n - 1) for s in starts] + [n - 1]
    return [(starts[p], max(starts[p], starts[p + 1])) for p in range(len(phase_times) - 1)]


def _short_joint_name(name: str, side: Side) -> str:
    for token in (f"{side.value}_", f"_{side.value}"):
        if token in name:
            return name.replace(token, "", 1)
    return name


def _sole_outline(biped: Biped, data: pin.Data, side: Side) -> np.ndarray:
    """Return the closed sole outline (5 x 3, world) after ``framesForwardKinematics``."""
    oMs = data.oMf[biped.sole_frame_ids[side]]
    v = biped.foot.vertices(side)
    pts = np.array([oMs.act(np.array([x, y, 0.0])) for x, y in v])
    return np.vstack([pts, pts[:1]])


def support_polygons(prim: Primitive, biped: Biped) -> list[ConvexPolygon]:
    """Support polygon (world xy [m]) of each phase of ``prim``.

    Convex hull of the stance sole's four corners (the stance sole is the world frame, flat) and
    the other foot's corners on the floor in that phase (:attr:`PhaseContact.other_points`: its
    toe or heel edge, all four corners when flat, none in the air).
    """
    stance_pts = biped.foot.vertices(prim.stance)
    polys = []
    for c in prim.contacts:
        pts = stance_pts
        other = np.asarray(c.other_points, float).reshape(-1, 3)
        if len(other):
            pts = np.vstack([stance_pts, other[:, :2]])
        polys.append(convex_hull(pts))
    return polys


def _mark_phases(ax: Axes, prim: Primitive, names: bool = False) -> None:
    """Vertical lines at the interior phase boundaries, optionally the phase names on top."""
    T = prim.phase_times
    for tb in T[1:-1]:
        ax.axvline(tb, color="0.4", lw=0.8, ls=":", zorder=0)
    if names:
        trans = mpl.transforms.blended_transform_factory(ax.transData, ax.transAxes)
        for p, name in enumerate(prim.phase_names):
            ax.text(
                0.5 * (T[p] + T[p + 1]),
                1.01,
                name,
                transform=trans,
                ha="center",
                va="bottom",
                fontsize=8,
                color=_phase_color(p),
            )
    ax.set_xlim(T[0], T[-1])


def _limit_visible(limit: float, data_abs_max: float) -> bool:
    """Tell whether |limit| <= 1.5 x the largest |value| plotted on the axes."""
    return abs(limit) <= _LIMIT_RANGE_FACTOR * max(data_abs_max, 1e-12)


# ---------------------------------------------------------------------------------------------
# ZMP / support polygon (report Figs. 5.9, 5.10, 6.1)
# ---------------------------------------------------------------------------------------------
def plot_zmp(prim: Primitive, biped: Biped, samples: dict[str, np.ndarray]) -> Figure:
    """Top view of soles, support polygons, ZMP and FCoM, plus x(t) and y(t) panels.

    Axes (in ``fig.axes`` order): the top view, x(t), y(t). In the top view, the ZMP segment of
    phase p is a :class:`~matplotlib.lines.Line2D` with gid ``"zmp:<phase name>"`` over the
    samples :func:`phase_sample_bounds` gives, the FCoM path has gid ``"fcom"`` and the sole
    outlines ``"sole:<side>:<boundary index>"``.
    """
    model = biped.model
    data = model.createData()
    t = np.asarray(samples["t"], float)
    zmp = np.asarray(samples["zmp"], float)
    com = np.asarray(samples["com"], float)
    T = prim.phase_times
    bounds = phase_sample_bounds(t, T)
    polys = support_polygons(prim, biped)

    fig = Figure(figsize=(11.0, 6.0), layout="constrained")
    gs = fig.add_gridspec(2, 2, width_ratios=(1.35, 1.0))
    ax = fig.add_subplot(gs[:, 0])
    ax_x = fig.add_subplot(gs[0, 1])
    ax_y = fig.add_subplot(gs[1, 1], sharex=ax_x)

    handles: list = []
    # support polygons
    for p, (name, poly) in enumerate(zip(prim.phase_names, polys, strict=True)):
        v = np.vstack([poly.vertices, poly.vertices[:1]])
        col = _phase_color(p)
        ax.fill(v[:, 0], v[:, 1], color=col, alpha=0.15, lw=0, zorder=1)
        ax.plot(v[:, 0], v[:, 1], color=col, lw=1.0, alpha=0.8, zorder=2)
        handles.append(Patch(facecolor=col, edgecolor=col, alpha=0.35, label=f"support: {name}"))

    # sole outlines at the phase boundaries, light to dark
    i_bound = [int(np.argmin(np.abs(t - tb))) for tb in T]
    alphas = np.linspace(0.35, 1.0, len(i_bound))
    for b, (i, a) in enumerate(zip(i_bound, alphas, strict=True)):
        pin.framesForwardKinematics(model, data, configuration_of(samples, i))
        for side in Side:
            o = _sole_outline(biped, data, side)
            ax.plot(
                o[:, 0],
                o[:, 1],
                color=SIDE_COLORS[side],
                lw=1.2,
                alpha=a,
                zorder=3,
                gid=f"sole:{side.value}:{b}",
            )
    times = ", ".join(f"{tb:g}" for tb in T)
    for side in Side:
        role = "stance" if side is prim.stance else "other"
        handles.append(
            Line2D([], [], color=SIDE_COLORS[side], lw=1.2, label=f"{side.value} sole ({role})")
        )

    # ZMP coloured by phase, FCoM dashed
    for p, ((i0, i1), name) in enumerate(zip(bounds, prim.phase_names, strict=True)):
        ax.plot(
            zmp[i0 : i1 + 1, 0],
            zmp[i0 : i1 + 1, 1],
            color=_phase_color(p),
            lw=2.0,
            zorder=5,
            gid=f"zmp:{name}",
        )
    ax.plot(com[:, 0], com[:, 1], color="k", ls="--", lw=1.2, zorder=6, gid="fcom")
    ax.plot(zmp[0, 0], zmp[0, 1], "o", color="k", ms=4, zorder=7)
    ax.plot(zmp[-1, 0], zmp[-1, 1], "s", color="k", ms=4, zorder=7)
    handles += [
        Line2D([], [], color="0.3", lw=2.0, label="ZMP (colour = phase)"),
        Line2D([], [], color="k", ls="--", lw=1.2, label="FCoM"),
        Line2D([], [], color="k", marker="o", ls="", ms=4, label="start (o) / end (s)"),
    ]
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m] (forward)")
    ax.set_ylabel("y [m] (left)")
    ax.set_title(f"top view; sole outlines at t = {times} s (light to dark)", fontsize=10)
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.legend(handles=handles, fontsize=8, loc="best", framealpha=0.85)

    # x(t), y(t) against the polygon extent per phase
    for k, (axk, lab) in enumerate(((ax_x, "x"), (ax_y, "y"))):
        for p, poly in enumerate(polys):
            lo, hi = poly.vertices[:, k].min(), poly.vertices[:, k].max()
            axk.fill_between([T[p], T[p + 1]], lo, hi, color=_phase_color(p), alpha=0.2, lw=0)
        axk.plot(t, zmp[:, k], color="k", lw=1.5, label=f"ZMP {lab}")
        axk.plot(t, com[:, k], color="k", ls="--", lw=1.2, label=f"FCoM {lab}")
        _mark_phases(axk, prim, names=(k == 0))
        axk.set_ylabel(f"{lab} [m]")
        axk.grid(True, lw=0.4, alpha=0.5)
        axk.legend(fontsize=8, loc="best", framealpha=0.85)
    ax_x.set_title("ZMP / FCoM vs support-polygon extent (bands)", fontsize=10, pad=14)
    ax_x.tick_params(labelbottom=False)
    ax_y.set_xlabel("t [s]")
    fig.suptitle(f"{prim.name}: ZMP and support polygons")
    return fig


# ---------------------------------------------------------------------------------------------
# joints (report Fig. 5.11)
# ---------------------------------------------------------------------------------------------
def plot_joints(prim: Primitive, biped: Biped, samples: dict[str, np.ndarray]) -> Figure:
    """Joint angles, velocities and torques vs time: one column per leg, rows q, dq/dt, tau.

    Axes are ``fig.axes[row * n_cols + col]`` with rows (angle, velocity, torque) and columns
    (left leg, right leg[, joints on no leg chain, if any]). Position limits are dashed lines in
    the joint's colour; velocity and torque limits are drawn only where they lie within 1.5 x
    the largest magnitude plotted on that axes (so that they do not squash the curves). Dotted
    vertical lines mark the phase boundaries.
    """
    t = np.asarray(samples["t"], float)
    series = (
        (
            np.asarray(samples["joint_position"], float),
            "angle [rad]",
            biped.limits.lower,
            biped.limits.upper,
            False,
        ),
        (
            np.asarray(samples["joint_velocity"], float),
            "velocity [rad/s]",
            -biped.limits.velocity,
            biped.limits.velocity,
            True,
        ),
        (
            np.asarray(samples["joint_torque"], float),
            "torque [N m]",
            -biped.limits.effort,
            biped.limits.effort,
            True,
        ),
    )
    cols = biped.leg_joint_columns
    groups: list[tuple[str, list[int], Side | None]] = [
        (f"{s.value} leg", cols[s], s) for s in Side
    ]
    on_legs = {j for s in Side for j in cols[s]}
    rest = [j for j in range(biped.n_joints) if j not in on_legs]
    if rest:
        groups.append(("other joints", rest, None))

    n_cols = len(groups)
    fig = Figure(figsize=(5.2 * n_cols, 8.5), layout="constrained")
    axes = fig.subplots(3, n_cols, sharex=True, squeeze=False)
    for r, (Y, ylabel, lo, hi, conditional) in enumerate(series):
        for c, (title, idx, side) in enumerate(groups):
            ax = axes[r, c]
            amax = float(np.max(np.abs(Y[:, idx]))) if idx else 0.0
            for k, j in enumerate(idx):
                col = f"C{k % 10}"
                name = biped.joint_names[j]
                label = _short_joint_name(name, side) if side is not None else name
                ax.plot(t, Y[:, j], color=col, lw=1.4, label=label)
                for lim in (lo[j], hi[j]):
                    if not conditional or _limit_visible(lim, amax):
                        ax.axhline(lim, color=col, ls="--", lw=0.8, alpha=0.7)
            _mark_phases(ax, prim, names=(r == 0))
            ax.grid(True, lw=0.4, alpha=0.5)
            if c == 0:
                ax.set_ylabel(ylabel)
            if r == 0:
                ax.set_title(title, pad=14)
                ax.legend(fontsize=7, ncol=2, loc="best", framealpha=0.85)
            if r == 2:
                ax.set_xlabel("t [s]")
    fig.suptitle(
        f"{prim.name}: joint trajectories (dashed: limits; velocity/torque limits shown when "
        f"within {_LIMIT_RANGE_FACTOR:g}x the plotted range)",
        fontsize=11,
    )
    return fig


# ---------------------------------------------------------------------------------------------
# stick figure (report Figs. 5.6-5.8)
# ---------------------------------------------------------------------------------------------
def _stick_frames(n_samples: int, n_frames: int) -> np.ndarray:
    return np.unique(np.round(np.linspace(0, n_samples - 1, max(1, n_frames))).astype(int))


def plot_stick(
    prim: Primitive, biped: Biped, samples: dict[str, np.ndarray], n_frames: int = 8
) -> Figure:
    """Stick figure at ``n_frames`` instants evenly over the primitive, light (early) to dark.

    Axes: the sagittal view (x-z) and a 3-D view. Each leg is the polyline through the joint
    origins (``data.oMi`` after ``forwardKinematics``) from the floating base down to the sole's
    parent joint and on to the sole origin, gid ``"<side>_leg:<frame>"``; the sole outline has
    gid ``"<side>_sole:<frame>"``. The instants are the sample indices
    ``round(linspace(0, N - 1, n_frames))`` (duplicates dropped).
    """
    model = biped.model
    data = model.createData()
    t = np.asarray(samples["t"], float)
    chains = biped.leg_chains
    frames = _stick_frames(len(t), n_frames)
    shades = np.linspace(0.35, 1.0, len(frames)) if len(frames) > 1 else np.array([1.0])

    # kinematics first: the figure's proportions follow the extent of the motion
    legs: list[dict[Side, tuple[np.ndarray, np.ndarray]]] = []
    for i in frames:
        pin.forwardKinematics(model, data, configuration_of(samples, int(i)))
        pin.updateFramePlacements(model, data)
        per_side = {}
        for side in Side:
            leg = np.array([data.oMi[j].translation for j in chains[side]])
            sole = data.oMf[biped.sole_frame_ids[side]].translation
            per_side[side] = (np.vstack([leg, sole]), _sole_outline(biped, data, side))
        legs.append(per_side)
    pts = np.vstack([a for per_side in legs for pair in per_side.values() for a in pair])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.05 * float(np.max(hi - lo))
    z_lo = min(0.0, lo[2])
    w_sag = float(
        np.clip(5.0 * (hi[0] - lo[0] + 2 * pad) / (hi[2] - z_lo + 2 * pad) + 1.2, 3.5, 8.0)
    )

    fig = Figure(figsize=(w_sag + 5.5, 6.0), layout="constrained")
    gs = fig.add_gridspec(1, 2, width_ratios=(w_sag, 5.5))
    ax = fig.add_subplot(gs[0, 0])
    ax3 = fig.add_subplot(gs[0, 1], projection="3d")
    for k, (per_side, s) in enumerate(zip(legs, shades, strict=True)):
        for side, (leg, outline) in per_side.items():
            col = mpl.colormaps[_SIDE_CMAPS[side]](s)
            leg_gid, sole_gid = f"{side.value}_leg:{k}", f"{side.value}_sole:{k}"
            ax.plot(leg[:, 0], leg[:, 2], "-o", color=col, lw=1.6, ms=2.5, gid=leg_gid)
            ax.plot(outline[:, 0], outline[:, 2], color=col, lw=1.0, gid=sole_gid)
            ax3.plot(*leg.T, "-o", color=col, lw=1.4, ms=2.0, gid=leg_gid)
            ax3.plot(*outline.T, color=col, lw=0.9, gid=sole_gid)

    ax.axhline(0.0, color="0.3", lw=1.0)
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(z_lo - pad, hi[2] + pad)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m] (forward)")
    ax.set_ylabel("z [m] (up)")
    ax.set_title("sagittal view", fontsize=10)
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.legend(
        handles=[
            Line2D(
                [],
                [],
                color=SIDE_COLORS[s],
                lw=1.6,
                marker="o",
                ms=2.5,
                label=f"{s.value} leg" + (" (stance)" if s is prim.stance else ""),
            )
            for s in Side
        ],
        fontsize=8,
        loc="upper left",
    )

    floor = np.array(
        [
            [lo[0] - pad, lo[1] - pad],
            [hi[0] + pad, lo[1] - pad],
            [hi[0] + pad, hi[1] + pad],
            [lo[0] - pad, hi[1] + pad],
            [lo[0] - pad, lo[1] - pad],
        ]
    )
    ax3.plot(floor[:, 0], floor[:, 1], np.zeros(len(floor)), color="0.6", lw=0.8)
    ax3.set_xlim(lo[0] - pad, hi[0] + pad)
    ax3.set_ylim(lo[1] - pad, hi[1] + pad)
    ax3.set_zlim(z_lo, hi[2] + pad)
    ax3.set_box_aspect(
        (hi[0] - lo[0] + 2 * pad, hi[1] - lo[1] + 2 * pad, hi[2] + pad - z_lo), zoom=0.9
    )
    ax3.view_init(elev=18.0, azim=-60.0)
    for axis in (ax3.xaxis, ax3.yaxis, ax3.zaxis):
        axis.set_major_locator(mpl.ticker.MaxNLocator(4))
    ax3.tick_params(labelsize=8)
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    ax3.set_title("3-D view", fontsize=10)
    ts = ", ".join(f"{t[i]:.2f}" for i in frames)
    fig.suptitle(f"{prim.name}: stick figure at t = {ts} s (light to dark)", fontsize=11)
    return fig


# ---------------------------------------------------------------------------------------------
# all figures
# ---------------------------------------------------------------------------------------------
def save_primitive_figures(
    prim: Primitive,
    biped: Biped,
    samples: dict[str, np.ndarray],
    out_dir: str | Path,
    stem: str,
) -> list[Path]:
    """Write ``{stem}_zmp.png``, ``{stem}_joints.png`` and ``{stem}_stick.png`` (120 dpi).

    ``out_dir`` is created if needed. Returns the written paths in that order.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for suffix, fn in (("zmp", plot_zmp), ("joints", plot_joints), ("stick", plot_stick)):
        fig = fn(prim, biped, samples)
        path = out / f"{stem}_{suffix}.png"
        fig.savefig(path, dpi=DPI)
        fig.clear()
        paths.append(path)
    return paths


# ---------------------------------------------------------------------------------------------
# walks
# ---------------------------------------------------------------------------------------------
def plot_walk_path(
    biped: Biped,
    samples: dict[str, np.ndarray],
    footsteps: dict[str, np.ndarray],
    sequence: dict[str, np.ndarray] | None = None,
    obstacles=None,
) -> Figure:
    """Top view of a walk: every footprint at its yaw, the support polygons, the ZMP path and
    the FCoM path (world frame, equal axis scales), the obstacles it was planned around
    (:func:`.floor.draw_obstacles`); below, x(t) and y(t) of ZMP and FCoM with the primitive
    joins marked.

    ``samples``, ``footsteps`` and ``sequence`` are the datasets of ``/walks/<name>`` (see
    :func:`wpsynth.walk.walk.read_walk`).
    """
    fig = Figure(figsize=(12, 8), layout="constrained")
    gs = fig.add_gridspec(3, 1, height_ratios=[1.3, 1, 1])
    ax = fig.add_subplot(gs[0])
    for i, (side, p, yaw) in enumerate(
        zip(footsteps["side"], footsteps["position"], footsteps["yaw"], strict=True)
    ):
        s = Side(str(side))
        c, sn = np.cos(yaw), np.sin(yaw)
        v = biped.foot.vertices(s) @ np.array([[c, sn], [-sn, c]]) + p[:2]
        ax.fill(v[:, 0], v[:, 1], color=SIDE_COLORS[s], alpha=0.18, lw=0)
        ax.plot(*np.vstack([v, v[:1]]).T, color=SIDE_COLORS[s], lw=0.8, gid=f"footstep:{i}")
        ax.annotate(str(i), p[:2], fontsize=6, ha="center", va="center", color=SIDE_COLORS[s])
    n_support = _draw_support_polygons(ax, biped, samples)
    if obstacles is not None:
        draw_obstacles(ax, obstacles)
    zmp, com = samples["zmp"], samples["com"]
    ax.plot(zmp[:, 0], zmp[:, 1], color="k", lw=1.0, label="ZMP", gid="zmp")
    ax.plot(com[:, 0], com[:, 1], color="tab:green", lw=1.0, ls="--", label="FCoM", gid="fcom")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(
        handles=[
            Patch(color=SIDE_COLORS[Side.LEFT], alpha=0.4, label="left footprints"),
            Patch(color=SIDE_COLORS[Side.RIGHT], alpha=0.4, label="right footprints"),
            Line2D([], [], color="k", label="ZMP"),
            Line2D([], [], color="tab:green", ls="--", label="FCoM"),
            Patch(
                facecolor=_DOUBLE_SUPPORT,
                edgecolor=_DOUBLE_SUPPORT,
                alpha=0.5,
                label=f"support polygons ({n_support}; dotted: one foot)",
            ),
        ],
        loc="upper left",
        fontsize=8,
        ncols=5,
    )
    ax.set_title(f"{biped.name}: footprints, ZMP and FCoM over the walk")
    t = samples["t"]
    joins = [] if sequence is None else list(np.asarray(sequence["t_start"])[1:])
    for k, (lab, axis) in enumerate((("x", 0), ("y", 1))):
        a = fig.add_subplot(gs[k + 1])
        a.plot(t, zmp[:, axis], color="k", lw=0.9, label=f"ZMP {lab}")
        a.plot(t, com[:, axis], color="tab:green", lw=0.9, ls="--", label=f"FCoM {lab}")
        for tj in joins:
            a.axvline(tj, color="0.8", lw=0.5, zorder=0)
        a.set_ylabel(f"{lab} [m]")
        a.legend(loc="upper left", fontsize=8)
        if k == 1:
            a.set_xlabel("t [s] (grey: joins between primitives)")
    return fig


_DOUBLE_SUPPORT = "tab:purple"


def _draw_support_polygons(ax: Axes, biped: Biped, samples: dict[str, np.ndarray]) -> int:
    """Draw every distinct support polygon of a walk (world xy) and return how many.

    The polygon of an instant is the convex hull of the sole corners in contact then (stored
    kinematics and forces, :func:`..replay.criteria.infer_contacts`); it is drawn once per run
    of samples with the same contact set, at the run's middle sample: shaded when both feet
    carry it (gid ``"support:<k>:double"``), a dotted outline in the foot's colour when one foot
    does (``"support:<k>:<side>"``).
    """
    from .criteria import FEET, infer_contacts

    c = infer_contacts(biped, samples)
    n = len(c.in_contact)
    edges = np.concatenate([[0], c.switch_indices(), [n]])
    drawn: list[np.ndarray] = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        i = int((a + b - 1) // 2)
        hull = c.support_polygon(i)
        if hull is None or hull.n_vertices < 3:
            continue
        v = np.asarray(hull.vertices, float)
        if any(len(d) == len(v) and np.abs(d - v).max() < 1e-4 for d in drawn):
            continue
        drawn.append(v)
        feet = [f for j, f in enumerate(FEET) if c.in_contact[i, j].any()]
        closed = np.vstack([v, v[:1]])
        k = len(drawn) - 1
        if len(feet) == 2:
            ax.fill(v[:, 0], v[:, 1], color=_DOUBLE_SUPPORT, alpha=0.06, lw=0, zorder=1)
            ax.plot(*closed.T, color=_DOUBLE_SUPPORT, lw=0.6, alpha=0.6, gid=f"support:{k}:double")
        else:
            col = SIDE_COLORS[feet[0]]
            ax.plot(*closed.T, color=col, lw=0.9, ls=":", gid=f"support:{k}:{feet[0].value}")
    return len(drawn)


def plot_walk_joints(
    biped: Biped, samples: dict[str, np.ndarray], sequence: dict[str, np.ndarray] | None = None
) -> Figure:
    """Joint angles and torques of a walk against time, per leg, joins marked."""
    cols = biped.leg_joint_columns
    fig = Figure(figsize=(12, 8), layout="constrained")
    axs = fig.subplots(2, 2, sharex=True, squeeze=False)
    t = samples["t"]
    joins = [] if sequence is None else list(np.asarray(sequence["t_start"])[1:])
    for c, side in enumerate((Side.LEFT, Side.RIGHT)):
        for r, (key, unit) in enumerate((("joint_position", "rad"), ("joint_torque", "N m"))):
            a = axs[r][c]
            for j in cols[side]:
                a.plot(
                    t,
                    samples[key][:, j],
                    lw=0.8,
                    label=_short_joint_name(biped.joint_names[j], side),
                )
            for tj in joins:
                a.axvline(tj, color="0.85", lw=0.5, zorder=0)
            a.set_ylabel(f"{key.split('_')[1]} [{unit}]")
            a.set_title(f"{side.value} leg")
            if r == 1:
                a.set_xlabel("t [s]")
            a.legend(fontsize=7, ncols=3, loc="upper right")
    return fig


def save_walk_figures(
    biped: Biped,
    samples: dict[str, np.ndarray],
    footsteps: dict[str, np.ndarray],
    sequence: dict[str, np.ndarray] | None,
    out_dir: str | Path,
    stem: str,
    obstacles=None,
) -> list[Path]:
    """Write ``{stem}_path.png`` (footprints, ZMP, FCoM, obstacles) and ``{stem}_joints.png``
    (``wpsynth plot`` adds the side view of a walk through a scene, :mod:`.side_view`).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    figs = [
        ("path", plot_walk_path(biped, samples, footsteps, sequence, obstacles)),
        ("joints", plot_walk_joints(biped, samples, sequence)),
    ]
    for suffix, fig in figs:
        path = out / f"{stem}_{suffix}.png"
        fig.savefig(path, dpi=DPI)
        fig.clear()
        paths.append(path)
    return paths


#: the old names of the walk plots ("gait" was a placed walk), until
#: :data:`wpsynth.deprecation.REMOVED_IN`
__getattr__ = module_getattr(
    __name__,
    {
        "plot_gait_path": "plot_walk_path",
        "plot_gait_joints": "plot_walk_joints",
        "save_gait_figures": "save_walk_figures",
    },
)
