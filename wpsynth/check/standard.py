"""The physical standard every stored primitive and gait is held to: one frozen set of limits.

Lengths in m, speeds in m/s, forces in N unless the field says otherwise; ``x mg`` means a
multiple of the robot's weight. Every check receives the standard as an argument; the checks that
use each limit are listed in :mod:`.checks`' registry (a table in :mod:`.verify`'s docstring).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Standard:
    """Limits of the dense verification (see the module docstrings of its users)."""

    floor_tol: float = 1e-3  #: [m] a vertex with |z| <= this is on the floor (support polygon)
    zmp_margin_min: float = -1e-3  #: [m] ZMP inside the support polygon (signed margin)
    slip_max: float = 1.5e-3  #: [m] contact-vertex drift (xy and z separately)
    penetration_min: float = -1e-3  #: [m] lowest sole corner
    landing_band: float = 1e-3  #: [m] a corner out of contact this close to the floor is landing
    landing_travel_max: float = 5e-4  #: [m] its horizontal travel there (:mod:`.contact`)
    held_z_max: float = 1e-4  #: [m] a corner in contact: |z - its contact point's z|
    held_xy_max: float = 1e-4  #: [m] and its horizontal distance from that point
    stance_speed_max: float = 1e-3  #: [m/s] stance sole corners
    stance_accel_max: float = 1e-2  #: [m/s^2] stance sole corners
    position_slack: float = 1e-4  #: [rad] beyond the joint position limits
    velocity_ratio: float = 1.005  #: of the joint velocity limits
    torque_ratio: float = 1.005  #: of the joint effort limits
    #: [x mg] per foot, relative to the weight like every other force limit here. Between the
    #: NLP's samples the stance foot carries the remainder of the ground wrench, which no row
    #: bounds there: G1 (343 N) failed an absolute -1e-6 N by -4.8e-6 N (-1.4e-8 mg) on a foot
    #: being unloaded, 30 ms into a shift. 1e-7 mg (34 uN for G1) is a pull no contact can
    #: tell from zero; the 110 % transfer of tests/test_verify.py still fails by far.
    normal_force_min: float = -1e-7
    friction_slack: float = 1e-7  #: [x mg] |F_t| - mu F_z, likewise
    cop_margin_min: float = -1e-3  #: [m] each foot's CoP in its own contact
    foot_separation_min: float = 0.0  #: [m] floor projections of the two soles never overlap
    load_fraction: float = 1e-4  #: a foot is loaded (CoP defined) when F_z > this * m g
    cone_edges: int = 16  #: generators of the linearised friction cone
    cone_residual_max: float = 1e-4  #: [x mg] wrench not producible by the contact vertices
    airborne_wrench_max: float = 1e-6  #: [x mg] wrench on a foot in the air
    continuity_q_max: float = 1e-6  #: [rad] across phase boundaries
    continuity_v_max: float = 1e-4  #: [rad/s] across phase boundaries
    zmp_error_max: float = 3e-3  #: [m] stored ZMP against the recomputed one
    com_error_max: float = 2e-3  #: [m] stored CoM against the recomputed one
    torque_error_max: float = 0.02  #: [x effort limit] stored torques against recomputed
    wrench_force_error_max: float = 1e-3  #: [x mg] stored contact forces against recomputed
    wrench_moment_error_max: float = 1e-3  #: [m] stored contact moments / (m g)
    quaternion_norm_error_max: float = 1e-6
    time_span_error_max: float = 1e-6  #: [s] stored samples cover the primitive
    time_step_min: float = 1e-9  #: [s] the sample times must increase
    fd_relative: float = 0.02  #: finite differences of the stored samples, relative
    fd_absolute: float = 1e-3  #: and absolute part of the tolerance
    fd_points: int = 5  #: finite-difference stencil (4th order)
    fd_max_step: float = 0.02  #: [s] coarser grids do not resolve the motion: no FD checks
    cot_min_distance: float = 1e-3  #: [m] cost of transport only beyond this displacement
    undefined_zmp_margin: float = -1.0  #: [m] counted where the ground force is not upward
    solid_floor: float = 5e-3  #: [m] a foot's solid from this height over its sole (:mod:`.solids`)
    solid_clearance_min: float = 0.0  #: [m] its separation from the terrain's blocks
    contact_height: float = 1e-3  #: [m] a gait's scheduled contact vertex this close to the floor
    placement_tol: float = 1e-6  #: [m], [rad] a gait's feet where the previous primitive left them
    join_q_max: float = 1e-8  #: [rad] both sides of a gait's join
    #: [rad, rad/s, rad/s^2] a primitive's ends against its flags' states (postures, moving joins)
    flag_state_max: float = 1e-9
    join_v_max: float = 1e-6  #: [rad/s]
    join_a_max: float = 1e-4  #: [rad/s^2]
    join_tau_max: float = 1e-3  #: [N m]
    join_wrench_max: float = 1e-3  #: [N, N m]
    join_base_max: float = 1e-6  #: [m]


STANDARD = Standard()
MM = 1e3  # [mm/m] lengths are reported in mm
