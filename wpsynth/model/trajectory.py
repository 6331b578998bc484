"""Piecewise polynomial trajectories in the Bernstein (Bezier) basis.

A joint angle is a polynomial per phase (report eq. 4.6). We use the Bernstein basis of the same
polynomial space: it is well conditioned on [0, 1], its end coefficients are the end values (and
differences of the first/last three give the end derivatives, so continuity at phase boundaries is
linear in the coefficients), and a Bezier curve lies in the convex hull of its coefficients, so
bounds on the coefficients bound the polynomial at *every* instant, not just at samples.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import comb

import numpy as np


def bernstein_matrix(degree: int, s: np.ndarray, derivative: int = 0) -> np.ndarray:
    """Matrix B (len(s) x degree+1) with ``p(s) = B @ c`` (or its ``derivative``-th s-derivative).

    ``s`` in [0, 1] is the normalised phase time.
    """
    s = np.atleast_1d(np.asarray(s, dtype=float))
    d = degree
    if derivative > d:
        return np.zeros((s.size, d + 1))
    # derivative of a Bernstein polynomial: d!/(d-r)! * forward differences of the coefficients
    m = d - derivative
    base = np.stack([comb(m, k) * s**k * (1 - s) ** (m - k) for k in range(m + 1)], axis=1)
    D = np.eye(d + 1)
    for _ in range(derivative):
        D = D[1:] - D[:-1]
    scale = float(np.prod(np.arange(d - derivative + 1, d + 1))) if derivative else 1.0
    return scale * base @ D


def derivative_coefficients(degree: int, order: int = 1) -> np.ndarray:
    """Matrix mapping Bernstein coefficients (degree d) to those of the ``order``-th s-derivative
    (degree d - order), including the factor d!/(d-order)!.
    """
    D = np.eye(degree + 1)
    scale = 1.0
    for r in range(order):
        D = D[1:] - D[:-1]
        scale *= degree - r
    return scale * D


def elevate_degree(C: np.ndarray, degree: int) -> np.ndarray:
    """Bezier coefficients ``C`` ((d + 1) x n) of the same polynomial in degree ``degree`` >= d
    (exact: ``c'_i = i / (k + 1) c_{i-1} + (1 - i / (k + 1)) c_i``, one degree k -> k + 1 at a
    time).
    """
    C = np.asarray(C, float)
    if degree < C.shape[0] - 1:
        raise ValueError(f"cannot lower the degree {C.shape[0] - 1} to {degree}")
    while C.shape[0] - 1 < degree:
        k = C.shape[0] - 1
        a = (np.arange(1, k + 1) / (k + 1))[:, None]
        C = np.vstack([C[:1], a * C[:-1] + (1.0 - a) * C[1:], C[-1:]])
    return C


@dataclass(frozen=True)
class PiecewiseBezier:
    """A vector-valued piecewise polynomial over consecutive phases.

    Attributes
    ----------
    phase_times: Phase boundary times [s], length P+1, starting at 0.
    coefficients: List of P arrays (degree_p + 1, dim) of Bernstein coefficients.
    """

    phase_times: np.ndarray
    coefficients: tuple[np.ndarray, ...]

    @property
    def duration(self) -> float:
        """Total duration [s]."""
        return float(self.phase_times[-1])

    @property
    def dim(self) -> int:
        """Number of components."""
        return int(self.coefficients[0].shape[1])

    def phase_of(self, t: np.ndarray) -> np.ndarray:
        """Index of the phase containing each time (the last phase includes its end)."""
        t = np.asarray(t, dtype=float)
        idx = np.searchsorted(self.phase_times, t, side="right") - 1
        return np.clip(idx, 0, len(self.coefficients) - 1)

    def evaluate(self, t: np.ndarray, derivative: int = 0) -> np.ndarray:
        """Values (len(t) x dim) of the ``derivative``-th time derivative at times ``t`` [s]."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.zeros((t.size, self.dim))
        ph = self.phase_of(t)
        for p, C in enumerate(self.coefficients):
            mask = ph == p
            if not mask.any():
                continue
            t0, t1 = self.phase_times[p], self.phase_times[p + 1]
            T = t1 - t0
            s = np.clip((t[mask] - t0) / T, 0.0, 1.0)
            B = bernstein_matrix(C.shape[0] - 1, s, derivative)
            out[mask] = (B @ C) / T**derivative
        return out


@dataclass(frozen=True)
class QuinticSegment:
    """Fifth-order polynomial ``x(t) = sum_i c_i (t - t0)^i`` on [t0, t1] (report §5.2.2 fn. n).

    Attributes
    ----------
    t0, t1: Start and end time [s].
    coefficients: (6, dim) monomial coefficients in ``tau = t - t0``.
    """

    t0: float
    t1: float
    coefficients: np.ndarray

    @classmethod
    def from_boundary(cls, t0, t1, x0, v0, a0, x1, v1, a1) -> QuinticSegment:
        """The quintic with position, velocity and acceleration given at both ends."""
        x0, v0, a0, x1, v1, a1 = (
            np.atleast_1d(np.asarray(z, float)) for z in (x0, v0, a0, x1, v1, a1)
        )
        T = float(t1 - t0)
        h = x1 - x0
        c3 = (20 * h - (8 * v1 + 12 * v0) * T - (3 * a0 - a1) * T**2) / (2 * T**3)
        c4 = (-30 * h + (14 * v1 + 16 * v0) * T + (3 * a0 - 2 * a1) * T**2) / (2 * T**4)
        c5 = (12 * h - 6 * (v1 + v0) * T + (a1 - a0) * T**2) / (2 * T**5)
        return cls(float(t0), float(t1), np.vstack([x0, v0, a0 / 2, c3, c4, c5]))

    @classmethod
    def rest_to_rest(cls, t0, t1, x0, x1) -> QuinticSegment:
        """From ``x0`` at rest at ``t0`` to ``x1`` at rest at ``t1``."""
        z = np.zeros_like(np.atleast_1d(np.asarray(x0, float)))
        return cls.from_boundary(t0, t1, x0, z, z, x1, z, z)

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at ``t`` (clamped to [t0, t1])."""
        tau = float(np.clip(t, self.t0, self.t1)) - self.t0
        c = self.coefficients
        p = np.array([tau**i for i in range(6)])
        dp = np.array([i * tau ** (i - 1) if i else 0.0 for i in range(6)])
        ddp = np.array([i * (i - 1) * tau ** (i - 2) if i > 1 else 0.0 for i in range(6)])
        return p @ c, dp @ c, ddp @ c

    def positions(self, t: np.ndarray) -> np.ndarray:
        """Positions (len(t) x dim) at the times ``t`` (not clamped)."""
        tau = np.asarray(t, float)[:, None] - self.t0
        return (tau ** np.arange(6)) @ self.coefficients
