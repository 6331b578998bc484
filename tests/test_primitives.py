"""Primitive kinds beyond the step: ZMP shift, step-length transition, and how they join."""

from __future__ import annotations

import numpy as np
import pytest

from problems import PROBLEMS, small_shift_spec, small_step_spec
from wpsynth.check.verify import verify
from wpsynth.motion.primitive import PrimitiveKind
from wpsynth.synthesis.spec import PhaseSpec, load_spec


@pytest.fixture(scope="module")
def tulip_shift(tulip_synth):
    return tulip_synth.solve(small_shift_spec("tulip"))


def test_zmp_shift_solves_and_verifies(tulip, tulip_shift):
    prim, res = tulip_shift
    assert res.found, res.status
    assert prim.kind == "zmp_shift"
    samples = prim.sample(tulip, 0.005)
    rep = verify(prim, tulip, samples)
    assert rep.passed, rep.failures()
    # the ZMP travels from the centre of the rear (stance) sole to the centre of the front one
    c_stance = tulip.foot.vertices(prim.stance).mean(axis=0)
    c_other = prim.contacts[0].other_points[:, :2].mean(axis=0)
    assert np.linalg.norm(samples["zmp"][0] - c_stance) < 1e-6
    assert np.linalg.norm(samples["zmp"][-1] - c_other) < 1e-6
    # ... and at the end the whole weight rests on the front foot
    w_stance = samples[f"contact_wrench_{prim.stance.value}"]
    assert abs(w_stance[-1, 2]) < 1e-6 * tulip.mass * tulip.gravity


def test_step_and_shift_join_exactly(tulip, tulip_step, tulip_shift):
    step, _ = tulip_step
    shift, _ = tulip_shift
    assert step.end_flag == shift.start_flag
    assert step.stance == shift.stance  # both expressed in the right sole's frame
    a = step.sample(tulip, 0.005)
    b = shift.sample(tulip, 0.005)
    for key in ("joint_position", "base_position", "base_quaternion", "com", "zmp"):
        err = np.abs(a[key][-1] - b[key][0]).max()
        assert err < 1e-9, f"{key=} {err=}"
    for key in ("joint_velocity", "joint_acceleration"):
        assert np.abs(a[key][-1]).max() < 1e-9 and np.abs(b[key][0]).max() < 1e-9, key
    # the split of the weight (whole weight on the rear/stance foot) and so the torques
    for key in ("contact_wrench_left", "contact_wrench_right", "joint_torque"):
        err = np.abs(a[key][-1] - b[key][0]).max()
        assert err < 1e-6, f"{key=} {err=}"


def test_transition_spec_and_flags(tmp_path):
    spec = load_spec(PROBLEMS / "tulip" / "transition_left_L0.20_to_L0.25.toml")
    assert spec.kind is PrimitiveKind.TRANSITION
    assert spec.name == "transition_left_L0.200_to_L0.250"
    from wpsynth.synthesis.layouts import primitive_flags

    f0, f3 = primitive_flags(spec)
    assert "dx=0.1000" in str(f0) and "dx=0.1250" in str(f3)


@pytest.mark.slow
def test_transition_solves_and_verifies(tulip, tulip_synth):
    spec = load_spec(PROBLEMS / "tulip" / "transition_left_L0.20_to_L0.25.toml")
    small = small_step_spec("tulip")
    spec = spec.with_changes(
        phases={
            k: PhaseSpec(spec.phases[k].duration, v.degree, v.samples)
            for k, v in small.phases.items()
        }
    )
    prim, res = tulip_synth.solve(spec)
    assert res.found, res.status
    rep = verify(prim, tulip, prim.sample(tulip, 0.005))
    assert rep.passed, rep.failures()
