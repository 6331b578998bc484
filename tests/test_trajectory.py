"""Tests of wpsynth.model.trajectory: the Bernstein basis and piecewise Bezier trajectories."""

from __future__ import annotations

from math import comb

import numpy as np
import pytest
from numpy.polynomial import Polynomial as P

from wpsynth.model.trajectory import PiecewiseBezier, bernstein_matrix, derivative_coefficients

DEGREES = range(0, 9)
S_DENSE = np.linspace(0.0, 1.0, 201)


def _monomial_bernstein(d: int, k: int) -> P:
    """B_{k,d}(s) = C(d, k) s^k (1 - s)^(d - k), expanded in the monomial basis."""
    return comb(d, k) * P([0.0, 1.0]) ** k * P([1.0, -1.0]) ** (d - k)


@pytest.mark.parametrize("degree", DEGREES)
@pytest.mark.parametrize("derivative", [0, 1, 2, 3])
def test_bernstein_matches_monomial_form(degree: int, derivative: int) -> None:
    B = bernstein_matrix(degree, S_DENSE, derivative)
    assert B.shape == (S_DENSE.size, degree + 1), f"{degree=} {derivative=} {B.shape=}"
    ref = np.stack(
        [_monomial_bernstein(degree, k).deriv(derivative)(S_DENSE) for k in range(degree + 1)],
        axis=1,
    )
    err = np.max(np.abs(B - ref)) / max(1.0, np.max(np.abs(ref)))
    assert err < 1e-12, f"{degree=} {derivative=} quantity='basis' {err=}"


@pytest.mark.parametrize("degree", [1, 3, 5, 7])
@pytest.mark.parametrize("derivative", [0, 1, 2])
def test_bernstein_derivative_by_finite_differences(degree: int, derivative: int) -> None:
    h = 1e-6
    s = np.linspace(0.05, 0.95, 37)
    fd = bernstein_matrix(degree, s + h, derivative) - bernstein_matrix(degree, s - h, derivative)
    fd /= 2 * h
    exact = bernstein_matrix(degree, s, derivative + 1)
    err = np.max(np.abs(fd - exact)) / max(1.0, np.max(np.abs(exact)))
    assert err < 1e-6, f"{degree=} derivative={derivative + 1} quantity='fd' {err=}"


@pytest.mark.parametrize("degree", DEGREES)
def test_bernstein_higher_derivatives_vanish(degree: int) -> None:
    for r in range(degree + 1, degree + 3):
        B = bernstein_matrix(degree, S_DENSE, r)
        assert B.shape == (S_DENSE.size, degree + 1) and not B.any(), f"{degree=} {r=}"


@pytest.mark.parametrize("degree", DEGREES)
def test_partition_of_unity(degree: int) -> None:
    err = np.max(np.abs(bernstein_matrix(degree, S_DENSE).sum(axis=1) - 1.0))
    assert err < 1e-13, f"{degree=} quantity='sum of basis' {err=}"
    assert np.all(bernstein_matrix(degree, S_DENSE) >= 0.0), f"{degree=} negative basis value"
    for r in (1, 2, 3):
        err = np.max(np.abs(bernstein_matrix(degree, S_DENSE, r).sum(axis=1)))
        assert err < 1e-9, f"{degree=} derivative={r} quantity='sum of derivatives' {err=}"


@pytest.mark.parametrize("degree", [1, 2, 3, 5, 8])
def test_end_values_and_end_derivatives(degree: int) -> None:
    rng = np.random.default_rng(degree)
    c = rng.normal(size=degree + 1)
    d = degree
    ends = {
        (0, 0.0): c[0],
        (0, 1.0): c[-1],
        (1, 0.0): d * (c[1] - c[0]),
        (1, 1.0): d * (c[-1] - c[-2]),
    }
    if d >= 2:
        ends[(2, 0.0)] = d * (d - 1) * (c[2] - 2 * c[1] + c[0])
        ends[(2, 1.0)] = d * (d - 1) * (c[-1] - 2 * c[-2] + c[-3])
    for (r, s), ref in ends.items():
        val = float((bernstein_matrix(degree, np.array([s]), r) @ c)[0])
        assert abs(val - ref) < 1e-12 * max(1.0, abs(ref)), f"{degree=} {r=} {s=} {val=} {ref=}"
    # only the end coefficient matters at the ends
    B0, B1 = bernstein_matrix(degree, 0.0), bernstein_matrix(degree, 1.0)
    assert np.array_equal(B0[0], np.eye(d + 1)[0]) and np.array_equal(B1[0], np.eye(d + 1)[-1])


@pytest.mark.parametrize("degree", [2, 4, 6, 9])
def test_convex_hull_property(degree: int) -> None:
    rng = np.random.default_rng(100 + degree)
    s = np.linspace(0.0, 1.0, 2001)
    B = bernstein_matrix(degree, s)
    for _ in range(50):
        c = rng.normal(size=(degree + 1, 3)) * rng.uniform(0.1, 10.0)
        vals = B @ c
        lo, hi = c.min(axis=0), c.max(axis=0)
        tol = 1e-12 * max(1.0, float(np.max(np.abs(c))))
        below = float(np.max(lo - vals))
        above = float(np.max(vals - hi))
        assert below <= tol and above <= tol, f"{degree=} {below=} {above=}"


@pytest.mark.parametrize("degree", [3, 5, 7])
@pytest.mark.parametrize("order", [1, 2, 3])
def test_derivative_coefficients(degree: int, order: int) -> None:
    rng = np.random.default_rng(degree * 10 + order)
    c = rng.normal(size=degree + 1)
    direct = bernstein_matrix(degree, S_DENSE, order) @ c
    via = bernstein_matrix(degree - order, S_DENSE) @ (derivative_coefficients(degree, order) @ c)
    err = np.max(np.abs(direct - via)) / max(1.0, np.max(np.abs(direct)))
    assert err < 1e-12, f"{degree=} {order=} {err=}"


# ---------------------------------------------------------------------------------------------
# PiecewiseBezier
# ---------------------------------------------------------------------------------------------
def _c2_coefficients(
    degrees: list[int], durations: list[float], dim: int, rng: np.random.Generator
) -> list[np.ndarray]:
    """Random Bernstein coefficients, C2 across the phase boundaries by construction."""
    out = [rng.normal(size=(degrees[0] + 1, dim))]
    for p in range(1, len(degrees)):
        A, dA, TA = out[-1], degrees[p - 1], durations[p - 1]
        dB, TB = degrees[p], durations[p]
        C = rng.normal(size=(dB + 1, dim))
        val = A[-1]
        vel = dA * (A[-1] - A[-2]) / TA
        acc = dA * (dA - 1) * (A[-1] - 2 * A[-2] + A[-3]) / TA**2
        C[0] = val
        C[1] = C[0] + vel * TB / dB
        C[2] = 2 * C[1] - C[0] + acc * TB**2 / (dB * (dB - 1))
        out.append(C)
    return out


@pytest.fixture(scope="module")
def c2_traj() -> PiecewiseBezier:
    rng = np.random.default_rng(42)
    degrees, durations = [5, 7, 6, 5], [0.3, 0.45, 0.2, 0.6]
    coeffs = _c2_coefficients(degrees, durations, dim=4, rng=rng)
    times = np.concatenate([[0.0], np.cumsum(durations)])
    return PiecewiseBezier(phase_times=times, coefficients=tuple(coeffs))


def test_piecewise_basic_properties(c2_traj: PiecewiseBezier) -> None:
    assert c2_traj.dim == 4
    assert c2_traj.duration == pytest.approx(1.55, abs=1e-15)
    t = c2_traj.phase_times
    # boundaries belong to the following phase, the final time to the last phase
    assert c2_traj.phase_of(t).tolist() == [0, 1, 2, 3, 3]
    assert c2_traj.phase_of(t[1:-1] - 1e-12).tolist() == [0, 1, 2]
    assert c2_traj.evaluate(np.linspace(0, c2_traj.duration, 7)).shape == (7, 4)


@pytest.mark.slow
def test_piecewise_matches_per_phase_monomial_form(c2_traj: PiecewiseBezier) -> None:
    """evaluate() = sum_k c_k B_{k,d}((t - t0) / T), time derivatives by the chain rule."""
    rng = np.random.default_rng(1)
    t = np.sort(rng.uniform(0.0, c2_traj.duration, 300))
    for r in range(4):
        got = c2_traj.evaluate(t, derivative=r)
        ph = np.searchsorted(c2_traj.phase_times, t, side="right") - 1
        ref = np.zeros_like(got)
        for i, (ti, p) in enumerate(zip(t, ph, strict=True)):
            C = c2_traj.coefficients[p]
            d = C.shape[0] - 1
            t0, T = c2_traj.phase_times[p], c2_traj.phase_times[p + 1] - c2_traj.phase_times[p]
            s = (ti - t0) / T
            basis = np.array([_monomial_bernstein(d, k).deriv(r)(s) for k in range(d + 1)])
            ref[i] = basis @ C / T**r
        err = np.max(np.abs(got - ref)) / max(1.0, np.max(np.abs(ref)))
        assert err < 1e-11, f"derivative={r} quantity='evaluate vs monomial' {err=}"


def test_piecewise_c2_continuity(c2_traj: PiecewiseBezier) -> None:
    eps = 1e-9
    for k, tb in enumerate(c2_traj.phase_times[1:-1], start=1):
        for r in range(3):
            left = c2_traj.evaluate(np.array([tb - eps]), r)[0]
            right = c2_traj.evaluate(np.array([tb + eps]), r)[0]
            at = c2_traj.evaluate(np.array([tb]), r)[0]
            scale = max(1.0, np.max(np.abs(at)))
            jump = np.max(np.abs(right - left)) / scale
            assert jump < 1e-5, f"boundary={k} derivative={r} {jump=}"
            # the value at the boundary (from the next phase) equals the previous phase's end
            C = c2_traj.coefficients[k - 1]
            T = c2_traj.phase_times[k] - c2_traj.phase_times[k - 1]
            end_prev = (bernstein_matrix(C.shape[0] - 1, 1.0, r) @ C)[0] / T**r
            err = np.max(np.abs(end_prev - at)) / scale
            assert err < 1e-10, f"boundary={k} derivative={r} quantity='end vs start' {err=}"
        # the third derivative of random C2 coefficients jumps: the test does see jumps
        j3 = np.max(
            np.abs(
                c2_traj.evaluate(np.array([tb + eps]), 3)
                - c2_traj.evaluate(np.array([tb - eps]), 3)
            )
        )
        assert j3 > 1e-3, f"boundary={k} third derivative unexpectedly continuous ({j3=})"


def test_piecewise_derivatives_by_finite_differences(c2_traj: PiecewiseBezier) -> None:
    h = 1e-5
    interior = np.linspace(0.01, c2_traj.duration - 0.01, 97)
    interior = interior[np.min(np.abs(interior[:, None] - c2_traj.phase_times), axis=1) > 2 * h]
    for r in range(3):
        fd = (c2_traj.evaluate(interior + h, r) - c2_traj.evaluate(interior - h, r)) / (2 * h)
        exact = c2_traj.evaluate(interior, r + 1)
        err = np.max(np.abs(fd - exact)) / max(1.0, np.max(np.abs(exact)))
        assert err < 1e-6, f"derivative={r + 1} quantity='fd (interior)' {err=}"
    # straddling a boundary, a central difference of a C^k function converges to the
    # (k+1)-th derivative at rate O(h) (one-sided jump of the next derivative): with h -> h/10
    # the error drops ~10x for derivative orders 1, 2; a jump in the value or first derivative
    # would leave an O(1) error
    tb = c2_traj.phase_times[1:-1]
    for r in range(2):
        errs = []
        for hh in (1e-4, 1e-5):
            fd = (c2_traj.evaluate(tb + hh, r) - c2_traj.evaluate(tb - hh, r)) / (2 * hh)
            exact = c2_traj.evaluate(tb, r + 1)
            errs.append(np.max(np.abs(fd - exact)) / max(1.0, np.max(np.abs(exact))))
        assert errs[1] < 1e-3 and errs[1] < 0.2 * errs[0] + 1e-9, (
            f"derivative={r + 1} quantity='fd (boundaries)' {errs=}"
        )


def test_piecewise_end_values_are_end_coefficients() -> None:
    rng = np.random.default_rng(9)
    coeffs = (rng.normal(size=(4, 2)), rng.normal(size=(6, 2)))
    traj = PiecewiseBezier(phase_times=np.array([0.0, 0.5, 1.25]), coefficients=coeffs)
    assert np.allclose(traj.evaluate(0.0)[0], coeffs[0][0], atol=1e-15, rtol=0)
    assert np.allclose(traj.evaluate(1.25)[0], coeffs[1][-1], atol=1e-15, rtol=0)
    assert np.allclose(traj.evaluate(0.5)[0], coeffs[1][0], atol=1e-15, rtol=0)


def test_degree_elevation_keeps_the_polynomial():
    """Elevated Bezier coefficients evaluate to the same polynomial (Bernstein sums computed
    here with binomial coefficients), and lowering is refused."""
    from math import comb

    from wpsynth.model.trajectory import elevate_degree

    rng = np.random.default_rng(5)
    C = rng.normal(size=(7, 3))  # degree 6
    E = elevate_degree(C, 9)
    assert E.shape == (10, 3)
    s = np.linspace(0.0, 1.0, 41)

    def value(K):
        d = K.shape[0] - 1
        B = np.array([[comb(d, i) * x**i * (1 - x) ** (d - i) for i in range(d + 1)] for x in s])
        return B @ K

    np.testing.assert_allclose(value(E), value(C), atol=1e-12)
    np.testing.assert_array_equal(elevate_degree(C, 6), C)
    with pytest.raises(ValueError, match="lower"):
        elevate_degree(C, 5)
