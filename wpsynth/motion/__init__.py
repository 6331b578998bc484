"""Walking primitives as motions: their flags (boundary states), the primitive itself and its
mirror image (report §4.2.1).
"""

from .flags import PostureFlag, Weight
from .mirror import mirror_flag, mirror_name, mirror_primitive
from .primitive import PhaseContact, Primitive, PrimitiveKind, sample_at

__all__ = [
    "PhaseContact",
    "PostureFlag",
    "Primitive",
    "PrimitiveKind",
    "Weight",
    "mirror_flag",
    "mirror_name",
    "mirror_primitive",
    "sample_at",
]
