"""A walk is the same walk at any heading and start pose.

The same short straight walk (the small real library of conftest, ``walk_db``) is built at heading
0 and at other start poses; every world quantity of the turned walk is compared with this file's
own rotation of the heading-0 samples and with pinocchio forward kinematics of the stored
configurations; the dense verification and the MuJoCo replay must judge both alike. The foot
collision check (``foot_separation``) is tested on polygons against brute force and on a gait
whose feet are made to overlap.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from wpsynth.check.verify import Recomputation
from wpsynth.check.walk import walk_checks
from wpsynth.cli import main
from wpsynth.library.database import open_database
from wpsynth.library.graph import FlagGraph
from wpsynth.model.robot import Side
from wpsynth.model.support import polygon_separation
from wpsynth.walk.planner import plan_distance
from wpsynth.walk.walk import build_walk, planar_pose, verify_walk
from wpsynth.walk.walk_file import load_walk, read_walk, write_walk, write_walk_csv

pytestmark = pytest.mark.xdist_group("walk")

DISTANCE = 0.6  # [m] start, five 0.2 m steps, stop
STARTS = {
    "left_turn": (0.0, 0.0, np.pi / 2),
    "offset_137": (1.3, -2.1, np.radians(137.0)),
}
# [m] / [rad] / [N] / [N m]: the turned walk is the same arithmetic in other axes
TOL = 1e-9


def _rz(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def rotate_samples(S: dict[str, np.ndarray], x: float, y: float, yaw: float) -> dict:
    """The world samples of a walk seen from a floor frame turned by ``yaw`` at ``(x, y)``:
    written here from the definitions (docs/format.md), not with the gait's own mapping.
    """
    R, o = _rz(yaw), np.array([x, y, 0.0])
    out = dict(S)
    for k in ("base_position", "com"):
        out[k] = np.einsum("ij,nj->ni", R, S[k]) + o
    for k in (
        "base_linear_velocity",
        "base_angular_velocity",
        "base_linear_acceleration",
        "base_angular_acceleration",
    ):
        out[k] = np.einsum("ij,nj->ni", R, S[k])
    out["zmp"] = np.einsum("ij,nj->ni", R[:2, :2], S["zmp"]) + o[:2]
    # the base quaternion of R * R0, by the Hamilton product with (0, 0, sin, cos)(yaw / 2)
    h = np.array([0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)])
    qx, qy, qz, qw = S["base_quaternion"].T
    hx, hy, hz, hw = h
    out["base_quaternion"] = np.column_stack(
        [
            hw * qx + hx * qw + hy * qz - hz * qy,
            hw * qy - hx * qz + hy * qw + hz * qx,
            hw * qz + hx * qy - hy * qx + hz * qw,
            hw * qw - hx * qx - hy * qy - hz * qz,
        ]
    )
    for s in Side:
        w = S[f"contact_wrench_{s.value}"]
        f = np.einsum("ij,nj->ni", R, w[:, :3])
        m = np.einsum("ij,nj->ni", R, w[:, 3:]) + np.cross(o, f)
        out[f"contact_wrench_{s.value}"] = np.column_stack([f, m])
    return out


def _quat_error(qa: np.ndarray, qb: np.ndarray) -> float:
    """Largest component difference of two unit-quaternion series, either sign (about half the
    rotation angle between them for small ones) [1].
    """
    qa = qa / np.linalg.norm(qa, axis=1, keepdims=True)
    qb = qb / np.linalg.norm(qb, axis=1, keepdims=True)
    return float(np.minimum(np.abs(qa - qb).max(1), np.abs(qa + qb).max(1)).max())


def _mismatch(A: dict, B: dict) -> dict[str, float]:
    """Largest difference per sample dataset (quaternions by angle)."""
    out = {}
    for k in A:
        if k == "base_quaternion":
            out[k] = _quat_error(A[k], B[k])
        else:
            out[k] = float(np.abs(np.asarray(A[k]) - np.asarray(B[k])).max())
    return out


@pytest.fixture(scope="module")
def walks(walk_db):
    """The plan, and per start (``"zero"`` and :data:`STARTS`) its gait and 5 ms samples."""
    with open_database(walk_db) as db:
        plan = plan_distance(FlagGraph.from_database(db), DISTANCE, 0.2)
        out = {}
        for key, start in {"zero": None, **STARTS}.items():
            g = build_walk(db, plan, f"walk_{key}", start=start)
            out[key] = (g, g.sample())
    return plan, out


@pytest.mark.parametrize("key", list(STARTS))
@pytest.mark.slow
def test_turned_walk_is_the_rotated_walk(walks, key):
    _, w = walks
    (g0, S0), (g, S) = w["zero"], w[key]
    x, y, yaw = STARTS[key]
    err = _mismatch(rotate_samples(S0, x, y, yaw), S)
    bad = {k: v for k, v in err.items() if v > TOL}
    assert not bad, f"{key=} {bad=}"
    # the check can fail: the same comparison against a walk turned 0.01 deg less, or with the
    # moments still about the unmoved origin, sees it
    err = _mismatch(rotate_samples(S0, x, y, yaw - np.radians(0.01)), S)
    assert err["zmp"] > 1e-5 and err["base_quaternion"] > 4e-5
    if np.hypot(x, y) > 0.0:
        off = rotate_samples(S0, 0.0, 0.0, yaw)
        assert np.abs(off["contact_wrench_left"][:, 3:] - S["contact_wrench_left"][:, 3:]).max() > 1
    # footsteps: the same feet and times, positions turned, yaw turned by the heading
    assert len(g.footsteps) == len(g0.footsteps)
    R, o = _rz(yaw), np.array([x, y, 0.0])
    for a, b in zip(g0.footsteps, g.footsteps, strict=True):
        assert (a.side, a.t_from, a.t_to, a.primitive) == (b.side, b.t_from, b.t_to, b.primitive)
        assert np.abs(R @ a.position + o - b.position).max() < TOL, f"{key=} step {a.index}"
        assert abs(_wrap(b.yaw - a.yaw - yaw)) < TOL, f"{key=} step {a.index}"
    # the walk's own account of where it went
    assert np.allclose(planar_pose(g.start_pose), (x, y, _wrap(yaw)), atol=TOL)
    assert g.distance == pytest.approx(g0.distance, abs=TOL)
    assert g.distance == pytest.approx(DISTANCE, abs=1e-6)
    assert np.allclose(g.displacement, g0.displacement, atol=TOL)
    end0 = planar_pose(g0.end_pose)
    end = planar_pose(g.end_pose)
    assert np.allclose(end[:2], (R @ [end0[0], end0[1], 0.0] + o)[:2], atol=TOL)
    assert abs(_wrap(end[2] - end0[2] - yaw)) < TOL


@pytest.mark.parametrize("key", list(STARTS))
@pytest.mark.slow
def test_turned_walk_against_forward_kinematics(walks, walk_db, key):
    """The stored configurations put every sole where the footsteps say, for as long as they
    say, and carry the stored CoM; the stored ZMP is that of the stored contact wrenches.
    """
    _, w = walks
    g, S = w[key]
    b = g.biped
    m, d = b.model, b.model.createData()
    x, y, yaw = STARTS[key]
    t = S["t"]
    for i in range(0, t.size, 7):
        q = np.concatenate([S["base_position"][i], S["base_quaternion"][i], S["joint_position"][i]])
        pin.framesForwardKinematics(m, d, q)
        com = pin.centerOfMass(m, d, q)
        assert np.abs(com - S["com"][i]).max() < 1e-9, f"{key=} t={t[i]:.3f}"
        for fs in g.footsteps:
            if not fs.t_from + 1e-9 < t[i] < fs.t_to - 1e-9:
                continue
            M = d.oMf[b.sole_frame_ids[fs.side]]
            # flat footprints only: a rolling foot touches at an edge, not with its sole frame
            if abs(M.translation[2]) < 1e-6 and np.abs(M.rotation[:, 2] - [0, 0, 1]).max() < 1e-6:
                assert np.abs(M.translation - fs.position).max() < 2e-3, f"{key=} {fs=}"
                assert abs(_wrap(planar_pose(M)[2] - fs.yaw)) < 2e-3
    # at the start: the stand frame of the soles, by forward kinematics, is the start pose
    q = np.concatenate([S["base_position"][0], S["base_quaternion"][0], S["joint_position"][0]])
    pin.framesForwardKinematics(m, d, q)
    soles = {s: d.oMf[b.sole_frame_ids[s]] for s in Side}
    mid = 0.5 * (soles[Side.LEFT].translation + soles[Side.RIGHT].translation)
    assert np.abs(mid[:2] - [x, y]).max() < 1e-9
    for s in Side:
        assert abs(_wrap(planar_pose(soles[s])[2] - yaw)) < 1e-9
    # the left foot is to the left of the heading
    left = soles[Side.LEFT].translation - soles[Side.RIGHT].translation
    assert left[:2] @ [-np.sin(yaw), np.cos(yaw)] > 0.1
    # ZMP of the total contact wrench (moments about the world origin)
    W = S["contact_wrench_left"] + S["contact_wrench_right"]
    zmp = np.column_stack([-W[:, 4] / W[:, 2], W[:, 3] / W[:, 2]])
    assert np.abs(zmp - S["zmp"]).max() < 1e-6


@pytest.mark.parametrize("key", list(STARTS))
@pytest.mark.slow
def test_turned_walk_verifies_alike(walks, key):
    _, w = walks
    (g0, S0), (g, S) = w["zero"], w[key]
    r0, r = verify_walk(g0, S0), verify_walk(g, S)
    assert r0.passed and r.passed, r.failures()
    assert set(r.checks) == set(r0.checks)
    for name, c in r.checks.items():
        a, b = r0.checks[name].worst, c.worst
        assert abs(a - b) <= 1e-6 * max(1.0, abs(a)), f"{key=} {name=} {a=} {b=}"
    assert r.min_zmp_margin == pytest.approx(r0.min_zmp_margin, abs=1e-9)
    assert r.extras["com_displacement"] == pytest.approx(r0.extras["com_displacement"], abs=1e-9)
    assert r.extras["com_displacement"] == pytest.approx(DISTANCE, abs=0.05)


@pytest.mark.slow
def test_join_check_does_not_depend_on_where_the_walk_is(walks, walk_db):
    """Far from the origin the contact moments about it are large; the joins compare each side
    in the later primitive's stance sole frame, so the jump is the same as near the origin.
    """
    plan, w = walks
    with open_database(walk_db) as db:
        far = build_walk(db, plan, start=(1000.0, -500.0, 0.3))
    r0, r = verify_walk(w["zero"][0], dt=5e-3), verify_walk(far, dt=5e-3)
    for name in ("join_wrench_jump", "join_base_position", "join_torque_jump"):
        assert r.checks[name].worst == pytest.approx(r0.checks[name].worst, abs=1e-9), name
    assert r.passed, r.failures()


@pytest.mark.slow
def test_broken_turned_placement_is_caught(walks):
    """A segment turned by 0.5 deg about its stance sole: the feet slip, the joins do not meet."""
    from dataclasses import replace

    _, w = walks
    g, _ = w["offset_137"]
    k = len(g.segments) // 2
    seg = g.segments[k]
    bad = seg.placement * pin.SE3(_rz(np.radians(0.5)), np.zeros(3))
    g.segments[k] = replace(seg, placement=bad)
    try:
        rep = verify_walk(g, dt=5e-3)
    finally:
        g.segments[k] = seg
    failed = {c.name for c in rep.checks.values() if not c.passed}
    assert {"contact_slip_xy", "join_base_position"} <= failed, failed


@pytest.mark.slow
def test_turned_walk_file_csv_and_plot(walks, walk_db, tmp_path):
    _, w = walks
    g, S = w["offset_137"]
    x, y, yaw = STARTS["offset_137"]
    rep = verify_walk(g, S, dt=5e-3)
    out = tmp_path / "turned.h5"
    write_walk(out, g, walk_db, S, rep)
    gf = read_walk(out)
    assert np.allclose(gf.attrs["start_pose"], (x, y, _wrap(yaw)), atol=1e-12)
    assert np.allclose(gf.footsteps["yaw"], [f.yaw for f in g.footsteps], atol=0)
    # rebuilt from its own placements: the same turned walk
    g2 = load_walk(out)
    S2 = g2.sample_at(S["t"][::40])
    err = _mismatch({k: S[k][::40] for k in S}, S2)
    assert max(err.values()) < 1e-12, err
    # CSV: the world samples, as written
    write_walk_csv(tmp_path / "turned.csv", g.biped, S)
    data = np.loadtxt(tmp_path / "turned.csv", delimiter=",", skiprows=1)
    head = (tmp_path / "turned.csv").read_text().splitlines()[0].split(",")
    col = {h.split(" [")[0]: j for j, h in enumerate(head)}
    for k, c in (("base_position.x", 0), ("base_position.y", 1)):
        assert np.abs(data[:, col[k]] - S["base_position"][:, c]).max() < 1e-8
    assert np.abs(data[:, col["zmp.y"]] - S["zmp"][:, 1]).max() < 1e-8
    assert (
        np.abs(data[:, col["contact_wrench_left.mz"]] - S["contact_wrench_left"][:, 5]).max() < 1e-6
    )
    # the plot: footprints at their yaw, support polygons inside the union of the soles
    from wpsynth.replay.plotting import plot_walk_path

    fig = plot_walk_path(g.biped, gf.samples, gf.footsteps, gf.sequence)
    ax = fig.axes[0]
    lines = {ln.get_gid(): np.asarray(ln.get_xydata()) for ln in ax.get_lines() if ln.get_gid()}
    b = g.biped
    for fs in g.footsteps:
        M = pin.SE3(_rz(fs.yaw), fs.position)
        want = np.array([M.act(np.array([u, v, 0.0]))[:2] for u, v in b.foot.vertices(fs.side)])
        got = lines[f"footstep:{fs.index}"][:4]
        assert np.abs(got - want).max() < 1e-9, fs
        # the toe points along the heading
        toe = 0.5 * (got[1] + got[2]) - 0.5 * (got[0] + got[3])
        assert toe @ [np.cos(yaw), np.sin(yaw)] > 0.99 * np.linalg.norm(toe)
    support = [k for k in lines if k.startswith("support:")]
    assert any(k.endswith(":double") for k in support)
    assert any(k.endswith(":left") for k in support) and any(k.endswith(":right") for k in support)
    corners = np.vstack([lines[f"footstep:{fs.index}"][:4] for fs in g.footsteps])
    for k in support:  # every polygon corner is a footprint corner (the feet were placed)
        dmin = np.linalg.norm(lines[k][:, None, :] - corners[None], axis=2).min(axis=1)
        assert dmin.max() < 2e-3, k
    assert ax.get_aspect() == 1.0
    assert main(["plot", str(out), "-o", str(tmp_path / "figs")]) == 0
    assert (tmp_path / "figs" / "walk_offset_137_path.png").stat().st_size > 10_000


@pytest.mark.slow
def test_plan_cli_start(walk_db, tmp_path, capsys):
    out = tmp_path / "g.h5"
    args = ["plan", str(walk_db), "--distance", "0.4", "--step-length", "0.2", "-o", str(out)]
    assert main([*args, "--start", "0.5,0.25,-90"]) == 0, capsys.readouterr().err
    gf = read_walk(out)
    assert np.allclose(gf.attrs["start_pose"], (0.5, 0.25, -np.pi / 2), atol=1e-12)
    end = gf.attrs["end_pose"]
    assert np.allclose(end, (0.5, 0.25 - gf.attrs["distance"], -np.pi / 2), atol=1e-9)
    assert "deg)" in capsys.readouterr().out
    assert main([*args, "--start", "0.5,0.25"]) == 2
    assert "--start" in capsys.readouterr().err


@pytest.mark.slow
def test_turned_walk_replays_alike(walks, walk_db):
    """MuJoCo: the start of a walk (the start primitive, which steps, and a ZMP shift) at 137 deg
    and off the origin passes the replay's criteria as the straight one does, and the simulated
    base follows the same path, turned.
    """
    from wpsynth.replay import build_sim_model, replay

    x, y, yaw = STARTS["offset_137"]
    with open_database(walk_db) as db:
        plan = plan_distance(FlagGraph.from_database(db), 0.2, 0.2)
        g0, g = build_walk(db, plan), build_walk(db, plan, start=(x, y, yaw))
    assert g.segments[0].primitive.name.startswith("start")
    t = g.grid()
    t = t[t <= g.segments[2].t0 + 1e-9]  # ~4 s: a replay is about real time
    S0, S = g0.sample_at(t), g.sample_at(t)
    sim = build_sim_model(g.biped)
    r0, r = replay(g0.biped, S0, sim=sim), replay(g.biped, S, sim=sim)
    assert r0.passed, r0.failures()
    assert r.passed, r.failures()
    # contact events make a replay sensitive to rounding (a corner touching one step earlier):
    # the feet and the base agree to a millimetre, not to the last digit
    for name in ("base_tilt", "sole_lift", "sole_slip", "final_base_error", "base_rotation_error"):
        a, b = r0.criterion(name).worst, r.criterion(name).worst
        assert abs(a - b) < 1e-3, f"{name} {a=} {b=}"
    # the simulated base, seen from the start frame, walks the straight walk's path
    back = (r.trace.base_position - [x, y, 0.0]) @ _rz(yaw)
    assert np.abs(back - r0.trace.base_position).max() < 3e-3
    # the replay measures in the world: the first 1.5 s with the base left unturned fail
    n = int(np.searchsorted(S["t"], 1.5))
    wrong = {k: v[:n] for k, v in S.items()}
    for k in ("base_quaternion", "base_linear_velocity", "base_angular_velocity"):
        wrong[k] = S0[k][:n]
    bad = replay(g.biped, wrong, sim=sim)
    assert not bad.passed, bad.summary()


# -------------------------------------------------------------------------------------------------
# foot collision
# -------------------------------------------------------------------------------------------------
def _brute_separation(A: np.ndarray, B: np.ndarray, n: int = 200) -> float:
    """Distance between the polygon boundaries by dense sampling, negative if they overlap."""

    def boundary(P):
        s = np.linspace(0, 1, n, endpoint=False)[:, None]
        return np.vstack([P[k] + s * (P[(k + 1) % len(P)] - P[k]) for k in range(len(P))])

    def inside(P, pts):
        e = np.roll(P, -1, 0) - P
        cr = e[None, :, 0] * (pts[:, None, 1] - P[None, :, 1]) - e[None, :, 1] * (
            pts[:, None, 0] - P[None, :, 0]
        )
        return (cr >= 0).all(axis=1) | (cr <= 0).all(axis=1)

    ba, bb = boundary(A), boundary(B)
    if inside(A, bb).any() or inside(B, ba).any():
        return -1.0
    return float(np.linalg.norm(ba[:, None] - bb[None], axis=2).min())


def test_sole_separation_against_brute_force():
    rng = np.random.default_rng(7)
    sole = np.array([[-0.06, -0.045], [0.1, -0.045], [0.1, 0.045], [-0.06, 0.045]])
    A, B, want = [], [], []
    for _ in range(60):
        a = sole @ _rz(rng.uniform(-np.pi, np.pi))[:2, :2].T
        pb = sole[::-1] @ _rz(rng.uniform(-np.pi, np.pi))[:2, :2].T + rng.uniform(-0.25, 0.25, 2)
        A.append(a)
        B.append(pb)
        want.append(_brute_separation(a, pb))
    got = polygon_separation(np.array(A), np.array(B))
    want = np.array(want)
    apart = want > 0
    assert apart.sum() > 10 and (~apart).sum() > 10
    assert np.all(got[~apart] < 0)
    # sampled boundaries overestimate the distance by at most the sampling step (0.8 mm)
    assert np.abs(got[apart] - want[apart]).max() < 1e-3
    assert np.all(got[apart] <= want[apart] + 1e-12)
    # overlap depth of two parallel soles 2 cm into each other
    d = polygon_separation(sole[None], (sole + [0.0, 0.07])[None])
    assert d[0] == pytest.approx(-0.02, abs=1e-12)


@pytest.mark.slow
def test_foot_collision_is_caught(walks):
    """The straight walk with its left hip swung inwards over the first second: the left sole
    crosses the right one and ``foot_separation`` fails there (it passes on the real walk).
    """
    _, w = walks
    g, S = w["offset_137"]
    b = g.biped
    dense = g.sample_at(np.arange(0.0, 1.0, 2e-3))
    E = Recomputation(b, dense)
    ok = walk_checks(b, g.contact_groups(E.t), dense, E, "")["foot_separation"]
    assert ok.passed and ok.worst > 50.0  # [mm]
    bad = dict(dense)
    q = dense["joint_position"].copy()
    ramp = np.clip(dense["t"] / 0.5, 0.0, 1.0)
    q[:, b.joint_index("left_hip_roll")] -= 0.35 * ramp
    bad["joint_position"] = q
    E = Recomputation(b, bad)
    c = walk_checks(b, g.contact_groups(E.t), bad, E, "")["foot_separation"]
    assert not c.passed and c.worst < 0.0, c
    assert c.where is not None and c.where > 0.1
