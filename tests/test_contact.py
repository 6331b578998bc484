"""The landing and held-contact checks (wpsynth.check.contact) against closed-form geometry."""

from __future__ import annotations

import numpy as np
import pytest

from wpsynth.check.contact import contact_checks, skim_stretches
from wpsynth.check.standard import MM, STANDARD
from wpsynth.model.robot import HEEL_VERTICES, Side
from wpsynth.model.trajectory import PiecewiseBezier
from wpsynth.motion.primitive import PhaseContact, Primitive, PrimitiveKind

DT = 1e-3  # [s] the verifier's grid
T_DOWN = 0.3  # [s] touch-down of the synthetic landings
DESCENT = 0.02  # [m/s] vertical speed of the synthetic landings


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
    # rising at 0.1 m/s from a contact that ends at 0.05 s: a lift-off, 2 mm of travel at 0.1 m/s
    # until z = band 20 ms later; a dip from 5 mm to 1 mm in mid-air and out again: a mid-air one
    t = np.arange(0.0, 0.2 + DT / 2, DT)
    dip = 0.005 - 0.004 * np.sin(np.pi * np.clip(t - 0.1, 0.0, 0.1) / 0.1)
    z = np.where(t < 0.05, 0.0, np.where(t < 0.1, 0.1 * (t - 0.05), dip))
    xy = np.column_stack([0.1 * t, np.zeros_like(t)])
    out = skim_stretches(xy, z, t < 0.05 - DT / 2, STANDARD.landing_band)
    assert [kind for *_, kind in out] == ["lift-off", "mid-air"], f"{out=}"
    rise = STANDARD.landing_band / 0.1
    assert out[0][2] == pytest.approx(0.1 * rise, abs=0.1 * DT), f"{out[0]=}"
    # mid-air: z < band while sin > 3/4, i.e. for (1 - 2 asin(3/4) / pi) * 0.1 s
    inside = (1 - 2 * np.arcsin(0.75) / np.pi) * 0.1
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
    skim = contact_checks(prim, None, t, _corners(t, 0.05, 0.0, 0.0))
    exact = 0.05 * STANDARD.landing_band / DESCENT
    assert not skim["landing_travel"].passed
    assert abs(skim["landing_travel"].worst - MM * exact) <= MM * 0.05 * DT + 1e-9
    assert "landing" in skim["landing_travel"].detail
    down = contact_checks(prim, None, t, _corners(t, 0.0, 0.0, 0.0))
    assert down["landing_travel"].passed and down["landing_travel"].worst == 0.0
    assert down["contact_hover"].passed and down["contact_hover"].worst == pytest.approx(0.0)
    assert down["contact_slide"].passed and down["contact_slide"].worst == pytest.approx(0.0)


def test_a_hovering_or_sliding_contact_fails():
    prim = _primitive()
    t = np.arange(0.0, prim.duration + DT / 2, DT)
    # the heel 0.2 mm above its points: hover 0.2 mm
    hover = contact_checks(prim, None, t, _corners(t, 0.0, 2e-4, 0.0))
    assert not hover["contact_hover"].passed
    assert hover["contact_hover"].worst == pytest.approx(0.2, abs=1e-9)
    # sliding 2 mm/s for 0.2 s: 0.4 mm at the end
    slide = contact_checks(prim, None, t, _corners(t, 0.0, 0.0, 2e-3))
    assert not slide["contact_slide"].passed
    assert slide["contact_slide"].worst == pytest.approx(MM * 2e-3 * (prim.duration - T_DOWN))
    assert slide["contact_slide"].where == pytest.approx(prim.duration)
