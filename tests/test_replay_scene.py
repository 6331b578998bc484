"""MuJoCo replay in a walk's scene: the scene's geoms, a robot standing on a box top, a box
that touches a leg (``scene_contact``), the ground under the soles, the CLI.
"""

from __future__ import annotations

import math

import h5py
import mujoco
import numpy as np
import pinocchio as pin
import pytest

from problems import standing_samples
from wpsynth.cli import main
from wpsynth.errors import SimulationError
from wpsynth.library.store import write_primitives
from wpsynth.model.robot import Biped, Side
from wpsynth.replay import build_sim_model, infer_contacts, mjcf_from_biped, replay, set_state
from wpsynth.replay.criteria import ground_height
from wpsynth.replay.mjcf import SLOPE_THICKNESS, leg_geom_names
from wpsynth.walk.obstacles import Obstacles, Rectangle
from wpsynth.walk.scene import Scene, Slope, Solid, load_scene, write_scene

#: [m] the tread the robot stands on in these tests
TREAD = 0.08


def _stand(tulip: Biped, height: float = 0.0) -> dict:
    """0.5 s of standing still at the nominal posture with the soles at z = ``height``
    (:func:`problems.standing_samples`)."""
    return standing_samples(tulip, height)


#: a platform under both soles of the standing posture (soles: x -0.04..0.10, |y| <= 0.125)
PLATFORM = Scene(boxes=(Solid((0.03, 0.0), (0.4, 0.5, TREAD)),), source="platform")


def _geom(sim, name: str) -> int:
    g = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_GEOM, name)
    assert g >= 0, f"no geom {name}"
    return g


def test_scene_geoms_in_the_model(tulip):
    """Boxes, step-overs and slopes are static world geoms of the right size and placement;
    the slope's top face is its plane; the legs get collision geoms; flat scenes change nothing.
    """
    scene = Scene(
        boxes=(Solid((1.0, 0.5), (0.3, 0.8, 0.1), 30.0), Solid((2.0, 0.0), (0.25, 0.8, 0.04))),
        step_overs=(Solid((3.0, 0.0), (0.06, 0.8, 0.04)),),
        slopes=(Slope((4.0, -0.5), (0.7, 0.8), 10.0, 0.2, 45.0),),
    )
    sim = build_sim_model(tulip, scene=scene)
    m, d = sim.model, mujoco.MjData(sim.model)
    mujoco.mj_forward(m, d)
    assert sorted(sim.scene_geom_ids.values()) == sorted(
        ["box[0]", "box[1]", "step_over[0]", "slope[0]"]
    )
    for name, solid in (("box[0]", scene.boxes[0]), ("box[1]", scene.boxes[1]),
                        ("step_over[0]", scene.step_overs[0])):  # fmt: skip
        g = _geom(sim, name)
        assert m.geom_bodyid[g] == 0 and m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX, name
        np.testing.assert_allclose(m.geom_size[g], 0.5 * np.array(solid.size), atol=1e-12)
        np.testing.assert_allclose(d.geom_xpos[g], [*solid.center, 0.5 * solid.height], atol=1e-12)
        x_axis = d.geom_xmat[g].reshape(3, 3)[:, 0]
        yaw = math.radians(solid.yaw)
        np.testing.assert_allclose(x_axis, [math.cos(yaw), math.sin(yaw), 0.0], atol=1e-12)
        assert (m.geom_contype[g], m.geom_conaffinity[g]) == (1, 3), name
    # the slope: a SLOPE_THICKNESS box whose top face's corners lie on the slope's plane
    s, g = scene.slopes[0], _geom(sim, "slope[0]")
    R, c, half = d.geom_xmat[g].reshape(3, 3), d.geom_xpos[g], m.geom_size[g]
    assert half[2] == pytest.approx(0.5 * SLOPE_THICKNESS)
    np.testing.assert_allclose(R[:, 2], s.normal, atol=1e-12)
    for sx, sy in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
        corner = c + R @ (half * [sx, sy, 1.0])
        plane = np.array([*s.center, s.height])
        assert abs((corner - plane) @ s.normal) < 1e-12, (sx, sy)
        assert ground_height(scene, corner[:2]) == pytest.approx(corner[2], abs=1e-9)
    # the legs' collision geoms touch scene geoms (bit 2) only
    assert sorted(sim.leg_geom_ids.values()) == sorted(leg_geom_names())
    for g in sim.leg_geom_ids:
        assert (m.geom_contype[g], m.geom_conaffinity[g]) == (2, 0)
    floor = _geom(sim, "floor")
    assert not (m.geom_contype[floor] & 2) and not (m.geom_conaffinity[floor] & 2)
    # no scene, an empty one or keep-out regions only: the flat-ground model, unchanged
    flat = mjcf_from_biped(tulip)
    keep_out = Scene(keep_out=Obstacles(0.05, (Rectangle((1.0, 0.0), (0.3, 0.3)),)))
    assert mjcf_from_biped(tulip, scene=Scene()) == flat
    assert mjcf_from_biped(tulip, scene=keep_out) == flat
    assert build_sim_model(tulip, scene=keep_out).leg_geom_ids == {}


def test_ground_height():
    """The highest box top or slope plane containing a point, else the floor."""
    scene = Scene(
        boxes=(Solid((0.0, 0.0), (1.0, 1.0, 0.1)), Solid((0.0, 0.0), (0.2, 0.2, 0.3), 45.0)),
        slopes=(Slope((2.0, 0.0), (1.0, 1.0), 10.0, 0.5),),
    )
    xy = np.array([[0.4, 0.4], [0.0, 0.13], [0.0, 0.15], [0.6, 0.0], [2.3, 0.2], [1.0, 5.0]])
    want = [0.1, 0.3, 0.1, 0.0, 0.5 + 0.3 * math.tan(math.radians(10.0)), 0.0]
    np.testing.assert_allclose(ground_height(scene, xy), want, atol=1e-12)
    assert np.array_equal(ground_height(None, xy), np.zeros(len(xy)))


def test_standing_on_a_box_top(tulip):
    """The standing posture on a 0.08 m platform: the stored corners are in contact on the
    tread, the platform carries the weight for 1000 steps, the soles neither lift nor sink
    against its top, and no leg geom touches it. Without the platform the same motion drops.
    """
    samples = _stand(tulip, TREAD)
    contacts = infer_contacts(tulip, samples, scene=PLATFORM)
    assert contacts.flat.all(), "both soles on the tread should be flat-loaded"
    assert not infer_contacts(tulip, samples).in_contact.any(), "in the air without the scene"
    sim = build_sim_model(tulip, scene=PLATFORM)
    rep = replay(tulip, samples, name="on a box", sim=sim)
    assert rep.passed and not rep.fell, rep.summary()
    sc = rep.criterion("scene_contact")
    assert sc.worst == 0.0 and sc.passed and not sc.detail, rep.summary()
    lift = rep.criterion("sole_lift")
    assert math.isfinite(lift.worst) and abs(lift.worst) < 1e-3, rep.summary()
    tr = rep.trace
    assert tr.corners[:, :, :, 2].min() > TREAD - 1e-3, "a sole sank into the tread"
    half = len(tr.t) // 2
    fz = tr.foot_force[half:, :, 2].sum(axis=1) / (tulip.mass * tulip.gravity)
    assert np.abs(fz - 1.0).max() < 0.01, f"the tread carries {fz.min()}..{fz.max()} of the weight"
    err = np.abs(tr.cop[half:] - samples["zmp"][0]).max()
    assert err < 2e-3, f"CoP on the tread {err=} m from the CoM projection"
    assert "scene_contact" in rep.summary() and "scene_contact" in rep.to_dict()["criteria"]
    # the same motion over flat ground falls the tread height: not a pass
    flat = replay(tulip, samples, name="in the air")
    assert not flat.passed and "scene_contact" not in flat.to_dict()["criteria"]
    # a model built without the scene is refused when the scene is given
    with pytest.raises(SimulationError, match="not built with the scene platform"):
        replay(tulip, samples, sim=build_sim_model(tulip), scene=PLATFORM)


def test_box_against_the_shank_is_a_scene_contact(tulip):
    """A 0.4 m box 2 mm ahead of the left toes (clear of the soles) reaches into the bent left
    knee by 3.5 mm (the shank's and the thigh's capsule ends): MuJoCo finds the contact at the
    standing posture, and ``scene_contact`` fails the replay naming the shank and the box, from
    the first step.
    """
    q = tulip.standing_base_on_soles(tulip.nominal_joints)
    data = tulip.model.createData()
    pin.framesForwardKinematics(tulip.model, data, q)
    toe_x = data.oMf[tulip.sole_frame_ids[Side.LEFT]].translation[0] + tulip.foot.toe
    box = Scene(boxes=(Solid((toe_x + 0.002 + 0.05, 0.08), (0.1, 0.1, 0.4)),), source="wall")
    sim = build_sim_model(tulip, scene=box)
    d = mujoco.MjData(sim.model)
    set_state(sim, d, q[:3], q[3:7], q[7:])
    mujoco.mj_forward(sim.model, d)
    pairs = {frozenset(int(g) for g in gg) for gg in d.contact.geom}
    left = {sim.leg_geom_ids[g] for p in pairs for g in p if g in sim.leg_geom_ids}
    assert "left_shank" in left and not {"right_shank", "right_thigh"} & left, left
    soles = set(sim.sole_geom_ids.values())
    assert not any(p & soles and _geom(sim, "box[0]") in p for p in pairs), "a sole on the box"
    rep = replay(tulip, _stand(tulip), name="knee on a box", sim=sim)
    sc = rep.criterion("scene_contact")
    assert not rep.passed and not sc.passed and sc.worst > 0.0, rep.summary()
    assert sc.time == 0.0 and "left_shank on box[0] from t = 0.000 s" in sc.detail, sc.detail
    assert any(f.startswith("scene_contact =") and "left_shank" in f for f in rep.failures())


def test_leg_geoms_change_nothing_away_from_the_scene(tulip):
    """The stand on the floor beside a box that nothing touches: the same trace, bit for bit,
    as in the flat-ground model (the leg geoms have no mass and touch only scene geoms).
    """
    samples = _stand(tulip)
    far = Scene(boxes=(Solid((0.5, 0.0), (0.1, 0.1, 0.4)),))
    a, b = replay(tulip, samples, scene=far), replay(tulip, samples)
    assert a.criterion("scene_contact").worst == 0.0 and a.passed, a.summary()
    for k in ("qpos", "corners", "foot_force", "foot_moment", "cop", "torque"):
        assert np.array_equal(getattr(a.trace, k), getattr(b.trace, k)), k
    assert [repr(c) for c in a.criteria if c.name != "scene_contact"] == list(map(repr, b.criteria))


def test_walk_with_a_stored_scene_replays_in_it(tmp_path, tulip, capsys):
    """``wpsynth simulate`` builds the scene stored with a walk into the model: the stand on
    the platform passes there, and fails in the model of the flat-ground walk beside it.
    """
    path = tmp_path / "walks.h5"
    write_primitives(path, tulip, [])
    samples = _stand(tulip, TREAD)
    with h5py.File(path, "a") as f:
        for name in ("on_box", "no_scene"):
            g = f.create_group(f"walks/{name}/samples")
            for k, v in samples.items():
                g.create_dataset(k, data=v)
        write_scene(f["walks/on_box"], PLATFORM)
    assert main(["simulate", str(path), "--walk", "on_box"]) == 0
    out = capsys.readouterr().out
    assert "walk on_box: PASSED" in out and "scene_contact" in out, out
    assert "scene platform: 1 box(es), 0 step-over(s), 0 slope(s) in the model" in out, out
    assert main(["simulate", str(path)]) == 3
    out = capsys.readouterr().out
    assert "walk no_scene: FAILED" in out and "1 of 2 replays passed" in out, out


def test_project_scenes_build(tulip):
    """Every scene file of the project compiles into a model with all its geoms."""
    from problems import PROBLEMS

    for path in [*sorted((PROBLEMS / "tulip" / "scenes").glob("*.toml")),
                 PROBLEMS / "talos" / "scenes" / "stairs.toml"]:  # fmt: skip
        scene = load_scene(path)
        sim = build_sim_model(tulip, scene=scene)
        n = len(scene.boxes) + len(scene.step_overs) + len(scene.slopes)
        assert len(sim.scene_geom_ids) == n, path.name
        assert len(sim.leg_geom_ids) == (0 if scene.is_flat else 6), path.name
