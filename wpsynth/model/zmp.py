"""Zero-moment point (ZMP) and floor-projected CoM, numeric (numpy) and symbolic (CasADi)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeAlias

import casadi as ca
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

__all__ = [
    "GRAVITY",
    "fcom",
    "fcom_fun",
    "fcom_pinocchio",
    "ground_reaction_from_momentum_rates",
    "momentum_rates_pinocchio",
    "zmp_cart_table",
    "zmp_cart_table_fun",
    "zmp_from_momentum_rates",
    "zmp_from_momentum_rates_fun",
    "zmp_from_wrench",
    "zmp_from_wrench_fun",
    "zmp_huang",
    "zmp_huang_fun",
    "zmp_pinocchio",
]

GRAVITY: float = 9.81
"""Gravity magnitude [m/s^2] (pinocchio's default); gravity acts along world -z."""

Expr: TypeAlias = np.ndarray | ca.SX | ca.MX | ca.DM
"""A numpy array or a CasADi matrix/expression."""

_CASADI_TYPES = (ca.SX, ca.MX, ca.DM)


# --------------------------------------------------------------------------------------------
# Type dispatch: every formula below uses only arithmetic, component access and stacking.
# numpy inputs may carry leading batch dimensions (component on the last axis); CasADi inputs
# are vectors (column or row) whose components are read by linear indexing.
# --------------------------------------------------------------------------------------------


def _is_casadi(*xs: object) -> bool:
    return any(isinstance(x, _CASADI_TYPES) for x in xs)


def _comp(x: object, i: int, symbolic: bool) -> Expr:
    """Component i of a 3-vector (CasADi) or of the last axis (numpy)."""
    if symbolic:
        return x[i] if isinstance(x, _CASADI_TYPES) else ca.DM(np.asarray(x, dtype=float))[i]
    return np.asarray(x, dtype=float)[..., i]


def _scalar(x: object, symbolic: bool) -> Expr:
    if symbolic:
        return x if isinstance(x, _CASADI_TYPES) else ca.DM(float(x))
    return np.asarray(x, dtype=float)


def _stack(parts: list[Expr], symbolic: bool) -> Expr:
    if symbolic:
        return ca.vertcat(*parts)
    return np.stack(np.broadcast_arrays(*parts), axis=-1)


def _xy(x: Expr, y: Expr, symbolic: bool) -> Expr:
    return _stack([x, y], symbolic)


# --------------------------------------------------------------------------------------------
# Formulas (numpy or CasADi)
# --------------------------------------------------------------------------------------------


def zmp_from_wrench(
    force: Expr | ArrayLike, moment_about_origin: Expr | ArrayLike, z_floor: float = 0.0
) -> Expr:
    """ZMP of a ground-reaction wrench on the floor plane z = ``z_floor``.

    The ZMP p = (x, y, z_floor) is the floor point about which the horizontal moment of the
    wrench vanishes, M_O - p x F = (0, 0, *): ``x = (z_floor F_x - M_y) / F_z``,
    ``y = (M_x + z_floor F_y) / F_z`` (for z_floor = 0: x = -M_y/F_z, y = M_x/F_z).

    Parameters
    ----------
    force
        (3,) ground-reaction force on the robot, world frame [N].
    moment_about_origin
        (3,) ground-reaction moment about the world origin, world frame [N m].
    z_floor
        Floor height [m].

    Returns
    -------
    Expr
        ZMP (x, y) in world [m]: numpy (..., 2) or a CasADi 2 x 1 column.
    """
    s = _is_casadi(force, moment_about_origin)
    f_x, f_y, f_z = (_comp(force, i, s) for i in range(3))
    m_x, m_y = (_comp(moment_about_origin, i, s) for i in range(2))
    return _xy((z_floor * f_x - m_y) / f_z, (m_x + z_floor * f_y) / f_z, s)


def ground_reaction_from_momentum_rates(
    mass: Expr | float,
    com: Expr | ArrayLike,
    dP: Expr | ArrayLike,
    dH_origin: Expr | ArrayLike,
    g: float = GRAVITY,
) -> tuple[Expr, Expr]:
    """Total ground-reaction wrench from the momentum rates, report eqs. (3.11)-(3.12).

    With gravity g_vec = (0, 0, -g): ``F = dP - m g_vec`` and ``M_O = dH_O - com x (m g_vec)``.

    Parameters
    ----------
    mass
        Total mass [kg].
    com
        (3,) CoM position, world [m].
    dP
        (3,) rate of linear momentum, world [N].
    dH_origin
        (3,) rate of angular momentum about the world origin, world axes [N m].
    g
        Gravity magnitude [m/s^2].

    Returns
    -------
    tuple
        (force [N], moment about the world origin [N m]), world frame.
    """
    s = _is_casadi(mass, com, dP, dH_origin)
    m = _scalar(mass, s)
    c_x, c_y = (_comp(com, i, s) for i in range(2))
    dp = [_comp(dP, i, s) for i in range(3)]
    dh = [_comp(dH_origin, i, s) for i in range(3)]
    weight = m * g
    # com x (0, 0, -m g) = (-m g c_y, m g c_x, 0)
    force = _stack([dp[0], dp[1], dp[2] + weight], s)
    moment = _stack([dh[0] + weight * c_y, dh[1] - weight * c_x, dh[2]], s)
    return force, moment


def zmp_from_momentum_rates(
    mass: Expr | float,
    com: Expr | ArrayLike,
    dP: Expr | ArrayLike,
    dH_origin: Expr | ArrayLike,
    g: float = GRAVITY,
    z_floor: float = 0.0,
) -> Expr:
    """ZMP from the rates of linear and angular momentum, report eqs. (3.15)-(3.16).

    ``x = (m g c_x + z_floor dP_x - dH_y) / (m g + dP_z)``,
    ``y = (m g c_y + z_floor dP_y + dH_x) / (m g + dP_z)``, with H about the world origin and
    g > 0 the gravity magnitude (gravity along -z). This is :func:`zmp_from_wrench` applied to
    the wrench of :func:`ground_reaction_from_momentum_rates` (report eqs. (3.11)-(3.12)).

    Parameters
    ----------
    mass, com, dP, dH_origin, g
        As in :func:`ground_reaction_from_momentum_rates`.
    z_floor
        Floor height [m]; the result is the ZMP (x, y), world [m].
    """
    force, moment = ground_reaction_from_momentum_rates(mass, com, dP, dH_origin, g)
    return zmp_from_wrench(force, moment, z_floor)


def fcom(com: Expr | ArrayLike) -> Expr:
    """Floor projection of the CoM (FCoM): its (x, y) [m]; the CoM is report eq. (2.1).

    Parameters
    ----------
    com
        (3,) CoM position, world [m].

    Returns
    -------
    Expr
        (x, y) in world [m].
    """
    s = _is_casadi(com)
    return _xy(_comp(com, 0, s), _comp(com, 1, s), s)


def zmp_cart_table(
    com: Expr | ArrayLike, com_acc: Expr | ArrayLike, g: float = GRAVITY, z_floor: float = 0.0
) -> Expr:
    """Cart-table (linear inverted pendulum) ZMP, report eqs. (3.20)-(3.21).

    ``x = c_x - (c_z - z_floor) / g * ddc_x``, ``y = c_y - (c_z - z_floor) / g * ddc_y``.
    Exact for a point mass at constant height (ddc_z = 0); the vertical acceleration, if
    ``com_acc`` has one, is ignored (the exact point-mass ZMP divides by g + ddc_z instead).

    Parameters
    ----------
    com
        (3,) CoM position, world [m].
    com_acc
        (2,) or (3,) CoM acceleration, world [m/s^2]; only x and y are used.
    g, z_floor
        Gravity magnitude [m/s^2] and floor height [m]; the result is the ZMP (x, y), world [m].
    """
    s = _is_casadi(com, com_acc)
    c_x, c_y, c_z = (_comp(com, i, s) for i in range(3))
    a_x, a_y = (_comp(com_acc, i, s) for i in range(2))
    k = (c_z - z_floor) / g
    return _xy(c_x - k * a_x, c_y - k * a_y, s)


def zmp_huang(
    masses: Expr | ArrayLike,
    positions: Expr | ArrayLike,
    accelerations: Expr | ArrayLike,
    dH_links: Expr | ArrayLike,
    g: float = GRAVITY,
    z_floor: float = 0.0,
) -> Expr:
    """Per-link ZMP of Huang et al., report eqs. (3.17)-(3.18), with the exact rotational term.

    With link masses m_i, link CoMs (x_i, y_i, z_i), their accelerations and dL_i the rate of the
    link's angular momentum about its own CoM, ``dL_i = I_i dw_i + w_i x (I_i w_i)`` (world
    frame, I_i = R_i I_i^body R_i^T)::

        x = (sum m_i ((ddz_i + g) x_i - (z_i - z_floor) ddx_i) - sum dL_iy) / sum m_i (ddz_i + g)
        y = (sum m_i ((ddz_i + g) y_i - (z_i - z_floor) ddy_i) + sum dL_ix) / sum m_i (ddz_i + g)

    The report prints the rotational terms as I_iy dw_iy and I_ix dw_ix, which is exact only
    for a diagonal world-frame inertia and drops the gyroscopic term w_i x I_i w_i; here the
    full rate dL_i is used, so that this equals :func:`zmp_from_momentum_rates` exactly with
    dP = sum m_i dd(c_i) and dH_O = sum (c_i x m_i dd(c_i) + dL_i).

    Parameters
    ----------
    masses
        (n,) link masses [kg] (CasADi: n x 1).
    positions
        n x 3 link CoM positions, world [m].
    accelerations
        n x 3 link CoM (classical) accelerations, world [m/s^2].
    dH_links
        n x 3 rates of link angular momentum about the link CoM, world axes [N m].
    g, z_floor
        Gravity magnitude [m/s^2] and floor height [m]; the result is the ZMP (x, y), world [m].
    """
    s = _is_casadi(masses, positions, accelerations, dH_links)
    if s:

        def col(a: object, j: int) -> Expr:
            a = a if isinstance(a, _CASADI_TYPES) else ca.DM(np.asarray(a, dtype=float))
            return a[:, j]

        m = masses if isinstance(masses, _CASADI_TYPES) else ca.DM(np.asarray(masses, float))
        if m.shape[0] == 1 and m.shape[1] > 1:
            m = m.T
        total = ca.sum1
    else:

        def col(a: object, j: int) -> Expr:
            return np.asarray(a, dtype=float)[:, j]

        m = np.asarray(masses, dtype=float)

        def total(e: np.ndarray) -> np.ndarray:
            return np.sum(e, axis=0)

    x, y, z = (col(positions, j) for j in range(3))
    ddx, ddy, ddz = (col(accelerations, j) for j in range(3))
    dl_x, dl_y = col(dH_links, 0), col(dH_links, 1)
    weight = m * (ddz + g)
    height = m * (z - z_floor)
    den = total(weight)
    num_x = total(weight * x - height * ddx) - total(dl_y)
    num_y = total(weight * y - height * ddy) + total(dl_x)
    return _xy(num_x / den, num_y / den, s)


# --------------------------------------------------------------------------------------------
# CasADi function builders
# --------------------------------------------------------------------------------------------


def _function(
    formula: Callable[..., Expr], inputs: dict[str, tuple[int, ...]], output: str, *params: float
) -> ca.Function:
    """``formula`` as a CasADi function named after it: its arguments are symbols named and
    shaped by ``inputs`` (in the formula's order), followed by the constants ``params``; its one
    output is named ``output``. The builders below differ only in these.
    """
    args = [ca.SX.sym(name, *shape) for name, shape in inputs.items()]
    return ca.Function(formula.__name__, args, [formula(*args, *params)], list(inputs), [output])


def zmp_from_wrench_fun(z_floor: float = 0.0) -> ca.Function:
    """CasADi ``zmp_from_wrench(force[3], moment_about_origin[3]) -> zmp_xy[2]``; see above."""
    inputs = {"force": (3,), "moment_about_origin": (3,)}
    return _function(zmp_from_wrench, inputs, "zmp_xy", z_floor)


def zmp_from_momentum_rates_fun(g: float = GRAVITY, z_floor: float = 0.0) -> ca.Function:
    """CasADi ``zmp_from_momentum_rates(mass, com[3], dP[3], dH[3]) -> zmp_xy[2]``, H about O."""
    inputs = {"mass": (), "com": (3,), "dP": (3,), "dH": (3,)}
    return _function(zmp_from_momentum_rates, inputs, "zmp_xy", g, z_floor)


def fcom_fun() -> ca.Function:
    """CasADi ``fcom(com[3]) -> fcom_xy[2]``."""
    return _function(fcom, {"com": (3,)}, "fcom_xy")


def zmp_cart_table_fun(g: float = GRAVITY, z_floor: float = 0.0) -> ca.Function:
    """CasADi ``zmp_cart_table(com[3], com_acc[3]) -> zmp_xy[2]`` (com_acc z is ignored)."""
    inputs = {"com": (3,), "com_acc": (3,)}
    return _function(zmp_cart_table, inputs, "zmp_xy", g, z_floor)


def zmp_huang_fun(n_links: int, g: float = GRAVITY, z_floor: float = 0.0) -> ca.Function:
    """CasADi ``zmp_huang(masses[n], positions[n x 3], accelerations[n x 3], dH_links[n x 3])``."""
    n = n_links
    inputs = {"masses": (n,), "positions": (n, 3), "accelerations": (n, 3), "dH_links": (n, 3)}
    return _function(zmp_huang, inputs, "zmp_xy", g, z_floor)


# --------------------------------------------------------------------------------------------
# Numeric helpers with pinocchio
# --------------------------------------------------------------------------------------------


def _gravity_magnitude(model: pin.Model) -> float:
    g_vec = np.asarray(model.gravity.linear, dtype=float)
    if not (abs(g_vec[0]) < 1e-12 and abs(g_vec[1]) < 1e-12 and g_vec[2] < 0.0):
        raise ValueError(f"model gravity must point along world -z, got {g_vec}")
    return float(-g_vec[2])


def momentum_rates_pinocchio(
    model: pin.Model, data: pin.Data, q: ArrayLike, v: ArrayLike, a: ArrayLike
) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """Total mass and momentum rates from ``pin.computeCentroidalMomentumTimeVariation``.

    Returns
    -------
    tuple
        (mass [kg], com (3,) world [m], dP (3,) world [N], dH_origin (3,) about the world
        origin, world axes [N m]); ``dH_O = dH_G + com x dP`` (the c-dot x P term vanishes).
    """
    dh_g = pin.computeCentroidalMomentumTimeVariation(
        model, data, np.asarray(q, float), np.asarray(v, float), np.asarray(a, float)
    )
    com = np.array(data.com[0], dtype=float)
    d_p = np.array(dh_g.linear, dtype=float)
    d_h_origin = np.array(dh_g.angular, dtype=float) + np.cross(com, d_p)
    return float(data.mass[0]), com, d_p, d_h_origin


def zmp_pinocchio(
    model: pin.Model,
    data: pin.Data,
    q: ArrayLike,
    v: ArrayLike,
    a: ArrayLike,
    g: float | None = None,
    z_floor: float = 0.0,
) -> np.ndarray:
    """ZMP (x, y) [m] of a pinocchio model in state (q, v, a), from its centroidal momentum rates.

    Parameters
    ----------
    model, data
        Pinocchio model (free-floating, world z up) and its data (overwritten).
    q, v, a
        Configuration, velocity and acceleration.
    g
        Gravity magnitude [m/s^2]; None takes it from ``model.gravity`` (which must be along -z).
    z_floor
        Floor height [m].
    """
    g_mag = _gravity_magnitude(model) if g is None else float(g)
    mass, com, d_p, d_h_origin = momentum_rates_pinocchio(model, data, q, v, a)
    return np.asarray(zmp_from_momentum_rates(mass, com, d_p, d_h_origin, g_mag, z_floor))


def fcom_pinocchio(model: pin.Model, data: pin.Data, q: ArrayLike) -> np.ndarray:
    """Floor projection of the CoM (x, y) [m] of a pinocchio model at configuration q."""
    return np.asarray(fcom(pin.centerOfMass(model, data, np.asarray(q, dtype=float))))
