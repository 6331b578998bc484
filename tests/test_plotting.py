"""Tests of wpsynth.replay.plotting on the small TULip step (figures only, no display)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pinocchio as pin
import pytest
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d import Axes3D

from wpsynth.model.robot import Side
from wpsynth.replay.plotting import (
    phase_sample_bounds,
    plot_joints,
    plot_stick,
    plot_zmp,
    save_primitive_figures,
    support_polygons,
)


@pytest.fixture(scope="module")
def step(tulip, tulip_step):
    prim, _ = tulip_step
    return prim, prim.sample(tulip, 0.01)


@pytest.fixture
def closing():
    """Collect figures and free them after the test; none may end up in pyplot's registry."""
    figs: list[Figure] = []
    yield figs.append
    assert plt.get_fignums() == []
    for f in figs:
        f.clear()


def _lines(ax, prefix):
    return [ln for ln in ax.get_lines() if (ln.get_gid() or "").startswith(prefix)]


def _q(samples, i):
    return np.concatenate(
        [samples["base_position"][i], samples["base_quaternion"][i], samples["joint_position"][i]]
    )


def test_phase_sample_bounds_share_boundary_samples():
    t = np.linspace(0.0, 1.2, 121)
    b = phase_sample_bounds(t, np.array([0.0, 0.3, 0.9, 1.2]))
    assert b == [(0, 30), (30, 90), (90, 120)]
    # a boundary between samples: the phase ends on the first sample of the next one
    t = np.linspace(0.0, 1.0, 5)
    assert phase_sample_bounds(t, np.array([0.0, 0.3, 1.0])) == [(0, 2), (2, 4)]


def test_support_polygons(tulip, step):
    prim, _ = step
    polys = support_polygons(prim, tulip)
    assert len(polys) == len(prim.contacts)
    stance_pts = tulip.foot.vertices(prim.stance)
    for c, poly in zip(prim.contacts, polys, strict=True):
        pts = np.vstack([stance_pts, c.other_points[:, :2]]) if len(c.other_points) else stance_pts
        assert np.all(poly.margins(pts) > -1e-12)  # every contact point inside or on it
        # and every polygon vertex is one of the contact points
        d = np.linalg.norm(poly.vertices[:, None, :] - pts[None, :, :], axis=2)
        assert np.all(d.min(axis=1) < 1e-12)
        if c.airborne:
            np.testing.assert_allclose(np.sort(poly.vertices, 0), np.sort(stance_pts, 0))


def test_plot_zmp(tulip, step, closing):
    prim, samples = step
    fig = plot_zmp(prim, tulip, samples)
    closing(fig)
    assert isinstance(fig, Figure)
    assert len(fig.axes) == 3
    top = fig.axes[0]
    segs = [_lines(top, f"zmp:{name}") for name in prim.phase_names]
    assert all(len(s) == 1 for s in segs)
    xy = [np.column_stack(s[0].get_data()) for s in segs]
    path = np.vstack([xy[0]] + [seg[1:] for seg in xy[1:]])
    np.testing.assert_allclose(path, samples["zmp"], atol=0, rtol=0)
    (fcom,) = _lines(top, "fcom")
    np.testing.assert_allclose(np.column_stack(fcom.get_data()), samples["com"][:, :2])
    assert fcom.get_linestyle() == "--"
    # both soles at every phase boundary; the stance sole is the world frame, flat at the origin
    assert len(_lines(top, "sole:")) == 2 * len(prim.phase_times)
    (stance0,) = _lines(top, f"sole:{prim.stance.value}:0")
    v = tulip.foot.vertices(prim.stance)
    np.testing.assert_allclose(np.column_stack(stance0.get_data())[:4], v, atol=1e-9)
    assert prim.name in fig.get_suptitle()
    assert top.get_xlabel().endswith("(forward)") and "[m]" in top.get_ylabel()


def test_plot_joints(tulip, step, closing):
    prim, samples = step
    fig = plot_joints(prim, tulip, samples)
    closing(fig)
    assert isinstance(fig, Figure)
    assert len(fig.axes) == 6  # (angle, velocity, torque) x (left, right)
    ax_q, ax_v = fig.axes[0], fig.axes[2]
    n_leg = tulip.n_joints // 2
    curves = [ln for ln in ax_q.get_lines() if len(ln.get_xdata()) == len(samples["t"])]
    assert len(curves) == n_leg
    np.testing.assert_allclose(
        curves[0].get_ydata(), samples["joint_position"][:, tulip.joint_index("left_hip_yaw")]
    )
    dashed = [ln for ln in ax_q.get_lines() if ln.get_linestyle() == "--"]
    assert len(dashed) == 2 * n_leg  # position limits always drawn
    # velocity limits (8 rad/s) are far outside 1.5x the plotted range: not drawn
    assert not [ln for ln in ax_v.get_lines() if ln.get_linestyle() == "--"]
    fast = dict(samples, joint_velocity=samples["joint_velocity"] * 10.0)
    fig2 = plot_joints(prim, tulip, fast)
    closing(fig2)
    assert [ln for ln in fig2.axes[2].get_lines() if ln.get_linestyle() == "--"]
    assert "[rad]" in ax_q.get_ylabel() and "[rad/s]" in ax_v.get_ylabel()
    assert prim.name in fig.get_suptitle()


def test_plot_stick_matches_pinocchio(tulip, step, closing):
    prim, samples = step
    fig = plot_stick(prim, tulip, samples, n_frames=5)
    closing(fig)
    assert isinstance(fig, Figure)
    assert len(fig.axes) == 2
    side_ax, ax3 = fig.axes
    assert isinstance(ax3, Axes3D)
    for ax in fig.axes:
        assert len(_lines(ax, "left_leg:")) == 5 and len(_lines(ax, "right_leg:")) == 5

    model = tulip.model
    data = model.createData()
    pin.forwardKinematics(model, data, _q(samples, 0))
    for side in Side:
        (l2,) = _lines(side_ax, f"{side.value}_leg:0")
        (l3,) = _lines(ax3, f"{side.value}_leg:0")
        pts2 = np.column_stack(l2.get_data())
        pts3 = np.column_stack(l3.get_data_3d())
        # the leg polyline starts at the floating base and passes through the hip and knee
        np.testing.assert_allclose(pts3[0], data.oMi[1].translation, atol=1e-12)
        for joint in ("hip_pitch", "knee"):
            jid = model.getJointId(f"{side.value}_{joint}")
            p = data.oMi[jid].translation
            k = int(np.argmin(np.linalg.norm(pts3 - p, axis=1)))
            np.testing.assert_allclose(pts3[k], p, atol=1e-12)
            np.testing.assert_allclose(pts2[k], p[[0, 2]], atol=1e-12)
    assert prim.name in fig.get_suptitle()


@pytest.mark.slow
def test_save_primitive_figures(tulip, step, tmp_path):
    prim, samples = step
    out = tmp_path / "figs"
    paths = save_primitive_figures(prim, tulip, samples, out, "stepL")
    assert [p.name for p in paths] == ["stepL_zmp.png", "stepL_joints.png", "stepL_stick.png"]
    for p in paths:
        assert p.parent == out and p.stat().st_size > 10_000
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert plt.get_fignums() == []
