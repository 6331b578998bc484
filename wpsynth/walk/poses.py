"""Poses on the floor, ``(x, y, yaw)`` [m, m, rad] tuples: composition, relative pose, the
mid-frame of two feet. Plain floats, for the goal planner's inner loop; :mod:`.walk` builds its
SE3 frames from the same definitions.
"""

from __future__ import annotations

import math

TWO_PI = 2.0 * math.pi

Pose = tuple[float, float, float]  # x [m], y [m], yaw [rad]


def wrap(a: float) -> float:
    """``a`` in [-pi, pi) [rad]."""
    return (a + math.pi) % TWO_PI - math.pi


def compose(P: Pose, Q: Pose) -> Pose:
    """The pose ``Q`` (given in the frame ``P``) in the frame ``P`` is given in."""
    c, s = math.cos(P[2]), math.sin(P[2])
    return (P[0] + c * Q[0] - s * Q[1], P[1] + s * Q[0] + c * Q[1], wrap(P[2] + Q[2]))


def relative_to(P: Pose, Q: Pose) -> Pose:
    """The pose ``Q`` in the frame ``P`` (``P^-1 Q``)."""
    c, s = math.cos(P[2]), math.sin(P[2])
    dx, dy = Q[0] - P[0], Q[1] - P[1]
    return (c * dx + s * dy, -s * dx + c * dy, wrap(Q[2] - P[2]))


def mid_frame(left: Pose, right: Pose) -> Pose:
    """The frame of two feet: midway between the sole frames, its heading the bisector of their
    yaws (the feet of a flag are at most 90 deg apart).
    """
    return (
        0.5 * (left[0] + right[0]),
        0.5 * (left[1] + right[1]),
        wrap(left[2] + 0.5 * wrap(right[2] - left[2])),
    )
