"""The rows of a primitive at a crease between two planes (issue 26: the floor and a slope), in
the stance sole frame (the NLP's world): the stance sole's plane is ``z = 0`` on its side of the
crease, the other sole's plane (pitched by ``p``, :func:`~wpsynth.motion.flags.relative_transform`)
on the other side. The crease lies on ``z = 0`` at ``x_c``: ``spec.crease`` ahead of the stance
sole frame for an entry (its stance foot is behind the crease, the swing lands beyond it) and a
ZMP shift, ``-(L / 2 - crease)`` behind it for an exit (its stance foot stands beyond the crease,
the swing lifts off behind it).

**Valley or ridge.** Where the other plane lies above the stance plane's extension on its side
(a slope rising ahead of an entry, or behind an exit's stance foot) the crease is a *valley*:
the free space is above both planes, a convex set, so every swing corner keeps the stance
plane's rows (``z >=`` the swing height) and the other plane's (``n . c >= n . o +`` the swing
height and :data:`PLANE_LIFT`) at every swing sample. Where it lies below (a *ridge*: a slope
falling away ahead of an entry, behind an exit's stance foot) the free space is above one
plane *or* the other: the rows follow the crossing of the crease as over a stair's edge
(:func:`crease_profile`, an edge of tolerance 0 at ``x_c``, since the pose across a crease fixes
where it lies; :data:`~wpsynth.model.terrain.EDGE_GAP` from it), with the other plane's rows on
its side of the crossing only.

The other sole's corners, where it stands on its plane (a toe or heel edge, a flat sole), keep
its plane's row instead of a height (``n . c >= n . o``); a landing onto it has the plane's row
over its footprint. :func:`plane_bounds` gives every bound, :func:`plane_normals` the normals.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..model.robot import Biped
from ..model.terrain import SwingProfile, pitch_rotation
from ..motion.flags import relative_height, relative_pose, relative_transform
from .layouts import Contact, primitive_flags
from .rows import SampleRows
from .spec import PrimitiveKind, PrimitiveSpec

__all__ = [
    "PLANE_LIFT",
    "PLANE_SLACK",
    "Crease",
    "crease_of",
    "crease_profile",
    "plane_bounds",
    "plane_normals",
]

#: [m] held corners of a sole on a pitched plane may be this far below it (the held band's
#: horizontal width, times the slope's sine, is less)
PLANE_SLACK = 1e-5
#: [m] a swing corner's height over the other plane at its samples, beyond the spec's swing
#: height: at the swing height alone, the step down a slope onto the floor (a valley, the floor
#: rising ahead in the stance sole's frame) skimmed the floor between samples, 0.97 mm over it
#: for 4.0 mm before its landing (``landing_travel``)
PLANE_LIFT = 0.002


@dataclass(frozen=True)
class Crease:
    """The crease of a primitive in its stance sole frame (module docstring).

    Attributes
    ----------
    x: Where it lies on the stance sole's plane ``z = 0`` [m].
    origin: The other sole frame's origin on its plane (3) [m].
    pitch: The other plane's pitch relative to the stance sole [rad].
    ahead: The other plane lies ahead of the crease (an entry, a shift), not behind (an exit).
    """

    x: float
    origin: np.ndarray
    pitch: float
    ahead: bool

    @property
    def normal(self) -> np.ndarray:
        """``(n_x, n_z)`` of the other plane (:func:`~wpsynth.model.terrain.pitch_rotation`)."""
        n = pitch_rotation(self.pitch)[:, 2]
        return np.array([n[0], n[2]])

    @property
    def level(self) -> float:
        """``n . o``: the other plane is ``n . c = level``."""
        return float(self.normal @ self.origin[[0, 2]])

    @property
    def ridge(self) -> bool:
        """The other plane lies below the stance plane's extension on its side."""
        return (self.pitch < 0.0) if self.ahead else (self.pitch > 0.0)


def crease_of(spec: PrimitiveSpec) -> Crease:
    """The crease of ``spec`` (module docstring); its other plane is the one the other sole
    stands on where it does so across the crease (an entry's landing, an exit's lift-off).
    """
    f0, f3 = primitive_flags(spec)
    exit_ = spec.kind is not PrimitiveKind.ZMP_SHIFT and spec.from_pitch != 0.0
    f = f0 if exit_ else f3
    x, y, _ = relative_pose(f, spec.stance)
    origin = np.array([x, y, relative_height(f, spec.stance)])
    pitch = relative_transform(f, spec.stance)[2]
    xc = -(spec.step_length / 2.0 - spec.crease) if exit_ else spec.crease
    return Crease(float(xc), origin, float(pitch), not exit_)


def crease_profile(biped: Biped, spec: PrimitiveSpec) -> SwingProfile | None:
    """The swing's ground at a ridge as a stair edge at the crease, of tolerance 0 (None at a
    valley and for a shift): from the stance plane (height 0) down to the lowest corner of the
    other sole on its plane (an entry), or up from it (an exit), so that the swing crosses the
    crease above the stance plane, :data:`~wpsynth.model.terrain.EDGE_GAP` beyond it.
    """
    if spec.kind is PrimitiveKind.ZMP_SHIFT:
        return None
    c = crease_of(spec)
    if not c.ridge:
        return None
    v = biped.foot.vertices(spec.swing)
    R = pitch_rotation(c.pitch)
    low = float(min(c.origin[2] + R[2, :2] @ p for p in v))
    heights = (0.0, low) if c.ahead else (low, 0.0)
    return SwingProfile((c.x,), heights, tolerance=0.0)


def plane_normals(spec: PrimitiveSpec, n_phases: int) -> list[np.ndarray]:
    """Per phase the normal ``(n_x, n_z)`` of the ``plane`` rows' plane (the crease's other
    plane; unused rows are free).
    """
    return [crease_of(spec).normal] * n_phases


def plane_bounds(
    nlp: Any,
    spec: PrimitiveSpec,
    terrain: dict[tuple[int, int, int], tuple[float, float, float, float]] | None,
) -> dict[tuple[int, int, int], float]:
    """Per sample and corner of the other sole the lower bound of its ``plane`` row (module
    docstring; missing: free). ``terrain``: the swing's stair bounds
    (:func:`~.stairs.stair_bounds`), whose ``ground`` tells which side of a ridge's crease a
    sample is on.
    """
    c = crease_of(spec)
    out: dict[tuple[int, int, int], float] = {}
    for ip, ph in enumerate(nlp.phases):
        on_other = ph.contact is not Contact.AIR and ph.other_pitch != 0.0
        over = SampleRows.landing_start(ph) if ph.contact is Contact.AIR else 0
        for j in range(len(ph.s)):
            for k in range(4):
                if on_other:  # a sole on the other plane: on or above it
                    out[(ip, j, k)] = c.level - PLANE_SLACK
                    continue
                if ph.contact is not Contact.AIR:
                    continue
                landing = c.ahead and j >= over  # over the footprint on the other plane
                lift = c.level if landing else c.level + spec.swing_height + PLANE_LIFT
                if not c.ridge:
                    out[(ip, j, k)] = lift
                    continue
                # the stance side of the crossing has ground 0, the other plane's side the
                # profile's other height (crease_profile)
                if terrain is not None and terrain[(ip, j, k)][3] != 0.0:
                    out[(ip, j, k)] = lift
    return out
