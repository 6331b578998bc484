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

from ..errors import SynthesisFailed
from ..model.dynamics import SymbolicBiped
from ..model.robot import HEEL_VERTICES, TOE_VERTICES, Biped, Side
from ..model.support import convex_hull
from ..model.trajectory import PiecewiseBezier, bernstein_matrix, derivative_coefficients
from ..motion.flags import PostureFlag, Weight
from ..motion.primitive import PhaseContact, Primitive, pyramid_edges
from .compiled import N_HALFSPACES, CompiledRobot
from .postures import Posture, PostureSolver
from .spec import PrimitiveKind, StepSpec

TORQUE_FRACTION = 0.98
VELOCITY_FRACTION = 0.98
LIMIT_MARGIN = 1e-3  # [rad] on joint-position Bezier coefficients
FOOT_GAP = 0.01  # [m] swing sole corners beyond the stance sole's inner edge
MAX_HALFSPACES = N_HALFSPACES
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


def sample_kinds(spec: StepSpec) -> list[tuple[Side, int]]:
    """The compiled per-sample functions ``(root, k)`` that ``spec``'s NLP needs."""
    return [(spec.stance, len(CONTACT_VERTICES[lay.contact])) for lay in LAYOUTS[spec.kind]]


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


class _SampleRows:
    """The nonlinear constraint rows of an NLP and how their bounds follow from a spec.

    ``global_rows[ip]`` is a (rows per sample x samples) table of global constraint numbers,
    -1 where a row of the per-sample function is no constraint at that sample. Rows are
    numbered sample by sample, so that ``vec(G)[selected]`` of the mapped per-sample function
    is already in order. Bounds that depend on the spec (support polygon, clearance, contact
    targets, collision) are listed per kind in ``dynamic`` and filled in at solve time. Where
    several constraints of the old formulation held one expression at one sample (swing corner
    above the floor and above the clearance), they are one row with the tighter bound.
    """

    def __init__(self, first_row: int) -> None:
        self.n_rows = first_row
        self.global_rows: list[np.ndarray] = []
        self.first: list[int] = []
        self.labels: list[str] = []
        self.lb: list[float] = []
        self.ub: list[float] = []
        self.dynamic: dict[str, list[tuple[int, Any]]] = {
            k: [] for k in ("zmp", "clearance", "coll_lo", "coll_hi", "hold")
        }

    @staticmethod
    def _hold_rows(contact: Contact) -> dict[int, int]:
        """Corner row (3 vertex + coordinate) -> offset into that phase's contact points."""
        out = {}
        for iv, coords in CONTACT_ROWS[contact]:
            vtx = CONTACT_VERTICES[contact][iv]
            for c in coords:
                out[3 * vtx + c] = 3 * iv + c
        return out

    def add_phase(self, ip, ph, phases, lay, side_sign: float, tmax: np.ndarray) -> None:
        """Number the rows of phase ``ip``."""
        N, P = len(ph.s), len(phases)
        gs = lay.g
        table = np.full((lay.ng, N), -1)
        self.first.append(self.n_rows)
        air = ph.contact is Contact.AIR
        mid = int(np.argmin(np.abs(ph.s - 0.5))) if air else -1
        touchdown = air and ip + 1 < P and phases[ip + 1].contact is not Contact.AIR
        hold_next = self._hold_rows(phases[ip + 1].contact) if ip + 1 < P else {}
        hold_here = self._hold_rows(ph.contact)
        flat_next = self._hold_rows(Contact.FLAT)
        free = [
            j
            for j in range(N)
            if j not in ph.contact_idx
            and not (ph.s[j] == 0.0 or (ip == P - 1 and ph.s[j] == 1.0))
            and not (ph.flat_touchdown_after and j == N - 1)
        ]
        for j in range(N):
            for r in range(lay.ng):
                lo, hi, label, dyn = -np.inf, np.inf, None, []
                if gs["res"].start <= r < gs["res"].stop:
                    lo, hi, label = 0.0, 0.0, "residual"
                elif gs["tau"].start <= r < gs["tau"].stop:
                    lo, hi, label = 0.0, 0.0, "torque"
                elif gs["pow_pos"].start <= r < gs["pow_pos"].stop:
                    lo, label = 0.0, "power_pos"
                elif gs["pow_neg"].start <= r < gs["pow_neg"].stop:
                    lo, label = 0.0, "power_neg"
                elif gs["zmp"].start <= r < gs["zmp"].stop:
                    label, dyn = "zmp", [("zmp", (ip, r - gs["zmp"].start))]
                else:
                    cr = r - gs["corners"].start  # 3 * vertex + coordinate
                    coord = cr % 3
                    if air:
                        if coord == 2 and ph.s[j] < 1.0:
                            lo, label = 0.0, "swing_z"
                            if j == mid:
                                label, dyn = "clearance", [("clearance", None)]
                        if coord == 1:
                            label = "collision"
                            dyn = [("coll_lo" if side_sign > 0 else "coll_hi", None)]
                        if touchdown and j == N - 1 and cr in hold_next:
                            label = f"touchdown{hold_next[cr] // 3}"
                            dyn = [("hold", (ip + 1, hold_next[cr]))]
                    else:
                        if j in ph.contact_idx and cr in hold_here:
                            label = f"{ph.contact.value}{hold_here[cr] // 3}"
                            dyn = [("hold", (ip, hold_here[cr]))]
                        elif ph.flat_touchdown_after and j == N - 1 and cr in flat_next:
                            label = f"flat_touchdown{flat_next[cr] // 3}"
                            dyn = [("hold", (ip + 1, flat_next[cr]))]
                        elif ph.contact is not Contact.FLAT and coord == 2 and j in free:
                            lo, label = 0.0, "rolling_z"
                if label is None:
                    continue
                row = self.n_rows
                self.n_rows += 1
                table[r, j] = row
                self.labels.append(label)
                self.lb.append(lo)
                self.ub.append(hi)
                for kind, arg in dyn:
                    self.dynamic[kind].append((row, arg))
        self.global_rows.append(table)

    def bounds(
        self,
        first: int,
        zmp_b: list[np.ndarray],
        clearance: float,
        y_inner: float,
        points: list[np.ndarray],
    ) -> tuple[np.ndarray, np.ndarray]:
        """Numeric bounds of the nonlinear rows (global rows ``first ..``)."""
        lb = np.array(self.lb)
        ub = np.array(self.ub)
        for row, (ip, i) in self.dynamic["zmp"]:
            ub[row - first] = zmp_b[ip][i]
        for row, _ in self.dynamic["clearance"]:
            lb[row - first] = max(0.0, clearance)
        for row, _ in self.dynamic["coll_lo"]:
            lb[row - first] = y_inner
        for row, _ in self.dynamic["coll_hi"]:
            ub[row - first] = -y_inner
        for row, (ip, off) in self.dynamic["hold"]:
            lb[row - first] = ub[row - first] = points[ip][off]
        return lb, ub


def _sparse_mx(nrow: int, ncol: int, rows: list, cols: list, nonzeros: list) -> ca.MX:
    """An MX matrix with nonzeros ``nonzeros`` (MX vectors) at ``(rows, cols)`` (unique)."""
    r = np.concatenate(rows)
    c = np.concatenate(cols)
    nz = ca.vertcat(*nonzeros)
    order = np.lexsort((r, c))
    r, c = r[order], c[order]
    dup = (np.diff(r) == 0) & (np.diff(c) == 0)
    if np.any(dup):
        raise AssertionError("duplicate nonzero in an assembled derivative")
    sp = ca.Sparsity.triplet(nrow, ncol, r.tolist(), c.tolist())
    return ca.MX(sp, nz[order.tolist()])


class StepSynthesizer:
    """Builds the step NLP of a robot once per (stance, discretisation) and solves specs with it."""

    def __init__(self, biped: Biped, postures: PostureSolver | None = None) -> None:
        self.biped = biped
        self.sym = SymbolicBiped(biped)
        self.postures = postures or PostureSolver(biped, self.sym)
        self.compiled = CompiledRobot(biped, self.sym)
        self._built: dict[tuple, dict[str, Any]] = {}

    # -- NLP structure ---------------------------------------------------------------------------
    def _structure_key(self, spec: StepSpec) -> tuple:
        layout = LAYOUTS[spec.kind]
        return (layout, spec.stance) + tuple(
            (spec.phases[p.name].degree, spec.phases[p.name].samples) for p in layout
        )

    def build(self, spec: StepSpec) -> dict[str, Any]:
        """The NLP for ``spec``'s structure (cached).

        Variables per phase, in this order: ``Cq`` (Bezier coefficients, (d+1) x n), the lifted
        samples ``Q``, ``V``, ``A`` (n x N), the root edge weights ``Lroot`` (16 x N), the other
        foot's edge-weight coefficients ``Lother`` ((d+1) x 4k) and their sampled forces ``Fo``
        (3k x N, lifted like ``Q``), the power slacks ``S`` (n x N). Every nonlinear term is a
        compiled per-sample function of one sample's column of ``Q, V, A, Lroot, Fo, S``
        (:mod:`.compiled`); the rest is linear in the variables (with the durations as
        parameters). The constraint Jacobian and the Lagrangian Hessian are assembled from the
        per-sample compiled derivatives (samples share no variable, so the nonlinear Hessian is
        block diagonal) and handed to Ipopt as ``jac_g`` / ``hess_lag``: no expansion of the
        whole NLP into SX, no AD through it at build time.
        """
        key = self._structure_key(spec)
        if key in self._built:
            return self._built[key]
        t0 = time.perf_counter()
        b = self.biped
        n = b.n_joints
        root = spec.stance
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
        t_compile = self.compiled.ensure(sample_kinds(spec))
        funs = [self.compiled.functions(root, ph.n_other) for ph in phases]

        # -- decision vector ---------------------------------------------------------------
        index: dict[str, tuple[int, int]] = {}
        lbx: list[np.ndarray] = []
        ubx: list[np.ndarray] = []
        nx = 0

        def var(name, shape, lo=-np.inf, hi=np.inf):
            nonlocal nx
            size = shape[0] * shape[1]
            index[name] = (nx, nx + size)
            nx += size
            for dst, val in ((lbx, lo), (ubx, hi)):
                dst.append(np.broadcast_to(np.asarray(val, float), shape).T.ravel().copy())
            return np.arange(index[name][0], index[name][1]).reshape(shape, order="F")

        lo_q = b.limits.lower + LIMIT_MARGIN
        hi_q = b.limits.upper - LIMIT_MARGIN
        tmax = TORQUE_FRACTION * b.limits.effort
        cols: list[dict[str, np.ndarray]] = []
        for ph in phases:
            d, N, k = ph.degree, len(ph.s), ph.n_other
            c = {"Cq": var(f"Cq_{ph.name}", (d + 1, n), lo_q, hi_q)}
            for nm in ("Q", "V", "A"):
                c[nm] = var(f"{nm}_{ph.name}", (n, N))
            hi_r = np.full((16, N), np.inf)
            if ph.layout.root_zero_end:
                hi_r[:, N - 1] = 0.0  # the whole weight on the other foot at the end
            c["Lroot"] = var(f"Lroot_{ph.name}", (16, N), 0.0, hi_r)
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
                c["Lother"] = var(f"Lother_{ph.name}", (d + 1, 4 * k), lo_f, hi_f)
                c["Fo"] = var(f"Fo_{ph.name}", (3 * k, N))
            c["S"] = var(f"S_{ph.name}", (n, N), 0.0, np.inf)
            c["Tau"] = var(
                f"Tau_{ph.name}", (n, N), np.tile(-tmax, (N, 1)).T, np.tile(tmax, (N, 1)).T
            )
            cols.append(c)

        # -- parameters: durations, then each phase's per-sample parameter matrix ----------
        p_index = {"T": (0, P)}
        npar = P
        for ph, fn in zip(phases, funs, strict=True):
            size = fn.layout.np * len(ph.s)
            p_index[f"samples_{ph.name}"] = (npar, npar + size)
            npar += size

        # -- linear constraints (SX: small, their Jacobian depends on the durations only) ----
        xs = ca.SX.sym("x", nx)
        ps = ca.SX.sym("p", npar)
        G_lin: list[ca.SX] = []
        lin_lbg: list[np.ndarray] = []
        lin_ubg: list[np.ndarray] = []
        labels: list[str] = []

        def lin(expr, lo, hi, label):
            expr = ca.vec(expr)
            G_lin.append(expr)
            m = expr.numel()
            labels.extend([label] * m)
            lin_lbg.append(np.broadcast_to(np.asarray(lo, float), (m,)).copy())
            lin_ubg.append(np.broadcast_to(np.asarray(hi, float), (m,)).copy())

        def X(ids):  # noqa: N802 - the SX matrix of the variables with these indices
            return ca.reshape(xs[ids.ravel(order="F").tolist()], *ids.shape)

        vmax = VELOCITY_FRACTION * b.limits.velocity
        weight = b.mass * b.gravity
        PYRAMID = pyramid(b.friction)  # noqa: N806
        for ip, (ph, c) in enumerate(zip(phases, cols, strict=True)):
            T = ps[ip]
            d, k = ph.degree, ph.n_other
            Cq = X(c["Cq"])
            lin(X(c["Q"]) - ca.mtimes(ca.DM(ph.B[0]), Cq).T, 0, 0, "lift_q")
            lin(X(c["V"]) * T - ca.mtimes(ca.DM(ph.B[1]), Cq).T, 0, 0, "lift_v")
            lin(X(c["A"]) * T**2 - ca.mtimes(ca.DM(ph.B[2]), Cq).T, 0, 0, "lift_a")
            # joint velocity via the derivative's Bezier coefficients (holds at every instant)
            dC = ca.mtimes(ca.DM(derivative_coefficients(d, 1)), Cq)
            lin(dC - T * ca.DM(np.tile(vmax, (d, 1))), -np.inf, 0, "vel_hi")
            lin(dC + T * ca.DM(np.tile(vmax, (d, 1))), 0, np.inf, "vel_lo")
            if k:  # sampled other-foot forces: Fo = (B0 Lother G^T)^T * weight
                Cf = ca.mtimes(X(c["Lother"]), ca.DM(np.kron(np.eye(k), PYRAMID).T)) * weight
                lin(X(c["Fo"]) - ca.mtimes(ca.DM(ph.B[0]), Cf).T, 0, 0, "lift_fo")
        # continuity of position, velocity, acceleration between phases
        for ip in range(P - 1):
            Ca, Cb = X(cols[ip]["Cq"]), X(cols[ip + 1]["Cq"])
            da, db = phases[ip].degree, phases[ip + 1].degree
            Ta, Tb = ps[ip], ps[ip + 1]
            lin(Ca[da, :] - Cb[0, :], 0, 0, "cont0")
            lin(
                da * (Ca[da, :] - Ca[da - 1, :]) * Tb - db * (Cb[1, :] - Cb[0, :]) * Ta,
                0,
                0,
                "cont1",
            )
            lin(
                da * (da - 1) * (Ca[da, :] - 2 * Ca[da - 1, :] + Ca[da - 2, :]) * Tb**2
                - db * (db - 1) * (Cb[2, :] - 2 * Cb[1, :] + Cb[0, :]) * Ta**2,
                0,
                0,
                "cont2",
            )
        g_lin = ca.vertcat(*G_lin)
        n_lin = g_lin.numel()
        J_lin = ca.jacobian(g_lin, xs)
        lin_fun = ca.Function("linear_constraints", [xs, ps], [g_lin], ["x", "p"], ["g"])
        lin_jac_fun = ca.Function("linear_jacobian", [xs, ps], [J_lin], ["x", "p"], ["jac"])

        # -- per-sample rows: which local rows are constraints, with which bounds ----------
        tmax = TORQUE_FRACTION * b.limits.effort
        rows = _SampleRows(n_lin)
        for ip, ph in enumerate(phases):
            rows.add_phase(ip, ph, phases, funs[ip].layout, root.other.lateral_sign, tmax)
        ng = rows.n_rows
        labels.extend(rows.labels)

        # -- assembly in MX ----------------------------------------------------------------
        x = ca.MX.sym("x", nx)
        p = ca.MX.sym("p", npar)
        lam_f = ca.MX.sym("lam_f")
        lam_g = ca.MX.sym("lam_g", ng)
        lam_ext = ca.vertcat(lam_g, ca.MX.zeros(1))
        g_parts = [lin_fun(x, p)]
        f_parts = []
        grad_parts = []
        jac_nz = [ca.MX(lin_jac_fun(x, p)).nz[:]]
        lin_sp = J_lin.sparsity()
        jac_rows = [np.array(lin_sp.row(), int)]
        jac_cols = [np.array(lin_sp.get_col(), int)]
        hess_nz, hess_rows, hess_cols = [], [], []
        grad_src = np.full(nx, -1)
        n_grad = 0
        for ip, (ph, c, fn) in enumerate(zip(phases, cols, funs, strict=True)):
            lay, N = fn.layout, len(ph.s)
            gather = np.vstack(
                [c[nm] for nm in ("Q", "V", "A", "Lroot") if nm in c]
                + ([c["Fo"]] if "Fo" in c else [])
                + [c["S"], c["Tau"]]
            )
            assert gather.shape == (lay.nz, N)
            Zm = ca.reshape(x[gather.ravel(order="F").tolist()], lay.nz, N)
            a0, a1 = p_index[f"samples_{ph.name}"]
            Pm = ca.reshape(p[a0:a1], lay.np, N)
            Gm, Lm = fn.eval.map(N)(Zm, Pm)
            row_of = rows.global_rows[ip]  # (ng_s, N): global row or -1
            sel = np.flatnonzero(row_of.ravel(order="F") >= 0)
            order = np.argsort(row_of.ravel(order="F")[sel])
            assert np.array_equal(
                row_of.ravel(order="F")[sel][order],
                np.arange(rows.first[ip], rows.first[ip] + len(sel)),
            )
            g_parts.append(ca.vec(Gm)[sel[order].tolist()])
            f_parts.append(ca.sum2(Lm))
            Jm, GLm = fn.jac.map(N)(Zm, Pm)
            # gradient: scatter the local gradients (samples share no variable)
            grad_parts.append(ca.vec(GLm))
            grad_src[gather.ravel(order="F")] = n_grad + np.arange(lay.nz * N)
            n_grad += lay.nz * N
            # Jacobian nonzeros of the selected rows
            sp = fn.jac.sparsity_out(0)
            r_loc, c_loc = np.array(sp.row(), int), np.array(sp.get_col(), int)
            nnz = len(r_loc)
            jr = row_of[r_loc, :]  # (nnz, N)
            jc = gather[c_loc, :]
            keep = (jr >= 0).ravel(order="F")
            jac_nz.append(ca.MX(Jm).nz[:][np.flatnonzero(keep).tolist()])
            jac_rows.append(jr.ravel(order="F")[keep])
            jac_cols.append(jc.ravel(order="F")[keep])
            # Hessian of the Lagrangian: per-sample upper triangles -> global upper triangle
            mu = ca.reshape(
                lam_ext[np.where(row_of >= 0, row_of, ng).ravel(order="F").tolist()], lay.ng, N
            )
            Hm = fn.hess.map(N)(Zm, Pm, ca.repmat(lam_f, 1, N), mu)
            sp = fn.hess.sparsity_out(0)
            hr = gather[np.array(sp.row(), int), :].ravel(order="F")
            hc = gather[np.array(sp.get_col(), int), :].ravel(order="F")
            hess_nz.append(ca.MX(Hm).nz[:])
            hess_rows.append(np.minimum(hr, hc))
            hess_cols.append(np.maximum(hr, hc))
            del nnz
        g = ca.vertcat(*g_parts)
        f = sum(f_parts[1:], f_parts[0])
        grad_all = ca.vertcat(*grad_parts, ca.MX.zeros(1))
        grad = grad_all[np.where(grad_src >= 0, grad_src, n_grad).tolist()]
        jac = _sparse_mx(ng, nx, jac_rows, jac_cols, jac_nz)
        hess = _sparse_mx(nx, nx, hess_rows, hess_cols, hess_nz)
        ipopt_funs = {
            "grad_f": ca.Function("nlp_grad_f", [x, p], [f, grad], ["x", "p"], ["f", "grad"]),
            "jac_g": ca.Function("nlp_jac_g", [x, p], [g, jac], ["x", "p"], ["g", "jac"]),
            "hess_lag": ca.Function(
                "nlp_hess_l", [x, p, lam_f, lam_g], [hess], ["x", "p", "lam_f", "lam_g"], ["hess"]
            ),
        }
        built = {
            "nlp": {"x": x, "f": f, "g": g, "p": p},
            "ipopt_functions": ipopt_funs,
            "index": index,
            "p_index": p_index,
            "lbx": np.concatenate(lbx),
            "ubx": np.concatenate(ubx),
            "lin_lbg": np.concatenate(lin_lbg),
            "lin_ubg": np.concatenate(lin_ubg),
            "rows": rows,
            "phases": phases,
            "sample_layouts": [fn.layout for fn in funs],
            "root": root,
            "solvers": {},
            "build_time": time.perf_counter() - t0,
            "compile_time": t_compile,
            "nx": nx,
            "ng": ng,
            "labels": labels,
        }
        self._built[key] = built
        return built

    def _solver(self, built: dict[str, Any], ipopt: dict[str, Any]) -> ca.Function:
        opts_key = tuple(sorted(ipopt.items()))
        if opts_key not in built["solvers"]:
            t0 = time.perf_counter()
            opts = {"ipopt." + k: v for k, v in ipopt.items()}
            opts.update(
                {
                    "print_time": False,
                    "calc_lam_p": False,
                    "calc_lam_x": False,
                    "no_nlp_grad": True,
                    "expand": False,
                }
            )
            opts.update(built["ipopt_functions"])
            built["solvers"][opts_key] = ca.nlpsol("primitive", "ipopt", built["nlp"], opts)
            built["build_time"] += time.perf_counter() - t0
        return built["solvers"][opts_key]

    def prepare(self, spec: StepSpec, warm: bool = False) -> dict[str, Any]:
        """Build ``spec``'s NLP and instantiate Ipopt with its options (cold or warm-start
        ones), so that a following :meth:`solve` only solves; returns the built NLP.
        """
        built = self.build(spec)
        self._solver(built, self._ipopt_options(spec, warm))
        return built

    @staticmethod
    def _ipopt_options(spec: StepSpec, warm: bool) -> dict[str, Any]:
        ipopt = dict(DEFAULT_IPOPT)
        if warm:
            ipopt.update(WARM_IPOPT)
        ipopt.update(spec.ipopt)
        return ipopt

    # -- numeric set-up ------------------------------------------------------------------------
    def boundary(self, spec: StepSpec) -> tuple[Posture, Posture]:
        """Cached boundary postures Q0 and Q3 of ``spec``."""
        f0, f3 = primitive_flags(spec)
        return self.postures.posture(f0), self.postures.posture(f3)

    def _other_corner_points(self, q_joints: np.ndarray, root: Side) -> np.ndarray:
        import pinocchio as pin

        from ..motion.primitive import rooted_base_state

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

    def parameters(
        self, spec: StepSpec, built: dict[str, Any], contacts: list[PhaseContact]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Numeric parameter vector and constraint bounds ``(p, lbg, ubg)`` of ``spec``'s NLP."""
        b = self.biped
        root = spec.stance
        stance_xy = b.foot.vertices(root)
        polys = [np.vstack([stance_xy, c.other_points[:, :2]]) for c in contacts]
        As, bs = zip(*(self._halfspaces(P, spec.zmp_margin) for P in polys), strict=True)
        points = [c.other_points.ravel() for c in contacts]
        # swing corners must stay FOOT_GAP beyond the stance sole's inner edge
        y_inner = b.foot.inner + FOOT_GAP
        w = spec.weights
        T = self.durations(spec)
        weight = b.mass * b.gravity
        parts = [T]
        for ip, (ph, lay) in enumerate(zip(built["phases"], built["sample_layouts"], strict=True)):
            N = len(ph.s)
            Pm = np.zeros((lay.np, N))
            sl = lay.p
            Pm[sl["po"], :] = points[ip][:, None]
            Pm[sl["A"], :] = As[ip].ravel(order="F")[:, None]
            if ph.contact is not Contact.AIR:
                # the contact is also held by a stiff quadratic penalty on every sample (hard
                # equalities there would be linearly dependent, see _PhaseStructure); without
                # it a rolling toe drifted ~1 mm and its CoP left the edge
                for cr, off in _SampleRows._hold_rows(ph.contact).items():
                    Pm[sl["target"].start + cr, :] = points[ip][off]
                    Pm[sl["pen"].start + cr, :] = CONTACT_PENALTY / N
            Pm[sl["c_pow"], :] = w.power * ph.quad * T[ip]
            Pm[sl["c_acc"], :] = w.acceleration * ph.quad * T[ip]
            Pm[sl["c_force"], :] = w.force * 1e3 / weight**2
            parts.append(Pm.ravel(order="F"))
        p = np.concatenate(parts)
        rows = built["rows"]
        n_lin = len(built["lin_lbg"])
        lb, ub = rows.bounds(n_lin, list(bs), spec.clearance, y_inner, points)
        lbg = np.concatenate([built["lin_lbg"], lb])
        ubg = np.concatenate([built["lin_ubg"], ub])
        return p, lbg, ubg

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
                G = np.kron(np.eye(ph.n_other), pyramid(self.biped.friction))
                Fo = ph.B[0] @ (L @ G.T) * self.biped.mass * self.biped.gravity
                a2, b2 = idx[f"Fo_{ph.name}"]
                x0[a2:b2] = Fo.T.ravel(order="F")
            # the weight shared by the 4 corners' 4 pyramid edges
            x0[a:bnd] = (np.ones((16, 1)) * share[None, :] / 16).ravel(order="F")
        return x0

    def _complete_guess(self, built: dict, x0: np.ndarray, p: np.ndarray) -> np.ndarray:
        """``x0`` with each sample's lifted torques set to the inverse dynamics of its joint
        motion and forces, and its power slacks to ``|tau q'|`` (both are otherwise far from
        their constraints at the start, and every start would first spend iterations there).
        """
        x0 = x0.copy()
        idx, p_index = built["index"], built["p_index"]
        for ph, lay in zip(built["phases"], built["sample_layouts"], strict=True):
            N = len(ph.s)
            fn = self.compiled.functions(built["root"], ph.n_other)
            names = ["Q", "V", "A", "Lroot"] + (["Fo"] if ph.n_other else []) + ["S", "Tau"]
            Z = np.vstack(
                [x0[slice(*idx[f"{nm}_{ph.name}"])].reshape(-1, N, order="F") for nm in names]
            )
            a, e = p_index[f"samples_{ph.name}"]
            G, _ = fn.eval.map(N)(Z, p[a:e].reshape(lay.np, N, order="F"))
            G = np.asarray(G)
            tau = Z[lay.z["tau"], :] + G[lay.g["tau"], :]
            v = Z[lay.z["v"], :]
            x0[slice(*idx[f"Tau_{ph.name}"])] = tau.ravel(order="F")
            x0[slice(*idx[f"S_{ph.name}"])] = np.abs(tau * v).ravel(order="F") + 1e-6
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
        duals = {}
        ipopt = self._ipopt_options(spec, isinstance(warm_start, SolveResult))
        if isinstance(warm_start, SolveResult):
            duals = {"lam_x0": warm_start.extras["lam_x"], "lam_g0": warm_start.extras["lam_g"]}
            warm_start = warm_start.x
        solver = self._solver(built, ipopt)
        contacts = self.contacts(spec, Q0, Q3)
        p, lbg, ubg = self.parameters(spec, built, contacts)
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
        if warm_start is None:
            warm_start = self.initial_guess(spec, built, Q0, Q3)
        x0 = np.clip(warm_start, lbx, ubx)
        if not duals:  # a primal guess: make its lifted torques and power slacks consistent
            x0 = np.clip(self._complete_guess(built, x0, p), lbx, ubx)
        t0 = time.perf_counter()
        sol = solver(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, **duals)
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
