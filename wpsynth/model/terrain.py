"""Stairs under the feet: the tread edges a swing foot passes, and the clearance of a swing
corner against them (issue 26; report §4.2.1 lists "a step on a slope or stair"). A box
stepped over is a profile too (:attr:`SwingProfile.obstacle`, :func:`step_over_x`): up at its
rear face, down at its front face, never landed on.

**Geometry of a stair primitive.** The treads are horizontal, ``tread`` long. The feet stand
one tread apart (a stair step's length is two treads, the flags' ``dx`` is one), each sole
centred on its tread: its sole frame ``tread / 2 - c`` ahead of the tread's rear edge, with
``c`` the sole centre's forward offset from the sole frame (TULip: 0.02 m). In the stance sole
frame (the NLP's world) the swing foot passes

* the rear edge of the stance tread at ``x = -(tread / 2 - c)`` when it starts on another
  tread (``from_rise != 0``), from height ``-from_rise`` (the rear tread) to 0;
* the front edge at ``x = tread / 2 + c`` when it lands on another tread (``to_rise != 0``),
  from 0 to ``to_rise``.

So a step up a flight passes two edges, a transition onto it or off it one
(:func:`swing_profile`). The planner places each foot so that its sole is centred on its
tread within :data:`EDGE_TOLERANCE`; the NLP's rows hold against every edge position in that
band (:func:`corner_bounds`), and the dense verifier measures the clearance of the swing sole
against the edges at their nominal positions.

**Clearance rows** (:func:`corner_bounds`). Staying outside a stair's solid is a disjunction
(behind the riser *or* above the nosing); the rows make it a sequence of convex regions fixed
before the solve, one per sample and swing corner. A corner is *behind* an edge (``x <= e -
gap``, above the lower tread) until its crossing sample, where it is both behind and
``clearance`` above the higher tread (for an edge up), then above the higher tread; for an
edge down it stays above the higher tread until its crossing sample, where it is also ``gap``
beyond the edge, and beyond it after. Consecutive samples always share one convex region, so
the straight segment between them clears the edge; the polynomial between samples leaves that
segment a little, which the verifier measures on its dense grid. The crossing sample is where
a smooth-step interpolation of the sole's forward travel brings its first corner to an edge up
(the whole sole is over the nosing's height before its toe reaches the riser, then glides on)
or its last corner past an edge down (the whole sole stays above the nosing until its heel
has passed), at least :data:`RISE_SAMPLES` samples after the lift-off, so that the foot has
samples to rise in first (:func:`sole_crossings`). Scheduling each corner on its own made the
heel cross a riser up one sample before it had to be over its landing: TULip's stair step up
did not converge.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import numpy as np

#: [m] how far the planner may place a sole off the centre of its tread (the rows hold against
#: every edge position within it)
EDGE_TOLERANCE = 0.02
#: [m] horizontal gap of a swing corner to a riser (or beyond a nosing) before it rises (after
#: it descends) past that edge's height
EDGE_GAP = 0.01
#: [m] the same for a box stepped over: the planner puts it between the soles to within this.
#: Every millimetre of it lengthens the step by 4 mm (the room either side of the box is this
#: tolerance, STEP_OVER_GAP and the feet's roll); TULip's 0.56 m steps over leave its box
#: 30 mm either side (docs/benchmarks.md, "Stepping over a box")
STEP_OVER_TOLERANCE = 0.01
#: [m] every part of a swing foot clears a box it steps over by this much (issue 26), which
#: the verifier measures (:mod:`wpsynth.check.solids`); the NLP keeps STEP_OVER_GAP from its
#: faces and the spec's clearance above it
STEP_OVER_CLEARANCE = 0.01
#: [m] the horizontal gap the NLP keeps from a box stepped over: its clearance and 2 mm for the
#: polynomials between the samples (TULip's steps over with 10 mm came 0.06-0.12 mm closer)
STEP_OVER_GAP = STEP_OVER_CLEARANCE + 0.002
#: swing samples after the lift-off before a corner may cross an edge up
RISE_SAMPLES = 2


@dataclass(frozen=True)
class SwingProfile:
    """The ground under a swing foot in the stance sole frame: ``heights[i]`` between
    ``edges[i-1]`` and ``edges[i]`` (``heights[0]`` behind the first edge, ``heights[-1]``
    beyond the last).
    """

    edges: tuple[float, ...]
    heights: tuple[float, ...]
    #: [m] how far the planner may put each edge off its nominal place (the rows hold against
    #: every place in that band): :data:`EDGE_TOLERANCE` on stairs, :data:`STEP_OVER_TOLERANCE`
    #: for a box stepped over
    tolerance: float = EDGE_TOLERANCE
    #: the heights between the first and the last edge are an obstacle stepped over, not a
    #: tread: the swing keeps the clearance above them all the way (:func:`corner_bounds`)
    obstacle: bool = False

    def __post_init__(self) -> None:
        if len(self.heights) != len(self.edges) + 1:
            raise ValueError("a profile has one height more than edges")
        if any(b <= a for a, b in zip(self.edges, self.edges[1:], strict=False)):
            raise ValueError(f"edges must increase, got {self.edges}")

    @property
    def gap(self) -> float:
        """[m] the horizontal gap the rows keep from each edge beyond the tolerance:
        :data:`EDGE_GAP`, or :data:`STEP_OVER_GAP` from a box stepped over.
        """
        return STEP_OVER_GAP if self.obstacle else EDGE_GAP

    @property
    def flat(self) -> bool:
        """No edge under the swing."""
        return not self.edges

    def to_arrays(self) -> dict[str, np.ndarray]:
        """The stored form (``terrain_*`` attributes of an entry, arrays of a cache file;
        docs/format.md).
        """
        return {
            "terrain_edges": np.asarray(self.edges, float),
            "terrain_heights": np.asarray(self.heights, float),
            "terrain_tolerance": np.asarray(self.tolerance, float),
            "terrain_obstacle": np.asarray(self.obstacle, bool),
        }

    @classmethod
    def from_arrays(cls, stored: Any) -> SwingProfile | None:
        """The profile of :meth:`to_arrays` from a mapping (None without ``terrain_heights``;
        files before boxes stepped over have neither ``terrain_tolerance`` nor
        ``terrain_obstacle``: stairs).
        """
        if "terrain_heights" not in stored:
            return None
        tol = stored["terrain_tolerance"] if "terrain_tolerance" in stored else EDGE_TOLERANCE
        return cls(
            tuple(float(x) for x in np.atleast_1d(stored["terrain_edges"])),
            tuple(float(x) for x in np.atleast_1d(stored["terrain_heights"])),
            float(np.asarray(tol)),
            bool(np.asarray(stored["terrain_obstacle"])) if "terrain_obstacle" in stored else False,
        )

    def height_at(self, x: np.ndarray) -> np.ndarray:
        """Ground height [m] under forward positions ``x`` (nominal edges)."""
        idx = np.searchsorted(np.asarray(self.edges), np.asarray(x), side="right")
        return np.asarray(self.heights)[idx]


FLAT_PROFILE = SwingProfile((), (0.0,))

#: [m] how far a profile's blocks reach along and across the walking line (beyond any foot)
BLOCK_REACH = 2.0


@dataclass(frozen=True, eq=False)
class Block:
    """A solid box of the terrain that no part of a foot above its sole may touch: its centre
    (3), half sizes along its own axes (3) and rotation (3 x 3, columns: its axes in the frame
    it is given in).
    """

    centre: np.ndarray
    half: np.ndarray
    rotation: np.ndarray
    clearance: float = 0.0  #: [m] how far a foot stays from it (a box stepped over: 0.01)


def profile_blocks(profile: SwingProfile, tolerance: float | None = None) -> list[Block]:
    """The solids of a profile (stance sole frame): one block per tread above the lowest,
    from the lowest level up to its top, each widened along x both ways by ``tolerance``
    (default: the profile's), so that a foot that clears them clears its treads wherever the
    planner puts their edges within it (a riser ahead of the rear foot nearer, a nosing behind
    the landing foot further back).
    """
    tolerance = profile.tolerance if tolerance is None else tolerance
    low = min(profile.heights)
    bounds = (-BLOCK_REACH, *profile.edges, BLOCK_REACH)
    out = []
    for i, h in enumerate(profile.heights):
        if h <= low:
            continue
        a, b = bounds[i] - tolerance, bounds[i + 1] + tolerance
        out.append(
            Block(
                np.array([0.5 * (a + b), 0.0, 0.5 * (h + low)]),
                np.array([0.5 * (b - a), BLOCK_REACH, 0.5 * (h - low)]),
                np.eye(3),
                STEP_OVER_CLEARANCE if profile.obstacle else 0.0,
            )
        )
    return out


def swing_profile(tread: float | None, centre: float, from_rise: float, to_rise: float):
    """The edges a stair primitive's swing passes (module docstring); ``centre`` is the sole
    centre's forward offset from the sole frame [m]. Flat ground without a tread.
    """
    if tread is None:
        return FLAT_PROFILE
    edges, heights = [], [-from_rise]
    if from_rise != 0.0:
        edges.append(-(tread / 2.0 - centre))
        heights.append(0.0)
    if to_rise != 0.0:
        edges.append(tread / 2.0 + centre)
        heights.append(to_rise)
    return SwingProfile(tuple(edges), tuple(heights))


def step_over_x(toe: float, heel: float, step_length: float, first: bool) -> float:
    """Where a step over a box has the box: its centre [m] ahead of the stance sole frame, in
    the middle of the room between the soles that stand beside it (feet ``toe`` ahead of and
    ``heel`` behind their sole frames). The *first* foot over swings from behind the stance
    foot to beyond the box (the box between the stance toe and the landing heel); the second
    from behind the box to beyond the stance foot (the box between the lift-off toe and the
    stance heel): the same box, ``step_length / 2`` further back relative to the stance foot.
    """
    x = 0.5 * (toe + step_length / 2.0 - heel)
    return x if first else x - step_length / 2.0


def smoothstep(s: np.ndarray) -> np.ndarray:
    """``3 s^2 - 2 s^3``: the schedule of the swing's forward travel (zero slope at both ends)."""
    s = np.asarray(s, float)
    return s * s * (3.0 - 2.0 * s)


def crossing_samples(
    profile: SwingProfile, s: np.ndarray, x0: float, x1: float, last: int
) -> list[int]:
    """Per edge, the swing sample (index into ``s``) where a corner travelling from ``x0`` to
    ``x1`` crosses it: the last sample whose scheduled position is behind the edge, at least
    :data:`RISE_SAMPLES` and at most ``last`` (the first sample held over the footprint).
    """
    x = x0 + (x1 - x0) * smoothstep(s)
    out = []
    for e in profile.edges:
        behind = np.flatnonzero(x < e)
        j = int(behind[-1]) if len(behind) else 0
        out.append(min(max(j, RISE_SAMPLES), last))
    return out


def sole_crossings(
    profile: SwingProfile, s: np.ndarray, x0: np.ndarray, x1: np.ndarray, last: int
) -> list[int]:
    """Per edge the sole's crossing sample (module docstring): its corners travelling from
    ``x0`` to ``x1`` (forward positions, one per corner), the earliest corner's crossing of an
    edge up, the latest one's of an edge down.
    """
    per_corner = [crossing_samples(profile, s, a, b, last) for a, b in zip(x0, x1, strict=True)]
    out = []
    for i in range(len(profile.edges)):
        up = profile.heights[i + 1] > profile.heights[i]
        js = [c[i] for c in per_corner]
        out.append(min(js) if up else max(js))
    return out


def corner_bounds(
    profile: SwingProfile,
    s: np.ndarray,
    x0: float,
    x1: float,
    last: int,
    swing_height: float,
    clearance: float,
    tolerance: float | None = None,
    cross: list[int] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Bounds ``(x_lo, x_hi, z_lo)`` and the tread height under it (``ground``) per swing
    sample of one corner travelling from ``x0`` to ``x1`` over ``profile`` (module
    docstring): ``x_lo <= x <= x_hi`` and ``z >= z_lo`` make every segment between
    consecutive samples clear each edge placed anywhere within
    ``tolerance`` of its nominal position, by :data:`EDGE_GAP` horizontally and ``clearance``
    vertically at the crossing, ``swing_height`` above the tread under it elsewhere.
    ``cross``: the crossing sample of each edge (default: this corner's own,
    :func:`crossing_samples`; the NLP gives the sole's, :func:`sole_crossings`).
    """
    N = len(s)
    x_lo, x_hi = np.full(N, -np.inf), np.full(N, np.inf)
    if cross is None:
        cross = crossing_samples(profile, s, x0, x1, last)
    tolerance = profile.tolerance if tolerance is None else tolerance
    # the tread under the corner: the edges crossed before each sample
    mode = np.array([sum(j > c for c in cross) for j in range(N)], int)
    ground = np.asarray(profile.heights)[mode]
    z_lo = ground + swing_height
    if profile.obstacle:  # from the box on, its clearance until the landing: no glide
        j0 = cross[0]
        z_lo[j0:last] = np.maximum(z_lo[j0:last], ground[j0:last] + clearance)
    for i, (e, j) in enumerate(zip(profile.edges, cross, strict=True)):
        behind, ahead = profile.heights[i], profile.heights[i + 1]
        z_lo[j] = max(z_lo[j], max(behind, ahead) + clearance)
        if ahead > behind:  # up: behind the riser until the crossing, above it after
            x_hi[: j + 1] = np.minimum(x_hi[: j + 1], e - tolerance - profile.gap)
        else:  # down: above the nosing until the crossing, beyond it from there
            x_lo[j:] = np.maximum(x_lo[j:], e + tolerance + profile.gap)
    return x_lo, x_hi, z_lo, ground


def clip_to_tread(points: np.ndarray, profile: SwingProfile) -> np.ndarray:
    """Sole corners (n x k x 2) clipped to the tread under their centre (between the edges of
    ``profile`` either side of it): a support polygon on the tread only, for a sole that
    overhangs it. Exact for soles parallel to the treads (every stair primitive's: their
    flags have no yaw), whose rectangle is clipped by clamping its corners' x.
    """
    edges = np.asarray(profile.edges, float)
    if not edges.size:
        return points
    centre = points.mean(axis=1)[:, 0]
    i = np.searchsorted(edges, centre, side="right")
    lo = np.where(i > 0, edges[np.maximum(i - 1, 0)], -np.inf)
    hi = np.where(i < edges.size, edges[np.minimum(i, edges.size - 1)], np.inf)
    out = np.array(points, float)
    out[..., 0] = np.clip(out[..., 0], lo[:, None], hi[:, None])
    return out


def slope_gravity(slope: float, g: float) -> np.ndarray:
    """Gravity [m/s^2] in the frame of a sole on a plane pitched by ``slope`` [deg] about its
    lateral axis (positive: the plane rises along the sole's x): ``(-g sin a, 0, -g cos a)``.
    A posture on a slope is a flat one under this gravity (:mod:`wpsynth.motion.flags`);
    friction and the ZMP are about the sole's own normal, its z.
    """
    a = np.radians(slope)
    return np.array([-g * np.sin(a), 0.0, -g * np.cos(a)])


@contextmanager
def leaning_gravity(model: Any, gravity: np.ndarray | None) -> Iterator[None]:
    """Within the block a pinocchio ``model``'s gravity is ``gravity`` (a slope's in its stance
    sole frame, :func:`slope_gravity`; None: unchanged), restored after it.
    """
    g0 = np.array(model.gravity.linear, float)
    try:
        if gravity is not None:
            model.gravity.linear = np.asarray(gravity, float)
        yield
    finally:
        model.gravity.linear = g0


def crease_pose(d: float, crease: float, pitch: float) -> tuple[float, float]:
    """``(dx, dz)`` [m] of the front sole frame in the rear one for feet ``d`` apart along their
    planes across a crease ``crease`` ahead of the rear sole frame, the front plane pitched by
    ``pitch`` [deg] relative to the rear one: ``crease + (d - crease) (cos p, sin p)``.
    """
    p = np.radians(pitch)
    return crease + (d - crease) * float(np.cos(p)), (d - crease) * float(np.sin(p))


def crease_offset(toe: float, heel: float, d: float) -> float:
    """Where a crease lies between feet ``d`` apart along their planes: ``(toe + d - heel) /
    2`` ahead of the rear sole frame, midway between the rear toe (``toe`` ahead of its sole
    frame) and the front heel (``heel`` behind its own).
    """
    return 0.5 * (toe + d - heel)


def pitch_rotation(pitch: float) -> np.ndarray:
    """The rotation (3 x 3) of a sole pitched by ``pitch`` [rad] about its lateral axis: its x
    axis ``(cos p, 0, sin p)`` (a plane rising ahead), its normal ``(-sin p, 0, cos p)``.
    """
    c, s = np.cos(pitch), np.sin(pitch)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])
