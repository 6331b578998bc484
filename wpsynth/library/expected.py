"""Expected results kept in the repository, and the diff that shows when a change moves optima.

Crocoddyl commits its examples' logs and diffs them; wpsynth does the same with its library:
``bench/expected/<robot>.json`` holds, per stored entry, the kind, the solver status, the Ipopt
iterations, the mechanical energy [J] on the stored 5 ms samples and the dense verifier's
verdict. ``python -m wpsynth.bench --sections expected`` (part of ``make bench``) writes it from
a built database; ``make check-bench`` re-solves a quick subset of the entries with the code of
the checkout and diffs them (:func:`diff_records`).

The file (JSON, sorted keys)::

    {"format": "wpsynth.expected", "format_version": 1, "robot": "tulip",
     "database": "database/tulip.h5", "machine": "...", "date": "2026-12-23",
     "entries": {"step_left_L0.200": {"kind": "step", "status": "Solve_Succeeded",
                 "iterations": 154, "energy": 1.234, "verified": true,
                 "mirrored_from": null, "solver_start": "default"}, ...}}

Tolerances. A re-solve with the same binaries repeats Ipopt's iterates to the bit, so on one
machine the energies agree exactly. Another BLAS, MUMPS build or CPU can change the last digits
of a factorisation and so, rarely, an iteration count; :data:`ENERGY_RTOL` and
:data:`ITERATION_SLACK` absorb that and nothing more: a change of formulation or of a default
moves energies by far more than 1e-4 (the rejected objective scaling of docs/benchmarks.md
moved 104 of 148 energies by over 1 %).
"""

from __future__ import annotations

import json
import math
import platform
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..errors import SpecError
from ..files import atomic_replace
from .database import open_database

FORMAT = "wpsynth.expected"
FORMAT_VERSION = 1
#: relative tolerance on an entry's mechanical energy in a diff
ENERGY_RTOL = 1e-4
#: iterations a re-solve may differ by before the diff reports it
ITERATION_SLACK = 0


def entry_records(database: str | Path) -> dict[str, dict[str, Any]]:
    """Per entry of ``database``: kind, solver status, iterations, energy, verdict, mirror
    source and the start Ipopt was given (the attributes the build stored, not recomputed).
    """
    out: dict[str, dict[str, Any]] = {}
    with open_database(database) as db:
        for e in db.entries():
            out[e.name] = {
                "kind": e.kind,
                "status": e.solver_status,
                "iterations": int(e.iterations),
                "energy": float(e.mechanical_energy),
                "verified": bool(e.verified),
                "mirrored_from": e.mirrored_from,
                "solver_start": db.attribute(e.name, "solver_start", None),
            }
    return out


def machine() -> str:
    """A one-line description of this machine (processor, cores, Python)."""
    import os

    cpu = platform.processor() or platform.machine()
    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}"


def write_expected(database: str | Path, path: str | Path, robot: str) -> int:
    """Write ``path`` (atomically) from ``database``; the number of entries written."""
    records = entry_records(database)
    doc = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "robot": robot,
        "database": str(database),
        "machine": machine(),
        "date": time.strftime("%Y-%m-%d"),
        "entries": records,
    }
    text = json.dumps(doc, indent=1, sort_keys=True) + "\n"
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_replace(path) as tmp:
        tmp.write_text(text)
    return len(records)


def read_expected(path: str | Path) -> dict[str, dict[str, Any]]:
    """The entries of an expected-results file; a :class:`SpecError` naming the file if it is
    not one.
    """
    path = Path(path)
    try:
        doc = json.loads(path.read_text())
    except FileNotFoundError:
        raise SpecError(path, "file", "no expected results (run make bench first)") from None
    except json.JSONDecodeError as exc:
        raise SpecError(path, "file", f"not JSON ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise SpecError(path, "format", f"expected {FORMAT!r}")
    entries = doc.get("entries")
    if not isinstance(entries, dict):
        raise SpecError(path, "entries", "expected a table of entries")
    return entries


def diff_records(
    expected: Mapping[str, Mapping[str, Any]],
    actual: Mapping[str, Mapping[str, Any]],
    *,
    energy_rtol: float = ENERGY_RTOL,
    iteration_slack: int = ITERATION_SLACK,
    names: list[str] | None = None,
) -> list[str]:
    """One line per difference between ``expected`` and ``actual`` over ``names`` (default:
    every name of either): a missing or extra entry, another status or verdict, iterations
    differing by more than ``iteration_slack``, energies by more than ``energy_rtol``.
    """
    lines = []
    for name in names if names is not None else sorted(set(expected) | set(actual)):
        e, a = expected.get(name), actual.get(name)
        if e is None or a is None:
            lines.append(f"{name}: {'new entry' if e is None else 'missing'}")
            continue
        for key in ("kind", "status", "verified"):
            if e.get(key) != a.get(key):
                lines.append(f"{name}: {key} {e.get(key)!r} -> {a.get(key)!r}")
        ie, ia = int(e["iterations"]), int(a["iterations"])
        if abs(ie - ia) > iteration_slack:
            lines.append(f"{name}: iterations {ie} -> {ia}")
        ee, ea = float(e["energy"]), float(a["energy"])
        if not math.isclose(ee, ea, rel_tol=energy_rtol, abs_tol=1e-12):
            lines.append(f"{name}: energy {ee:.6g} J -> {ea:.6g} J ({100 * (ea / ee - 1):+.3f} %)")
    return lines
