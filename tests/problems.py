"""Problem factories shared by the tests: small step specifications that solve in seconds."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from wpsynth.model.robot import Side
from wpsynth.synthesis.spec import PhaseSpec, PrimitiveSpec, load_spec

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"

# degree 6 everywhere, few samples: a few seconds per solve, uncompiled
SMALL_PHASES = {"pre_swing": (6, 8), "swing": (6, 10), "post_swing": (6, 8)}


def small_step_spec(robot: str, **changes) -> PrimitiveSpec:
    """The shipped 0.20 m step of ``robot`` with small degrees and few samples."""
    spec = load_spec(PROBLEMS / robot / "step_L0.20.toml")
    phases = {name: PhaseSpec(p.duration, *SMALL_PHASES[name]) for name, p in spec.phases.items()}
    return spec.with_changes(phases=phases, **changes)


def small_shift_spec(robot: str, **changes) -> PrimitiveSpec:
    """The shipped ZMP shift of ``robot`` (weight rear -> front, L = 0.20 m), small degree."""
    spec = load_spec(PROBLEMS / robot / "zmp_shift_to_left_L0.20.toml")
    p = spec.phases["shift"]
    return spec.with_changes(phases={"shift": PhaseSpec(p.duration, 7, 10)}, **changes)


def standing_samples(tulip, height: float = 0.0) -> dict:
    """0.5 s of standing still at the nominal posture with the soles at z = ``height``, the
    weight shared by both soles (pinocchio statics).
    """
    q = tulip.standing_base_on_soles(tulip.nominal_joints)
    q[2] += height
    n, N = tulip.n_joints, 101
    data = tulip.model.createData()
    tau_g = pin.computeGeneralizedGravity(tulip.model, data, q)
    J = [
        pin.computeFrameJacobian(tulip.model, data, q, tulip.sole_frame_ids[s], pin.LOCAL)
        for s in Side
    ]
    f = np.linalg.lstsq(np.hstack([j[:, :6].T for j in J]), tau_g[:6], rcond=None)[0]
    tau = tau_g[6:] - np.hstack([j[:, 6:].T for j in J]) @ f
    wrench = np.array([0.0, 0.0, 0.5 * tulip.mass * tulip.gravity, 0.0, 0.0, 0.0])
    com = pin.centerOfMass(tulip.model, data, q)
    return {
        "t": np.linspace(0.0, 0.5, N),
        "base_position": np.tile(q[:3], (N, 1)),
        "base_quaternion": np.tile(q[3:7], (N, 1)),
        "base_linear_velocity": np.zeros((N, 3)),
        "base_angular_velocity": np.zeros((N, 3)),
        "joint_position": np.tile(q[7:], (N, 1)),
        "joint_velocity": np.zeros((N, n)),
        "joint_torque": np.tile(tau, (N, 1)),
        "contact_wrench_left": np.tile(wrench, (N, 1)),
        "contact_wrench_right": np.tile(wrench, (N, 1)),
        "zmp": np.tile(com[:2], (N, 1)),
        "com": np.tile(com, (N, 1)),
    }
