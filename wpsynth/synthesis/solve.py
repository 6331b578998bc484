"""Solving a built primitive NLP with Ipopt: options, the solver instance, the raw result."""

from __future__ import annotations

import ctypes
import time
from dataclasses import dataclass, field
from functools import cache
from typing import Any

import casadi as ca
import numpy as np

from .nlp import PrimitiveNLP
from .spec import PrimitiveSpec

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
    # continued starts (Neighbour; TULip step both ways, stop, start, transition, Talos step):
    # 1e-3 lands on the cold solve's optimum (energy within 0.3 % on 5 of 6, +2.2 % on the
    # stop) in 56-126 iterations against 92-239 cold; 1e-5 took fewer (29-98) but found other
    # optima (-2 % .. +12 %)
    "mu_init": 1e-3,
    "warm_start_bound_push": 1e-6,
    "warm_start_slack_bound_push": 1e-6,
    "warm_start_mult_bound_push": 1e-6,
}


@dataclass(frozen=True)
class SolveResult:
    """Raw solver outcome (in the spirit of ``qpsolvers.Solution``).

    ``objective_terms``: each weighted term of the objective at ``x``
    (:data:`~.nlp.OBJECTIVE_TERMS`); ``extras``: Ipopt's statistics and the multipliers.
    """

    found: bool
    status: str
    iterations: int
    build_time: float
    solve_time: float
    objective: float
    x: np.ndarray
    extras: dict[str, Any]
    objective_terms: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class Neighbour:
    """A solved primitive's spec and result: the warm start of a solve of the same NLP structure
    at nearby parameters (another step length, say).

    :meth:`~.synthesizer.PrimitiveSynthesizer.solve` continues it: its joint trajectory plus the
    quintic that carries its boundary states to the new ones (:func:`.guess.continued_guess`),
    so that the start meets the new boundary states and the linear rows exactly, with its
    multipliers and a small barrier parameter (``WARM_IPOPT``).
    """

    spec: PrimitiveSpec
    result: SolveResult


def ipopt_options(spec: PrimitiveSpec, warm: bool) -> dict[str, Any]:
    """Ipopt options of a solve: the defaults, the warm-start ones, then the spec's."""
    out = dict(DEFAULT_IPOPT)
    if warm:
        out.update(WARM_IPOPT)
    out.update(spec.ipopt)
    return out


def create_solver(nlp: PrimitiveNLP, ipopt: dict[str, Any]) -> ca.Function:
    """An Ipopt ``nlpsol`` of ``nlp`` with our assembled derivatives (nothing to differentiate,
    nothing to expand).
    """
    opts: dict[str, Any] = {"ipopt." + k: v for k, v in ipopt.items()}
    opts.update(
        {
            "print_time": False,
            "calc_lam_p": False,
            "calc_lam_x": False,
            "no_nlp_grad": True,
            "expand": False,
        }
    )
    opts.update(nlp.ipopt_functions)
    return ca.nlpsol("primitive", "ipopt", nlp.problem, opts)


@dataclass(frozen=True)
class BoundaryState:
    """The joint state a primitive starts or ends in: a static posture (zero velocity and
    acceleration) or a moving flag's state; ``q_joints`` is also what the contact points of the
    other foot are computed from.
    """

    q_joints: np.ndarray
    v_joints: np.ndarray
    a_joints: np.ndarray

    @classmethod
    def at_rest(cls, q: np.ndarray) -> BoundaryState:
        """A static posture."""
        q = np.asarray(q, float)
        return cls(q, np.zeros_like(q), np.zeros_like(q))


def boundary_rows(state: BoundaryState, degree: int, T: float, at_end: bool) -> np.ndarray:
    """The three Bezier coefficient rows (3 x n) of a phase of ``degree`` and duration ``T``
    that give ``state`` at its start (``c0 = q``, ``c1 = q + v T/d``,
    ``c2 = q + 2 v T/d + a T^2/(d(d-1))``) or, ``at_end``, at its end (rows ``d-2 .. d``).
    """
    d = degree
    q, v, a = state.q_joints, state.v_joints, state.a_joints
    h1, h2 = T / d, T**2 / (d * (d - 1))
    if at_end:
        return np.vstack([q - 2 * v * h1 + a * h2, q - v * h1, q])
    return np.vstack([q, q + v * h1, q + 2 * v * h1 + a * h2])


def variable_bounds(
    nlp: PrimitiveNLP,
    start: BoundaryState | None,
    end: BoundaryState | None,
    durations: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """``nlp``'s bounds with the boundary states: the first / last three coefficients of every
    joint fixed (None: free, as at both ends of a cycle).
    """
    lbx, ubx = nlp.lbx.copy(), nlp.ubx.copy()
    for state, ip, at_end in ((start, 0, False), (end, len(nlp.phases) - 1, True)):
        if state is None:
            continue
        ph = nlp.phases[ip]
        rows = boundary_rows(state, ph.degree, float(durations[ip]), at_end)
        a, _ = nlp.index[f"Cq_{ph.name}"]
        first_row = ph.degree - 2 if at_end else 0
        for j in range(rows.shape[1]):
            col = a + j * (ph.degree + 1) + first_row
            lbx[col : col + 3] = ubx[col : col + 3] = rows[:, j]
    return lbx, ubx


# glibc's mallopt parameters (malloc.h)
_M_TRIM_THRESHOLD, _M_TOP_PAD, _M_MMAP_THRESHOLD = -1, -2, -3


@cache
def keep_freed_memory() -> bool:
    """Let glibc's allocator keep large freed blocks in the heap (once per process; True if it
    was set).

    MUMPS allocates its factor workspace (5-10 MB here) at every factorisation and frees it
    afterwards. By default glibc serves blocks that large with ``mmap`` and returns them to the
    kernel at once, so every factorisation page-faults its workspace in again: 10 % of the
    search direction's wall time on the Talos step went to the kernel (Ipopt's timing
    statistics). With an mmap threshold of 1 GiB and a trim threshold of 1 GiB the blocks are
    reused: 6 % (Talos 0.20 m step, 2.70 -> 2.53 s) and 7 % (TULip stop, 12.6 -> 11.7 s) less
    wall time, medians of 6 solves, with the same iterates to the last digit; in the 2-worker
    library build the gain was within the noise (345 s against 349 s). The price is that a
    process keeps its peak heap. Elsewhere than glibc this does nothing.
    """
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return False
    return all(
        mallopt(param, value) == 1
        for param, value in (
            (_M_MMAP_THRESHOLD, 1 << 30),
            (_M_TRIM_THRESHOLD, 1 << 30),
            (_M_TOP_PAD, 64 << 20),
        )
    )


def run(
    solver: ca.Function,
    nlp: PrimitiveNLP,
    x0: np.ndarray,
    p: np.ndarray,
    bounds: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    duals: dict[str, np.ndarray],
) -> SolveResult:
    """One Ipopt run from ``x0`` (and ``duals`` for a warm start); ``bounds``: lbx, ubx, lbg,
    ubg.
    """
    lbx, ubx, lbg, ubg = bounds
    keep_freed_memory()
    t0 = time.perf_counter()
    sol = solver(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, **duals)
    solve_time = time.perf_counter() - t0
    stats = solver.stats()
    found = bool(stats.get("success", False))
    g = np.array(sol["g"]).ravel()
    top = [] if found else violated_families(nlp, g, lbg, ubg)[:3]
    worst = _violation_text(top)
    violated = [name for name, _, _ in top]
    return SolveResult(
        found=found,
        status=str(stats.get("return_status", "unknown")),
        iterations=int(stats.get("iter_count", -1)),
        build_time=nlp.build_time,
        solve_time=solve_time,
        objective=float(sol["f"]),
        x=np.array(sol["x"]).ravel(),
        extras={
            **{k: v for k, v in stats.items() if isinstance(v, (int, float, str, bool))},
            "violations": worst,
            "violated": violated,  # the families of ``violations``, as data
            "lam_x": np.array(sol["lam_x"]).ravel(),
            "lam_g": np.array(sol["lam_g"]).ravel(),
        },
    )


def largest_violations(
    nlp: PrimitiveNLP, g: np.ndarray, lbg: np.ndarray, ubg: np.ndarray, n: int = 3
) -> str:
    """The ``n`` constraint families (:attr:`~.nlp.PrimitiveNLP.labels`) most violated by the
    rows ``g`` of a failed solve's last point, each with its largest violation and how many of
    its rows are violated by more than 1e-6 (empty when none is): the evidence of an
    ``Infeasible_Problem_Detected`` (which rows Ipopt could not satisfy together).
    """
    return _violation_text(violated_families(nlp, g, lbg, ubg)[:n])


def _violation_text(top: list[tuple[str, float, int]]) -> str:
    """The text of families ``(label, violation, rows)``: ``"flat3 2.8e-03 (5 rows), ..."``."""
    return ", ".join(f"{name} {v:.1e} ({k} rows)" for name, v, k in top)


def violated_families(
    nlp: PrimitiveNLP, g: np.ndarray, lbg: np.ndarray, ubg: np.ndarray
) -> list[tuple[str, float, int]]:
    """Every constraint family violated by more than 1e-6 at ``g``: ``(label, largest
    violation, rows)``, most violated first (what :func:`largest_violations` prints).
    """
    excess = np.maximum(np.asarray(lbg, float) - g, g - np.asarray(ubg, float))
    labels = np.asarray(nlp.labels, dtype=object)
    if len(labels) != len(excess):
        return []
    worst: dict[str, tuple[float, int]] = {}
    for i in np.flatnonzero(excess > 1e-6):
        v, k = worst.get(labels[i], (0.0, 0))
        worst[labels[i]] = (max(v, float(excess[i])), k + 1)
    return [(name, v, k) for name, (v, k) in sorted(worst.items(), key=lambda kv: -kv[1][0])]
