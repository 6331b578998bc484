"""Boundary-posture flags: canonical, readable names of the statically stable posture classes.

A flag names everything that makes two boundary states equal: which feet are down (always both:
every primitive starts and ends in double support), the relative placement of the feet (forward
separation ``dx`` of the front sole frame over the rear one, and the track width), and where the
weight is (on the front foot, the rear foot, or shared evenly at ``stand``). Lengths are rounded
to 0.1 mm in the string, which is what makes flags canonical per robot.

Examples: ``stand[w=0.1600]``, ``ds[front=right,dx=0.1000,w=0.1600,weight=rear]``.

**Relative pose of the feet** (turning and side steps): a double-support flag names the pose of
the *front* sole frame in the *rear* sole frame, ``(dx, s w, yaw)`` with ``s`` = +1 when the
left foot is in front and -1 when the right one is (the front foot is on its own side, ``w``
away), and ``yaw`` the front foot's rotation about the vertical relative to the rear foot [deg,
rounded to 0.01 deg in the string, written only when it is not zero:
``ds[front=left,dx=0.1000,w=0.1600,yaw=+20.00,weight=rear]``]. So ``dx`` and ``w`` are measured
along and across the rear foot. :func:`relative_pose` is the one definition of that geometry
(the postures are solved to it and the planner places feet by it). ``stand`` has parallel feet.

**Stairs** (issue 26): the front sole frame may stand ``dz`` above the rear one (signed, both
soles flat on horizontal treads), written after ``w`` only when it is not zero:
``ds[front=left,dx=0.2500,w=0.1600,dz=+0.0800,weight=rear]``. Flags of flat ground read and
print as before. A flag names the feet only, not where they stand on their treads: a
primitive that passes a tread edge names its tread length in its specification
(:mod:`wpsynth.model.terrain`), and the planner places the feet on the treads to match.

**Slopes** (issue 26): both soles may stand on one plane pitched by ``slope`` [deg] about the
rear foot's lateral axis (positive: the ground rises along the feet's forward direction),
written last before the weight only when it is not zero:
``ds[front=left,dx=0.1000,w=0.1600,slope=-10.00,weight=rear]``, ``stand[w=0.1600,slope=+5.00]``.
``dx`` and ``w`` are then measured in that plane: in the stance sole frame a posture on a slope
is the flat one, under gravity leaning along the sole
(:func:`~wpsynth.model.terrain.slope_gravity`), so a slope names a different posture and a
primitive on it joins only primitives on the same slope. A sagittal mirror image keeps the
slope; so does a backward posture's form.

**Two planes** (a crease between a floor and a slope): the front sole may stand on another
plane than the rear one, pitched by ``pitch`` [deg] relative to it (about the rear foot's
lateral axis), written after the slope: ``ds[front=left,dx=0.2184,w=0.1600,dz=-0.0156,
pitch=-10.00,weight=rear]`` (the rear sole on level ground, the front one on a 10 deg slope
down). ``dx`` and ``dz`` are then the front sole frame's position in the rear sole frame, and
``slope`` the rear sole's plane; :func:`relative_transform` is the one definition.

**Moving flags** (:class:`MovingFlag`, cyclic gaits, report §4.2.1 and Fig. 4.4) name a join
*while the robot moves*: both feet flat on the floor, one of them unloaded, the joints moving. A
moving flag names the feet (front foot, ``dx``, track width), the cyclic gait it belongs to
(its step length ``L`` and cycle period ``T`` = step + double-support shift) and where in the
cycle the join lies: ``liftoff`` (the rear foot is unloaded and about to roll onto its toe; the
weight is on the front foot) or ``touchdown`` (the front foot has just landed flat, unloaded;
the weight is on the rear foot). Example:
``walk[front=right,dx=0.1000,w=0.1600,L=0.2000,T=0.7400,at=liftoff]``. Its boundary state
(joint positions, velocities, accelerations and the foot wrenches) is solved once per robot
and gait, from the periodic cycle of that gait (:mod:`..synthesis.cycle`), and cached; every
primitive naming the flag starts or ends in exactly that state.
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass
from enum import Enum

import numpy as np

from ..model.robot import Side

RESOLUTION = 1e-4  # [m] lengths in flags are rounded to this
YAW_RESOLUTION = 0.01  # [deg] relative yaws in flags are rounded to this
MAX_YAW = 90.0  # [deg] largest relative yaw of the feet a flag may name
MAX_SLOPE = 45.0  # [deg] a flag's slope is below this


def _dz_field(dz: float) -> str:
    """``dz=+0.0800,`` (rounded to :data:`RESOLUTION`), or nothing for level feet."""
    z = round(dz / RESOLUTION) * RESOLUTION
    return f"dz={z:+.4f}," if abs(z) >= 0.5 * RESOLUTION else ""


def _slope_field(slope: float) -> str:
    """``slope=+10.00,`` (rounded to :data:`YAW_RESOLUTION`), or nothing on level ground."""
    a = round(slope / YAW_RESOLUTION) * YAW_RESOLUTION
    return f"slope={a:+.2f}," if abs(a) >= 0.5 * YAW_RESOLUTION else ""


def _pitch_field(pitch: float) -> str:
    """``pitch=-10.00,`` (rounded to :data:`YAW_RESOLUTION`), or nothing for coplanar soles."""
    a = round(pitch / YAW_RESOLUTION) * YAW_RESOLUTION
    return f"pitch={a:+.2f}," if abs(a) >= 0.5 * YAW_RESOLUTION else ""


def _yaw_field(yaw: float) -> str:
    """``yaw=+20.00,`` (rounded to :data:`YAW_RESOLUTION`), or nothing for parallel feet."""
    y = round(yaw / YAW_RESOLUTION) * YAW_RESOLUTION
    return f"yaw={y:+.2f}," if abs(y) >= 0.5 * YAW_RESOLUTION else ""


class Join(str, Enum):
    """Where in a gait cycle a moving flag lies."""

    LIFTOFF = "liftoff"  # the rear foot unloaded, about to lift; weight on the front foot
    TOUCHDOWN = "touchdown"  # the front foot just landed, unloaded; weight on the rear foot


class Weight(str, Enum):
    """Where the weight rests at a boundary posture."""

    FRONT = "front"
    REAR = "rear"
    BOTH = "both"


@dataclass(frozen=True)
class PostureFlag:
    """A boundary posture class.

    Attributes
    ----------
    track_width: Lateral distance between the two sole frame origins [m].
    front: The foot ahead (None when the feet are side by side, ``dx == 0``).
    dx: Forward distance of the front sole frame ahead of the rear one [m] (>= 0), along the
        rear foot.
    weight: FRONT/REAR (whole weight on that foot, ZMP = FCoM at its sole centre) or BOTH
        (``stand``: weight shared evenly, FCoM midway between the two sole centres).
        On a slope the FCoM is the CoM's projection along gravity onto the sole plane.
    yaw: Rotation of the front sole frame about the vertical relative to the rear one [deg]
        (0: parallel feet; positive: counter-clockwise seen from above).
    dz: Height of the front sole frame above the rear one [m] (signed: > 0 up a stair, < 0
        down; 0 on flat ground, and then not written in the string, so the flags of flat
        ground read as before). Both soles are flat (horizontal treads).
    slope: Pitch [deg] of the one plane both soles stand on (module docstring; 0: level);
        with ``pitch``, of the rear sole's plane.
    pitch: Pitch [deg] of the front sole relative to the rear one (two planes; 0: coplanar).
    """

    track_width: float
    front: Side | None = None
    dx: float = 0.0
    weight: Weight = Weight.BOTH
    yaw: float = 0.0
    dz: float = 0.0
    slope: float = 0.0
    pitch: float = 0.0

    def __post_init__(self) -> None:
        if not np.isfinite(self.yaw) or abs(self.yaw) > MAX_YAW:
            raise ValueError(f"yaw must be within +-{MAX_YAW} deg, got {self.yaw}")
        if self.front is None and self.yaw != 0.0:
            raise ValueError("'stand' has parallel feet (yaw 0)")
        if self.front is None and self.dz != 0.0:
            raise ValueError("'stand' has level feet (dz 0)")
        if self.slope != 0.0 and self.pitch == 0.0 and (self.dz != 0.0 or self.yaw != 0.0):
            raise ValueError("feet on a slope stand parallel on its plane (no dz, no yaw)")
        if self.pitch != 0.0 and (self.front is None or self.yaw != 0.0):
            raise ValueError("feet on two planes stand one behind the other, parallel")
        if not np.isfinite(self.pitch) or abs(self.pitch) >= MAX_SLOPE:
            raise ValueError(f"pitch must be within +-{MAX_SLOPE} deg, got {self.pitch}")
        if not np.isfinite(self.slope) or abs(self.slope) >= MAX_SLOPE:
            raise ValueError(f"slope must be within +-{MAX_SLOPE} deg, got {self.slope}")
        for name in ("track_width", "dx", "dz"):
            val = getattr(self, name)
            if not np.isfinite(val):
                raise ValueError(f"{name} must be finite, got {val}")
        if self.track_width < 0.5 * RESOLUTION:
            raise ValueError(f"track width must be >= {RESOLUTION} m, got {self.track_width}")
        if self.front is not None and self.dx < 0.5 * RESOLUTION:
            raise ValueError(f"dx of a front foot must be >= {RESOLUTION} m, got {self.dx}")
        if self.front is None and (self.dx != 0.0 or self.weight is not Weight.BOTH):
            raise ValueError("feet side by side (no front foot) only as 'stand' with weight both")
        if self.front is not None and (self.dx <= 0.0 or self.weight is Weight.BOTH):
            raise ValueError("a front foot needs dx > 0 and the weight on the front or rear foot")
        if self.track_width <= 0.0:
            raise ValueError("track width must be > 0")

    @property
    def is_stand(self) -> bool:
        """Feet side by side, weight centred."""
        return self.front is None

    @property
    def loaded_side(self) -> Side | None:
        """The foot carrying the whole weight (None at stand)."""
        if self.front is None:
            return None
        return self.front if self.weight is Weight.FRONT else self.front.other

    def __str__(self) -> str:
        w = f"w={self.track_width:.4f}"
        slope = _slope_field(self.slope)
        if self.front is None:
            return f"stand[{w},{slope[:-1]}]" if slope else f"stand[{w}]"
        turn = _yaw_field(self.yaw)
        rise = _dz_field(self.dz)
        pitch = _pitch_field(self.pitch)
        return (
            f"ds[front={self.front.value},dx={self.dx:.4f},{w},{rise}{turn}{slope}{pitch}"
            f"weight={self.weight.value}]"
        )

    @classmethod
    def parse(cls, text: str) -> PostureFlag:
        """Inverse of ``str()``."""
        m = re.fullmatch(r"stand\[w=([0-9.]+)(?:,slope=([+-][0-9.]+))?\]", text)
        if m:
            return cls(track_width=float(m.group(1)), slope=float(m.group(2) or 0.0) + 0.0)
        m = re.fullmatch(
            r"ds\[front=(left|right),dx=([0-9.]+),w=([0-9.]+),(?:dz=([+-][0-9.]+),)?"
            r"(?:yaw=([+-][0-9.]+),)?(?:slope=([+-][0-9.]+),)?(?:pitch=([+-][0-9.]+),)?"
            r"weight=(front|rear)\]",
            text,
        )
        if not m:
            raise ValueError(f"not a posture flag: {text!r}")
        return cls(
            track_width=float(m.group(3)),
            front=Side(m.group(1)),
            dx=float(m.group(2)),
            weight=Weight(m.group(8)),
            yaw=float(m.group(5) or 0.0),
            dz=float(m.group(4) or 0.0) + 0.0,
            slope=float(m.group(6) or 0.0) + 0.0,
            pitch=float(m.group(7) or 0.0) + 0.0,
        )

    def canonical(self) -> PostureFlag:
        """The same flag with lengths rounded as in its string form."""
        return PostureFlag.parse(str(self))

    @classmethod
    def placed(
        cls,
        track_width: float,
        front: Side,
        dx: float,
        weight: Weight,
        yaw: float = 0.0,
        dz: float = 0.0,
        slope: float = 0.0,
        pitch: float = 0.0,
    ) -> PostureFlag:
        """The canonical flag of a posture given with a signed ``dx``: ``front`` is ``dx`` ahead
        of the other foot, so a negative ``dx`` (a backward step's feet) names the other foot as
        the front one, ``-dx`` ahead, and the weight on the same foot. Forward and backward
        primitives thus share their boundary postures: a robot may step back from any posture
        a forward step reaches. Only parallel feet (``yaw == 0``) have a backward form.
        """
        if dx >= 0.0:
            return cls(track_width, front, dx, weight, yaw, dz, slope, pitch).canonical()
        if yaw != 0.0 or dz != 0.0 or pitch != 0.0:
            raise ValueError(f"a backward posture has parallel, level feet, got {yaw}, {dz}")
        other = Weight.REAR if weight is Weight.FRONT else Weight.FRONT
        return cls(track_width, front.other, -dx, other, slope=slope).canonical()


_MOVING_FLAG = re.compile(
    r"walk\[front=(?P<front>left|right),dx=(?P<dx>-?[0-9.]+),w=(?P<track_width>[0-9.]+),"
    r"(?:yaw=(?P<yaw>[+-][0-9.]+),)?"
    r"L=(?P<step_length>-?[0-9.]+),T=(?P<period>[0-9.]+),at=(?P<at>liftoff|touchdown)\]"
)


@dataclass(frozen=True)
class MovingFlag:
    """A join of a cyclic gait while the robot moves (module docstring).

    Attributes
    ----------
    track_width: Lateral distance between the two sole frame origins [m].
    front: The foot that stepped last, ahead in the gait's direction of travel.
    dx: Forward distance of the front sole frame ahead of the rear one [m] (``L / 2``; signed:
        negative in a backward gait, whose front foot is behind the other in its own frame).
    step_length: The gait's step length ``L`` [m] (displacement of a swing sole; < 0 backwards).
    period: The gait's cycle period ``T`` [s] (one step and the shift after it).
    at: Where in the cycle the join lies.
    yaw: Relative yaw of the front foot [deg] (as :class:`PostureFlag`): a join in the middle
        of a turn while walking (its state is the free start of the gait's canonical turn
        closing, see :mod:`..synthesis.cycle`); 0 for the joins of the straight cycles.
    """

    track_width: float
    front: Side
    dx: float
    step_length: float
    period: float
    at: Join
    yaw: float = 0.0

    def __post_init__(self) -> None:
        for name in ("track_width", "dx", "step_length", "period"):
            val = getattr(self, name)
            signed = name in ("dx", "step_length")  # a backward gait's are negative
            if not np.isfinite(val) or (abs(val) if signed else val) < 0.5 * RESOLUTION:
                what = "|value|" if signed else "value"
                raise ValueError(f"{name} must be finite, {what} >= {RESOLUTION}, got {val}")
        if (self.dx < 0) != (self.step_length < 0):
            raise ValueError(f"dx {self.dx} and L {self.step_length} differ in sign")
        if not np.isfinite(self.yaw) or abs(self.yaw) > MAX_YAW:
            raise ValueError(f"yaw must be within +-{MAX_YAW} deg, got {self.yaw}")

    @property
    def is_stand(self) -> bool:
        """A moving flag is never a standing posture."""
        return False

    @property
    def weight(self) -> Weight:
        """Where the weight rests at the join."""
        return Weight.FRONT if self.at is Join.LIFTOFF else Weight.REAR

    @property
    def loaded_side(self) -> Side:
        """The foot carrying the whole weight."""
        return self.front if self.at is Join.LIFTOFF else self.front.other

    @property
    def gait(self) -> str:
        """The gait's name, e.g. ``L0.2000/T0.7400``."""
        return f"L{self.step_length:.4f}/T{self.period:.4f}"

    def __str__(self) -> str:
        return (
            f"walk[front={self.front.value},dx={self.dx:.4f},w={self.track_width:.4f},"
            f"{_yaw_field(self.yaw)}L={self.step_length:.4f},T={self.period:.4f},"
            f"at={self.at.value}]"
        )

    @classmethod
    def parse(cls, text: str) -> MovingFlag:
        """Inverse of ``str()``."""
        m = _MOVING_FLAG.fullmatch(text)
        if not m:
            raise ValueError(f"not a moving flag: {text!r}")
        g = m.groupdict()
        front, at = Side(g.pop("front")), Join(g.pop("at"))
        yaw = float(g.pop("yaw") or 0.0)
        return cls(front=front, at=at, yaw=yaw, **{k: float(v) for k, v in g.items()})

    def canonical(self) -> MovingFlag:
        """The same flag with numbers rounded as in its string form."""
        return MovingFlag.parse(str(self))


Flag = PostureFlag | MovingFlag


@functools.lru_cache(maxsize=4096)
def parse_flag(text: str) -> Flag:
    """A static (``stand[``, ``ds[``) or moving (``walk[``) flag from its string (flags are
    frozen values: one parse per string, cached; planners parse every edge's flags).
    """
    if text.startswith("walk["):
        return MovingFlag.parse(text)
    return PostureFlag.parse(text)


def is_moving(flag: str | Flag) -> bool:
    """Whether ``flag`` names a moving join."""
    return isinstance(flag, MovingFlag) or (isinstance(flag, str) and flag.startswith("walk["))


def relative_pose(flag: Flag, stance: Side) -> tuple[float, float, float]:
    """Pose ``(x, y, yaw)`` [m, m, rad] of the non-stance sole frame in the ``stance`` sole frame
    at ``flag`` (module docstring): the front foot at ``(dx, s w, yaw)`` in the rear foot's
    frame, or the inverse of that when the stance foot is the front foot; side by side at ``stand``.
    """
    other = stance.other
    if flag.front is None:
        return 0.0, other.lateral_sign * flag.track_width, 0.0
    x, y, a = flag.dx, flag.front.lateral_sign * flag.track_width, np.radians(flag.yaw)
    if flag.front is other:
        return float(x), float(y), float(a)
    if getattr(flag, "pitch", 0.0):  # two planes (parallel feet): the sagittal inverse
        return relative_transform(flag, stance)[0], float(-y), 0.0
    c, s = np.cos(a), np.sin(a)  # inverse of (R(a), p): (R(-a), -R(-a) p)
    return float(-(c * x + s * y)), float(s * x - c * y), float(-a)


def relative_height(flag: Flag, stance: Side) -> float:
    """Height [m] of the non-stance sole frame above the ``stance`` one at ``flag`` (``dz`` when
    the non-stance foot is the front one, ``-dz`` when it is the rear one, and along the front
    sole's normal on two planes, :func:`relative_transform`; 0 for a moving flag, whose gaits
    are on flat ground).
    """
    dz = getattr(flag, "dz", 0.0)
    if flag.front is None or dz == 0.0:
        return 0.0
    if flag.front is stance.other:
        return float(dz)
    return float(relative_transform(flag, stance)[1])


def relative_transform(flag: Flag, stance: Side) -> tuple[float, float, float]:
    """``(x, z, pitch)`` [m, m, rad] of the non-stance sole frame in the ``stance`` sole frame
    at a straight ``flag`` (the sagittal part of the pose; its lateral offset is the track
    width's, :func:`relative_pose`): the front sole at ``(dx, dz)`` pitched by ``pitch``
    relative to the rear one (a plane rising ahead has its x axis ``(cos p, 0, sin p)``), or
    its inverse for the rear sole in the front sole's frame.
    """
    if flag.front is None:
        return 0.0, 0.0, 0.0
    dx, dz = flag.dx, getattr(flag, "dz", 0.0)
    p = np.radians(getattr(flag, "pitch", 0.0))
    if flag.front is stance.other:
        return float(dx), float(dz), float(p)
    c, s = np.cos(p), np.sin(p)  # inverse of (R_y(-p), (dx, dz)): (R_y(p), -R_y(p) (dx, dz))
    return float(-(c * dx + s * dz)), float(s * dx - c * dz), float(-p)


def relative_x(flag: Flag, stance: Side) -> float:
    """Forward position [m] of the non-stance foot relative to the ``stance`` foot at ``flag``."""
    return relative_pose(flag, stance)[0]


def is_straight(flag: Flag) -> bool:
    """Parallel feet (no relative yaw)."""
    return flag.yaw == 0.0


def advance(start: str | Flag, end: str | Flag, stance: Side) -> float:
    """Forward displacement [m] of the foot a primitive moves, from its flags: the non-stance
    foot is ``+dx`` ahead of the stance foot when it is the front foot, ``-dx`` when it is the rear
    one, level at ``stand`` (a step of length L: ``L``; a start or stop: ``L/2``; a shift: 0).
    """
    a = parse_flag(start) if isinstance(start, str) else start
    b = parse_flag(end) if isinstance(end, str) else end
    return relative_x(b, stance) - relative_x(a, stance)
