"""``wpsynth.walk.gait``, the old home of :mod:`wpsynth.walk.walk` (design.md, *Names*)."""

from ..deprecation import moved_module

__getattr__ = moved_module(
    __name__,
    "wpsynth.walk.walk",
    {"Gait": "Walk", "build_gait": "build_walk", "verify_gait": "verify_walk"},
    ("Footstep", "Segment", "floor_pose", "planar_pose", "stand_frame", "to_world"),
)
