"""Slopes (issue 26): flags and specifications on a slope, a standing posture's contact forces
against gravity's closed forms along the slope's normal and tangent, a step up and down a slope
solved and verified (the work-energy theorem in the world, the slope its flags name checked by
the verifier), and the planner's walks on one slope.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from problems import PROBLEMS
from wpsynth.errors import PlanningError, SpecError
from wpsynth.library.graph import Edge, FlagGraph
from wpsynth.model.robot import Side
from wpsynth.model.terrain import slope_gravity
from wpsynth.motion.flags import PostureFlag, Weight, parse_flag
from wpsynth.motion.mirror import mirror_flag
from wpsynth.motion.primitive import PrimitiveKind, rooted_base_state
from wpsynth.synthesis.layouts import primitive_flags
from wpsynth.synthesis.spec import PhaseSpec, PrimitiveSpec, parse_spec

ROBOT = PROBLEMS / "tulip" / "robot.toml"
SMALL = {"pre_swing": PhaseSpec(0.3, 6, 8), "swing": PhaseSpec(0.6, 7, 12),
         "post_swing": PhaseSpec(0.3, 6, 8)}  # fmt: skip


# -- flags and specifications ------------------------------------------------------------------
def test_a_flag_names_the_slope_both_feet_stand_on():
    f = PostureFlag(0.16, Side.LEFT, 0.1, Weight.REAR, slope=-10.0)
    assert str(f) == "ds[front=left,dx=0.1000,w=0.1600,slope=-10.00,weight=rear]"
    assert parse_flag(str(f)) == f
    stand = PostureFlag(0.16, slope=5.0)
    assert str(stand) == "stand[w=0.1600,slope=+5.00]" and parse_flag(str(stand)) == stand
    # a sagittal mirror image keeps the slope, and so does a backward posture's form
    assert mirror_flag(f) == PostureFlag(0.16, Side.RIGHT, 0.1, Weight.REAR, slope=-10.0)
    back = PostureFlag.placed(0.16, Side.LEFT, -0.1, Weight.REAR, slope=5.0)
    assert back == PostureFlag(0.16, Side.RIGHT, 0.1, Weight.FRONT, slope=5.0)
    # level flags print and parse as before the field
    for text in ("stand[w=0.1600]", "ds[front=left,dx=0.1000,w=0.1600,weight=rear]"):
        assert str(parse_flag(text)) == text and parse_flag(text).slope == 0.0
    with pytest.raises(ValueError, match="parallel"):
        PostureFlag(0.16, Side.LEFT, 0.25, Weight.REAR, dz=0.08, slope=5.0)


SPEC = f"""
kind = "step"
robot = "{ROBOT.as_posix()}"
swing = "left"
step_length = 0.2
track_width = 0.16
{{extra}}
[phases.pre_swing]
duration = 0.3
degree = 6
samples = 8
[phases.swing]
duration = 0.6
degree = 7
samples = 12
[phases.post_swing]
duration = 0.3
degree = 6
samples = 8
"""


def test_a_spec_on_a_slope_names_it_in_its_flags_name_and_hash(tmp_path):
    spec = parse_spec(SPEC.format(extra="slope = -10.0"), tmp_path / "s.toml")
    assert spec.slope == -10.0 and spec.on_terrain
    assert spec.name == "step_left_L0.200_slope-10.0"
    assert {f.slope for f in primitive_flags(spec)} == {-10.0}
    assert parse_spec(spec.to_toml(), tmp_path / "s.toml") == spec  # the canonical text
    level = parse_spec(SPEC.format(extra=""), tmp_path / "s.toml")
    assert "slope" not in level.to_toml() and level.spec_hash != spec.spec_hash
    assert not level.on_terrain  # level specs keep their NLP and their hashes


@pytest.mark.parametrize(
    ("extra", "field"),
    [
        ("slope = 40.0", "slope"),  # beyond MAX_SLOPE
        ("slope = 5.0\nfrom_yaw = 10.0", "from_yaw"),  # feet on a slope stand parallel
        ("slope = 5.0\ntread = 0.1\nto_rise = 0.05", "slope"),  # not stairs too
    ],
)
def test_a_slope_spec_the_formulation_cannot_pose_is_one_error(tmp_path, extra, field):
    with pytest.raises(SpecError, match=field):
        parse_spec(SPEC.format(extra=extra), tmp_path / "s.toml")


# -- physics --------------------------------------------------------------------------------------
def _on_slope(biped, q_joints, stance: Side, slope: float):
    """Pinocchio ``q`` of a rest posture whose stance sole lies on the slope at the world
    origin: the rooted configuration turned about y by ``-slope`` (the slope rises along x).
    """
    q, _, _ = rooted_base_state(biped, stance, q_joints, 0.0 * q_joints, 0.0 * q_joints)
    R = pin.utils.rotate("y", -np.radians(slope))
    out = q.copy()
    out[:3] = R @ q[:3]
    out[3:7] = (pin.Quaternion(R) * pin.Quaternion(q[3:7])).coeffs()
    return out, R


@pytest.mark.parametrize("slope", [10.0, -5.0])
def test_a_standing_posture_on_a_slope_balances_gravity(tulip, slope):
    """The posture of ``stand`` on a slope, placed on that slope in a world with vertical
    gravity (pinocchio's rnea, not the leaning gravity the posture was solved under): the ground
    force is the weight, ``m g cos a`` along the slope's normal and ``m g sin a`` up along its
    tangent (closed forms), and its CoP on the slope is midway between the sole centres."""
    from wpsynth.synthesis.postures import PostureSolver, sole_centre

    solver = PostureSolver(tulip)
    post = solver.posture(PostureFlag(0.16, slope=slope))
    q, R = _on_slope(tulip, post.q_joints, post.stance, slope)
    m, d = tulip.model, tulip.model.createData()
    z = np.zeros(m.nv)
    pin.forwardKinematics(m, d, q)
    W = d.oMi[1].act(pin.Force(pin.rnea(m, d, q, z, z)[:6])).vector  # world, about the origin
    mg = tulip.mass * tulip.gravity
    a = np.radians(slope)
    np.testing.assert_allclose(W[:3], [0.0, 0.0, mg], atol=1e-9 * mg)
    f, moment = R.T @ W[:3], R.T @ W[3:]  # in the stance sole frame (its origin is the world's)
    assert f[2] == pytest.approx(mg * np.cos(a), rel=1e-12)  # along the normal
    assert f[0] == pytest.approx(mg * np.sin(a), rel=1e-12)  # along the tangent, up the slope
    assert abs(f[0]) / f[2] < tulip.friction  # friction holds it
    cop = np.array([-moment[1] / f[2], moment[0] / f[2]])
    other = post.other_sole_position[:2] + sole_centre(tulip, post.stance.other)
    np.testing.assert_allclose(cop, 0.5 * (sole_centre(tulip, post.stance) + other), atol=1e-8)
    level = solver.posture(PostureFlag(0.16))
    assert np.abs(post.q_joints - level.q_joints).max() > 0.02  # it leans: another posture


def _slope_step(slope: float) -> PrimitiveSpec:
    return PrimitiveSpec(
        robot_path=ROBOT, swing=Side.LEFT, step_length=0.2, track_width=0.16, clearance=0.03,
        zmp_margin=0.01, phases=SMALL, slope=slope,
    )  # fmt: skip


@pytest.fixture(scope="module")
def slope_steps(wpsynth_cache):
    from wpsynth.check.verify import verify
    from wpsynth.synthesis.synthesizer import synthesizer_for

    out = {}
    for slope in (10.0, -10.0):
        spec = _slope_step(slope)
        syn = synthesizer_for(spec)
        prim, res = syn.solve(spec)
        assert res.found, res.status
        samples = prim.sample(syn.biped)
        out[slope] = (prim, samples, verify(prim, syn.biped, samples), syn.biped)
    return out


def _joint_work(samples) -> float:
    p = np.sum(samples["joint_torque"] * samples["joint_velocity"], axis=1)
    return float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(samples["t"])))


@pytest.mark.parametrize("slope", [10.0, -10.0])
def test_a_step_on_a_slope_does_the_work_of_raising_its_com(slope_steps, slope):
    """From rest to rest on contacts that do not move, the joints' work is the CoM's potential
    energy change in the world, ``m g dh`` with ``dh = sin(a) dx + cos(a) dz`` of the CoM's
    displacement in the stance sole frame (the work-energy theorem): up a slope the positive
    work is at least that, down it the joints absorb it."""
    from wpsynth.library.store import positive_work_of_samples

    prim, samples, rep, biped = slope_steps[slope]
    assert rep.passed, rep.failures()
    a = np.radians(slope)
    dx, _, dz = samples["com"][-1] - samples["com"][0]
    dh = np.sin(a) * dx + np.cos(a) * dz
    assert dh * slope > 0 and abs(dh) > 0.01  # 0.1 m along a 10 deg slope
    mg = biped.mass * biped.gravity
    assert _joint_work(samples) == pytest.approx(mg * dh, rel=0.03, abs=0.05)
    if slope > 0:
        assert positive_work_of_samples(samples) >= mg * dh
    # the ground's force along the slope holds the robot: it leans up the slope on average
    f = sum(samples[f"contact_wrench_{s.value}"][:, :3] for s in Side)
    np.testing.assert_allclose(f.mean(axis=0)[[0, 2]], -mg * slope_gravity(slope, 1.0)[[0, 2]],
                               rtol=0.05)  # fmt: skip


def test_a_slope_the_flags_do_not_name_fails_the_verifier(slope_steps):
    """The 10 deg step with level flags (a corrupted slope): the verifier recomputes it under
    vertical gravity, where the motion's ground wrench leaves the soles' wrench cones (its ZMP
    85 mm outside at the touch-down)."""
    from dataclasses import replace

    from wpsynth.check.verify import verify

    prim, _, rep, biped = slope_steps[10.0]
    assert rep.passed
    level = replace(
        prim,
        start_flag=str(replace(parse_flag(prim.start_flag), slope=0.0)),
        end_flag=str(replace(parse_flag(prim.end_flag), slope=0.0)),
    )
    bad = verify(level, biped)
    failed = " ".join(bad.failures())
    assert not bad.passed and "zmp_margin" in failed and "wrench_cone" in failed


# -- planning -----------------------------------------------------------------------------------
def _edges(slope: float) -> list[Edge]:
    """A static family at 0.2 m on ``slope`` (left and right), as the graph's edges."""
    out = []
    for swing in Side:
        spec = _slope_step(slope).with_changes(swing=swing)
        for kind in PrimitiveKind.STEP, PrimitiveKind.ZMP_SHIFT, PrimitiveKind.START, \
                PrimitiveKind.STOP:  # fmt: skip
            s = spec.with_changes(kind=kind)
            a, b = (str(f) for f in primitive_flags(s))
            adv = {"step": 0.2, "zmp_shift": 0.0, "start": 0.1, "stop": 0.1}[kind.value]
            out.append(Edge(s.name, kind.value, a, b, s.stance, adv, 1.0, 1.0))
    return out


def test_a_walk_on_a_slope_uses_only_its_primitives():
    from wpsynth.walk.planner import plan_distance

    graph = FlagGraph([*_edges(0.0), *_edges(-10.0)])
    on = plan_distance(graph, 1.0, slope=-10.0)
    assert all(n.endswith("_slope-10.0") for n in on.names) and on.distance == pytest.approx(1.0)
    level = plan_distance(graph, 1.0)
    assert not any("slope" in n for n in level.names)
    with pytest.raises(PlanningError, match=r"no primitives on a \+5.0 deg slope.*-10.0"):
        plan_distance(graph, 1.0, slope=5.0)
    # every planner's stand: the one on level ground (the scene and goal planners take the
    # whole graph, whose slopes have stands too)
    from wpsynth.walk.planner import standing_flag

    assert standing_flag(graph, None) == "stand[w=0.1600]"
    assert len(graph.stand_flags()) == 2


# -- two planes (the groundwork of the floor-to-slope transitions) -------------------------------
@pytest.mark.parametrize("pitch", [-10.0, 10.0])
def test_a_posture_on_two_planes_stands_each_sole_on_its_plane(tulip, pitch):
    """Feet across a crease: the rear sole on the floor, the front one on a slope of ``pitch``,
    each sole frame 0.13 m behind and 0.09 m beyond the crease along its plane. Pinocchio's
    forward kinematics of the solved postures put the other sole at the flag's pose (position,
    and pitched by the flag's pitch), and the CoM's projection along gravity (leaning in the
    stance sole's frame where it stands on the slope) on the loaded sole's centre."""
    from wpsynth.motion.flags import relative_transform
    from wpsynth.synthesis.postures import PostureSolver, sole_centre

    a = np.radians(pitch)
    dx, dz = 0.13 + 0.09 * np.cos(a), 0.09 * np.sin(a)
    solver = PostureSolver(tulip)
    for weight in Weight.REAR, Weight.FRONT:
        flag = PostureFlag(0.16, Side.LEFT, dx, weight, dz=dz, pitch=pitch).canonical()
        assert parse_flag(str(flag)) == flag and mirror_flag(flag).pitch == flag.pitch
        post = solver.posture(flag)
        st = post.stance
        q, _, _ = rooted_base_state(tulip, st, post.q_joints, 0 * post.q_joints, 0 * post.q_joints)
        d = tulip.model.createData()
        pin.framesForwardKinematics(tulip.model, d, q)
        M = d.oMf[tulip.sole_frame_ids[st.other]]
        x, z, p = relative_transform(flag, st)
        np.testing.assert_allclose(M.translation[[0, 2]], [x, z], atol=1e-9)
        np.testing.assert_allclose(M.rotation, pin.utils.rotate("y", -p), atol=1e-9)
        # the stance sole's plane: the floor under the rear foot, the slope under the front one
        slope = pitch if weight is Weight.FRONT else 0.0
        com = pin.centerOfMass(tulip.model, d, q)
        g = slope_gravity(slope, 1.0)
        fcom = com[:2] - com[2] * g[:2] / g[2]
        np.testing.assert_allclose(fcom, sole_centre(tulip, st), atol=1e-9)
    # the rear sole in the front sole's frame: the inverse pose
    back = relative_transform(flag, Side.LEFT)
    np.testing.assert_allclose(
        pin.utils.rotate("y", -back[2]) @ [flag.dx, 0.0, flag.dz] + [back[0], 0.0, back[1]],
        0.0,
        atol=1e-12,
    )


def test_the_viewer_turns_a_walk_on_a_slope_so_that_its_floor_slopes():
    """The page draws a walk on a slope in the slope's plane (its samples' frame) and turns the
    robot and the overlays together: the drawn floor's normal is the scene's normal of a slope
    of that angle (independent: :attr:`~wpsynth.walk.scene.Slope.normal`)."""
    from types import SimpleNamespace

    from wpsynth.view.page import OVERLAY_NODE, ROBOT_NODE, PageBuilder
    from wpsynth.walk.scene import parse_scene

    log: dict = {}

    class Node:
        def __init__(self, path=""):
            self.path = path

        def __getitem__(self, key):
            return Node(f"{self.path}/{key}")

        def set_transform(self, M):
            log[self.path] = np.asarray(M)

    builder = PageBuilder.__new__(PageBuilder)  # no meshcat server: only the drawing
    builder.vis = Node()
    builder._tilt(SimpleNamespace(slope=-10.0))
    slope = parse_scene({"slope": [{"center": [1, 0], "size": [1, 1], "angle": -10.0}]}).slopes[0]
    for node in ROBOT_NODE, OVERLAY_NODE:
        np.testing.assert_allclose(log[f"/{node}"][:3, 2], slope.normal, atol=1e-12)
    log.clear()
    builder._tilt(SimpleNamespace(slope=0.0))
    assert not log  # level ground: nothing turned


def _crease_shift(pitch: float) -> PrimitiveSpec:
    """The ZMP shift across a crease: the rear sole on the floor, the front one on a slope of
    ``pitch``, 0.22 m apart along their planes, the crease 0.13 m ahead of the rear sole frame
    (midway between the rear toe and the front heel, :func:`~wpsynth.model.terrain.crease_offset`).
    """
    return PrimitiveSpec(
        robot_path=ROBOT, swing=Side.LEFT, step_length=0.44, track_width=0.16, clearance=0.03,
        zmp_margin=0.01, phases={"shift": PhaseSpec(1.6, 9, 16)}, kind=PrimitiveKind.ZMP_SHIFT,
        crease=0.13, from_pitch=pitch, to_pitch=pitch,
    )  # fmt: skip


@pytest.mark.parametrize("pitch", [-10.0])  # the top of a ramp down (degree 7: 1000 iterations)
def test_a_zmp_shift_across_a_crease_verifies_on_two_planes(wpsynth_cache, pitch):
    """The weight moves from the floor onto a slope, each sole on its own plane: solved, and
    verified densely with each foot's forces, CoP and friction cone about its own plane's
    normal. The same motion with flags on one plane (a corrupted pitch) fails: the front sole
    is then off the floor."""
    from dataclasses import replace

    from wpsynth.check.verify import verify
    from wpsynth.model.terrain import crease_offset
    from wpsynth.synthesis.synthesizer import synthesizer_for

    spec = _crease_shift(pitch)
    assert crease_offset(0.10, 0.06, 0.22) == pytest.approx(spec.crease)  # TULip's toe, heel
    assert spec.name == f"zmp_shift_to_left_L0.440_slope+0.0_pitch{pitch:+.1f}"
    f0, f1 = primitive_flags(spec)
    assert f0.pitch == f1.pitch == pitch and f0.dz == pytest.approx(
        0.09 * np.sin(np.radians(pitch)), abs=1e-4
    )
    syn = synthesizer_for(spec)
    prim, res = syn.solve(spec)
    assert res.found, res.status
    rep = verify(prim, syn.biped, prim.sample(syn.biped))
    assert rep.passed, rep.failures()
    flat = replace(
        prim,
        start_flag=str(replace(parse_flag(prim.start_flag), pitch=0.0, dz=0.0)),
        end_flag=str(replace(parse_flag(prim.end_flag), pitch=0.0, dz=0.0)),
    )
    bad = verify(flat, syn.biped)
    assert not bad.passed and "contact_height" in " ".join(bad.failures())


def test_the_step_onto_a_slope_down_clears_the_crease_and_lands_on_the_slope(wpsynth_cache):
    """The entry of the default library from the floor's 0.30 m gait onto a 10 deg slope down
    (a ridge): solved and verified densely, and, recomputed here with pinocchio's forward
    kinematics on a 1 kHz grid, every corner of the swing sole stays above the ground (the
    floor up to the crease 0.13 m ahead of the stance sole frame, the slope beyond) and lands
    on the slope's plane."""
    from wpsynth.check.verify import verify
    from wpsynth.library.expand import expand_library
    from wpsynth.motion.primitive import rooted_base_states
    from wpsynth.synthesis.synthesizer import synthesizer_for

    name = "transition_left_L0.300_to_L0.440_slope+0.0_pitch+0.0_to_pitch-10.0"
    spec = next(s for s in expand_library(PROBLEMS / "tulip" / "library.toml") if s.name == name)
    syn = synthesizer_for(spec)
    prim, res = syn.solve(spec)
    assert res.found, res.status
    rep = verify(prim, syn.biped, prim.sample(syn.biped))
    assert rep.passed, rep.failures()
    b = syn.biped
    t = np.linspace(0.0, prim.duration, 1201)
    Q = prim.joints.evaluate(t)
    q, _, _ = rooted_base_states(b, prim.stance, Q, 0 * Q, 0 * Q)
    d = b.model.createData()
    corners = []
    for qi in q:
        pin.framesForwardKinematics(b.model, d, qi)
        M = d.oMf[b.sole_frame_ids[prim.other]]
        corners.append([M.act(np.array([v[0], v[1], 0.0])) for v in b.foot.vertices(prim.other)])
    C = np.array(corners)  # N x 4 x 3, stance sole frame
    x_c, slope = spec.crease, np.tan(np.radians(spec.to_pitch))
    ground = np.where(C[..., 0] <= x_c, 0.0, (C[..., 0] - x_c) * slope)
    assert (C[..., 2] - ground).min() >= -1e-4  # above the floor and the slope
    landed = C[-1]  # on the slope's plane at the end
    np.testing.assert_allclose(landed[:, 2], (landed[:, 0] - x_c) * slope, atol=1e-4)
    assert landed[:, 0].min() > x_c  # beyond the crease
