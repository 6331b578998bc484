"""``wpsynth.walk.gait_file``: the old home of :mod:`wpsynth.walk.walk_file` (design.md)."""

from ..deprecation import moved_module

__getattr__ = moved_module(
    __name__,
    "wpsynth.walk.walk_file",
    {
        "GAIT_ATTRS": "WALK_ATTRS",
        "write_gait": "write_walk",
        "write_gait_csv": "write_walk_csv",
        "GaitFile": "WalkFile",
        "gait_names": "walk_names",
        "read_gait_samples": "read_walk_samples",
        "read_gait": "read_walk",
        "load_gait": "load_walk",
    },
    (),
)
