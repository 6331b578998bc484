"""The primitive library's build: the driver. The policy of one solve is :mod:`.solving`, what
a worker runs (gaits included) :mod:`.worker`, the pool and the progress line :mod:`.pool`.

``wpsynth build problems/<robot>`` synthesises the library of a robot folder into one HDF5
database: from ``library.toml`` if the folder has one (see ``problems/tulip/library.toml``),
otherwise from every primitive specification in it (:mod:`.expand` makes the specs). Workers
(a process pool on this machine's cores, or a Dask distributed cluster with ``--scheduler
ADDRESS``) receive specs (frozen values, pickled) and solve, mirror, sample and verify
(re-solving a mirror image that fails); the driver compiles the robot's per-sample functions
once before the workers start, and then only checks and writes, as the single writer, each
entry atomically as soon as it is ready, so an interrupted build leaves a valid database and a
rerun skips every entry whose spec hash is already stored.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import DatabaseError, SpecError
from ..motion.primitive import PrimitiveKind
from ..synthesis.spec import PrimitiveSpec
from .expand import expand_library, folder_specs
from .pool import BuildProgress, WorkerPool, clock, progress_bar
from .solving import (
    EntryRecord,
    continuation_family,
    continuation_order,
    defines_its_start,
    solve_in_worker,
    solve_verified,
)
from .worker import (
    gaits_needed,
    gaits_to_send,
    install_gaits,
    restore_cycle,
    restore_turn_closing,
    stored_names,
    synthesise_in_worker,
)

__all__ = [  # the driver's own names, then what the build's modules define, for one import
    "BuildProgress",
    "BuildRow",
    "EntryRecord",
    "WorkerPool",
    "build_library",
    "clock",
    "continuation_family",
    "continuation_order",
    "expand_library",
    "folder_specs",
    "gaits_needed",
    "gaits_to_send",
    "install_gaits",
    "progress_bar",
    "solve_in_worker",
    "solve_verified",
    "specs_to_mirror",
    "stored_names",
    "synthesise_in_worker",
]


@dataclass
class BuildRow:
    """One line of the build summary."""

    name: str
    status: str
    iterations: int | None = None
    seconds: float | None = None
    energy: float | None = None
    margin: float | None = None


#: the families ``wpsynth build --families`` chooses from
BUILD_FAMILIES = ("static", "moving", "terrain")


def spec_family(spec) -> str:
    """``terrain`` (stairs, boxes stepped over, slopes), ``moving`` (the cyclic gaits, their
    starts, stops and turns) or ``static`` (flat ground, statically stable boundaries).
    """
    if spec.on_terrain:
        return "terrain"
    return "moving" if spec.moving else "static"


def family_specs(specs: list[PrimitiveSpec], chosen: set[str]) -> list[PrimitiveSpec]:
    """The specifications of the ``chosen`` families, and with ``terrain`` but not ``static``
    the static ones that share a boundary flag with a terrain one (either foot): the flat
    transitions into and out of the steps over a box, and the flat primitives a flight's entry
    starts from, without which the terrain family cannot be entered.
    """
    from ..motion.mirror import mirror_flag
    from ..synthesis.layouts import primitive_flags

    out = [s for s in specs if spec_family(s) in chosen]
    if "terrain" not in chosen or "static" in chosen:
        return out

    def flags(s: PrimitiveSpec) -> set[str]:
        fs = {str(f) for f in primitive_flags(s)}
        return fs | {str(mirror_flag(f)) for f in fs}

    terrain = set().union(*(flags(s) for s in out if spec_family(s) == "terrain"))
    return [
        s for s in specs
        if spec_family(s) in chosen or (spec_family(s) == "static" and flags(s) & terrain)
    ]  # fmt: skip


def build_library(
    folder: str | Path,
    output: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    mirror: bool = True,
    continuation: bool = False,
    reuse: bool = True,
    log: Callable[[str], None] | None = None,
    families: Iterable[str] | None = None,
) -> list[BuildRow]:
    """Build (or resume) the database of a robot folder; returns the summary rows.

    ``families`` (``wpsynth build --families``): only the specifications of these families
    (:data:`BUILD_FAMILIES`, :func:`spec_family`); None: all of them.

    ``continuation`` (``wpsynth build --continue``): solve the middle step length of each
    family cold and start each other length from its neighbour's optimum, continued
    (:func:`continuation_order`; the default guess is the second start, the task-space guess
    the third). A neighbour stored by an earlier run is not continued from (its multipliers
    are not stored). Measured on the default TULip library (16 Dec 2026, 2 cores, empty
    cache): 296 s against 337 s cold, 15 % fewer iterations; the 76 entries solved cold are
    identical, of the 76 continued ones 20 have more than 1 % more energy than cold (up to
    +16 %, a moving stop from touch-down at 0.10 m) and 10 less (down to -12 %): the
    continuation follows another local optimum, so it is not the default.

    ``reuse`` (default; ``wpsynth build --fresh`` turns it off): a specification whose solved
    primitives are in the cache of solved primitives (:mod:`.solved`, same specification, robot
    and code) is not solved again; they are sampled and verified again and written. Without it
    every specification is solved, and the cache is refreshed with the results. With
    ``continuation`` the members of a continued family are always solved (they need their
    neighbour's raw result, multipliers included, which the cache does not keep).
    """
    from ..model.robot import load_robot
    from ..synthesis.compiled import CompiledRobot
    from ..synthesis.layouts import sample_kinds

    t_start = time.perf_counter()
    cache_was_empty = _cache_is_empty()
    specs = folder_specs(folder)
    if families is not None:
        chosen = set(families)
        if not chosen or chosen - set(BUILD_FAMILIES):
            raise SpecError(
                Path(folder), "--families",
                f"{','.join(sorted(chosen)) or 'nothing'}: choose from {','.join(BUILD_FAMILIES)}",
            )  # fmt: skip
        specs = family_specs(specs, chosen)
        if not specs:
            raise SpecError(Path(folder), "--families", f"no specification of {sorted(chosen)}")
    out = Path(output)
    out.parent.mkdir(parents=True, exist_ok=True)
    biped = load_robot(specs[0].robot_path)
    mirrored = specs_to_mirror(specs) if mirror else set()
    rows: list[BuildRow] = []
    todo, stored = _to_solve(specs, out, biped, mirrored, rows)
    progress = BuildProgress(len(todo), log)
    log = progress.message
    workers = workers or max(1, min(os.cpu_count() or 1, len(todo)))
    log(
        f"[build] {len(specs)} specifications, {len(specs) - len(todo)} already stored; "
        f"solving {len(todo)} on {'dask ' + scheduler if scheduler else f'{workers} processes'}"
    )
    # compile the per-sample functions once, here, before the workers load them
    t_compile = CompiledRobot(biped).ensure([k for spec in todo for k in sample_kinds(spec)])
    if t_compile:
        log(f"[build] compiled the per-sample functions of {biped.name} in {t_compile:.1f} s")
    pool = WorkerPool(workers, scheduler)
    run = _BuildRun(out, biped, todo, stored, mirrored, rows, progress, log, continuation, reuse)
    try:
        run.run(pool)
    finally:
        pool.close()
        progress.close()
    log(f"[build] done in {time.perf_counter() - run.t_all:.1f} s -> {out}")
    from .headline import write_build_record

    write_build_record(out, {
        "wall": time.perf_counter() - t_start, "entries": len(rows),
        "verified": sum(r.status == "verified" for r in rows), "workers": workers,
        "cache_was_empty": cache_was_empty, "solved": len(todo),
    })  # fmt: skip
    return rows


def _cache_is_empty() -> bool:
    """Whether the cache holds nothing yet (a newcomer's first build), for the build record."""
    from ..synthesis.postures import cache_dir

    root = cache_dir()
    return not root.is_dir() or not any(p.is_file() for p in root.rglob("*"))


def _task_records(fut: Any, spec: PrimitiveSpec, log: Callable[[str], None]) -> list[EntryRecord]:
    """A finished task's records; a task that raised is one failed record with the error (the
    build goes on with the other entries, and exits non-zero).
    """
    from ..files import one_line

    try:
        return fut.result()
    except Exception as exc:  # noqa: BLE001 - any worker error fails this entry only
        log(f"[build] {spec.name}: the worker raised {type(exc).__name__}: {one_line(exc)}")
        st = {"status": f"worker error: {type(exc).__name__}", "iterations": -1, "wall": 0.0,
              "found": False}  # fmt: skip
        return [EntryRecord(None, st, name=spec.name)]


def _to_solve(
    specs: list[PrimitiveSpec], out: Path, biped: Any, mirrored: set[str], rows: list[BuildRow]
) -> tuple[list[PrimitiveSpec], dict[str, PrimitiveSpec]]:
    """The specs a build solves, and those whose entries (mirror images included) ``out``
    stores already under the same spec hash (a "stored" row each; their gaits and turn
    closings are put back into the cache).
    """
    from ..motion.mirror import mirror_name
    from .database import open_database

    done: dict[str, str] = {}
    if out.exists():
        with open_database(out) as db:
            done = db.spec_hashes()
    todo, stored = [], {}
    for spec in specs:
        own = stored_names(spec)
        names = own + ([mirror_name(n) for n in own] if spec.name in mirrored else [])
        if not all(done.get(n) == spec.spec_hash for n in names):
            todo.append(spec)
            continue
        rows.append(BuildRow(spec.name, "stored"))
        stored[spec.name] = spec
        if spec.kind is PrimitiveKind.CYCLE:
            restore_cycle(out, biped, spec)
        if defines_its_start(spec):
            restore_turn_closing(out, spec)
    return todo, stored


class _BuildRun:
    """The driver's schedule of one build: which task is sent when, and what a finished task
    leads to (written, sent again, or waiting).

    Cycles go first (the moving primitives join their states), then the longest first (start
    and stop have four or five phases, a ZMP shift one), so that no worker is left with a long
    solve while the other has nothing to do; a primitive that joins a moving gait waits until
    that gait's cycle is cached. A gait whose cycle failed from every start is sent again once
    every other gait's first attempt has finished (:func:`_retry_gait`); an entry whose own
    starts all failed waits for its family to finish and is sent again from the nearest
    verified length (:func:`_restart_from_neighbour`).
    """

    def __init__(
        self,
        out: Path,
        biped: Any,
        todo: list[PrimitiveSpec],
        stored: dict[str, PrimitiveSpec],
        mirrored: set[str],
        rows: list[BuildRow],
        progress: BuildProgress,
        log: Callable[[str], None],
        continuation: bool,
        reuse: bool,
    ) -> None:
        from ..synthesis.layouts import layout_of

        self.out, self.biped, self.stored, self.mirrored = out, biped, stored, mirrored
        self.rows, self.progress, self.log, self.reuse = rows, progress, log, reuse
        self.symmetric = biped.is_mirror_symmetric
        self.n_total = len(todo)
        self.pending = sorted(
            todo,
            key=lambda s: (
                s.kind is not PrimitiveKind.CYCLE,
                -sum(s.phases[p.name].samples for p in layout_of(s)),
            ),
        )
        self.gaits = [s for s in self.pending if s.kind is PrimitiveKind.CYCLE]
        self.running: dict[Any, PrimitiveSpec] = {}
        self.neighbour_of = continuation_order(todo) if continuation else {}
        self.starts_others = set(self.neighbour_of.values())
        self.finished: set[str] = set()
        self.optima: dict[str, tuple[PrimitiveSpec, Any]] = {}  # name -> (spec, SolveResult)
        self.retried: set[str] = set()  # gaits sent again, from their neighbours' solutions
        # entries whose own starts failed, waiting for their family (continuation_family) to
        # finish, then sent again from the nearest verified length: their failed records
        self.restarted: dict[str, list[EntryRecord]] = {}
        self.resent: set[str] = set()
        # nothing runs and what is pending waits: the restarts' families hold only entries of
        # failed gaits (iCub: the 0.21 m stop from touch-down waited for the 0.25 m one, whose
        # gait's right half failed, and was skipped without its second send)
        self.stalled = False
        self.solved: dict[str, tuple[PrimitiveSpec, Any]] = {}  # verified own primitives
        self.k = 0  # tasks counted as done
        self.t_all = time.perf_counter()

    def others_busy(self, s: PrimitiveSpec, waiting, same: Callable[[PrimitiveSpec], bool]):
        """Whether a task like ``s`` (``same``) is running, or pending and not waiting."""
        busy = [*(c for c in self.pending if c.name not in waiting), *self.running.values()]
        return any(c.name != s.name and same(c) for c in busy)

    def ready(self, s: PrimitiveSpec) -> bool:
        """Whether ``s`` may be sent now."""
        from ..synthesis.cycle import is_cycle_cached

        if s.name in self.restarted and s.name not in self.resent:  # once its family finished
            if self.stalled:  # what of its family is left can never be sent
                return True
            fam = continuation_family(s)
            return not self.others_busy(s, self.restarted, lambda c: continuation_family(c) == fam)
        if s.name in self.retried:  # once every other gait's first attempt has finished
            return not self.others_busy(s, self.retried, lambda c: c.kind is PrimitiveKind.CYCLE)
        nb = self.neighbour_of.get(s.name)
        return (nb is None or nb in self.finished) and all(
            map(is_cycle_cached, gaits_needed(s, self.symmetric))
        )

    def send(self, pool: WorkerPool, spec: PrimitiveSpec) -> None:
        """Submit ``spec``'s task (or, a restart with nothing of its family verified, finish it
        as failed).
        """
        start_from = None
        if spec.name in self.restarted:
            start_from = _nearest_solved(spec, self.solved, self.stored, self.out)
            if start_from is None:  # nothing of its family verified: it failed
                self.k += 1
                self.finish(spec, self.restarted[spec.name])
                return
            self.resent.add(spec.name)
        nb = self.optima.get(self.neighbour_of.get(spec.name, ""))
        # a continued family is solved, not read: its members need the raw results
        in_family = spec.name in self.neighbour_of or spec.name in self.starts_others
        again = spec.name in self.retried
        others = [g for g in self.gaits if again and g != spec]
        send = gaits_to_send(spec, self.symmetric, others)
        fut = pool.submit(synthesise_in_worker, spec, spec.name in self.mirrored, nb,
                          self.reuse and not in_family, again, send, start_from)  # fmt: skip
        self.running[fut] = spec

    def requeue(self, spec: PrimitiveSpec, records: list[EntryRecord]) -> bool:
        """Whether a finished task is sent again later rather than written (logged)."""
        if _retry_gait(spec, records, self.gaits, self.retried):
            self.retried.add(spec.name)
            then = "the neighbouring gaits' solutions once they are solved"
        elif _restart_from_neighbour(spec, records, self.restarted):
            self.restarted[spec.name] = records
            then = "the nearest length of its family once the family is solved"
        else:
            return False
        self.log(f"[build] {spec.name}: {_failed_status(records)}; solved again from {then}")
        self.pending.append(spec)
        return True

    def finish(self, spec: PrimitiveSpec, records: list[EntryRecord]) -> None:
        """Count, report and write the records of one finished task."""
        self.finished.add(spec.name)
        if records[0].ok:
            self.solved[spec.name] = (spec, records[0].prim)
        result, records[0].result = records[0].result, None
        if records[0].ok and result is not None and spec.name in self.starts_others:
            self.optima[spec.name] = (spec, result)
        entries = _write_records(self.out, self.biped, spec, records, self.rows, self.log)
        st = records[0].stats
        self.progress.entry(
            self.k,
            f"[build {self.k}/{self.n_total}] {spec.name}: {st['status']}, "
            f"{st['iterations']} it, {st['wall']:.1f} s, "
            f"{time.perf_counter() - self.t_all:.0f} s elapsed",
            spec.name,
            ok=len(entries) == len(records),
        )

    def run(self, pool: WorkerPool) -> None:
        """Send every task whose turn it is, write what finishes, until nothing is left."""
        while self.pending or self.running:
            for spec in [s for s in self.pending if self.ready(s)]:
                self.pending.remove(spec)
                self.send(pool, spec)
            if (
                not self.running
                and not self.stalled
                and any(
                    s.name in self.restarted and s.name not in self.resent for s in self.pending
                )
            ):  # restarts wait for family members that join a failed gait: they finished
                self.stalled = True
                continue
            if not self.running:  # what is left joins a gait whose cycle failed
                for spec in self.pending:
                    self.rows.append(BuildRow(spec.name, "SKIPPED (its gait's cycle failed)"))
                return
            fut = pool.first_completed(self.running)
            spec = self.running.pop(fut)
            records = _task_records(fut, spec, self.log)
            if not self.requeue(spec, records):
                self.k += 1
                self.finish(spec, records)


def _write_records(
    out: Path,
    biped: Any,
    spec: PrimitiveSpec,
    records: list[EntryRecord],
    rows: list[BuildRow],
    log: Callable[[str], None],
) -> list[tuple[Any, Any, Any]]:
    """One finished task's summary rows (appended to ``rows``, each failure logged with its
    evidence), and its verified entries written to ``out`` as the single writer; the driver's
    cache then holds a written gait or turn closing as stored. Returns the entries written.
    """
    from .store import write_primitives

    entries = []
    for rec in records:
        cand, rep, st_row = rec.prim, rec.report, rec.stats
        if rep is None:
            rows.append(BuildRow(rec.label, f"FAILED ({rec.status})", st_row["iterations"],
                                 st_row["wall"]))  # fmt: skip
            continue
        cand.spec_hash = spec.spec_hash
        cand.spec_text = spec.to_toml()
        cand.verification = rep.to_dict()
        ok = rec.ok
        rows.append(
            BuildRow(
                cand.name,
                "verified" if ok else "FAILED verification",
                st_row["iterations"],
                st_row["wall"],
                rep.mechanical_energy,
                rep.min_zmp_margin,
            )
        )
        if ok:
            entries.append((cand, rec.samples, rep))
        else:  # the evidence, not only the verdict
            log(f"[build] {cand.name}: FAILED verification: " + "; ".join(rec.why()))
    if entries:
        try:
            write_primitives(out, biped, entries, replace=True)
        except DatabaseError as exc:  # e.g. a moving flag whose stored state differs
            log(f"[build] {spec.name}: not written: {exc}")
            for cand, _, _ in entries:
                row = next(r for r in reversed(rows) if r.name == cand.name)
                row.status = "FAILED (not written)"
            return []
        # the driver's cache holds the gait as stored, whoever solved it
        if spec.kind is PrimitiveKind.CYCLE and len(entries) == len(records):
            restore_cycle(out, biped, spec)
        if defines_its_start(spec) and records[0].ok:
            restore_turn_closing(out, spec)
            install_gaits(start for rec in records for start in rec.starts)
    return entries


def _retry_gait(
    spec: PrimitiveSpec, records: list[EntryRecord], gaits: list[PrimitiveSpec], retried: set
) -> bool:
    """Whether the build sends gait ``spec`` again (once): its cycle or its right half failed
    from every start of the first attempt, and the library has other gaits whose solutions may
    start it (:func:`_from_neighbours`), which the
    driver lets finish first. Nothing of the first attempt is written or counted.
    """
    if spec.kind is not PrimitiveKind.CYCLE or spec.name in retried:
        return False
    if all(r.ok for r in records):
        return False
    return any(g.name != spec.name for g in gaits)


def _restart_from_neighbour(
    spec: PrimitiveSpec, records: list[EntryRecord], restarted: dict[str, Any]
) -> bool:
    """Whether the build sends ``spec`` again (once) from the nearest verified length of its
    family (:func:`~.solving.continuation_family`): its own solve failed from every start (a
    moving stop that exceeded its iterations, say), and it is no cycle (those have
    :func:`_retry_gait`). Nothing of the first attempt is written or counted.
    """
    if spec.kind is PrimitiveKind.CYCLE or spec.name in restarted or records[0].ok:
        return False
    return continuation_family(spec) is not None


def _nearest_solved(
    spec: PrimitiveSpec,
    solved: dict[str, tuple[PrimitiveSpec, Any]],
    stored: dict[str, PrimitiveSpec] | None = None,
    out: Path | None = None,
) -> Any:
    """The verified primitive of ``spec``'s family nearest in step length (None if none):
    solved in this run, or stored in ``out`` by an earlier one (the specs ``stored``).
    """
    from .database import open_database

    fam = continuation_family(spec)
    near = [
        (abs(s.step_length - spec.step_length), name, prim)
        for name, (s, prim) in solved.items()
        if continuation_family(s) == fam and name != spec.name
    ]
    near += [
        (abs(s.step_length - spec.step_length), name, None)
        for name, s in (stored or {}).items()
        if continuation_family(s) == fam and name != spec.name
    ]
    if not near:
        return None
    _, name, prim = min(near, key=lambda x: x[:2])
    if prim is None:
        with open_database(out) as db:
            prim = db.primitive(name)
    return prim


def _failed_status(records: list[EntryRecord]) -> str:
    """What failed in a gait's records, for the log line."""
    for r in records:
        if not r.ok:
            why = r.why() if r.report is None else [r.status, *r.why()]
            return f"{r.label} failed ({'; '.join(why)})"
    return "failed"


def specs_to_mirror(specs: Iterable[PrimitiveSpec]) -> set[str]:
    """Names of the specifications whose mirror image is built too: all, except where a
    specification of the mirror image's name is given explicitly (that one is solved instead,
    so two entries never compete for one name).
    """
    from ..motion.mirror import mirror_name

    specs = list(specs)
    explicit = {s.name for s in specs}
    return {s.name for s in specs if mirror_name(s.name) not in explicit}
