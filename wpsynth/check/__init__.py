"""Independent checks: every primitive recomputed with pinocchio on a dense grid against the
physical standard.

The room by job: :mod:`.report` (result types), :mod:`.recompute` (the dense recomputation),
:mod:`.grid` (what the checks read), :mod:`.physical`, :mod:`.consistency` and :mod:`.phases`
(the checks), :mod:`.checks` (the one registry), :mod:`.verify` (a primitive) and :mod:`.walk`
(a walk), :mod:`.standard` (the thresholds).
"""

from .checks import REGISTRY, Check, run_checks
from .recompute import Recomputation
from .report import CheckResult, VerificationReport
from .verify import verify

__all__ = [
    "REGISTRY",
    "Check",
    "CheckResult",
    "Recomputation",
    "VerificationReport",
    "run_checks",
    "verify",
]
