"""A turn while walking solved as one NLP: the opening and the closing, joined at a free state.

A turn by psi is two moving transitions (:mod:`.cycle`): the *opening* from the gait's straight
lift-off join to the turned one, and the *closing* from the turned join back to the straight
one. The closing alone, with its start free, finds a turned join that suits the closing; the
opening is then pinned at both ends. For Romeo that join is out of the opening's reach: the
closing's free start has the CoM 48 mm ahead of the front foot and moving back at 0.154 m/s,
where a straight lift-off has it 36 mm behind and moving forward at 0.133 m/s, and the pinned
opening is ``Infeasible_Problem_Detected`` at 8, 5 and 0.5 deg alike (its velocity continuity
at the post-swing / shift boundary and its flat touch-down rows: ``docs/benchmarks.md``, *New
robots*). Bounding the closing's free start by the straight join's speeds did not help.

**The joint NLP.** The two NLPs (each built as for its own solve, so every constraint of either
holds) are stacked into one: decision vector ``[x_opening, x_closing]``, objective the sum of
both (the energy of the whole turn), constraints both sets plus the *link rows*: the joint
positions, velocities and accelerations at the opening's end equal those at the closing's start
(linear in the two phases' Bernstein coefficients). The opening's start and the closing's end
are pinned to the straight lift-off join; the join between them is free, and the closing's
first-phase rows (soles at rest, the unloaded rear foot) hold there for both. The opening's
landing contacts are the flag's nominal foot placement, which the closing's free start also
holds its soles at. Derivatives are those of the two NLPs, block-diagonal, with the constant
link rows appended, so nothing is differentiated again.

The library build solves the pair where the closing defines its turned join
(:func:`~..library.worker.synthesise_in_worker`), starting from the closing's own solution and
the opening's default guess towards it, and keeps the pair's closing (the turned join) only
when both halves verify; the opening's primitive then starts the opening's own (pinned) solve.
"""

from __future__ import annotations

import dataclasses
import time
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ..motion.primitive import Primitive, bezier_end_state
from . import guess
from .layouts import primitive_flags
from .nlp import PrimitiveNLP, objective_terms, phase_durations
from .solve import BoundaryState, SolveResult, ipopt_options, largest_violations, variable_bounds
from .spec import PrimitiveSpec

if TYPE_CHECKING:
    from .synthesizer import PrimitiveSynthesizer

__all__ = ["PAIR_ITERATIONS", "link_rows", "opening_of", "solve_turn_pair", "state_at_start"]

#: The pair's iteration limit, times the closing's: two NLPs, the opening's half started from
#: the gait's straight half (Romeo's left 8 deg pair converged in 1014 iterations, past the
#: single solves' 1000; its right pair in 751)
PAIR_ITERATIONS = 3
#: Ipopt options of a pair whose halves both start from solutions (their contact forces
#: included, :func:`~.guess.with_forces_of`): Ipopt's cold bound push (0.01 of a bound, on
#: thousands of edge weights at zero, in units of the weight) put Romeo's right pair, started
#: from the mirror images of the verified left pair, at a residual of 49 N, and it did not
#: converge in 3000 iterations; pushed by 1e-6 it starts at 0.45 N (the robot's asymmetry).
SOLVED_START_IPOPT = {"bound_push": 1e-6, "bound_frac": 1e-6, "mu_init": 1e-3}
#: link rows at most this at the start: the two guesses already join (a pair's mirror images);
#: a closing solved alone and the gait's straight half do not, and start as before (the left
#: pair of Romeo converged from there, with Ipopt's cold options, in 1367 iterations)
LINKED_TOL = 1e-6


def opening_of(closing: PrimitiveSpec) -> PrimitiveSpec:
    """The opening whose end is the turned join ``closing`` starts from: the other foot's
    moving transition of the same gait from the straight lift-off join, landing turned by the
    closing's ``from_yaw`` (its stance foot is the closing's swing foot).
    """
    if not closing.is_turn_closing:
        raise ValueError(f"{closing.name} is not a turn closing")
    return closing.with_changes(
        swing=closing.swing.other, from_yaw=0.0, to_yaw=closing.from_yaw, explicit_name=None
    )


def state_at_start(prim: Primitive) -> BoundaryState:
    """The joint position, velocity and acceleration of ``prim`` at its start."""
    T = float(prim.joints.phase_times[1] - prim.joints.phase_times[0])
    return BoundaryState(*bezier_end_state(prim.joints.coefficients[0], T, at_end=False))


def link_rows(nlp_a: PrimitiveNLP, T_a: float, nlp_b: PrimitiveNLP, T_b: float) -> ca.DM:
    """The constant rows ``L [x_a; x_b] = 0`` that make ``nlp_a``'s end (its last phase, of
    duration ``T_a``) and ``nlp_b``'s start (its first phase, ``T_b``) the same joint state:
    per joint the position, the velocity times ``T_a / d_a`` and the acceleration times
    ``T_a^2 / (d_a (d_a - 1))`` (each row of the order of a coefficient difference).
    """
    pa, pb = nlp_a.phases[-1], nlp_b.phases[0]
    da, db = pa.degree, pb.degree
    a0, _ = nlp_a.index[f"Cq_{pa.name}"]
    b0, _ = nlp_b.index[f"Cq_{pb.name}"]
    n = (nlp_a.index[f"Cq_{pa.name}"][1] - a0) // (da + 1)
    # derivative weights on the last three (a) / first three (b) coefficients
    wa = [np.array([0, 0, 1.0]), np.array([0, -1, 1.0]) * da / T_a,
          np.array([1, -2, 1.0]) * da * (da - 1) / T_a**2]  # fmt: skip
    wb = [np.array([1.0, 0, 0]), np.array([-1, 1.0, 0]) * db / T_b,
          np.array([1, -2, 1.0]) * db * (db - 1) / T_b**2]  # fmt: skip
    scale = [1.0, T_a / da, T_a**2 / (da * (da - 1))]
    rows, cols, vals = [], [], []
    r = 0
    for k in range(3):
        for j in range(n):
            for i in range(3):
                if wa[k][i]:
                    rows.append(r)
                    cols.append(a0 + j * (da + 1) + da - 2 + i)
                    vals.append(scale[k] * wa[k][i])
                if wb[k][i]:
                    rows.append(r)
                    cols.append(nlp_a.nx + b0 + j * (db + 1) + i)
                    vals.append(-scale[k] * wb[k][i])
            r += 1
    return ca.DM.triplet(rows, cols, ca.DM(vals), r, nlp_a.nx + nlp_b.nx)


def _joint_solver(nlp_a: PrimitiveNLP, nlp_b: PrimitiveNLP, L: ca.DM, ipopt: dict) -> ca.Function:
    """Ipopt over the stacked NLPs with the link rows ``L`` (module docstring)."""
    na, nb = nlp_a.nx, nlp_b.nx
    pa_n, pb_n = (int(n.problem["p"].numel()) for n in (nlp_a, nlp_b))
    ga, gb = nlp_a.ng, nlp_b.ng
    x = ca.MX.sym("x", na + nb)
    p = ca.MX.sym("p", pa_n + pb_n)
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", ga + gb + L.size1())
    xa, xb, pa, pb = x[:na], x[na:], p[:pa_n], p[pa_n:]
    fa, grad_a = nlp_a.ipopt_functions["grad_f"](xa, pa)
    fb, grad_b = nlp_b.ipopt_functions["grad_f"](xb, pb)
    g_a, J_a = nlp_a.ipopt_functions["jac_g"](xa, pa)
    g_b, J_b = nlp_b.ipopt_functions["jac_g"](xb, pb)
    H_a = nlp_a.ipopt_functions["hess_lag"](xa, pa, lam_f, lam_g[:ga])
    H_b = nlp_b.ipopt_functions["hess_lag"](xb, pb, lam_f, lam_g[ga : ga + gb])
    g = ca.vertcat(g_a, g_b, ca.mtimes(L, x))
    J = ca.vertcat(ca.diagcat(J_a, J_b), ca.MX(L))
    f = fa + fb
    functions = {
        "grad_f": ca.Function(
            "pair_grad_f", [x, p], [f, ca.vertcat(grad_a, grad_b)], ["x", "p"], ["f", "grad"]
        ),
        "jac_g": ca.Function("pair_jac_g", [x, p], [g, J], ["x", "p"], ["g", "jac"]),
        "hess_lag": ca.Function(
            "pair_hess_l",
            [x, p, lam_f, lam_g],
            [ca.diagcat(H_a, H_b)],
            ["x", "p", "lam_f", "lam_g"],
            ["hess"],
        ),  # fmt: skip
    }
    opts = {"ipopt." + k: v for k, v in ipopt.items()}
    opts.update({"print_time": False, "calc_lam_p": False, "calc_lam_x": False,
                 "no_nlp_grad": True, "expand": False, **functions})  # fmt: skip
    return ca.nlpsol("turn_pair", "ipopt", {"x": x, "p": p, "f": f, "g": g}, opts)


def solve_turn_pair(
    syn: PrimitiveSynthesizer,
    closing: PrimitiveSpec,
    closing_guess: Primitive | None = None,
    opening: PrimitiveSpec | None = None,
    opening_guess: Primitive | None = None,
) -> tuple[Primitive, Primitive, SolveResult]:
    """Solve the opening (default :func:`opening_of`) and ``closing`` as one NLP (module
    docstring); returns both primitives (unverified) and the joint solve's result.

    ``closing_guess``: a solution of ``closing`` alone (its free start), which starts the
    closing's half, and whose start state the opening's default guess runs to; without it
    both halves start from their default guesses (towards the flag's static posture). Two
    guesses that already join (the mirror images of the other foot's verified pair, for a
    robot that is not mirror-symmetric) start with their own contact forces and Ipopt's start
    kept near them (:data:`SOLVED_START_IPOPT`): Romeo's right pair converged from there in 56
    iterations, where it had not in 3000.
    """
    opening = opening or opening_of(closing)
    t0 = time.perf_counter()
    nlp_o, nlp_c = syn.build(opening), syn.build(closing)
    Q0_o = syn.state(primitive_flags(opening)[0], opening)
    rest_c, Q3_c = syn.boundary(closing)  # the flag's static posture at the free start
    joined = state_at_start(closing_guess) if closing_guess is not None else rest_c
    contacts_o = syn.contacts(opening, Q0_o, rest_c)
    contacts_c = syn.contacts(closing, rest_c, Q3_c)
    p_o, lbg_o, ubg_o = syn.parameters(opening, nlp_o, contacts_o)
    p_c, lbg_c, ubg_c = syn.parameters(closing, nlp_c, contacts_c)
    T_o, T_c = phase_durations(opening), phase_durations(closing)
    lbx_o, ubx_o = variable_bounds(nlp_o, Q0_o, None, T_o)
    lbx_c, ubx_c = variable_bounds(nlp_c, None, Q3_c, T_c)
    x_o = syn.initial_guess(opening, nlp_o, Q0_o, joined)
    if opening_guess is not None:
        x_o = syn.guess_from(opening, opening_guess, x_o)
    x_c = (
        syn.guess_from(closing, closing_guess)
        if closing_guess is not None
        else syn.initial_guess(closing, nlp_c, rest_c, Q3_c)
    )
    x_o, x_c = np.clip(x_o, lbx_o, ubx_o), np.clip(x_c, lbx_c, ubx_c)
    L = link_rows(nlp_o, float(T_o[-1]), nlp_c, float(T_c[0]))
    ipopt = ipopt_options(closing, warm=False)
    ipopt["max_iter"] = PAIR_ITERATIONS * int(ipopt.get("max_iter", 1000))
    # two solved halves that already join (the mirror images of a verified pair): their own
    # contact forces, and Ipopt's start kept there (SOLVED_START_IPOPT)
    solved_start = (
        closing_guess is not None
        and opening_guess is not None
        and float(np.abs(np.asarray(ca.mtimes(L, np.concatenate([x_o, x_c])))).max()) < LINKED_TOL
    )
    if solved_start:
        x_o = guess.with_forces_of(nlp_o, syn.biped, opening_guess, x_o, contacts_o)
        x_c = guess.with_forces_of(nlp_c, syn.biped, closing_guess, x_c, contacts_c)
        ipopt = {**ipopt, **SOLVED_START_IPOPT, **closing.ipopt}  # the spec's own still win
    x_o = guess.complete_guess(nlp_o, syn.compiled, x_o, p_o)
    x_c = guess.complete_guess(nlp_c, syn.compiled, x_c, p_c)
    solver = _joint_solver(nlp_o, nlp_c, L, ipopt)
    lbx, ubx = np.concatenate([lbx_o, lbx_c]), np.concatenate([ubx_o, ubx_c])
    zeros = np.zeros(L.size1())
    lbg, ubg = np.concatenate([lbg_o, lbg_c, zeros]), np.concatenate([ubg_o, ubg_c, zeros])
    t1 = time.perf_counter()
    sol = solver(x0=np.clip(np.concatenate([x_o, x_c]), lbx, ubx),
                 p=np.concatenate([p_o, p_c]), lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)  # fmt: skip
    solve_time = time.perf_counter() - t1
    stats = solver.stats()
    found = bool(stats.get("success", False))
    x, g = np.array(sol["x"]).ravel(), np.array(sol["g"]).ravel()
    lam_g = np.array(sol["lam_g"]).ravel()
    lam_x = np.array(sol["lam_x"]).ravel()
    n_o, g_o = nlp_o.nx, nlp_o.ng
    worst = ""
    if not found:
        parts = [
            largest_violations(nlp_o, g[:g_o], lbg_o, ubg_o),
            largest_violations(nlp_c, g[g_o : g_o + nlp_c.ng], lbg_c, ubg_c),
            f"link {np.abs(g[g_o + nlp_c.ng :]).max():.1e}",
        ]
        worst = "; ".join(
            f"{w}: {s}" for w, s in zip(("opening", "closing", "join"), parts, strict=True) if s
        )
    result = SolveResult(
        found=found,
        status=str(stats.get("return_status", "unknown")),
        iterations=int(stats.get("iter_count", -1)),
        build_time=t1 - t0,
        solve_time=solve_time,
        objective=float(sol["f"]),
        x=x,
        extras={"violations": worst, "lam_x": lam_x, "lam_g": lam_g},
    )
    prims = []
    for spec, nlp, xs, ps, contacts, lx, lg in (
        (opening, nlp_o, x[:n_o], p_o, contacts_o, lam_x[:n_o], lam_g[:g_o]),
        (closing, nlp_c, x[n_o:], p_c, contacts_c, lam_x[n_o:], lam_g[g_o : g_o + nlp_c.ng]),
    ):
        part = dataclasses.replace(
            result, x=xs, objective_terms=objective_terms(nlp, syn.compiled, xs, ps),
            extras={**result.extras, "lam_x": lx, "lam_g": lg},
        )  # fmt: skip
        prim = syn.primitive_of(spec, nlp, part, contacts)
        prim.stats["start"] = "solved with " + (closing.name if spec is opening else opening.name)
        prims.append(prim)
    return prims[0], prims[1], result
