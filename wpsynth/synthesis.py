"""The walking-primitive NLP (report §4.2, eqs. 4.4-4.6), built with CasADi, solved with Ipopt.

Formulation (a step; report §4.2.2 with the postures of §5.2.2):

* **Decision variables.** Per phase, the Bernstein coefficients of every joint polynomial
  (report eq. 4.6, same polynomial space, better conditioned basis); the sampled joint positions,
  velocities and accelerations *lifted* as variables tied to the coefficients by linear
  equalities (sparser Hessian than coefficients only); the forces at the four (slightly inset)
  sole corners of the root foot at every sample; and, in phases with a second contact (toe edge
  in pre-swing, heel edge in post-swing), Bernstein coefficients of the forces at that edge's
  two corners.
* **Root.** The kinematic tree is rooted at the stance sole (exactly fixed, flat, at the world
  origin): the floating base follows from the joints, so the stance-foot constraint holds at
  every instant, not only at samples.
* **Objective.** ``w_p * integral sum_i |tau_i qd_i|`` (the absolute mechanical power, report
  eq. 4.5), exact through slack variables ``s_i >= +-tau_i qd_i`` (a smooth approximation
  ``sqrt(x^2 + eps^2)`` made Ipopt crawl: its curvature 1/eps at zero power is huge), plus
  the smallest regularisation that keeps Ipopt well posed: ``w_a * integral |qdd|^2`` and
  ``w_f * sum |f|^2`` on the contact forces (which are otherwise not unique on a flat foot).
  Integrals use the trapezoidal rule on the samples.
* **Constraints** at the samples: dynamics consistency (base residual of the inverse dynamics
  with the contact forces = 0); forces unilateral inside a friction pyramid of ``mu/sqrt(2)``
  (so inside the cone); ZMP inside the phase's support polygon shrunk by the margin; joint
  torques within 98 % of the limits. Joint positions and velocities are bounded through their
  Bezier coefficients (convex-hull property), so those bounds hold at every instant. Pre-swing:
  the two toe corners stay where they were at Q0 (foot rotates about the toe edge); swing: every
  sole corner above the floor, all corners above the clearance at mid-swing, the swing corners
  stay ``FOOT_GAP`` beyond the stance sole's inner edge (no collision); post-swing: heel corners
  at their Q3 positions. The edge forces vanish at both ends of their phase (lift-off and
  touch-down without impact; Q1/Q2 carry the whole weight on the stance foot).
* **Boundary.** Position, velocity and acceleration continuity between phases (linear in the
  coefficients); at t0 and t3 the cached static postures with zero velocity and acceleration.

The structure depends only on (robot, stance side, degrees, samples); durations, postures, contact
points, support polygons, margins and weights are NLP parameters or bounds, so one built solver
serves every step length (``StepSynthesizer`` caches it).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from enum import Enum
from typing import Any

import casadi as ca
import numpy as np

from .dynamics import SymbolicBiped
from .errors import SynthesisFailed
from .flags import PostureFlag, Weight
from .postures import Posture, PostureSolver
from .primitive import PhaseContact, Primitive, pyramid_edges
from .robot import HEEL_VERTICES, TOE_VERTICES, Biped, Side
from .spec import PrimitiveKind, StepSpec
from .support import convex_hull
from .trajectory import PiecewiseBezier, bernstein_matrix, derivative_coefficients

COP_INSET = 0.004  # [m] root-foot corner forces act this far inside the sole edges
TORQUE_FRACTION = 0.98
VELOCITY_FRACTION = 0.98
LIMIT_MARGIN = 1e-3  # [rad] on joint-position Bezier coefficients
FOOT_GAP = 0.01  # [m] swing sole corners beyond the stance sole's inner edge
MAX_HALFSPACES = 10
CONTACT_PENALTY = 1e6  # [1/m^2]: 1 mm of mean contact drift costs as much as 1 J


pyramid = pyramid_edges  # edges (3 x 4) of the friction pyramid inscribed in the cone


DEFAULT_IPOPT = {
    "tol": 1e-6,
    "constr_viol_tol": 1e-7,
    "max_iter": 1000,
    "mumps_pivot_order": 5,  # METIS: measured 6.3 s vs 23 s with 6 on TULip
    "print_level": 0,
    "sb": "yes",
}

WARM_IPOPT = {
    "warm_start_init_point": "yes",
    "mu_init": 1e-3,
    "warm_start_bound_push": 1e-6,
    "warm_start_slack_bound_push": 1e-6,
    "warm_start_mult_bound_push": 1e-6,
}


@dataclass(frozen=True)
class SolveResult:
    """Raw solver outcome (in the spirit of ``qpsolvers.Solution``)."""

    found: bool
    status: str
    iterations: int
    build_time: float
    solve_time: float
    objective: float
    x: np.ndarray
    extras: dict[str, Any]


class Contact(str, Enum):
    """What the non-root foot touches in a phase."""

    AIR = "air"
    TOE = "toe"  # toe edge on the floor, the foot rotates about it
    HEEL = "heel"  # heel edge on the floor
    FLAT = "flat"  # whole sole flat on the floor


CONTACT_VERTICES = {
    Contact.AIR: (),
    Contact.TOE: TOE_VERTICES,
    Contact.HEEL: HEEL_VERTICES,
    Contact.FLAT: (0, 1, 2, 3),
}
# Coordinates held per contact vertex (index into CONTACT_VERTICES): a rolling edge keeps one
# corner fixed and the other's x and z (its y follows from the rigid edge; holding it too would
# give a zero Jacobian row); a flat sole adds the z of a third corner: 5 and 6 equations.
CONTACT_ROWS = {
    Contact.AIR: (),
    Contact.TOE: ((0, (0, 1, 2)), (1, (0, 2))),
    Contact.HEEL: ((0, (0, 1, 2)), (1, (0, 2))),
    Contact.FLAT: ((0, (0, 1, 2)), (3, (0, 2)), (1, (2,))),
}


@dataclass(frozen=True)
class PhaseLayout:
    """One phase of a primitive kind: its name, the other foot's contact, and the load
    conditions at its ends (other foot unloaded at the start / end, root unloaded at the end).
    """

    name: str
    contact: Contact
    other_zero_start: bool = False
    other_zero_end: bool = False
    root_zero_end: bool = False
    other_half_start: bool = False  # `stand`: each foot carries half the weight, centred
    other_half_end: bool = False

    def root_share(self, s: np.ndarray) -> np.ndarray:
        """Fraction of the weight on the root foot along the phase (for the initial guess)."""
        a = 0.5 if self.other_half_start else 1.0
        b = 0.0 if self.root_zero_end else 0.5 if self.other_half_end else 1.0
        if self.contact is not Contact.FLAT:
            a = b = 1.0
        return a + (b - a) * np.asarray(s)


_STEP_LAYOUT = (
    PhaseLayout("pre_swing", Contact.TOE, other_zero_start=True, other_zero_end=True),
    PhaseLayout("swing", Contact.AIR),
    PhaseLayout("post_swing", Contact.HEEL, other_zero_start=True, other_zero_end=True),
)
LAYOUTS: dict[PrimitiveKind, tuple[PhaseLayout, ...]] = {
    PrimitiveKind.STEP: _STEP_LAYOUT,
    PrimitiveKind.TRANSITION: _STEP_LAYOUT,
    # start: from `stand` the weight moves onto the root foot, then the other makes a half step
    PrimitiveKind.START: (
        PhaseLayout("shift", Contact.FLAT, other_half_start=True, other_zero_end=True),
        *_STEP_LAYOUT,
    ),
    # stop: the rear foot makes a half step beside the root foot, then the weight is centred
    PrimitiveKind.STOP: (
        *_STEP_LAYOUT,
        PhaseLayout("shift", Contact.FLAT, other_zero_start=True, other_half_end=True),
    ),
    # ZMP shift (report §5.4): the weight goes from the root (rear) foot to the front one
    PrimitiveKind.ZMP_SHIFT: (
        PhaseLayout("shift", Contact.FLAT, other_zero_start=True, root_zero_end=True),
    ),
}


def primitive_flags(spec: StepSpec) -> tuple[PostureFlag, PostureFlag]:
    """Start and end flags of a primitive.

    Step (and transition L1 -> L2): from the stance foot L1/2 ahead carrying the weight to the
    swing foot L2/2 ahead, the weight still on the stance foot (now the rear one). ZMP shift:
    the front foot stays ahead by L/2 and the weight moves from the rear foot onto it.
    """
    w = spec.track_width
    half = spec.step_length / 2.0
    if spec.kind is PrimitiveKind.START:
        return PostureFlag(w), PostureFlag(w, front=spec.swing, dx=half, weight=Weight.REAR)
    if spec.kind is PrimitiveKind.STOP:
        start = PostureFlag(w, front=spec.stance, dx=half, weight=Weight.FRONT)
        return start.canonical(), PostureFlag(w).canonical()
    if spec.kind is PrimitiveKind.ZMP_SHIFT:
        half = spec.step_length / 2.0
        start = PostureFlag(w, front=spec.swing, dx=half, weight=Weight.REAR)
        end = PostureFlag(w, front=spec.swing, dx=half, weight=Weight.FRONT)
    else:
        start = PostureFlag(w, front=spec.stance, dx=spec.step_length / 2.0, weight=Weight.FRONT)
        end = PostureFlag(w, front=spec.swing, dx=spec.to_length / 2.0, weight=Weight.REAR)
    return start.canonical(), end.canonical()


step_flags = primitive_flags  # the step issue's name


class _PhaseStructure:
    """Symbolic pieces of one phase of the NLP."""

    def __init__(
        self,
        layout: PhaseLayout,
        degree: int,
        samples: int,
        prev: Contact | None,
        nxt: Contact | None,
    ):
        first, last = prev is None, nxt is None
        c = layout.contact
        # the contact at the phase start is already held (C2 continuity with a posture or with
        # a phase holding the same foot flat), or held at the previous phase's last sample
        pinned_start = first or (prev is Contact.FLAT and c is Contact.TOE)
        touchdown_before = prev is Contact.AIR or (prev is Contact.HEEL and c is Contact.FLAT)
        # a heel edge followed by a flat sole is held at its end by the flat phase
        pinned_end = last or (c is Contact.HEEL and nxt is Contact.FLAT)
        self.flat_touchdown_after = c is Contact.HEEL and nxt is Contact.FLAT
        self.layout = layout
        self.name = layout.name
        self.contact = layout.contact
        self.degree = degree
        s = np.linspace(0.0, 1.0, samples)
        if c is Contact.AIR and not np.any(np.isclose(s, 0.5)):
            # the clearance is specified at mid-swing: make mid-swing a sample (an even number
            # of samples would hold it only at the nearest one, ~3 mm lower for TULip)
            s = np.sort(np.append(s, 0.5))
        self.s = s if first else s[1:]
        self.n_other = len(CONTACT_VERTICES[layout.contact])
        self.B = [bernstein_matrix(degree, self.s, r) for r in range(3)]
        # trapezoid weights on [0, 1] over the samples that belong to this phase
        w = np.zeros(len(s))
        h = np.diff(s)
        w[:-1] += h / 2
        w[1:] += h / 2
        if not first:  # the first sample belongs to the previous phase: give it its share there
            w = w[1:]
            w[0] += h[0] / 2
        self.quad = w
        # Instants where the other foot's contact is held. A polynomial of degree d whose three
        # end rows are pinned (by a boundary posture) at one end is constant iff its d - 2 other
        # rows equal the pinned ones (d - 5 with both ends pinned), so holding the contact at
        # more instants makes the constraints (nearly) linearly dependent and Ipopt's
        # multipliers explode. Hold it at exactly that many instants, counting a touch-down
        # instant held by the previous phase, spread over the samples not fixed by a posture.
        m = degree + 1 - 3 * int(pinned_start) - 3 * int(pinned_end) - int(touchdown_before)
        cand = np.arange(len(self.s))[(self.s > 0) & ((self.s < 1) | (not pinned_end))]
        pick = np.unique(np.round(np.linspace(0, len(cand) - 1, max(min(m, len(cand)), 0))))
        self.contact_idx = [int(cand[int(i)]) for i in pick] if m > 0 else []


def _put_joints(x0: np.ndarray, idx: dict, ph: _PhaseStructure, C: np.ndarray, T: float) -> None:
    """Write joint Bezier coefficients ``C`` of one phase (duration ``T``) into a decision
    vector: the coefficients and the lifted q, q', q'' at the phase's samples.
    """
    a, bnd = idx[f"Cq_{ph.name}"]
    x0[a:bnd] = C.ravel(order="F")
    for r, nm in enumerate("QVA"):
        a, bnd = idx[f"{nm}_{ph.name}"]
        x0[a:bnd] = (ph.B[r] @ C / T**r).T.ravel(order="F")


class StepSynthesizer:
    """Builds the step NLP of a robot once per (stance, discretisation) and solves specs with it."""

    def __init__(self, biped: Biped, postures: PostureSolver | None = None) -> None:
        self.biped = biped
        self.sym = SymbolicBiped(biped)
        self.postures = postures or PostureSolver(biped, self.sym)
        self._built: dict[tuple, dict[str, Any]] = {}
        self._sample_funs: dict[tuple, ca.Function] = {}

    # -- per-sample function ---------------------------------------------------------------------
    def root_corners(self, root: Side) -> np.ndarray:
        """World positions (4 x 3) of the inset root-sole corners (root sole at the origin)."""
        v = self.biped.foot.vertices(root)
        c = v.mean(axis=0)
        d = v - c
        inset = v - np.sign(d) * COP_INSET
        return np.column_stack([inset, np.zeros(4)])

    def sample_fun(self, root: Side, n_other: int) -> ca.Function:
        """Per-sample dynamics of a rooted state with ``n_other`` point contacts on the other foot.

        ``(q, v, a, f_root[12], f_other[3k], p_other[3k]) -> (residual[6], tau[n], zmp[2],
        corners[12], com[3])``: corners are the world positions of the other sole's four
        corners (``FootGeometry.vertices`` order).
        """
        key = (root, n_other)
        if key in self._sample_funs:
            return self._sample_funs[key]
        b, S = self.biped, self.sym
        n = b.n_joints
        q, v, a = (ca.SX.sym(x, n) for x in ("q", "v", "a"))
        f_root = ca.SX.sym("f_root", 12)
        f_other = ca.SX.sym("f_other", 3 * n_other)
        p_other = ca.SX.sym("p_other", 3 * n_other)
        st = S.rooted_state(root, q, v, a)
        P_root = self.root_corners(root)

        def wrench(points, forces, k):
            w = ca.SX.zeros(6)
            for i in range(k):
                f = forces[3 * i : 3 * i + 3]
                p = points[3 * i : 3 * i + 3]
                w[:3] += f
                w[3:] += ca.vertcat(
                    p[1] * f[2] - p[2] * f[1], p[2] * f[0] - p[0] * f[2], p[0] * f[1] - p[1] * f[0]
                )
            return w

        W_root = wrench(ca.DM(P_root.ravel()), f_root, 4)
        W_other = wrench(p_other, f_other, n_other)
        res, tau = S.rooted_inverse_dynamics(st, q, {root: W_root, root.other: W_other})
        W = W_root + W_other
        zmp = ca.vertcat(-W[4] / W[2], W[3] / W[2])
        other_fid = b.sole_frame_ids[root.other]
        corners = []
        for vtx in b.foot.vertices(root.other):
            pos, _, _, _ = S.frame_kinematics(st, other_fid, np.array([vtx[0], vtx[1], 0.0]))
            corners.append(pos)
        com, _, _ = S.com_and_momentum_rate(st)
        fun = ca.Function(
            f"step_sample_{root.value}_{n_other}",
            [q, v, a, f_root, f_other, p_other],
            [res, tau, zmp, ca.vertcat(*corners), com],
            ["q", "v", "a", "f_root", "f_other", "p_other"],
            ["residual", "tau", "zmp", "corners", "com"],
        )
        self._sample_funs[key] = fun
        return fun

    # -- NLP structure ---------------------------------------------------------------------------
    def _structure_key(self, spec: StepSpec) -> tuple:
        layout = LAYOUTS[spec.kind]
        return (layout, spec.stance) + tuple(
            (spec.phases[p.name].degree, spec.phases[p.name].samples) for p in layout
        )

    def build(self, spec: StepSpec) -> dict[str, Any]:
        """The NLP for ``spec``'s structure (cached)."""
        key = self._structure_key(spec)
        if key in self._built:
            return self._built[key]
        t0 = time.perf_counter()
        b = self.biped
        n = b.n_joints
        root = spec.stance
        PYRAMID = pyramid(b.friction)  # noqa: N806
        layout = LAYOUTS[spec.kind]
        P = len(layout)
        phases = [
            _PhaseStructure(
                lay,
                spec.phases[lay.name].degree,
                spec.phases[lay.name].samples,
                layout[i - 1].contact if i > 0 else None,
                layout[i + 1].contact if i + 1 < P else None,
            )
            for i, lay in enumerate(layout)
        ]
        X: list[ca.MX] = []
        lbx: list[np.ndarray] = []
        ubx: list[np.ndarray] = []
        G: list[ca.MX] = []
        lbg: list[np.ndarray] = []
        ubg: list[np.ndarray] = []
        index: dict[str, tuple[int, int]] = {}
        nx = [0]

        def var(name, shape, lo=-np.inf, hi=np.inf):
            v = ca.MX.sym(name, *shape)
            X.append(ca.vec(v))
            size = shape[0] * shape[1]
            index[name] = (nx[0], nx[0] + size)
            nx[0] += size
            lbx.append(
                np.broadcast_to(lo, shape).T.ravel().astype(float)
                if np.ndim(lo)
                else np.full(size, lo, float)
            )
            ubx.append(
                np.broadcast_to(hi, shape).T.ravel().astype(float)
                if np.ndim(hi)
                else np.full(size, hi, float)
            )
            return v

        labels: list[str] = []

        def con(expr, lo, hi, label="?"):
            expr = ca.vec(expr)
            G.append(expr)
            k = expr.numel()
            labels.extend([label] * k)
            lbg.append(np.full(k, lo, float) if np.isscalar(lo) else np.asarray(lo, float).ravel())
            ubg.append(np.full(k, hi, float) if np.isscalar(hi) else np.asarray(hi, float).ravel())

        # parameters
        P_T = ca.MX.sym("T", P)
        P_o = [ca.MX.sym(f"p_other_{p.name}", 3 * p.n_other) for p in phases]
        P_A = [ca.MX.sym(f"A_{p.name}", MAX_HALFSPACES, 2) for p in phases]
        P_b = [ca.MX.sym(f"b_{p.name}", MAX_HALFSPACES) for p in phases]
        P_clear = ca.MX.sym("clearance")
        P_w = ca.MX.sym("weights", 3)
        P_y = ca.MX.sym("y_inner")  # lateral bound for the swing corners (signed)
        params = [P_T, *P_o, *P_A, *P_b, P_clear, P_w, P_y]

        def hold(corners, points, contact, cols, label):
            """Other-foot contact vertices at their fixed world points at sample ``cols``."""
            for iv, coords in CONTACT_ROWS[contact]:
                vtx = CONTACT_VERTICES[contact][iv]
                rows = [3 * vtx + c for c in coords]
                target = points[[3 * iv + c for c in coords]]
                con(
                    corners[rows, cols] - ca.repmat(target, 1, len(cols)),
                    0,
                    0,
                    label=f"{label}{iv}",
                )

        lo_q = b.limits.lower + LIMIT_MARGIN
        hi_q = b.limits.upper - LIMIT_MARGIN
        vmax = VELOCITY_FRACTION * b.limits.velocity
        tmax = TORQUE_FRACTION * b.limits.effort
        weight = b.mass * b.gravity
        side_sign = root.other.lateral_sign
        J = 0
        Cq_list = []
        for ip, ph in enumerate(phases):
            T = P_T[ip]
            d = ph.degree
            N = len(ph.s)
            Cq = var(f"Cq_{ph.name}", (d + 1, n), lo_q, hi_q)
            Cq_list.append(Cq)
            Qs = var(f"Q_{ph.name}", (n, N))
            Vs = var(f"V_{ph.name}", (n, N))
            As = var(f"A_{ph.name}", (n, N))
            con(Qs - ca.mtimes(ca.DM(ph.B[0]), Cq).T, 0, 0, label="lift_q")
            con(Vs * T - ca.mtimes(ca.DM(ph.B[1]), Cq).T, 0, 0, label="lift_v")
            con(As * T**2 - ca.mtimes(ca.DM(ph.B[2]), Cq).T, 0, 0, label="lift_a")
            # joint velocity via the derivative's Bezier coefficients (holds at every instant)
            D1 = ca.DM(derivative_coefficients(d, 1))
            dC = ca.mtimes(D1, Cq)
            con(dC - T * np.tile(vmax, (d, 1)) * 1.0, -np.inf, 0, label="vel_hi")
            con(dC + T * np.tile(vmax, (d, 1)) * 1.0, 0, np.inf, label="vel_lo")
            # contact forces: non-negative weights of the friction-pyramid edges at each corner
            # (simple bounds, no degenerate active sets; scaled by the robot's weight)
            hi_r = np.full((16, N), np.inf)
            if ph.layout.root_zero_end:
                hi_r[:, N - 1] = 0.0  # the whole weight on the other foot at the end
            Lr = var(f"Lroot_{ph.name}", (16, N), 0.0, hi_r)
            Fr = ca.mtimes(ca.DM(np.kron(np.eye(4), PYRAMID)), Lr) * weight
            k = ph.n_other
            if k:
                lo_f = np.zeros((d + 1, 4 * k))
                hi_f = np.full((d + 1, 4 * k), np.inf)
                if ph.layout.other_zero_start:
                    hi_f[0, :] = 0.0  # e.g. touch-down without load
                if ph.layout.other_zero_end:
                    hi_f[d, :] = 0.0  # e.g. lift-off without load
                # at `stand` the other foot carries half the weight, centred: 1/32 per edge
                for row, half in ((0, ph.layout.other_half_start), (d, ph.layout.other_half_end)):
                    if half:
                        lo_f[row, :] = hi_f[row, :] = 0.5 / (4 * k)
                Lf = var(f"Lother_{ph.name}", (d + 1, 4 * k), lo_f, hi_f)
                Cf = ca.mtimes(Lf, ca.DM(np.kron(np.eye(k), PYRAMID).T)) * weight
                Fo = ca.mtimes(ca.DM(ph.B[0]), Cf).T  # (3k x N)
                Po = ca.repmat(P_o[ip], 1, N)
            else:
                Fo = ca.MX(0, N)
                Po = ca.MX(0, N)
            F = self.sample_fun(root, k).map(N)
            res, tau, zmp, corners, _com = F(Qs, Vs, As, Fr, Fo, Po)
            con(res, 0, 0, label="residual")
            con(tau, np.tile(-tmax, N), np.tile(tmax, N), label="torque")
            # ZMP in the support polygon shrunk by the margin (rows padded with 0 <= 1)
            con(ca.mtimes(P_A[ip], zmp) - ca.repmat(P_b[ip], 1, N), -np.inf, 0, label="zmp")
            # kinematic contacts of the other foot
            z_idx = [3 * c + 2 for c in range(4)]
            if ph.contact is Contact.AIR:
                inner = ph.s < 1.0  # the last sample touches down (heel at its place)
                zc = ca.vertcat(*[corners[i, :] for i in z_idx])
                con(zc[:, np.flatnonzero(inner)], 0, np.inf, label="swing_z")
                mid = int(np.argmin(np.abs(ph.s - 0.5)))  # exactly 0.5 (see _PhaseStructure)
                con(zc[:, mid] - P_clear, 0, np.inf, label="clearance")
                yc = ca.vertcat(*[corners[3 * c + 1, :] for c in range(4)])
                con(side_sign * yc - P_y, 0, np.inf, label="collision")
                if ip + 1 < P and phases[ip + 1].contact is not Contact.AIR:
                    nxt = phases[ip + 1]
                    hold(corners, P_o[ip + 1], nxt.contact, [N - 1], "touchdown")
            else:
                if ph.contact_idx:
                    hold(corners, P_o[ip], ph.contact, ph.contact_idx, ph.contact.value)
                if ph.flat_touchdown_after:  # the sole comes down flat at the phase end
                    hold(corners, P_o[ip + 1], Contact.FLAT, [N - 1], "flat_touchdown")
                if ph.contact is not Contact.FLAT:
                    # no sole corner below the floor while the foot rolls (samples whose
                    # state is neither fixed by a posture nor held)
                    free = [
                        j
                        for j in range(N)
                        if j not in ph.contact_idx
                        and not (ph.s[j] == 0.0 or (ip == P - 1 and ph.s[j] == 1.0))
                        and not (ph.flat_touchdown_after and j == N - 1)
                    ]
                    if free:
                        zc = ca.vertcat(*[corners[i, :] for i in z_idx])
                        con(zc[:, free], 0, np.inf, label="rolling_z")
                # between those instants the contact is also held by a stiff quadratic penalty
                # on every sample (hard equalities there would be linearly dependent, see
                # above); without it a rolling toe drifted ~1 mm and its CoP left the edge
                for iv, coords in CONTACT_ROWS[ph.contact]:
                    vtx = CONTACT_VERTICES[ph.contact][iv]
                    rows = [3 * vtx + c for c in coords]
                    target = P_o[ip][[3 * iv + c for c in coords]]
                    drift = corners[rows, :] - ca.repmat(target, 1, N)
                    J += CONTACT_PENALTY * ca.sumsqr(drift) / N
            # exact |tau qd| via a slack: s >= tau qd, s >= -tau qd (at the optimum s = |tau qd|)
            Sp = var(f"S_{ph.name}", (n, N), 0.0, np.inf)
            pw = tau * Vs
            con(Sp - pw, 0, np.inf, label="power_pos")
            con(Sp + pw, 0, np.inf, label="power_neg")
            wq = ca.DM(ph.quad).T * T
            J += P_w[0] * ca.mtimes(wq, ca.sum1(Sp).T)
            J += P_w[1] * ca.mtimes(wq, ca.sum1(As**2).T)
            J += P_w[2] * (ca.sumsqr(Fr) / weight**2) * 1e3
            if k:
                J += P_w[2] * (ca.sumsqr(Fo) / weight**2) * 1e3
        # continuity of position, velocity, acceleration between phases
        for ip in range(len(phases) - 1):
            Ca, Cb = Cq_list[ip], Cq_list[ip + 1]
            da, db = phases[ip].degree, phases[ip + 1].degree
            Ta, Tb = P_T[ip], P_T[ip + 1]
            con(Ca[da, :] - Cb[0, :], 0, 0, label="cont0")
            con(
                da * (Ca[da, :] - Ca[da - 1, :]) * Tb - db * (Cb[1, :] - Cb[0, :]) * Ta,
                0,
                0,
                label="cont1",
            )
            con(
                da * (da - 1) * (Ca[da, :] - 2 * Ca[da - 1, :] + Ca[da - 2, :]) * Tb**2
                - db * (db - 1) * (Cb[2, :] - 2 * Cb[1, :] + Cb[0, :]) * Ta**2,
                0,
                0,
                label="cont2",
            )
        x = ca.vertcat(*X)
        g = ca.vertcat(*G)
        p = ca.vertcat(*[ca.vec(pp) for pp in params])
        nlp = {"x": x, "f": J, "g": g, "p": p}
        built = {
            "nlp": nlp,
            "index": index,
            "lbx": np.concatenate(lbx),
            "ubx": np.concatenate(ubx),
            "lbg": np.concatenate(lbg),
            "ubg": np.concatenate(ubg),
            "phases": phases,
            "params": params,
            "solvers": {},
            "build_time": time.perf_counter() - t0,
            "nx": x.numel(),
            "ng": g.numel(),
            "labels": labels,
        }
        self._built[key] = built
        return built

    def _solver(self, built: dict[str, Any], ipopt: dict[str, Any]) -> ca.Function:
        opts_key = tuple(sorted(ipopt.items()))
        if opts_key not in built["solvers"]:
            t0 = time.perf_counter()
            opts = {"ipopt." + k: v for k, v in ipopt.items()}
            opts.update({"print_time": False, "calc_lam_p": False, "expand": True})
            built["solvers"][opts_key] = ca.nlpsol("step", "ipopt", built["nlp"], opts)
            built["build_time"] += time.perf_counter() - t0
        return built["solvers"][opts_key]

    # -- numeric set-up ------------------------------------------------------------------------
    def boundary(self, spec: StepSpec) -> tuple[Posture, Posture]:
        """Cached boundary postures Q0 and Q3 of ``spec``."""
        f0, f3 = primitive_flags(spec)
        return self.postures.posture(f0), self.postures.posture(f3)

    def _other_corner_points(self, q_joints: np.ndarray, root: Side) -> np.ndarray:
        import pinocchio as pin

        from .primitive import rooted_base_state

        b = self.biped
        qf, _, _ = rooted_base_state(b, root, q_joints, np.zeros(b.n_joints), np.zeros(b.n_joints))
        pin.framesForwardKinematics(b.model, b.data, qf)
        oMs = b.data.oMf[b.sole_frame_ids[root.other]]
        return np.array([oMs.act(np.array([v[0], v[1], 0.0])) for v in b.foot.vertices(root.other)])

    def _halfspaces(self, points_xy: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray]:
        A, bb = convex_hull(points_xy).halfspaces()
        bb = bb - margin
        if A.shape[0] > MAX_HALFSPACES:
            raise SynthesisFailed("support polygon", "too many edges", {})
        pad = MAX_HALFSPACES - A.shape[0]
        A = np.vstack([A, np.zeros((pad, 2))])
        bb = np.concatenate([bb, np.ones(pad)])
        return A, bb

    def contacts(self, spec: StepSpec, Q0: Posture, Q3: Posture) -> list[PhaseContact]:
        """Per-phase contact description: where the other foot's contact vertices are.

        A toe edge (or a flat sole) is where the foot stood at the start; a heel edge is where
        the foot lands at the end.
        """
        root = spec.stance
        c0 = self._other_corner_points(Q0.q_joints, root)
        c3 = self._other_corner_points(Q3.q_joints, root)
        out = []
        for ip, lay in enumerate(LAYOUTS[spec.kind]):
            verts = CONTACT_VERTICES[lay.contact]
            landed = lay.contact is Contact.HEEL or (lay.contact is Contact.FLAT and ip > 0)
            src = c3 if landed else c0
            pts = src[list(verts)] if verts else np.zeros((0, 3))
            out.append(PhaseContact(lay.name, verts, pts))
        return out

    def durations(self, spec: StepSpec) -> np.ndarray:
        """Phase durations [s] in layout order."""
        return np.array([spec.phases[lay.name].duration for lay in LAYOUTS[spec.kind]])

    def parameters(self, spec: StepSpec, contacts: list[PhaseContact]) -> np.ndarray:
        """Numeric parameter vector of the NLP for ``spec``."""
        root = spec.stance
        stance_xy = self.biped.foot.vertices(root)
        polys = [np.vstack([stance_xy, c.other_points[:, :2]]) for c in contacts]
        As, bs = zip(*(self._halfspaces(P, spec.zmp_margin) for P in polys), strict=True)
        # swing corners must stay FOOT_GAP beyond the stance sole's inner edge
        y_inner = self.biped.foot.inner + FOOT_GAP
        w = spec.weights
        parts = [
            self.durations(spec),
            *[c.other_points.ravel() for c in contacts],
            *[A.T.ravel() for A in As],
            *bs,
            [spec.clearance],
            [w.power, w.acceleration, w.force],
            [y_inner],
        ]
        return np.concatenate([np.ravel(p) for p in parts])

    def initial_guess(self, spec: StepSpec, built: dict, Q0: Posture, Q3: Posture) -> np.ndarray:
        """Smooth joint interpolation Q0 -> Q3, the weight on the root corners (moving to the
        other foot where the layout unloads the root).
        """
        x0 = np.zeros(built["nx"])
        idx = built["index"]
        T = self.durations(spec)
        times = np.concatenate([[0.0], np.cumsum(T)])
        total = times[-1]
        for ip, ph in enumerate(built["phases"]):
            d = ph.degree
            # Greville abscissae of the Bezier control points -> smoothstep blend
            tg = times[ip] + np.linspace(0, 1, d + 1) * T[ip]
            s = tg / total
            blend = s**3 * (10 - 15 * s + 6 * s**2)
            C = Q0.q_joints[None, :] + blend[:, None] * (Q3.q_joints - Q0.q_joints)[None, :]
            _put_joints(x0, idx, ph, C, T[ip])
            a, bnd = idx[f"Lroot_{ph.name}"]
            share = ph.layout.root_share(ph.s)
            if ph.contact is Contact.FLAT:  # the weight moves between the feet
                other = (1.0 - ph.layout.root_share(np.linspace(0, 1, d + 1))) / 16
                L = np.zeros((d + 1, 4 * ph.n_other)) + other[:, None]
                a2, b2 = idx[f"Lother_{ph.name}"]
                x0[a2:b2] = L.ravel(order="F")
            # the weight shared by the 4 corners' 4 pyramid edges
            x0[a:bnd] = (np.ones((16, 1)) * share[None, :] / 16).ravel(order="F")
        return x0

    def guess_from(self, spec: StepSpec, prim: Primitive) -> np.ndarray:
        """A primal starting point from ``prim``'s joint trajectory (same phases and degrees),
        e.g. the mirror image of a solved twin: its Bezier coefficients and their sampled q, q',
        q''; contact weights as in :meth:`initial_guess`. Raises ``ValueError`` if the phase
        structure differs.
        """
        Q0, Q3 = self.boundary(spec)
        built = self.build(spec)
        x0 = self.initial_guess(spec, built, Q0, Q3)
        idx = built["index"]
        T = self.durations(spec)
        if len(prim.joints.coefficients) != len(built["phases"]):
            raise ValueError(
                f"{prim.name}: {len(prim.joints.coefficients)} phases, spec has "
                f"{len(built['phases'])}"
            )
        for ip, ph in enumerate(built["phases"]):
            C = np.asarray(prim.joints.coefficients[ip], float)
            if C.shape != (ph.degree + 1, self.biped.n_joints):
                raise ValueError(f"{prim.name}: phase {ph.name} has coefficients {C.shape}")
            _put_joints(x0, idx, ph, C, T[ip])
        return x0

    # -- solve ------------------------------------------------------------------------------------
    def solve(
        self, spec: StepSpec, warm_start: np.ndarray | SolveResult | None = None
    ) -> tuple[Primitive, SolveResult]:
        """Solve ``spec``; returns the primitive (unverified) and the raw result.

        ``warm_start``: a decision vector, or a previous :class:`SolveResult` of the same
        structure, whose primal and dual values then start Ipopt (``warm_start_init_point``
        with a small initial barrier parameter, so the solve starts near the old optimum).
        """
        Q0, Q3 = self.boundary(spec)
        built = self.build(spec)
        ipopt = dict(DEFAULT_IPOPT)
        duals = {}
        if isinstance(warm_start, SolveResult):
            ipopt.update(WARM_IPOPT)
            duals = {"lam_x0": warm_start.extras["lam_x"], "lam_g0": warm_start.extras["lam_g"]}
            warm_start = warm_start.x
        ipopt.update(spec.ipopt)
        solver = self._solver(built, ipopt)
        contacts = self.contacts(spec, Q0, Q3)
        p = self.parameters(spec, contacts)
        lbx, ubx = built["lbx"].copy(), built["ubx"].copy()
        idx = built["index"]
        n = self.biped.n_joints
        # boundary postures: first/last three coefficients (position, velocity, acceleration)
        first, last = built["phases"][0], built["phases"][-1]
        a, _ = idx[f"Cq_{first.name}"]
        for j in range(n):
            col = a + j * (first.degree + 1)
            lbx[col : col + 3] = ubx[col : col + 3] = Q0.q_joints[j]
        a, _ = idx[f"Cq_{last.name}"]
        for j in range(n):
            col = a + j * (last.degree + 1) + last.degree - 2
            lbx[col : col + 3] = ubx[col : col + 3] = Q3.q_joints[j]
        x0 = warm_start if warm_start is not None else self.initial_guess(spec, built, Q0, Q3)
        x0 = np.clip(x0, lbx, ubx)
        t0 = time.perf_counter()
        sol = solver(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=built["lbg"], ubg=built["ubg"], **duals)
        solve_time = time.perf_counter() - t0
        stats = solver.stats()
        x = np.array(sol["x"]).ravel()
        status = str(stats.get("return_status", "unknown"))
        result = SolveResult(
            found=bool(stats.get("success", False)),
            status=status,
            iterations=int(stats.get("iter_count", -1)),
            build_time=float(built["build_time"]),
            solve_time=solve_time,
            objective=float(sol["f"]),
            x=x,
            extras={
                **{k: v for k, v in stats.items() if isinstance(v, (int, float, str, bool))},
                "lam_x": np.array(sol["lam_x"]).ravel(),
                "lam_g": np.array(sol["lam_g"]).ravel(),
            },
        )
        prim = self._primitive(spec, built, x, contacts, Q0, Q3, result)
        return prim, result

    def _primitive(self, spec, built, x, contacts, Q0, Q3, result: SolveResult) -> Primitive:
        idx = built["index"]
        n = self.biped.n_joints
        weight = self.biped.mass * self.biped.gravity
        T = self.durations(spec)
        coeffs, forces = [], []
        for ph in built["phases"]:
            a, bnd = idx[f"Cq_{ph.name}"]
            coeffs.append(x[a:bnd].reshape((ph.degree + 1, n), order="F"))
            if ph.n_other:
                a, bnd = idx[f"Lother_{ph.name}"]
                L = x[a:bnd].reshape((ph.degree + 1, 4 * ph.n_other), order="F")
                G = np.kron(np.eye(ph.n_other), pyramid(self.biped.friction))
                forces.append(weight * L @ G.T)
            else:
                forces.append(None)
        f0, f3 = primitive_flags(spec)
        return Primitive(
            name=spec.name,
            kind=spec.kind.value,
            root=spec.stance,
            joints=PiecewiseBezier(np.concatenate([[0.0], np.cumsum(T)]), tuple(coeffs)),
            other_forces=forces,
            contacts=contacts,
            start_flag=str(f0),
            end_flag=str(f3),
            spec_text=spec.text,
            spec_hash=spec.spec_hash,
            stats={
                "status": result.status,
                "found": result.found,
                "iterations": result.iterations,
                "build_time": result.build_time,
                "solve_time": result.solve_time,
                "objective": result.objective,
                "n_variables": built["nx"],
                "n_constraints": built["ng"],
            },
        )
