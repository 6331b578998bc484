"""Dense verification of a walking primitive against the physical standard: the entry point.

:func:`verify` samples the primitive on a dense grid, recomputes it (:mod:`.recompute`), builds
its grid and contact schedule (:mod:`.grid`) and runs the one registry of checks
(:mod:`.checks`) on it and on the stored samples; the results are :mod:`.report`'s types. The
planar geometry is :mod:`wpsynth.model.support`'s.

The NLP (:mod:`..synthesis.nlp`) enforces its constraints at a few samples per phase only. This
module checks the result *densely* and *independently of the NLP graph*: pinocchio numerics only
(``rnea``, ``centerOfMass``, frame placements, velocities and accelerations).

* **Dense grid** (1 kHz by default): :func:`~..motion.primitive.sample_at` gives the state (the
  base of the tree rooted at the stance sole, :func:`~..motion.primitive.rooted_base_state`) and
  the contact-wrench split; everything else is recomputed here from that state.
* **Stored samples** (if given) are checked *as data* in the same way.

Both grids are treated alike (:class:`~.recompute.Recomputation` rebuilds the pinocchio state,
the ground wrench and the torques from the samples alone). Checks on the stored samples carry
the prefix ``stored.``.

**Stairs.** A stair primitive (:attr:`~..motion.primitive.Primitive.terrain`) stands on treads:
every height (penetration, swing corners, contacts on their surface, the landing band) is
measured from the tread under the point, each foot's CoP lies on its tread's plane and its
polygon is clipped to the tread, and where the feet stand on two treads the ZMP margin is the
worst loaded foot's CoP margin (no planar ZMP bounds the soles' hull there; docs/format.md).

The physical standard (stance sole frame at the world origin, floor z = 0, gravity -z; a contact
vertex is a corner of ``FootGeometry.vertices`` placed with the sole frame's pinocchio placement;
the vertices *in contact* are the stance foot's four and the other foot's
``contacts[p].other_vertices``; lengths are reported in mm):

==========================  =================================================================
``zmp_margin``              ZMP of the ground wrench (``x = -M_y/F_z``, ``y = M_x/F_z``) in the
                            support polygon of the contact vertices that are on the floor
                            (|z| <= 1 mm): signed margin >= -1 mm.
``ground_force``            vertical ground force > 0 (the floor cannot pull).
``ground_wrench_cone``      the whole ground wrench is producible by *some* split over those
                            vertices (diagnostic of the motion itself, see ``wrench_cone``).
``contact_height``          every contact vertex within 1 mm of the ground under it.
``foot_solid``              on terrain: each foot's solid (its sole rectangle from 5 mm over
                            the sole up to the ankle) clear of the terrain's blocks (a
                            primitive's treads widened by the edge tolerance, a walk's scene
                            boxes): separating-axis separation >= 0 (:mod:`.solids`).
``contact_slip_xy/_z``      every contact vertex within 1.5 mm (horizontally / vertically) of
                            its place: the stance foot's at its sole-frame corner (the stance
                            sole is the world origin), the other foot's at
                            ``contacts[p].other_points`` (their positions at the phase start).
``penetration``             no vertex of either sole below z = -1 mm.
``stance_velocity``,        stance-sole vertices at rest (<= 1 mm/s) and not accelerating
``stance_acceleration``     (<= 0.01 m/s^2): the contact the ground wrench relies on.
``swing_min_height``        lowest swing-sole corner while airborne (>= -1 mm).
``swing_clearance``         reported only: lowest swing-sole corner at mid-swing.
``foot_separation``         no foot collision: the floor projections of the two soles do not
                            overlap (separating-axis gap >= 0; turned feet included).
``joint_position``          at most 1e-4 rad past a position limit.
``joint_velocity``          ``|qd| <= 1.005`` x the velocity limit.
``joint_torque``            ``|tau| <= 1.005`` x the effort limit.
``normal_force``            each foot in contact: normal force >= -1e-7 m g.
``friction``                each foot in contact: ``|F_t| - mu F_z <= 1e-7 m g``.
``cop_margin``              each loaded foot (F_z > 1e-4 m g): its CoP ``(-M_y/F_z, M_x/F_z)``
                            (a force on the floor plane, moment about the origin) inside its own
                            contact (stance: its sole polygon; other foot: the toe/heel edge
                            segment): margin >= -1 mm.
``wrench_cone``             each foot's full wrench (yaw moment included) is a non-negative
                            combination of forces inside 16-sided pyramids inscribed in the
                            friction cones, at its contact vertices grown by the 1 mm CoP slack:
                            least-squares residual <= 1e-4 m g.
``airborne_wrench``         the other foot carries no wrench while it is not in contact.
``joint_continuity_*``      joint positions (1e-6 rad) and velocities (1e-4 rad/s) continuous
                            at the phase boundaries (no impact).
``finite``                  no NaN/inf anywhere.
``nlp_split_*``             reported only: the NLP's own double-support split (polynomial
                            other-foot forces, the stance foot carrying the rest), which it
                            enforces at its samples only: the stance foot's CoP margin under it,
                            and how far the ``sample_at`` split departs from it.
==========================  =================================================================

Besides the physical standard (joint limits on the joint data, torque limits on both the data
and the recomputation), the samples must agree with the recomputation: ZMP within 3 mm, CoM
within 2 mm, torques within 2 % of each joint's effort limit, the two contact wrenches summing to
the ground wrench (force within 1e-3 m g, moment within 1 mm x m g), unit quaternions, an
increasing time grid spanning the primitive, and velocities/accelerations consistent with
phase-wise 5-point finite differences of the positions/velocities (within 2 % of the largest
value + 1e-3, plus the truncation estimate |FD5 - FD3|; only on grids with steps <= 20 ms). On
the dense grid these are a self-check of ``sample_at``.

The report also gives the mechanical energy ``int sum |tau qd| dt``, the positive work
``int sum max(tau qd, 0) dt`` (trapezoid on the dense grid) and the cost of transport
``E / (m g d)`` (d the forward CoM displacement; None if |d| < 1 mm).

Failures are never stored: a primitive whose report has not ``passed`` is not written to a
database (the CLI refuses it and prints ``report.failures()``: what failed, by how much, when).
"""

from __future__ import annotations

import time

import numpy as np

from ..model.robot import Biped
from ..model.terrain import leaning_gravity
from ..motion.primitive import Primitive, mechanical_energy, positive_work, sample_at
from .checks import run_checks
from .grid import primitive_grid
from .recompute import REQUIRED_KEYS, PrimitiveRecomputation, Recomputation
from .report import CheckResult, VerificationReport
from .standard import MM, STANDARD

__all__ = [
    "REQUIRED_KEYS",
    "CheckResult",
    "PrimitiveRecomputation",
    "Recomputation",
    "VerificationReport",
    "verify",
]


def verify(
    prim: Primitive,
    biped: Biped,
    samples: dict[str, np.ndarray] | None = None,
    dt: float = 1e-3,
) -> VerificationReport:
    """Check ``prim`` (and its stored ``samples``, as data) against the physical standard.

    Parameters
    ----------
    prim
        The primitive (stance sole at the world origin).
    biped
        The robot it was synthesised for.
    samples
        Stored samples (the ``prim.sample(biped, dt)`` layout) to check as data; None: only the
        dense grid.
    dt
        Dense grid step [s] (1 kHz by default).

    Returns
    -------
    VerificationReport
        ``passed`` and every check's worst value and time (see the module docstring).
    """
    with leaning_gravity(biped.model, prim.gravity(biped)):  # a slope's (its flags name it)
        return _verify(prim, biped, samples, dt)


def _verify(
    prim: Primitive, biped: Biped, samples: dict[str, np.ndarray] | None, dt: float
) -> VerificationReport:
    t_start = time.perf_counter()
    n = int(np.ceil(prim.duration / dt - 1e-9)) + 1
    t = np.linspace(0.0, prim.duration, n)
    dense = sample_at(prim, biped, t)
    E = PrimitiveRecomputation(prim, biped, dense)
    checks = run_checks(primitive_grid(prim, biped, E, dense), STANDARD)
    margins = [checks["zmp_margin"].worst / MM]
    n_stored = 0
    if samples is not None:
        ES = PrimitiveRecomputation(prim, biped, samples)
        n_stored = ES.t.size
        grid = primitive_grid(prim, biped, ES, samples, dense=False)
        checks.update(run_checks(grid, STANDARD, "stored."))
        margins.append(checks["stored.zmp_margin"].worst / MM)
    # energy on the dense grid (torques recomputed with the contact wrenches)
    mech = mechanical_energy(t, E.tau, E.vj)
    pos = positive_work(t, E.tau, E.vj)
    dist = float(E.com[-1, 0] - E.com[0, 0])
    mg = biped.mass * biped.gravity
    cot = mech / (mg * abs(dist)) if abs(dist) >= STANDARD.cot_min_distance else None
    return VerificationReport(
        passed=all(c.passed for c in checks.values()),
        checks=checks,
        mechanical_energy=mech,
        positive_work=pos,
        cost_of_transport=cot,
        min_zmp_margin=float(min(margins)),
        dt=float(t[1] - t[0]) if n > 1 else float(dt),
        n_dense=n,
        n_stored=n_stored,
        verify_time=time.perf_counter() - t_start,
        extras={"com_displacement": dist},
    )
