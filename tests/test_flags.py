"""Tests of wpsynth.motion.flags: string form, parsing, canonical rounding and invalid flags."""

from __future__ import annotations

import numpy as np
import pytest

from wpsynth.model.robot import Side
from wpsynth.motion.flags import PostureFlag, Weight


def test_string_forms() -> None:
    assert str(PostureFlag(0.16)) == "stand[w=0.1600]"
    f = PostureFlag(0.16, Side.RIGHT, 0.1, Weight.REAR)
    assert str(f) == "ds[front=right,dx=0.1000,w=0.1600,weight=rear]"
    f = PostureFlag(0.17, Side.LEFT, 0.25, Weight.FRONT)
    assert str(f) == "ds[front=left,dx=0.2500,w=0.1700,weight=front]"


def test_properties() -> None:
    stand = PostureFlag(0.16)
    assert stand.is_stand and stand.loaded_side is None and stand.weight is Weight.BOTH
    cases = {
        (Side.LEFT, Weight.FRONT): Side.LEFT,
        (Side.LEFT, Weight.REAR): Side.RIGHT,
        (Side.RIGHT, Weight.FRONT): Side.RIGHT,
        (Side.RIGHT, Weight.REAR): Side.LEFT,
    }
    for (front, weight), loaded in cases.items():
        f = PostureFlag(0.16, front, 0.1, weight)
        assert not f.is_stand and f.loaded_side is loaded, f"{front=} {weight=} {f.loaded_side=}"


@pytest.mark.parametrize(
    "flag",
    [
        PostureFlag(0.16),
        PostureFlag(0.17),
        PostureFlag(1.2345),
        PostureFlag(0.16, Side.LEFT, 0.1, Weight.REAR),
        PostureFlag(0.16, Side.RIGHT, 0.1, Weight.FRONT),
        PostureFlag(0.2, Side.LEFT, 0.0001, Weight.FRONT),
        PostureFlag(0.2, Side.RIGHT, 1.5, Weight.REAR),
    ],
    ids=str,
)
def test_round_trip_of_canonical_flags(flag: PostureFlag) -> None:
    text = str(flag)
    back = PostureFlag.parse(text)
    assert back == flag, f"{text=} {back=} {flag=}"
    assert str(back) == text
    assert hash(back) == hash(flag)
    assert flag.canonical() == flag


def test_round_trip_random() -> None:
    rng = np.random.default_rng(0)
    for _ in range(500):
        tw = float(rng.uniform(0.05, 0.5))
        if rng.random() < 0.3:
            f = PostureFlag(tw)
        else:
            f = PostureFlag(
                tw,
                Side(rng.choice(["left", "right"])),
                float(rng.uniform(0.001, 0.6)),
                Weight(rng.choice(["front", "rear"])),
            )
        c = f.canonical()
        text = str(f)
        assert str(c) == text, f"{f=} {c=}"
        assert PostureFlag.parse(text) == c, f"{text=}"
        assert c.canonical() == c, f"canonical() not idempotent: {c=}"
        # rounded to 0.1 mm
        assert abs(c.track_width - tw) <= 0.5e-4 + 1e-15, f"{tw=} {c.track_width=}"
        assert abs(c.dx - f.dx) <= 0.5e-4 + 1e-15, f"{f.dx=} {c.dx=}"
        assert c.front is f.front and c.weight is f.weight


def test_canonical_rounding() -> None:
    assert PostureFlag(0.1699997520326203).canonical() == PostureFlag(0.17)
    assert PostureFlag(0.16004).canonical() == PostureFlag(0.16)
    assert PostureFlag(0.16006).canonical() == PostureFlag(0.1601)
    a = PostureFlag(0.16, Side.LEFT, 0.10004, Weight.REAR).canonical()
    b = PostureFlag(0.160049, Side.LEFT, 0.09996, Weight.REAR).canonical()
    assert a == b == PostureFlag(0.16, Side.LEFT, 0.1, Weight.REAR), f"{a=} {b=}"
    assert hash(a) == hash(b)
    c = PostureFlag(0.16, Side.LEFT, 0.10006, Weight.REAR).canonical()
    assert c.dx == 0.1001 and c != a, f"{c=}"
    # distinct flags stay distinct
    assert PostureFlag(0.16, Side.LEFT, 0.1, Weight.REAR) != PostureFlag(
        0.16, Side.RIGHT, 0.1, Weight.REAR
    )
    assert PostureFlag(0.16, Side.LEFT, 0.1, Weight.REAR) != PostureFlag(
        0.16, Side.LEFT, 0.1, Weight.FRONT
    )


def test_parse_accepts_fewer_decimals() -> None:
    """The module docstring's examples (3 decimals) parse to the canonical flags."""
    assert PostureFlag.parse("stand[w=0.160]") == PostureFlag(0.16)
    assert PostureFlag.parse("ds[front=right,dx=0.100,w=0.160,weight=rear]") == PostureFlag(
        0.16, Side.RIGHT, 0.1, Weight.REAR
    )


@pytest.mark.parametrize(
    "kwargs",
    [
        {"track_width": 0.16, "dx": 0.1},  # no front foot but dx
        {"track_width": 0.16, "weight": Weight.FRONT},  # no front foot, weight on one foot
        {"track_width": 0.16, "weight": Weight.REAR},
        {"track_width": 0.16, "front": Side.LEFT, "dx": 0.0, "weight": Weight.REAR},
        {"track_width": 0.16, "front": Side.LEFT, "dx": -0.1, "weight": Weight.REAR},
        {"track_width": 0.16, "front": Side.RIGHT, "dx": 0.1, "weight": Weight.BOTH},
        {"track_width": 0.16, "front": Side.RIGHT, "dx": 0.1},  # default weight BOTH
        {"track_width": 0.0},
        {"track_width": -0.16},
        {"track_width": -0.16, "front": Side.LEFT, "dx": 0.1, "weight": Weight.FRONT},
    ],
)
def test_invalid_combinations_raise(kwargs: dict) -> None:
    with pytest.raises(ValueError):
        PostureFlag(**kwargs)


@pytest.mark.parametrize(
    "text",
    [
        "",
        "stand",
        "stand[]",
        "stand[w=]",
        "stand[w=-0.16]",
        "stand[w=0.0000]",
        "stand[w=0.16] ",
        "stand[w=0.1.6]",
        "Stand[w=0.16]",
        "stand[w=0.16,dx=0.1]",
        "ds[front=up,dx=0.1,w=0.16,weight=rear]",
        "ds[front=left,dx=0.1,w=0.16,weight=both]",
        "ds[front=left,dx=0.0000,w=0.16,weight=rear]",
        "ds[front=left,dx=-0.1,w=0.16,weight=rear]",
        "ds[front=left,w=0.16,dx=0.1,weight=rear]",
        "ds[front=left,dx=0.1,w=0.16]",
    ],
)
def test_parse_rejects_invalid_text(text: str) -> None:
    with pytest.raises(ValueError):
        PostureFlag.parse(text)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"track_width": 0.16, "front": Side.LEFT, "dx": 4e-5, "weight": Weight.REAR},
        {"track_width": 4e-5},
        {"track_width": float("nan")},
        {"track_width": 0.16, "front": Side.RIGHT, "dx": float("inf"), "weight": Weight.FRONT},
    ],
    ids=["dx_rounds_to_0", "width_rounds_to_0", "width_nan", "dx_inf"],
)
def test_accepted_flag_round_trips_or_is_rejected(kwargs: dict) -> None:
    try:
        flag = PostureFlag(**kwargs)
    except ValueError:
        return  # rejecting such lengths up front is a valid fix
    assert PostureFlag.parse(str(flag)) == flag.canonical()


def test_moving_flag_round_trip_mirror_and_advance():
    from wpsynth.model.robot import Side
    from wpsynth.motion.flags import Join, MovingFlag, advance, is_moving, parse_flag
    from wpsynth.motion.mirror import mirror_flag

    f = MovingFlag(0.16, Side.RIGHT, 0.1, 0.2, 0.74, Join.LIFTOFF)
    text = str(f)
    assert text == "walk[front=right,dx=0.1000,w=0.1600,L=0.2000,T=0.7400,at=liftoff]"
    assert parse_flag(text) == f and is_moving(text) and not is_moving("stand[w=0.1600]")
    m = mirror_flag(text)
    assert m.front is Side.LEFT and m.at is Join.LIFTOFF and mirror_flag(m) == f
    assert f.loaded_side is Side.RIGHT
    down = MovingFlag(0.16, Side.LEFT, 0.1, 0.2, 0.74, Join.TOUCHDOWN)
    assert down.loaded_side is Side.RIGHT
    # a step rooted at the right foot: the left foot goes from L/2 behind to L/2 ahead
    assert advance(f, down, Side.RIGHT) == pytest.approx(0.2)
    for bad in ("walk[front=up,dx=0.1,w=0.16,L=0.2,T=0.7,at=liftoff]", "walk[]"):
        with pytest.raises(ValueError, match="not a moving flag"):
            parse_flag(bad)
