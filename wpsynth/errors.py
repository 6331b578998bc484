"""Exception hierarchy of wpsynth: every error carries the evidence needed to act on it."""

from __future__ import annotations

from pathlib import Path
from typing import Any


class WpsynthError(Exception):
    """Base class of all wpsynth errors; the CLI prints it as one line and exits non-zero."""


class SpecError(WpsynthError):
    """A specification file (robot or primitive TOML) is invalid.

    Parameters
    ----------
    path:
        The offending file.
    field:
        Dotted name of the field, e.g. ``foot.toe`` or ``mirror.left_knee``.
    why:
        What is wrong and what would be allowed.
    """

    def __init__(self, path: str | Path, field: str, why: str) -> None:
        self.path = str(path)
        self.field = field
        self.why = why
        super().__init__(f"{self.path}: {field}: {why}")


class RobotModelError(WpsynthError):
    """The robot model cannot be built or is unsuitable (e.g. an unsupported joint type)."""


class SynthesisFailed(WpsynthError):
    """Ipopt did not return a solution that the verifier accepts.

    Keeps the solver status and statistics as evidence.
    """

    def __init__(self, name: str, status: str, stats: dict[str, Any] | None = None, why: str = ""):
        self.name = name
        self.status = status
        self.stats = dict(stats or {})
        msg = f"synthesis of {name!r} failed: {status}"
        if why:
            msg += f" ({why})"
        super().__init__(msg)


class CompileError(WpsynthError):
    """The C compiler failed on generated code (its output is in the message), or a cached
    compiled library is missing, corrupt or of another key.
    """


class DatabaseError(WpsynthError):
    """An HDF5 file is unreadable, truncated or not of the wpsynth.primitives format."""


class VerificationFailed(DatabaseError):
    """A primitive or walk that violates the physical standard on the dense grid was offered to a
    file: it is refused (nothing is written), so a file holds verified motions only.
    """


class PlanningError(WpsynthError):
    """No walk satisfies the request with this library."""


class WalkError(WpsynthError):
    """A primitive sequence that cannot be concatenated, or an unreadable walk file."""


class SimulationError(WpsynthError):
    """Samples unusable for a replay, or the MuJoCo model cannot be built."""


class ViewError(WpsynthError):
    """A motion that cannot be shown or exported (a name a file does not hold, a bad option)."""


def __getattr__(name: str):
    """``GaitError``, the old name of :class:`WalkError`, for one release."""
    from .deprecation import module_getattr

    return module_getattr(__name__, {"GaitError": "WalkError"})(name)
