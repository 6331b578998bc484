"""Two databases of one library compared entry by entry, to tell whether a change of the code
moved an optimum (``python -m wpsynth.library.diff OLD.h5 NEW.h5``).

Entries are matched by name. An entry *moved* when its solver's iteration count differs, or its
mechanical energy differs by more than ``energy_rtol`` relative (default 1e-9: the same solve on
the same machine gives the same floats; a refactor that must not change the solutions should
show none). Spec hashes are reported apart: a change of the spec's canonical form changes them
all and no solution.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path

from .database import open_database

__all__ = ["DatabaseDiff", "EntryDiff", "diff_databases", "main"]


@dataclass(frozen=True)
class EntryDiff:
    """One entry in both databases: (old, new) of its energy [J], iterations and status."""

    name: str
    energy: tuple[float, float]
    iterations: tuple[int, int]
    status: tuple[str, str]
    same_hash: bool

    def energy_change(self) -> float:
        """Relative change of the mechanical energy (new / old - 1; 0 for equal values)."""
        a, b = self.energy
        if a == b:
            return 0.0
        return (b - a) / abs(a) if a else math.inf

    def moved(self, energy_rtol: float = 1e-9) -> bool:
        """Whether its iterations or (beyond ``energy_rtol``) its energy differ."""
        a, b = self.iterations
        return a != b or abs(self.energy_change()) > energy_rtol


@dataclass(frozen=True)
class DatabaseDiff:
    """The entries of two databases: those of one only, and the common ones compared."""

    only_old: tuple[str, ...]
    only_new: tuple[str, ...]
    common: tuple[EntryDiff, ...]

    def moved(self, energy_rtol: float = 1e-9) -> list[EntryDiff]:
        """The common entries whose solution moved (:meth:`EntryDiff.moved`)."""
        return [e for e in self.common if e.moved(energy_rtol)]

    def summary(self, energy_rtol: float = 1e-9) -> str:
        """A few lines: counts, the largest energy change, every moved or unmatched entry."""
        moved = self.moved(energy_rtol)
        worst = max((abs(e.energy_change()) for e in self.common), default=0.0)
        lines = [
            f"{len(self.common)} common entries: {len(self.common) - len(moved)} with the same "
            f"iterations and energy (rtol {energy_rtol:g}), {len(moved)} moved; largest "
            f"relative energy change {worst:.3g}; "
            f"{sum(not e.same_hash for e in self.common)} with another spec hash",
        ]
        lines += [
            f"  moved {e.name}: {e.iterations[0]} -> {e.iterations[1]} it, "
            f"{e.energy[0]:.6g} -> {e.energy[1]:.6g} J ({100 * e.energy_change():+.3g} %)"
            for e in moved
        ]
        lines += [f"  only in the old: {n}" for n in self.only_old]
        lines += [f"  only in the new: {n}" for n in self.only_new]
        return "\n".join(lines)


def diff_databases(old: str | Path, new: str | Path) -> DatabaseDiff:
    """Compare every entry of the databases ``old`` and ``new`` (:class:`DatabaseDiff`)."""
    with open_database(old) as a, open_database(new) as b:
        ea = {e.name: e for e in a.entries()}
        eb = {e.name: e for e in b.entries()}
    common = tuple(
        EntryDiff(
            name=n,
            energy=(ea[n].mechanical_energy, eb[n].mechanical_energy),
            iterations=(ea[n].iterations, eb[n].iterations),
            status=(ea[n].solver_status, eb[n].solver_status),
            same_hash=ea[n].spec_hash == eb[n].spec_hash,
        )
        for n in sorted(ea.keys() & eb.keys())
    )
    return DatabaseDiff(
        tuple(sorted(ea.keys() - eb.keys())), tuple(sorted(eb.keys() - ea.keys())), common
    )


def main(argv: list[str] | None = None) -> int:
    """Print the summary; exit status 1 when an entry moved or is in one database only."""
    p = argparse.ArgumentParser(prog="python -m wpsynth.library.diff", description=__doc__)
    p.add_argument("old", type=Path)
    p.add_argument("new", type=Path)
    p.add_argument("--rtol", type=float, default=1e-9, help="energy tolerance (relative)")
    args = p.parse_args(argv)
    d = diff_databases(args.old, args.new)
    print(d.summary(args.rtol))
    return int(bool(d.moved(args.rtol) or d.only_old or d.only_new))


if __name__ == "__main__":
    sys.exit(main())
