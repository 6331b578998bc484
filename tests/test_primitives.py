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
    # through the policy of ``wpsynth solve`` and the build: at these few samples its heel
    # skims 0.71 mm into the touch-down between them, which the refinement removes
    from wpsynth.library.solving import solve_verified

    rec = solve_verified(spec)
    assert rec.ok, rec.why()
    rep = verify(rec.prim, tulip, rec.prim.sample(tulip, 0.005))  # again, independently
    assert rep.passed, rep.failures()


def test_the_readme_examples_second_primitive_is_a_015_step(tulip, tulip_synth, tulip_step):
    """The README's example, on the small step: the neighbour ``with_changes(step_length=0.15)``
    solved from the 0.20 m optimum is a 0.15 m step by the spec it stores (its text parses to
    a 0.15 m spec) and by its hash (that of a file saying 0.15), and its feet are 0.15 m apart
    at the end."""
    import re

    from wpsynth.synthesis import Neighbour
    from wpsynth.synthesis.spec import parse_spec

    prim, res = tulip_step
    spec = small_step_spec("tulip")
    near = spec.with_changes(step_length=0.15)
    prim15, res15 = tulip_synth.solve(near, warm_start=Neighbour(spec, res))
    assert res15.found, res15.status
    assert prim15.name == "step_left_L0.150"
    stored = parse_spec(prim15.spec_text, PROBLEMS / "tulip" / "x.toml")
    assert stored.step_length == 0.15 and stored == near
    src = PROBLEMS / "tulip" / "step_L0.20.toml"
    text = re.sub(r"(?m)^step_length = 0\.20", "step_length = 0.15", src.read_text())
    from_file = parse_spec(text, src).with_changes(phases=spec.phases)
    assert prim15.spec_hash == from_file.spec_hash != prim.spec_hash
    # independent of the spec: the swing sole ends 0.075 m ahead of the stance sole (L/2,
    # pinocchio's forward kinematics of the stored joint trajectory)
    import pinocchio as pin

    from wpsynth.motion.primitive import rooted_base_state

    qj = prim15.joints.evaluate([prim15.duration])[0]
    zero = np.zeros_like(qj)
    q = rooted_base_state(tulip, prim15.stance, qj, zero, zero)[0]
    pin.framesForwardKinematics(tulip.model, tulip.data, q)
    ids = tulip.sole_frame_ids
    swing = tulip.data.oMf[ids[prim15.stance.other]].translation
    stance = tulip.data.oMf[ids[prim15.stance]].translation
    assert swing[0] - stance[0] == pytest.approx(0.075, abs=1e-6)
