"""``wpsynth.check.gait``, the old home of :mod:`wpsynth.check.walk` (design.md, *Names*)."""

from ..deprecation import moved_module

__getattr__ = moved_module(
    __name__, "wpsynth.check.walk", {"gait_checks": "walk_checks"}, ("join_checks",)
)
