"""The primitive library's build: the solve-verify-retry policy, the workers and the driver.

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
import sys
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..check.standard import STANDARD
from ..errors import DatabaseError
from ..model.robot import Side
from ..motion.primitive import PrimitiveKind
from ..synthesis.spec import PrimitiveSpec
from ..synthesis.synthesizer import synthesizer_for
from .expand import expand_library, folder_specs

__all__ = [
    "BuildProgress",
    "BuildRow",
    "build_library",
    "clock",
    "continuation_family",
    "continuation_order",
    "expand_library",
    "folder_specs",
    "gaits_needed",
    "progress_bar",
    "solve_in_worker",
    "solve_verified",
    "specs_to_mirror",
    "stored_names",
    "synthesise_in_worker",
]


# ---------------------------------------------------------------------------------------------
# workers
# ---------------------------------------------------------------------------------------------
def solve_in_worker(
    spec: PrimitiveSpec,
    guess: Any = None,
    task_space: bool = False,
    neighbour: tuple[PrimitiveSpec, Any] | None = None,
) -> tuple[Any, dict[str, Any], Any]:
    """Solve one specification (run in a worker process); returns (primitive, solver stats,
    the raw :class:`~..synthesis.solve.SolveResult`).

    ``guess``: a primitive of the same phase structure whose joint trajectory starts Ipopt
    (:meth:`PrimitiveSynthesizer.guess_from`), e.g. the mirror image of the left-foot solution;
    ``task_space``: start from the task-space guess instead of the default one; ``neighbour``:
    ``(spec, result)`` of a solved specification of the same family
    (:func:`continuation_family`), whose optimum is continued to this one
    (:class:`~..synthesis.solve.Neighbour`).
    """
    from ..synthesis.solve import Neighbour

    os.environ.setdefault("OMP_NUM_THREADS", "1")
    syn = synthesizer_for(spec)
    t0 = time.perf_counter()
    start = "default"
    if neighbour is not None:
        nb_spec, nb_result = neighbour
        x0, start = Neighbour(nb_spec, nb_result), f"continued from {nb_spec.name}"
    elif guess is not None:
        x0, start = syn.guess_from(spec, guess), f"joints of {guess.name}"
    else:
        x0 = syn.task_space_guess(spec) if task_space else None
        start = "task-space" if task_space else start
    prim, res = syn.solve(spec, warm_start=x0)
    prim.stats["start"] = start
    return prim, _solve_stats(res, time.perf_counter() - t0), res


def _solve_stats(res, wall: float) -> dict[str, Any]:
    """The record's solver statistics of one solve (``wall``: its wall time [s])."""
    return {
        "found": res.found,
        "status": res.status,
        "iterations": res.iterations,
        "solve_time": res.solve_time,
        "build_time": res.build_time,
        "wall": wall,
    }


def _solved_and_verified(spec: PrimitiveSpec, **start: Any) -> dict[str, Any]:
    """Solve a specification, then sample and verify the result (in a worker): a record, with
    the raw solve result under ``result``.
    """
    prim, st, res = solve_in_worker(spec, **start)
    return {**_verified(prim, st, synthesizer_for(spec), spec), "result": res}


def _verified(prim, st: dict[str, Any], syn, spec: PrimitiveSpec) -> dict[str, Any]:
    from ..check.verify import verify

    if not st["found"]:
        return {"prim": prim, "samples": None, "report": None, "joins": False, "stats": st}
    t0 = time.perf_counter()
    samples = prim.sample(syn.biped)
    rep = verify(prim, syn.biped, samples)
    joins = _joins_flags(prim, syn, spec)
    st = {**st, "verify_time": time.perf_counter() - t0}
    return {"prim": prim, "samples": samples, "report": rep, "joins": joins, "stats": st}


def _ok(rec: dict[str, Any]) -> bool:
    return rec["report"] is not None and rec["report"].passed and rec["joins"]


def _second_start(first: dict[str, Any], spec: PrimitiveSpec, **start: Any) -> dict[str, Any]:
    """When ``first`` failed, the record of a solve from another start, if that one passes."""
    if _ok(first):
        return first
    again = _solved_and_verified(spec, **start)
    if not _ok(again):
        return first
    again["stats"] = {**again["stats"], "wall": first["stats"]["wall"] + again["stats"]["wall"]}
    return again


def solve_verified(
    spec: PrimitiveSpec, neighbour: tuple[PrimitiveSpec, Any] | None = None
) -> dict[str, Any]:
    """Solve a specification, sample and verify the result; if it fails verification, solve it
    once more from the task-space guess (another local optimum of the same NLP) and keep that
    one if it passes. With a ``neighbour`` (see :func:`solve_in_worker`) the first start is
    that neighbour's optimum continued, the default guess the second. A record (see
    :func:`synthesise_in_worker`); used by ``wpsynth solve`` and the library build alike.
    """
    if neighbour is None:
        first = _solved_and_verified(spec)
    else:
        first = _second_start(_solved_and_verified(spec, neighbour=neighbour), spec)
    return _second_start(first, spec, task_space=True)


def continuation_family(spec: PrimitiveSpec) -> str | None:
    """The family of specifications that differ from ``spec`` only in the step length (a
    transition's two lengths by the same change), or None for one solved on its own: a cycle
    or a turn closing, which define moving joins (solved cold, cached once).

    The library build solves the middle length of a family cold and continues its optimum
    outwards, length by length (:func:`continuation_order`).
    """
    import json

    if spec.kind is PrimitiveKind.CYCLE or spec.is_turn_closing:
        return None
    change = None if spec.end_step_length is None else spec.end_step_length - spec.step_length
    end = None if change is None else round(change, 9)
    key = spec.with_changes(step_length=0.0, explicit_name=None, end_step_length=end)
    return json.dumps(key.to_data(), sort_keys=True)


def continuation_order(specs: Iterable[PrimitiveSpec]) -> dict[str, str]:
    """For each specification that is continued, the name of the one it starts from: the
    neighbouring length towards the middle of its family (:func:`continuation_family`).
    """
    families: dict[str, list[PrimitiveSpec]] = {}
    for spec in specs:
        key = continuation_family(spec)
        if key is not None:
            families.setdefault(key, []).append(spec)
    out: dict[str, str] = {}
    for members in families.values():
        members.sort(key=lambda s: s.step_length)
        mid = (len(members) - 1) // 2
        for i, spec in enumerate(members):
            if i != mid:
                out[spec.name] = members[i + 1 if i < mid else i - 1].name
    return out


def synthesise_in_worker(
    spec: PrimitiveSpec,
    mirror: bool,
    neighbour: tuple[PrimitiveSpec, Any] | None = None,
    reuse: bool = False,
    retry: bool = False,
) -> list[dict[str, Any]]:
    """Solve, sample and verify one specification and, with ``mirror``, its mirror image (run
    in a worker process, so that the driver only checks and writes).

    ``retry`` (a cycle the driver sends again once every other gait is solved, see
    :func:`build_library`): its cycle or right half starts from the neighbouring gaits'
    solutions only (the default and task-space starts failed the first time).

    Returns one record per candidate: ``prim``, ``samples``, ``report`` (a
    :class:`~wpsynth.check.verify.VerificationReport`, None if the solve failed), ``joins`` (it
    starts and ends at its flags' cached postures) and ``stats`` (solver statistics, walls of
    every solve it took summed). A primitive that fails verification is solved once more from
    the task-space guess (another local optimum of the same NLP); a mirror image of an
    asymmetric robot that fails verification or does not join is re-solved from the mirror
    image's joint trajectory, and then from the task-space guess. ``neighbour``: see
    :func:`solve_verified`; the first record keeps the raw result of its solve (``result``).
    ``reuse``: take the primitives from the cache of solved primitives (:mod:`.solved`) when it
    has them, verified again. Solved ones are stored there once they pass, with or without
    ``reuse`` (not continued solves, cycles and turn closings).
    """
    from ..motion.mirror import mirror_primitive
    from .solved import store_solved

    syn = synthesizer_for(spec)
    if spec.kind is PrimitiveKind.CYCLE:
        return _cycle_records(spec, syn, mirror, retry)
    cacheable = neighbour is None and not _defines_its_start(spec)
    if reuse and cacheable:
        cached = _solved_records(spec, syn, mirror)
        if cached is not None:
            return cached
    if _defines_its_start(spec):
        first = _turn_closing_record(spec, syn)
    else:
        first = solve_verified(spec, neighbour)
    out = [first]
    if mirror and first["report"] is not None:
        mspec = spec.mirrored()
        rec = _verified(mirror_primitive(first["prim"], syn.biped), first["stats"], syn, mspec)
        if not _ok(rec):
            rec = _second_start(rec, mspec, guess=rec["prim"])
            rec = _second_start(rec, mspec, task_space=True)
        out.append(rec)
    elif mirror:
        out.append({**first, "prim": mirror_primitive(first["prim"], syn.biped)})
    for rec in out[1:]:  # only the first's raw result may be continued from
        rec.pop("result", None)
    if cacheable and all(map(_ok, out)):
        store_solved(spec, syn.biped, mirror, [rec["prim"] for rec in out])
    return out


def _cached_stats(prim, status: str) -> dict[str, Any]:
    """The record's statistics of a primitive read from a cache (no solve now; ``iterations``
    are those of the solve that produced it, its stored statistics keep the rest).
    """
    return {"found": True, "status": status, "wall": 0.0, "solve_time": 0.0, "build_time": 0.0,
            "iterations": int(prim.stats.get("iterations", -1))}  # fmt: skip


def _solved_records(spec: PrimitiveSpec, syn, mirror: bool) -> list[dict[str, Any]] | None:
    """The records of ``spec``'s primitives from the cache of solved primitives, sampled and
    verified again (in a worker); None when the cache lacks them or one of them no longer
    passes (then it is solved again).
    """
    from .solved import load_solved

    prims = load_solved(spec, syn.biped, mirror)
    if prims is None:
        return None
    out = []
    for i, prim in enumerate(prims):
        st = _cached_stats(prim, "from the cache of solved primitives (verified again)")
        rec = _verified(prim, st, syn, spec if i == 0 else spec.mirrored())
        if not _ok(rec):
            return None
        out.append(rec)
    return out


def _cycle_records(
    spec: PrimitiveSpec, syn, mirror: bool, retry: bool = False
) -> list[dict[str, Any]]:
    """A moving gait (in a worker): its cycle solved and verified once and cached (or read
    from the cache), then split into the moving step and ZMP shift, each verified, with their
    mirror images. The cycle's starts: the default guess, the task-space guess, then every
    cached cycle of a neighbouring length (only those with ``retry``).
    """
    from ..motion.mirror import mirror_primitive
    from ..synthesis.cycle import canonical_cycle, split_cycle

    canon = canonical_cycle(spec, spec.step_length)

    def solve() -> dict[str, Any]:
        rec = _not_solved(canon) if retry else solve_verified(canon)
        return rec if _ok(rec) else _from_neighbours(canon, canon, syn, rec)

    cycle, st, rec = _cached_or_solved(canon, solve, "cached cycle")
    if cycle is None:
        return [rec]
    _, step, shift = split_cycle(syn.biped, canon, cycle)
    out = [_verified(p, st, syn, spec) for p in (step, shift)]
    if mirror and syn.biped.is_mirror_symmetric:
        out += [_verified(mirror_primitive(p, syn.biped), st, syn, spec) for p in (step, shift)]
    elif mirror:
        out += _right_half_records(canon, cycle, syn, spec, retry)
    return out


def _not_solved(spec: PrimitiveSpec) -> dict[str, Any]:
    """The record of a start not taken (a retry skips the starts that failed before)."""
    st = {"found": False, "status": "not solved (retry from the neighbouring gaits)",
          "iterations": 0, "solve_time": 0.0, "build_time": 0.0, "wall": 0.0}  # fmt: skip
    return {"prim": None, "name": spec.name, "samples": None, "report": None, "joins": False,
            "stats": st}  # fmt: skip


def _cached_or_solved(
    spec: PrimitiveSpec, solve: Callable[[], dict[str, Any]], status: str
) -> tuple[Any, dict[str, Any], dict[str, Any] | None]:
    """A solution that defines moving joins (a cycle, a right half, a turn closing): from the
    cache, else ``solve()``d (a record) and, if it passes, cached (never solved again).
    Returns ``(primitive or None if the solve failed, stats, the solve's record or None if
    cached)``; a cached one's stats say ``status``.
    """
    from ..synthesis.cycle import load_cycle, store_cycle

    prim = load_cycle(spec)
    if prim is not None:
        return prim, _cached_stats(prim, status), None
    rec = solve()
    if not _ok(rec):
        return None, rec["stats"], rec
    store_cycle(spec, rec["prim"])
    return rec["prim"], rec["stats"], rec


def _right_half_records(
    canon: PrimitiveSpec, cycle, syn, spec, retry: bool = False
) -> list[dict[str, Any]]:
    """The other foot's half of a gait of a robot that is not mirror-symmetric (in a
    worker): the right half (:func:`~..synthesis.cycle.right_half`) solved from the mirror
    image of the cycle, then from the task-space guess, then from the cached right halves of
    the neighbouring gaits, nearest first (only those with ``retry``); cached like the cycle,
    never solved again; split into the right-foot moving step and ZMP shift, each verified.
    """
    from ..motion.mirror import mirror_primitive
    from ..synthesis.cycle import mirror_state, right_half, split_cycle, split_parts

    right = right_half(canon)

    def solve() -> dict[str, Any]:
        if retry:
            rec = _not_solved(right)
        else:
            rec = _solved_and_verified(right, guess=mirror_primitive(cycle, syn.biped))
            rec = _second_start(rec, right, task_space=True)
        return rec if _ok(rec) else _from_neighbours(canon, right, syn, rec, half=True)

    prim, st, rec = _cached_or_solved(right, solve, "cached right half")
    if prim is None:
        return [rec]
    lift = split_cycle(syn.biped, canon, cycle)[0].liftoff  # the right half ends there
    parts = split_parts(
        canon.with_changes(swing=Side.RIGHT), prim, mirror_state(syn.biped, lift), lift
    )
    return [_verified(p, st, syn, spec) for p in parts]


def _defines_its_start(spec: PrimitiveSpec) -> bool:
    """Whether ``spec`` is a canonical (left-foot) turn closing, whose free start defines its
    turned join (its mirror image must start in that join's mirrored state like any other).
    """
    return spec.is_turn_closing and spec.swing is Side.LEFT


def _turn_closing_record(spec: PrimitiveSpec, syn) -> dict[str, Any]:
    """A canonical turn closing (in a worker), like a cycle: solved, verified and cached once;
    a cached one is never solved again (the primitives that join its turned join are pinned to
    the cached state).
    """
    from dataclasses import replace

    canon = spec.turn_closing_spec(spec.step_length, spec.start_yaw)
    cached, st, rec = _cached_or_solved(canon, lambda: solve_verified(spec),
                                        "cached turn closing")  # fmt: skip
    if rec is not None:  # solved here (passed or not)
        return rec
    return _verified(replace(cached, name=spec.name), st, syn, spec)


def _from_neighbours(
    canon: PrimitiveSpec, target: PrimitiveSpec, syn, first: dict[str, Any], half: bool = False
) -> dict[str, Any]:
    """``target`` (the cycle ``canon`` or, with ``half``, its right half) after its own starts
    failed, solved once more from the same solution of each neighbouring gait in the cache
    (the same robot and phases), nearest step length first, its joint trajectory as the
    starting point; the first that passes, else ``first``.
    """
    from ..synthesis.cycle import cached_cycle_lengths, canonical_cycle, load_cycle, right_half

    for L in cached_cycle_lengths(canon):
        near = canonical_cycle(canon, L)
        other = load_cycle(right_half(near) if half else near)
        if other is None:  # not solved (yet), or another discretisation
            continue
        t0 = time.perf_counter()
        prim, res = syn.solve(target, warm_start=syn.guess_from(target, other))
        st = _solve_stats(res, first["stats"]["wall"] + time.perf_counter() - t0)
        rec = _verified(prim, st, syn, target)
        if _ok(rec):
            prim.stats["start"] = f"joints of {other.name} (L = {L:.3f} m)"
            return rec
    return first


def gaits_needed(spec: PrimitiveSpec, symmetric: bool = True) -> list[PrimitiveSpec]:
    """The cached solutions whose states ``spec``'s primitive joins (none for a static one):
    the canonical cycles of its gaits (and, for a robot that is not ``symmetric``, their right
    cycles) and, for a turned join, the canonical turn closing that defines it.
    """
    from ..motion.flags import MovingFlag
    from ..synthesis.cycle import canonical_cycle, right_half, turn_closing_of
    from ..synthesis.layouts import primitive_flags

    if not spec.moving or spec.kind is PrimitiveKind.CYCLE:
        return []
    out = [canonical_cycle(spec, L) for L in dict.fromkeys((spec.step_length, spec.to_length))]
    if not symmetric:
        out += [right_half(c) for c in out]
    flags = primitive_flags(spec)
    if _defines_its_start(spec):
        flags = flags[1:]  # its own start defines its turned join
    out += [turn_closing_of(spec, f) for f in flags if isinstance(f, MovingFlag) and f.yaw]
    return out


def stored_names(spec: PrimitiveSpec) -> list[str]:
    """The database entries a specification writes (a cycle: its moving step and shift)."""
    if spec.kind is PrimitiveKind.CYCLE:
        return [
            spec.with_changes(kind=k).name for k in (PrimitiveKind.STEP, PrimitiveKind.ZMP_SHIFT)
        ]
    return [spec.name]


@dataclass
class BuildRow:
    """One line of the build summary."""

    name: str
    status: str
    iterations: int | None = None
    seconds: float | None = None
    energy: float | None = None
    margin: float | None = None


class _Pool:
    """A process pool, or a Dask distributed client when a scheduler address is given."""

    def __init__(self, workers: int, scheduler: str | None) -> None:
        self.dask = None
        if scheduler:
            from dask.distributed import Client

            self.dask = Client(scheduler)
        else:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor

            self.pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"))

    def submit(self, fn: Callable, *args):
        if self.dask is not None:
            return self.dask.submit(fn, *args, pure=False)
        return self.pool.submit(fn, *args)

    def first_completed(self, futures: Iterable):
        """One of ``futures`` that has finished (waits for the first)."""
        if self.dask is not None:
            from dask.distributed import wait
        else:
            from concurrent.futures import wait
        done, _ = wait(list(futures), return_when="FIRST_COMPLETED")
        return next(iter(done))

    def as_completed(self, futures: Iterable):
        if self.dask is not None:
            from dask.distributed import as_completed

            return as_completed(list(futures))
        from concurrent.futures import as_completed

        return as_completed(list(futures))

    def close(self) -> None:
        if self.dask is not None:
            self.dask.close()
        else:
            self.pool.shutdown(cancel_futures=True)


def clock(seconds: float) -> str:
    """``m:ss`` (or ``h:mm:ss``) of a duration [s]."""
    sec = max(0, round(seconds))
    h, rest = divmod(sec, 3600)
    m, sec = divmod(rest, 60)
    return f"{h}:{m:02d}:{sec:02d}" if h else f"{m}:{sec:02d}"


def progress_bar(done: int, total: int, elapsed: float, width: int = 24) -> str:
    """One line of the build's progress: bar, done/total, elapsed time and the ETA (elapsed per
    finished entry times the entries left; ``--:--`` before the first one).
    """
    frac = done / total if total else 1.0
    fill = round(width * frac)
    eta = clock(elapsed / done * (total - done)) if done else "--:--"
    return (
        f"[build] [{'#' * fill}{'.' * (width - fill)}] {done}/{total} "
        f"{100 * frac:3.0f}%  elapsed {clock(elapsed)}  ETA {eta}"
    )


class BuildProgress:
    """Reports a build on ``stream``: on a terminal, one line rewritten after a carriage return
    (the bar of :func:`progress_bar` and the last entry), other messages printed above it;
    elsewhere (logs, CI), or with a ``log`` function, the plain per-entry lines.
    """

    def __init__(self, total: int, log: Callable[[str], None] | None = None, stream: Any = None):
        self.stream = stream if stream is not None else sys.stderr
        self.tty = log is None and bool(getattr(self.stream, "isatty", lambda: False)())
        self.log = log or (lambda m: print(m, file=self.stream, flush=True))
        self.total = total
        self.t0 = time.perf_counter()
        self.shown = False
        self.done, self.last = 0, ""

    def message(self, msg: str) -> None:
        """A line that stays (above the bar on a terminal)."""
        if self.tty and self.shown:
            self.stream.write("\r\x1b[K")
        self.log(msg)
        if self.tty and self.shown:
            self._draw(self.last)

    def entry(self, done: int, line: str, name: str, ok: bool = True) -> None:
        """Entry ``done`` of ``total`` is finished: ``line`` in logs, the bar on a terminal (and
        ``line`` above it when the entry failed).
        """
        if not self.tty:
            self.log(line)
            return
        self.done, self.last = done, name
        if not ok:
            self.message(line)
        self._draw(name)

    def _draw(self, name: str) -> None:
        bar = progress_bar(self.done, self.total, time.perf_counter() - self.t0)
        self.stream.write(f"\r\x1b[K{bar}  {name}")
        self.stream.flush()
        self.shown = True

    def close(self) -> None:
        """End the updating line."""
        if self.tty and self.shown:
            self.stream.write("\n")
            self.stream.flush()
            self.shown = False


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
) -> list[BuildRow]:
    """Build (or resume) the database of a robot folder; returns the summary rows.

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
    from ..motion.mirror import mirror_name
    from .database import open_database, write_primitives

    specs = folder_specs(folder)
    out = Path(output)
    out.parent.mkdir(parents=True, exist_ok=True)
    done: dict[str, str] = {}
    if out.exists():
        with open_database(out) as db:
            done = db.spec_hashes()
    biped = load_robot(specs[0].robot_path)
    rows: list[BuildRow] = []
    todo = []
    mirrored = specs_to_mirror(specs) if mirror else set()
    for spec in specs:
        own = stored_names(spec)
        names = own + ([mirror_name(n) for n in own] if spec.name in mirrored else [])
        if all(done.get(n) == spec.spec_hash for n in names):
            rows.append(BuildRow(spec.name, "stored"))
            if spec.kind is PrimitiveKind.CYCLE:
                _restore_cycle(out, biped, spec)
            if _defines_its_start(spec):
                _restore_turn_closing(out, spec)
            continue
        todo.append(spec)
    n_total = len(todo)
    progress = BuildProgress(n_total, log)
    log = progress.message
    workers = workers or max(1, min(os.cpu_count() or 1, n_total))
    log(
        f"[build] {len(specs)} specifications, {len(specs) - n_total} already stored; "
        f"solving {n_total} on {'dask ' + scheduler if scheduler else f'{workers} processes'}"
    )
    # compile the per-sample functions once, here, before the workers load them
    from ..synthesis.compiled import CompiledRobot
    from ..synthesis.cycle import is_cycle_cached
    from ..synthesis.layouts import layout_of, sample_kinds

    kinds = [kind for spec in todo for kind in sample_kinds(spec)]
    t_compile = CompiledRobot(biped).ensure(kinds)
    if t_compile:
        log(f"[build] compiled the per-sample functions of {biped.name} in {t_compile:.1f} s")
    pool = _Pool(workers, scheduler)
    symmetric = biped.is_mirror_symmetric
    t_all = time.perf_counter()
    try:
        # cycles first (the moving primitives join their states), then longest first (start
        # and stop have four or five phases, a ZMP shift one), so that no worker is left with
        # a long solve while the other has nothing to do; a primitive that joins a moving gait
        # waits until that gait's cycle is cached
        order = sorted(
            todo,
            key=lambda s: (
                s.kind is not PrimitiveKind.CYCLE,
                -sum(s.phases[p.name].samples for p in layout_of(s)),
            ),
        )
        pending = list(order)
        running: dict[Any, PrimitiveSpec] = {}
        neighbour_of = continuation_order(todo) if continuation else {}
        starts_others = set(neighbour_of.values())
        finished: set[str] = set()
        optima: dict[str, tuple[PrimitiveSpec, Any]] = {}  # name -> (spec, SolveResult)

        gaits = [s for s in order if s.kind is PrimitiveKind.CYCLE]
        retried: set[str] = set()  # gaits sent again, from their neighbours' solutions

        def ready(s: PrimitiveSpec) -> bool:
            if s.name in retried:  # once every other gait's first attempt has finished
                first = [c for c in pending if c.name not in retried]
                busy = [*first, *running.values()]
                return not any(c.kind is PrimitiveKind.CYCLE and c.name != s.name for c in busy)
            nb = neighbour_of.get(s.name)
            return (nb is None or nb in finished) and all(
                map(is_cycle_cached, gaits_needed(s, symmetric))
            )

        k = 0
        while pending or running:
            for spec in [s for s in pending if ready(s)]:
                pending.remove(spec)
                nb = optima.get(neighbour_of.get(spec.name, ""))
                # a continued family is solved, not read: its members need the raw results
                in_family = spec.name in neighbour_of or spec.name in starts_others
                fut = pool.submit(synthesise_in_worker, spec, spec.name in mirrored, nb,
                                  reuse and not in_family, spec.name in retried)  # fmt: skip
                running[fut] = spec
            if not running:  # what is left joins a gait whose cycle failed
                for spec in pending:
                    rows.append(BuildRow(spec.name, "SKIPPED (its gait's cycle failed)"))
                break
            fut = pool.first_completed(running)
            spec = running.pop(fut)
            k += 1
            records = fut.result()
            if _retry_gait(spec, records, gaits, retried):
                k -= 1
                log(
                    f"[build] {spec.name}: {_failed_status(records)}; solved again from the "
                    "neighbouring gaits' solutions once they are solved"
                )
                retried.add(spec.name)
                pending.append(spec)
                continue
            finished.add(spec.name)
            result = records[0].pop("result", None)
            if _ok(records[0]) and result is not None and spec.name in starts_others:
                optima[spec.name] = (spec, result)
            entries = []
            st = records[0]["stats"]
            for rec in records:
                cand, rep, st_row = rec["prim"], rec["report"], rec["stats"]
                if rep is None:
                    rows.append(
                        BuildRow(
                            rec.get("name") or cand.name,
                            f"FAILED ({st_row['status']})",
                            st_row["iterations"],
                            st_row["wall"],
                        )
                    )
                    continue
                cand.spec_hash = spec.spec_hash
                cand.spec_text = spec.to_toml()
                cand.verification = rep.to_dict()
                ok = rep.passed and rec["joins"]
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
                    entries.append((cand, rec["samples"], rep))
                else:  # the evidence, not only the verdict
                    why = rep.failures() or ["its boundary states do not join its flags"]
                    log(f"[build] {cand.name}: FAILED verification: " + "; ".join(why))
            if entries:
                try:
                    write_primitives(out, biped, entries, replace=True)
                except DatabaseError as exc:  # e.g. a moving flag whose stored state differs
                    log(f"[build] {spec.name}: not written: {exc}")
                    for cand, _, _ in entries:
                        row = next(r for r in reversed(rows) if r.name == cand.name)
                        row.status = "FAILED (not written)"
            progress.entry(
                k,
                f"[build {k}/{n_total}] {spec.name}: {st['status']}, {st['iterations']} it, "
                f"{st['wall']:.1f} s, {time.perf_counter() - t_all:.0f} s elapsed",
                spec.name,
                ok=len(entries) == len(records),
            )
    finally:
        pool.close()
        progress.close()
    log(f"[build] done in {time.perf_counter() - t_all:.1f} s -> {out}")
    return rows


def _retry_gait(
    spec: PrimitiveSpec, records: list[dict[str, Any]], gaits: list[PrimitiveSpec], retried: set
) -> bool:
    """Whether the build sends gait ``spec`` again (once): its cycle or its right half failed
    from every start of the first attempt, and the library has other gaits whose solutions may
    start it (:func:`_from_neighbours`), which the
    driver lets finish first. Nothing of the first attempt is written or counted.
    """
    if spec.kind is not PrimitiveKind.CYCLE or spec.name in retried:
        return False
    if all(_ok(r) for r in records):
        return False
    return any(g.name != spec.name for g in gaits)


def _failed_status(records: list[dict[str, Any]]) -> str:
    """What failed in a gait's records, for the log line."""
    for r in records:
        if not _ok(r):
            name = r.get("name") or r["prim"].name
            return f"{name} failed ({r['stats']['status']})"
    return "failed"


def _restore_turn_closing(out: Path, spec: PrimitiveSpec) -> None:
    """Put a stored turn closing back into the cache when the cache lost it (the openings
    join the state its start defines).
    """
    from ..synthesis.cycle import is_cycle_cached, store_cycle
    from .database import open_database

    canon = spec.turn_closing_spec(spec.step_length, spec.start_yaw)
    if not is_cycle_cached(canon):
        with open_database(out) as db:
            store_cycle(canon, db.primitive(spec.name))


def _restore_cycle(out: Path, biped, spec: PrimitiveSpec) -> None:
    """Put a stored gait's cycle back into the cache when the cache lost it (a resumed build
    on another machine): its moving step and shift, as stored, concatenated.
    """
    from ..motion.mirror import mirror_name
    from ..synthesis.cycle import (
        canonical_cycle,
        cycle_from_parts,
        load_cycle,
        right_half,
        store_cycle,
    )
    from .database import open_database

    canon = canonical_cycle(spec, spec.step_length)
    halves = [(canon, stored_names(spec))]
    if not biped.is_mirror_symmetric:  # its right half is stored as the right-foot parts
        halves.append((right_half(canon), [mirror_name(n) for n in stored_names(spec)]))
    missing = [(cycle, names) for cycle, names in halves if load_cycle(cycle) is None]
    if not missing:
        return
    with open_database(out) as db:
        for cycle, (step_name, shift_name) in missing:
            step, shift = db.primitive(step_name), db.primitive(shift_name)
            store_cycle(cycle, cycle_from_parts(cycle, step, shift))


def specs_to_mirror(specs: Iterable[PrimitiveSpec]) -> set[str]:
    """Names of the specifications whose mirror image is built too: all, except where a
    specification of the mirror image's name is given explicitly (that one is solved instead,
    so two entries never compete for one name).
    """
    from ..motion.mirror import mirror_name

    specs = list(specs)
    explicit = {s.name for s in specs}
    return {s.name for s in specs if mirror_name(s.name) not in explicit}


def _joins_flags(prim, syn, spec: PrimitiveSpec) -> bool:
    """Whether the primitive starts and ends in its flags' states (to 1e-9 in joint position,
    velocity and acceleration): the cached postures, or the moving flags' cycle states; at a
    moving join with its unloaded foot carrying nothing (:func:`_unloaded_at_join`).
    """
    import numpy as np

    from ..motion.flags import MovingFlag, parse_flag

    if prim.kind is PrimitiveKind.CYCLE:
        return True  # its ends define the flags
    ends = [(0.0, prim.start_flag), (prim.duration, prim.end_flag)]
    if _defines_its_start(spec):
        ends = ends[1:]  # its start defines the turned join
    for t, name in ends:
        flag = parse_flag(name)
        state = syn.state(flag, spec)
        for r, want in enumerate((state.q_joints, state.v_joints, state.a_joints)):
            if np.abs(prim.joints.evaluate([t], r)[0] - want).max() > STANDARD.flag_state_max:
                return False
        if isinstance(flag, MovingFlag) and not _unloaded_at_join(prim, syn.biped, t, flag):
            return False
    return True


def _unloaded_at_join(prim, biped, t: float, flag) -> bool:
    """Whether the foot that the moving ``flag`` unloads carries no wrench in ``prim`` at ``t``
    (within the gait's join limit; as sampled: the stance sole carries what the motion needs,
    recomputed with pinocchio, less the other foot's share, the feasible split nearest its
    stored forces, :func:`~..motion.primitive.split_ground_wrench`). With that foot unloaded the
    join's state alone fixes the split and the torques, so both sides of the join agree. A
    mirror image of a robot that is not mirror-symmetric fails here where the stored forces
    carry the weight (Talos: 8.8 N at the end of a mirrored ZMP shift), and is then solved.
    """
    import numpy as np

    from ..motion.primitive import sample_at

    S = sample_at(prim, biped, np.array([t]))
    wrench = np.asarray(S[f"contact_wrench_{flag.loaded_side.other.value}"])
    return bool(np.abs(wrench).max() <= STANDARD.join_wrench_max)
