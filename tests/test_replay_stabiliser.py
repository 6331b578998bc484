"""Opt-in foot-placement re-anchoring of the replay (``simulate --stabilise``)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from wpsynth.cli import main
from wpsynth.library.database import write_primitives
from wpsynth.model.robot import Biped
from wpsynth.replay import SimulationParameters, infer_contacts, replay
from wpsynth.replay.criteria import FEET
from wpsynth.replay.replay import check_samples
from wpsynth.replay.stabiliser import FootAnchoring, _ramped

SAMPLE_DT = 0.005


@pytest.fixture(scope="module")
def samples(tulip, tulip_step):
    prim, _ = tulip_step
    return check_samples(tulip, prim.sample(tulip, SAMPLE_DT))


def _anchoring(biped: Biped, s: dict) -> FootAnchoring:
    ts = s["t"] - s["t"][0]
    return FootAnchoring(biped, s, infer_contacts(biped, s), ts, s["joint_position"], ramp=0.0)


def _poses(biped: Biped, q: np.ndarray) -> tuple[pin.SE3, tuple[pin.SE3, pin.SE3]]:
    m, d = biped.model, biped.model.createData()
    pin.framesForwardKinematics(m, d, q)
    return d.oMi[1].copy(), tuple(d.oMf[biped.sole_frame_ids[f]].copy() for f in FEET)


def test_ramp():
    t = np.arange(10) * 0.01
    on = np.array([0, 0, 1, 1, 1, 1, 0, 0, 0, 0], bool)
    w = _ramped(on, t, 0.03)
    assert np.allclose(w, [0, 0, 0, 1 / 3, 2 / 3, 1, 1, 2 / 3, 1 / 3, 0]), w


def test_offset_is_zero_on_the_reference(tulip, samples):
    a = _anchoring(tulip, samples)
    for i in (0, len(samples["t"]) // 2, len(samples["t"]) - 1):
        q = tulip.configuration(
            samples["joint_position"][i], samples["base_position"][i], samples["base_quaternion"][i]
        )
        base, soles = _poses(tulip, q)
        dq = a.offset(i, base, soles)
        assert np.abs(dq).max() < 1e-9, f"{i=} {dq=}"


def test_offset_moves_the_soles_to_their_targets(tulip, samples):
    """Independent reference: forward kinematics of ``q_ref + dq`` (not the Jacobian) puts a
    swing sole at its stored world pose seen from the displaced base, and a stance leg's base
    at its stored world pose seen from the displaced sole (to first order in the error).
    """
    a = _anchoring(tulip, samples)
    i = len(samples["t"]) // 2
    qj = samples["joint_position"][i]
    q = tulip.configuration(qj, samples["base_position"][i], samples["base_quaternion"][i])
    base_ref, soles_ref = _poses(tulip, q)
    err = pin.exp6(np.array([2e-3, -1.5e-3, 1e-3, 3e-3, -2e-3, 1e-3]))
    base_sim = base_ref * err  # a displaced and tilted base
    soles_sim = tuple(s * pin.exp6(np.array([1e-3, 2e-3, 0, 0, 0, 2e-3])) for s in soles_ref)
    dq = a.offset(i, base_sim, soles_sim)
    # FK of the corrected joints, base at the reference pose: the relative base->sole poses
    _, soles_new = _poses(tulip, tulip.configuration(qj + dq, q[:3], q[3:7]))
    for j, _f in enumerate(FEET):
        rel_new = base_ref.actInv(soles_new[j])
        if a.stance[i, j] > 0.5:
            want = base_ref.actInv(soles_sim[j])
        else:
            want = base_sim.actInv(soles_ref[j])
        e = np.abs(pin.log6(want.actInv(rel_new)).vector).max()
        moved = np.abs(pin.log6(base_ref.actInv(soles_ref[j]).actInv(want)).vector).max()
        assert moved > 1e-3 and e < 2e-2 * moved, f"{j=} {e=} {moved=}"


def test_stabilised_replay_passes_and_is_opt_in(tmp_path, tulip, tulip_step, samples, capsys):
    plain = replay(tulip, samples)
    again = replay(tulip, samples, params=SimulationParameters(stabilise=False))
    stab = replay(tulip, samples, params=SimulationParameters(stabilise=True))
    assert np.array_equal(plain.trace.qpos, again.trace.qpos)  # the default is the open loop
    assert stab.passed, stab.summary()
    assert not np.array_equal(plain.trace.qpos, stab.trace.qpos)

    class _Passed:
        passed = True

        def to_dict(self) -> dict:
            return {"passed": True}

    prim, _ = tulip_step
    path = tmp_path / "db.h5"
    write_primitives(path, tulip, [(prim, samples, _Passed())])
    assert main(["simulate", str(path), "--stabilise"]) == 0
    assert "1 of 1 replays passed" in capsys.readouterr().out
