"""Scenes: the 3-D surroundings of a walk, read from a TOML file (issue 26, report §4.2.1: the
planner uses "three dimensional information about (moving) obstacles in the walking trail").

**File format** (lengths in metres, angles in degrees, in the world frame of the walk: the
floor is z = 0, x forward from the start, y to the left)::

    [start]                  # optional: the first standing posture's mid-frame (default 0, 0, 0)
    x = 0.0
    y = 0.0
    yaw = 0.0
    [goal]                   # optional: where to stand at the end (--goal overrides it)
    x = 2.0
    y = 0.0
    yaw = 0.0

    [[box]]                  # a solid box on the floor: a stair step or a platform; its top
    center = [1.0, 0.0]      # is a tread at z = its height
    size = [0.25, 0.8, 0.04] # [m] depth along its own x, width along its own y, height
    yaw = 0.0                # [deg] optional

    [[slope]]                # a ramp: a plane patch rising along its own x by `angle`
    center = [2.0, 0.0]
    size = [1.0, 0.8]        # [m] length along its x, width
    angle = 10.0             # [deg] in (-45, 45); negative goes down along its x
    height = 0.0             # [m] of its centre, optional (default: lower edge on the floor)
    yaw = 0.0

    [[step_over]]            # an obstacle lying in the path that the swing foot steps over
    center = [3.0, 0.0]
    size = [0.06, 0.8, 0.04] # [m] depth, width, height
    yaw = 0.0

    [keep_out]               # regions where no foot may stand: today's obstacle file
    clearance = 0.05         # (wpsynth.walk.obstacles: [[keep_out.rectangle]],
    [[keep_out.rectangle]]   # [[keep_out.disc]])
    center = [1.0, 1.0]
    size = [0.3, 0.3]

**Checks** (one line each, naming the file and the field; nothing is planned or written):
an unknown field; two boxes, step-overs or slopes whose floor footprints overlap; a goal on no
surface (inside a keep-out region or on a step-over obstacle); a box whose tread is shorter than
the robot's foot; a box, step-over or keep-out region that the robot's standing posture at the
start intersects. :func:`unserved` then names what a library lacks for the scene: each box
needs a riser (its height over the box or floor it stands beside), each slope its angle, each
step-over its size, with the nearest the library has. A library of today's flat-ground
primitives serves scenes of keep-out regions only: they are planned like ``--obstacles``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import PlanningError, SpecError
from ..model.fields import check_keys, number, numbers, read_toml, table_array
from ..model.support import polygon_distance
from ..model.terrain import STEP_OVER_CLEARANCE, Block
from .obstacles import Obstacles, Rectangle, parse_obstacles, read_obstacles, write_obstacles

#: [m] footprints closer than this touch (a staircase's boxes stand edge to edge)
TOUCH = 1e-6
#: [m] surfaces whose heights differ by at most this are level (no riser between them)
LEVEL = 1e-3
#: [m] a point this close outside a box's or slope's footprint is still on it (a sole flush
#: with a tread's edge)
FOOTPRINT_TOLERANCE = 1e-6


@dataclass(frozen=True)
class Solid:
    """A box standing on the floor (a stair step, platform or an obstacle to step over).

    Attributes
    ----------
    center: World position of its footprint's centre ``(x, y)`` [m].
    size: Depth along its own x, width along its own y, height [m].
    yaw: Rotation of its x axis from the world x axis [deg].
    """

    center: tuple[float, float]
    size: tuple[float, float, float]
    yaw: float = 0.0

    @property
    def footprint(self) -> Rectangle:
        """Its floor footprint."""
        return Rectangle(self.center, self.size[:2], self.yaw)

    @property
    def height(self) -> float:
        """Height of its top [m]."""
        return self.size[2]


@dataclass(frozen=True)
class Slope:
    """A plane patch rising by ``angle`` along its own x.

    Attributes
    ----------
    center: World position of its centre ``(x, y)`` [m].
    size: Length along its own x and width along its own y (floor projection) [m].
    angle: Inclination [deg] (negative: down along its x).
    height: Height of its centre [m].
    yaw: Rotation of its x axis from the world x axis [deg].
    """

    center: tuple[float, float]
    size: tuple[float, float]
    angle: float
    height: float
    yaw: float = 0.0

    @property
    def footprint(self) -> Rectangle:
        """Its floor projection."""
        return Rectangle(self.center, self.size, self.yaw)

    @property
    def normal(self) -> np.ndarray:
        """Its unit upward normal in the world."""
        a, y = math.radians(self.angle), math.radians(self.yaw)
        return np.array([-math.sin(a) * math.cos(y), -math.sin(a) * math.sin(y), math.cos(a)])


@dataclass(frozen=True)
class Scene:
    """A walk's surroundings (module docstring).

    Attributes
    ----------
    boxes: Stair steps and platforms (their tops are treads).
    slopes: Ramps.
    step_overs: Obstacles the swing foot steps over.
    keep_out: Regions where no foot may stand, with their clearance.
    start: Pose ``(x, y, yaw [deg])`` of the first standing posture's mid-frame.
    goal: Pose to stand at in the end, or None.
    source: The file it was read from.
    """

    boxes: tuple[Solid, ...] = ()
    slopes: tuple[Slope, ...] = ()
    step_overs: tuple[Solid, ...] = ()
    keep_out: Obstacles = field(default_factory=Obstacles)
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    goal: tuple[float, float, float] | None = None
    source: str = ""

    def ground(self, xy: np.ndarray) -> np.ndarray:
        """Height [m] of the ground under each point ``xy`` (..., 2): the highest top of the
        boxes, step-overs and slopes (their plane at the point) whose footprint contains the
        point (within :data:`FOOTPRINT_TOLERANCE`), else 0 (the floor).
        """
        xy = np.asarray(xy, float)
        h = np.zeros(xy.shape[:-1])
        tops = [
            (b.center, b.size[:2], b.yaw, b.height, 0.0) for b in (*self.boxes, *self.step_overs)
        ]
        tops += [
            (s.center, s.size, s.yaw, s.height, math.tan(math.radians(s.angle)))
            for s in self.slopes
        ]
        for centre, size, yaw, top, rise in tops:
            c, sn = math.cos(math.radians(yaw)), math.sin(math.radians(yaw))
            d = xy - np.asarray(centre)
            u = d[..., 0] * c + d[..., 1] * sn
            v = -d[..., 0] * sn + d[..., 1] * c
            inside = (np.abs(u) <= 0.5 * size[0] + FOOTPRINT_TOLERANCE) & (
                np.abs(v) <= 0.5 * size[1] + FOOTPRINT_TOLERANCE
            )
            h = np.where(inside, np.maximum(h, top + rise * u), h)
        return h

    def blocks(self) -> list[Block]:
        """The scene's solids (boxes and step-overs, on the floor) as world-frame blocks, which
        the verifier keeps every foot off above its sole, a step-over by its clearance (slopes
        are surfaces to stand on).
        """
        out = []
        for b in (*self.boxes, *self.step_overs):
            c, s = math.cos(math.radians(b.yaw)), math.sin(math.radians(b.yaw))
            R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
            centre = np.array([*b.center, 0.5 * b.size[2]])
            clear = STEP_OVER_CLEARANCE if b in self.step_overs else 0.0
            out.append(Block(centre, 0.5 * np.asarray(b.size, float), R, clear))
        return out

    @property
    def is_flat(self) -> bool:
        """Only the floor to stand on (keep-out regions at most)."""
        return not (self.boxes or self.slopes or self.step_overs)

    def risers(self) -> list[tuple[str, float]]:
        """The height differences a walk through the scene may climb or descend, each
        ``(where, riser [m])``: every pair of boxes whose footprints touch (a staircase's
        neighbouring steps), and every box over the floor unless a box or slope beside it is at
        most as high (within :data:`LEVEL`: the box is reached from there; a slope is taken at
        its highest point). Differences within :data:`LEVEL` are no riser.
        """
        out = []
        for i, b in enumerate(self.boxes):
            beside = [
                (j, o.height) for j, o in enumerate(self.boxes)
                if j != i and _gap(o.footprint, b.footprint) <= TOUCH
            ]  # fmt: skip
            ramps = [
                s.height + 0.5 * s.size[0] * math.tan(math.radians(abs(s.angle)))
                for s in self.slopes if _gap(s.footprint, b.footprint) <= TOUCH
            ]  # fmt: skip
            for j, h in beside:
                if j > i and abs(h - b.height) > LEVEL:
                    out.append((f"box[{i}]-box[{j}]", round(abs(h - b.height), 4)))
            if not any(h <= b.height + LEVEL for h in [*(h for _, h in beside), *ramps]):
                out.append((f"box[{i}]", round(b.height, 4)))
        return out


def _gap(a: Rectangle, b: Rectangle) -> float:
    """Distance [m] between two rectangles (0 when they overlap or touch)."""
    if a.axis_gap(b.corners()) > TOUCH or b.axis_gap(a.corners()) > TOUCH:
        return max(a.axis_gap(b.corners()), b.axis_gap(a.corners()))
    return float(polygon_distance(a.corners(), b.corners())[0])


def _overlap(a: Rectangle, b: Rectangle) -> bool:
    """Whether two rectangles share interior (touching edges do not)."""
    return max(a.axis_gap(b.corners()), b.axis_gap(a.corners())) < -TOUCH


# -------------------------------------------------------------------------------------------------
# the file
# -------------------------------------------------------------------------------------------------
_TOP = ("start", "goal", "box", "slope", "step_over", "keep_out")


def _only(path: Path, fld: str, table: Any, allowed: Iterable[str]) -> None:
    allowed = tuple(allowed)
    if not isinstance(table, dict):
        raise SpecError(path, fld or "<file>", f"expected a table ({', '.join(allowed)})")
    check_keys(path, table, allowed, fld)


def _pose(path: Path, data: dict, key: str) -> tuple[float, float, float] | None:
    if key not in data:
        return None
    t = data[key]
    _only(path, key, t, ("x", "y", "yaw"))
    x, y = (number(path, f"{key}.{k}", t.get(k, 0.0)) for k in ("x", "y"))
    return x, y, number(path, f"{key}.yaw", t.get("yaw", 0.0), -360.0, 360.0)


def _solids(path: Path, data: dict, key: str) -> tuple[Solid, ...]:
    out = []
    for i, t in enumerate(table_array(path, data, key)):
        fld = f"{key}[{i}]"
        _only(path, fld, t, ("center", "size", "yaw"))
        for k in ("center", "size"):
            if k not in t:
                raise SpecError(path, f"{fld}.{k}", "missing")
        c = numbers(path, f"{fld}.center", t["center"], 2, False)
        s = numbers(path, f"{fld}.size", t["size"], 3, True)
        out.append(Solid(c, s, number(path, f"{fld}.yaw", t.get("yaw", 0.0), -360.0, 360.0)))
    return tuple(out)


def _slopes(path: Path, data: dict) -> tuple[Slope, ...]:
    out = []
    for i, t in enumerate(table_array(path, data, "slope")):
        fld = f"slope[{i}]"
        _only(path, fld, t, ("center", "size", "angle", "height", "yaw"))
        for k in ("center", "size", "angle"):
            if k not in t:
                raise SpecError(path, f"{fld}.{k}", "missing")
        c = numbers(path, f"{fld}.center", t["center"], 2, False)
        s = numbers(path, f"{fld}.size", t["size"], 2, True)
        a = number(path, f"{fld}.angle", t["angle"], -45.0, 45.0)
        if abs(a) >= 45.0:
            raise SpecError(path, f"{fld}.angle", f"{a} is outside the allowed range (-45, 45)")
        rise = 0.5 * s[0] * math.tan(math.radians(abs(a)))  # lower edge on the floor
        h = number(path, f"{fld}.height", t.get("height", rise), 0.0)
        yaw = number(path, f"{fld}.yaw", t.get("yaw", 0.0), -360.0, 360.0)
        out.append(Slope(c, s, a, h, yaw))
    return tuple(out)


def parse_scene(data: dict, path: str | Path = "<scene>") -> Scene:
    """Type-check the parsed TOML of a scene file and check it on its own (module docstring:
    unknown fields, overlapping footprints, a goal on no surface).
    """
    path = Path(path)
    _only(path, "", data, _TOP)
    keep = data.get("keep_out", {})
    _only(path, "keep_out", keep, ("clearance", "rectangle", "disc"))
    try:
        keep_out = parse_obstacles(keep, path)
    except SpecError as exc:  # its fields are the scene's keep_out.<field>
        raise SpecError(path, f"keep_out.{exc.field}", exc.why) from None
    scene = Scene(
        boxes=_solids(path, data, "box"),
        slopes=_slopes(path, data),
        step_overs=_solids(path, data, "step_over"),
        keep_out=keep_out,
        start=_pose(path, data, "start") or (0.0, 0.0, 0.0),
        goal=_pose(path, data, "goal"),
        source=str(path),
    )
    _no_overlap(path, scene)
    if scene.goal is not None:
        _on_a_surface(path, "goal", scene, scene.goal)
    return scene


def load_scene(path: str | Path) -> Scene:
    """Read and check a scene file (module docstring); errors are one-line :class:`SpecError`."""
    return parse_scene(read_toml(path, "scene file"), path)


def _named_footprints(scene: Scene) -> list[tuple[str, Rectangle]]:
    return (
        [(f"box[{i}]", b.footprint) for i, b in enumerate(scene.boxes)]
        + [(f"slope[{i}]", s.footprint) for i, s in enumerate(scene.slopes)]
        + [(f"step_over[{i}]", s.footprint) for i, s in enumerate(scene.step_overs)]
    )


def _no_overlap(path: Path, scene: Scene) -> None:
    shapes = _named_footprints(scene)
    for i, (na, a) in enumerate(shapes):
        for nb, b in shapes[i + 1 :]:
            if _overlap(a, b):
                raise SpecError(
                    path, nb, f"overlaps {na}: boxes, slopes and step-overs stand side by side"
                )


def _on_a_surface(path: Path, key: str, scene: Scene, pose: tuple[float, float, float]) -> None:
    """A pose's mid-frame stands on the floor, a tread or a slope: not in a keep-out region,
    not on an obstacle to step over.
    """
    p = np.array([pose[:2]])
    for i, s in enumerate(scene.step_overs):
        if _inside(s.footprint, p):
            where = f"on step_over[{i}]"
            raise SpecError(path, key, f"({pose[0]}, {pose[1]}) is on no surface: {where}")
    for sh in scene.keep_out.shapes:
        if float(np.asarray(sh.point_distance(p))[0]) <= 0.0:
            where = scene.keep_out.describe(sh)
            raise SpecError(
                path, key, f"({pose[0]}, {pose[1]}) is on no surface: inside keep_out.{where}"
            )


def _inside(r: Rectangle, points: np.ndarray) -> bool:
    return bool(np.all(np.asarray(r.point_distance(points)) <= 0.0))


# -------------------------------------------------------------------------------------------------
# against a robot and a library
# -------------------------------------------------------------------------------------------------
def check_for_robot(scene: Scene, foot, track_width: float) -> None:
    """The scene's checks that need the robot (module docstring): every tread at least a foot
    deep, and the standing posture at the start clear of every box, step-over and keep-out.
    ``foot``: the robot's :class:`~..model.robot.FootGeometry`.
    """
    from ..model.robot import Side

    path = Path(scene.source or "<scene>")
    for i, b in enumerate(scene.boxes):
        if b.size[0] < foot.length:
            raise SpecError(
                path, f"box[{i}].size[0]",
                f"its tread is {b.size[0]} m deep, shorter than the foot ({foot.length:.3f} m)",
            )  # fmt: skip
    x, y, yaw = scene.start
    c, s = math.cos(math.radians(yaw)), math.sin(math.radians(yaw))
    for side in Side:
        oy = side.lateral_sign * 0.5 * track_width
        sole = foot.vertices(side) @ np.array([[c, s], [-s, c]]) + [x - s * oy, y + c * oy]
        for name, r in _named_footprints(scene):
            # a slope is stood on; a box or step-over must not be under the sole
            if not name.startswith("slope") and Obstacles(0.0, (r,)).blocking(sole) is not None:
                raise SpecError(
                    path, name, f"intersects the {side.value} sole of the standing posture at "
                    f"the start ({x}, {y}, {yaw} deg)",
                )  # fmt: skip
        hit = scene.keep_out.blocking(sole)
        if hit is not None:
            raise SpecError(
                path, f"keep_out.{scene.keep_out.describe(hit)}",
                f"is within the clearance of the {side.value} sole at the start",
            )  # fmt: skip


@dataclass(frozen=True)
class Terrain:
    """What a library can walk on besides the floor, from its flags: risers [m], slope angles
    [deg] and step-over sizes (height, depth) [m]: the risers from its stair primitives
    (:func:`.stairs.stair_terrain`), the slopes from its slope primitives (their flags,
    unsigned: a slope is walked up or down), the step-overs from its steps over a box.
    ``slope_transitions``: whether it can step from the floor onto a slope and off it (feet on
    two planes); no library can yet, so a scene's ramp is refused even where the library walks
    its angle.
    """

    risers: tuple[float, ...] = ()
    slopes: tuple[float, ...] = ()
    step_overs: tuple[tuple[float, float], ...] = ()
    slope_transitions: bool = False


#: What the libraries of this format walk on: the floor only (no flag names a height
#: difference, a slope or an obstacle yet, so a library's terrain cannot be anything else).
FLAT_GROUND = Terrain()


def _nearest(have: Iterable[float], want: float, unit: str, fmt: str = ".3f") -> str:
    have = sorted(have)
    if not have:
        return "none"
    best = min(have, key=lambda h: abs(h - want))
    return f"{best:{fmt}} {unit} (has {', '.join(f'{h:{fmt}}' for h in have)})"


def unserved(scene: Scene, terrain: Terrain) -> str | None:
    """One line naming the first scene element the library cannot walk on, what it needs and
    the nearest the library has; None when the library serves the whole scene.
    """
    tol = 5e-4
    for name, h in scene.risers():
        if not any(abs(r - h) <= tol for r in terrain.risers):
            return (
                f"{name} needs stair primitives for a {h:.3f} m riser; the library's nearest "
                f"riser: {_nearest(terrain.risers, h, 'm')} (a flat-ground library: build the "
                "terrain family)"
            )
    for i, s in enumerate(scene.slopes):
        if not any(abs(a - abs(s.angle)) <= 0.05 for a in terrain.slopes):
            return (
                f"slope[{i}] needs slope primitives for {abs(s.angle):.1f} deg; the library's "
                f"nearest slope: {_nearest(terrain.slopes, abs(s.angle), 'deg', '.1f')}"
            )
        if not terrain.slope_transitions:
            return (
                f"slope[{i}] is a ramp between floors: the library walks {abs(s.angle):.1f} deg "
                "slopes from standing to standing (plan --slope) but has no transitions between "
                "the floor and a slope (feet on two planes) yet"
            )
    for i, s in enumerate(scene.step_overs):
        want = (s.height, s.size[0])
        if not any(h >= want[0] - tol and d >= want[1] - tol for h, d in terrain.step_overs):
            have = ", ".join(f"{h:.3f} x {d:.3f} m" for h, d in terrain.step_overs) or "none"
            return (
                f"step_over[{i}] needs a step over {want[0]:.3f} x {want[1]:.3f} m (height x "
                f"depth); the library steps over: {have}"
            )
    return None


def serve(scene: Scene, foot, track_width: float, terrain: Terrain = FLAT_GROUND) -> None:
    """Check ``scene`` for the robot and a library that walks on ``terrain``: a SpecError for a
    scene that is wrong for the robot, a PlanningError naming what the library lacks.
    """
    check_for_robot(scene, foot, track_width)
    if scene.goal is not None:  # the file's, or the --goal that overrides it
        _on_a_surface(Path(scene.source or "<scene>"), "goal", scene, scene.goal)
    why = unserved(scene, terrain)
    if why is not None:
        raise PlanningError(f"{scene.source}: {why}")


# -------------------------------------------------------------------------------------------------
# in a walk file: /walks/<name>/scene
# -------------------------------------------------------------------------------------------------
#: the columns of the stored tables (docs/format.md, "Walk files")
SOLID_COLUMNS = "x y depth width height yaw"
SLOPE_COLUMNS = "x y length width angle height yaw"


def write_scene(group, scene: Scene) -> None:
    """Store ``scene`` as ``group/scene``: attributes ``source``, ``start`` (x, y, yaw [m, m,
    deg]) and ``goal`` (absent without one); datasets ``boxes`` and ``step_overs`` (N x 6:
    :data:`SOLID_COLUMNS`, m and deg), ``slopes`` (N x 7: :data:`SLOPE_COLUMNS`) and the
    keep-out regions as ``scene/obstacles`` (the obstacle group of a goal walk). A reader
    without wpsynth rebuilds the geometry from these rows alone.
    """
    g = group.create_group("scene")
    g.attrs["source"] = scene.source
    g.attrs["start"] = np.array(scene.start, float)
    if scene.goal is not None:
        g.attrs["goal"] = np.array(scene.goal, float)
    for key, rows, cols in (
        ("boxes", [[*b.center, *b.size, b.yaw] for b in scene.boxes], SOLID_COLUMNS),
        ("step_overs", [[*b.center, *b.size, b.yaw] for b in scene.step_overs], SOLID_COLUMNS),
        ("slopes", [[*s.center, *s.size, s.angle, s.height, s.yaw] for s in scene.slopes],
         SLOPE_COLUMNS),
    ):  # fmt: skip
        d = g.create_dataset(key, data=np.array(rows, float).reshape(-1, len(cols.split())))
        d.attrs["columns"] = cols
        d.attrs["units"] = "m; angle and yaw in deg"
    write_obstacles(g, scene.keep_out)


def read_scene(group) -> Scene | None:
    """The scene stored under ``group/scene`` (None when the walk has none)."""
    if "scene" not in group:
        return None
    g = group["scene"]
    solid = [
        tuple(Solid((a, b), (c, d, e), f) for a, b, c, d, e, f in np.asarray(g[k][()]).tolist())
        for k in ("boxes", "step_overs")
    ]
    slopes = tuple(
        Slope((a, b), (c, d), e, h, y)
        for a, b, c, d, e, h, y in np.asarray(g["slopes"][()]).tolist()
    )
    goal = tuple(float(v) for v in g.attrs["goal"]) if "goal" in g.attrs else None
    return Scene(
        boxes=solid[0], slopes=slopes, step_overs=solid[1],
        keep_out=Obstacles() if (keep := read_obstacles(g)) is None else keep,
        start=tuple(float(v) for v in g.attrs["start"]), goal=goal,
        source=str(g.attrs.get("source", "")),
    )  # fmt: skip
