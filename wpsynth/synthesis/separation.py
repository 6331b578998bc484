"""The lines that separate the swing sole from the stance sole at every swing sample (no foot
collision, turned feet included): the ``coll`` rows of the walking-primitive NLP (:mod:`.nlp`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..model.robot import Biped
from ..model.support import place_sole
from ..motion.flags import relative_pose
from .layouts import Contact, primitive_flags
from .spec import PrimitiveSpec

__all__ = ["FOOT_GAP", "separating_line_angle", "separating_lines"]

FOOT_GAP = 0.01  # [m] swing sole corners beyond the stance sole's inner edge


def _separation(normal: np.ndarray, swing_xy: np.ndarray, stance_xy: np.ndarray) -> float:
    """Gap [m] between two point sets along ``normal`` (negative: the line does not separate)."""
    return float((swing_xy @ normal).min() - (stance_xy @ normal).max())


def separating_line_angle(biped: Biped, spec: PrimitiveSpec, flag) -> float:
    """Direction [rad] of the line that separates the swing sole at ``flag`` (its footprint at
    the flag's relative pose) from the stance sole best: 0 (the line along the stance foot)
    whenever that leaves 2 ``FOOT_GAP``, else the angle in [-60, 60] deg with the widest gap.
    """
    x, y, a = relative_pose(flag, spec.stance)
    sw = place_sole(biped.foot.vertices(spec.swing), (x, y), a)
    st = biped.foot.vertices(spec.stance)
    side = spec.swing.lateral_sign

    def gap(th: float) -> float:
        return _separation(side * np.array([-np.sin(th), np.cos(th)]), sw, st)

    if gap(0.0) >= 2 * FOOT_GAP:
        return 0.0
    grid = np.radians(np.linspace(-60.0, 60.0, 241))
    return float(grid[int(np.argmax([gap(t) for t in grid]))])


def separating_lines(
    nlp: Any, biped: Biped, spec: PrimitiveSpec
) -> dict[tuple[int, int], tuple[np.ndarray, float]]:
    """Per swing sample ``(phase, sample)``: the unit normal ``n`` of a line that separates the
    soles and the lower bound ``c`` of ``n . corner`` for every swing corner (no collision).

    Any line with the stance sole (and ``FOOT_GAP``) on its other side is a sufficient condition
    for the soles not to overlap, which keeps the rows smooth (the exact condition, outside a
    rectangle, is a disjunction). The line turns with the swing: from the direction that
    separates the swing sole at the start flag best to the one at the end flag
    (:func:`separating_line_angle`), linearly over the swing phase. For parallel feet both are 0
    and this is the report's lateral condition: swing corners ``FOOT_GAP`` beyond the stance
    sole's inner edge.
    """
    f0, f3 = primitive_flags(spec)
    th0 = separating_line_angle(biped, spec, f0) if not f0.is_stand else 0.0
    th1 = separating_line_angle(biped, spec, f3) if not f3.is_stand else 0.0
    st = biped.foot.vertices(spec.stance)
    side = spec.swing.lateral_sign
    out = {}
    for ip, ph in enumerate(nlp.phases):
        if ph.contact is not Contact.AIR:
            continue
        for j, sj in enumerate(ph.s):
            th = th0 + (th1 - th0) * float(sj)
            n = side * np.array([-np.sin(th), np.cos(th)])
            out[(ip, j)] = (n, float((st @ n).max()) + FOOT_GAP)
    return out
