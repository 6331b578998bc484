"""The geometry fields of a specification file, read and checked against its kind: turning
and side steps (``from_yaw``, ``to_yaw``, ``to_track_width``, ``yaw``) and stairs (``tread``,
``from_rise``, ``to_rise``, ``rise``). :func:`.spec.spec_from_data` calls them; each error
names the file and the field.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import SpecError
from ..motion.primitive import PrimitiveKind
from .spec_fields import SPEC_FIELDS

__all__ = ["read_crease", "read_slope", "read_stairs", "read_step_over", "read_turning"]


def read_turning(
    path: Path, data: dict, kind: PrimitiveKind, moving: bool, track: float
) -> tuple[float, float, float | None]:
    """The turning fields (``from_yaw``/``to_yaw``/``to_track_width`` of a static step or
    transition, ``yaw`` of a static ZMP shift), validated; yaws in degrees.
    """
    steps = (PrimitiveKind.STEP, PrimitiveKind.TRANSITION)
    for key in ("from_yaw", "to_yaw", "to_track_width", "yaw"):
        if key not in data:
            continue
        ok = kind is PrimitiveKind.ZMP_SHIFT if key == "yaw" else kind in steps
        if moving:  # a turn while walking: a moving transition (lift-off to lift-off), or a
            # stop from a turned lift-off join
            ok = (kind is PrimitiveKind.TRANSITION and key in ("from_yaw", "to_yaw")) or (
                kind is PrimitiveKind.STOP and key == "from_yaw"
                and data.get("join", "liftoff") == "liftoff"
            )  # fmt: skip
        if not ok:
            whose = (
                "a static ZMP shift" if key == "yaw"
                else "a static step or transition" if key == "to_track_width"
                else "a step or transition, or a moving stop from lift-off" if key == "from_yaw"
                else "a step or transition"
            )  # fmt: skip
            raise SpecError(path, key, f"only {whose} names it (kind {kind.value!r})")
    F = SPEC_FIELDS
    if kind is PrimitiveKind.ZMP_SHIFT and not moving:
        yaw = F["yaw"].read(path, data) + 0.0  # no -0.0
        return yaw, yaw, None
    a = F["from_yaw"].read(path, data) + 0.0
    b = F["to_yaw"].read(path, data) + 0.0
    if moving and a and b:
        raise SpecError(
            path, "to_yaw", "a moving turn opens (from_yaw 0) or closes (to_yaw 0), not both"
        )
    w1 = F["to_track_width"].read(path, data)
    return a, b, (None if w1 == track else w1)


def read_stairs(
    path: Path, data: dict, kind: PrimitiveKind, moving: bool, L0: float, L1: float | None
) -> tuple[float | None, float, float]:
    """``tread`` and the rises of a stair primitive (a static step, transition or ZMP shift),
    validated against the step lengths: where the feet are at different heights they stand one
    tread apart (``L / 2 == tread``), each centred on its tread (:mod:`wpsynth.model.terrain`).
    """
    F = SPEC_FIELDS
    keys = [k for k in ("tread", "rise", "from_rise", "to_rise") if k in data]
    if not keys:
        return None, 0.0, 0.0
    steps = (PrimitiveKind.STEP, PrimitiveKind.TRANSITION)
    if moving or kind not in steps + (PrimitiveKind.ZMP_SHIFT,):
        raise SpecError(path, keys[0], "only a static step, transition or ZMP shift climbs stairs")
    wrong = ("from_rise", "to_rise") if kind is PrimitiveKind.ZMP_SHIFT else ("rise",)
    for key in wrong:
        if key in data:
            raise SpecError(
                path, key, f"conflicts with kind {kind.value!r} (not one of its fields)"
            )
    if "tread" not in data:
        raise SpecError(path, keys[0], "a stair primitive names its tread length (tread = ...)")
    tread = F["tread"].read(path, data)
    if kind is PrimitiveKind.ZMP_SHIFT:
        a = b = F["rise"].read(path, data) + 0.0
    else:
        a, b = F["from_rise"].read(path, data) + 0.0, F["to_rise"].read(path, data) + 0.0
    if a == 0.0 and b == 0.0:
        raise SpecError(path, keys[0], "a stair primitive has a rise at one end at least")
    L1 = L0 if L1 is None else L1
    for key, rise, length in (("from_rise", a, L0), ("to_rise", b, L1)):
        if rise != 0.0 and abs(length / 2.0 - tread) > 1e-9:
            lkey = "step_length" if L1 == L0 else key.replace("rise", "step_length")
            raise SpecError(
                path, lkey,
                f"{length} m: where the feet stand on two treads ({key} = {rise}) they are one "
                f"tread apart, step length = 2 x tread = {2 * tread} m",
            )  # fmt: skip
    if L0 < 0 or L1 < 0:
        raise SpecError(path, "tread", "stairs are climbed and descended forwards")
    if a * b < 0:
        raise SpecError(path, "to_rise", "a stair step goes up or down, not both")
    return tread, a, b


STEP_OVER_KEYS = ("step_over_x", "step_over_depth", "step_over_height")


def read_step_over(
    path: Path, data: dict, kind: PrimitiveKind, moving: bool, L: float, tread: float | None
) -> tuple[float, float, float] | None:
    """``(x, depth, height)`` of the box a static step steps over (all three fields or none),
    validated against the step: forward, on flat ground, the box between the stance foot and
    the swing's start (``x < 0``) or landing (``x > 0``). Whether the soles clear it depends on
    the robot's feet; the NLP checks that (:func:`~.stairs.terrain_profile`).
    """
    given = [k for k in STEP_OVER_KEYS if k in data]
    if not given:
        return None
    missing = [k for k in STEP_OVER_KEYS if k not in data]
    if missing:
        raise SpecError(path, missing[0], f"a step over a box names all of {STEP_OVER_KEYS}")
    if moving or kind is not PrimitiveKind.STEP:
        raise SpecError(path, given[0], "only a static step steps over a box")
    if tread is not None:
        raise SpecError(path, given[0], "a step over a box is on flat ground (no tread)")
    if L <= 0:
        raise SpecError(path, "step_length", f"{L} m: a step over a box walks forwards")
    x, depth, height = (SPEC_FIELDS[k].read(path, data) + 0.0 for k in STEP_OVER_KEYS)
    if depth <= 0 or height <= 0:
        key = "step_over_depth" if depth <= 0 else "step_over_height"
        raise SpecError(path, key, "the box has a positive depth and height")
    if not 0.0 < abs(x) < L / 2.0:
        raise SpecError(
            path, "step_over_x",
            f"{x} m: the box lies between the stance foot and the swing's start (x < 0) or "
            f"landing (x > 0), 0 < |x| < step_length / 2 = {L / 2.0} m",
        )  # fmt: skip
    return x, depth, height


def read_slope(
    path: Path,
    data: dict,
    kind: PrimitiveKind,
    moving: bool,
    tread: float | None,
    step_over: tuple | None,
) -> float:
    """``slope`` [deg] of a static primitive whose soles both stand on one plane pitched by it
    (:mod:`wpsynth.motion.flags`): any static kind, straight (no yaw, no side step), not on
    stairs or over a box. 0 when absent.
    """
    if "slope" not in data:
        return 0.0
    slope = SPEC_FIELDS["slope"].read(path, data) + 0.0
    if moving:
        raise SpecError(path, "slope", "only a static primitive stands on a slope")
    if tread is not None or step_over is not None:
        raise SpecError(path, "slope", "a slope is one plane: no tread, no box stepped over")
    _parallel(path, data, "on a slope")
    return slope


def _parallel(path: Path, data: dict, where: str) -> None:
    """Feet that stand parallel at one track width (on a slope, across a crease): no yaw, no
    side step, else a :class:`~..errors.SpecError` naming the field.
    """
    for key in ("from_yaw", "to_yaw", "yaw"):
        if data.get(key, 0.0) != 0.0:
            raise SpecError(path, key, f"feet {where} stand parallel (no yaw)")
    if "to_track_width" in data and data["to_track_width"] != data.get("track_width"):
        raise SpecError(path, "to_track_width", f"feet {where} keep their track width")


CREASE_KEYS = ("crease", "pitch", "from_pitch", "to_pitch")


def read_crease(
    path: Path,
    data: dict,
    kind: PrimitiveKind,
    moving: bool,
    tread: float | None,
    step_over: tuple | None,
) -> tuple[float | None, float, float]:
    """``(crease, from_pitch, to_pitch)`` of a static primitive at a crease between two planes
    (:mod:`wpsynth.motion.flags`, "Two planes"): a ZMP shift across it (``pitch``), an entry
    transition onto it (``to_pitch``) or an exit off it (``from_pitch``), forward, with the
    crease ``crease`` ahead of the rear sole frame. ``(None, 0, 0)`` when absent.
    """
    given = [k for k in CREASE_KEYS if k in data]
    if not given:
        return None, 0.0, 0.0
    if moving or kind not in (PrimitiveKind.TRANSITION, PrimitiveKind.ZMP_SHIFT):
        raise SpecError(path, given[0], "only a static transition or ZMP shift is at a crease")
    if tread is not None or step_over is not None:
        raise SpecError(path, given[0], "a crease joins two planes: no tread, no box")
    if "crease" not in data:
        raise SpecError(path, given[0], "a primitive at a crease names it (crease = ...)")
    wrong = ("from_pitch", "to_pitch") if kind is PrimitiveKind.ZMP_SHIFT else ("pitch",)
    for key in wrong:
        if key in data:
            raise SpecError(
                path, key, f"conflicts with kind {kind.value!r} (not one of its fields)"
            )
    _parallel(path, data, "across a crease")
    F = SPEC_FIELDS
    crease = F["crease"].read(path, data)
    if kind is PrimitiveKind.ZMP_SHIFT:
        a = b = F["pitch"].read(path, data) + 0.0
        if a == 0.0:
            raise SpecError(path, "pitch", "a ZMP shift at a crease has its front sole pitched")
    else:
        a, b = F["from_pitch"].read(path, data) + 0.0, F["to_pitch"].read(path, data) + 0.0
        if (a == 0.0) == (b == 0.0):
            raise SpecError(
                path, "to_pitch",
                "a transition at a crease steps onto it (to_pitch) or off it (from_pitch)",
            )  # fmt: skip
    for key in ("step_length", "from_step_length", "to_step_length"):
        if key in data and F[key].read(path, data) <= 0:
            raise SpecError(path, key, "a crease is crossed walking forwards")
    return crease, a, b
