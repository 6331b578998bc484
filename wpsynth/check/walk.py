"""Dense checks of a whole walk in the world frame, on arrays only.

The walk (:mod:`..walk.walk`) samples itself and schedules its contacts; :func:`walk_checks`
judges what it produced with the one registry of checks (:mod:`.checks`) applied to the walk's
grid (:func:`.grid.walk_grid`): every check whose subjects include walks (the physical
standard, the samples against the recomputation, the walk-only ``contact_height``).
:func:`join_checks` adds both sides of every join, a walk's own check.

Where a walk's grid differs from a primitive's: its anchors are where each corner went down
(slip over each contiguous interval a corner is down, across joins), its per-foot columns are
left and right, and the checks that need a single primitive (the stance sole's motion, the time
span, the phase-wise finite differences, the phase boundaries, the NLP split) do not apply.
"""

from __future__ import annotations

import numpy as np

from ..model.robot import Biped, Side
from .checks import run_checks
from .grid import Schedule, walk_grid
from .recompute import Recomputation
from .report import CheckResult
from .standard import STANDARD

__all__ = ["walk_checks", "join_checks"]


def walk_checks(
    b: Biped,
    groups: Schedule,
    S: dict[str, np.ndarray],
    E: Recomputation,
    prefix: str,
    ground=None,
    blocks=(),
) -> dict[str, CheckResult]:
    """The dense checks of a world-frame walk (module docstring).

    ``groups`` are the scheduled contacts: rows of ``E.t`` and, per foot, the sole corners
    that are down on them; ``S`` are the samples checked as data against ``E``; ``prefix``
    ``"stored."`` marks stored samples; ``ground``: the scene's surface height under a point
    (None: the floor); ``blocks``: the scene's solids.
    """
    g = walk_grid(b, groups, E, S, dense=not prefix, ground=ground, blocks=blocks)
    return run_checks(g, STANDARD, prefix)


def join_checks(
    joins: list[tuple[float, dict[str, np.ndarray], dict[str, np.ndarray]]],
) -> dict[str, CheckResult]:
    """Both sides of every join (time, samples at the end of the earlier primitive and at the
    start of the later one, both in one frame): joint state, torque, contact wrenches and base
    position.
    """
    checks: dict[str, CheckResult] = {}
    if not joins:
        return checks
    rows: dict[str, list[float]] = {k: [] for k in ("q", "v", "a", "tau", "wrench", "base")}
    tj = []
    for tb, A, B in joins:
        tj.append(tb)
        rows["q"].append(np.abs(A["joint_position"] - B["joint_position"]).max())
        rows["v"].append(np.abs(A["joint_velocity"] - B["joint_velocity"]).max())
        rows["a"].append(np.abs(A["joint_acceleration"] - B["joint_acceleration"]).max())
        rows["tau"].append(np.abs(A["joint_torque"] - B["joint_torque"]).max())
        rows["wrench"].append(
            max(
                np.abs(A[f"contact_wrench_{s.value}"] - B[f"contact_wrench_{s.value}"]).max()
                for s in Side
            )
        )
        rows["base"].append(np.abs(A["base_position"] - B["base_position"]).max())
    t = np.array(tj)
    spec = {
        "q": ("join_joint_position", STANDARD.join_q_max, "rad"),
        "v": ("join_joint_velocity", STANDARD.join_v_max, "rad/s"),
        "a": ("join_joint_acceleration", STANDARD.join_a_max, "rad/s^2"),
        "tau": ("join_torque_jump", STANDARD.join_tau_max, "N m"),
        "wrench": ("join_wrench_jump", STANDARD.join_wrench_max, "N, N m"),
        "base": ("join_base_position", STANDARD.join_base_max, "m"),
    }
    for k, (name, lim, unit) in spec.items():
        c = CheckResult.from_series(name, np.array(rows[k]), t, lim, unit)
        if c is not None:
            checks[name] = c
    return checks
