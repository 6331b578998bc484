"""The feet against the terrain's solids (issue 26): no part of a foot above its sole touches a
stair's riser or nosing, or an obstacle.

The sole itself is checked corner by corner against the ground under it (``penetration``,
``contact_height``, ``landings``). A foot is more than its sole: its solid reaches up to the
ankle, and a foot rolling on its toe edge tips its top ahead of the toe. Three stair steps of
TULip's passed every corner check and then touched the riser in MuJoCo with the foot's top,
25 mm ahead of the rear toe, at the end of the pre-swing. So ``foot_solid`` takes each foot as
the box over its sole polygon's bounding rectangle from :attr:`~.standard.Standard.
solid_floor` (5 mm) over the sole plane up to the ankle (:meth:`~wpsynth.model.robot.Biped.
ankle_height`; the replay's foot geoms are the same box over a 10 mm sole box) and measures its
separation from every block of the terrain on the dense grid:

* a stored primitive's blocks are its treads (:func:`~wpsynth.model.terrain.profile_blocks`),
  widened by the planner's edge tolerance, so a primitive that passes clears its treads
  wherever a walk puts their edges;
* a walk's are its scene's boxes and step-overs (:meth:`~wpsynth.walk.scene.Scene.blocks`).

A foot in the air is the box from its sole plane up over a box stepped over, from the landing
band (1 mm) up over a tread it lifts off or lands on; a box stepped over
(:data:`~wpsynth.model.terrain.STEP_OVER_CLEARANCE`) is kept 10 mm away from every part of it.

The separation of two boxes is taken by the separating-axis test over the 15 axes of a box
pair (:func:`box_separation`): positive, it is a lower bound on their distance (exact when a
face's normal separates them); negative, minus the depth along the axis of least overlap. The
legs' thighs and shanks are not boxes of the reduced model (its URDF meshes are not read); the
replay's capsules stand in for them there.
"""

from __future__ import annotations

import numpy as np

from ..model.robot import Side
from ..model.terrain import Block
from .grid import Grid
from .report import CheckResult
from .standard import MM, Standard

__all__ = ["box_separation", "foot_boxes", "foot_solid"]


def box_separation(
    centre: np.ndarray, half: np.ndarray, rotation: np.ndarray, block: Block
) -> np.ndarray:
    """Separating-axis separation [m] (module docstring) of ``N`` boxes (``centre`` N x 3,
    ``half`` 3, ``rotation`` N x 3 x 3, columns their axes) from one ``block``: per box the
    largest gap along the 15 candidate axes (face normals of both, cross products of their
    edges), negative when they overlap.
    """
    N = centre.shape[0]
    A = np.swapaxes(rotation, 1, 2)  # N x 3 (axis) x 3
    B = np.broadcast_to(block.rotation.T, (N, 3, 3))
    axes = [A, B, np.cross(A[:, :, None, :], B[:, None, :, :]).reshape(N, 9, 3)]
    L = np.concatenate(axes, axis=1)  # N x 15 x 3
    norm = np.linalg.norm(L, axis=2)
    ok = norm > 1e-9  # parallel edges give no axis
    L = L / np.where(ok, norm, 1.0)[..., None]
    d = block.centre[None] - centre  # N x 3
    dist = np.abs(np.einsum("nkc,nc->nk", L, d))
    ra = np.abs(np.einsum("nkc,nac->nka", L, A)) @ half
    rb = np.abs(np.einsum("nkc,nbc->nkb", L, B)) @ block.half
    gap = np.where(ok, dist - ra - rb, -np.inf)
    return gap.max(axis=1)


def foot_boxes(g: Grid, foot: Side, floor: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The solid of ``foot`` on the grid (module docstring): centres (N x 3), half sizes (3) and
    rotations (N x 3 x 3).
    """
    b = g.biped
    v = b.foot.vertices(foot)
    lo, hi = v.min(axis=0), v.max(axis=0)
    top = b.ankle_height(foot)
    local = np.array([0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (floor + top)])
    half = np.array([0.5 * (hi[0] - lo[0]), 0.5 * (hi[1] - lo[1]), 0.5 * (top - floor)])
    R = g.E.sole_rotation[foot]
    return g.E.sole_position[foot] + R @ local, half, R


def foot_solid(g: Grid, std: Standard) -> list[CheckResult | None]:
    """``foot_solid``: the least separation of either foot's solid from the terrain's blocks
    over the grid, less each block's clearance (a box stepped over: 10 mm), at least
    :attr:`~.standard.Standard.solid_clearance_min` (module docstring). None without blocks
    (flat ground).
    """
    if not g.blocks:
        return [None]
    worst, where, detail = np.inf, float(g.t[0]), ""
    for foot in g.feet:
        down = foot_boxes(g, foot, std.solid_floor)
        # in the air: the whole foot over an obstacle, all but the landing band over a tread
        # (a sole lifting off or landing on it touches it)
        air = {True: foot_boxes(g, foot, 0.0), False: foot_boxes(g, foot, std.landing_band)}
        for k, block in enumerate(g.blocks):
            gap = np.where(
                g.airborne[foot],
                box_separation(*air[block.clearance > 0.0], block),
                box_separation(*down, block),
            )
            gap = gap - block.clearance
            i = int(np.argmin(gap))
            if gap[i] < worst:
                worst, where = float(gap[i]), float(g.t[i])
                top = block.centre[2] + block.half[2]
                detail = (
                    f"{foot.value} foot vs block {k} (top at {top:+.3f} m, "
                    f"{MM * block.clearance:.0f} mm clearance)"
                )
    return [
        CheckResult(
            name="foot_solid",
            worst=MM * worst,
            limit=MM * std.solid_clearance_min,
            passed=bool(worst >= std.solid_clearance_min),
            unit="mm",
            where=where,
            detail=detail,
            kind="min",
        )
    ]
