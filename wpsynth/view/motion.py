"""What a viewer or an exporter shows of a stored motion: a primitive or a walk of a wpsynth file,
with its samples, footprints and the support polygon of every phase, in one world frame.

A primitive is shown in its own world frame (its stance sole frame, ``docs/format.md``), a walk in
the walk's world frame. The samples are those of the file, unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import ViewError
from ..library.database import open_database
from ..model.robot import Biped, Side, load_robot, load_robot_from_hdf5
from ..model.support import convex_hull
from ..motion.primitive import Primitive
from ..replay.plotting import configuration_of, support_polygons
from ..walk.walk_file import load_walk, read_walk, read_walk_scene, read_walk_slope, walk_names


@dataclass(frozen=True)
class Footprint:
    """A foot standing on the floor during ``[t_from, t_to]``.

    Attributes
    ----------
    side: The foot.
    corners: World positions (4 x 3) of its sole corners, in the order of
        :meth:`~wpsynth.model.robot.FootGeometry.vertices` [m].
    t_from, t_to: When it stands there [s].
    """

    side: Side
    corners: np.ndarray
    t_from: float
    t_to: float


@dataclass(frozen=True)
class SupportPhase:
    """The support polygon (world x, y, counter-clockwise, k x 2 [m]) of one phase."""

    name: str
    t_from: float
    t_to: float
    polygon: np.ndarray


@dataclass
class Motion:
    """A primitive or a walk ready to be shown (see the module docstring)."""

    path: Path
    kind: str  # "primitive" or "walk"
    name: str
    biped: Biped
    samples: dict[str, np.ndarray]
    footprints: list[Footprint]
    phases: list[SupportPhase]
    scene: Any = None  # the wpsynth.walk.scene.Scene a walk was planned through, if any
    #: [deg] the slope it stands on: its samples are in the slope's plane, which the page
    #: turns by this about y so that gravity points down (0: level ground)
    slope: float = 0.0

    @property
    def t(self) -> np.ndarray:
        """Sample times [s]."""
        return np.asarray(self.samples["t"], float)

    @property
    def duration(self) -> float:
        """Duration [s]."""
        return float(self.t[-1] - self.t[0])

    def configuration(self, i: int) -> np.ndarray:
        """Pinocchio configuration ``[base position, quaternion x y z w, joints]`` of sample i."""
        return configuration_of(self.samples, i)


def motion_names(path: str | Path) -> dict[str, list[str]]:
    """``{"primitives": [...], "walks": [...]}``: what a file holds that can be shown."""
    with open_database(path) as db:
        prims = db.names()
    return {"primitives": prims, "walks": walk_names(path)}


def _corners(biped: Biped, side: Side, M: pin.SE3) -> np.ndarray:
    return np.array([M.act(np.array([x, y, 0.0])) for x, y in biped.foot.vertices(side)])


def _primitive_footprints(biped: Biped, prim: Primitive, samples: dict) -> list[Footprint]:
    """The stance foot for the whole primitive; the other foot where it starts, until it lifts
    off, and where it ends, from its touch-down (once if it never lifts off).
    """
    T = float(prim.duration)
    out = [Footprint(prim.stance, _corners(biped, prim.stance, pin.SE3.Identity()), 0.0, T)]
    other = prim.stance.other
    model, data = biped.model, biped.model.createData()
    air = [k for k, c in enumerate(prim.contacts) if c.airborne]
    if air:
        spans = [(0, 0.0, prim.phase_times[air[0]]), (-1, prim.phase_times[air[-1] + 1], T)]
    else:
        spans = [(0, 0.0, T)]
    for i, a, b in spans:
        pin.framesForwardKinematics(model, data, configuration_of(samples, i))
        oMs = data.oMf[biped.sole_frame_ids[other]]
        out.append(Footprint(other, _corners(biped, other, oMs), float(a), float(b)))
    return out


def _load_primitive(path: Path, name: str) -> Motion:
    with open_database(path) as db:
        prim = db.primitive(name)
        samples = db.samples(name)
    biped = load_robot_from_hdf5(path)
    phases = [
        SupportPhase(n, float(prim.phase_times[k]), float(prim.phase_times[k + 1]), poly.vertices)
        for k, (n, poly) in enumerate(
            zip(prim.phase_names, support_polygons(prim, biped), strict=True)
        )
    ]
    return Motion(
        path, "primitive", name, biped, samples, _primitive_footprints(biped, prim, samples),
        phases, slope=prim.slope,
    )  # fmt: skip


def _load_walk(path: Path, name: str) -> Motion:
    gf = read_walk(path, name)
    walk = load_walk(path, name)
    biped = walk.biped
    fs = gf.footsteps
    footprints = []
    for side, p, yaw, a, b in zip(
        fs["side"], fs["position"], fs["yaw"], fs["t_from"], fs["t_to"], strict=True
    ):
        M = pin.SE3(pin.utils.rotate("z", float(yaw)), np.asarray(p, float))
        footprints.append(
            Footprint(Side(str(side)), _corners(biped, Side(str(side)), M), float(a), float(b))
        )
    phases = []
    for sgm in walk.segments:
        prim = sgm.primitive
        R, o = sgm.placement.rotation[:2, :2], sgm.placement.translation[:2]
        for k, (n, poly) in enumerate(
            zip(prim.phase_names, support_polygons(prim, biped), strict=True)
        ):
            phases.append(
                SupportPhase(
                    f"{prim.name}:{n}",
                    sgm.t0 + float(prim.phase_times[k]),
                    sgm.t0 + float(prim.phase_times[k + 1]),
                    poly.vertices @ R.T + o,
                )
            )
    scene = read_walk_scene(path, name)
    slope = read_walk_slope(path, name)
    return Motion(path, "walk", gf.name, biped, gf.samples, footprints, phases, scene, slope)


def posture_motion(robot_file: str | Path, seconds: float = 1.0) -> Motion:
    """The nominal posture of a robot file, standing still for ``seconds`` (``wpsynth view
    problems/<robot>/robot.toml``: what ``wpsynth robot init`` chose, in 3-D): the left sole on
    the floor at the origin as in the robot summary, both footprints, the double-support polygon,
    and the CoM with its floor projection (the ZMP of a posture at rest).
    """
    biped = load_robot(robot_file)
    q = biped.standing_base_on_soles(biped.nominal_joints)
    com = np.asarray(pin.centerOfMass(biped.model, biped.model.createData(), q), float)
    corners = {s: _corners(biped, s, biped.sole_placement(q, s)) for s in Side}
    t = np.array([0.0, float(seconds)])
    samples = {
        "t": t,
        "base_position": np.tile(q[:3], (2, 1)),
        "base_quaternion": np.tile(q[3:7], (2, 1)),
        "joint_position": np.tile(q[7:], (2, 1)),
        "com": np.tile(com, (2, 1)),
        "zmp": np.tile(com[:2], (2, 1)),
    }
    prints = [Footprint(s, c, 0.0, float(seconds)) for s, c in corners.items()]
    hull = convex_hull(np.vstack([c[:, :2] for c in corners.values()]))
    phases = [SupportPhase("double support", 0.0, float(seconds), hull.vertices)]
    return Motion(Path(robot_file), "posture", "nominal", biped, samples, prints, phases)


def load_motion(path: str | Path, name: str | None = None) -> Motion:
    """The walk or primitive ``name`` of a wpsynth file; without a name, the file's only walk,
    else its first primitive; for a robot file (``.toml``), its nominal posture. An unknown
    name is a :class:`ViewError` listing what there is.
    """
    path = Path(path)
    if path.suffix == ".toml":  # a robot file: its nominal posture
        return posture_motion(path)
    have = motion_names(path)
    if name is None:
        if have["walks"]:
            name = have["walks"][0]
        elif have["primitives"]:
            name = have["primitives"][0]
        else:
            raise ViewError(f"{path}: holds no primitive and no walk to show")
    if name in have["walks"]:
        return _load_walk(path, name)
    if name in have["primitives"]:
        return _load_primitive(path, name)
    listed = ", ".join(have["walks"] + have["primitives"]) or "nothing"
    raise ViewError(f"{path}: no primitive or walk {name!r} (have: {listed})")
