"""Starting points of the primitive NLP.

The default guess (:func:`initial_guess`) is the joint-space smoothstep from Q0 to Q3 (sampled
at the Greville abscissae of each phase's Bezier control points), the weight on the stance corners
moving to the other foot where the layout unloads the stance foot. Its lifted torques are then the
inverse dynamics of that motion and its power slacks ``|tau q'|`` (:func:`complete_guess`), so
that Ipopt does not spend its first iterations there.

The **task-space guess** (:func:`task_space_guess`) starts Ipopt elsewhere when a solve from the
default one fails the dense verification (the NLP is non-convex: a local optimum can leave the
support polygon between samples, and which one Ipopt finds changes with perturbations of
1e-15). Measured as the default it changed which local optimum Ipopt found, cost iterations on 3
of 5 TULip kinds and saved them on Talos, so it is the second start, not the first:

1. **Task-space targets.** The other sole follows the phases' contacts: it rolls about its toe
   edge in pre-swing (heel up by ``TOE_PITCH``), flies on a path whose lowest corner clears the
   spec's clearance by ``CLEARANCE_EXTRA`` at mid-swing, and rolls down about its heel edge in
   post-swing; it stands still where it is flat. The CoM (ground projection) moves between the
   boundary postures' CoMs only in the phases where both feet are flat (the weight shift of a
   start, stop or ZMP shift) and smoothly over the whole primitive otherwise.
2. **Inverse kinematics** at a dense set of instants (Gauss-Newton on the sole pose, the CoM and
   a light pull towards the joint-space smoothstep, warm-started instant to instant; report
   §4.3 uses inverse kinematics for its whole method, we use it for a starting point only).
3. **Bezier fit.** Per joint, an equality-constrained least-squares fit of the phase
   polynomials to those joint positions, with the boundary postures and C2 continuity between
   phases exactly as the NLP imposes them.
4. **Forces.** At each sample the stance corners' edge weights are the non-negative least-squares
   fit of the ground wrench the motion needs (less the other foot's share in flat phases).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.optimize import nnls

from ..model.robot import Biped, Side
from ..model.terrain import leaning_gravity, slope_gravity
from ..model.trajectory import QuinticSegment, bernstein_matrix, elevate_degree
from ..motion.primitive import Primitive, edge_wrenches, pyramid_edges, rooted_base_state
from .compiled import CompiledRobot, stance_corners
from .layouts import Contact, PhaseStructure
from .nlp import COEFFICIENT_LIMIT_MARGIN, PrimitiveNLP, phase_durations
from .postures import Posture
from .solve import BoundaryState
from .spec import PrimitiveSpec


def smoothstep(s) -> np.ndarray:
    """C2 smoothstep ``10 s^3 - 15 s^4 + 6 s^5``, 0 before 0 and 1 after 1."""
    s = np.clip(np.asarray(s, float), 0.0, 1.0)
    return s**3 * (10 - 15 * s + 6 * s**2)


def put_joints(nlp: PrimitiveNLP, x0: np.ndarray, ph: PhaseStructure, C, T: float) -> None:
    """Write joint Bezier coefficients ``C`` of phase ``ph`` (duration ``T``) into a decision
    vector: the coefficients and the lifted q, q', q'' at the phase's samples.
    """
    a, b = nlp.index[f"Cq_{ph.name}"]
    x0[a:b] = np.asarray(C, float).ravel(order="F")
    for r, nm in enumerate("QVA"):
        a, b = nlp.index[f"{nm}_{ph.name}"]
        x0[a:b] = (ph.B[r] @ C / T**r).T.ravel(order="F")


def put_other_weights(
    nlp: PrimitiveNLP, biped: Biped, x0: np.ndarray, ph: PhaseStructure, L: np.ndarray
) -> None:
    """Write the other foot's edge weights ``L`` ((d+1) x 4k Bernstein coefficients, in units
    of the weight) of phase ``ph`` into ``x0``, with their lifted sampled forces (the
    ``lift_fo`` rows of :mod:`.nlp`: ``Fo = (B0 L G^T)^T m g``).
    """
    x0[slice(*nlp.index[f"Lother_{ph.name}"])] = L.ravel(order="F")
    edges = np.kron(np.eye(ph.n_other), pyramid_edges(biped.friction, ph.other_pitch))
    Fo = ph.B[0] @ (L @ edges.T) * biped.mass * biped.gravity
    x0[slice(*nlp.index[f"Fo_{ph.name}"])] = Fo.T.ravel(order="F")


def initial_guess(
    nlp: PrimitiveNLP, biped: Biped, spec: PrimitiveSpec, Q0: Posture, Q3: Posture
) -> np.ndarray:
    """The default primal guess (module docstring), before :func:`complete_guess`."""
    x0 = np.zeros(nlp.nx)
    T = phase_durations(spec)
    times = np.concatenate([[0.0], np.cumsum(T)])
    for ip, ph in enumerate(nlp.phases):
        d = ph.degree
        s = (times[ip] + np.linspace(0, 1, d + 1) * T[ip]) / times[-1]
        C = Q0.q_joints[None, :] + smoothstep(s)[:, None] * (Q3.q_joints - Q0.q_joints)[None, :]
        put_joints(nlp, x0, ph, C, T[ip])
        if ph.contact is Contact.FLAT:  # the weight moves between the feet
            other = (1.0 - ph.layout.stance_share(np.linspace(0, 1, d + 1))) / 16
            put_other_weights(
                nlp, biped, x0, ph, np.zeros((d + 1, 4 * ph.n_other)) + other[:, None]
            )
        # the stance foot's share of the weight, spread over its 4 corners' 4 pyramid edges
        share = ph.layout.stance_share(ph.s)
        x0[slice(*nlp.index[f"Lstance_{ph.name}"])] = (
            np.ones((16, 1)) * share[None, :] / 16
        ).ravel(order="F")
    return x0


def guess_from(
    nlp: PrimitiveNLP, spec: PrimitiveSpec, prim: Primitive, x0: np.ndarray, n_joints: int
) -> np.ndarray:
    """``x0`` with the joint trajectory of ``prim`` (same phases, degrees at most the spec's:
    a lower one is elevated exactly), e.g. the mirror image of a solved twin, or a solution
    refined with more degree. Raises ``ValueError`` if the phase structure differs.
    """
    x0 = x0.copy()
    T = phase_durations(spec)
    if len(prim.joints.coefficients) != len(nlp.phases):
        raise ValueError(
            f"{prim.name}: {len(prim.joints.coefficients)} phases, spec has {len(nlp.phases)}"
        )
    for ip, ph in enumerate(nlp.phases):
        C = np.asarray(prim.joints.coefficients[ip], float)
        if C.shape[1] != n_joints or C.shape[0] > ph.degree + 1:
            raise ValueError(f"{prim.name}: phase {ph.name} has coefficients {C.shape}")
        # a refinement may raise a phase's degree: the same polynomial, elevated
        put_joints(nlp, x0, ph, elevate_degree(C, ph.degree), T[ip])
    return x0


def with_forces_of(
    nlp: PrimitiveNLP,
    biped: Biped,
    prim: Primitive,
    x0: np.ndarray,
    contacts,
) -> np.ndarray:
    """``x0`` (joints already ``prim``'s, :func:`guess_from`) with the contact forces that go
    with them: the other foot's edge weights fitted to ``prim``'s polynomial forces
    (non-negative least squares per coefficient and corner: exact for forces inside the
    pyramid), then the stance edge weights fitted to the ground wrench of the joint motion less
    the other foot's (:func:`fit_stance_weights`).

    The default weights of :func:`initial_guess` leave the base residual of the inverse
    dynamics at about the weight (Romeo: 1.3e2 N at the start of a turn pair built from
    verified primitives), and Ipopt's first iterations then wander far from that solution.
    """
    x0 = x0.copy()
    weight = biped.mass * biped.gravity
    for ip, ph in enumerate(nlp.phases):
        edges = pyramid_edges(biped.friction, ph.other_pitch)
        F = prim.other_forces[ip] if ip < len(prim.other_forces) else None
        if not ph.n_other or F is None or F.shape[1] != 3 * ph.n_other:
            continue
        F = elevate_degree(np.asarray(F, float), ph.degree) / weight
        L = np.zeros((ph.degree + 1, 4 * ph.n_other))
        for i in range(ph.degree + 1):
            for k in range(ph.n_other):
                L[i, 4 * k : 4 * k + 4] = nnls(edges, F[i, 3 * k : 3 * k + 3])[0]
        put_other_weights(nlp, biped, x0, ph, L)
    return fit_stance_weights(nlp, biped, x0, contacts, prim.gravity(biped))


def fit_stance_weights(
    nlp: PrimitiveNLP, biped: Biped, x0: np.ndarray, contacts, gravity: np.ndarray | None = None
) -> np.ndarray:
    """``x0`` with every sample's stance edge weights fitted to the ground wrench its joint
    motion needs, less the other foot's wrench from its edge weights in ``x0``
    (:func:`stance_edge_weights`; ``gravity`` in the stance sole frame, default the model's).
    """
    x0 = x0.copy()
    weight = biped.mass * biped.gravity
    P_stance = stance_corners(biped, nlp.stance)
    for ip, ph in enumerate(nlp.phases):
        N = len(ph.s)
        W_other = np.zeros((N, 6))
        if ph.n_other:
            E = edge_wrenches(
                contacts[ip].other_points, pyramid_edges(biped.friction, ph.other_pitch)
            )
            W_other = (ph.B[0] @ nlp.block(x0, "Lother", ph) @ E.T) * weight
        Q, V, A = (nlp.block(x0, nm, ph) for nm in "QVA")
        Ls = np.column_stack(
            [
                stance_edge_weights(
                    biped, nlp.stance, Q[:, j], V[:, j], A[:, j], P_stance, W_other[j], gravity
                )
                for j in range(N)
            ]
        )
        x0[slice(*nlp.index[f"Lstance_{ph.name}"])] = Ls.ravel(order="F")
    return x0


def continued_guess(
    nlp: PrimitiveNLP,
    spec: PrimitiveSpec,
    x_neighbour: np.ndarray,
    neighbour_states: tuple[BoundaryState, BoundaryState],
    states: tuple[BoundaryState, BoundaryState],
    bounds: tuple[np.ndarray, np.ndarray],
) -> np.ndarray:
    """A neighbour's optimum ``x_neighbour`` (same structure, same phase durations) continued to
    ``spec``: its joint trajectory plus the quintic that carries the neighbour's boundary states
    ``(Q0, Q3)`` to ``spec``'s (:class:`~..model.trajectory.QuinticSegment`, written exactly in
    each phase's Bezier basis: every degree is at least :data:`.spec.MIN_DEGREE` = 5), clipped to
    ``spec``'s bounds ``(lbx, ubx)`` and lifted (:func:`put_joints`); forces as the neighbour's.

    So the start meets the new boundary states and every lifting and continuity row (to
    rounding); the neighbour's optimum merely clipped to the new bounds breaks them at both
    ends. On the TULip 0.20 -> 0.15 m step (153 iterations cold) this start took 65 iterations
    to the cold optimum (energy +0.01 %), the clipped one 253 (to +0.8 %).
    """
    lbx, ubx = bounds
    T = phase_durations(spec)
    times = np.concatenate([[0.0], np.cumsum(T)])

    def change(new: BoundaryState, old: BoundaryState) -> tuple[np.ndarray, ...]:
        return (
            new.q_joints - old.q_joints,
            new.v_joints - old.v_joints,
            new.a_joints - old.a_joints,
        )

    shift = QuinticSegment.from_boundary(
        0.0,
        times[-1],
        *change(states[0], neighbour_states[0]),
        *change(states[1], neighbour_states[1]),
    )
    x = np.array(x_neighbour, float, copy=True)
    for ip, ph in enumerate(nlp.phases):
        nodes = np.linspace(0.0, 1.0, ph.degree + 1)
        D = shift.positions(times[ip] + nodes * T[ip])
        a, b = nlp.index[f"Cq_{ph.name}"]
        C = x[a:b].reshape(ph.degree + 1, -1, order="F")
        C = C + np.linalg.solve(bernstein_matrix(ph.degree, nodes), D)
        C = np.clip(C.ravel(order="F"), lbx[a:b], ubx[a:b]).reshape(C.shape, order="F")
        put_joints(nlp, x, ph, C, T[ip])
    return x


def complete_guess(
    nlp: PrimitiveNLP, compiled: CompiledRobot, x0: np.ndarray, p: np.ndarray
) -> np.ndarray:
    """``x0`` with each sample's lifted torques set to the inverse dynamics of its joint motion
    and forces, and its power slacks to ``|tau q'|``.
    """
    x0 = x0.copy()
    for ip, (ph, lay) in enumerate(zip(nlp.phases, nlp.sample_layouts, strict=True)):
        Z = nlp.sample_vectors(x0, ph)
        fn = compiled.functions(nlp.stance, ph.n_other, lay.tilt)
        G = np.asarray(fn.eval.map(len(ph.s))(Z, nlp.sample_parameters(p, ip))[0])
        tau = Z[lay.z["tau"], :] + G[lay.g["tau"], :]
        x0[slice(*nlp.index[f"Tau_{ph.name}"])] = tau.ravel(order="F")
        x0[slice(*nlp.index[f"S_{ph.name}"])] = (
            np.abs(tau * Z[lay.z["v"], :]).ravel(order="F") + 1e-6
        )
    return x0


# ---------------------------------------------------------------------------------------------
# the task-space guess
# ---------------------------------------------------------------------------------------------
TOE_PITCH = 0.12  # [rad] heel-up angle at lift-off, toe-up angle at touch-down
CLEARANCE_EXTRA = 0.01  # [m] above the spec's clearance at mid-swing
POSTURE_WEIGHT = 1e-2  # pull towards the joint-space smoothstep (nullspace of the tasks)
FIT_POINTS_PER_COEFFICIENT = 3
MOMENT_SCALE = 10.0  # [1/m] moments against forces in the wrench fit (0.1 m lever)


def _rot_y(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _roll(M: pin.SE3, pivot: np.ndarray, angle: float) -> pin.SE3:
    """``M`` rotated by ``angle`` about the lateral (y) axis through the world point ``pivot``."""
    R = _rot_y(angle)
    return pin.SE3(R @ M.rotation, pivot + R @ (M.translation - pivot))


class RootedKinematics:
    """Other-sole pose and CoM of a joint vector, the model rooted at the stance sole (fixed at
    the origin; pinocchio).
    """

    def __init__(self, biped: Biped, stance: Side) -> None:
        self.biped, self.stance = biped, stance
        self.model = biped.model
        self.data = biped.model.createData()
        self.fid_stance = biped.sole_frame_ids[stance]
        self.fid_other = biped.sole_frame_ids[stance.other]

    def __call__(self, qj: np.ndarray) -> tuple[pin.SE3, np.ndarray]:
        """(other sole placement, CoM) in the stance sole frame."""
        q = self.biped.configuration(qj)
        pin.framesForwardKinematics(self.model, self.data, q)
        inv = self.data.oMf[self.fid_stance].inverse()
        com = pin.centerOfMass(self.model, self.data, q, False)
        return inv * self.data.oMf[self.fid_other], inv.act(com)


def _task_residual(kin, qj, M_target, c_target, q_ref) -> np.ndarray:
    M, com = kin(qj)
    e_pos = M.translation - M_target.translation
    e_rot = pin.log3(M.rotation @ M_target.rotation.T)
    e_com = com[:2] - c_target
    e_post = np.sqrt(POSTURE_WEIGHT) * (qj - q_ref)
    return np.concatenate([e_pos, 0.1 * e_rot, e_com, e_post])


def _ik(kin, q_start, M_target, c_target, q_ref, lo, hi, iterations: int = 8) -> np.ndarray:
    """Gauss-Newton with forward-difference Jacobians, clipped to the joint limits."""
    q = q_start.copy()
    h = 1e-6
    for _ in range(iterations):
        r = _task_residual(kin, q, M_target, c_target, q_ref)
        J = np.empty((r.size, q.size))
        for i in range(q.size):
            dq = q.copy()
            dq[i] += h
            J[:, i] = (_task_residual(kin, dq, M_target, c_target, q_ref) - r) / h
        step = np.linalg.lstsq(J, -r, rcond=None)[0]
        q = np.clip(q + step, lo, hi)
        if np.abs(step).max() < 1e-7:
            break
    return q


def _fit_bezier(
    phases, T: np.ndarray, t_fit: list[np.ndarray], q_fit: list[np.ndarray], q0, q3
) -> list[np.ndarray]:
    """Per joint, least-squares Bezier coefficients of every phase through the IK points, with
    the boundary postures (first/last three coefficients) and C2 continuity imposed exactly.
    """
    sizes = [ph.degree + 1 for ph in phases]
    offs = np.concatenate([[0], np.cumsum(sizes)])
    m = offs[-1]
    rows_A, E_rows = [], []
    for ip, ph in enumerate(phases):
        B = bernstein_matrix(ph.degree, t_fit[ip] / T[ip], 0)
        A = np.zeros((B.shape[0], m))
        A[:, offs[ip] : offs[ip + 1]] = B
        rows_A.append(A)
    A = np.vstack(rows_A)
    f_rows = []
    n = q0.size
    # boundary: first and last three coefficients equal the postures
    for c in range(3):
        e = np.zeros(m)
        e[c] = 1.0
        E_rows.append(e)
        f_rows.append(("q0", None))
        e = np.zeros(m)
        e[offs[-1] - 1 - c] = 1.0
        E_rows.append(e)
        f_rows.append(("q3", None))
    # continuity of position, velocity, acceleration (the NLP's cont0/1/2)
    for ip in range(len(phases) - 1):
        da, db = phases[ip].degree, phases[ip + 1].degree
        Ta, Tb = T[ip], T[ip + 1]
        a0, b0 = offs[ip], offs[ip + 1]
        for coeffs_a, coeffs_b in (
            ({da: 1.0}, {0: 1.0}),
            ({da: da * Tb, da - 1: -da * Tb}, {1: db * Ta, 0: -db * Ta}),
            (
                {
                    da: da * (da - 1) * Tb**2,
                    da - 1: -2 * da * (da - 1) * Tb**2,
                    da - 2: da * (da - 1) * Tb**2,
                },
                {2: db * (db - 1) * Ta**2, 1: -2 * db * (db - 1) * Ta**2, 0: db * (db - 1) * Ta**2},
            ),
        ):
            e = np.zeros(m)
            for i, v in coeffs_a.items():
                e[a0 + i] += v
            for i, v in coeffs_b.items():
                e[b0 + i] -= v
            E_rows.append(e)
            f_rows.append(("zero", None))
    E = np.array(E_rows)
    K = np.block([[A.T @ A + 1e-9 * np.eye(m), E.T], [E, np.zeros((len(E), len(E)))]])
    Y = np.vstack(q_fit)  # (points, n)
    out = np.zeros((m, n))
    for j in range(n):
        f = np.array(
            [q0[j] if kind == "q0" else q3[j] if kind == "q3" else 0.0 for kind, _ in f_rows]
        )
        sol = np.linalg.solve(K, np.concatenate([A.T @ Y[:, j], f]))
        out[:, j] = sol[:m]
    return [out[offs[ip] : offs[ip + 1], :] for ip in range(len(phases))]


#: a stair swing's guess (:func:`_stair_swing`): the fractions of the swing it rises over, moves
#: forward between and descends from
STAIR_SWING = (0.3, 0.15, 0.85, 0.7)


def _stair_swing(interpolate, ip: int, s: float, ends, corners, profile, clearance: float):
    """The sole pose of a stair swing's guess at ``s``: up to the clearance over the highest
    tread in the first ``STAIR_SWING[0]`` of the swing, forward between ``STAIR_SWING[1]`` and
    ``[2]``, down onto the landing from ``[3]`` on (the orientation as the straight guess's).
    """
    rise_end, go0, go1, fall0 = STAIR_SWING
    a, b = ends
    top = max(profile.heights) + clearance + CLEARANCE_EXTRA
    low_a = min(a.act(c)[2] for c in corners) - a.translation[2]
    z_top = top - low_a
    w_x = float(smoothstep(min(max((s - go0) / (go1 - go0), 0.0), 1.0)))
    M = interpolate(ip, w_x)
    if s <= 0.5:
        z = a.translation[2] + (z_top - a.translation[2]) * float(smoothstep(min(s / rise_end, 1)))
    else:
        f = min(max((s - fall0) / (1.0 - fall0), 0.0), 1.0)
        z = z_top + (b.translation[2] - z_top) * float(smoothstep(f))
    p = M.translation.copy()
    p[2] = z
    return pin.SE3(M.rotation, p)


def joint_guess(
    biped: Biped, stance: Side, phases, T, contacts, Q0, Q3, clearance: float, profile=None
):
    """Bezier coefficients ((d+1) x n per phase) of the task-space initial guess.

    Over stairs (``profile``, :class:`~wpsynth.model.terrain.SwingProfile`) the swing sole goes
    up first, across at ``clearance`` over the highest tread, and down onto its landing
    (:data:`STAIR_SWING`), instead of a bump over the straight line, which passes through the
    nosings.
    """
    kin = RootedKinematics(biped, stance)
    M0, c0 = kin(Q0)
    M3, c3 = kin(Q3)
    lo = biped.limits.lower + COEFFICIENT_LIMIT_MARGIN
    hi = biped.limits.upper - COEFFICIENT_LIMIT_MARGIN
    times = np.concatenate([[0.0], np.cumsum(T)])
    total = times[-1]
    flat = [ip for ip, ph in enumerate(phases) if ph.contact is Contact.FLAT]
    flat_time = sum(T[ip] for ip in flat)
    # sole placements at the phase boundaries
    ends: list[tuple[pin.SE3, pin.SE3]] = []
    for ip, ph in enumerate(phases):
        pts = contacts[ip].other_points
        if ph.contact is Contact.TOE:
            ends.append((M0, _roll(M0, pts.mean(axis=0), TOE_PITCH)))
        elif ph.contact is Contact.HEEL:
            ends.append((_roll(M3, pts.mean(axis=0), -TOE_PITCH), M3))
        elif ph.contact is Contact.FLAT:
            M = M0 if ip == 0 or not any(p.contact is Contact.AIR for p in phases[:ip]) else M3
            ends.append((M, M))
        else:
            ends.append((None, None))
    for ip, ph in enumerate(phases):  # the flight joins its neighbours' ends
        if ph.contact is Contact.AIR:
            start = ends[ip - 1][1] if ip > 0 else M0
            end = ends[ip + 1][0] if ip + 1 < len(phases) else M3
            ends[ip] = (start, end)
    sole = biped.foot.vertices(stance.other)
    corners = np.column_stack([sole, np.zeros(4)])

    def interpolate(ip: int, w: float) -> pin.SE3:
        a, b = ends[ip]
        p = (1 - w) * a.translation + w * b.translation
        return pin.SE3(a.rotation @ pin.exp3(w * pin.log3(a.rotation.T @ b.rotation)), p)

    lift = {}  # per flight: the bump that puts the lowest corner above the clearance at mid
    for ip, ph in enumerate(phases):
        if ph.contact is Contact.AIR:
            mid = interpolate(ip, 0.5)
            low = min(mid.act(c)[2] for c in corners)
            lift[ip] = max(clearance + CLEARANCE_EXTRA - low, 0.0)

    def sole_target(ip: int, s: float) -> pin.SE3:
        a, b = ends[ip]
        w = float(smoothstep(s))
        contact = phases[ip].contact
        if contact is Contact.AIR and profile is not None and not profile.flat:
            return _stair_swing(interpolate, ip, s, ends[ip], corners, profile, clearance)
        if contact is Contact.AIR:
            M = interpolate(ip, w)
            return pin.SE3(
                M.rotation, M.translation + [0.0, 0.0, lift[ip] * np.sin(np.pi * s) ** 2]
            )
        if contact is Contact.TOE:
            return _roll(a, contacts[ip].other_points.mean(axis=0), w * TOE_PITCH)
        if contact is Contact.HEEL:
            return _roll(b, contacts[ip].other_points.mean(axis=0), -(1 - w) * TOE_PITCH)
        return a

    def com_target(t: float) -> np.ndarray:
        if not flat:
            return c0[:2] + float(smoothstep(t / total)) * (c3[:2] - c0[:2])
        done = 0.0
        for ip in flat:
            if t >= times[ip + 1]:
                done += T[ip]
            elif t > times[ip]:
                done += t - times[ip]
        return c0[:2] + float(smoothstep(done / flat_time)) * (c3[:2] - c0[:2])

    t_fit, q_fit = [], []
    q = Q0.copy()
    for ip, ph in enumerate(phases):
        npts = FIT_POINTS_PER_COEFFICIENT * (ph.degree + 1)
        s = np.linspace(0.0, 1.0, npts)
        if ph.contact is Contact.AIR and not np.any(np.isclose(s, 0.5)):
            s = np.sort(np.append(s, 0.5))
        qs = []
        for si in s:
            t = times[ip] + si * T[ip]
            w = float(smoothstep(t / total))
            q_ref = Q0 + w * (Q3 - Q0)
            q = _ik(kin, q, sole_target(ip, si), com_target(t), q_ref, lo, hi)
            qs.append(q.copy())
        t_fit.append(s * T[ip])
        q_fit.append(np.array(qs))
    return _fit_bezier(phases, T, t_fit, q_fit, Q0, Q3)


def stance_edge_weights(
    biped: Biped,
    stance: Side,
    q: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    stance_points: np.ndarray,
    other_wrench: np.ndarray,
    gravity: np.ndarray | None = None,
) -> np.ndarray:
    """Non-negative stance edge weights (16, units of the weight) whose wrench best matches the
    ground wrench that the motion ``(q, v, a)`` rooted at the stance sole needs, less
    ``other_wrench`` (under ``gravity`` in the stance sole frame: a slope's leans).
    """
    m, d = biped.model, biped.data
    qf, vf, af = rooted_base_state(biped, stance, q, v, a)
    pin.forwardKinematics(m, d, qf, vf, af)
    with leaning_gravity(m, gravity):
        tau0 = pin.rnea(m, d, qf, vf, af)
    W = d.oMi[1].act(pin.Force(tau0[:6])).vector - other_wrench
    E = edge_wrenches(stance_points, pyramid_edges(biped.friction)) * biped.mass * biped.gravity
    D = np.array([1.0, 1.0, 1.0, MOMENT_SCALE, MOMENT_SCALE, MOMENT_SCALE])
    lam, _ = nnls(D[:, None] * E, D * W)
    return lam


def task_space_guess(
    nlp: PrimitiveNLP,
    biped: Biped,
    spec: PrimitiveSpec,
    Q0: Posture,
    Q3: Posture,
    contacts,
) -> np.ndarray:
    """The task-space primal guess (module docstring), before :func:`complete_guess`."""
    b = biped
    x0 = initial_guess(nlp, b, spec, Q0, Q3)  # the flat phases' shares of the weight
    T = phase_durations(spec)
    from .stairs import terrain_profile

    coeffs = joint_guess(
        b, spec.stance, nlp.phases, T, contacts, Q0.q_joints, Q3.q_joints, spec.clearance,
        terrain_profile(b, spec),
    )  # fmt: skip
    for ip, ph in enumerate(nlp.phases):
        put_joints(nlp, x0, ph, coeffs[ip], T[ip])
    gravity = slope_gravity(spec.stance_slope, b.gravity) if spec.stance_slope else None
    return fit_stance_weights(nlp, b, x0, contacts, gravity)
