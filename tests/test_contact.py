"""The landing and held-contact checks (wpsynth.check.contact) against closed-form geometry."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from wpsynth.check.contact import contact_checks, skim_stretches
from wpsynth.check.grid import other_anchors
from wpsynth.check.standard import MM, STANDARD
from wpsynth.model.robot import HEEL_VERTICES, Side
from wpsynth.model.trajectory import PiecewiseBezier
from wpsynth.motion.primitive import PhaseContact, Primitive, PrimitiveKind, rooted_base_states

DT = 1e-3  # [s] the verifier's grid
T_DOWN = 0.3  # [s] touch-down of the synthetic landings
DESCENT = 0.02  # [m/s] vertical speed of the synthetic landings


def other_sole_corners(prim: Primitive, biped, t: np.ndarray) -> np.ndarray:
    """World positions (N x 4 x 3) [m] of the other sole's corners at times ``t`` [s]: pinocchio
    forward kinematics of ``prim.joints`` rooted at the stance sole, frame by frame (the
    reference the verifier's recomputation is checked against here).
    """
    m, d = biped.model, biped.model.createData()
    qj = prim.joints.evaluate(np.asarray(t, float))
    zero = np.zeros_like(qj)
    q, _, _ = rooted_base_states(biped, prim.stance, qj, zero, zero)
    fid = biped.sole_frame_ids[prim.other]
    verts = np.column_stack([biped.foot.vertices(prim.other), np.zeros(4)])
    out = np.zeros((len(q), 4, 3))
    for i, qi in enumerate(q):
        pin.framesForwardKinematics(m, d, qi)
        out[i] = d.oMf[fid].translation + verts @ d.oMf[fid].rotation.T
    return out


def _checks(prim: Primitive, t: np.ndarray, corners: np.ndarray) -> dict:
    """The contact checks of ``prim``'s other sole at ``corners`` on ``t``, its schedule's
    anchors from the primitive's phases."""
    anchors = other_anchors(prim, prim.joints.phase_of(t))
    return contact_checks(t, corners, anchors, prim.other)


def _descent(t: np.ndarray, speed_xy: float) -> tuple[np.ndarray, np.ndarray]:
    """A corner coming down at ``DESCENT`` m/s onto x = 0 at ``T_DOWN``, moving along x at
    ``speed_xy`` meanwhile, resting there afterwards: its (N x 2) xy and (N) z.
    """
    tau = np.minimum(t - T_DOWN, 0.0)
    xy = np.column_stack([speed_xy * tau, np.zeros_like(t)])
    return xy, -DESCENT * tau


@pytest.mark.parametrize("speed_xy", [0.0, 0.002, 0.05])
def test_travel_near_the_floor_is_the_closed_form(speed_xy):
    # z < band from T_DOWN - band / DESCENT on: the corner travels speed_xy * band / DESCENT there
    t = np.arange(0.0, 0.5 + DT / 2, DT)
    xy, z = _descent(t, speed_xy)
    stretches = skim_stretches(xy, z, t >= T_DOWN, STANDARD.landing_band)
    exact = speed_xy * STANDARD.landing_band / DESCENT
    assert len(stretches) == 1, f"{stretches=}"
    first, last, travel, kind = stretches[0]
    assert kind == "landing" and t[last + 1] == pytest.approx(T_DOWN), f"{t[last]=}"
    # the grid enters the band at most one step late
    assert exact - speed_xy * DT - 1e-12 <= travel <= exact + 1e-12, f"{travel=} {exact=}"


def test_lift_off_and_mid_air_stretches():
    # rising at 0.1 m/s from a contact that ends at 0.05 s: a lift-off, travelling at 0.1 m/s
    # until z = band; a dip from 5 mm to 0.5 mm in mid-air and out again: a mid-air one
    t = np.arange(0.0, 0.2 + DT / 2, DT)
    dip = 0.005 - 0.0045 * np.sin(np.pi * np.clip(t - 0.1, 0.0, 0.1) / 0.1)
    z = np.where(t < 0.05, 0.0, np.where(t < 0.1, 0.1 * (t - 0.05), dip))
    xy = np.column_stack([0.1 * t, np.zeros_like(t)])
    out = skim_stretches(xy, z, t < 0.05 - DT / 2, STANDARD.landing_band)
    assert [kind for *_, kind in out] == ["lift-off", "mid-air"], f"{out=}"
    rise = STANDARD.landing_band / 0.1
    assert out[0][2] == pytest.approx(0.1 * rise, abs=0.1 * DT), f"{out[0]=}"
    # mid-air: z < band while sin > (5 mm - band) / 4.5 mm, for (1 - 2 asin(that) / pi) * 0.1 s
    inside = (1 - 2 * np.arcsin((0.005 - STANDARD.landing_band) / 0.0045) / np.pi) * 0.1
    assert out[1][2] == pytest.approx(0.1 * inside, abs=0.1 * 2 * DT), f"{out[1]=}"


def _primitive(duration: float = 0.5) -> Primitive:
    """A stand-in primitive: the other foot in the air until ``T_DOWN``, then on its heel edge
    (joints unused: the checks read the corners they are given).
    """
    times = np.array([0.0, T_DOWN, duration])
    joints = PiecewiseBezier(times, (np.zeros((1, 1)), np.zeros((1, 1))))
    heel = np.zeros((2, 3))
    heel[:, 1] = (0.05, -0.05)  # corners 3 and 0, in HEEL_VERTICES order
    return Primitive(
        name="synthetic",
        kind=PrimitiveKind.STEP,
        stance=Side.LEFT,
        joints=joints,
        other_forces=[None, None],
        contacts=[
            PhaseContact("swing", (), np.zeros((0, 3))),
            PhaseContact("post_swing", HEEL_VERTICES, heel),
        ],
        start_flag="a",
        end_flag="b",
    )


def _corners(t: np.ndarray, speed_xy: float, hover: float, slide: float) -> np.ndarray:
    """Four corners coming down together onto the heel points (toe corners 0.2 m ahead), the
    heel corners ``hover`` above their points and sliding ``slide`` m/s along x once down.
    """
    xy, z = _descent(t, speed_xy)
    V = np.zeros((len(t), 4, 3))
    after = np.maximum(t - T_DOWN, 0.0)
    for k, (x0, y0) in enumerate(((0.0, -0.05), (0.2, -0.05), (0.2, 0.05), (0.0, 0.05))):
        V[:, k, 0] = x0 + xy[:, 0] + slide * after
        V[:, k, 1] = y0
        V[:, k, 2] = z + (hover if k in HEEL_VERTICES else 0.0) * (t >= T_DOWN)
    return V


def test_a_skimming_landing_fails_and_a_vertical_one_passes():
    prim = _primitive()
    t = np.arange(0.0, prim.duration + DT / 2, DT)
    # 0.05 m/s along x while descending at 0.02 m/s: 5 mm in the 2 mm band
    skim = _checks(prim, t, _corners(t, 0.05, 0.0, 0.0))
    exact = 0.05 * STANDARD.landing_band / DESCENT
    assert not skim["landing_travel"].passed
    assert abs(skim["landing_travel"].worst - MM * exact) <= MM * 0.05 * DT + 1e-9
    assert "landing" in skim["landing_travel"].detail
    down = _checks(prim, t, _corners(t, 0.0, 0.0, 0.0))
    assert down["landing_travel"].passed and down["landing_travel"].worst == 0.0
    assert down["contact_hover"].passed and down["contact_hover"].worst == pytest.approx(0.0)
    assert down["contact_slide"].passed and down["contact_slide"].worst == pytest.approx(0.0)


def test_a_hovering_or_sliding_contact_fails():
    prim = _primitive()
    t = np.arange(0.0, prim.duration + DT / 2, DT)
    # the heel 0.2 mm above its points: hover 0.2 mm
    hover = _checks(prim, t, _corners(t, 0.0, 2e-4, 0.0))
    assert not hover["contact_hover"].passed
    assert hover["contact_hover"].worst == pytest.approx(0.2, abs=1e-9)
    # sliding 2 mm/s for 0.2 s: 0.4 mm at the end
    slide = _checks(prim, t, _corners(t, 0.0, 0.0, 2e-3))
    assert not slide["contact_slide"].passed
    assert slide["contact_slide"].worst == pytest.approx(MM * 2e-3 * (prim.duration - T_DOWN))
    assert slide["contact_slide"].where == pytest.approx(prim.duration)


def test_a_small_step_lands_onto_the_floor(tulip, tulip_step):
    """The NLP's landing rows, recomputed with pinocchio at its samples, and the dense check."""
    from problems import small_step_spec
    from wpsynth.synthesis import rows
    from wpsynth.synthesis.layouts import Contact, layout_of

    prim, res = tulip_step
    ipopt_tol = 1e-7  # [m] Ipopt's constr_viol_tol
    assert res.found, res.status
    spec = small_step_spec("tulip")
    names = [lay.name for lay in layout_of(spec)]
    ip = names.index("swing")
    t0, t1 = prim.phase_times[ip : ip + 2]
    s = np.sort(np.append(np.linspace(0.0, 1.0, spec.phases["swing"].samples), 0.5))
    V = other_sole_corners(prim, tulip, t0 + s * (t1 - t0))
    heel = np.asarray(HEEL_VERTICES)
    points = prim.contacts[ip + 1].other_points  # where the heel edge lands
    # the coordinates the heel contact holds (the second corner's y follows from the first's)
    held = [(off // 3, off % 3) for off in rows.SampleRows.hold_rows(Contact.HEEL).values()]
    held = [(i, c) for i, c in held if c < 2]
    assert len(held) == 3, f"{held=}"
    # the heel corners over their landing points at the last samples before the touch-down
    for k in range(len(s) - 1 - rows.LANDING_SAMPLES, len(s) - 1):
        err = max(abs(V[k, heel[i], c] - points[i, c]) for i, c in held)
        assert err <= rows.VERTICAL_BAND + ipopt_tol, f"sample {k} (s={s[k]:.3f}): {err=}"
    # every corner at least SWING_HEIGHT up at the samples up to the first of them
    lowest = V[1 : len(s) - rows.LANDING_SAMPLES, :, 2].min()
    assert lowest >= rows.SWING_HEIGHT - ipopt_tol, f"{lowest=}"
    # the heel edge at rest at the touch-down: backward differences of its corners
    h = 1e-4
    W = other_sole_corners(prim, tulip, np.array([t1 - 2 * h, t1 - h, t1]))
    speed = np.abs(W[2, heel] - W[1, heel]).max() / h
    accel = np.abs(W[2, heel] - 2 * W[1, heel] + W[0, heel]).max() / h**2
    assert speed < 1e-4 and accel < 0.05, f"{speed=} m/s {accel=} m/s^2"
    # and densely: no skimming into the touch-down
    t = np.linspace(0.0, prim.duration, int(np.ceil(prim.duration / DT - 1e-9)) + 1)
    checks = _checks(prim, t, other_sole_corners(prim, tulip, t))
    assert checks["landing_travel"].passed, checks["landing_travel"].line()
    # the verifier's own row, from its recomputed corners and its grid's schedule, agrees
    from wpsynth.check.verify import verify

    rep = verify(prim, tulip)
    for name in ("landing_travel", "contact_hover", "contact_slide"):
        assert rep.checks[name].worst == pytest.approx(checks[name].worst, abs=1e-9), name


def test_the_swing_height_is_the_bound_of_the_swing_rows(tulip_synth):
    """A spec's ``swing_height`` bounds every swing corner row that held the default 1 mm (and
    the clearance row from below where it is higher); the default spec names no field, so its
    hash is the one of before the field."""
    from problems import small_step_spec
    from wpsynth.synthesis import rows

    spec = small_step_spec("tulip")
    high = spec.with_changes(swing_height=2.5e-3)
    assert "swing_height" not in spec.to_data() and high.to_data()["swing_height"] == 2.5e-3
    assert high.spec_hash != spec.spec_hash
    nlp = tulip_synth.build(spec)
    Q0, Q3 = tulip_synth.boundary(spec)
    contacts = tulip_synth.contacts(spec, Q0, Q3)
    _, lb, ub = tulip_synth.parameters(spec, nlp, contacts)
    _, lb_high, ub_high = tulip_synth.parameters(high, nlp, contacts)
    # global row numbers of the swing corners' heights at the samples before the landing ones
    swing = np.array([r for r, at in nlp.rows.dynamic["swing_z"] if at[-1] == "high"])
    assert swing.size > 0
    np.testing.assert_array_equal(lb[swing], rows.SWING_HEIGHT)
    np.testing.assert_array_equal(lb_high[swing], 2.5e-3)
    other = np.setdiff1d(np.arange(lb.size), swing)
    np.testing.assert_array_equal(lb_high[other], lb[other])
    np.testing.assert_array_equal(ub_high, ub)
