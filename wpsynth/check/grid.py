"""What every check reads: one grid of recomputed samples and its contact schedule.

A :class:`Grid` is the same for a primitive (its stance sole frame, :func:`primitive_grid`) and
for a placed walk (the world frame, :func:`walk_grid`): the samples, their recomputation, and
the *schedule*, groups of sample rows with, per foot, the sole corners scheduled on the floor
(a primitive's contact phases; a walk's (primitive, phase) pairs). From the schedule come

* ``anchors``: where each scheduled corner should be (N x 4 x 3 per foot, NaN where the corner
  is not scheduled). A primitive's stance corners at their sole-frame places (the stance sole is
  the origin), its other foot's at ``contacts[p].other_points``; a walk's corner where it was
  when it went down (xy; z = 0, the floor), for every contiguous interval it stays down, across
  joins;
* ``in_contact``: the foot has a scheduled corner (N, per foot); ``airborne``: the foot is in
  the air (a primitive: its contact phase says so; a walk: no corner scheduled).

``feet`` orders the per-foot columns of the checks (a primitive: stance, other; a walk: left,
right): it decides which foot a tie names, nothing else.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..model.robot import Biped, Side
from ..model.terrain import Block, pitch_rotation, profile_blocks
from ..motion.primitive import Primitive
from .recompute import PrimitiveRecomputation, Recomputation, cross

__all__ = ["SUBJECTS", "Grid", "Schedule", "primitive_grid", "primitive_schedule", "walk_grid"]

SUBJECTS = ("primitive", "walk")
"""What a grid samples: one primitive, or a placed walk of primitives."""

Schedule = list[tuple[np.ndarray, dict[Side, tuple[int, ...]]]]
"""Groups of sample rows and, per foot (in order), the sole corners scheduled on the floor."""


@dataclass(frozen=True)
class Grid:
    """One grid of samples with its recomputation and contact schedule (module docstring).

    Attributes
    ----------
    subject: ``"primitive"`` or ``"walk"`` (:data:`SUBJECTS`).
    biped: The robot.
    E: The recomputation of ``S``.
    S: The samples, checked as data against ``E``.
    groups: The contact schedule (:data:`Schedule`).
    feet: Column order of the per-foot checks.
    anchors, in_contact, airborne: Per foot (module docstring).
    dense: The verifier's own dense grid (False: stored samples, checked as data).
    prim: The primitive (None for a walk).
    ground: The ground under a point (a function of xy, ``(..., 2) -> (...)``, heights [m]):
        a stair primitive's treads (:attr:`~wpsynth.motion.primitive.Primitive.terrain`);
        None: the floor z = 0. Heights above the ground, contact on it and each foot's CoP
        on its own tread are measured against it.
    blocks: The terrain's solids the feet keep off above their soles (:mod:`.solids`): a
        stair primitive's treads (:func:`~wpsynth.model.terrain.profile_blocks`), a walk's
        scene boxes; () on flat ground.
    frame: Per sample, the frame (origin N x 3, rotation N x 3 x 3) the wrench-cone checks
        work in; None: the samples' frame (a primitive's stance sole). A walk's: its current
        stance sole (its corners' centre, its yaw), the frame its primitive was synthesised
        and verified in: the pyramids inscribed in the friction cones are the synthesis' then,
        and their moments are not taken about a far point (placed 2.6 m away and turned by
        30 deg, the world-frame cones missed the feasible wrenches of a walk by 5e-4 m g).
    """

    subject: str
    biped: Biped
    E: Recomputation
    S: dict[str, np.ndarray]
    groups: Schedule
    feet: tuple[Side, Side]
    anchors: dict[Side, np.ndarray]
    in_contact: dict[Side, np.ndarray]
    airborne: dict[Side, np.ndarray]
    dense: bool = True
    prim: Primitive | None = None
    frame: tuple[np.ndarray, np.ndarray] | None = None
    ground: Callable[[np.ndarray], np.ndarray] | None = None
    blocks: tuple[Block, ...] = ()
    #: per foot the plane it stands on, per sample (origin N x 3, rotation N x 3 x 3: columns
    #: its x, its y and its normal): a primitive at a crease, whose other sole stands on
    #: another plane than the stance one (:meth:`~wpsynth.motion.primitive.Primitive.other_pitch`).
    #: Heights, each foot's forces, CoP and wrench cone are then taken in its plane. None: the
    #: soles' planes are horizontal (:attr:`ground`).
    planes: dict[Side, tuple[np.ndarray, np.ndarray]] | None = None
    #: with :attr:`planes`, the other plane a swing passes over (origin 3, rotation 3 x 3) and
    #: whether the crease between it and the stance sole's plane is a ridge: a swing corner's
    #: height is then the larger of its heights above the two planes at a ridge (it is clear
    #: above either), the smaller at a valley (it must be above both)
    swing_plane: tuple[np.ndarray, np.ndarray, bool] | None = None

    def ground_at(self, xy: np.ndarray) -> np.ndarray:
        """Ground height [m] under the points ``xy`` (..., 2)."""
        xy = np.asarray(xy, float)
        if self.ground is None:
            return np.zeros(xy.shape[:-1])
        return self.ground(xy)

    def heights(self, foot: Side) -> np.ndarray:
        """(N x 4) each corner of ``foot``'s sole above the ground under it [m] (above its own
        plane where the feet stand on two, :attr:`planes`).
        """
        V = self.E.vertices[foot]
        if self.planes is not None:
            return self.plane_heights(foot, V)
        if self.ground is None:
            return V[:, :, 2]
        return V[:, :, 2] - self.ground(V[:, :, :2])

    @property
    def t(self) -> np.ndarray:
        """Sample times [s]."""
        return self.E.t

    @property
    def N(self) -> int:
        """Number of samples."""
        return int(self.E.t.size)

    @property
    def mg(self) -> float:
        """The robot's weight [N]."""
        return self.biped.mass * self.biped.gravity

    def local(self, points: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """``points`` (rows x k x 3) of the samples ``rows`` in :attr:`frame`."""
        if self.frame is None:
            return points
        o, R = self.frame
        return np.matmul(points - o[rows][:, None, :], R[rows])

    def local_wrench(self, W: np.ndarray) -> np.ndarray:
        """Wrenches (N x 6, about the samples' origin) in :attr:`frame` (about its origin)."""
        if self.frame is None:
            return W
        o, R = self.frame
        f, m = W[:, None, :3], (W[:, 3:] - cross(o, W[:, :3]))[:, None]
        return np.concatenate([np.matmul(f, R)[:, 0], np.matmul(m, R)[:, 0]], axis=1)

    def plane_heights(self, foot: Side, points: np.ndarray) -> np.ndarray:
        """(N x k) heights of ``points`` (N x k x 3) of ``foot`` above its plane at each sample
        (:attr:`planes`), above the two planes of a crease where it swings over them
        (:attr:`swing_plane`).
        """
        o, R = self.planes[foot]
        h = np.einsum("nkj,nj->nk", points - o[:, None, :], R[:, :, 2])
        if self.swing_plane is not None:
            air = self.airborne[foot]
            o2, R2, ridge = self.swing_plane
            h2 = (points[air] - o2) @ R2[:, 2]
            h[air] = np.maximum(h[air], h2) if ridge else np.minimum(h[air], h2)
        return h

    def on_plane(self, foot: Side, points: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """``points`` (rows x k x 3) of the samples ``rows`` in ``foot``'s plane's frame
        (:attr:`planes`; unchanged without them).
        """
        if self.planes is None:
            return points
        o, R = self.planes[foot]
        return np.matmul(points - o[rows][:, None, :], R[rows])

    def plane_wrench(self, foot: Side, W: np.ndarray) -> np.ndarray:
        """Wrenches (N x 6, about the samples' origin) in ``foot``'s plane's frame, about its
        origin (:attr:`planes`; unchanged without them).
        """
        if self.planes is None:
            return W
        o, R = self.planes[foot]
        f, m = W[:, None, :3], (W[:, 3:] - cross(o, W[:, :3]))[:, None]
        return np.concatenate([np.matmul(f, R)[:, 0], np.matmul(m, R)[:, 0]], axis=1)

    def foot_groups(self, foot: Side) -> list[tuple[np.ndarray, tuple[int, ...]]]:
        """The schedule's groups in which ``foot`` has corners down: (rows, corners), in order."""
        return [(rows, idx[foot]) for rows, idx in self.groups if idx.get(foot) and rows.size]


def _schedule_arrays(
    groups: Schedule, N: int
) -> tuple[dict[Side, np.ndarray], dict[Side, np.ndarray]]:
    """Per foot, the N x 4 mask of scheduled corners and the N mask of a corner scheduled."""
    on = {s: np.zeros((N, 4), dtype=bool) for s in Side}
    for rows, idx in groups:
        for s, vs in idx.items():
            on[s][np.ix_(rows, list(vs))] = True
    return on, {s: on[s].any(axis=1) for s in Side}


def _no_anchors(N: int) -> dict[Side, np.ndarray]:
    return {s: np.full((N, 4, 3), np.nan) for s in Side}


def primitive_schedule(prim: Primitive, phase: np.ndarray) -> Schedule:
    """A primitive's contact phases as a schedule: per phase its rows, the stance foot's four
    corners and the other foot's ``other_vertices`` (in their order).
    """
    stance, other = prim.stance, prim.other
    return [
        (np.flatnonzero(phase == p), {stance: (0, 1, 2, 3), other: tuple(c.other_vertices)})
        for p, c in enumerate(prim.contacts)
    ]


def other_anchors(prim: Primitive, phase: np.ndarray) -> np.ndarray:
    """(N x 4 x 3) where each corner of ``prim``'s other sole is held at the samples of phase
    index ``phase`` (its phase's ``other_points``; NaN where the corner is not in contact).
    """
    out = np.full((len(phase), 4, 3), np.nan)
    for (rows, idx), c in zip(primitive_schedule(prim, phase), prim.contacts, strict=True):
        ci = list(idx[prim.other])
        if ci and rows.size:
            out[np.ix_(rows, ci)] = c.other_points
    return out


def primitive_grid(
    prim: Primitive,
    biped: Biped,
    E: PrimitiveRecomputation,
    S: dict[str, np.ndarray],
    dense: bool = True,
) -> Grid:
    """The grid of a primitive's samples ``S`` (stance sole at the origin), recomputed as ``E``."""
    N = E.t.size
    stance, other = prim.stance, prim.other
    groups = primitive_schedule(prim, E.phase)
    anchors = _no_anchors(N)
    anchors[stance][:] = np.column_stack([biped.foot.vertices(stance), np.zeros(4)])
    anchors[other] = other_anchors(prim, E.phase)
    airborne = {
        stance: np.zeros(N, dtype=bool),
        other: np.array([c.airborne for c in prim.contacts])[E.phase],
    }
    in_contact = _schedule_arrays(groups, N)[1]
    feet = (stance, other)
    ground, blocks, planes, swing_plane = None, (), None, None
    pitches = [prim.other_pitch(ip) for ip in range(len(prim.contacts))]
    if any(pitches):  # two planes: each foot's own (the stance sole's is the frame's z = 0)
        planes = {stance: (np.zeros((N, 3)), np.tile(np.eye(3), (N, 1, 1)))}
        o, R = np.zeros((N, 3)), np.tile(np.eye(3), (N, 1, 1))
        for ip, (c, p) in enumerate(zip(prim.contacts, pitches, strict=True)):
            if c.airborne:
                continue  # over the stance sole's plane, and the other one (swing_plane)
            rows = E.phase == ip
            o[rows] = prim.other_sole_origin(ip)
            R[rows] = pitch_rotation(p)
            if p:
                ahead = prim.other_sole_origin(ip)[0] > 0.0  # the plane beyond the crease
                swing_plane = (o[rows][0], R[rows][0], p < 0.0 if ahead else p > 0.0)
        planes[other] = (o, R)
    if prim.terrain is not None:
        profile = prim.terrain
        blocks = tuple(profile_blocks(profile))

        def ground(xy: np.ndarray) -> np.ndarray:
            return profile.height_at(xy[..., 0])

    return Grid(
        "primitive", biped, E, S, groups, feet, anchors, in_contact, airborne, dense, prim,
        ground=ground, blocks=blocks, planes=planes, swing_plane=swing_plane,
    )  # fmt: skip


def walk_grid(
    biped: Biped,
    groups: Schedule,
    E: Recomputation,
    S: dict[str, np.ndarray],
    dense: bool = True,
    ground: Callable[[np.ndarray], np.ndarray] | None = None,
    blocks: tuple[Block, ...] = (),
) -> Grid:
    """The grid of a walk's world-frame samples ``S``, recomputed as ``E``, with its schedule;
    ``ground``: the height of the scene's surfaces under a point (None: the floor z = 0);
    ``blocks``: its solids (:meth:`~wpsynth.walk.scene.Scene.blocks`).
    """
    N = E.t.size
    on, in_contact = _schedule_arrays(groups, N)
    anchors = _no_anchors(N)
    for s in Side:
        for v in range(4):
            edges = np.flatnonzero(np.diff(np.concatenate([[0], on[s][:, v].astype(int), [0]])))
            for a, z in zip(edges[::2], edges[1::2], strict=True):
                anchors[s][a:z, v, :2] = E.vertices[s][a, v, :2]
                xy = E.vertices[s][a, v, :2]
                anchors[s][a:z, v, 2] = 0.0 if ground is None else float(ground(xy[None])[0])
    airborne = {s: ~in_contact[s] for s in Side}
    origin, R = np.zeros((N, 3)), np.tile(np.eye(3), (N, 1, 1))
    for rows, idx in groups:
        if rows.size:  # the stance foot (all four corners) comes first in a group
            stance = next(s for s, vs in idx.items() if len(vs) == 4)
            V = E.vertices[stance][rows[0]]  # corners 0 -> 1 run along the sole's x axis
            c, s_ = (V[1, :2] - V[0, :2]) / np.linalg.norm(V[1, :2] - V[0, :2])
            origin[rows, :2] = V[:, :2].mean(axis=0)
            R[rows] = np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]])
    feet = (Side.LEFT, Side.RIGHT)
    return Grid(
        "walk", biped, E, S, groups, feet, anchors, in_contact, airborne, dense,
        frame=(origin, R), ground=ground, blocks=tuple(blocks),
    )  # fmt: skip
