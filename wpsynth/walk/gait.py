"""The old home of :mod:`wpsynth.walk.walk`, kept until :data:`wpsynth.deprecation.REMOVED_IN`.

A placed walk was called a "gait", the word the cyclic gait uses (``docs/design.md``, *Names*);
every name read from here warns and returns the new one.
"""

from ..deprecation import module_getattr

__getattr__ = module_getattr(
    __name__,
    {
        "Gait": "wpsynth.walk.walk:Walk",
        "build_gait": "wpsynth.walk.walk:build_walk",
        "verify_gait": "wpsynth.walk.walk:verify_walk",
        "Footstep": "wpsynth.walk.walk:Footstep",
        "Segment": "wpsynth.walk.walk:Segment",
        "floor_pose": "wpsynth.walk.walk:floor_pose",
        "planar_pose": "wpsynth.walk.walk:planar_pose",
        "stand_frame": "wpsynth.walk.walk:stand_frame",
        "to_world": "wpsynth.walk.walk:to_world",
    },
)
