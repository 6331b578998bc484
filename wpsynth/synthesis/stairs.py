"""The rows of a terrain primitive's NLP (issue 26: stairs, a box stepped over), beside
:mod:`.nlp`'s: each foot's CoP in its own sole where the feet stand on two treads (linear rows
in the forces), the bounds of the swing corners over the edges (:mod:`wpsynth.model.terrain`),
and those of the foot's solid beside a riser or a box (:func:`upper_bounds`). A box stepped
over is the ground profile of :func:`step_over_profile`: the same rows, with the clearance
above the box all the way to the landing.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from ..errors import SpecError
from ..model.robot import Biped, Side
from ..model.support import convex_hull
from ..model.terrain import (
    FLAT_PROFILE,
    STEP_OVER_GAP,
    STEP_OVER_TOLERANCE,
    SwingProfile,
    corner_bounds,
    sole_crossings,
    swing_profile,
)
from ..motion.flags import relative_pose
from .compiled import stance_corners
from .crease import crease_profile
from .layouts import Contact, PhaseStructure, other_heights, primitive_flags
from .rows import SampleRows
from .spec import PrimitiveSpec

__all__ = [
    "cop_coefficients",
    "cop_rows",
    "cop_size",
    "stair_bounds",
    "step_over_profile",
    "terrain_profile",
    "upper_bounds",
]


def cop_rows(lin, ph: PhaseStructure, c: dict, biped: Biped, C) -> None:
    """Each foot's CoP inside its own sole shrunk by the margin, where the feet stand on two
    planes (stairs): ``C_stance f_z,stance <= 0`` and ``C_other f_z,other <= 0`` at every sample,
    with ``C`` (a parameter block, :func:`cop_coefficients`) the halfspace rows
    ``a . p_i - (b - margin)`` at each force point ``p_i``. Linear in the forces: the CoP of a
    foot is ``sum f_z,i p_i / sum f_z,i``, and the row multiplied through by ``sum f_z,i``
    holds at zero load too.

    Why not the ZMP: with contacts on two planes the point where the horizontal moment of the
    contact wrench vanishes on one plane is not bounded by the hull of the soles (the forces at
    the other height add ``dz x f``), so the planar ZMP criterion does not apply. The NLP's
    contact forces are in friction pyramids about each surface's normal and the rooted inverse
    dynamics balances them exactly, so the total wrench lies in the contact wrench cone (Caron,
    Pham and Nakamura 2017); each foot's CoP with the margin is the stability margin on top,
    and it implies the ZMP margin where the soles are coplanar.
    """
    k = ph.n_other
    weight = biped.mass * biped.gravity
    per_corner = ca.DM(np.kron(np.eye(4), np.ones((1, 4)))) * weight  # edges have unit f_z
    fz_stance = ca.mtimes(per_corner, lin.X(c["Lstance"]))  # 4 x N
    Fo = lin.X(c["Fo"])
    fz_other = Fo[2::3, :]  # k x N: the force along the other sole's normal
    if ph.other_pitch:  # a sole on another plane: along (-sin p, 0, cos p)
        sp, cp = np.sin(ph.other_pitch), np.cos(ph.other_pitch)
        fz_other = -sp * Fo[0::3, :] + cp * Fo[2::3, :]
    m_other = 4 if k == 4 else 2
    Cs = ca.reshape(C[:16], 4, 4)
    Co = ca.reshape(C[16 : 16 + m_other * k], m_other, k)
    # not where a foot's load is held at zero (a lift-off, a touch-down without load): a row
    # 0 <= 0 there is degenerate
    lay = ph.layout
    cols = {"stance": [], "other": []}
    for j, sj in enumerate(ph.s):
        zero_stance = (lay.stance_zero_end and sj == 1.0) or (lay.stance_zero_start and sj == 0.0)
        zero_other = (lay.other_zero_end and sj == 1.0) or (lay.other_zero_start and sj == 0.0)
        if not zero_stance:
            cols["stance"].append(j)
        if not zero_other:
            cols["other"].append(j)
    lin.add(ca.mtimes(Cs, fz_stance[:, cols["stance"]]), -np.inf, 0, "cop_stance")
    lin.add(ca.mtimes(Co, fz_other[:, cols["other"]]), -np.inf, 0, "cop_other")


def cop_size(k: int) -> int:
    """Length of a phase's CoP parameter block (:func:`cop_rows`)."""
    return 16 + (4 if k == 4 else 2) * k


def cop_coefficients(
    biped: Biped, stance: Side, other_points: np.ndarray, margin: float, pitch: float = 0.0
) -> np.ndarray:
    """The CoP parameter block of a phase (:func:`cop_rows`, column-major): the stance sole's
    four halfspaces at its inset corner forces, and the other sole's (a flat sole: its four
    edges; an edge contact: both ends of the edge) at its contact points, in the plane of the
    other sole (pitched by ``pitch`` [rad]: its x along ``(cos p, 0, sin p)``).
    """
    A, b = convex_hull(biped.foot.vertices(stance)).halfspaces()
    pts = stance_corners(biped, stance)[:, :2]
    Cs = A @ pts.T - (b - margin)[:, None]
    other = np.asarray(other_points, float)[:, :2]
    if pitch:
        P = np.asarray(other_points, float)
        other = np.column_stack([np.cos(pitch) * P[:, 0] + np.sin(pitch) * P[:, 2], P[:, 1]])
    if len(other) == 4:
        Ao, bo = convex_hull(other).halfspaces()
        Co = Ao @ other.T - (bo - margin)[:, None]
    else:
        u = (other[1] - other[0]) / np.linalg.norm(other[1] - other[0])
        t = other @ u
        Co = np.vstack([t - (t[1] - margin), -t + (t[0] + margin)])
        if t[1] < t[0]:
            Co = np.vstack([t - (t[0] - margin), -t + (t[1] + margin)])
    return np.concatenate([Cs.ravel(order="F"), Co.ravel(order="F")])


def terrain_profile(biped: Biped, spec: PrimitiveSpec) -> SwingProfile | None:
    """The edges and heights under ``spec``'s swing (None on flat ground and on a slope, flat in
    its stance sole frame): a flight's treads
    (:func:`~wpsynth.model.terrain.swing_profile`), or the box a step steps over, up at its
    rear face and down at its front face (:func:`step_over_profile`).
    """
    if spec.step_over is not None:
        return step_over_profile(biped, spec)
    if spec.crease is not None:  # a ridge's crease is an edge; a valley has none
        return crease_profile(biped, spec)
    if spec.tread is None:
        return None
    centre = float(biped.foot.vertices(spec.swing).mean(axis=0)[0])
    return swing_profile(spec.tread, centre, spec.from_rise, spec.to_rise)


def step_over_profile(biped: Biped, spec: PrimitiveSpec) -> SwingProfile:
    """The box of a step over (``spec.step_over``: centre ``x``, depth, height) as the ground
    under the swing: the floor, the box's top between its faces, the floor. Its faces are
    :data:`STEP_OVER_TOLERANCE` + :data:`STEP_OVER_GAP` clear of the soles standing beside it (the
    stance sole and, ahead of the stance foot, where the swing lands, behind it, where it lifts
    off), so that the planner may place the box within that tolerance; else a
    :class:`~..errors.SpecError` naming ``step_over_x`` and the room there is.
    """
    x, depth, height = spec.step_over
    v = biped.foot.vertices(spec.swing)[:, 0]
    half = spec.step_length / 2.0
    lo, hi = (v.max(), half + v.min()) if x > 0 else (-half + v.max(), v.min())
    gap = STEP_OVER_TOLERANCE + STEP_OVER_GAP
    a, b = x - depth / 2.0, x + depth / 2.0
    if a < lo + gap - 1e-9 or b > hi - gap + 1e-9:
        room = hi - lo - 2.0 * gap
        raise SpecError(
            spec.path, "step_over_x",
            f"the box [{a:+.4f}, {b:+.4f}] m is not {gap} m clear of the soles at "
            f"[{lo:+.4f}, {hi:+.4f}] m (room for a box {room:.4f} m deep centred at "
            f"{(lo + hi) / 2:+.4f} m; a longer step gives more)",
        )  # fmt: skip
    return SwingProfile((a, b), (0.0, height, 0.0), STEP_OVER_TOLERANCE, obstacle=True)


def stair_bounds(
    nlp: Any, biped: Biped, spec: PrimitiveSpec
) -> dict[tuple[int, int, int], tuple[float, float, float, float]]:
    """Per swing sample and corner of ``nlp`` (a :class:`~.nlp.PrimitiveNLP`) the stair rows'
    bounds ``(x_lo, x_hi, z_lo, ground)``
    (:func:`~wpsynth.model.terrain.corner_bounds`; each corner scheduled from its start to its
    landing position).
    """
    verts = biped.foot.vertices(spec.swing)
    profile = terrain_profile(biped, spec) or FLAT_PROFILE  # a slope: flat in its sole frame
    f0, f3 = primitive_flags(spec)
    x0 = relative_pose(f0, spec.stance)[0]
    x1 = relative_pose(f3, spec.stance)[0]
    out = {}
    for ip, ph in enumerate(nlp.phases):
        if ph.contact is not Contact.AIR:
            continue
        last = SampleRows.landing_start(ph)
        cross = sole_crossings(profile, ph.s, x0 + verts[:, 0], x1 + verts[:, 0], last)
        for corner, v in enumerate(verts):
            bounds = corner_bounds(
                profile, ph.s, x0 + v[0], x1 + v[0], last, spec.swing_height, spec.clearance,
                cross=cross,
            )  # fmt: skip
            for j in range(len(ph.s)):
                out[(ip, j, corner)] = tuple(float(a[j]) for a in bounds)
    return out


def upper_bounds(
    nlp: Any,
    biped: Biped,
    spec: PrimitiveSpec,
    terrain: dict[tuple[int, int, int], tuple[float, float, float, float]],
) -> tuple[dict[tuple[int, int, int], tuple[float, float]], list[float]]:
    """Per sample and corner of the other foot the bounds ``(x_lo, x_hi)`` of its corners
    lifted by ``h_top`` along the sole's normal (the ``upper`` rows of a terrain NLP's
    functions), and per phase that ``h_top`` [m].

    A foot rolling on its toe edge by ``theta`` tips its solid ``z sin(theta)`` ahead of the toe
    at the height ``z`` over the sole: TULip's rear foot, 25 mm behind the riser of a flight,
    touched it in MuJoCo with its top at the end of its pre-swing while its sole kept clear. So,
    before the swing, the foot's solid stays the profile's tolerance and gap
    (:attr:`~wpsynth.model.terrain.SwingProfile.gap`) behind the nearest riser ahead of it (an
    edge up); after the swing the same distance beyond the nearest one behind it (an edge down:
    the heel roll of a foot landed on a lower tread, or beyond a box, tips it back); in the
    swing it keeps the horizontal bounds of the sole corner below it (:func:`stair_bounds`:
    behind an edge up until its crossing, beyond an edge down from there). The part of the solid
    that can reach the riser is the part below the riser's top: ``h_top`` is the riser's height
    over the foot's sole (the highest edge over the lowest tread in the swing), at most the
    ankle's (:meth:`~wpsynth.model.robot.Biped.ankle_height`); the rows bound the solid's
    corners at that height, which tip furthest (the sole's own corners have their rows); above
    the riser's top the solid cannot touch it, and bounding it there too would take room the
    feet need to roll. Flat phases (both soles down) have no bounds: the foot stands upright on
    its tread.
    """
    profile = terrain_profile(biped, spec) or FLAT_PROFILE
    if spec.crease is not None:  # the ground falls away or rises under the feet: no riser
        profile = FLAT_PROFILE
    gap = profile.tolerance + profile.gap
    h, edges = profile.heights, profile.edges
    up = [(e, h[i + 1]) for i, e in enumerate(edges) if h[i + 1] > h[i]]
    down = [(e, h[i]) for i, e in enumerate(edges) if h[i + 1] < h[i]]
    ahead = min(up, default=(np.inf, 0.0))  # the nearest riser ahead of the rear foot
    behind = max(down, default=(-np.inf, 0.0))  # the nearest behind the landed foot
    air = [ip for ip, ph in enumerate(nlp.phases) if ph.contact is Contact.AIR]
    levels = other_heights(spec)
    ankle = biped.ankle_height(spec.swing)
    out: dict[tuple[int, int, int], tuple[float, float]] = {}
    tops = []
    for ip, ph in enumerate(nlp.phases):
        top = ankle
        if ph.contact is Contact.AIR:
            top = max(h) - min(h)
        elif ph.contact is not Contact.FLAT and air:
            top = (ahead if ip < air[0] else behind)[1] - levels[ip]
        tops.append(float(min(ankle, max(top, 0.0))))
        for j in range(len(ph.s)):
            for corner in range(4):
                if ph.contact is Contact.AIR:
                    out[(ip, j, corner)] = terrain[(ip, j, corner)][:2]
                elif ph.contact is not Contact.FLAT and air:
                    before = ip < air[0]
                    out[(ip, j, corner)] = (
                        (-np.inf, ahead[0] - gap) if before else (behind[0] + gap, np.inf)
                    )
    return out, tops
