"""The samples checked as data: finite, a valid time grid, unit quaternions, agreeing with the
recomputation (ZMP, CoM, torques, the contact wrenches summing to the ground wrench) and with
their own finite differences.

Each check takes a :class:`~.grid.Grid` and the thresholds and returns its result rows (see
:mod:`.physical`). On the verifier's dense grid these are a self-check of ``sample_at``. The
finite differences are phase-wise 5-point ones (within 2 % of the largest value + 1e-3, plus the
truncation estimate |FD5 - FD3|; only on grids with steps <= ``fd_max_step``).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..model.robot import Side
from ..motion.primitive import quaternion_matrices
from .grid import Grid
from .report import CheckResult
from .standard import MM, Standard

__all__ = [
    "fd",
    "fd_angular_velocity",
    "fd_check",
    "finite",
    "finite_differences",
    "quaternion_norm",
    "sample_errors",
    "stencils",
    "time_grid",
    "time_span",
    "wrench_balance",
]

Rows = list[CheckResult | None]


def finite(g: Grid, std: Standard) -> Rows:
    """Count the non-finite values in the samples and in the recomputation.

    Must be 0: a NaN would otherwise read as "not applicable" in the other checks.
    """
    E = g.E
    arrays = [np.asarray(v, float) for v in g.S.values() if isinstance(v, np.ndarray)]
    arrays += [E.W, E.com, E.tau, E.vertices[Side.LEFT], E.vertices[Side.RIGHT]]
    bad = sum(int(np.count_nonzero(~np.isfinite(a))) for a in arrays)
    return [CheckResult("finite", float(bad), 0.0, bad == 0, "values", None)]


def _increasing(t: np.ndarray, std: Standard) -> bool:
    return t.size < 2 or bool(np.all(np.diff(t) > std.time_step_min))


def time_grid(g: Grid, std: Standard) -> Rows:
    """The sample times increase."""
    t = g.t
    if t.size < 2:
        return []
    steps = np.diff(t)
    return [CheckResult.from_series("time_grid", steps, t[1:], std.time_step_min, "s", "min")]


def time_span(g: Grid, std: Standard) -> Rows:
    """The samples span the primitive: first at 0, last at its duration."""
    t = g.t
    span = np.array([abs(t[0]), abs(t[-1] - g.prim.duration)])
    return [
        CheckResult.from_series(
            "time_span", span, np.array([t[0], t[-1]]), std.time_span_error_max, "s"
        )
    ]


def quaternion_norm(g: Grid, std: Standard) -> Rows:
    """Unit base quaternions."""
    err = np.abs(g.E.quat_norm - 1.0)
    return [
        CheckResult.from_series("quaternion_norm", err, g.t, std.quaternion_norm_error_max, "-")
    ]


def sample_errors(g: Grid, std: Standard) -> Rows:
    """The samples' ZMP, CoM and torques (where they have them) against the recomputation."""
    S, E, t = g.S, g.E, g.t
    out: Rows = []
    if "zmp" in S:
        err = np.linalg.norm(np.asarray(S["zmp"], float) - E.zmp, axis=1)
        err = np.where(np.isfinite(err), err, np.inf)
        out.append(CheckResult.from_series("zmp_error", err, t, std.zmp_error_max, "mm", scale=MM))
    if "com" in S:
        err = np.linalg.norm(np.asarray(S["com"], float) - E.com, axis=1)
        out.append(CheckResult.from_series("com_error", err, t, std.com_error_max, "mm", scale=MM))
    if "joint_torque" in S and E.has_wrenches:
        rel = np.abs(np.asarray(S["joint_torque"], float) - E.tau) / g.biped.limits.effort
        out.append(
            CheckResult.from_columns(
                "torque_error", rel, g.biped.joint_names, t, std.torque_error_max, "x limit"
            )
        )
    return out


def wrench_balance(g: Grid, std: Standard) -> Rows:
    """The two contact wrenches sum to the ground wrench the motion needs."""
    res = g.E.W_residual
    rf = np.linalg.norm(res[:, :3], axis=1) / g.mg
    rm = np.linalg.norm(res[:, 3:], axis=1) / g.mg
    return [
        CheckResult.from_series(
            "wrench_balance_force", rf, g.t, std.wrench_force_error_max, "x mg"
        ),
        CheckResult.from_series(
            "wrench_balance_moment", rm, g.t, std.wrench_moment_error_max, "mm", scale=MM
        ),
    ]


def finite_differences(g: Grid, std: Standard) -> Rows:
    """Base and joint velocities and accelerations against the finite differences of the
    positions and velocities, on the primitive's phase-wise stencils.
    """
    t, E, names = g.t, g.E, g.biped.joint_names
    if not (t.size >= 3 and _increasing(t, std) and float(np.max(np.diff(t))) <= std.fd_max_step):
        return []
    st5 = stencils(t, g.prim.phase_times, std.fd_points)
    st3 = stencils(t, g.prim.phase_times, 3)

    def both(y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return fd(y, st5), fd(y, st3)

    fd_w = tuple(fd_angular_velocity(E.base_quaternion, [st5, st3]))
    P, V, W = E.base_position, E.base_linear_velocity, E.base_angular_velocity
    A, Wd = E.base_linear_acceleration, E.base_angular_acceleration
    return [
        fd_check("base_linear_velocity", V, both(P), t, "m/s", std),
        fd_check("base_angular_velocity", W, fd_w, t, "rad/s", std),
        fd_check("base_linear_acceleration", A, both(V), t, "m/s^2", std),
        fd_check("base_angular_acceleration", Wd, both(W), t, "rad/s^2", std),
        fd_check("joint_velocity_fd", E.vj, both(E.qj), t, "rad/s", std, names),
        fd_check("joint_acceleration_fd", E.aj, both(E.vj), t, "rad/s^2", std, names),
    ]


# -- finite differences ---------------------------------------------------------------------------
def stencils(t: np.ndarray, phase_times: np.ndarray, k: int = 5) -> tuple[np.ndarray, np.ndarray]:
    """Pick ``k`` neighbouring samples per sample, all inside one phase, and their weights.

    The polynomial pieces are smooth, but the jerk jumps across a phase boundary; a sample near
    a boundary uses an off-centre stencil. Returns the indices (N x k) and the weights (N x k) of
    the derivative at each sample of the polynomial through its stencil.
    """
    N = t.size
    k = min(k, N)
    eps = 1e-9 * max(1.0, float(phase_times[-1]))
    idx = np.zeros((N, k), int)
    done = np.zeros(N, bool)
    centred = np.zeros(N, bool)
    h = k // 2
    for p in range(len(phase_times) - 1):
        seg = np.flatnonzero((t >= phase_times[p] - eps) & (t <= phase_times[p + 1] + eps))
        if seg.size < k:
            continue
        j = np.arange(seg.size)
        free = ~centred[seg]  # a sample centred in the phase before keeps that stencil
        j0 = np.clip(j - h, 0, seg.size - k)
        idx[seg[free]] = seg[j0[free, None] + np.arange(k)]
        done[seg[free]] = True
        centred[seg[free]] = ((h <= j) & (j < seg.size - h))[free]
    rest = np.flatnonzero(~done)  # phases with fewer than k samples: ignore the boundaries
    idx[rest] = np.clip(rest - h, 0, N - k)[:, None] + np.arange(k)
    X = t[idx]  # N x k nodes
    x = t[:, None]
    w = np.zeros((N, k))
    for j in range(k):
        den = np.ones(N)
        for m in range(k):
            if m != j:
                den *= X[:, j] - X[:, m]
        num = np.zeros(N)
        for skip in range(k):
            if skip == j:
                continue
            term = np.ones(N)
            for m in range(k):
                if m not in (j, skip):
                    term *= x[:, 0] - X[:, m]
            num += term
        w[:, j] = num / den
    return idx, w


def fd(y: np.ndarray, st: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """Finite-difference time derivative along axis 0 on the phase-wise stencils ``st``."""
    idx, w = st
    return np.einsum("nk,nk...->n...", w, y[idx])


def fd_angular_velocity(
    quat: np.ndarray, stencils: list[tuple[np.ndarray, np.ndarray]]
) -> list[np.ndarray]:
    """World angular velocity from unit quaternions (x y z w) by finite differences.

    Differentiates the rotation vectors ``log(R_k R_i^T)`` of each stencil around each sample;
    the stencils share the logarithm of each pair of samples.
    """
    N = len(quat)
    # row by row: the norm of one vector (a dot product) rounds unlike norm(axis=1), and these
    # differences of nearby rotations are sensitive to the last bit
    norms = np.array([np.linalg.norm(q) for q in quat])
    Rs = quaternion_matrices(quat / norms[:, None])
    keys = [np.arange(N)[:, None] * N + idx for idx, _ in stencils]  # pair (i, k): i N + k
    pairs, inverse = np.unique(np.concatenate([k.ravel() for k in keys]), return_inverse=True)
    rel = np.matmul(Rs[pairs % N], np.swapaxes(Rs[pairs // N], 1, 2))
    logs = np.array([pin.log3(r) for r in rel]).reshape(-1, 3)
    out, start = [], 0
    for k, (idx, w) in zip(keys, stencils, strict=True):
        r = logs[inverse[start : start + k.size]].reshape(N, idx.shape[1], 3)
        out.append(np.matmul(w[:, None, :], r)[:, 0])
        start += k.size
    return out


def fd_check(
    name: str,
    data: np.ndarray,
    fds: tuple[np.ndarray, np.ndarray],
    t: np.ndarray,
    unit: str,
    std: Standard,
    names: list[str] | None = None,
) -> CheckResult | None:
    """Compare data with the 5-point finite difference of its integral, beyond truncation.

    ``fds`` are the 5-point and 3-point differences; their disagreement estimates the truncation
    error (of the 3-point one, so generously of the 5-point one) and is allowed on top of the
    tolerance, 2 % of the largest value + 1e-3. Vectors (N x 3): norms; joints (N x n): each.
    """
    fd5, fd3 = fds
    if names is None:
        err = np.linalg.norm(data - fd5, axis=1) - np.linalg.norm(fd5 - fd3, axis=1)
        scale = float(np.max(np.linalg.norm(data, axis=1)))
        return CheckResult.from_series(
            name, err, t, std.fd_relative * scale + std.fd_absolute, unit
        )
    err = np.abs(data - fd5) - np.abs(fd5 - fd3)
    lim = std.fd_relative * float(np.abs(data).max()) + std.fd_absolute
    return CheckResult.from_columns(name, err, names, t, lim, unit)
