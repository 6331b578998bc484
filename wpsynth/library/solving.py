"""The solve-verify-retry policy of one specification, shared by ``wpsynth solve`` and the
library build: solve (from the default, a given, a continued or the task-space start), sample,
verify densely, check the joins to its flags, and solve once more from another start when that
fails. The outcome of each candidate entry is an :class:`EntryRecord`.
"""

from __future__ import annotations

import functools
import os
import time
from collections.abc import Iterable
from dataclasses import dataclass, replace
from typing import Any

from ..check.report import VerificationReport
from ..check.standard import STANDARD
from ..model.robot import Side
from ..motion.primitive import Primitive, PrimitiveKind
from ..synthesis.spec import PrimitiveSpec
from ..synthesis.synthesizer import synthesizer_for

__all__ = [
    "EntryRecord",
    "continuation_family",
    "continuation_order",
    "defines_its_start",
    "phase_changes",
    "refine",
    "refined_spec",
    "solve_from",
    "solve_in_worker",
    "solve_stats",
    "solve_verified",
    "solved_and_verified",
    "unloaded_at_join",
    "verified_record",
]


@dataclass
class EntryRecord:
    """What a worker returns for one candidate database entry.

    Attributes
    ----------
    prim: The primitive (None when no solve was attempted, see ``name``).
    stats: Solver statistics: ``found``, ``status``, ``iterations``, ``solve_time``,
        ``build_time``, ``wall`` (every solve it took, summed) and ``verify_time`` [s].
    samples: Its 5 ms samples (None when the solve failed).
    report: Its dense verification (None when the solve failed).
    joins: It starts and ends in its flags' states (the cached postures or moving states).
    name: The entry's name when there is no primitive.
    result: The raw :class:`~..synthesis.solve.SolveResult` of its solve, kept only where a
        neighbour's optimum may be continued from it (multipliers included).
    starts: ``(spec, primitive)`` solutions the task found for other specifications' solves to
        start from (a turn's opening solved with its closing, :mod:`~..synthesis.pair`): the
        driver puts them into its cache with the solved gaits and sends them on.
    """

    prim: Primitive | None
    stats: dict[str, Any]
    samples: dict[str, Any] | None = None
    report: VerificationReport | None = None
    joins: bool = False
    name: str | None = None
    result: Any = None
    starts: tuple[tuple[PrimitiveSpec, Primitive], ...] = ()

    @property
    def ok(self) -> bool:
        """Solved, verified and joined to its flags: what the build stores."""
        return self.report is not None and self.report.passed and self.joins

    @property
    def label(self) -> str:
        """The entry's name."""
        return self.name or self.prim.name

    @property
    def status(self) -> str:
        """The solver's status, with the constraint families it violated most at its last point
        when it failed (:func:`~..synthesis.solve.largest_violations`).
        """
        status = str(self.stats.get("status", "not solved"))
        worst = self.stats.get("violations")
        return f"{status} (largest violations: {worst})" if worst else status

    def why(self) -> list[str]:
        """What failed, one line each (the solver status when it did not solve)."""
        out = [self.status] if self.report is None else self.report.failures()
        if self.report is not None and not self.joins:
            out.append("its boundary states do not join its flags")
        if out and self.stats.get("tried"):  # the starts it won over, and why they failed
            out.append("other starts: " + " | ".join(self.stats["tried"]))
        return out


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
    return prim, solve_stats(res, time.perf_counter() - t0), res


def solve_stats(res, wall: float) -> dict[str, Any]:
    """The record's solver statistics of one solve (``wall``: its wall time [s])."""
    return {
        "found": res.found,
        "status": res.status,
        "violations": res.extras.get("violations", ""),
        "violated": list(res.extras.get("violated", [])),
        "iterations": res.iterations,
        "solve_time": res.solve_time,
        "build_time": res.build_time,
        "wall": wall,
    }


def solved_and_verified(spec: PrimitiveSpec, **start: Any) -> EntryRecord:
    """Solve a specification, then sample and verify the result (in a worker): a record, with
    the raw solve result under ``result``.
    """
    finer = spec if start.get("guess") is None else as_fine_as(spec, start["guess"])
    prim, st, res = solve_in_worker(finer, **start)
    if finer is not spec:
        prim.stats["refined"] = phase_changes(spec, finer, "as its guess")
    spec = finer
    return replace(verified_record(prim, st, synthesizer_for(spec), spec), result=res)


def verified_record(prim, st: dict[str, Any], syn, spec: PrimitiveSpec) -> EntryRecord:
    """The record of ``prim`` (solved with the statistics ``st``) for ``spec``: sampled,
    verified densely and its joins checked, when it was solved.
    """
    from ..check.verify import verify

    if not st["found"]:
        return EntryRecord(prim, st)
    t0 = time.perf_counter()
    samples = prim.sample(syn.biped)
    rep = verify(prim, syn.biped, samples)
    joins = _joins_flags(prim, syn, spec)
    st = {**st, "verify_time": time.perf_counter() - t0}
    return EntryRecord(prim, st, samples, rep, joins)


def solve_from(
    spec: PrimitiveSpec, starts: Iterable[dict[str, Any]], first: EntryRecord | None = None
) -> EntryRecord:
    """The policy of one specification: ``first`` (a record made already, e.g. a mirror image
    verified) if it passes, else a solve from each of ``starts`` in turn (keyword sets of
    :func:`solve_in_worker`: ``{}`` the default guess, ``{"task_space": True}``,
    ``{"guess": prim}``, ``{"neighbour": (spec, result)}``) until one passes; if none does,
    the first record that solved and joins its flags (else the first that solved,
    :func:`_rank`) is refined where it fails between samples (:func:`refine`).
    The record's ``wall`` sums every solve it took.
    """
    rec, wall = first, 0.0 if first is None else first.stats["wall"]
    lost: list[EntryRecord] = []  # the records not kept, for the evidence of a failure
    for start in starts:
        if rec is not None and rec.ok:
            break
        again = solved_and_verified(spec, **start)
        wall += again.stats["wall"]
        if rec is None or again.ok or _rank(again) > _rank(rec):
            rec, again = again, rec
        if again is not None:
            lost.append(again)
    if rec is None:
        raise ValueError(f"{spec.name}: no start to solve from")
    tried = [f"{_start_of(r)}: {'; '.join(r.why()) or 'passed'}" for r in lost]
    rec.stats = {**rec.stats, "wall": wall, "tried": tried}
    return refine(rec, spec)


def phase_changes(spec: PrimitiveSpec, finer: PrimitiveSpec, why: str = "") -> str:
    """What ``finer`` changed of ``spec``'s phases, for a primitive's ``refined`` statistic:
    ``"swing: 16 -> 24 samples, degree 7 -> 9"``, each changed phase, the swing height where
    it changed (``"swing height 1.0 -> 2.0 mm"``), then ``(why)``.
    """
    parts = []
    for n, p in finer.phases.items():
        q = spec.phases[n]
        change = []
        if p.samples != q.samples:
            change.append(f"{q.samples} -> {p.samples} samples")
        if p.degree != q.degree:
            change.append(f"degree {q.degree} -> {p.degree}")
        if change:
            parts.append(f"{n}: {', '.join(change)}")
    if finer.swing_height != spec.swing_height:
        mm = (1e3 * spec.swing_height, 1e3 * finer.swing_height)
        parts.append(f"swing height {mm[0]:.1f} -> {mm[1]:.1f} mm")
    return ", ".join(parts) + (f" ({why})" if why else "")


def _start_of(rec: EntryRecord) -> str:
    """The start a record was solved from (``mirror image`` for an image kept unsolved,
    ``not solved`` for a record without a primitive).
    """
    if rec.prim is None:
        return "not solved"
    start = rec.prim.stats.get("start")
    return str(start or ("mirror image" if getattr(rec.prim, "mirrored_from", None) else "?"))


def _rank(rec: EntryRecord) -> int:
    """How near a failed record is to an entry: 0 not solved, 1 solved but not joined to its
    flags, 2 joined (it fails a check only, which :func:`refine` may mend). A mirror image that
    does not join is not kept over its re-solve that joins (Romeo's right start at 0.29 m: the
    re-solve joined at 1.064 x an ankle limit between swing samples, the image carried 0.85 N on
    its unloaded foot at lift-off, and only the image was refined, which it cannot be).
    """
    if rec.report is None:
        return 0
    return 2 if rec.joins else 1


def solve_verified(
    spec: PrimitiveSpec, neighbour: tuple[PrimitiveSpec, Any] | None = None
) -> EntryRecord:
    """Solve a specification, sample and verify the result (:func:`solve_from`): from the
    default guess, then from the task-space guess (another local optimum of the same NLP), then
    refined. With a ``neighbour`` (see :func:`solve_in_worker`) the first start is that
    neighbour's optimum continued. A record (see :func:`synthesise_in_worker`); used by
    ``wpsynth solve`` and the library build alike.
    """
    starts = [{"neighbour": neighbour}] if neighbour is not None else []
    return solve_from(spec, [*starts, {}, {"task_space": True}])


REFINE_FACTOR = 1.5  #: a phase's samples where a check failed, times this (rounded up)
REFINE_ROUNDS = 2  #: refinements of one specification at most
#: Checks of a held contact (a corner that slides or lifts, a landing that skims the floor):
#: a phase where one fails gets :data:`REFINE_DEGREE` more polynomial degree too, as more
#: samples alone do not let a polynomial hold a foot still in between (iCub's ZMP shifts slid
#: 0.104-0.108 mm between samples after two refinements of the samples alone).
CONTACT_CHECKS = frozenset({"contact_slide", "contact_hover", "landing_travel"})
REFINE_DEGREE = 2
#: A swing corner that dips into the verifier's landing band between samples in mid-air (the
#: NLP holds it ``swing_height`` up at the samples, by default the band itself): the refined
#: spec's ``swing_height`` is this times the spec's. G1's 0.18 m step dipped to 0.95 mm and
#: travelled 4.7 mm there after two refinements of samples and degree alone.
SWING_RAISE = 2.0
MAX_DEGREE = 20  #: the largest degree a specification may name


def refined_spec(spec: PrimitiveSpec, rec: EntryRecord) -> PrimitiveSpec | None:
    """``spec`` with :data:`REFINE_FACTOR` times the samples in every phase that holds the
    worst instant of a failed check of ``rec`` (a torque, a sliding corner between the NLP's
    samples), and :data:`REFINE_DEGREE` more degree where that check is one of a held contact
    (:data:`CONTACT_CHECKS`), and :data:`SWING_RAISE` times the ``swing_height`` where a
    landing check failed in mid-air; None when no failed check names an instant. A primitive
    that joins a moving gait keeps naming that gait's discretisation (``gait_phases``), so it
    joins the same cycle.
    """
    import numpy as np

    from ..check.contact import MID_AIR
    from ..synthesis.layouts import layout_of

    times = np.asarray(rec.prim.phase_times, float)
    names = [p.name for p in layout_of(spec)]
    hit: dict[str, bool] = {}  # phase -> a held contact moved in it
    for c in rec.report.checks.values():
        if not c.passed and c.where is not None:
            k = int(np.searchsorted(times, c.where, side="right")) - 1
            name = names[min(max(k, 0), len(names) - 1)]
            hit[name] = hit.get(name, False) or c.name in CONTACT_CHECKS
    if not hit:
        return None
    if any(
        not c.passed and c.name == "landing_travel" and f", {MID_AIR}," in c.detail
        for c in rec.report.checks.values()
    ):
        spec = spec.with_changes(swing_height=min(SWING_RAISE * spec.swing_height, 0.05))
    phases = dict(spec.phases)
    for name, contact in hit.items():
        phases[name] = _finer(phases[name], contact)
    return _with_phases(spec, phases)


def _finer(p: Any, contact: bool) -> Any:
    """One refinement of a phase: :data:`REFINE_FACTOR` times the samples and, for a held
    contact, :data:`REFINE_DEGREE` more degree.
    """
    import math

    from ..synthesis.spec import PhaseSpec

    degree = min(p.degree + REFINE_DEGREE, MAX_DEGREE) if contact else p.degree
    return PhaseSpec(p.duration, degree, math.ceil(p.samples * REFINE_FACTOR))


def _with_phases(spec: PrimitiveSpec, phases: dict[str, Any]) -> PrimitiveSpec:
    """``spec`` with other phase discretisations; a moving primitive keeps naming its gait's."""
    from ..synthesis.spec import CYCLE_PHASES

    changes: dict[str, Any] = {"phases": phases}
    if spec.moving and spec.kind is not PrimitiveKind.CYCLE:
        changes["gait_phases"] = {n: spec.gait_phase(n) for n in CYCLE_PHASES}
    return spec.with_changes(**changes)


def as_fine_as(spec: PrimitiveSpec, guess: Primitive) -> PrimitiveSpec:
    """``spec`` refined (:func:`_finer`, as :func:`refine` did) in every phase where ``guess``
    has a higher polynomial degree, until it has at least that degree: the spec a refined
    primitive's twin is solved from (iCub: the mirror image of a ZMP shift refined from degree
    9 to 11 started the right shift, whose spec said 9, and every such start was a
    ``ValueError``).
    """
    from ..synthesis.layouts import layout_of

    phases, changed = dict(spec.phases), False
    for p, C in zip(layout_of(spec), guess.joints.coefficients, strict=False):
        while p.name in phases and len(C) - 1 > phases[p.name].degree < MAX_DEGREE:
            phases[p.name], changed = _finer(phases[p.name], True), True
    return _with_phases(spec, phases) if changed else spec


#: More degree in the phases that hold a second contact, for a solve that failed with one of
#: those held-contact rows among its largest violations (:func:`held_contact_spec`): G1's ZMP
#: shift onto its side step's 0.297 m track, a long closed-chain motion of both legs, was
#: ``Infeasible_Problem_Detected`` at degree 9 from every start (lift_q 3.3e-2, flat3 2.8e-3),
#: with the ankle-roll limits widened and with no ZMP margin alike; at 13 it solved in 81
#: iterations.
HELD_DEGREE = 4


def held_contact_spec(spec: PrimitiveSpec, rec: EntryRecord) -> PrimitiveSpec | None:
    """``spec`` with :data:`HELD_DEGREE` more degree in every phase whose held contact (flat,
    toe or heel rows, :class:`~..synthesis.rows.SampleRows`) is among the largest violations of
    ``rec``, a solve that failed (no report); None if it solved, names no such row, or every
    such phase is at :data:`MAX_DEGREE` already.
    """
    from ..synthesis.layouts import layout_of

    if rec.report is not None:
        return None
    # row labels: "<contact><corner>" and "<contact>_band" (rows.SampleRows)
    held = {f.split("_")[0].rstrip("0123456789") for f in rec.stats.get("violated", [])}
    phases = dict(spec.phases)
    changed = False
    for lay in layout_of(spec):
        p = phases[lay.name]
        if lay.contact.value in held and p.degree < MAX_DEGREE:
            phases[lay.name] = replace(p, degree=min(p.degree + HELD_DEGREE, MAX_DEGREE))
            changed = True
    return _with_phases(spec, phases) if changed else None


def refine(rec: EntryRecord, spec: PrimitiveSpec) -> EntryRecord:
    """The build's refinement (issue 27: what the spec asks for holds on the dense grid, not
    only at the NLP's samples): a solve that failed on its held contacts is solved once more
    with more degree there (:func:`held_contact_spec`, from the default and task-space guesses);
    then while ``rec`` solved but failed a check at an instant, solve :func:`refined_spec` again
    from its joint trajectory, at most :data:`REFINE_ROUNDS` times; the first record that
    passes, else the last one that solved. The primitive's statistics say which phases were
    refined (``refined``); its entry keeps the library's spec.
    """
    library_spec = spec
    finer = held_contact_spec(spec, rec)
    for start in [{}, {"task_space": True}] if finer is not None else []:
        again = solved_and_verified(finer, **start)
        wall = rec.stats["wall"] + again.stats["wall"]
        if again.report is None:
            rec.stats = {**rec.stats, "wall": wall}
            continue
        again.stats = {**again.stats, "wall": wall, "tried": rec.stats.get("tried", [])}
        again.prim.stats["refined"] = phase_changes(spec, finer, "its held contacts failed")
        rec, spec = again, finer
        break
    for _ in range(REFINE_ROUNDS):
        if rec.ok or rec.report is None:
            return rec
        finer = refined_spec(spec, rec)
        if finer is None:
            return rec
        again = solved_and_verified(finer, guess=rec.prim)
        if again.report is None:
            return rec
        again.stats = {
            **again.stats,
            "wall": rec.stats["wall"] + again.stats["wall"],
            "tried": rec.stats.get("tried", []),
        }
        again.prim.stats["start"] = rec.prim.stats.get("start", "default")  # what it refined
        again.prim.stats["refined"] = phase_changes(library_spec, finer)
        rec, spec = again, finer
    return rec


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
    change = round(spec.to_step_length - spec.step_length, 9)  # a transition's; else 0
    key = spec.with_changes(step_length=0.0, explicit_name=None, to_step_length=change)
    # forward and backward walking are families of their own (no optimum continues across 0)
    return json.dumps([key.to_data(), spec.step_length < 0], sort_keys=True)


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


def defines_its_start(spec: PrimitiveSpec) -> bool:
    """Whether ``spec`` is a turn closing whose free start defines its turned join: the
    canonical (left-foot) one, whose mirror image must start in that join's mirrored state like
    any other; for a robot that is not mirror-symmetric, the right-foot one too
    (:func:`~..synthesis.cycle.right_closing`).
    """
    if not spec.is_turn_closing:
        return False
    return spec.swing is Side.LEFT or not robot_is_symmetric(str(spec.robot_path))


@functools.cache
def robot_is_symmetric(robot_path: str) -> bool:
    """Whether the robot of a robot file is mirror-symmetric (read once per process)."""
    from ..model.robot import load_robot

    return load_robot(robot_path).is_mirror_symmetric


def _joins_flags(prim, syn, spec: PrimitiveSpec) -> bool:
    """Whether the primitive starts and ends in its flags' states (to 1e-9 in joint position,
    velocity and acceleration): the cached postures, or the moving flags' cycle states; at a
    moving join with its unloaded foot carrying nothing (:func:`unloaded_at_join`).
    """
    import numpy as np

    from ..motion.flags import MovingFlag, parse_flag

    if prim.kind is PrimitiveKind.CYCLE:
        return True  # its ends define the flags
    ends = [(0.0, prim.start_flag), (prim.duration, prim.end_flag)]
    if defines_its_start(spec):
        ends = ends[1:]  # its start defines the turned join
    for t, name in ends:
        flag = parse_flag(name)
        state = syn.state(flag, spec)
        for r, want in enumerate((state.q_joints, state.v_joints, state.a_joints)):
            if np.abs(prim.joints.evaluate([t], r)[0] - want).max() > STANDARD.flag_state_max:
                return False
        if isinstance(flag, MovingFlag) and not unloaded_at_join(prim, syn.biped, t, flag):
            return False
    return True


def unloaded_at_join(prim, biped, t: float, flag) -> bool:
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
