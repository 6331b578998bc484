"""The old home of :mod:`wpsynth.check.walk`, kept until :data:`wpsynth.deprecation.REMOVED_IN`.

A placed walk was called a "gait", the word the cyclic gait uses (``docs/design.md``, *Names*);
every name read from here warns and returns the new one.
"""

from ..deprecation import module_getattr

__getattr__ = module_getattr(
    __name__,
    {
        "gait_checks": "wpsynth.check.walk:walk_checks",
        "join_checks": "wpsynth.check.walk:join_checks",
    },
)
