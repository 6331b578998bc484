"""Cyclic gaits: the periodic cycle of a step length and the moving flags it defines.

Report §4.2.1 and Fig. 4.4 name *cyclic gaits*, one per step length, joined by *transition
primitives*; static postures are "typically" the boundaries, not necessarily. wpsynth's moving
family follows it:

* **The cycle** (:attr:`PrimitiveKind.CYCLE`) of a gait of step length ``L`` is one NLP over a
  step (pre-swing, swing, post-swing) and the double-support shift after it, the same
  constraints and objective as every primitive, whose start is free and whose end is the mirror
  image of its start: joint positions, velocities and accelerations at the end = the robot's
  mirror map of those at the start (linear rows ``periodic0..2``). The kinematic tree is rooted
  at the stance sole throughout; at the start the stance foot carries the whole weight and the
  rear foot is flat and unloaded (it is about to lift off); at the end the mirror holds, so the
  new front foot carries the weight and the stance foot is unloaded. The other foot is held flat
  at the last sample, so the feet are where the flag says at both ends (exactly at the end,
  through the mirror at the start).
* **Its joins** are two moving flags per side (:class:`~..motion.flags.MovingFlag`):
  ``liftoff`` at the start (and, mirrored, at the end) and ``touchdown`` where the step ends
  and the shift begins. Their boundary state is read off the solved cycle's coefficients; the
  cycle is then split into its stored step and its stored ZMP shift, whose boundary rows are
  rewritten from those states (a change at the level of Ipopt's linear-constraint tolerance,
  ~1e-10 rad), so that every primitive naming a flag starts or ends in exactly its state.
* **The split of the ground wrench** at every moving join is exact by construction: the
  unloaded foot's edge weights are fixed to zero there, so the loaded foot carries the whole
  ground wrench, which the joint state alone determines.
* **Turns while walking.** A turn by psi is two moving transitions between lift-off joins of
  one gait: the *opening* (the left foot lands turned by psi, at the turned join
  ``walk[front=left,...,yaw=+psi,...,at=liftoff]``) and the *closing* (the right foot lands
  parallel again). The closing's start is free (the soles at rest there) and defines the turned
  join (cached like a cycle); the opening is pinned at both ends. (A free end of the opening
  satisfies only its own last phase's constraints: the closing's first samples, with their
  smaller support polygon, were then infeasible.) The closing is then solved once more as one
  NLP with its opening (:mod:`.pair`), so that the turned join is one both halves reach (the
  closing's own free start was out of Romeo's opening's reach); the pair's closing is kept
  where both halves verify, and its opening starts the opening's own pinned solve.
  A mirror-periodic cycle cannot turn (the mirror image of a left turn is a right turn), so a
  turning gait is these pairs, one after another.
* **Robots that are not mirror-symmetric** (Talos: the mirror image of a state's inverse
  dynamics is off by up to 2.2 N m, :attr:`~..model.robot.Biped.mirror_dynamics_error`). A
  mirror image is then a motion of another robot: its joint states are the robot's, its
  torques and forces are not, so a mirrored part would join the solved one with a torque jump.
  The other foot's half of the gait is therefore solved too: the *right half*
  (:func:`right_half`), a moving transition of the right foot from the gait's lift-off join
  with the left foot in front (the left cycle's end) to the one with the right foot in front
  (the left cycle's start), pinned at both ends like every transition, so both halves join at
  lift-off in the same states; its own touch-down state is the right-front ``touchdown`` join
  (not the mirror of the left one). Its end is pinned rather than periodic: the left cycle's
  start is the mirror image of its end, whose soles are at rest under the robot's own
  kinematics, so under the mirrored kinematics the start's soles move by ~1e-8 m/s, and a
  periodic right cycle's rest rows could not hold at its end (Ipopt stalled at 3e-8 of primal
  infeasibility; the pinned transition solves in 61-62 iterations from the mirror image at
  L = 0.40 m). Every other mirror image of such a robot is kept only where its unloaded foot
  carries nothing at its moving joins (the library build's join check; its stance wrench and
  torques are recomputed with the robot's own dynamics anyway), else solved from its joint
  trajectory, so the split and the torques at every join are the robot's own.
* **Cache.** The states of a gait are a function of (robot, cycle spec): the solved, verified
  cycle is stored once, as exact float64, under
  ``$WPSYNTH_CACHE/gaits/<cycle name>-<spec hash>.npz`` (atomic write), and the states are read
  off it by the same arithmetic in every process, so they agree bit for bit. A later solve of a
  primitive that joins the gait pins its boundary to them; a cached cycle is never re-solved
  (its parts would otherwise join other states than what is stored).
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..errors import DatabaseError
from ..files import atomic_replace
from ..model.robot import Biped, Side
from ..model.trajectory import PiecewiseBezier
from ..motion.flags import Join, MovingFlag
from ..motion.primitive import (
    Primitive,
    PrimitiveKind,
    bezier_end_state,
    primitive_arrays,
    primitive_from_arrays,
)
from .layouts import moving_flag, primitive_flags
from .postures import cache_dir
from .solve import BoundaryState, boundary_rows
from .spec import PrimitiveSpec


def mirror_state(biped: Biped, s: BoundaryState) -> BoundaryState:
    """The left/right mirror image of a joint state."""
    return BoundaryState(*(biped.mirror_joints(x) for x in (s.q_joints, s.v_joints, s.a_joints)))


def phase_end_state(C: np.ndarray, T: float, at_end: bool) -> BoundaryState:
    """The joint state at the start (or ``at_end``) of one Bezier phase (the inverse of
    :func:`.solve.boundary_rows`).
    """
    return BoundaryState(*bezier_end_state(C, T, at_end))


@dataclass(frozen=True)
class GaitStates:
    """The two joins of a solved cycle (its swing foot's side): ``liftoff`` with the stance foot
    in front (the cycle's start) and ``touchdown`` with the swing foot in front (its step's end).
    """

    stance: Side
    liftoff: BoundaryState
    touchdown: BoundaryState
    other_touchdown: BoundaryState | None = None  #: of the right half (module docstring)

    def state(self, biped: Biped, flag: MovingFlag) -> BoundaryState:
        """The state of ``flag`` (mirrored where its front foot is the other one; the right
        half's touch-down for a robot that is not mirror-symmetric, module docstring).
        """
        if flag.at is Join.LIFTOFF:
            own = flag.front is self.stance
            return self.liftoff if own else mirror_state(biped, self.liftoff)
        if flag.front is self.stance.other:
            return self.touchdown
        if biped.is_mirror_symmetric:
            return mirror_state(biped, self.touchdown)
        if self.other_touchdown is None:
            raise LookupError(
                f"{flag}: {biped.name} is not mirror-symmetric and the right half that defines "
                "this touch-down is not solved yet (wpsynth build solves it with the cycle)"
            )
        return self.other_touchdown


def _cache_file(cycle: PrimitiveSpec) -> Path:
    return cache_dir() / "gaits" / f"{cycle.name}-{cycle.spec_hash[:32]}.npz"


def is_cycle_cached(cycle: PrimitiveSpec) -> bool:
    """Whether ``cycle`` has been solved and cached (a stat, no read)."""
    return _cache_file(cycle).is_file()


def cached_cycle_lengths(cycle: PrimitiveSpec) -> list[float]:
    """Step lengths of the cached cycles named like ``cycle`` (another length of the same
    direction, maybe another discretisation: :func:`load_cycle` of :func:`canonical_cycle`
    tells), nearest first.
    """
    out = set()
    for f in (cache_dir() / "gaits").glob(f"cycle_{cycle.swing.value}_L*-*.npz"):
        # cycle_left_L-0.100-<hash>.npz: the length is signed, the hash has no "-"
        L = float(f.name.split("_L", 1)[1].rsplit("-", 1)[0])
        if abs(L - cycle.step_length) > 1e-6 and (L < 0) == (cycle.step_length < 0):
            out.add(L)  # a gait of the same direction
    return sorted(out, key=lambda x: abs(x - cycle.step_length))


_LOADED: dict[tuple[str, int, int], Primitive] = {}


def load_cycle(cycle: PrimitiveSpec) -> Primitive | None:
    """The cached solved cycle of ``cycle`` (None when not solved yet); read once per process
    and file version (callers must not modify it). The cache holds every solution whose ends
    define moving flags: the cycles and the canonical turn closings.
    """
    f = _cache_file(cycle)
    if not f.is_file():
        return None
    st = f.stat()
    key = (str(f), st.st_mtime_ns, st.st_size)
    if key not in _LOADED:
        prim = _read_cycle(f, cycle)
        if prim is None:
            return None
        _LOADED[key] = prim
    return _LOADED[key]


def _read_cycle(f: Path, cycle: PrimitiveSpec) -> Primitive | None:
    try:
        with np.load(f, allow_pickle=False) as z:
            if str(z["spec_hash"]) != cycle.spec_hash:
                return None
            return primitive_from_arrays(
                z, cycle.name, cycle.kind, cycle.to_toml(), cycle.spec_hash
            )
    except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise DatabaseError(f"{f}: unreadable cached cycle ({exc}); delete it to re-solve") from exc


def store_cycle(cycle: PrimitiveSpec, prim: Primitive) -> None:
    """Cache a solved and verified cycle (atomic: a temporary file renamed into place)."""
    f = _cache_file(cycle)
    f.parent.mkdir(parents=True, exist_ok=True)
    with atomic_replace(f) as tmp, open(tmp, "wb") as fh:
        np.savez(fh, spec_hash=cycle.spec_hash, **primitive_arrays(prim))


def gait_states(biped: Biped, cycle: PrimitiveSpec) -> GaitStates | None:
    """The states of the moving flags of ``cycle``'s gait (None when it is not solved yet);
    for a robot that is not mirror-symmetric with the right half's touch-down once that is
    solved.
    """
    prim = load_cycle(cycle)
    if prim is None:
        return None
    states = split_cycle(biped, cycle, prim)[0]
    if biped.is_mirror_symmetric:
        return states
    other = load_cycle(right_half(cycle))
    if other is None:
        return states
    return replace(states, other_touchdown=touchdown_state(other))


def canonical_cycle(spec: PrimitiveSpec, step_length: float) -> PrimitiveSpec:
    """The cycle that defines the gait of ``step_length`` that ``spec`` joins (left swing)."""
    return spec.with_changes(swing=Side.LEFT).cycle_spec(step_length)


def right_half(cycle: PrimitiveSpec) -> PrimitiveSpec:
    """The right-foot half of ``cycle``'s gait, solved for robots that are not
    mirror-symmetric (module docstring): the moving transition of the right foot from the
    gait's lift-off join to itself, ``walk_transition_right_L<L>_to_L<L>``, with the cycle's
    phases, weights and options.
    """
    return cycle.right_half_spec()


def turn_closing_of(spec: PrimitiveSpec, flag: MovingFlag, symmetric: bool = True) -> PrimitiveSpec:
    """The turn closing whose start defines the turned join ``flag`` (``spec`` names the gait
    discretisation): the canonical (left-foot) closing from the right foot in front turned by
    the flag's yaw; for the left foot in front, the mirror image's (a robot that is not
    ``symmetric``: the right-foot closing itself, :func:`right_closing`).
    """
    yaw = flag.yaw if flag.front is Side.RIGHT else -flag.yaw
    closing = spec.turn_closing_spec(flag.step_length, yaw)
    return closing if symmetric or flag.front is Side.RIGHT else right_closing(closing)


def right_closing(closing: PrimitiveSpec) -> PrimitiveSpec:
    """The right-foot turn closing of a robot that is not mirror-symmetric: the mirror image of
    the canonical ``closing``'s specification, solved with its own free start (like the right
    half of a gait, module docstring), whose start defines the turned join with the left foot
    in front. The mirror image of a left closing's start is a state of another robot there: its
    unloaded foot would carry a wrench at the join (Romeo: the 8 degree turn's mirror image was
    re-solved pinned to it and still did not join).
    """
    return closing.mirrored()


def canonical_closing(spec: PrimitiveSpec) -> PrimitiveSpec:
    """The cache key of the turn closing ``spec`` (either foot): the canonical spec of its turn,
    or the right closing of the canonical one's mirror image.
    """
    if spec.swing is Side.LEFT:
        return spec.turn_closing_spec(spec.step_length, spec.from_yaw)
    left = spec.mirrored()
    return right_closing(left.turn_closing_spec(left.step_length, left.from_yaw))


def turn_state(biped: Biped, spec: PrimitiveSpec, flag: MovingFlag) -> BoundaryState:
    """The state of a turned lift-off join (``flag.yaw`` not 0): the start of the closing of
    that turn (:func:`turn_closing_of`, a moving transition to the gait's straight lift-off whose
    start is free), mirrored where the flag's front foot is the left one and the robot is
    mirror-symmetric; raises ``LookupError`` when that closing is not solved yet.
    """
    symmetric = biped.is_mirror_symmetric
    closing = turn_closing_of(spec, flag, symmetric)
    prim = load_cycle(closing)
    if prim is None:
        raise LookupError(
            f"{spec.name}: the turn closing {closing.name} that defines {flag} is not solved "
            "yet: solve it first (wpsynth build solves it before the primitives that join it)"
        )
    state = start_state(prim)
    return state if flag.front is Side.RIGHT or not symmetric else mirror_state(biped, state)


def moving_state(biped: Biped, spec: PrimitiveSpec, flag: MovingFlag) -> BoundaryState:
    """The state of ``flag`` of ``spec``'s gait, from its cached cycle (or, for a turned
    join, its cached turn closing); raises ``LookupError`` when that has not been solved yet.
    """
    if flag.yaw:
        return turn_state(biped, spec, flag)
    cycle = canonical_cycle(spec, flag.step_length)
    states = gait_states(biped, cycle)
    if states is None:
        raise LookupError(
            f"{spec.name}: the cycle of gait {flag.gait} ({cycle.name}) is not solved yet: "
            "solve it first (wpsynth build solves cycles before the primitives that join them)"
        )
    return states.state(biped, flag)


def _part(
    cycle: Primitive, name: str, kind: PrimitiveKind, phases: slice, flags: tuple[str, str]
) -> Primitive:
    t = cycle.phase_times[phases.start : phases.stop + 1]
    coeffs = cycle.joints.coefficients[phases]
    return replace(
        cycle,
        name=name,
        kind=kind,
        joints=PiecewiseBezier(np.asarray(t - t[0], float), tuple(C.copy() for C in coeffs)),
        other_forces=list(cycle.other_forces[phases]),
        contacts=list(cycle.contacts[phases]),
        start_flag=flags[0],
        end_flag=flags[1],
        stats=dict(cycle.stats, cycle=cycle.name),
        verification={},
    )


def _pin(prim: Primitive, start: BoundaryState, end: BoundaryState) -> None:
    """Rewrite the boundary rows of ``prim``'s coefficients from the two states (in place)."""
    C = prim.joints.coefficients
    T = np.diff(prim.phase_times)
    d0, d1 = C[0].shape[0] - 1, C[-1].shape[0] - 1
    C[0][:3] = boundary_rows(start, d0, float(T[0]), at_end=False)
    C[-1][d1 - 2 :] = boundary_rows(end, d1, float(T[-1]), at_end=True)


N_STEP = 3  #: phases of the step of a cycle (pre-swing, swing, post-swing); then the shift


def start_state(prim: Primitive) -> BoundaryState:
    """The joint state where ``prim`` starts (read off its first phase's coefficients)."""
    T = float(prim.phase_times[1] - prim.phase_times[0])
    return phase_end_state(prim.joints.coefficients[0], T, at_end=False)


def touchdown_state(prim: Primitive) -> BoundaryState:
    """The joint state where the step of a cycle (or of a right half) ends: its touch-down."""
    C, T = prim.joints.coefficients, np.diff(prim.phase_times)
    return phase_end_state(C[N_STEP - 1], float(T[N_STEP - 1]), at_end=True)


def split_cycle(
    biped: Biped, spec: PrimitiveSpec, cycle: Primitive
) -> tuple[GaitStates, Primitive, Primitive]:
    """The states of a solved cycle and its two stored parts, the moving step and the moving
    ZMP shift, with boundary rows rewritten from the states (module docstring).
    """
    lift = start_state(cycle)
    states = GaitStates(spec.stance, lift, touchdown_state(cycle))
    step, shift = split_parts(spec, cycle, lift, mirror_state(biped, lift))
    return states, step, shift


def split_parts(
    spec: PrimitiveSpec, prim: Primitive, lift: BoundaryState, end: BoundaryState
) -> tuple[Primitive, Primitive]:
    """The moving step and ZMP shift of ``spec``'s gait (a cycle spec, its swing foot's)
    cut from ``prim`` (a cycle, or the right half of an asymmetric robot's gait) at its
    touch-down, their boundary rows rewritten from the lift-off states ``lift`` and ``end`` and
    the touch-down state read off ``prim``.
    """
    down = touchdown_state(prim)
    step_spec = spec.with_changes(kind=PrimitiveKind.STEP)
    shift_spec = spec.with_changes(kind=PrimitiveKind.ZMP_SHIFT)
    step = _part(
        prim, step_spec.name, PrimitiveKind.STEP, slice(0, N_STEP),
        tuple(str(f) for f in primitive_flags(step_spec)),
    )  # fmt: skip
    shift = _part(
        prim, shift_spec.name, PrimitiveKind.ZMP_SHIFT, slice(N_STEP, N_STEP + 1),
        tuple(str(f) for f in primitive_flags(shift_spec)),
    )  # fmt: skip
    _pin(step, lift, down)
    _pin(shift, down, end)
    return step, shift


def cycle_from_parts(cycle: PrimitiveSpec, step: Primitive, shift: Primitive) -> Primitive:
    """A cycle put back together from its stored step and ZMP shift (the inverse of
    :func:`split_cycle` up to the rewritten boundary rows).
    """
    t = np.concatenate([step.phase_times, step.phase_times[-1] + shift.phase_times[1:]])
    return replace(
        step,
        name=cycle.name,
        kind=cycle.kind,
        joints=PiecewiseBezier(
            t, tuple(step.joints.coefficients) + tuple(shift.joints.coefficients)
        ),
        other_forces=list(step.other_forces) + list(shift.other_forces),
        contacts=list(step.contacts) + list(shift.contacts),
        start_flag=step.start_flag,
        end_flag=shift.end_flag,
        spec_text=cycle.to_toml(),
        spec_hash=cycle.spec_hash,
        mirrored_from=None,
    )


def gait_flags(spec: PrimitiveSpec, step_length: float) -> list[MovingFlag]:
    """The four moving flags of a gait (both joins, either foot in front)."""
    return [moving_flag(spec, side, step_length, at) for at in Join for side in Side]
