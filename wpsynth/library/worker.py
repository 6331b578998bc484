"""What a library build's worker runs: one specification solved, mirrored, sampled and verified
(:func:`synthesise_in_worker`), through the policy of :mod:`.solving`; and the gaits' share of
it: a moving gait's cycle (and, for a robot that is not mirror-symmetric, its right half) and
a turn closing are solved once and cached, split into the entries that are stored, and tried
again from the neighbouring gaits' solutions. The driver (:mod:`.build`) sends each task the
solved gaits it joins as data (:func:`gaits_to_send`, :func:`install_gaits`) and puts every
stored gait back into its own cache (:func:`restore_cycle`, :func:`restore_turn_closing`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import replace
from pathlib import Path
from typing import Any

from ..model.robot import Side
from ..motion.primitive import PrimitiveKind
from ..synthesis.spec import PrimitiveSpec
from ..synthesis.synthesizer import synthesizer_for
from .solving import (
    EntryRecord,
    defines_its_start,
    solve_from,
    solve_stats,
    solve_verified,
    verified_record,
)

__all__ = [
    "gaits_needed",
    "gaits_to_send",
    "install_gaits",
    "restore_cycle",
    "restore_turn_closing",
    "stored_names",
    "synthesise_in_worker",
]


def synthesise_in_worker(
    spec: PrimitiveSpec,
    mirror: bool,
    neighbour: tuple[PrimitiveSpec, Any] | None = None,
    reuse: bool = False,
    retry: bool = False,
    gaits: tuple[tuple[PrimitiveSpec, Any], ...] = (),
    start_from: Any = None,
) -> list[EntryRecord]:
    """Solve, sample and verify one specification and, with ``mirror``, its mirror image (run
    in a worker process, so that the driver only checks and writes).

    ``start_from``: a verified primitive of the same family at another step length (sent again
    by the driver after this spec's own starts failed): its joint trajectory is the start, then
    refined where it fails between samples.

    ``gaits``: the solved gaits (cycles, right halves, turn closings) the task joins or starts
    from, sent by the driver as data (:func:`install_gaits`), so that a worker whose cache is
    not the driver's (a Dask worker on another machine) joins the same states.

    ``retry`` (a cycle the driver sends again once every other gait is solved, see
    :func:`build_library`): its cycle or right half starts from the neighbouring gaits'
    solutions only (the default and task-space starts failed the first time).

    Returns one record per candidate: ``prim``, ``samples``, ``report`` (a
    :class:`~wpsynth.check.verify.VerificationReport`, None if the solve failed), ``joins`` (it
    starts and ends at its flags' cached postures) and ``stats`` (solver statistics, walls of
    every solve it took summed). The starts follow :func:`~.solving.solve_from`: the default
    guess, then the task-space guess (another local optimum of the same NLP), then refined; a
    mirror image that fails verification or does not join (a robot that is not symmetric) is
    solved from its own joint trajectory, then from the task-space guess, then refined.
    ``neighbour``: see
    :func:`solve_verified`; the first record keeps the raw result of its solve (``result``).
    ``reuse``: take the primitives from the cache of solved primitives (:mod:`.solved`) when it
    has them, verified again. Solved ones are stored there once they pass, with or without
    ``reuse`` (not continued solves, cycles and turn closings).
    """
    from ..motion.mirror import mirror_primitive
    from .solved import store_solved

    install_gaits(gaits)
    syn = synthesizer_for(spec)
    if spec.kind is PrimitiveKind.CYCLE:
        return _cycle_records(spec, syn, mirror, retry)
    cacheable = neighbour is None and not defines_its_start(spec)
    if reuse and cacheable:
        cached = _solved_records(spec, syn, mirror)
        if cached is not None:
            return cached
    if defines_its_start(spec):
        first = _turn_closing_record(spec, syn)
    elif start_from is not None:
        first = solve_from(spec, [{"guess": start_from}])
    elif (paired := _paired_opening(spec, syn)) is not None:
        first = solve_from(spec, [{"guess": paired}, {}, {"task_space": True}])
    else:
        first = solve_verified(spec, neighbour)
    out = [first]
    if mirror and defines_its_start(spec.mirrored()):
        # a robot that is not mirror-symmetric: the right closing defines its own turned join;
        # it starts from the mirror image of the left one and, solved with its opening, from
        # the mirror image of the left pair's opening
        image = None if first.report is None else mirror_primitive(first.prim, syn.biped)
        pair = [mirror_primitive(p, syn.biped) for p in _pair_openings(spec, first)]
        out.append(_turn_closing_record(spec.mirrored(), syn, image, *pair[:1]))
    elif mirror and first.report is None and not syn.biped.is_mirror_symmetric:
        # the image of a failed solve is no start: the other foot's is solved on its own
        mspec = spec.mirrored()
        paired = _paired_opening(mspec, syn)
        starts = [{}, {"task_space": True}]
        out.append(solve_from(mspec, ([{"guess": paired}] if paired else []) + starts))
    elif mirror and first.report is not None:
        mspec = spec.mirrored()
        image = mirror_primitive(first.prim, syn.biped)
        rec = verified_record(image, first.stats, syn, mspec)
        paired = _paired_opening(mspec, syn)
        starts = [{"guess": image}, {"task_space": True}]
        rec = solve_from(mspec, ([{"guess": paired}] if paired else []) + starts, first=rec)
        out.append(rec)
    elif mirror:
        out.append(replace(first, prim=mirror_primitive(first.prim, syn.biped)))
    if len(out) == 2 and not out[0].ok and out[1].ok and not defines_its_start(spec):
        out[0] = _from_the_other_foot(spec, syn, out[0], out[1])
    for rec in out[1:]:  # only the first's raw result may be continued from
        rec.result = None
    if cacheable and all(r.ok for r in out):
        store_solved(spec, syn.biped, mirror, [rec.prim for rec in out])
    return out


def _from_the_other_foot(
    spec: PrimitiveSpec, syn, failed: EntryRecord, other: EntryRecord
) -> EntryRecord:
    """``spec`` (of a robot that is not mirror-symmetric) solved once more from the mirror image
    of its twin ``other``, which passed on its own where ``spec`` failed from every start (G1's
    left static ZMP shift at 0.30 m exceeded its iterations from the default, task-space and
    neighbouring starts; its right twin solved in 62 iterations): the new record if it passes,
    else ``failed``, its ``tried`` saying so.
    """
    from ..motion.mirror import mirror_primitive

    again = solve_from(spec, [{"guess": mirror_primitive(other.prim, syn.biped)}])
    if again.ok:
        again.stats = {**again.stats, "wall": again.stats["wall"] + failed.stats["wall"]}
        return again
    why = "; ".join(again.why()) or again.status
    failed.stats = {
        **failed.stats,
        "wall": failed.stats["wall"] + again.stats["wall"],
        "tried": [*failed.stats.get("tried", []), f"mirror image of {other.label}: {why}"],
    }
    return failed


def install_gaits(gaits: Iterable[tuple[PrimitiveSpec, Any]]) -> None:
    """Put each ``(spec, solved primitive)`` of ``gaits`` into this process' cache of solved
    gaits (:func:`~..synthesis.cycle.store_cycle`) where it lacks that spec; a cached one is
    never replaced (the primitives already built joined it).
    """
    from ..synthesis.cycle import is_cycle_cached, store_cycle

    for spec, prim in gaits:
        if not is_cycle_cached(spec):
            store_cycle(spec, prim)


def gaits_to_send(
    spec: PrimitiveSpec, symmetric: bool, others: Iterable[PrimitiveSpec] = ()
) -> tuple[tuple[PrimitiveSpec, Any], ...]:
    """The solved gaits in this (the driver's) cache that ``spec``'s task needs, as
    ``(spec, primitive)`` pairs for :func:`synthesise_in_worker`: those it joins
    (:func:`gaits_needed`) and, for a gait sent again from its neighbours, the cycles (and
    right halves) of the gaits ``others``.
    """
    from ..synthesis.cycle import canonical_cycle, load_cycle, right_half

    needed = gaits_needed(spec, symmetric)
    for g in others:
        canon = canonical_cycle(g, g.step_length)
        needed += [canon] if symmetric else [canon, right_half(canon)]
    # and, where the task solves a turn's opening, the opening solved with its closing
    needed += [o for s in (spec, spec.mirrored()) if (o := paired_opening_key(s, symmetric))]
    return tuple((g, p) for g in needed if (p := load_cycle(g)) is not None)


def paired_opening_key(spec: PrimitiveSpec, symmetric: bool) -> PrimitiveSpec | None:
    """For a turn's opening (a moving primitive that ends in a turned join and is not a
    closing): the cache key of the opening solved as one NLP with the closing that defines that
    join (:func:`~..synthesis.pair.opening_of` of that closing), else None.
    """
    from ..motion.flags import MovingFlag
    from ..synthesis.cycle import turn_closing_of
    from ..synthesis.layouts import primitive_flags
    from ..synthesis.pair import opening_of

    if not spec.moving or spec.kind is PrimitiveKind.CYCLE or spec.is_turn_closing:
        return None
    end = primitive_flags(spec)[1]
    if not isinstance(end, MovingFlag) or not end.yaw:
        return None
    return opening_of(turn_closing_of(spec, end, symmetric))


def _paired_opening(spec: PrimitiveSpec, syn) -> Any:
    """The opening solved with its closing (:func:`paired_opening_key`) as a start of
    ``spec``'s own solve, mirrored where its foot is the other one (a mirror-symmetric robot's
    canonical closing pairs with the right opening); None when there is none.
    """
    from ..motion.mirror import mirror_primitive
    from ..synthesis.cycle import load_cycle

    key = paired_opening_key(spec, syn.biped.is_mirror_symmetric)
    prim = None if key is None else load_cycle(key)
    if prim is None or key.swing is spec.swing:
        return prim
    return mirror_primitive(prim, syn.biped)


def _cached_stats(prim, status: str) -> dict[str, Any]:
    """The record's statistics of a primitive read from a cache (no solve now; ``iterations``
    are those of the solve that produced it, its stored statistics keep the rest).
    """
    return {"found": True, "status": status, "wall": 0.0, "solve_time": 0.0, "build_time": 0.0,
            "iterations": int(prim.stats.get("iterations", -1))}  # fmt: skip


def _solved_records(spec: PrimitiveSpec, syn, mirror: bool) -> list[EntryRecord] | None:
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
        rec = verified_record(prim, st, syn, spec if i == 0 else spec.mirrored())
        if not rec.ok:
            return None
        out.append(rec)
    return out


def _cycle_records(
    spec: PrimitiveSpec, syn, mirror: bool, retry: bool = False
) -> list[EntryRecord]:
    """A moving gait (in a worker): its cycle solved and verified once and cached (or read
    from the cache), then split into the moving step and ZMP shift, each verified, with their
    mirror images. The cycle's starts: the default guess, the task-space guess, then every
    cached cycle of a neighbouring length (only those with ``retry``).
    """
    from ..motion.mirror import mirror_primitive
    from ..synthesis.cycle import canonical_cycle, split_cycle

    canon = canonical_cycle(spec, spec.step_length)

    def solve() -> EntryRecord:
        rec = _not_solved(canon) if retry else solve_verified(canon)
        return rec if rec.ok else _from_neighbours(canon, canon, rec)

    cycle, st, rec = _cached_or_solved(canon, solve, "cached cycle")
    if cycle is None:
        return [rec]
    _, step, shift = split_cycle(syn.biped, canon, cycle)
    out = [verified_record(p, st, syn, spec) for p in (step, shift)]
    if mirror and syn.biped.is_mirror_symmetric:
        mirrors = [mirror_primitive(p, syn.biped) for p in (step, shift)]
        out += [verified_record(p, st, syn, spec) for p in mirrors]
    elif mirror:
        out += _right_half_records(canon, cycle, syn, spec, retry)
    return out


def _not_solved(spec: PrimitiveSpec) -> EntryRecord:
    """The record of a start not taken (a retry skips the starts that failed before)."""
    st = {"found": False, "status": "not solved (retry from the neighbouring gaits)",
          "iterations": 0, "solve_time": 0.0, "build_time": 0.0, "wall": 0.0}  # fmt: skip
    return EntryRecord(None, st, name=spec.name)


def _cached_or_solved(
    spec: PrimitiveSpec, solve: Callable[[], EntryRecord], status: str
) -> tuple[Any, dict[str, Any], EntryRecord | None]:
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
    if not rec.ok:
        return None, rec.stats, rec
    store_cycle(spec, rec.prim)
    return rec.prim, rec.stats, rec


def _right_half_records(
    canon: PrimitiveSpec, cycle, syn, spec, retry: bool = False
) -> list[EntryRecord]:
    """The other foot's half of a gait of a robot that is not mirror-symmetric (in a
    worker): the right half (:func:`~..synthesis.cycle.right_half`) solved from the mirror
    image of the cycle, then from the task-space guess, then from the cached right halves of
    the neighbouring gaits, nearest first (only those with ``retry``); cached like the cycle,
    never solved again; split into the right-foot moving step and ZMP shift, each verified.
    """
    from ..motion.mirror import mirror_primitive
    from ..synthesis.cycle import mirror_state, right_half, split_cycle, split_parts

    right = right_half(canon)

    def solve() -> EntryRecord:
        if retry:
            rec = _not_solved(right)
        else:
            image = mirror_primitive(cycle, syn.biped)
            rec = solve_from(right, [{"guess": image}, {"task_space": True}])
        return rec if rec.ok else _from_neighbours(canon, right, rec, half=True)

    prim, st, rec = _cached_or_solved(right, solve, "cached right half")
    if prim is None:
        return [rec]
    lift = split_cycle(syn.biped, canon, cycle)[0].liftoff  # the right half ends there
    parts = split_parts(
        canon.with_changes(swing=Side.RIGHT), prim, mirror_state(syn.biped, lift), lift
    )
    return [verified_record(p, st, syn, spec) for p in parts]


def _pair_openings(closing: PrimitiveSpec, rec: EntryRecord) -> list[Any]:
    """The opening solved with ``closing`` as one NLP: from its record, else from the cache (a
    closing read from the cache), else none.
    """
    from ..synthesis.cycle import load_cycle
    from ..synthesis.pair import opening_of

    if rec.starts:
        return [p for _, p in rec.starts]
    cached = load_cycle(opening_of(closing)) if closing.is_turn_closing else None
    return [] if cached is None else [cached]


def _turn_closing_record(spec: PrimitiveSpec, syn, guess=None, opening_guess=None) -> EntryRecord:
    """A turn closing that defines its start (in a worker), like a cycle: solved, verified and
    cached once (:func:`~..synthesis.cycle.canonical_closing`); a cached one is never solved
    again (the primitives that join its turned join are pinned to the cached state). ``guess``:
    the right closing of a robot that is not mirror-symmetric starts from the mirror image of
    the left one, then from the default and task-space guesses; ``opening_guess`` (the mirror
    image of the left pair's opening) and ``guess`` are the first start of the pair.
    """
    from dataclasses import replace

    from ..synthesis.cycle import canonical_closing

    starts = ([{"guess": guess}] if guess is not None else []) + [{}, {"task_space": True}]

    def solve() -> EntryRecord:
        return _with_its_opening(spec, syn, solve_from(spec, starts), opening_guess, guess)

    cached, st, rec = _cached_or_solved(canonical_closing(spec), solve, "cached turn closing")
    if rec is not None:  # solved here (passed or not)
        return rec
    return verified_record(replace(cached, name=spec.name), st, syn, spec)


def _with_its_opening(
    closing: PrimitiveSpec, syn, alone: EntryRecord, opening_guess=None, closing_guess=None
) -> EntryRecord:
    """The closing solved as one NLP with its opening (:func:`~..synthesis.pair.solve_turn_pair`):
    first from the pair ``(closing_guess, opening_guess)`` when both are given (the mirror
    images of the left pair, for the right pair of a robot that is not mirror-symmetric: one
    consistent pair, its halves already joined), then from ``alone`` (its own solve, free
    start) with ``opening_guess`` (if given), then with the gait's straight half of the
    opening's foot; each refined like any solve (:func:`_pair_refined`). Returns the first
    record whose halves both verify, carrying the opening as a start (``starts``); else
    ``alone``, its ``tried`` saying why no pair was kept.
    """
    from ..synthesis.pair import opening_of

    opening = opening_of(closing)
    c_guess = alone.prim if alone.report is not None else None
    starts = [
        (g.name, c_guess, g) for g in (opening_guess, _straight_half(opening, syn)) if g is not None
    ]
    if closing_guess is not None and opening_guess is not None:
        starts.insert(0, ("mirror images of the left pair", closing_guess, opening_guess))
    tried, wall = [], alone.stats["wall"]
    for what, c_start, o_guess in starts:
        rec, why, wall = _pair_refined(closing, opening, syn, (c_start, o_guess), wall)
        if rec is not None:
            rec.stats = {**rec.stats, "tried": [f"alone: {'; '.join(alone.why()) or 'passed'}",
                                                *tried]}  # fmt: skip
            return rec
        tried.append(f"with its opening as one NLP from {what}: {why}")
    # the pairs' time counts: the task took it, whichever record is kept
    alone.stats = {**alone.stats, "wall": wall, "tried": [*alone.stats.get("tried", []), *tried]}
    return alone


def _pair_refined(
    closing: PrimitiveSpec, opening: PrimitiveSpec, syn, guesses, wall: float
) -> tuple[EntryRecord | None, str, float]:
    """The pair solved from ``guesses`` (closing, opening) and refined like any solve
    (:func:`~.solving.refined_spec`: the phases where a half fails a check between samples get
    more samples, the pair solved again from its last solution, at most
    :data:`~.solving.REFINE_ROUNDS` times): the closing's record, carrying the opening as a
    start, when both halves verify, else None; why the last one failed; and ``wall`` plus the
    time these solves took.
    """
    import time

    from ..check.verify import verify
    from ..synthesis.pair import solve_turn_pair
    from .solving import REFINE_ROUNDS, phase_changes, refined_spec

    specs, why = (closing, opening), ""
    for _ in range(1 + REFINE_ROUNDS):
        t0 = time.perf_counter()
        try:
            po, pc, res = solve_turn_pair(syn, specs[0], guesses[0], specs[1], guesses[1])
        except (ValueError, LookupError) as exc:  # another phase structure, a gait not solved
            return None, f"not solved: {exc}", wall
        wall += time.perf_counter() - t0
        rec = verified_record(pc, solve_stats(res, wall), syn, specs[0])
        if not res.found:
            return None, "; ".join(rec.why()), wall
        rec_o = EntryRecord(po, {}, report=verify(po, syn.biped, po.sample(syn.biped)))
        if rec.ok and rec_o.report.passed:
            if specs[0] is not closing:
                pc.stats["refined"] = phase_changes(closing, specs[0])
            rec.starts = ((opening, po),)
            return rec, "", wall
        why = "; ".join(rec.why() + [f"its opening: {f}" for f in rec_o.report.failures()])
        finer = (
            refined_spec(specs[0], rec) if not rec.ok else specs[0],
            refined_spec(specs[1], rec_o) if not rec_o.report.passed else specs[1],
        )
        if None in finer or finer == specs:
            break
        specs, guesses = finer, (pc, po)
    return None, why, wall


def _straight_half(opening: PrimitiveSpec, syn) -> Any:
    """The gait's solved half that starts where ``opening`` starts (its foot's step and shift
    from the straight lift-off join): the cycle, its right half, or the cycle's mirror image
    (a mirror-symmetric robot); None when not cached.
    """
    from ..motion.mirror import mirror_primitive
    from ..synthesis.cycle import canonical_cycle, load_cycle, right_half

    canon = canonical_cycle(opening, opening.step_length)
    if opening.swing is canon.swing:
        return load_cycle(canon)
    if not syn.biped.is_mirror_symmetric:
        return load_cycle(right_half(canon))
    cycle = load_cycle(canon)
    return None if cycle is None else mirror_primitive(cycle, syn.biped)


def _from_neighbours(
    canon: PrimitiveSpec, target: PrimitiveSpec, first: EntryRecord, half: bool = False
) -> EntryRecord:
    """``target`` (the cycle ``canon`` or, with ``half``, its right half) after its own starts
    failed, solved once more from the same solution of each neighbouring gait in the cache
    (the same robot and phases), nearest step length first, its joint trajectory as the
    starting point (:func:`~.solving.solve_from`, so refined where it fails between samples); the
    first that passes, else the last one that solved (its report says why it failed), else
    ``first`` (its status saying that no neighbouring gait had a solution to start from).
    """
    from ..synthesis.cycle import cached_cycle_lengths, canonical_cycle, load_cycle, right_half

    last, tried = None, []
    for L in cached_cycle_lengths(canon):
        near = canonical_cycle(canon, L)
        other = load_cycle(right_half(near) if half else near)
        if other is None:  # not solved (yet), or another discretisation
            continue
        rec = solve_from(target, [{"guess": other}])
        if rec.ok:
            return rec
        if rec.report is not None:
            last = rec
        tried.append(f"from the {L:.3f} m gait: {rec.status}")
    if last is not None:
        return last
    if first.report is None and first.prim is None:  # a retry: its own starts were not taken
        status = "; ".join(tried) if tried else "no neighbouring gait solved to start from"
        first.stats = {**first.stats, "status": status}
    elif tried:
        first.stats = {**first.stats, "tried": [*first.stats.get("tried", []), *tried]}
    return first


def gaits_needed(
    spec: PrimitiveSpec, symmetric: bool = True, mirror_too: bool = True
) -> list[PrimitiveSpec]:
    """The cached solutions whose states ``spec``'s primitive joins (none for a static one):
    the canonical cycles of its gaits (and, for a robot that is not ``symmetric``, their right
    cycles) and, for a turned join, the turn closing that defines it. For a robot that is not
    ``symmetric`` (and ``mirror_too``) also those its mirror image joins, which the same task
    solves: a right stop from a turned join needs the right closing, the left one the left.
    """
    from ..motion.flags import MovingFlag
    from ..synthesis.cycle import canonical_cycle, right_half, turn_closing_of
    from ..synthesis.layouts import primitive_flags

    if not spec.moving or spec.kind is PrimitiveKind.CYCLE:
        return []
    out = [canonical_cycle(spec, L) for L in dict.fromkeys((spec.step_length, spec.to_step_length))]
    if not symmetric:
        out += [right_half(c) for c in out]
    flags = primitive_flags(spec)
    if defines_its_start(spec):
        flags = flags[1:]  # its own start defines its turned join
    out += [
        turn_closing_of(spec, f, symmetric) for f in flags if isinstance(f, MovingFlag) and f.yaw
    ]
    if not symmetric and mirror_too:
        out += [g for g in gaits_needed(spec.mirrored(), symmetric, False) if g not in out]
    return out


def stored_names(spec: PrimitiveSpec) -> list[str]:
    """The database entries a specification writes (a cycle: its moving step and shift)."""
    if spec.kind is PrimitiveKind.CYCLE:
        return [
            spec.with_changes(kind=k).name for k in (PrimitiveKind.STEP, PrimitiveKind.ZMP_SHIFT)
        ]
    return [spec.name]


def restore_turn_closing(out: Path, spec: PrimitiveSpec) -> None:
    """Put a stored turn closing back into the cache when the cache lost it (the openings
    join the state its start defines), and the right closing of a robot that is not
    mirror-symmetric.
    """
    from ..synthesis.cycle import canonical_closing, is_cycle_cached, store_cycle
    from .database import open_database

    closings = [spec] + ([spec.mirrored()] if defines_its_start(spec.mirrored()) else [])
    for closing in closings:
        canon = canonical_closing(closing)
        if not is_cycle_cached(canon):
            with open_database(out) as db:
                if closing.name in db:  # the right closing of an asymmetric robot may have failed
                    store_cycle(canon, db.primitive(closing.name))


def restore_cycle(out: Path, biped, spec: PrimitiveSpec) -> None:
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
