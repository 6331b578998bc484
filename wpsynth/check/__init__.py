"""Independent checks: every primitive recomputed with pinocchio on a dense grid against the
physical standard.
"""

from .verify import CheckResult, Recomputation, VerificationReport, verify

__all__ = ["CheckResult", "Recomputation", "VerificationReport", "verify"]
