"""Dense checks of the other sole's landings and held contacts (issues 25 and 27).

The NLP holds the other sole's contact corners exactly only at a few instants and keeps swing
corners above the floor only at its samples; between them a sole can skim just above the floor
into its touch-down, or hover, sink and slide while it counts as in contact. These checks read
the other sole's corners as the verifier recomputed them on its dense grid (``E.vertices``,
pinocchio forward kinematics rooted at the stance sole; the stance sole is the root, exact by
construction) against the grid's contact schedule (:func:`~.grid.other_anchors`: the points
``contacts[p].other_points`` of the corners ``contacts[p].other_vertices`` in phase ``p``):

=====================  ===========================================================================
``landing_travel``     a corner that is *not* in contact while it is within ``landing_band``
                       (1 mm, the verifier's ``floor_tol``: a corner that close is on the floor
                       for the support polygon) of the floor (below it counts too): the
                       horizontal path length of each such stretch, the step into an adjacent
                       contact included, is at most ``landing_travel_max`` (0.5 mm). A landing
                       comes down onto the floor, it does not skim along it; a stretch that dips
                       into the band in mid-air counts here too (:func:`skim_stretches`).
``liftoff_travel``     reported only: the same for the stretches that start from a contact (a
                       toe leaving the floor; "every landing comes down onto the floor" says
                       nothing of lift-offs). The NLP keeps the sole 1 mm up from the first
                       swing sample on, so a toe skims at most over the first sample interval
                       (0.4-2.1 mm on TULip's 0.20 m primitives); holding it over its points
                       there too cost the 0.20 m cycle 2.17 J instead of 1.53 J
                       (``LANDING_SAMPLES`` in :mod:`wpsynth.synthesis.rows`).
``contact_hover``      a corner in contact stays at its contact point's height:
                       ``|z - z_point| <= held_z_max`` (0.1 mm).
``contact_slide``      and at its contact point horizontally: ``|xy - xy_point| <= held_xy_max``
                       (0.1 mm). The contact point is ``contacts[p].other_points`` (the corner
                       where the phase starts; a heel edge where the foot lands). 0.1 mm is issue
                       27's "every contact to 0.1 mm"; the NLP holds its samples to 0.02 mm
                       (``HOLD_BAND``), which leaves the drift between samples the rest.
=====================  ===========================================================================

What the report leaves open and was chosen here: the travel is a path length (the sum of the
grid steps' horizontal displacements), so a corner that oscillates is not excused by coming back;
a stretch is cut where the corner enters or leaves the band, so the horizontal motion of a fast
swing above the band never counts; the grid steps that cross the band from above are not
counted (at 1 kHz a 1 m/s swing moves 1 mm per step).
"""

from __future__ import annotations

import numpy as np

from ..model.robot import Side
from .grid import Grid
from .report import CheckResult
from .standard import MM, STANDARD, Standard

__all__ = ["contact_checks", "landings", "skim_stretches"]


#: the kind of a stretch that dips into the landing band from above and leaves it again (a
#: ``landing_travel`` detail names it; the build's refinement raises the swing height then)
MID_AIR = "mid-air"


def skim_stretches(
    xy: np.ndarray, z: np.ndarray, contact: np.ndarray, band: float
) -> list[tuple[int, int, float, bool]]:
    """The stretches of one corner near the floor and not in contact.

    Parameters
    ----------
    xy, z
        The corner's horizontal position (N x 2) and height (N) [m] on the grid.
    contact
        (N) whether it counts as in contact.
    band
        [m] near the floor: ``z < band`` (below the floor included).

    Returns
    -------
    list of tuple
        ``(first, last, travel, kind)`` per maximal run of grid points near the floor and not
        in contact: its index range, its horizontal path length [m] (the steps inside the run,
        and the step into or out of an adjacent contact), and ``kind``: ``"landing"`` if it ends
        in a contact or at the grid's end (where the next primitive holds the corner),
        ``"lift-off"`` if it starts from a contact or at the grid's start, ``"mid-air"`` if it
        dips into the band from above and leaves it again.
    """
    near = (z < band) & ~contact
    step = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    out = []
    n = len(z)
    i = 0
    while i < n:
        if not near[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and near[j + 1]:
            j += 1
        travel = float(step[i:j].sum())
        if i > 0 and contact[i - 1]:
            travel += float(step[i - 1])
        ends_in_contact = j + 1 < n and contact[j + 1]
        if ends_in_contact:
            travel += float(step[j])
        if ends_in_contact or j + 1 == n:
            kind = "landing"
        else:
            kind = "lift-off" if i == 0 or contact[i - 1] else MID_AIR
        out.append((i, j, travel, kind))
        i = j + 1
    return out


def _travel_checks(
    t: np.ndarray, V: np.ndarray, held: np.ndarray, side: Side, std: Standard
) -> dict:
    """``landing_travel`` and ``liftoff_travel`` (reported): each kind's longest stretch near
    the floor, at its last instant.
    """
    worst = {"landing_travel": (0.0, float(t[0]), ""), "liftoff_travel": (0.0, float(t[0]), "")}
    for k in range(4):
        for i, j, travel, kind in skim_stretches(
            V[:, k, :2], V[:, k, 2], held[:, k], std.landing_band
        ):
            name = "liftoff_travel" if kind == "lift-off" else "landing_travel"
            if travel > worst[name][0]:
                detail = (
                    f"{side.value} corner {k}, {kind}, {t[i]:.3f}-{t[j]:.3f} s, "
                    f"lowest {MM * V[i : j + 1, k, 2].min():.2f} mm"
                )
                worst[name] = (travel, float(t[j]), detail)
    limits = {"landing_travel": std.landing_travel_max, "liftoff_travel": None}
    return {
        name: CheckResult(
            name=name,
            worst=MM * travel,
            limit=None if limits[name] is None else MM * limits[name],
            passed=limits[name] is None or bool(travel <= limits[name]),
            unit="mm",
            where=where,
            detail=detail or "no corner near the floor out of contact",
        )
        for name, (travel, where, detail) in worst.items()
    }


def contact_checks(
    t: np.ndarray,
    corners: np.ndarray,
    anchors: np.ndarray,
    side: Side,
    std: Standard = STANDARD,
) -> dict[str, CheckResult]:
    """``landing_travel``, ``liftoff_travel``, ``contact_hover`` and ``contact_slide`` of the
    sole ``side`` on the grid ``t`` [s]: its corners there (N x 4 x 3) and where each is held
    (``anchors``, N x 4 x 3, NaN where it is not in contact: the grid's schedule,
    :func:`~.grid.other_anchors`).
    """
    t = np.asarray(t, float)
    V, A = np.asarray(corners, float), np.asarray(anchors, float)
    held = ~np.isnan(A[..., 0])
    checks = _travel_checks(t, V, held, side, std)
    d = V - A  # NaN where not held
    labels = [f"{side.value} corner {k}" for k in range(4)]
    for name, vals, limit in (
        ("contact_hover", np.abs(d[..., 2]), std.held_z_max),
        ("contact_slide", np.linalg.norm(d[..., :2], axis=-1), std.held_xy_max),
    ):
        if held.any():
            checks[name] = CheckResult.from_columns(name, vals, labels, t, limit, "mm", "max", MM)
    return checks


def landings(g: Grid, std: Standard) -> list[CheckResult | None]:
    """The registry's entry (:mod:`.checks`): :func:`contact_checks` of the grid's other sole,
    from its corners recomputed there and the grid's contact schedule.
    """
    other = g.prim.other
    V, A = g.E.vertices[other], g.anchors[other]
    if g.planes is not None:  # heights above the plane under each corner (two planes)
        V, A = V.copy(), A.copy()
        V[..., 2] = g.heights(other)
        known = np.isfinite(A).all(axis=-1)
        A[..., 2] = np.where(known, g.plane_heights(other, np.nan_to_num(A)), np.nan)
    elif g.ground is not None:  # heights above the tread under each corner
        V = V.copy()
        V[..., 2] = g.heights(other)
        A = A.copy()
        A[..., 2] -= g.ground_at(np.nan_to_num(A[..., :2]))
    return list(contact_checks(g.t, V, A, other, std).values())
