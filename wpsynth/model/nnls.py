"""Non-negative least squares for sequences of small, similar problems.

``min_{x >= 0} |A x - b|`` by Lawson-Hanson (:func:`nnls`) with a warm start from a passive set;
:func:`nnls_residuals` runs it along a sequence of problems (the samples of a trajectory), each one
warm-started from the one before, and solves together the runs of problems that one passive set
already solves. Used for contact-wrench feasibility: the verifier's wrench cones and the
double-support split of :func:`wpsynth.motion.primitive.split_ground_wrench`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["nnls", "nnls_residuals", "run_length"]


def nnls(
    A: np.ndarray, b: np.ndarray, passive0: np.ndarray | None = None, max_iter: int = 300
) -> tuple[float, np.ndarray]:
    """Solve ``min_{x >= 0} |A x - b|`` (Lawson-Hanson); return the residual and passive set.

    ``passive0`` (e.g. the previous sample's passive set) warm-starts the active-set iterations.
    """
    n = A.shape[1]
    x = np.zeros(n)
    passive = np.zeros(n, bool)
    if passive0 is not None and passive0.any():
        z = np.zeros(n)
        z[passive0] = np.linalg.lstsq(A[:, passive0], b, rcond=None)[0]
        if z[passive0].min() > 0.0:
            x, passive = z, passive0.copy()
    tol = 1e-12 * max(1.0, float(np.abs(A).max()) * n)
    w = A.T @ (b - A @ x)
    it = 0
    while (~passive).any() and w[~passive].max() > tol and it < max_iter:
        it += 1
        j = int(np.argmax(np.where(passive, -np.inf, w)))
        passive[j] = True
        while True:
            it += 1
            z = np.zeros(n)
            z[passive] = np.linalg.lstsq(A[:, passive], b, rcond=None)[0]
            if z[passive].min() > 0.0 or it >= max_iter:
                break
            neg = passive & (z <= 0.0)
            alpha = float(np.min(x[neg] / (x[neg] - z[neg])))
            x = x + alpha * (z - x)
            passive &= x > 1e-15
        x = z
        w = A.T @ (b - A @ x)
    return float(np.linalg.norm(A @ x - b)), passive


def _warm_start(
    A: np.ndarray, b: np.ndarray, tol: np.ndarray, passive: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The warm start of :func:`nnls` from ``passive`` on a stack of problems (n x r x c, n x r;
    ``tol``: :func:`nnls`'s tolerance of each).

    Returns whether it ends there (positive least-squares solution on the passive set, no
    improving direction outside it: :func:`nnls` would return that passive set) and the
    residual it then returns.
    """
    n, r, _ = A.shape
    Ap = A[:, :, passive]
    p = Ap.shape[2]
    if p > r:  # more passive columns than rows: not a passive set of nnls
        return np.zeros(n, bool), np.full(n, np.nan)
    ok = np.ones(n, bool)
    try:
        if p < r:
            raise np.linalg.LinAlgError
        z = np.linalg.solve(Ap, b[:, :, None])[:, :, 0]
    except np.linalg.LinAlgError:  # overdetermined or singular: QR, singular ones left to nnls
        Qm, Rm = np.linalg.qr(Ap)
        dR = np.abs(np.diagonal(Rm, axis1=1, axis2=2))
        ok = dR.min(axis=1) > 1e-10 * dR.max(axis=1)
        Rm[~ok] = np.eye(p)
        z = np.linalg.solve(Rm, np.matmul(np.swapaxes(Qm, 1, 2), b[:, :, None]))[:, :, 0]
    res = b - np.matmul(Ap, z[:, :, None])[:, :, 0]
    ok &= z.min(axis=1) > 0.0
    if not passive.all():
        w = np.einsum("nrc,nr->nc", A, res)
        ok &= w[:, ~passive].max(axis=1) <= tol
    return ok, np.linalg.norm(res, axis=1)


def run_length(holds: Callable[[int, int], np.ndarray], i: int, n: int) -> int:
    """Number of consecutive samples from ``i`` (< ``n``) for which ``holds(a, b)`` (a boolean
    array over samples a..b-1) is true, asked in doubling windows (runs are long, mostly).
    """
    j, w = i, 32
    while j < n:
        ok = holds(j, min(n, j + w))
        if not ok.all():
            return j - i + int(np.argmin(ok))
        j += ok.size
        w *= 2
    return j - i


def nnls_residuals(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Residuals of ``min_{x >= 0} |A[i] x - b[i]|`` over a sequence of problems (n x r x c,
    n x r), each one warm-started from the passive set of the one before, as :func:`nnls`.

    Runs of problems that the current passive set already solves are solved together
    (:func:`_warm_start`); :func:`nnls` takes the first one of each run where it changes.
    """
    n, _, c = A.shape
    res = np.full(n, np.nan)
    tol = 1e-12 * np.maximum(1.0, np.abs(A).max(axis=(1, 2)) * c)
    passive: np.ndarray | None = None
    i = 0
    while i < n:
        if passive is not None and passive.any():

            def holds(j: int, k: int, passive: np.ndarray = passive) -> np.ndarray:
                ok, res[j:k] = _warm_start(A[j:k], b[j:k], tol[j:k], passive)
                return ok

            i += run_length(holds, i, n)
            if i == n:
                break
        res[i], passive = nnls(A[i], b[i], passive)
        i += 1
    return res
