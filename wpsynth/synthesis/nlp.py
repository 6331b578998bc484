"""The walking-primitive NLP (report §4.2, eqs. 4.4-4.6): build once per structure, typed.

Formulation (a step; report §4.2.2 with the postures of §5.2.2):

* **Decision variables.** Per phase, the Bernstein coefficients of every joint polynomial
  (report eq. 4.6, same polynomial space, better conditioned basis); the sampled joint positions,
  velocities and accelerations *lifted* as variables tied to the coefficients by linear
  equalities; the pyramid-edge weights of the forces at the four (slightly inset) sole corners
  of the stance foot at every sample; in phases with a second contact (toe edge in pre-swing, heel
  edge in post-swing, a flat sole in a weight shift) Bernstein coefficients of the edge weights
  at that contact's corners, with their sampled forces lifted too; the joint torques and the
  power slacks at every sample. Lifting keeps every nonlinear term local to one sample.
* **Stance.** The kinematic tree is rooted at the stance sole (exactly fixed, flat, at the world
  origin): the floating base follows from the joints, so the stance-foot constraint holds at
  every instant, not only at samples.
* **Objective** (:data:`OBJECTIVE_TERMS`, each named and weighted, reported per term):
  ``w_p * integral sum_i |tau_i qd_i|`` (the absolute mechanical power, report eq. 4.5),
  exact through slack variables ``s_i >= +-tau_i qd_i`` (a smooth approximation
  ``sqrt(x^2 + eps^2)`` made Ipopt crawl: its curvature 1/eps at zero power is huge), plus the
  smallest regularisation that keeps Ipopt well posed: ``w_a * integral |qdd|^2`` and
  ``w_f * sum |f|^2`` on the contact forces (otherwise not unique on a flat foot), and a stiff
  penalty on the drift of a held contact between the instants where it is held exactly.
  Integrals use the trapezoidal rule on the samples.
* **Constraints** at the samples (:class:`~.rows.SampleRows`, one family per method): dynamics
  consistency (base residual of the inverse dynamics with the contact forces = 0, the lifted
  torques = the inverse dynamics' ones); forces unilateral inside a friction pyramid of
  ``mu/sqrt(2)`` (so inside the cone); ZMP inside the phase's support polygon shrunk by the
  margin; torques within 98 % of the limits (bounds of the lifted torques). Joint positions and
  velocities are bounded through their Bezier coefficients (convex-hull property), so those
  bounds hold at every instant. Pre-swing: the two toe corners stay where they were at Q0 (the
  foot rotates about the toe edge); swing: every sole corner ``swing_height`` (1 mm) above the
  floor, all corners above the clearance at mid-swing, the heel corners over their landing
  points for the last two samples, at rest at the touch-down (:meth:`~.rows.SampleRows._swing`), the
  swing corners stay ``FOOT_GAP`` beyond the stance sole's inner edge (no collision);
  post-swing: heel corners at their Q3 positions. A held contact is exact at its hold instants
  and within ``HOLD_BAND`` (0.02 mm) at the other samples. The edge forces vanish at both ends
  of their phase (lift-off and touch-down without impact).
* **Boundary.** Position, velocity and acceleration continuity between phases (linear in the
  coefficients, :func:`_continuity`); at t0 and t3 the cached static postures with zero
  velocity and acceleration (bounds on the first and last three coefficients).

Every nonlinear term is a compiled per-sample function (:mod:`.compiled`); the constraint
Jacobian and the Lagrangian Hessian are assembled from the per-sample compiled derivatives
(samples share no variable, so the nonlinear Hessian is block diagonal) and handed to Ipopt as
``jac_g`` / ``hess_lag``. The structure depends only on (robot, stance side, degrees,
samples); durations, postures, contact points, support polygons, margins and weights are NLP
parameters or bounds, so one built NLP serves every step length.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import SynthesisFailed
from ..model.robot import Biped, Side
from ..model.support import convex_hull
from ..model.terrain import slope_gravity
from ..model.trajectory import derivative_coefficients
from ..motion.primitive import TORQUE_FRACTION, PhaseContact, PrimitiveKind, pyramid_edges
from .compiled import N_HALFSPACES, CompiledRobot, SampleLayout
from .crease import plane_bounds, plane_normals
from .layouts import (
    Contact,
    PhaseStructure,
    layout_of,
    noncoplanar,
    other_heights,
    other_pitches,
    sample_kinds,
)
from .rows import SampleRows
from .separation import separating_lines
from .spec import PrimitiveSpec, Weights
from .spec_fields import SLOPE_BASE_TILT, STAIR_BASE_TILT, STEP_OVER_BASE_TILT
from .stairs import cop_coefficients, cop_rows, cop_size, stair_bounds, upper_bounds

VELOCITY_FRACTION = 0.98
COEFFICIENT_LIMIT_MARGIN = 1e-3  # [rad] on joint-position Bezier coefficients
CONTACT_PENALTY = 1e6  # [1/m^2]: 1 mm of mean contact drift costs as much as 1 J
FORCE_SCALE = 1e3  # the force term weighs w_f * FORCE_SCALE * |f / (m g)|^2


@dataclass(frozen=True)
class ObjectiveTerm:
    """One named, weighted term of the objective.

    ``weight(weights, biped)`` gives its weight from the spec's :class:`~.spec.Weights`; the
    weighted value of every term at a solution is :func:`objective_terms`.
    """

    name: str
    description: str
    weight: Callable[[Weights, Biped], float]


OBJECTIVE_TERMS = (
    ObjectiveTerm("power", "integral of sum |tau_i qd_i| [J]", lambda w, b: w.power),
    ObjectiveTerm("acceleration", "integral of |qdd|^2 [rad^2/s^3]", lambda w, b: w.acceleration),
    ObjectiveTerm(
        "force",
        "sum over samples of |f / (m g)|^2, all corners",
        lambda w, b: w.force * FORCE_SCALE,
    ),
    ObjectiveTerm(
        "contact_drift",
        "sum over samples of the held contact's squared drift / samples [m^2]",
        lambda w, b: CONTACT_PENALTY,
    ),
)


def phase_durations(spec: PrimitiveSpec) -> np.ndarray:
    """Phase durations [s] in layout order."""
    return np.array([spec.phases[lay.name].duration for lay in layout_of(spec)])


def base_tilt(spec: PrimitiveSpec) -> float:
    """The bound [rad] of a terrain NLP's base tilt rows: :data:`~.spec_fields.STAIR_BASE_TILT`
    on stairs, :data:`~.spec_fields.STEP_OVER_BASE_TILT` over a box, on a slope
    :data:`~.spec_fields.SLOPE_BASE_TILT` beyond the slope's angle (the rows measure the tilt
    from the stance sole's normal, and a base upright against gravity leans by the slope).
    """
    if spec.slope or spec.crease is not None:  # the steeper of the two planes
        # the other plane: a ZMP shift names its pitch in both fields, a transition in one
        pitch = spec.to_pitch if spec.kind is PrimitiveKind.ZMP_SHIFT else (
            spec.from_pitch + spec.to_pitch
        )  # fmt: skip
        steep = max(abs(spec.slope), abs(spec.slope + pitch))
        return SLOPE_BASE_TILT + float(np.radians(steep))
    return STEP_OVER_BASE_TILT if spec.step_over is not None else STAIR_BASE_TILT


def structure_key(spec: PrimitiveSpec) -> tuple:
    """What the NLP structure depends on: layout, stance, and per phase degree and samples."""
    layout = layout_of(spec)
    key = (layout, spec.stance, spec.kind is PrimitiveKind.CYCLE, spec.is_turn_closing) + tuple(
        (spec.phases[p.name].degree, spec.phases[p.name].samples) for p in layout
    )
    if spec.on_terrain:  # stairs, a step over: the swing's forward rows, the feet's CoP rows
        key += ("stairs", noncoplanar(spec), base_tilt(spec))
    if spec.crease is not None:  # the other sole's pyramids and CoP rows about its plane
        key += ("crease", other_pitches(spec))
    return key


# ---------------------------------------------------------------------------------------------
# the built NLP
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PrimitiveNLP:
    """A built primitive NLP: variables, parameters, constraint rows, Ipopt's functions.

    Attributes
    ----------
    key: Its structure (:func:`structure_key`).
    stance: The stance foot (the kinematic tree is rooted at its sole).
    phases: Per phase its structure (samples, Bernstein matrices, held instants).
    sample_layouts: Per phase the compiled per-sample function's layout.
    index: Variable block name (``Cq_<phase>``, ``Q_``, ``V_``, ``A_``, ``Lstance_``,
        ``Lother_``, ``Fo_``, ``S_``, ``Tau_``) -> slice bounds in the decision vector.
    p_index: Parameter block name (``T``, ``samples_<phase>``) -> slice bounds.
    lbx, ubx: Static variable bounds (the boundary postures are set per solve).
    lin_lbg, lin_ubg: Bounds of the linear constraint rows (the first rows of ``g``).
    rows: The per-sample (nonlinear) rows and how their bounds follow from a spec.
    labels: Constraint family of every row of ``g``.
    problem: CasADi's ``{"x", "p", "f", "g"}`` (MX).
    ipopt_functions: ``grad_f``, ``jac_g``, ``hess_lag`` assembled from per-sample blocks.
    build_time: Wall time of the build [s] (compile excluded); compile_time: of the compile.
    """

    key: tuple
    stance: Side
    phases: tuple[PhaseStructure, ...]
    sample_layouts: tuple[SampleLayout, ...]
    index: dict[str, tuple[int, int]]
    p_index: dict[str, tuple[int, int]]
    lbx: np.ndarray
    ubx: np.ndarray
    lin_lbg: np.ndarray
    lin_ubg: np.ndarray
    rows: SampleRows
    labels: tuple[str, ...]
    problem: dict[str, ca.MX]
    ipopt_functions: dict[str, ca.Function]
    build_time: float
    compile_time: float

    @property
    def nx(self) -> int:
        """Number of decision variables."""
        return len(self.lbx)

    @property
    def ng(self) -> int:
        """Number of constraint rows."""
        return self.rows.n_rows

    def block(self, x: np.ndarray, name: str, phase: PhaseStructure) -> np.ndarray:
        """Variable block ``name`` of ``phase`` in ``x`` as its matrix: (rows x samples) for a
        sampled block, ((d+1) x columns) for coefficients (``Cq``, ``Lother``).
        """
        a, b = self.index[f"{name}_{phase.name}"]
        if name in _SAMPLED:
            return x[a:b].reshape(-1, len(phase.s), order="F")
        return x[a:b].reshape(phase.degree + 1, -1, order="F")

    def sample_vectors(self, x: np.ndarray, phase: PhaseStructure) -> np.ndarray:
        """The compiled function's local vectors ``z`` (nz x N) of ``phase``'s samples."""
        names = ["Q", "V", "A", "Lstance"] + (["Fo"] if phase.n_other else []) + ["S", "Tau"]
        return np.vstack([self.block(x, nm, phase) for nm in names])

    def sample_parameters(self, p: np.ndarray, ip: int) -> np.ndarray:
        """The per-sample parameter matrix (np x N) of phase ``ip``."""
        a, b = self.p_index[f"samples_{self.phases[ip].name}"]
        return p[a:b].reshape(self.sample_layouts[ip].np, -1, order="F")


_SAMPLED = {"Q", "V", "A", "Lstance", "Fo", "S", "Tau"}


# ---------------------------------------------------------------------------------------------
# decision variables and linear rows
# ---------------------------------------------------------------------------------------------
class _Variables:
    """The decision vector, block by block, with its bounds."""

    def __init__(self) -> None:
        self.index: dict[str, tuple[int, int]] = {}
        self.lbx: list[np.ndarray] = []
        self.ubx: list[np.ndarray] = []
        self.n = 0

    def add(self, name: str, shape: tuple[int, int], lo=-np.inf, hi=np.inf) -> np.ndarray:
        """A block of variables; returns their indices as a matrix of ``shape``."""
        size = shape[0] * shape[1]
        self.index[name] = (self.n, self.n + size)
        self.n += size
        for dst, val in ((self.lbx, lo), (self.ubx, hi)):
            dst.append(np.broadcast_to(np.asarray(val, float), shape).T.ravel().copy())
        return np.arange(self.index[name][0], self.index[name][1]).reshape(shape, order="F")


class _LinearRows:
    """Linear constraint rows in SX (their Jacobian depends on the durations only)."""

    def __init__(self, nx: int, npar: int) -> None:
        self.x = ca.SX.sym("x", nx)
        self.p = ca.SX.sym("p", npar)
        self.rows: list[ca.SX] = []
        self.lbg: list[np.ndarray] = []
        self.ubg: list[np.ndarray] = []
        self.labels: list[str] = []

    def X(self, ids: np.ndarray) -> ca.SX:  # noqa: N802 - a matrix of variables
        """The SX matrix of the variables with these indices."""
        return ca.reshape(self.x[ids.ravel(order="F").tolist()], *ids.shape)

    def add(self, expr, lo, hi, label: str) -> None:
        """Rows ``lo <= expr <= hi``."""
        expr = ca.vec(expr)
        m = expr.numel()
        self.rows.append(expr)
        self.labels.extend([label] * m)
        self.lbg.append(np.broadcast_to(np.asarray(lo, float), (m,)).copy())
        self.ubg.append(np.broadcast_to(np.asarray(hi, float), (m,)).copy())


def _phase_variables(v: _Variables, biped: Biped, ph: PhaseStructure) -> dict[str, np.ndarray]:
    """One phase's blocks (see :class:`PrimitiveNLP`), with the bounds that are static."""
    b, n = biped, biped.n_joints
    d, N, k = ph.degree, len(ph.s), ph.n_other
    lo_q = b.limits.lower + COEFFICIENT_LIMIT_MARGIN
    hi_q = b.limits.upper - COEFFICIENT_LIMIT_MARGIN
    c = {"Cq": v.add(f"Cq_{ph.name}", (d + 1, n), lo_q, hi_q)}
    for nm in ("Q", "V", "A"):
        c[nm] = v.add(f"{nm}_{ph.name}", (n, N))
    hi_s = np.full((16, N), np.inf)
    if ph.layout.stance_zero_end:
        hi_s[:, N - 1] = 0.0  # the whole weight on the other foot at the end
    if ph.layout.stance_zero_start:
        hi_s[:, 0] = 0.0  # the stance foot has just landed: the whole weight on the other foot
    c["Lstance"] = v.add(f"Lstance_{ph.name}", (16, N), 0.0, hi_s)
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
        c["Lother"] = v.add(f"Lother_{ph.name}", (d + 1, 4 * k), lo_f, hi_f)
        c["Fo"] = v.add(f"Fo_{ph.name}", (3 * k, N))
    c["S"] = v.add(f"S_{ph.name}", (n, N), 0.0, np.inf)
    t_hi = np.tile(TORQUE_FRACTION * b.limits.effort, (N, 1)).T
    c["Tau"] = v.add(f"Tau_{ph.name}", (n, N), -t_hi, t_hi)
    return c


def _joint_lifting(lin: _LinearRows, ph: PhaseStructure, c: dict, T) -> None:
    """The lifted samples are the polynomial's values: Q = B0 Cq, V T = B1 Cq, A T^2 = B2 Cq."""
    Cq = lin.X(c["Cq"])
    lin.add(lin.X(c["Q"]) - ca.mtimes(ca.DM(ph.B[0]), Cq).T, 0, 0, "lift_q")
    lin.add(lin.X(c["V"]) * T - ca.mtimes(ca.DM(ph.B[1]), Cq).T, 0, 0, "lift_v")
    lin.add(lin.X(c["A"]) * T**2 - ca.mtimes(ca.DM(ph.B[2]), Cq).T, 0, 0, "lift_a")


def _joint_velocity_limits(lin: _LinearRows, ph: PhaseStructure, c: dict, T, vmax) -> None:
    """Joint velocity through the derivative's Bezier coefficients (holds at every instant)."""
    dC = ca.mtimes(ca.DM(derivative_coefficients(ph.degree, 1)), lin.X(c["Cq"]))
    lin.add(dC - T * ca.DM(np.tile(vmax, (ph.degree, 1))), -np.inf, 0, "vel_hi")
    lin.add(dC + T * ca.DM(np.tile(vmax, (ph.degree, 1))), 0, np.inf, "vel_lo")


def _force_lifting(lin: _LinearRows, ph: PhaseStructure, c: dict, biped: Biped) -> None:
    """Sampled other-foot forces: Fo = (B0 Lother G^T)^T m g (G: the pyramid edges, about the
    normal of the other sole's plane).
    """
    edges = np.kron(np.eye(ph.n_other), pyramid_edges(biped.friction, ph.other_pitch))
    Cf = ca.mtimes(lin.X(c["Lother"]), ca.DM(edges.T)) * biped.mass * biped.gravity
    lin.add(lin.X(c["Fo"]) - ca.mtimes(ca.DM(ph.B[0]), Cf).T, 0, 0, "lift_fo")


def _join(lin: _LinearRows, Ca, da: int, Ta, Cb, db: int, Tb, label: str, M=None) -> None:
    """Rows ``label0..2``: position, velocity and acceleration at the end of Bezier phase
    ``(Ca, da, Ta)`` equal ``M`` times those at the start of ``(Cb, db, Tb)`` (``M`` None: the
    identity), each side's boundary differences scaled to derivatives (``d / T``,
    ``d (d-1) / T^2``) and multiplied through by the durations.
    """
    e0, e1, e2 = (Ca[da - r, :].T for r in range(3))
    b0, b1, b2 = (Cb[r, :].T for r in range(3))
    beg = [b0, b1 - b0, b2 - 2 * b1 + b0]
    if M is not None:
        beg = [ca.mtimes(ca.DM(M), x) for x in beg]
    lin.add(e0 - beg[0], 0, 0, label + "0")
    lin.add(da * (e0 - e1) * Tb - db * beg[1] * Ta, 0, 0, label + "1")
    lin.add(da * (da - 1) * (e0 - 2 * e1 + e2) * Tb**2 - db * (db - 1) * beg[2] * Ta**2,
            0, 0, label + "2")  # fmt: skip


def _continuity(lin: _LinearRows, phases, cols, durations) -> None:
    """Position, velocity and acceleration continuity between consecutive phases."""
    for ip in range(len(phases) - 1):
        a, b = ip, ip + 1
        _join(lin, lin.X(cols[a]["Cq"]), phases[a].degree, durations[a],
              lin.X(cols[b]["Cq"]), phases[b].degree, durations[b], "cont")  # fmt: skip


def _periodicity(lin: _LinearRows, phases, cols, durations, biped: Biped) -> None:
    """A cycle ends in the mirror image of its start: position, velocity and acceleration of
    the joints at the end = the mirror map (joint permutation and signs) of those at the start.
    """
    n = biped.n_joints
    M = np.zeros((n, n))
    M[np.arange(n), biped.mirror_permutation] = biped.mirror_signs  # (M q)_i = s_i q_perm_i
    _join(lin, lin.X(cols[-1]["Cq"]), phases[-1].degree, durations[-1],
          lin.X(cols[0]["Cq"]), phases[0].degree, durations[0], "periodic", M)  # fmt: skip


# ---------------------------------------------------------------------------------------------
# assembly
# ---------------------------------------------------------------------------------------------
def _sparse_mx(nrow: int, ncol: int, rows: list, cols: list, nonzeros: list) -> ca.MX:
    """An MX matrix with nonzeros ``nonzeros`` (MX vectors) at ``(rows, cols)`` (unique)."""
    r = np.concatenate(rows)
    c = np.concatenate(cols)
    nz = ca.vertcat(*nonzeros)
    order = np.lexsort((r, c))
    r, c = r[order], c[order]
    if np.any((np.diff(r) == 0) & (np.diff(c) == 0)):
        raise AssertionError("duplicate nonzero in an assembled derivative")
    sp = ca.Sparsity.triplet(nrow, ncol, r.tolist(), c.tolist())
    return ca.MX(sp, nz[order.tolist()])


def _gather(c: dict[str, np.ndarray]) -> np.ndarray:
    """Global indices (nz x N) of every sample's local vector ``z`` (SampleLayout order)."""
    names = ["Q", "V", "A", "Lstance"] + (["Fo"] if "Fo" in c else []) + ["S", "Tau"]
    return np.vstack([c[nm] for nm in names])


def _assemble(lin_fun, lin_jac_fun, phases, cols, funs, rows: SampleRows, nx: int, npar: int,
              p_index: dict) -> tuple[dict, dict]:  # fmt: skip
    """The MX problem and Ipopt's ``grad_f``, ``jac_g``, ``hess_lag`` from per-sample blocks."""
    ng = rows.n_rows
    x = ca.MX.sym("x", nx)
    p = ca.MX.sym("p", npar)
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", ng)
    lam_ext = ca.vertcat(lam_g, ca.MX.zeros(1))
    g_parts, f_parts, grad_parts = [lin_fun(x, p)], [], []
    lin_sp = lin_jac_fun.sparsity_out(0)
    jac_nz = [ca.MX(lin_jac_fun(x, p)).nz[:]]
    jac_rows = [np.array(lin_sp.row(), int)]
    jac_cols = [np.array(lin_sp.get_col(), int)]
    hess_nz, hess_rows, hess_cols = [], [], []
    grad_src = np.full(nx, -1)
    n_grad = 0
    for ip, (ph, c, fn) in enumerate(zip(phases, cols, funs, strict=True)):
        lay, N = fn.layout, len(ph.s)
        gather = _gather(c)
        Zm = ca.reshape(x[gather.ravel(order="F").tolist()], lay.nz, N)
        a0, a1 = p_index[f"samples_{ph.name}"]
        Pm = ca.reshape(p[a0:a1], lay.np, N)
        Gm, Lm = fn.eval.map(N)(Zm, Pm)
        row_of = rows.global_rows[ip]  # (ng_s, N): global row or -1
        sel = np.flatnonzero(row_of.ravel(order="F") >= 0)
        assert np.array_equal(  # numbered sample by sample: already in order
            row_of.ravel(order="F")[sel], np.arange(rows.first[ip], rows.first[ip] + len(sel))
        )
        g_parts.append(ca.vec(Gm)[sel.tolist()])
        f_parts.append(ca.sum2(Lm))
        Jm, GLm = fn.jac.map(N)(Zm, Pm)
        # gradient: scatter the local gradients (samples share no variable)
        grad_parts.append(ca.vec(GLm))
        grad_src[gather.ravel(order="F")] = n_grad + np.arange(lay.nz * N)
        n_grad += lay.nz * N
        # Jacobian nonzeros of the selected rows
        sp = fn.jac.sparsity_out(0)
        jr = row_of[np.array(sp.row(), int), :]  # (nnz, N)
        jc = gather[np.array(sp.get_col(), int), :]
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
    g = ca.vertcat(*g_parts)
    f = sum(f_parts[1:], f_parts[0])
    grad = ca.vertcat(*grad_parts, ca.MX.zeros(1))[
        np.where(grad_src >= 0, grad_src, n_grad).tolist()
    ]
    jac = _sparse_mx(ng, nx, jac_rows, jac_cols, jac_nz)
    hess = _sparse_mx(nx, nx, hess_rows, hess_cols, hess_nz)
    ipopt_functions = {
        "grad_f": ca.Function("nlp_grad_f", [x, p], [f, grad], ["x", "p"], ["f", "grad"]),
        "jac_g": ca.Function("nlp_jac_g", [x, p], [g, jac], ["x", "p"], ["g", "jac"]),
        "hess_lag": ca.Function(
            "nlp_hess_l", [x, p, lam_f, lam_g], [hess], ["x", "p", "lam_f", "lam_g"], ["hess"]
        ),
    }
    return {"x": x, "f": f, "g": g, "p": p}, ipopt_functions


def build_nlp(biped: Biped, compiled: CompiledRobot, spec: PrimitiveSpec) -> PrimitiveNLP:
    """The NLP of ``spec``'s structure (compiling the robot's per-sample functions if the cache
    lacks them).
    """
    t0 = time.perf_counter()
    layout = layout_of(spec)
    P = len(layout)
    cyclic = spec.kind is PrimitiveKind.CYCLE  # the end is the mirror image of the start
    free_start = spec.is_turn_closing  # the start defines a turned join: free, soles at rest
    pitches = other_pitches(spec) if spec.crease is not None else (0.0,) * P
    phases = tuple(
        PhaseStructure(
            lay,
            spec.phases[lay.name].degree,
            spec.phases[lay.name].samples,
            layout[i - 1].contact if i > 0 or cyclic else None,
            layout[(i + 1) % P].contact if i + 1 < P or cyclic else None,
            first=i == 0,
            # the other sole at rest where the layout says (a soft touch-down), and at a cycle's
            # end: its join may change the stance foot (the next primitive may be rooted at the
            # other foot)
            rest_start=i > 0 and layout[i - 1].rest_end,
            rest_end=lay.rest_end or (cyclic and i == P - 1),
            rest_first=free_start and i == 0,
            other_pitch=pitches[i],
        )
        for i, lay in enumerate(layout)
    )
    t_compile = compiled.ensure(sample_kinds(spec))
    t0 += t_compile
    tilt = spec.on_terrain  # a terrain NLP's functions have the base tilt and foot top rows
    funs = [compiled.functions(spec.stance, ph.n_other, tilt) for ph in phases]

    variables = _Variables()
    cols = [_phase_variables(variables, biped, ph) for ph in phases]
    # parameters: durations, then each phase's per-sample parameter matrix
    p_index = {"T": (0, P)}
    npar = P
    for ph, fn in zip(phases, funs, strict=True):
        p_index[f"samples_{ph.name}"] = (npar, npar + fn.layout.np * len(ph.s))
        npar = p_index[f"samples_{ph.name}"][1]
    two_planes = noncoplanar(spec)
    for ph, nc in zip(phases, two_planes, strict=True):
        if nc:
            p_index[f"cop_{ph.name}"] = (npar, npar + cop_size(ph.n_other))
            npar = p_index[f"cop_{ph.name}"][1]

    lin = _LinearRows(variables.n, npar)
    vmax = VELOCITY_FRACTION * biped.limits.velocity
    for ip, (ph, c) in enumerate(zip(phases, cols, strict=True)):
        _joint_lifting(lin, ph, c, lin.p[ip])
        _joint_velocity_limits(lin, ph, c, lin.p[ip], vmax)
        if ph.n_other:
            _force_lifting(lin, ph, c, biped)
        if two_planes[ip]:
            a, b = p_index[f"cop_{ph.name}"]
            cop_rows(lin, ph, c, biped, lin.p[a:b])
    _continuity(lin, phases, cols, [lin.p[ip] for ip in range(P)])
    if cyclic:
        _periodicity(lin, phases, cols, [lin.p[ip] for ip in range(P)], biped)
    g_lin = ca.vertcat(*lin.rows)
    lin_fun = ca.Function("linear_constraints", [lin.x, lin.p], [g_lin], ["x", "p"], ["g"])
    lin_jac_fun = ca.Function(
        "linear_jacobian", [lin.x, lin.p], [ca.jacobian(g_lin, lin.x)], ["x", "p"], ["jac"]
    )

    rows = SampleRows(
        g_lin.numel(), stairs=spec.on_terrain, tilt=base_tilt(spec), crease=spec.crease is not None
    )
    for ip in range(P):
        rows.add_phase(ip, phases, funs[ip].layout)
    problem, ipopt_functions = _assemble(
        lin_fun, lin_jac_fun, phases, cols, funs, rows, variables.n, npar, p_index
    )
    return PrimitiveNLP(
        key=structure_key(spec),
        stance=spec.stance,
        phases=phases,
        sample_layouts=tuple(fn.layout for fn in funs),
        index=variables.index,
        p_index=p_index,
        lbx=np.concatenate(variables.lbx),
        ubx=np.concatenate(variables.ubx),
        lin_lbg=np.concatenate(lin.lbg),
        lin_ubg=np.concatenate(lin.ubg),
        rows=rows,
        labels=tuple(lin.labels + rows.labels),
        problem=problem,
        ipopt_functions=ipopt_functions,
        build_time=time.perf_counter() - t0,
        compile_time=t_compile,
    )


# ---------------------------------------------------------------------------------------------
# the numbers of one spec
# ---------------------------------------------------------------------------------------------
def halfspaces(points_xy: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """``A z <= b`` of the convex hull of ``points_xy`` shrunk by ``margin``, padded to
    ``N_HALFSPACES`` rows with ``0 <= 1``.
    """
    A, bb = convex_hull(points_xy).halfspaces()
    bb = bb - margin
    if A.shape[0] > N_HALFSPACES:
        raise SynthesisFailed("support polygon", "too many edges", {})
    pad = N_HALFSPACES - A.shape[0]
    return np.vstack([A, np.zeros((pad, 2))]), np.concatenate([bb, np.ones(pad)])


def nlp_parameters(
    nlp: PrimitiveNLP, biped: Biped, spec: PrimitiveSpec, contacts: list[PhaseContact]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Numeric parameter vector and constraint bounds ``(p, lbg, ubg)`` of ``spec``."""
    b = biped
    stance_xy = b.foot.vertices(spec.stance)
    polys = [np.vstack([stance_xy, c.other_points[:, :2]]) for c in contacts]
    As, bs = zip(*(halfspaces(P, spec.zmp_margin) for P in polys), strict=True)
    two_planes = noncoplanar(spec)
    # where the feet stand on two planes each foot's CoP rows replace the ZMP rows (0 <= 1)
    As = [np.zeros_like(A) if nc else A for A, nc in zip(As, two_planes, strict=True)]
    bs = [np.ones_like(v) if nc else v for v, nc in zip(bs, two_planes, strict=True)]
    points = [c.other_points.ravel() for c in contacts]
    lines = separating_lines(nlp, b, spec)
    w = spec.weights
    T = phase_durations(spec)
    weight = b.mass * b.gravity
    term = {t.name: t.weight(w, b) for t in OBJECTIVE_TERMS}
    parts = [T]
    terrain = stair_bounds(nlp, b, spec) if spec.on_terrain else None
    upper, tops = upper_bounds(nlp, b, spec, terrain) if spec.on_terrain else (None, None)
    crease = spec.crease is not None
    planes = plane_bounds(nlp, spec, terrain) if crease else None
    normals = plane_normals(spec, len(nlp.phases)) if crease else None
    for ip, (ph, lay) in enumerate(zip(nlp.phases, nlp.sample_layouts, strict=True)):
        N = len(ph.s)
        Pm = np.zeros((lay.np, N))
        sl = lay.p
        if lay.tilt:
            Pm[sl["h_top"], :] = tops[ip]
            Pm[sl["gravity"], :] = slope_gravity(spec.stance_slope, b.gravity)[:, None]
            if normals is not None:
                Pm[sl["plane"], :] = normals[ip][:, None]
        Pm[sl["po"], :] = points[ip][:, None]
        Pm[sl["A"], :] = As[ip].ravel(order="F")[:, None]
        if ph.contact is not Contact.AIR:
            # the contact is also held by a stiff quadratic penalty on every sample (hard
            # equalities there would be linearly dependent, see PhaseStructure); without it a
            # rolling toe drifted ~1 mm and its CoP left the edge
            for cr, off in SampleRows.hold_rows(ph.contact).items():
                Pm[sl["target"].start + cr, :] = points[ip][off]
                Pm[sl["pen"].start + cr, :] = term["contact_drift"] / N
        Pm[sl["c_pow"], :] = term["power"] * ph.quad * T[ip]
        Pm[sl["c_acc"], :] = term["acceleration"] * ph.quad * T[ip]
        Pm[sl["c_force"], :] = term["force"] / weight**2
        for j in range(N):
            if (ip, j) in lines:
                Pm[sl["n_coll"], j] = lines[(ip, j)][0]
        parts.append(Pm.ravel(order="F"))
    for ip, nc in enumerate(two_planes):
        if nc:
            parts.append(
                cop_coefficients(
                    b,
                    spec.stance,
                    contacts[ip].other_points,
                    spec.zmp_margin,
                    nlp.phases[ip].other_pitch,
                )  # fmt: skip
            )
    offsets = {at: c for at, (_, c) in lines.items()}
    landing = other_heights(spec)[-1] if spec.kind is not PrimitiveKind.ZMP_SHIFT else 0.0
    surfaces = other_heights(spec)
    if crease:  # on a pitched plane its rows hold the corners, not one height
        pitched = [ph.other_pitch != 0.0 for ph in nlp.phases]
        surfaces = tuple(-np.inf if p else h for h, p in zip(surfaces, pitched, strict=True))
        landing = -np.inf if pitched[-1] else landing
    lb, ub = nlp.rows.bounds(
        len(nlp.lin_lbg), list(bs), spec.clearance, offsets, points, spec.swing_height,
        terrain, landing, surfaces, upper, planes,
    )  # fmt: skip
    return (
        np.concatenate(parts),
        np.concatenate([nlp.lin_lbg, lb]),
        np.concatenate([nlp.lin_ubg, ub]),
    )


def objective_terms(
    nlp: PrimitiveNLP, compiled: CompiledRobot, x: np.ndarray, p: np.ndarray
) -> dict[str, float]:
    """Each weighted objective term at ``x`` (their sum is the objective)."""
    out = dict.fromkeys((t.name for t in OBJECTIVE_TERMS), 0.0)
    for ip, (ph, lay) in enumerate(zip(nlp.phases, nlp.sample_layouts, strict=True)):
        Z, Pm = nlp.sample_vectors(x, ph), nlp.sample_parameters(p, ip)
        fn = compiled.functions(nlp.stance, ph.n_other, lay.tilt)
        G = np.asarray(fn.eval.map(len(ph.s))(Z, Pm)[0])
        edges = np.kron(np.eye(4), pyramid_edges(compiled.biped.friction))
        f_stance = edges @ Z[lay.z["ls"], :] * compiled.biped.mass * compiled.biped.gravity
        out["power"] += float(np.sum(Pm[lay.p["c_pow"], :] * Z[lay.z["s"], :].sum(axis=0)))
        out["acceleration"] += float(np.sum(Pm[lay.p["c_acc"], :] * (Z[lay.z["a"], :] ** 2).sum(0)))
        f2 = (f_stance**2).sum(axis=0) + (Z[lay.z["fo"], :] ** 2).sum(axis=0)
        out["force"] += float(np.sum(Pm[lay.p["c_force"], :] * f2))
        drift = G[lay.g["corners"], :] - Pm[lay.p["target"], :]
        out["contact_drift"] += float(np.sum(Pm[lay.p["pen"], :] * drift**2))
    return out
