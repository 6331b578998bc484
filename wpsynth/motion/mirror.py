"""Left/right mirroring of postures, flags and primitives (report §4.2.3, "WP mapping").

The mirror image swaps the legs through the robot file's joint map (with its sign flips) and
reflects the world in the sagittal plane (y -> -y). A primitive's world frame is its stance sole
frame, so the mirrored primitive lives in the other sole's frame with the same convention.
Where the robot is exactly symmetric the mirror image of a valid primitive is valid; wpsynth
never assumes it: a mirrored primitive is verified like any other.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..model.robot import Biped
from ..model.trajectory import PiecewiseBezier
from .flags import Flag, PostureFlag, parse_flag
from .primitive import PhaseContact, Primitive

_SIDE_WORDS = {"left": "right", "right": "left"}


def mirror_flag(flag: Flag | str) -> Flag:
    """The flag of the mirrored posture or join (front foot swapped, relative yaw negated;
    stand is its own mirror).
    """
    f = parse_flag(flag) if isinstance(flag, str) else flag
    if isinstance(f, PostureFlag) and f.front is None:
        return f
    return replace(f, front=f.front.other, yaw=-f.yaw + 0.0).canonical()


def mirror_name(name: str) -> str:
    """``step_left_L0.200`` -> ``step_right_L0.200`` (every side word swapped, the signs of
    yaw words negated: ``yaw+20.0`` -> ``yaw-20.0``).
    """
    parts = name.split("_")
    return "_".join(_mirror_word(p) for p in parts)


def _mirror_word(word: str) -> str:
    if word in _SIDE_WORDS:
        return _SIDE_WORDS[word]
    if word.startswith("yaw") and word[3:4] in "+-" and len(word) > 4:
        value = -float(word[3:])
        return f"yaw{value + 0.0:+.1f}"  # + 0.0: no "-0.0"
    return word


def _mirror_points(points: np.ndarray) -> np.ndarray:
    """Contact points reflected in y, in the vertex order of the mirrored foot.

    ``FootGeometry.vertices`` of the two feet are y-mirrors with the order reversed
    (left vertex i <-> right vertex 3 - i), so the (toe, heel, flat) vertex tuples keep their
    indices when the point list is reversed.
    """
    p = np.asarray(points, float)[::-1].copy()
    p[:, 1] *= -1.0
    return p


def _mirror_forces(C: np.ndarray) -> np.ndarray:
    """Corner force coefficients ((d+1) x 3k): corners reversed, y components negated."""
    d1, m = C.shape
    F = C.reshape(d1, m // 3, 3)[:, ::-1, :].copy()
    F[:, :, 1] *= -1.0
    return F.reshape(d1, m)


def mirror_primitive(prim: Primitive, biped: Biped) -> Primitive:
    """The left/right mirror image of ``prim`` (unverified; ``mirrored_from`` set)."""
    perm, signs = biped.mirror_permutation, biped.mirror_signs
    coeffs = tuple(C[:, perm] * signs for C in prim.joints.coefficients)
    joints = PiecewiseBezier(prim.joints.phase_times.copy(), coeffs)
    forces = [None if C is None else _mirror_forces(C) for C in prim.other_forces]
    contacts = [
        PhaseContact(c.name, c.other_vertices, _mirror_points(c.other_points))
        if len(c.other_points)
        else PhaseContact(c.name, c.other_vertices, np.zeros((0, 3)))
        for c in prim.contacts
    ]
    return Primitive(
        name=mirror_name(prim.name),
        kind=prim.kind,
        stance=prim.stance.other,
        joints=joints,
        other_forces=forces,
        contacts=contacts,
        start_flag=str(mirror_flag(prim.start_flag)),
        end_flag=str(mirror_flag(prim.end_flag)),
        spec_text=prim.spec_text,
        spec_hash=prim.spec_hash,
        stats=dict(prim.stats),
        mirrored_from=prim.name,
        terrain=prim.terrain,  # a profile along x: its own mirror image
    )
