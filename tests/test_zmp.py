"""Tests of wpsynth.model.zmp against closed forms, hand computations and pinocchio numerics."""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from wpsynth.model.zmp import (
    GRAVITY,
    fcom,
    fcom_fun,
    fcom_pinocchio,
    ground_reaction_from_momentum_rates,
    momentum_rates_pinocchio,
    zmp_cart_table,
    zmp_cart_table_fun,
    zmp_from_momentum_rates,
    zmp_from_momentum_rates_fun,
    zmp_from_wrench,
    zmp_from_wrench_fun,
    zmp_huang,
    zmp_huang_fun,
    zmp_pinocchio,
)

N_STATES = 25
TOL_PIN = 1e-8  # [m], ZMP agreement between independent pinocchio routes
TOL_CASADI = 1e-12  # [m], CasADi evaluation vs numpy

# example-robot-data (cmeel wheel) installs next to pinocchio in the cmeel prefix.
_CMEEL_PREFIX = Path(pin.__file__).resolve().parents[4]
TALOS_URDF = _CMEEL_PREFIX / "share/example-robot-data/robots/talos_data/robots/talos_reduced.urdf"


def _with_finite_freeflyer_bounds(model: pin.Model) -> pin.Model:
    """Free flyer xyz in [-1, 1]^2 x [0.5, 1.5] m, quaternion in [-1, 1]^4, finite joints."""
    lo, hi = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
    lo[:3], hi[:3] = [-1.0, -1.0, 0.5], [1.0, 1.0, 1.5]
    lo[3:7], hi[3:7] = -1.0, 1.0
    lo[7:] = np.where(np.isfinite(lo[7:]) & (lo[7:] > -10.0), lo[7:], -np.pi)
    hi[7:] = np.where(np.isfinite(hi[7:]) & (hi[7:] < 10.0), hi[7:], np.pi)
    model.lowerPositionLimit, model.upperPositionLimit = lo, hi
    model.gravity = pin.Motion(np.array([0.0, 0.0, -GRAVITY]), np.zeros(3))
    return model


def _build(name: str) -> pin.Model:
    if name == "sample_humanoid":
        model = pin.buildSampleModelHumanoid(True)
    elif name == "talos":
        if not TALOS_URDF.exists():
            pytest.skip("talos_reduced.urdf (example-robot-data) not installed")
        model = pin.buildModelFromUrdf(str(TALOS_URDF), pin.JointModelFreeFlyer())
    else:  # pragma: no cover
        raise ValueError(name)
    assert model.joints[1].shortname() == "JointModelFreeFlyer", "root joint is a free flyer"
    return _with_finite_freeflyer_bounds(model)


@pytest.fixture(scope="module", params=["sample_humanoid", "talos"])
def model(request: pytest.FixtureRequest) -> pin.Model:
    return _build(request.param)


def _states(model: pin.Model, n: int, seed: int) -> list[tuple[np.ndarray, ...]]:
    """Seeded random (q, v, a) with the vertical ground force F_z >= 0.2 m g (finite ZMP)."""
    pin.seed(seed)
    rng = np.random.default_rng(seed)
    data = model.createData()
    mass = pin.computeTotalMass(model)
    out = []
    while len(out) < n:
        q = pin.randomConfiguration(model, model.lowerPositionLimit, model.upperPositionLimit)
        v = rng.normal(size=model.nv)
        a = rng.normal(size=model.nv)
        d_p = pin.computeCentroidalMomentumTimeVariation(model, data, q, v, a).linear
        if d_p[2] + mass * GRAVITY >= 0.2 * mass * GRAVITY:
            out.append((q, v, a))
    return out


def _zmp_rnea(model: pin.Model, data: pin.Data, q, v, a) -> np.ndarray:
    """ZMP from the free-flyer joint torque of RNEA = total contact wrench (root frame)."""
    tau = pin.rnea(model, data, q, v, a)
    pin.forwardKinematics(model, data, q)  # rnea does not refresh data.oMi
    wrench_world = data.oMi[1].act(pin.Force(tau[:6]))  # world axes, about world origin
    return zmp_from_wrench(wrench_world.linear, wrench_world.angular)


def _per_link(model: pin.Model, data: pin.Data, q, v, a) -> tuple[np.ndarray, ...]:
    """Per-body masses, CoMs, CoM classical accelerations and dL_i = I w' + w x I w (world)."""
    pin.forwardKinematics(model, data, q, v, a)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    masses, pos, acc, dls = [], [], [], []
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        at_com = pin.SE3(np.eye(3), inertia.lever)
        rot = data.oMi[j].rotation
        i_world = rot @ inertia.inertia @ rot.T
        omega = pin.getFrameVelocity(model, data, j, at_com, lwa).angular
        alpha = pin.getFrameAcceleration(model, data, j, at_com, lwa).angular
        masses.append(inertia.mass)
        pos.append((data.oMi[j] * at_com).translation)
        acc.append(pin.getFrameClassicalAcceleration(model, data, j, at_com, lwa).linear)
        dls.append(i_world @ alpha + np.cross(omega, i_world @ omega))
    return np.array(masses), np.array(pos), np.array(acc), np.array(dls)


# --------------------------------------------------------------------------------------------
# Hand computations
# --------------------------------------------------------------------------------------------


def test_zmp_from_wrench_hand_values() -> None:
    force = np.array([1.0, 2.0, 100.0])
    moment = np.array([3.0, -4.0, 5.0])
    np.testing.assert_allclose(
        zmp_from_wrench(force, moment), [0.04, 0.03], atol=1e-15, err_msg="x=-My/Fz, y=Mx/Fz"
    )
    # Floor at z = 0.1: x = (0.1*1 + 4)/100, y = (3 + 0.1*2)/100.
    np.testing.assert_allclose(
        zmp_from_wrench(force, moment, z_floor=0.1),
        [0.041, 0.032],
        atol=1e-15,
        err_msg="raised floor",
    )


@pytest.mark.parametrize("z_floor", [0.0, 0.07, -0.3])
def test_zmp_from_wrench_zero_horizontal_moment(z_floor: float) -> None:
    rng = np.random.default_rng(1)
    for _ in range(20):
        force = rng.normal(size=3) + [0.0, 0.0, 50.0]
        moment = rng.normal(size=3) * 10.0
        xy = zmp_from_wrench(force, moment, z_floor)
        p = np.array([xy[0], xy[1], z_floor])
        moment_p = moment - np.cross(p, force)
        np.testing.assert_allclose(
            moment_p[:2], 0.0, atol=1e-12, err_msg="horizontal moment about the ZMP vanishes"
        )


def test_momentum_rates_match_newton_euler() -> None:
    rng = np.random.default_rng(2)
    g_vec = np.array([0.0, 0.0, -GRAVITY])
    for _ in range(20):
        mass = rng.uniform(10.0, 100.0)
        com = rng.normal(size=3) + [0.0, 0.0, 1.0]
        d_p = rng.normal(size=3) * 50.0
        d_h = rng.normal(size=3) * 20.0
        z_floor = rng.uniform(-0.1, 0.1)
        # Newton-Euler with numpy cross products (report eqs. (3.11)-(3.12)).
        force_ref = d_p - mass * g_vec
        moment_ref = d_h - np.cross(com, mass * g_vec)
        force, moment = ground_reaction_from_momentum_rates(mass, com, d_p, d_h)
        np.testing.assert_allclose(force, force_ref, rtol=1e-14, err_msg="F = dP - m g")
        np.testing.assert_allclose(
            moment, moment_ref, rtol=1e-13, atol=1e-12, err_msg="M = dH - c x m g"
        )
        np.testing.assert_allclose(
            zmp_from_momentum_rates(mass, com, d_p, d_h, GRAVITY, z_floor),
            zmp_from_wrench(force_ref, moment_ref, z_floor),
            atol=1e-12,
            err_msg="momentum form == wrench form",
        )
        # Kajita-style closed form, report eqs. (3.15)-(3.16).
        den = mass * GRAVITY + d_p[2]
        x_ref = (mass * GRAVITY * com[0] + z_floor * d_p[0] - d_h[1]) / den
        y_ref = (mass * GRAVITY * com[1] + z_floor * d_p[1] + d_h[0]) / den
        np.testing.assert_allclose(
            zmp_from_momentum_rates(mass, com, d_p, d_h, GRAVITY, z_floor),
            [x_ref, y_ref],
            atol=1e-12,
            err_msg="closed form (3.15)-(3.16)",
        )


def test_numpy_batch_matches_loop() -> None:
    rng = np.random.default_rng(3)
    n = 7
    mass = rng.uniform(10.0, 100.0, size=n)
    com = rng.normal(size=(n, 3)) + [0.0, 0.0, 1.0]
    d_p = rng.normal(size=(n, 3))
    d_h = rng.normal(size=(n, 3))
    batch = zmp_from_momentum_rates(mass, com, d_p, d_h)
    assert batch.shape == (n, 2), "batched output shape"
    loop = np.array([zmp_from_momentum_rates(mass[i], com[i], d_p[i], d_h[i]) for i in range(n)])
    np.testing.assert_allclose(batch, loop, atol=1e-15, err_msg="batch == loop")
    assert fcom(com).shape == (n, 2), "batched fcom shape"
    assert zmp_cart_table(com, d_p).shape == (n, 2), "batched cart-table shape"


def test_huang_equals_momentum_form_random_links() -> None:
    rng = np.random.default_rng(4)
    for _ in range(20):
        n = int(rng.integers(1, 12))
        m = rng.uniform(0.1, 10.0, size=n)
        pos = rng.normal(size=(n, 3)) + [0.0, 0.0, 1.0]
        acc = rng.normal(size=(n, 3))
        dls = rng.normal(size=(n, 3))
        z_floor = rng.uniform(-0.1, 0.1)
        mass = m.sum()
        com = (m[:, None] * pos).sum(axis=0) / mass
        d_p = (m[:, None] * acc).sum(axis=0)
        d_h = np.cross(pos, m[:, None] * acc).sum(axis=0) + dls.sum(axis=0)
        np.testing.assert_allclose(
            zmp_huang(m, pos, acc, dls, GRAVITY, z_floor),
            zmp_from_momentum_rates(mass, com, d_p, d_h, GRAVITY, z_floor),
            atol=1e-12,
            err_msg="Huang per-link == momentum form",
        )


# --------------------------------------------------------------------------------------------
# Pinocchio cross-checks
# --------------------------------------------------------------------------------------------


def test_pinocchio_three_routes_agree(model: pin.Model) -> None:
    data = model.createData()
    data_ref = model.createData()
    mass_ref = pin.computeTotalMass(model)
    for k, (q, v, a) in enumerate(_states(model, N_STATES, seed=10)):
        zmp_c = zmp_pinocchio(model, data, q, v, a)
        zmp_r = _zmp_rnea(model, data_ref, q, v, a)
        masses, pos, acc, dls = _per_link(model, data_ref, q, v, a)
        zmp_h = zmp_huang(masses, pos, acc, dls)

        mass, com, d_p, _ = momentum_rates_pinocchio(model, data, q, v, a)
        assert abs(mass - mass_ref) < 1e-12 * mass_ref, f"state {k}: total mass"
        np.testing.assert_allclose(
            d_p, masses @ acc, atol=1e-9, err_msg=f"state {k}: dP = sum m_i a_i"
        )
        np.testing.assert_allclose(
            com, masses @ pos / mass_ref, atol=1e-12, err_msg=f"state {k}: com = sum m_i c_i / m"
        )
        np.testing.assert_allclose(
            zmp_c, zmp_r, atol=TOL_PIN, err_msg=f"state {k}: centroidal vs RNEA root wrench"
        )
        np.testing.assert_allclose(
            zmp_h, zmp_r, atol=TOL_PIN, err_msg=f"state {k}: Huang per-link vs RNEA root wrench"
        )


def test_pinocchio_raised_floor(model: pin.Model) -> None:
    data = model.createData()
    z_floor = 0.05
    for k, (q, v, a) in enumerate(_states(model, 5, seed=11)):
        tau = pin.rnea(model, data, q, v, a)
        root_world = model.jointPlacements[1] * pin.XYZQUATToSE3(q[:7])
        w = root_world.act(pin.Force(tau[:6]))
        np.testing.assert_allclose(
            zmp_pinocchio(model, data, q, v, a, z_floor=z_floor),
            zmp_from_wrench(w.linear, w.angular, z_floor),
            atol=TOL_PIN,
            err_msg=f"state {k}: z_floor = {z_floor}",
        )


def test_static_posture_zmp_is_fcom(model: pin.Model) -> None:
    data = model.createData()
    zero = np.zeros(model.nv)
    for k, (q, _, _) in enumerate(_states(model, N_STATES, seed=12)):
        f = fcom_pinocchio(model, data, q)
        np.testing.assert_allclose(
            f, pin.centerOfMass(model, data, q)[:2], atol=0, err_msg=f"state {k}: fcom"
        )
        np.testing.assert_allclose(
            zmp_pinocchio(model, data, q, zero, zero), f, atol=1e-10, err_msg=f"state {k}: static"
        )
        np.testing.assert_allclose(
            _zmp_rnea(model, data, q, zero, zero), f, atol=1e-10, err_msg=f"state {k}: static RNEA"
        )


def _point_mass_model(mass: float, lever: np.ndarray) -> pin.Model:
    model = pin.Model()
    jid = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.appendBodyToJoint(jid, pin.Inertia(mass, lever, np.zeros((3, 3))), pin.SE3.Identity())
    model.gravity = pin.Motion(np.array([0.0, 0.0, -GRAVITY]), np.zeros(3))
    return model


def _root_acc_for_com_acc(model, data, q, v, com_acc_world) -> np.ndarray:
    """Free-flyer acceleration giving the body CoM the world classical acceleration wanted."""
    pin.forwardKinematics(model, data, q, v)
    rot = data.oMi[1].rotation
    r = model.inertias[1].lever
    vel = pin.Motion(v)
    alpha = np.random.default_rng(0).normal(size=3)  # irrelevant for a point mass at the CoM
    # classical acc of point r (local): a_lin + alpha x r + w x (v_lin + w x r)
    lin = (
        rot.T @ com_acc_world
        - np.cross(alpha, r)
        - np.cross(vel.angular, vel.linear + np.cross(vel.angular, r))
    )
    return np.concatenate([lin, alpha])


def test_point_mass_cart_table_closed_form() -> None:
    rng = np.random.default_rng(5)
    for k in range(20):
        mass = rng.uniform(1.0, 80.0)
        model = _point_mass_model(mass, rng.normal(size=3) * 0.2)
        model = _with_finite_freeflyer_bounds(model)
        data = model.createData()
        pin.seed(100 + k)
        q = pin.randomConfiguration(model, model.lowerPositionLimit, model.upperPositionLimit)
        v = rng.normal(size=6)
        com_acc = np.array([rng.normal(), rng.normal(), 0.0])
        a = _root_acc_for_com_acc(model, data, q, v, com_acc)

        com = pin.centerOfMass(model, data, q, v, a)
        np.testing.assert_allclose(
            data.acom[0], com_acc, atol=1e-12, err_msg=f"case {k}: CoM acceleration set up"
        )
        x_ref = com[0] - com[2] / GRAVITY * com_acc[0]  # report eq. (3.20)
        y_ref = com[1] - com[2] / GRAVITY * com_acc[1]  # report eq. (3.21)
        np.testing.assert_allclose(
            zmp_cart_table(com, com_acc), [x_ref, y_ref], atol=1e-14, err_msg=f"case {k}: (3.20)"
        )
        np.testing.assert_allclose(
            zmp_pinocchio(model, data, q, v, a),
            [x_ref, y_ref],
            atol=1e-10,
            err_msg=f"case {k}: full ZMP of a point mass at constant height == cart-table",
        )


def test_cart_table_hand_values() -> None:
    com, acc = np.array([0.1, -0.2, 0.8]), np.array([1.0, 2.0, 5.0])
    # (c_z - z_floor) / g = (0.8 - 0.3) / 10 = 0.05; the vertical acceleration is ignored.
    np.testing.assert_allclose(
        zmp_cart_table(com, acc, g=10.0, z_floor=0.3),
        [0.05, -0.3],
        atol=1e-15,
        err_msg="cart-table with raised floor",
    )
    np.testing.assert_allclose(
        zmp_cart_table(com, acc[:2], g=10.0), [0.02, -0.36], atol=1e-15, err_msg="2-D acc"
    )


def test_point_mass_vertical_acceleration_closed_form() -> None:
    rng = np.random.default_rng(6)
    for k in range(20):
        mass = rng.uniform(1.0, 80.0)
        com = rng.normal(size=3) + [0.0, 0.0, 1.0]
        acc = rng.normal(size=3)
        d_p = mass * acc
        d_h = np.cross(com, mass * acc)  # point mass: no spin
        den = GRAVITY + acc[2]
        ref = [com[0] - com[2] * acc[0] / den, com[1] - com[2] * acc[1] / den]
        np.testing.assert_allclose(
            zmp_from_momentum_rates(mass, com, d_p, d_h),
            ref,
            atol=1e-12,
            err_msg=f"case {k}: x - z x''/(g + z'')",
        )
        flat = np.array([acc[0], acc[1], 0.0])
        np.testing.assert_allclose(
            zmp_from_momentum_rates(mass, com, mass * flat, np.cross(com, mass * flat)),
            zmp_cart_table(com, acc),
            atol=1e-12,
            err_msg=f"case {k}: z'' = 0 gives the cart-table ZMP",
        )


# --------------------------------------------------------------------------------------------
# CasADi
# --------------------------------------------------------------------------------------------


def _dm(x: ca.DM) -> np.ndarray:
    return np.asarray(x.full()).ravel()


def test_casadi_functions_match_numpy() -> None:
    rng = np.random.default_rng(7)
    g, z_floor = 9.80665, 0.03
    f_wrench = zmp_from_wrench_fun(z_floor)
    f_mom = zmp_from_momentum_rates_fun(g, z_floor)
    f_fcom = fcom_fun()
    f_cart = zmp_cart_table_fun(g, z_floor)
    assert f_mom.name_in() == ["mass", "com", "dP", "dH"], "momentum-rate input names"
    assert f_mom.name_out() == ["zmp_xy"], "momentum-rate output name"
    assert f_wrench.name_in() == ["force", "moment_about_origin"], "wrench input names"
    assert f_fcom.name_out() == ["fcom_xy"], "fcom output name"
    for k in range(20):
        mass = rng.uniform(10.0, 100.0)
        com = rng.normal(size=3) + [0.0, 0.0, 1.0]
        d_p, d_h = rng.normal(size=3) * 10.0, rng.normal(size=3) * 10.0
        force, moment = rng.normal(size=3) + [0.0, 0.0, 300.0], rng.normal(size=3)
        np.testing.assert_allclose(
            _dm(f_wrench(force, moment)),
            zmp_from_wrench(force, moment, z_floor),
            atol=TOL_CASADI,
            err_msg=f"case {k}: zmp_from_wrench_fun",
        )
        np.testing.assert_allclose(
            _dm(f_mom(mass=mass, com=com, dP=d_p, dH=d_h)["zmp_xy"]),
            zmp_from_momentum_rates(mass, com, d_p, d_h, g, z_floor),
            atol=TOL_CASADI,
            err_msg=f"case {k}: zmp_from_momentum_rates_fun",
        )
        np.testing.assert_allclose(
            _dm(f_fcom(com)), fcom(com), atol=TOL_CASADI, err_msg=f"case {k}: fcom_fun"
        )
        np.testing.assert_allclose(
            _dm(f_cart(com, d_p)),
            zmp_cart_table(com, d_p, g, z_floor),
            atol=TOL_CASADI,
            err_msg=f"case {k}: zmp_cart_table_fun",
        )


def test_casadi_huang_matches_numpy(model: pin.Model) -> None:
    data = model.createData()
    n = model.njoints - 1
    f_huang = zmp_huang_fun(n)
    assert f_huang.name_in() == ["masses", "positions", "accelerations", "dH_links"], "names"
    for k, (q, v, a) in enumerate(_states(model, 5, seed=13)):
        masses, pos, acc, dls = _per_link(model, data, q, v, a)
        np.testing.assert_allclose(
            _dm(f_huang(masses, pos, acc, dls)),
            zmp_huang(masses, pos, acc, dls),
            atol=TOL_CASADI,
            err_msg=f"state {k}: zmp_huang_fun",
        )


def test_symbolic_expressions_and_mx() -> None:
    m = ca.MX.sym("m")
    com, d_p, d_h = ca.MX.sym("c", 3), ca.MX.sym("dP", 3), ca.MX.sym("dH", 3)
    expr = zmp_from_momentum_rates(m, com, d_p, d_h)
    assert isinstance(expr, ca.MX) and expr.shape == (2, 1), "MX in, 2x1 MX out"
    fun = ca.Function("f", [m, com, d_p, d_h], [expr])
    vals = (42.0, np.array([0.1, -0.2, 0.9]), np.array([1.0, 2.0, 3.0]), np.array([4.0, 5.0, 6.0]))
    np.testing.assert_allclose(
        _dm(fun(*vals)), zmp_from_momentum_rates(*vals), atol=TOL_CASADI, err_msg="MX == numpy"
    )
    # The CoM-height derivative of the cart-table ZMP is -ddc/g (symbolic differentiation).
    c, acc = ca.SX.sym("c", 3), ca.SX.sym("acc", 3)
    jac = ca.Function("j", [c, acc], [ca.jacobian(zmp_cart_table(c, acc), c)])
    np.testing.assert_allclose(
        np.asarray(jac([0.0, 0.0, 0.8], [1.0, -2.0, 0.0]).full()),
        [[1.0, 0.0, -1.0 / GRAVITY], [0.0, 1.0, 2.0 / GRAVITY]],
        atol=1e-15,
        err_msg="d zmp / d com",
    )
