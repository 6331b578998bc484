"""Step-sequence planning, gait concatenation, dense gait verification and export.

The tests that need the small real library (``walk_db``, built once per session in conftest)
share one pytest-xdist worker (``xdist_group("walk")``, run with ``--dist loadgroup``).

The search is checked against brute-force enumeration on synthetic flag graphs; the gait against
pinocchio forward kinematics of its exported samples (distance walked, standing at both ends,
feet planted) and against deliberately broken placements.
"""

from __future__ import annotations

import shutil
from dataclasses import replace

import h5py
import numpy as np
import pinocchio as pin
import pytest

from wpsynth.cli import main
from wpsynth.errors import PlanningError, WalkError
from wpsynth.library.database import open_database
from wpsynth.library.graph import FlagGraph, flags_only_library
from wpsynth.model.robot import Side, load_robot_from_hdf5
from wpsynth.motion.flags import PostureFlag
from wpsynth.walk.planner import plan_distance, plan_step_lengths
from wpsynth.walk.walk import build_walk, verify_walk
from wpsynth.walk.walk_file import load_walk, read_walk, write_walk

W = 0.16


# -------------------------------------------------------------------------------------------------
# synthetic libraries (flags only): the search against brute force
# -------------------------------------------------------------------------------------------------
def synthetic_library(lengths, transitions=True):
    """Flags-only library shaped like the default one (start/stop at every length, both sides)."""
    return FlagGraph(flags_only_library(lengths, W, transitions))


def _brute_force(graph, distance, L_req, max_len):
    """Every walk stand -> stand of at most ``max_len`` primitives, best by the planner's order."""
    stand = graph.stand_flags()[0]
    best = None

    def walk(flag, path, adv, energy):
        nonlocal best
        if len(path) > max_len:
            return
        if path and flag == stand:
            d = 0.5 * adv
            dev = 0.0
            for n in path:
                p = PostureFlag.parse(graph.edges[n].end)
                if L_req is not None and p.front is not None:
                    dev += abs(2 * p.dx - L_req)
            key = (round(abs(d - distance), 6), round(dev, 6), energy)
            if best is None or key < best[0]:
                best = (key, list(path), d)
            return
        for e in graph.out_edges.get(flag, []):
            walk(e.end, [*path, e.name], adv + e.advance, energy + e.energy)

    walk(stand, [], 0.0, 0.0)
    return best


@pytest.mark.parametrize(
    "distance, L_req",
    [(0.6, 0.2), (0.45, 0.2), (0.55, 0.25), (0.33, None), (0.5, 0.15), (0.7, 0.25)],
)
def test_plan_matches_brute_force(distance, L_req):
    g = synthetic_library([0.15, 0.2, 0.25])
    plan = plan_distance(g, distance, L_req)
    ref = _brute_force(g, distance, L_req, max_len=len(plan.names) + 2)
    assert ref is not None
    (err, dev, energy), names, d = ref
    assert abs(abs(plan.distance - distance) - err) < 1e-9
    # same lexicographic optimum (the walk itself may differ between ties)
    # brute force counts each gait posture twice (weight rear, then front), the plan lists fronts
    p_dev = sum(abs(L - L_req) for L in plan.step_lengths) if L_req is not None else 0.0
    assert 2 * p_dev == pytest.approx(dev, abs=1e-9)
    assert plan.energy == pytest.approx(energy, abs=1e-5)


def test_plan_structure_and_closest_distance():
    g = synthetic_library([0.1, 0.2])
    p = plan_distance(g, 2.0, 0.2)
    assert p.distance == pytest.approx(2.0)
    assert p.step_lengths == [0.2] * 20  # D = (k + 1) L / 2 with k = 19 steps
    assert p.names[0].startswith("start") and p.names[-1].startswith("stop")
    assert sum(n.startswith("step") for n in p.names) == 19
    # 2.03 m cannot be walked with 0.1 and 0.2 m gaits: the closest walk, reported
    p = plan_distance(g, 2.03, 0.2)
    assert p.distance == pytest.approx(2.05)  # D = sum(L_i) / 2 is a multiple of 0.05 m here
    assert any("closest" in n for n in p.notes)
    # consecutive primitives always join by flag
    for a, b in zip(p.names, p.names[1:], strict=False):
        assert g.edges[a].end == g.edges[b].start


def test_plan_step_lengths_routes_through_transitions():
    g = synthetic_library([0.1, 0.15, 0.2])
    p = plan_step_lengths(g, [0.1, 0.2, 0.2])
    assert p.step_lengths == [0.1, 0.15, 0.2, 0.2]
    assert any("no direct transition" in n for n in p.notes)
    with pytest.raises(PlanningError, match="no gait of step length 0.3"):
        plan_step_lengths(g, [0.3])


def test_plan_errors():
    g = synthetic_library([0.2])
    with pytest.raises(PlanningError, match="non-zero"):
        plan_distance(g, 0.0)
    with pytest.raises(PlanningError, match="walks backwards"):
        plan_distance(g, -1.0)  # a forward library
    entries = flags_only_library([0.2], W)
    no_stop = FlagGraph([e for e in entries if e.kind != "stop"])
    with pytest.raises(PlanningError, match="no walk"):
        plan_distance(no_stop, 1.0)
    with pytest.raises(PlanningError, match="stand"):
        plan_distance(FlagGraph([e for e in entries if e.kind == "zmp_shift"]), 1.0)


def test_distance_plans_ignore_turning_and_side_steps():
    """A library with turning and side-step entries plans the same straight walks as the
    library without them (the turning edges are left out, not merely unused by chance).
    """
    lengths = [0.1, 0.15, 0.2, 0.25, 0.3]
    plain = FlagGraph(flags_only_library(lengths, W))
    full = FlagGraph(flags_only_library(lengths, W, turns=(10, 20, 30), side_steps=(0.05,)))
    assert len(full.edges) > len(plain.edges)
    # the same with turning and side steps far cheaper than straight steps: a planner that
    # kept them would take them (a side step advances like a straight step of its length)
    entries = flags_only_library(lengths, W, turns=(10,), side_steps=(0.05,))
    cheap = FlagGraph(
        replace(e, mechanical_energy=0.01) if ("turn" in e.name or "side" in e.name) else e
        for e in entries
    )
    for distance, L in ((2.0, 0.2), (1.05, 0.1), (3.3, None), (0.75, 0.25)):
        for ref_graph, g in ((plain, full), (plain, cheap)):
            ref = plan_distance(ref_graph, distance, L)
            p = plan_distance(g, distance, L)
            assert p.distance == pytest.approx(ref.distance, abs=1e-9)
            assert p.energy == pytest.approx(ref.energy, abs=1e-9)
            assert not [n for n in p.names if "turn" in n or "side" in n], p.names
    p = plan_step_lengths(full, [0.1, 0.2, 0.2])
    assert not [n for n in p.names if "turn" in n or "side" in n], p.names
    assert not full.edges["turn_open_left_10"].straight
    assert not full.edges["side_widen_left_0.05"].straight
    assert full.edges["step_left_0.2"].straight


def test_hundred_step_plan():
    g = synthetic_library([0.1, 0.15, 0.2, 0.25, 0.3])
    p = plan_distance(g, 101 * 0.1, 0.2)  # 100 steps of 0.2 m
    assert sum(n.startswith("step") for n in p.names) == 100
    assert p.distance == pytest.approx(10.1)


# -------------------------------------------------------------------------------------------------
# a real (small) library: gait concatenation and its dense verification
# -------------------------------------------------------------------------------------------------
walk_group = pytest.mark.xdist_group("walk")


@pytest.fixture(scope="module")
def walk(walk_db):
    with open_database(walk_db) as db:
        plan = plan_distance(FlagGraph.from_database(db), 2.0, 0.2)
        gait = build_walk(db, plan)
    samples = gait.sample()
    return plan, gait, samples


def _soles(biped, S, i):
    q = np.concatenate([S["base_position"][i], S["base_quaternion"][i], S["joint_position"][i]])
    d = biped.model.createData()
    pin.framesForwardKinematics(biped.model, d, q)
    return {s: d.oMf[biped.sole_frame_ids[s]].copy() for s in Side}


@walk_group
@pytest.mark.slow
def test_two_metre_walk_starts_and_ends_standing(walk, walk_db):
    plan, gait, S = walk
    biped = load_robot_from_hdf5(walk_db)
    assert PostureFlag.parse(gait.segments[0].primitive.start_flag).is_stand
    assert PostureFlag.parse(gait.segments[-1].primitive.end_flag).is_stand
    first, last = _soles(biped, S, 0), _soles(biped, S, -1)
    for ends in (first, last):  # side by side, flat on the floor, track width apart
        dl, dr = ends[Side.LEFT].translation, ends[Side.RIGHT].translation
        assert abs(dl[0] - dr[0]) < 1e-6 and abs(dl[1] - dr[1] - W) < 1e-6
        assert abs(dl[2]) < 1e-6 and abs(dr[2]) < 1e-6
    moved = [last[s].translation[0] - first[s].translation[0] for s in Side]
    assert abs(np.mean(moved) - 2.0) < 0.01, moved
    assert abs(plan.distance - 2.0) < 1e-9
    # uniform grid of <= 5 ms, each join exactly once
    t = S["t"]
    dt = np.diff(t)
    assert dt.max() <= 0.005 + 1e-12 and np.ptp(dt) < 1e-9
    for tj in gait.join_times:
        assert np.sum(np.abs(t - tj) < 1e-9) == 1


@walk_group
@pytest.mark.slow
def test_two_metre_walk_passes_dense_verification(walk):
    plan, gait, S = walk
    rep = verify_walk(gait, S)
    assert rep.passed, rep.failures()
    assert rep.n_dense == int(round(gait.duration / 1e-3)) + 1
    assert rep.checks["join_torque_jump"].worst < 1e-3
    # independent of the report: the exported torques are no rougher across a join than inside
    tau = S["joint_torque"]
    jump = np.abs(np.diff(tau, axis=0)).max(axis=1)
    at_join = [int(np.argmin(np.abs(S["t"] - tj))) for tj in gait.join_times]
    inner = np.delete(jump, [i - 1 for i in at_join])
    assert max(jump[i - 1] for i in at_join) <= max(3 * np.percentile(inner, 99), 1e-6)


@walk_group
@pytest.mark.slow
def test_broken_placement_is_caught(walk):
    plan, gait, S = walk
    k = len(gait.segments) // 2
    seg = gait.segments[k]
    bad = pin.SE3(seg.placement.rotation, seg.placement.translation + np.array([0.005, 0, 0]))
    from dataclasses import replace

    gait.segments[k] = replace(seg, placement=bad)
    try:
        rep = verify_walk(gait, dt=5e-3)
    finally:
        gait.segments[k] = seg
    assert not rep.passed
    failed = {c.name for c in rep.checks.values() if not c.passed}
    assert "contact_slip_xy" in failed and "join_base_position" in failed


@walk_group
@pytest.mark.slow
def test_gait_file_stance_poses_and_old_names(walk, walk_db, tmp_path):
    """Each segment's stance-sole world pose is written as ``stance_position`` /
    ``stance_quaternion``; a file with the older names ``root_position`` / ``root_quaternion``
    is still read (under the new names) and rebuilds the same gait.
    """
    plan, gait, S = walk
    out = tmp_path / "walk.h5"
    write_walk(out, gait, walk_db, S, verify_walk(gait, S, dt=5e-3))
    with h5py.File(out) as f:
        names = set(f["walks/walk/sequence"])
    assert {"stance_position", "stance_quaternion"} <= names
    assert not {"root_position", "root_quaternion"} & names
    old = tmp_path / "old.h5"
    shutil.copy(out, old)
    with h5py.File(old, "a") as f:
        seq = f["walks/walk/sequence"]
        seq.move("stance_position", "root_position")
        seq.move("stance_quaternion", "root_quaternion")
    gf = read_walk(old, samples=False)
    assert {"stance_position", "stance_quaternion"} <= set(gf.sequence)
    assert not {"root_position", "root_quaternion"} & set(gf.sequence)
    a, b = load_walk(out), load_walk(old)
    assert len(a.segments) == len(b.segments) == len(gait.segments)
    for sa, sb, sg in zip(a.segments, b.segments, gait.segments, strict=True):
        assert np.array_equal(sa.placement.homogeneous, sb.placement.homogeneous)
        assert np.abs(sa.placement.homogeneous - sg.placement.homogeneous).max() < 1e-12


@walk_group
@pytest.mark.slow
def test_non_joining_sequence_is_refused(walk_db):
    with open_database(walk_db) as db:
        with pytest.raises(WalkError, match="ends at"):
            build_walk(db, ["start_left_L0.200", "step_left_L0.200"])


@walk_group
@pytest.mark.slow
def test_plan_cli_exports_and_plots(walk_db, tmp_path, capsys):
    before = walk_db.read_bytes()
    out = tmp_path / "walk.h5"
    rc = main(["plan", str(walk_db), "--distance", "2.0", "--step-length", "0.2", "-o", str(out)])
    assert rc == 0, capsys.readouterr().err
    assert walk_db.read_bytes() == before
    gf = read_walk(out)
    assert gf.attrs["verified"] and abs(gf.attrs["distance"] - 2.0) < 0.01
    with h5py.File(out) as f:
        assert f.attrs["format"] == "wpsynth.primitives"
        assert set(f["walks/walk"]) == {"samples", "sequence", "footsteps"}
        assert set(f["primitives"]) == set(gf.sequence["name"])
    csv = (tmp_path / "walk.csv").read_text().splitlines()
    assert len(csv) == gf.samples["t"].size + 1 and csv[0].startswith("t [s],base_position.x")
    # the gait rebuilt from the file alone matches the exported samples
    g2 = load_walk(out)
    S2 = g2.sample_at(gf.samples["t"][::50])
    assert np.abs(S2["joint_position"] - gf.samples["joint_position"][::50]).max() < 1e-12
    assert np.abs(S2["base_position"] - gf.samples["base_position"][::50]).max() < 1e-12
    assert main(["verify", str(out), "walk"]) == 0  # re-verified from the file alone
    assert main(["ls", str(out)]) == 0 and "walk walk: " in capsys.readouterr().out
    assert main(["plot", str(out), "-o", str(tmp_path / "figs")]) == 0
    assert (tmp_path / "figs" / "walk_path.png").stat().st_size > 10_000
    capsys.readouterr()
    # bad input: one line, non-zero, nothing changed
    trunc = tmp_path / "trunc.h5"
    trunc.write_bytes(before[: len(before) // 2])
    assert main(["plan", str(trunc), "--distance", "2.0", "-o", str(tmp_path / "x.h5")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(trunc) in err[0]
    assert not (tmp_path / "x.h5").exists()
    assert main(["plan", str(walk_db), "--distance", "2.0", "-o", str(walk_db)]) == 2
    assert walk_db.read_bytes() == before
