"""Boundary-posture flags: canonical, readable names of the statically stable posture classes.

A flag names everything that makes two boundary states equal: which feet are down (always both:
every primitive starts and ends in double support), the relative placement of the feet (forward
separation ``dx`` of the front sole frame over the rear one, and the track width), and where the
weight is (on the front foot, the rear foot, or shared evenly at ``stand``). Lengths are rounded
to 0.1 mm in the string, which is what makes flags canonical per robot.

Examples: ``stand[w=0.1600]``, ``ds[front=right,dx=0.1000,w=0.1600,weight=rear]``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from enum import Enum

import numpy as np

from ..model.robot import Side

RESOLUTION = 1e-4  # [m] lengths in flags are rounded to this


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
    dx: Forward distance of the front sole frame ahead of the rear one [m] (>= 0).
    weight: FRONT/REAR (whole weight on that foot, ZMP = FCoM at its sole centre) or BOTH
        (``stand``: weight shared evenly, FCoM midway between the two sole centres).
    """

    track_width: float
    front: Side | None = None
    dx: float = 0.0
    weight: Weight = Weight.BOTH

    def __post_init__(self) -> None:
        for name in ("track_width", "dx"):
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
        if self.front is None:
            return f"stand[{w}]"
        return f"ds[front={self.front.value},dx={self.dx:.4f},{w},weight={self.weight.value}]"

    @classmethod
    def parse(cls, text: str) -> PostureFlag:
        """Inverse of ``str()``."""
        m = re.fullmatch(r"stand\[w=([0-9.]+)\]", text)
        if m:
            return cls(track_width=float(m.group(1)))
        m = re.fullmatch(
            r"ds\[front=(left|right),dx=([0-9.]+),w=([0-9.]+),weight=(front|rear)\]", text
        )
        if not m:
            raise ValueError(f"not a posture flag: {text!r}")
        return cls(
            track_width=float(m.group(3)),
            front=Side(m.group(1)),
            dx=float(m.group(2)),
            weight=Weight(m.group(4)),
        )

    def canonical(self) -> PostureFlag:
        """The same flag with lengths rounded as in its string form."""
        return PostureFlag.parse(str(self))
