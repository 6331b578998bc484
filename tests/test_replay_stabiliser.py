"""Opt-in foot-placement re-anchoring of the replay (``simulate --stabilise``)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from wpsynth.cli import main
from wpsynth.library.store import write_primitives
from wpsynth.model.robot import Biped
from wpsynth.replay import SimulationParameters, infer_contacts, replay
from wpsynth.replay.criteria import FEET
from wpsynth.replay.replay import check_samples
from wpsynth.replay.stabiliser import FootAnchoring, load_share

SAMPLE_DT = 0.005


@pytest.fixture(scope="module")
def samples(tulip, tulip_step):
    prim, _ = tulip_step
    return check_samples(tulip, prim.sample(tulip, SAMPLE_DT))


def _anchoring(biped: Biped, s: dict) -> FootAnchoring:
    ts = s["t"] - s["t"][0]
    return FootAnchoring(biped, s, infer_contacts(biped, s), ts, s["joint_position"])


def _poses(biped: Biped, q: np.ndarray) -> tuple[pin.SE3, tuple[pin.SE3, pin.SE3]]:
    m, d = biped.model, biped.model.createData()
    pin.framesForwardKinematics(m, d, q)
    return d.oMi[1].copy(), tuple(d.oMf[biped.sole_frame_ids[f]].copy() for f in FEET)


def test_load_share(tulip, samples):
    c = infer_contacts(tulip, samples)
    w = load_share(c)
    fz = c.normal_force
    assert np.all((w >= 0) & (w <= 1))
    both = c.loaded.all(axis=1)
    assert both.any() and (~both).any()  # the step has double and single support
    assert np.allclose(w[both], fz[both] / fz[both].sum(axis=1, keepdims=True))
    one = c.loaded.sum(axis=1) == 1
    assert np.array_equal(w[one], c.loaded[one].astype(float))  # 1 on the stance foot, 0 swing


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
    single = np.flatnonzero(np.all((a.stance == 0) | (a.stance == 1), axis=1))
    i = single[len(single) // 2]  # a single-support sample: pure swing and pure stance targets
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


def _free_sole_drift(tulip, a: FootAnchoring, i: int, j: int, n: int) -> np.ndarray:
    """Sole error (6-D, sole frame) of leg ``j`` over ``n`` passes of the loop of a sole the
    floor does not hold: the base is displaced and stays, the sole goes where forward kinematics
    of the corrected joints puts it from the actual base, and is fed back as ``soles_sim``."""
    qj = a.q_ref[i]
    q = tulip.configuration(qj, a.base_p[i], a.base_q[i])
    base_ref, soles_ref = _poses(tulip, q)
    base_sim = base_ref * pin.exp6(np.array([1e-3, -1e-3, 0.5e-3, 0, 0, 2e-3]))
    soles = list(soles_ref)
    out = []
    for _ in range(n):
        dq = a.offset(i, base_sim, tuple(soles))
        _, soles_new = _poses(tulip, tulip.configuration(qj + dq, q[:3], q[3:7]))
        rel = base_ref.actInv(soles_new[j])  # the relative pose the corrected joints give
        soles[j] = base_sim * rel
        out.append(pin.log6(soles_ref[j].actInv(soles[j])).vector)
    return np.array(out)


def test_free_sole_does_not_integrate_the_base_error(tulip, samples):
    """The failure of the binary stance weight (TULip's static walk fell at 56.4 s): a sole
    the stored contacts call loaded but the floor does not hold (a lightly loaded foot that
    bounced after the heel strike) had a stance target that followed the sole, so the base error
    was added to the sole at every pass, without bound. With the load share ``w`` the increments
    shrink by ``w`` per pass and the sole settles at ``w / (1 - w)`` times the base error seen
    at the sole (closed form of the linearised loop), checked here by forward kinematics.
    """
    a = _anchoring(tulip, samples)
    w = a.stance
    light = np.flatnonzero((w.min(axis=1) > 0.05) & (w.min(axis=1) < 0.3))
    assert len(light), "the step has a double support with a lightly loaded foot"
    i = light[len(light) // 2]
    j = int(np.argmin(w[i]))
    wj = w[i, j]
    e = _free_sole_drift(tulip, a, i, j, 40)
    inc = np.linalg.norm(np.diff(e, axis=0), axis=1)
    assert np.allclose(inc[1:6] / inc[:5], wj, rtol=0.05), (wj, inc[:6])
    # base error seen at the sole: the first swing-only pass moves the sole by (1 - w) of it
    beta = e[0] / wj  # first pass from the stored sole: e_1 = w * beta
    assert np.allclose(e[-1], wj / (1 - wj) * beta, atol=0.05 * np.abs(beta).max() * wj)
    # the former binary weight on the same foot: the sole drifts by the whole base error per pass
    a.stance = a.stance.copy()
    a.stance[i, j] = 1.0
    e1 = _free_sole_drift(tulip, a, i, j, 10)
    inc1 = np.linalg.norm(np.diff(e1, axis=0), axis=1)
    assert np.all(inc1 > 0.95 * np.linalg.norm(e1[0])), inc1  # no decay: a neutral mode
    assert np.linalg.norm(e1[-1]) > 9 * np.linalg.norm(e1[0])


@pytest.mark.slow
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


def test_base_reference_ignores_the_quaternion_sign(tulip, samples):
    """``q`` and ``-q`` are one rotation, and a stored walk may switch between them (the goal
    behind the robot does, at a heading of 180 deg). The re-anchoring's interpolated base
    orientation must not pass through the zero quaternion there: with the stored signs flipped
    from the middle on, its rotations equal those of the unflipped samples (rotation matrices
    compared, so the sign does not matter).
    """
    from wpsynth.motion.primitive import quaternion_matrices

    flipped = dict(samples)
    Q = samples["base_quaternion"].copy()
    Q[len(Q) // 2 :] *= -1.0
    flipped["base_quaternion"] = Q
    ts = samples["t"] - samples["t"][0]
    t_mid = 0.5 * (ts[1:] + ts[:-1])  # between the samples, where the sign matters
    q_ref = samples["joint_position"][:-1]
    a, b = (
        FootAnchoring(tulip, s, infer_contacts(tulip, s), t_mid, q_ref) for s in (samples, flipped)
    )
    R_a, R_b = quaternion_matrices(a.base_q), quaternion_matrices(b.base_q)
    assert np.abs(R_a - R_b).max() < 1e-12
    assert np.all(np.sum(b.base_q[1:] * b.base_q[:-1], axis=1) > 0.99)
