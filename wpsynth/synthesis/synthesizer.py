"""Synthesising primitives of one robot: boundary postures, cached NLPs and Ipopt instances.

:class:`PrimitiveSynthesizer` ties the pieces together: the cached static postures of the flags
(:mod:`.postures`), the compiled per-sample functions (:mod:`.compiled`), one built NLP per
structure (:func:`.nlp.build_nlp`), one Ipopt instance per (structure, options)
(:func:`.solve.create_solver`), the starting points (:mod:`.guess`), and the primitive made from
a solution (:func:`.layouts.assemble_primitive`).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import casadi as ca
import numpy as np
import pinocchio as pin

from ..model.dynamics import SymbolicBiped
from ..model.robot import Biped, Side
from ..motion.flags import Flag, MovingFlag, PostureFlag, Weight
from ..motion.primitive import (
    PhaseContact,
    Primitive,
    pyramid_edges,
    rooted_base_state,
)
from . import guess
from .compiled import CompiledRobot
from .cycle import moving_state
from .layouts import CONTACT_VERTICES, Contact, assemble_primitive, layout_of, primitive_flags
from .nlp import (
    PrimitiveNLP,
    build_nlp,
    nlp_parameters,
    objective_terms,
    phase_durations,
    structure_key,
)
from .postures import PostureSolver
from .solve import (
    BoundaryState,
    Neighbour,
    SolveResult,
    create_solver,
    ipopt_options,
    run,
    variable_bounds,
)
from .spec import PrimitiveSpec
from .stairs import terrain_profile


class PrimitiveSynthesizer:
    """Builds the NLP of a robot's primitives once per structure and solves specs with it."""

    def __init__(self, biped: Biped, postures: PostureSolver | None = None) -> None:
        self.biped = biped
        self.sym = SymbolicBiped(biped)
        self.postures = postures or PostureSolver(biped, self.sym)
        self.compiled = CompiledRobot(biped, self.sym)
        self._built: dict[tuple, PrimitiveNLP] = {}
        self._solvers: dict[tuple, ca.Function] = {}

    # -- structure -----------------------------------------------------------------------------
    def build(self, spec: PrimitiveSpec) -> PrimitiveNLP:
        """The NLP of ``spec``'s structure (cached)."""
        key = structure_key(spec)
        if key not in self._built:
            self._built[key] = build_nlp(self.biped, self.compiled, spec)
        return self._built[key]

    def solver(self, nlp: PrimitiveNLP, ipopt: dict[str, Any]) -> ca.Function:
        """The Ipopt instance of ``nlp`` with these options (cached)."""
        key = (nlp.key, tuple(sorted(ipopt.items())))
        if key not in self._solvers:
            self._solvers[key] = create_solver(nlp, ipopt)
        return self._solvers[key]

    def prepare(self, spec: PrimitiveSpec, warm: bool = False) -> PrimitiveNLP:
        """Build ``spec``'s NLP and instantiate Ipopt with its (cold or warm-start) options, so
        that a following :meth:`solve` only solves; returns the built NLP.
        """
        nlp = self.build(spec)
        self.solver(nlp, ipopt_options(spec, warm))
        return nlp

    # -- numbers of a spec ---------------------------------------------------------------------
    def boundary(self, spec: PrimitiveSpec) -> tuple[BoundaryState, BoundaryState]:
        """Boundary states Q0 and Q3 of ``spec``: cached static postures at rest, or cached
        moving-flag states (:mod:`.cycle`). A free start (a cycle's, a turn closing's) and a
        free end (a cycle's) are then the static postures with the same feet (what the initial
        guess and the contact points start from).
        """
        f0, f3 = primitive_flags(spec)
        free_start, free_end = spec.free_ends
        if not free_start:
            return self.state(f0, spec), self.state(f3, spec)
        # a free start: the static posture of its feet (the front one loaded), for the guess
        # and the contact points; a cycle's free end is its mirror image
        twin = PostureFlag.placed(f0.track_width, f0.front, f0.dx, Weight.FRONT, yaw=f0.yaw)
        q0 = self.postures.posture(twin).q_joints
        Q3 = (
            BoundaryState.at_rest(self.biped.mirror_joints(q0))
            if free_end
            else self.state(f3, spec)
        )
        return BoundaryState.at_rest(q0), Q3

    def state(self, flag: Flag, spec: PrimitiveSpec) -> BoundaryState:
        """The boundary state of ``flag`` (``spec`` names the gait discretisation)."""
        if isinstance(flag, MovingFlag):
            return moving_state(self.biped, spec, flag)
        return BoundaryState.at_rest(self.postures.posture(flag).q_joints)

    def _other_corner_points(self, q_joints: np.ndarray, stance: Side) -> np.ndarray:
        b = self.biped
        qf, _, _ = rooted_base_state(
            b, stance, q_joints, np.zeros(b.n_joints), np.zeros(b.n_joints)
        )
        pin.framesForwardKinematics(b.model, b.data, qf)
        oMs = b.data.oMf[b.sole_frame_ids[stance.other]]
        return np.array(
            [oMs.act(np.array([v[0], v[1], 0.0])) for v in b.foot.vertices(stance.other)]
        )

    def contacts(
        self, spec: PrimitiveSpec, Q0: BoundaryState, Q3: BoundaryState
    ) -> list[PhaseContact]:
        """Per-phase contact description: where the other foot's contact vertices are.

        A toe edge (or a flat sole) is where the foot stood at the start; a heel edge is where
        the foot lands at the end.
        """
        c0 = self._other_corner_points(Q0.q_joints, spec.stance)
        c3 = self._other_corner_points(Q3.q_joints, spec.stance)
        out = []
        for ip, lay in enumerate(layout_of(spec)):
            verts = CONTACT_VERTICES[lay.contact]
            landed = lay.contact is Contact.HEEL or (lay.contact is Contact.FLAT and ip > 0)
            src = c3 if landed else c0
            out.append(
                PhaseContact(lay.name, verts, src[list(verts)] if verts else np.zeros((0, 3)))
            )
        return out

    def parameters(
        self, spec: PrimitiveSpec, nlp: PrimitiveNLP, contacts: list[PhaseContact]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Numeric parameter vector and constraint bounds ``(p, lbg, ubg)`` of ``spec``."""
        return nlp_parameters(nlp, self.biped, spec, contacts)

    # -- starting points -----------------------------------------------------------------------
    def initial_guess(
        self, spec: PrimitiveSpec, nlp: PrimitiveNLP, Q0: BoundaryState, Q3: BoundaryState
    ) -> np.ndarray:
        """The default primal guess (:func:`.guess.initial_guess`)."""
        return guess.initial_guess(nlp, self.biped, spec, Q0, Q3)

    def task_space_guess(self, spec: PrimitiveSpec) -> np.ndarray:
        """The second start (:func:`.guess.task_space_guess`): inverse kinematics of the
        contact sequence, for a solve whose default start ended in a primitive that fails the
        dense verification.
        """
        Q0, Q3 = self.boundary(spec)
        nlp = self.build(spec)
        contacts = self.contacts(spec, Q0, Q3)
        return guess.task_space_guess(nlp, self.biped, spec, Q0, Q3, contacts)

    def guess_from(
        self, spec: PrimitiveSpec, prim: Primitive, x0: np.ndarray | None = None
    ) -> np.ndarray:
        """A primal starting point from ``prim``'s joint trajectory (same phases and degrees),
        e.g. the mirror image of a solved twin; contact weights as in :meth:`initial_guess`.
        Raises ``ValueError`` if the phase structure differs. ``x0``: the guess whose joints
        are replaced (default: :meth:`initial_guess`).
        """
        nlp = self.build(spec)
        if x0 is None:
            x0 = self.initial_guess(spec, nlp, *self.boundary(spec))
        return guess.guess_from(nlp, spec, prim, x0, self.biped.n_joints)

    # -- solve ---------------------------------------------------------------------------------
    def solve(
        self,
        spec: PrimitiveSpec,
        warm_start: np.ndarray | SolveResult | Neighbour | None = None,
    ) -> tuple[Primitive, SolveResult]:
        """Solve ``spec``; returns the primitive (unverified) and the raw result.

        ``warm_start``: a decision vector (a primal guess); a :class:`~.solve.Neighbour`, a
        solved spec of the same structure, continued to ``spec``
        (:func:`.guess.continued_guess`) and started with its multipliers
        (``warm_start_init_point`` with a small initial barrier parameter); or a previous
        :class:`SolveResult` of the same structure, whose primal and dual values start Ipopt
        as they are (clipped to the new bounds).
        """
        Q0, Q3 = self.boundary(spec)
        nlp = self.build(spec)
        if isinstance(warm_start, Neighbour) and (key := structure_key(warm_start.spec)) != nlp.key:
            raise ValueError(
                f"{spec.name}: warm start from {warm_start.spec.name}, another NLP structure "
                f"({key} vs {nlp.key})"
            )
        warm = isinstance(warm_start, (SolveResult, Neighbour))
        solver = self.solver(nlp, ipopt_options(spec, warm))
        contacts = self.contacts(spec, Q0, Q3)
        p, lbg, ubg = self.parameters(spec, nlp, contacts)
        durations = phase_durations(spec)
        free_start, free_end = spec.free_ends  # a cycle's, tied by its periodicity rows
        lbx, ubx = variable_bounds(
            nlp, None if free_start else Q0, None if free_end else Q3, durations
        )
        duals = {}
        if isinstance(warm_start, SolveResult):
            duals = {"lam_x0": warm_start.extras["lam_x"], "lam_g0": warm_start.extras["lam_g"]}
            x0 = np.clip(warm_start.x, lbx, ubx)
        else:
            if isinstance(warm_start, Neighbour):
                nb = warm_start.result
                duals = {"lam_x0": nb.extras["lam_x"], "lam_g0": nb.extras["lam_g"]}
                x0 = guess.continued_guess(
                    nlp, spec, nb.x, self.boundary(warm_start.spec), (Q0, Q3), (lbx, ubx)
                )
            else:
                x0 = warm_start if warm_start is not None else self.initial_guess(spec, nlp, Q0, Q3)
            # a primal guess: make its lifted torques and power slacks consistent
            x0 = np.clip(
                guess.complete_guess(nlp, self.compiled, np.clip(x0, lbx, ubx), p), lbx, ubx
            )
        result = run(solver, nlp, x0, p, (lbx, ubx, lbg, ubg), duals)
        terms = objective_terms(nlp, self.compiled, result.x, p)
        result = dataclasses.replace(result, objective_terms=terms)
        return self.primitive_of(spec, nlp, result, contacts), result

    def primitive_of(
        self, spec: PrimitiveSpec, nlp: PrimitiveNLP, result: SolveResult, contacts
    ) -> Primitive:
        """The (unverified) primitive of ``spec`` from a solution ``result`` of its ``nlp``."""
        weight = self.biped.mass * self.biped.gravity
        coeffs, forces = [], []
        for ph in nlp.phases:
            coeffs.append(nlp.block(result.x, "Cq", ph))
            if ph.n_other:
                edges = np.kron(
                    np.eye(ph.n_other), pyramid_edges(self.biped.friction, ph.other_pitch)
                )
                forces.append(weight * nlp.block(result.x, "Lother", ph) @ edges.T)
            else:
                forces.append(None)
        stats = {
            "status": result.status,
            "found": result.found,
            "iterations": result.iterations,
            "build_time": result.build_time,
            "solve_time": result.solve_time,
            "objective": result.objective,
            "objective_terms": dict(result.objective_terms),
            "n_variables": nlp.nx,
            "n_constraints": nlp.ng,
        }
        times = np.concatenate([[0.0], np.cumsum(phase_durations(spec))])
        return assemble_primitive(
            spec, times, coeffs, forces, contacts, stats, terrain=terrain_profile(self.biped, spec)
        )


_BY_ROBOT: dict[str, PrimitiveSynthesizer] = {}


def synthesizer_for(spec: PrimitiveSpec) -> PrimitiveSynthesizer:
    """The synthesiser of ``spec``'s robot in this process: the robot file is loaded, its
    postures cached and its NLPs built once, whoever asks (the CLI, the library's workers, the
    benchmarks, the comparison with the baseline).
    """
    from ..model.robot import load_robot

    key = str(spec.robot_path)
    if key not in _BY_ROBOT:
        _BY_ROBOT[key] = PrimitiveSynthesizer(load_robot(spec.robot_path))
    return _BY_ROBOT[key]
