"""The old home of :mod:`wpsynth.walk.walk_file`, kept until :data:`wpsynth.deprecation.REMOVED_IN`.

A placed walk was called a "gait", the word the cyclic gait uses (``docs/design.md``, *Names*);
every name read from here warns and returns the new one.
"""

from ..deprecation import module_getattr

__getattr__ = module_getattr(
    __name__,
    {
        "GAIT_ATTRS": "wpsynth.walk.walk_file:WALK_ATTRS",
        "write_gait": "wpsynth.walk.walk_file:write_walk",
        "write_gait_csv": "wpsynth.walk.walk_file:write_walk_csv",
        "GaitFile": "wpsynth.walk.walk_file:WalkFile",
        "gait_names": "wpsynth.walk.walk_file:walk_names",
        "read_gait_samples": "wpsynth.walk.walk_file:read_walk_samples",
        "read_gait": "wpsynth.walk.walk_file:read_walk",
        "load_gait": "wpsynth.walk.walk_file:load_walk",
    },
)
