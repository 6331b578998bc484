"""What the commands share: the log line, ``NAME=VALUE`` flags, JSON numbers, tables."""

from __future__ import annotations

import argparse
import sys

import numpy as np

from ..errors import WpsynthError


def log(msg: str) -> None:
    """A progress line on standard error (standard output carries the results)."""
    print(msg, file=sys.stderr, flush=True)


def pairs(values: list[str], flag: str, conv=float) -> dict:
    """``NAME=VALUE`` flag values as a dict (``conv`` converts each value)."""
    out = {}
    for v in values or []:
        k, sep, x = v.partition("=")
        if not sep or not k:
            raise WpsynthError(f"{flag} {v!r}: expected NAME=VALUE")
        try:
            out[k] = conv(x)
        except ValueError as exc:
            raise WpsynthError(f"{flag} {v!r}: {exc}") from exc
    return out


def finite(x: float | None) -> float | None:
    """A number for JSON: None for NaN, infinity or a missing value."""
    if x is None:
        return None
    x = float(x)
    return x if np.isfinite(x) else None


def print_table(headers: list[str], rows: list[list[str]], right: set[int] = frozenset()) -> None:
    """Print rows under headers in aligned columns (the columns of ``right`` right-aligned)."""
    widths = [max([len(h)] + [len(r[j]) for r in rows]) for j, h in enumerate(headers)]

    def line(cells: list[str]) -> str:
        return "  ".join(
            c.rjust(w) if j in right else c.ljust(w)
            for j, (c, w) in enumerate(zip(cells, widths, strict=True))
        ).rstrip()

    print(line(headers))
    for r in rows:
        print(line(r))


def rate(args: argparse.Namespace) -> float | None:
    """``--rate``: keyframes per second, 0 for every stored sample."""
    from ..errors import ViewError

    if args.rate < 0:
        raise ViewError(
            f"--rate: need keyframes per second >= 0 (0: every sample), got {args.rate}"
        )
    return None if args.rate == 0 else args.rate
