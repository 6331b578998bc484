"""Walking backwards (issue 26): signed step lengths, backward flags shared with the forward
postures, the planners walking either way, and a solved backward step checked by pinocchio.

The references are independent of the code under test: the posture a flag names is checked by
which foot carries the weight and where each foot stands (``relative_pose``, the one geometry
the postures are solved to), plans by the sum of their flags' advances, and the solved step by
forward kinematics of its stored configurations.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from problems import PROBLEMS, small_step_spec
from wpsynth.errors import PlanningError, SpecError
from wpsynth.library.graph import FlagGraph, flags_only_library
from wpsynth.model.robot import Side
from wpsynth.motion.flags import Join, MovingFlag, PostureFlag, Weight, advance, relative_pose
from wpsynth.motion.primitive import PrimitiveKind
from wpsynth.synthesis.layouts import primitive_flags
from wpsynth.synthesis.spec import parse_spec
from wpsynth.walk.planner import plan_distance, plan_step_lengths

W = 0.16


def test_a_negative_dx_names_the_other_foot_in_front_and_keeps_the_loaded_foot() -> None:
    for side in Side:
        for weight in (Weight.FRONT, Weight.REAR):
            fwd = PostureFlag(W, side, 0.05, weight)
            back = PostureFlag.placed(W, side, -0.05, weight)
            assert back.front is side.other and back.dx == 0.05
            assert back.loaded_side is fwd.loaded_side
            # ``side`` is 0.05 m behind the other foot
            assert relative_pose(back, side.other)[0] == pytest.approx(-0.05)
    with pytest.raises(ValueError, match="parallel"):
        PostureFlag.placed(W, Side.LEFT, -0.05, Weight.FRONT, yaw=10.0)
    assert PostureFlag.placed(W, Side.LEFT, 0.05, Weight.REAR) == PostureFlag(
        W, Side.LEFT, 0.05, Weight.REAR
    )


def test_backward_moving_flags_round_trip_and_place_the_feet() -> None:
    f = MovingFlag(W, Side.RIGHT, -0.05, -0.10, 0.74, Join.LIFTOFF).canonical()
    assert str(f) == "walk[front=right,dx=-0.0500,w=0.1600,L=-0.1000,T=0.7400,at=liftoff]"
    assert MovingFlag.parse(str(f)) == f
    # the loaded (right) foot is the one that stepped last: the left foot is 0.05 m ahead of it
    assert f.loaded_side is Side.RIGHT
    assert relative_pose(f, Side.RIGHT)[0] == pytest.approx(0.05)
    with pytest.raises(ValueError, match="sign"):
        MovingFlag(W, Side.RIGHT, 0.05, -0.10, 0.74, Join.LIFTOFF)


def _spec(kind: str, side: str = "left", **lengths) -> object:
    text = [f'kind = "{kind}"', f'robot = "{(PROBLEMS / "tulip" / "robot.toml").as_posix()}"']
    text.append(f'{"front" if kind == "zmp_shift" else "swing"} = "{side}"')
    text += [f"{k} = {v}" for k, v in lengths.items()]
    text.append("track_width = 0.16")
    phases = ("shift",) if kind == "zmp_shift" else ("pre_swing", "swing", "post_swing")
    if kind in ("start", "stop"):
        phases = ("shift", *phases)
    for p in phases:
        text += [f"[phases.{p}]", "duration = 0.3", "degree = 6", "samples = 8"]
    return parse_spec("\n".join(text), PROBLEMS / "tulip" / "x.toml")


def test_backward_primitives_chain_by_flag_and_move_their_foot_back() -> None:
    """start, step, shift, step, stop at L = -0.10: each end flag is the next start flag, every
    foot-moving primitive moves its foot back (the flags' advance), and the walk moves the feet
    back by (k + 1) |L| / 2."""
    L = -0.10
    chain = [
        _spec("start", "left", step_length=L),  # the left foot steps half back
        _spec("zmp_shift", "left", step_length=L),  # the weight goes onto it (behind)
        _spec("step", "right", step_length=L),  # the right foot passes it going back
        _spec("zmp_shift", "right", step_length=L),
        _spec("step", "left", step_length=L),
        _spec("zmp_shift", "left", step_length=L),
        _spec("stop", "right", step_length=L),  # the right foot comes back beside it
    ]
    flags = [primitive_flags(s) for s in chain]
    for (_, b), (c, _) in zip(flags, flags[1:], strict=False):
        assert str(b) == str(c)
    adv = [advance(a, b, s.stance) for s, (a, b) in zip(chain, flags, strict=True)]
    assert adv == pytest.approx([L / 2, 0, L, 0, L, 0, L / 2])
    # a backward step ends in the posture a forward step of the same foot starts from
    fwd = primitive_flags(_spec("step", "right", step_length=0.10))
    assert str(primitive_flags(chain[2])[1]) == str(fwd[0])
    # the mirror image's flags are the flags' mirror images
    for s in chain:
        m0, m1 = primitive_flags(s.mirrored())
        a, b = primitive_flags(s)
        assert [x.loaded_side for x in (m0, m1)] == [
            None if x.loaded_side is None else x.loaded_side.other for x in (a, b)
        ]


def test_bad_backward_lengths_name_the_field() -> None:
    with pytest.raises(SpecError, match="step_length.*too short"):
        _spec("step", step_length=0.0)
    with pytest.raises(SpecError, match="to_step_length.*other way"):
        _spec("transition", from_step_length=-0.10, to_step_length=0.10)
    spec = _spec("transition", from_step_length=-0.10, to_step_length=-0.15)
    assert spec.kind is PrimitiveKind.TRANSITION and spec.name.endswith("L-0.100_to_L-0.150")


def _library(lengths) -> FlagGraph:
    return FlagGraph(flags_only_library(lengths, W))


def test_planners_walk_backwards_on_backward_edges_only() -> None:
    both = _library([-0.15, -0.10, 0.10, 0.15])
    back = plan_distance(both, -1.0)
    assert back.distance == pytest.approx(-1.0)
    edges = [both.edges[n] for n in back.names]
    assert all(e.advance <= 1e-9 for e in edges)
    assert 0.5 * sum(e.advance for e in edges) == pytest.approx(-1.0)
    assert all(L < 0 for L in back.step_lengths)
    # forward plans are those of the forward library: the backward edges are never offered
    fwd = plan_distance(both, 1.0)
    assert fwd.names == plan_distance(_library([0.10, 0.15]), 1.0).names
    listed = plan_step_lengths(both, [-0.10, -0.15, -0.15])
    assert listed.step_lengths == [-0.10, -0.15, -0.15]
    assert all(both.edges[n].advance <= 1e-9 for n in listed.names)
    with pytest.raises(PlanningError, match="one way"):
        plan_step_lengths(both, [-0.10, 0.10])
    with pytest.raises(PlanningError, match="direction"):
        plan_distance(both, -1.0, step_length=0.10)


@pytest.fixture(scope="module")
def back_step(tulip_synth):
    return tulip_synth.solve(small_step_spec("tulip", step_length=-0.10))


def test_a_solved_backward_step_moves_its_swing_sole_back(back_step, tulip) -> None:
    """By pinocchio's forward kinematics of the stored configurations (base placed on the
    stance sole): the swing sole frame moves -0.10 m along the stance foot and ends level and
    parallel, and the independent verifier passes."""
    from wpsynth.check.verify import verify

    prim, res = back_step
    assert res.found
    traj = prim.sample(tulip, dt=0.005)
    fid = tulip.sole_frame_ids[Side.LEFT]
    poses = []
    for k in (0, -1):
        q = np.concatenate(
            [traj["base_position"][k], traj["base_quaternion"][k], traj["joint_position"][k]]
        )
        pin.framesForwardKinematics(tulip.model, tulip.data, q)
        poses.append(tulip.data.oMf[fid].copy())
    d = poses[1].translation - poses[0].translation
    assert d[0] == pytest.approx(-0.10, abs=1e-6)
    assert abs(d[1]) < 1e-6 and abs(d[2]) < 1e-6
    assert np.allclose(poses[1].rotation, poses[0].rotation, atol=1e-6)
    assert verify(prim, tulip, traj).passed


def test_cached_cycle_lengths_read_signed_lengths(tmp_path, monkeypatch):
    """The neighbouring gaits of a backward cycle are found in the cache by their file names
    (``cycle_left_L-0.100-<hash>.npz``): before, the sign broke the parse and the retry of a
    Talos backward cycle raised ValueError."""
    from wpsynth.synthesis.cycle import cached_cycle_lengths

    monkeypatch.setenv("WPSYNTH_CACHE", str(tmp_path))
    gaits = tmp_path / "gaits"
    gaits.mkdir()
    for L in ("-0.200", "-0.100", "0.100"):
        (gaits / f"cycle_left_L{L}-{'0' * 32}.npz").write_bytes(b"")
    spec = small_step_spec("tulip", step_length=-0.15)
    assert cached_cycle_lengths(spec) == [-0.1, -0.2]  # nearest first, backward only


def test_each_edge_has_one_direction_and_goal_walks_keep_it():
    """Edge.direction: steps by their advance, static ZMP shifts by where the weight goes (onto the
    front foot: forward), computed here from the flags' loaded foot and the feet's order. A goal
    ahead is planned as in the forward library (the backward edges are not offered: searched
    together they multiplied the states), a goal straight behind walks back."""
    from wpsynth.walk.goal import plan_goal

    both = _library([-0.15, -0.10, 0.10, 0.15])
    for e in both.edges.values():
        a, b = (PostureFlag.parse(f) for f in (e.start, e.end))
        if e.kind == "zmp_shift":
            # the foot that receives the weight is ahead of the other one: forward
            ahead = relative_pose(b, b.loaded_side.other)[0] > 0
            assert e.direction == (1 if ahead else -1), e.name
        elif e.advance:
            assert e.direction == (1 if e.advance > 0 else -1), e.name
    assert both.directed(1.0) is both.directed(1.0)  # built once per graph
    fwd_only = _library([0.10, 0.15])
    assert fwd_only.directed(1.0) is fwd_only  # nothing walks back
    fwd = _library([0.10, 0.15])
    goal = (0.5, 0.0, 0.0)
    assert plan_goal(both, goal).names == plan_goal(fwd, goal).names
    back = plan_goal(both, (-0.5, 0.0, 0.0))
    assert not back.notes and all(both.edges[n].advance <= 1e-9 for n in back.names)
