"""Validators of TOML fields (robot files and primitive specifications): each raises one
:class:`~..errors.SpecError` naming the file, the field and the allowed values.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

from ..errors import SpecError


def parse_toml(text: str, path: str | Path) -> dict[str, Any]:
    """The table of TOML ``text``; ``path`` names it in the error if it is not valid TOML."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(path, "<file>", f"not valid TOML: {exc}") from exc


def read_text(path: str | Path, what: str) -> str:
    """The text of the file ``path``, ``what`` it is in the errors (e.g. "robot file"): one
    :class:`~..errors.SpecError` if it is missing or unreadable.
    """
    path = Path(path)
    if not path.is_file():
        raise SpecError(path, "<file>", f"{what} not found (cannot read it)")
    try:
        return path.read_text()
    except OSError as exc:
        raise SpecError(path, "<file>", f"cannot read the {what}: {exc.strerror}") from exc


def read_toml(path: str | Path, what: str) -> dict[str, Any]:
    """The table of the TOML file ``path`` (:func:`read_text`, then :func:`parse_toml`)."""
    return parse_toml(read_text(path, what), path)


def _interval(lo: float, hi: float, lo_open: bool) -> str:
    return f"{'(' if lo_open else '['}{lo}, {hi}]"


def number(
    path: str | Path,
    fld: str,
    value: Any,
    lo: float = -math.inf,
    hi: float = math.inf,
    lo_open: bool = False,
) -> float:
    """``value`` as a float in ``lo < x <= hi`` (``lo <= x`` unless ``lo_open``).

    With an upper bound the message names the interval; without one, a lower bound reads
    ``must be > lo`` (``>=``).
    """
    bounded = math.isfinite(hi)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        where = f" in {_interval(lo, hi, lo_open)}" if bounded else ""
        raise SpecError(path, fld, f"expected a number{where}, got {value!r}")
    x = float(value)
    if not bounded:
        if not math.isfinite(x):
            raise SpecError(path, fld, f"must be finite, got {x}")
        if (x <= lo) if lo_open else (x < lo):
            raise SpecError(path, fld, f"must be {'>' if lo_open else '>='} {lo:g}, got {x}")
        return x
    if not ((x > lo if lo_open else x >= lo) and x <= hi):
        raise SpecError(path, fld, f"{x} is outside the allowed range {_interval(lo, hi, lo_open)}")
    return x


def integer(path: str | Path, fld: str, value: Any, lo: int, hi: int) -> int:
    """``value`` as an int in ``[lo, hi]``."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise SpecError(path, fld, f"expected an integer in [{lo}, {hi}], got {value!r}")
    if not lo <= value <= hi:
        raise SpecError(path, fld, f"{value} is outside the allowed range [{lo}, {hi}]")
    return value
