"""The README's table of headline numbers, written by ``make bench`` (issue 24).

The table sits between the markers ``<!-- headline:start -->`` and ``<!-- headline:end -->``
of ``README.md``: one row per measurement, ``| what | result | measured |``, the last column
the date and the machine of the run that measured it. ``make bench`` replaces the rows it
measured and keeps the others with their own dates (a partial run, ``--sections``, updates
what it ran). Sources:

* the library build: ``wpsynth build`` writes ``<database>.build.json`` beside the file it
  builds (wall time including compilation, entries verified, whether the cache was empty when
  it began; :func:`write_build_record`), so ``make database`` on a fresh clone is measured by
  the command a newcomer runs, not by the benchmark;
* the library file: its entries per family and size, read from ``database/tulip.h5``;
* the benchmark's own sections (planning, goal planning).
"""

from __future__ import annotations

import datetime
import json
import os
import platform
from pathlib import Path
from typing import Any

START, END = "<!-- headline:start -->", "<!-- headline:end -->"
HEADER = ("| what | result | measured |", "| --- | --- | --- |")


def machine() -> str:
    """The machine a measurement ran on, e.g. ``x86_64, 2 cores``."""
    return f"{platform.machine()}, {os.cpu_count()} cores"


def stamp(date: str | None = None) -> str:
    """The ``measured`` column: the date (today unless given) and :func:`machine`."""
    return f"{date or datetime.date.today().isoformat()}, {machine()}"


def write_build_record(out: Path, record: dict[str, Any]) -> Path:
    """Write ``<out>.build.json`` (atomically: a temporary file renamed over it) with the
    build's ``record`` plus its date and machine; returns its path.
    """
    path = out.with_name(out.name + ".build.json")
    tmp = path.with_name(path.name + ".tmp")
    data = {**record, "date": datetime.date.today().isoformat(), "machine": machine()}
    tmp.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
    os.replace(tmp, path)
    return path


def build_row(database: Path) -> tuple[str, str, str] | None:
    """The row of the last ``wpsynth build`` of ``database`` (None without its record)."""
    path = database.with_name(database.name + ".build.json")
    if not path.is_file():
        return None
    r = json.loads(path.read_text())
    what = (
        f"`make database` ({database.name}), empty cache"
        if r.get("cache_was_empty")
        else f"`wpsynth build` ({database.name}), caches as found"
    )
    result = (
        f"{r['wall']:.0f} s ({r['wall'] / 60:.1f} min), {r['verified']} of {r['entries']} "
        f"entries verified, {r['workers']} processes"
    )
    return what, result, f"{r['date']}, {r['machine']}"


def library_row(database: Path) -> tuple[str, str, str] | None:
    """The row of a library file: entries per family and size (None when not built)."""
    if not database.is_file():
        return None
    from .database import open_database
    from .graph import FlagGraph

    with open_database(database) as db:
        g = FlagGraph.from_database(db)
        n = len(g.edges)
        moving = len(g.restricted("moving").edges) if "moving" in g.families() else 0
        back = sum(1 for e in g.edges.values() if e.advance < -1e-9)
        overs = sum(1 for e in g.edges.values() if e.step_over is not None)
        creases = sum(1 for e in g.edges.values() if e.crease)
        slopes = sum(1 for e in g.edges.values() if e.slope and not e.crease)
        stairs = sum(1 for e in g.edges.values() if e.stair is not None)
    mb = database.stat().st_size / 1e6
    parts = [(stairs, "of them stairs"), (overs, "steps over a box"), (slopes, "on slopes"),
             (creases, "between the floor and a slope")]  # fmt: skip
    terrain = "".join(f", {k} {what}" for k, what in parts if k)
    result = (
        f"{n} entries ({n - moving} static{terrain}; {moving} moving; {back} walk backwards), "
        f"{mb:.0f} MB"
    )
    return f"the library file `database/{database.name}`", result, stamp()


def update_readme(readme: Path, rows: list[tuple[str, str, str]]) -> int:
    """Replace the rows of ``rows`` (by their ``what``) in the README's headline table, append
    new ones, keep the others; returns how many rows were written.
    """
    text = readme.read_text()
    if START not in text or END not in text:
        raise ValueError(f"{readme}: no {START} ... {END} table")
    head, rest = text.split(START, 1)
    body, tail = rest.split(END, 1)
    old = [ln for ln in body.strip().splitlines() if ln.startswith("|")][2:]
    table: dict[str, str] = {}
    for ln in old:
        what = ln.split("|")[1].strip()
        table[what] = ln
    for what, result, measured in rows:
        table[what] = f"| {what} | {result} | {measured} |"
    lines = [*HEADER, *table.values()]
    readme.write_text(head + START + "\n" + "\n".join(lines) + "\n" + END + tail)
    return len(rows)
