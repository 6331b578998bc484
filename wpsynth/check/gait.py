"""Dense checks of a whole walk in the world frame, on arrays only.

The walk (:mod:`..walk.gait`) samples itself and schedules its contacts; these functions judge
what it produced against the one :data:`.standard.STANDARD`: the ZMP in the support polygon of
the scheduled contact vertices, ground force, contact height, slip of every contact vertex over
each contiguous interval it is down (across joins), penetration, joint limits and torques, per
foot normal force, friction and CoP, the contact wrenches against the ground wrench, the samples
against the recomputation, the separation of the two soles' floor projections (no foot
collision) and both sides of every join.
"""

from __future__ import annotations

import numpy as np

from ..model.robot import Biped, Side
from ..model.support import polygon_separation
from .standard import MM, STANDARD
from .verify import CheckResult, Recomputation, _add, _hull_margins


def gait_checks(
    b: Biped,
    groups: list[tuple[np.ndarray, dict[Side, tuple[int, ...]]]],
    S: dict[str, np.ndarray],
    E: Recomputation,
    prefix: str,
) -> dict[str, CheckResult]:
    """The dense checks of a world-frame walk (module docstring).

    ``groups`` are the scheduled contacts: rows of ``E.t`` and, per foot, the sole corners
    that are down on them; ``S`` are the samples checked as data against ``E``.
    """
    t, N = E.t, E.t.size
    mg = b.mass * b.gravity
    mu = b.friction
    on = {sd: np.zeros((N, 4), dtype=bool) for sd in Side}
    for sel, idx in groups:
        for sd, vs in idx.items():
            on[sd][np.ix_(sel, list(vs))] = True
    checks: dict[str, CheckResult] = {}
    # ZMP in the support polygon of the scheduled contact vertices (recomputed placements):
    # the hull's vertex order is taken once per group, its margins per sample
    margin = np.full(N, np.nan)
    floor_dev = np.zeros(N)
    for sel, idx in groups:
        P = np.concatenate([E.vertices[sd][sel][:, list(vs)] for sd, vs in idx.items() if vs], 1)
        floor_dev[sel] = np.abs(P[:, :, 2]).max(axis=1)
        margin[sel] = _hull_margins(P[:, :, :2], E.zmp[sel])
    margin[~(E.W[:, 2] > 0)] = -1.0
    _add(
        checks,
        CheckResult.from_series(
            prefix + "zmp_margin", margin, t, STANDARD.zmp_margin_min, "mm", "min", MM
        ),
    )
    _add(
        checks,
        CheckResult.from_series(prefix + "ground_force", E.W[:, 2] / mg, t, 0.0, "x mg", "min"),
    )
    _add(
        checks,
        CheckResult.from_series(
            prefix + "contact_height", floor_dev, t, STANDARD.contact_height, "mm", "max", MM
        ),
    )
    # slip: every scheduled contact vertex, over each contiguous interval it is scheduled down
    slip = np.zeros(N)
    det = [""] * N
    for sd in Side:
        for v in range(4):
            edges = np.flatnonzero(np.diff(np.concatenate([[0], on[sd][:, v].astype(int), [0]])))
            for a, z in zip(edges[::2], edges[1::2], strict=True):
                p = E.vertices[sd][a:z, v, :2]
                dv = np.linalg.norm(p - p[0], axis=1)
                j = int(np.argmax(dv))
                if dv[j] > slip[a + j]:
                    slip[a + j] = dv[j]
                    det[a + j] = f"{sd.value} corner {v} (down since t={t[a]:.3f} s)"
    _add(
        checks,
        CheckResult.from_series(
            prefix + "contact_slip_xy", slip, t, STANDARD.slip_max, "mm", "max", MM, det
        ),
    )
    # no foot collision: the floor projections of the two soles stay apart at every instant
    _add(
        checks,
        CheckResult.from_series(
            prefix + "foot_separation",
            polygon_separation(E.vertices[Side.LEFT][:, :, :2], E.vertices[Side.RIGHT][:, :, :2]),
            t,
            STANDARD.foot_separation_min,
            "mm",
            "min",
            MM,
        ),
    )
    low = np.minimum(E.vertices[Side.LEFT][:, :, 2].min(1), E.vertices[Side.RIGHT][:, :, 2].min(1))
    _add(
        checks,
        CheckResult.from_series(
            prefix + "penetration", low, t, STANDARD.penetration_min, "mm", "min", MM
        ),
    )
    # limits
    lim = b.limits
    qj, vj = S["joint_position"], S["joint_velocity"]
    past = np.maximum(lim.lower - qj, qj - lim.upper).max(axis=1)
    _add(
        checks,
        CheckResult.from_series(prefix + "joint_position", past, t, STANDARD.position_slack, "rad"),
    )
    _add(
        checks,
        CheckResult.from_series(
            prefix + "joint_velocity",
            (np.abs(vj) / lim.velocity).max(1),
            t,
            STANDARD.velocity_ratio,
            "x limit",
        ),
    )
    _add(
        checks,
        CheckResult.from_series(
            prefix + "joint_torque",
            (np.abs(E.tau) / lim.effort).max(1),
            t,
            STANDARD.torque_ratio,
            "x limit",
        ),
    )
    # per foot: normal force, friction, CoP in its own scheduled contact
    nf = np.full(N, np.inf)
    fr = np.full(N, -np.inf)
    cop = np.full(N, np.inf)
    airborne = np.zeros(N)
    for sd in Side:
        w = E.wrench[sd]
        down = on[sd].any(axis=1)
        airborne = np.maximum(airborne, np.where(down, 0.0, np.abs(w).max(axis=1) / mg))
        nf = np.where(down, np.minimum(nf, w[:, 2]), nf)
        fr = np.where(down, np.maximum(fr, np.hypot(w[:, 0], w[:, 1]) - mu * w[:, 2]), fr)
        for sel, idx in groups:
            vs = idx[sd]
            if not vs:
                continue
            loaded = sel[w[sel, 2] > STANDARD.load_fraction * mg]
            if loaded.size == 0:
                continue
            c = np.column_stack([-w[loaded, 4], w[loaded, 3]]) / w[loaded, 2][:, None]
            mrg = _hull_margins(E.vertices[sd][loaded][:, list(vs), :2], c)
            cop[loaded] = np.minimum(cop[loaded], mrg)
    nf[np.isinf(nf)] = np.nan
    fr[np.isinf(fr)] = np.nan
    cop[np.isinf(cop)] = np.nan
    _add(
        checks,
        CheckResult.from_series(
            prefix + "normal_force", nf, t, STANDARD.normal_force_min, "N", "min"
        ),
    )
    _add(checks, CheckResult.from_series(prefix + "friction", fr, t, STANDARD.friction_slack, "N"))
    _add(
        checks,
        CheckResult.from_series(
            prefix + "cop_margin", cop, t, STANDARD.cop_margin_min, "mm", "min", MM
        ),
    )
    _add(
        checks,
        CheckResult.from_series(
            prefix + "airborne_wrench", airborne, t, STANDARD.airborne_wrench_max, "x mg"
        ),
    )
    # the contact wrenches carry exactly the ground wrench the motion needs
    res = E.W - E.wrench[Side.LEFT] - E.wrench[Side.RIGHT]
    _add(
        checks,
        CheckResult.from_series(
            prefix + "wrench_sum_force",
            np.abs(res[:, :3]).max(1) / mg,
            t,
            STANDARD.wrench_force_error_max,
            "x mg",
        ),
    )
    _add(
        checks,
        CheckResult.from_series(
            prefix + "wrench_sum_moment",
            np.abs(res[:, 3:]).max(1) / mg,
            t,
            STANDARD.wrench_moment_error_max,
            "m (x mg)",
        ),
    )
    # the samples against the recomputation
    with np.errstate(invalid="ignore"):
        zerr = np.linalg.norm(S["zmp"] - E.zmp, axis=1)
    _add(
        checks,
        CheckResult.from_series(
            prefix + "zmp_error", zerr, t, STANDARD.zmp_error_max, "mm", "max", MM
        ),
    )
    cerr = np.linalg.norm(S["com"] - E.com, axis=1)
    _add(
        checks,
        CheckResult.from_series(
            prefix + "com_error", cerr, t, STANDARD.com_error_max, "mm", "max", MM
        ),
    )
    terr = (np.abs(S["joint_torque"] - E.tau) / lim.effort).max(1)
    _add(
        checks,
        CheckResult.from_series(
            prefix + "torque_error", terr, t, STANDARD.torque_error_max, "x limit"
        ),
    )
    return checks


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
        _add(checks, CheckResult.from_series(name, np.array(rows[k]), t, lim, unit))
    return checks
