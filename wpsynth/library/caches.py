"""What the caches under :func:`~..synthesis.postures.cache_dir` hold, and which of their entries
this code can never use (``wpsynth cache [--prune]``).

A build leaves four caches (``$WPSYNTH_CACHE``, default ``~/.cache/wpsynth``):

* ``compiled/``: the per-sample NLP functions of each robot (:mod:`..synthesis.compiled`;
  ``$WPSYNTH_COMPILED_CACHE`` if set), tens of MB per robot;
* ``solved/``: solved and verified primitives (:mod:`.solved`);
* ``gaits/``: solved cycles and turn closings, which define the moving flags
  (:mod:`..synthesis.cycle`);
* ``postures/``: the static boundary postures of each robot.

Every change of the code behind the compiled functions, or of the code a solve runs, gives new
keys, and the old entries stay. *Unusable* are those this code can never read again: compiled
folders of other code, CasADi, compiler or flags, or without a readable manifest; solved
primitives stored by other code or library versions, or unreadable; and, in every cache,
temporary files and folders of interrupted writes more than an hour old (a younger one may be a
build under way). Entries of other robots and specifications cannot be judged without them and
are kept; so are cycles and postures, which are keyed by their robot and specification alone.
Pruning deletes exactly the unusable ones; deleting any cache folder is always safe too (its
contents are made again when needed).
"""

from __future__ import annotations

import shutil
import time
from dataclasses import dataclass
from pathlib import Path

from ..files import is_temporary
from ..synthesis.compiled import cache_root, unusable_entries
from ..synthesis.postures import cache_dir
from .solved import unusable_files

TEMPORARY_AGE = 3600.0  # [s] a temporary file this old is left over from an interrupted write


@dataclass(frozen=True)
class CacheUsage:
    """One cache folder: its entries and bytes, and the paths this code can never use."""

    name: str
    folder: Path
    entries: int
    size: int
    unusable: tuple[Path, ...]
    unusable_size: int


def _size(path: Path) -> int:
    if path.is_dir():
        return sum(f.stat().st_size for f in path.rglob("*") if f.is_file())
    return path.stat().st_size if path.exists() else 0


def cache_usage(now: float | None = None) -> list[CacheUsage]:
    """The four caches (module docstring), in the order compiled, solved, gaits, postures."""
    now = time.time() if now is None else now
    folders = {
        "compiled": (cache_root(), unusable_entries),
        "solved": (cache_dir() / "solved", unusable_files),
        "gaits": (cache_dir() / "gaits", lambda: []),
        "postures": (cache_dir() / "postures", lambda: []),
    }
    out = []
    for name, (folder, judge) in folders.items():
        items = sorted(folder.iterdir()) if folder.is_dir() else []
        entries = [p for p in items if not is_temporary(p) and p.name != ".lock"]
        left_over = [
            p for p in items if is_temporary(p) and now - p.stat().st_mtime > TEMPORARY_AGE
        ]
        unusable = tuple(judge() if entries else []) + tuple(left_over)
        out.append(
            CacheUsage(
                name,
                folder,
                len(entries),
                sum(_size(p) for p in entries),
                unusable,
                sum(_size(p) for p in unusable),
            )
        )
    return out


def prune(usage: list[CacheUsage]) -> tuple[int, int]:
    """Delete every unusable path of ``usage``; returns (paths deleted, bytes freed)."""
    count = freed = 0
    for u in usage:
        for path in u.unusable:
            size = _size(path)
            try:
                if path.is_dir():
                    shutil.rmtree(path)
                else:
                    path.unlink()
            except FileNotFoundError:
                continue  # another process pruned it
            count += 1
            freed += size
    return count, freed
