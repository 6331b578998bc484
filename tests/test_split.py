"""The double-support split between the feet (``split_ground_wrench``) against closed forms: a
sagittal two-foot case where the torque bound fixes the other foot's load.

Two soles 0.2 m x 0.1 m, the stance one centred at the origin and the other at x = 0.3 m, carry
the weight 400 N with its centre of pressure at x = 0.15 m. The stance sole's centre of pressure
is at most 0.1 m, so the other foot carries at least ``Fz (0.4 - 0.1) = 400 * (0.15 - 0.1)``,
i.e. 66.7 N (its centre of pressure at its front edge, 0.4 m). One joint's torque is the other
foot's load [N m per N], bounded by ``bound``.
"""

import numpy as np
import pytest

from wpsynth.model.nnls import nnls_residuals
from wpsynth.motion.primitive import edge_wrenches, pyramid_edges, split_ground_wrench

MU, WEIGHT = 0.7, 400.0
HALF = np.array([[0.1, 0.05], [-0.1, 0.05], [-0.1, -0.05], [0.1, -0.05]])
STANCE = np.column_stack([HALF, np.zeros(4)])
OTHER = STANCE + np.array([0.3, 0.0, 0.0])
#: the weight with its centre of pressure at x = 0.15 m (moment about the origin)
W = np.array([[0.0, 0.0, WEIGHT, 0.0, -0.15 * WEIGHT, 0.0]])
LEAST = WEIGHT * (0.15 - 0.1) / (0.4 - 0.1)  # the other foot's least load [N]


def torques(bound: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One joint whose torque is the other foot's vertical force, a second one unloaded."""
    B = np.zeros((1, 2, 6))
    B[0, 0, 2] = 1.0
    return np.zeros((1, 2)), B, np.array([bound, 1e3])


def stance_residual(W_other: np.ndarray) -> float:
    """How far the stance foot's remainder is from its pyramids (x mg, NNLS)."""
    A = edge_wrenches(STANCE, pyramid_edges(MU))
    scale = np.array([1, 1, 1, 10, 10, 10.0])
    res = nnls_residuals(np.broadcast_to(scale[:, None] * A, (1, *A.shape)),
                         scale * (W - W_other) / WEIGHT)  # fmt: skip
    return float(res[0])


def other_residual(W_other: np.ndarray) -> float:
    A = edge_wrenches(OTHER, pyramid_edges(MU))
    scale = np.array([1, 1, 1, 10, 10, 10.0])
    return float(nnls_residuals(np.broadcast_to(scale[:, None] * A, (1, *A.shape)),
                                scale * W_other / WEIGHT)[0])  # fmt: skip


def test_the_nearest_split_when_the_torques_allow_it():
    f = np.full((1, 4, 3), 0.0)
    f[0, :, 2] = 50.0  # 200 N, centred on the other sole
    free = split_ground_wrench(W, STANCE, OTHER, f, MU, WEIGHT)
    held = split_ground_wrench(W, STANCE, OTHER, f, MU, WEIGHT, torques(250.0))
    # the NLP's own split is feasible: both return it
    np.testing.assert_allclose(free[0, 2], 200.0, atol=1e-6)
    np.testing.assert_allclose(held, free, atol=1e-9)


def test_the_torque_bound_moves_load_to_the_stance_foot():
    f = np.full((1, 4, 3), 0.0)
    f[0, :, 2] = 50.0
    held = split_ground_wrench(W, STANCE, OTHER, f, MU, WEIGHT, torques(150.0))
    assert held[0, 2] <= 150.0 * (1 + 1e-6)
    assert held[0, 2] >= LEAST - 1e-6
    assert stance_residual(held) < 1e-7
    assert other_residual(held) < 1e-7


@pytest.mark.parametrize("bound", [50.0, 10.0])
def test_an_unreachable_bound_gives_the_least_overloaded_split(bound):
    f = np.full((1, 4, 3), 0.0)
    f[0, :, 2] = 50.0
    held = split_ground_wrench(W, STANCE, OTHER, f, MU, WEIGHT, torques(bound))
    np.testing.assert_allclose(held[0, 2], LEAST, rtol=1e-6)
    assert stance_residual(held) < 1e-7


def test_a_wrench_no_split_reproduces_keeps_the_nearest_one():
    W_out = W.copy()
    W_out[0, 4] = -0.6 * WEIGHT  # centre of pressure at 0.6 m: beyond both soles
    f = np.zeros((1, 4, 3))
    free = split_ground_wrench(W_out, STANCE, OTHER, f, MU, WEIGHT)
    held = split_ground_wrench(W_out, STANCE, OTHER, f, MU, WEIGHT, torques(1.0))
    np.testing.assert_allclose(held, free)
