"""Stairs (issue 26): flags with a height, the clearance rows' geometry, the clipped support
polygon, a stair step solved and verified (physics and a corrupted file), and the planner over a
scene's flights.
"""

from __future__ import annotations

import numpy as np
import pytest

from problems import PROBLEMS
from wpsynth.errors import PlanningError
from wpsynth.library.graph import Edge, FlagGraph
from wpsynth.model.robot import Side
from wpsynth.model.terrain import (
    EDGE_TOLERANCE,
    SwingProfile,
    clip_to_tread,
    corner_bounds,
    sole_crossings,
    swing_profile,
)
from wpsynth.motion.flags import PostureFlag, Weight, advance, parse_flag, relative_height
from wpsynth.motion.mirror import mirror_flag
from wpsynth.motion.primitive import PrimitiveKind
from wpsynth.synthesis.layouts import primitive_flags
from wpsynth.synthesis.spec import PhaseSpec, PrimitiveSpec

ROBOT = PROBLEMS / "tulip" / "robot.toml"
STEP = {"pre_swing": PhaseSpec(0.4, 6, 8), "swing": PhaseSpec(0.8, 8, 18),
        "post_swing": PhaseSpec(0.4, 6, 8)}  # fmt: skip


def _stair(kind=PrimitiveKind.STEP, swing=Side.LEFT, L=0.5, to_L=None, a=0.08, b=0.08):
    phases = {"shift": PhaseSpec(1.6, 9, 16)} if kind is PrimitiveKind.ZMP_SHIFT else STEP
    return PrimitiveSpec(
        robot_path=ROBOT, swing=swing, step_length=L, to_step_length=to_L, track_width=0.16,
        clearance=0.03, zmp_margin=0.01, phases=phases, kind=kind, tread=0.25, from_rise=a,
        to_rise=b,
    )  # fmt: skip


# -- flags ------------------------------------------------------------------------------------
def test_a_flag_names_the_height_of_the_front_foot():
    f = PostureFlag(0.16, Side.LEFT, 0.25, Weight.REAR, dz=0.08)
    assert str(f) == "ds[front=left,dx=0.2500,w=0.1600,dz=+0.0800,weight=rear]"
    assert parse_flag(str(f)) == f
    assert mirror_flag(f) == PostureFlag(0.16, Side.RIGHT, 0.25, Weight.REAR, dz=0.08)
    # the rear foot loaded: the front one is dz above it; the front foot loaded: the rear below
    assert relative_height(f, Side.RIGHT) == pytest.approx(0.08)
    assert relative_height(f, Side.LEFT) == pytest.approx(-0.08)
    # flat flags print and parse as before the field
    flat = "ds[front=left,dx=0.1000,w=0.1600,weight=rear]"
    assert str(parse_flag(flat)) == flat and parse_flag(flat).dz == 0.0
    with pytest.raises(ValueError, match="level"):
        PostureFlag(0.16, dz=0.08)
    with pytest.raises(ValueError, match="backward"):
        PostureFlag.placed(0.16, Side.LEFT, -0.25, Weight.REAR, dz=0.08)


def test_stair_primitives_concatenate_by_flag_and_mirror():
    """entry -> shift -> step (other foot) -> shift -> exit, each end flag the next start flag,
    for both feet and both directions (the right-foot specs are the mirror images)."""
    for rise in (0.08, -0.04):
        for first in (Side.LEFT, Side.RIGHT):
            other = first.other
            seq = [
                _stair(PrimitiveKind.TRANSITION, first, 0.3, 0.5, 0.0, rise),
                _stair(PrimitiveKind.ZMP_SHIFT, first, a=rise, b=rise),
                _stair(PrimitiveKind.STEP, other, a=rise, b=rise),
                _stair(PrimitiveKind.ZMP_SHIFT, other, a=rise, b=rise),
                _stair(PrimitiveKind.TRANSITION, first, 0.5, 0.3, rise, 0.0),
            ]
            flags = [primitive_flags(s) for s in seq]
            for (_, end), (start, _) in zip(flags, flags[1:], strict=False):
                assert end == start
            assert flags[0][0].dz == 0.0 and flags[-1][1].dz == 0.0
            assert flags[2][0].dz == pytest.approx(rise)
            mirrored = [primitive_flags(s.mirrored()) for s in seq]
            assert mirrored == [(mirror_flag(a), mirror_flag(b)) for a, b in flags]


# -- geometry ---------------------------------------------------------------------------------
def test_the_swing_passes_the_edges_of_sole_centred_treads():
    """TULip (sole centre 0.02 m ahead of the sole frame) on 0.25 m treads: the stance sole is
    centred, so its tread's rear edge is 0.105 m behind its frame and its front edge 0.145 m
    ahead; the rear and landing soles are centred on theirs (a tread away)."""
    p = swing_profile(0.25, 0.02, 0.08, 0.08)
    assert p.edges == pytest.approx((-0.105, 0.145)) and p.heights == (-0.08, 0.0, 0.08)
    sole = np.array([-0.06, 0.10])  # heel and toe x of a sole frame
    for frame, height in ((-0.25, -0.08), (0.0, 0.0), (0.25, 0.08)):
        x = frame + sole
        assert np.all(p.height_at(x) == height)  # the whole sole on its tread
        gaps = np.abs(np.subtract.outer(x, np.array(p.edges)))
        assert gaps.min() == pytest.approx(0.045)  # the same gap to the edges either side
    assert swing_profile(0.25, 0.02, 0.0, 0.04).edges == pytest.approx((0.145,))
    assert swing_profile(0.25, 0.02, -0.04, 0.0).heights == (0.04, 0.0)
    assert swing_profile(None, 0.02, 0.0, 0.0).flat


def _clears(profile: SwingProfile, a: np.ndarray, b: np.ndarray, shift: float) -> bool:
    """Every point of the segment a -> b above the ground of ``profile`` moved by ``shift``."""
    moved = SwingProfile(tuple(e + shift for e in profile.edges), profile.heights)
    w = np.linspace(0.0, 1.0, 400)[:, None]
    p = a + w * (b - a)
    return bool(np.all(p[:, 1] >= moved.height_at(p[:, 0]) - 1e-12))


@pytest.mark.parametrize("rise", [0.08, -0.08, 0.04])
def test_the_clearance_rows_keep_every_segment_clear_of_every_edge_in_the_band(rise):
    """Points drawn at random inside each sample's bounds (:func:`corner_bounds`, for the sole's
    crossing schedule) give a polyline that clears the treads wherever the planner puts the
    edges within the band; without the forward rows random polylines cut a nosing."""
    rng = np.random.default_rng(26)
    profile = swing_profile(0.25, 0.02, rise, rise)
    s = np.linspace(0.0, 1.0, 19)[1:]
    verts = np.array([0.10, 0.10, -0.06, -0.06])
    x0, x1 = -0.25 + verts, 0.25 + verts
    cross = sole_crossings(profile, s, x0, x1, len(s) - 4)
    cut_without = 0
    for c in range(4):
        x_lo, x_hi, z_lo, _ = corner_bounds(profile, s, x0[c], x1[c], len(s) - 4, 1e-3, 0.03,
                                            cross=cross)  # fmt: skip
        for _ in range(200):
            lo = np.maximum(x_lo, -0.5)
            hi = np.minimum(x_hi, 0.6)
            x = lo + rng.random(len(s)) * (hi - lo)
            z = z_lo + rng.random(len(s)) * 0.02
            pts = np.column_stack([x, z])
            for shift in (-EDGE_TOLERANCE, 0.0, EDGE_TOLERANCE):
                for a, b in zip(pts, pts[1:], strict=False):
                    assert _clears(profile, a, b, shift)
            free = np.column_stack([-0.5 + rng.random(len(s)) * 1.1, z])
            cut_without += not all(
                _clears(profile, a, b, 0.0) for a, b in zip(free, free[1:], strict=False)
            )
    assert cut_without > 0  # the forward rows are what keeps the polylines clear


def test_a_support_polygon_is_clipped_to_its_tread():
    """A sole centred on the stance tread keeps its corners; one that overhangs the tread's
    front edge (0.145 m) by 20 mm is cut there, one behind its rear edge at -0.105 m too."""
    p = swing_profile(0.25, 0.02, 0.08, 0.08)
    sole = np.array([[-0.06, -0.045], [0.10, -0.045], [0.10, 0.045], [-0.06, 0.045]])
    pts = np.stack([sole, sole + [0.065, 0.0], sole - [0.06, 0.0]])
    out = clip_to_tread(pts, p)
    np.testing.assert_array_equal(out[0], sole)
    assert out[1][:, 0].max() == pytest.approx(0.145) and out[1][:, 0].min() == pytest.approx(0.005)
    assert out[2][:, 0].min() == pytest.approx(-0.105) and out[2][:, 0].max() == pytest.approx(0.04)
    assert clip_to_tread(pts, swing_profile(None, 0.02, 0.0, 0.0)) is pts


# -- the planner on a synthetic library --------------------------------------------------------
def _edge(spec: PrimitiveSpec, energy: float = 1.0) -> Edge:
    a, b = primitive_flags(spec)
    return Edge(spec.name, spec.kind.value, str(a), str(b), spec.stance,
                advance(a, b, spec.stance), energy, 1.0)  # fmt: skip


def _library(rises=(0.04,)) -> FlagGraph:
    """Flat steps of 0.10 ... 0.30 m with transitions, shifts, starts and stops, and the stair
    primitives of ``rises`` (both feet), as a flag graph (no solve: the planner reads flags)."""
    flat = {"pre_swing": STEP["pre_swing"], "swing": STEP["swing"],
            "post_swing": STEP["post_swing"]}  # fmt: skip
    base = PrimitiveSpec(robot_path=ROBOT, swing=Side.LEFT, step_length=0.2, track_width=0.16,
                         clearance=0.03, zmp_margin=0.01, phases=flat)  # fmt: skip
    K = PrimitiveKind
    specs = []
    lengths = (0.10, 0.15, 0.20, 0.25, 0.30)
    for L in lengths:
        specs += [base.with_changes(step_length=L)]
        specs += [base.with_changes(kind=K.ZMP_SHIFT, step_length=L,
                                    phases={"shift": PhaseSpec(1.6, 9, 16)})]  # fmt: skip
        stand = {"shift": PhaseSpec(1.0, 8, 12), **flat}
        for k in (K.START, K.STOP):
            specs += [base.with_changes(kind=k, step_length=L, phases=stand)]
    for a, b in zip(lengths, lengths[1:], strict=False):
        for L1, L2 in ((a, b), (b, a)):
            specs += [base.with_changes(kind=K.TRANSITION, step_length=L1, to_step_length=L2)]
    for h in rises:
        for r in (h, -h):
            specs += [
                _stair(K.TRANSITION, Side.LEFT, 0.3, 0.5, 0.0, r), _stair(a=r, b=r),
                _stair(K.ZMP_SHIFT, a=r, b=r), _stair(K.TRANSITION, Side.LEFT, 0.5, 0.3, r, 0.0),
            ]  # fmt: skip
    specs += [s.mirrored() for s in specs]
    return FlagGraph(_edge(s) for s in specs)


def test_a_walk_over_a_flight_up_and_down_is_planned_from_the_scene(tmp_path):
    from wpsynth.model.robot import load_robot
    from wpsynth.walk.scene import load_scene
    from wpsynth.walk.stairs import flights, ground_profile, plan_stairs

    (tmp_path / "s.toml").write_text(
        "[goal]\nx = 3.5\n"
        "[[box]]\ncenter = [1.125, 0.0]\nsize = [0.25, 0.8, 0.04]\n"
        "[[box]]\ncenter = [1.375, 0.0]\nsize = [0.25, 0.8, 0.08]\n"
        "[[box]]\ncenter = [2.0, 0.0]\nsize = [1.0, 0.8, 0.12]\n"
        "[[box]]\ncenter = [2.625, 0.0]\nsize = [0.25, 0.8, 0.08]\n"
        "[[box]]\ncenter = [2.875, 0.0]\nsize = [0.25, 0.8, 0.04]\n"
    )
    scene = load_scene(tmp_path / "s.toml")
    prof = ground_profile(scene, (0.0, 0.0, 0.0), 0.08)
    fl = flights(prof)
    assert [f.rise for f in fl] == [0.04, -0.04]
    assert fl[0].edges == pytest.approx((1.0, 1.25, 1.5)) and fl[0].tread == pytest.approx(0.25)
    foot = load_robot(ROBOT).foot
    graph = _library()
    plan = plan_stairs(graph, scene, (0.0, 0.0, 0.0), (3.5, 0.0, 0.0), foot)
    names = plan.names
    assert sum(n.startswith("step_") and "z+0.040" in n for n in names) == 2  # n - 1 per flight
    assert sum(n.startswith("step_") and "z-0.040" in n for n in names) == 2
    # every foot lands centred on its tread (within the band) or on flat ground
    feet = {Side.LEFT: 0.0, Side.RIGHT: 0.0}
    for n in names:
        e = graph.edges[n]
        other = e.stance.other
        rel = parse_flag(e.end)
        if rel.front is None:
            feet[other] = feet[e.stance]
        else:
            x = rel.dx if rel.front is other else -rel.dx
            feet[other] = feet[e.stance] + x
        xs = feet[other] + np.array([-0.06, 0.10])
        heights = [next(z for a, b, z in prof if a <= x <= b) for x in xs]
        assert heights[0] == heights[1], f"{n}: a sole across a riser at {xs}"
    assert abs(plan.distance - 3.5) <= 0.03


def test_a_flight_the_library_lacks_is_one_clear_error(tmp_path):
    from wpsynth.model.robot import load_robot
    from wpsynth.walk.scene import load_scene
    from wpsynth.walk.stairs import plan_stairs

    (tmp_path / "s.toml").write_text(
        "[goal]\nx = 2.0\n[[box]]\ncenter = [1.0, 0.0]\nsize = [1.0, 0.8, 0.08]\n"
    )
    scene = load_scene(tmp_path / "s.toml")
    with pytest.raises(
        PlanningError, match=r"a riser of \+0.080 m.*riser / tread: .*\+0.040 m / 0.250 m"
    ):
        plan_stairs(_library(), scene, (0.0, 0.0, 0.0), (2.0, 0.0, 0.0), load_robot(ROBOT).foot)


# -- a stair step solved: physics and a corrupted file -----------------------------------------
SMALL = {"pre_swing": PhaseSpec(0.4, 6, 8), "swing": PhaseSpec(0.8, 8, 18),
         "post_swing": PhaseSpec(0.4, 6, 8)}  # fmt: skip


@pytest.fixture(scope="module")
def stair_steps():
    """The TULip stair steps up and down 0.04 m, solved and verified (the library's phases)."""
    from wpsynth.check.verify import verify
    from wpsynth.synthesis.synthesizer import synthesizer_for

    out = {}
    for rise in (0.04, -0.04):
        spec = _stair(a=rise, b=rise).with_changes(phases=SMALL)
        syn = synthesizer_for(spec)
        prim, res = syn.solve(spec)
        assert res.found, res.status
        samples = prim.sample(syn.biped)
        out[rise] = (prim, samples, verify(prim, syn.biped, samples), syn.biped)
    return out


def _joint_work(samples) -> float:
    """The work of the joints, the trapezoidal integral of sum tau q' [J]."""
    p = np.sum(samples["joint_torque"] * samples["joint_velocity"], axis=1)
    t = samples["t"]
    return float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(t)))


@pytest.mark.parametrize("rise", [0.04, -0.04])
def test_a_stair_step_does_the_work_of_lifting_its_com(stair_steps, rise):
    """From rest to rest on contacts that do not move, the joints' work is the CoM's potential
    energy, m g dz (the work-energy theorem, independent of the NLP): up, the positive work is
    at least that; down, the joints absorb it. The two are not time-reverses of each other (a
    step down lands on its heel at rest and pushes off its toe as a step up does)."""
    from wpsynth.library.store import positive_work_of_samples

    prim, samples, rep, biped = stair_steps[rise]
    assert rep.passed, rep.failures()
    mg = biped.mass * biped.gravity
    dz = samples["com"][-1, 2] - samples["com"][0, 2]
    assert dz * rise > 0  # up (down) the flight, from the posture over one tread to the next
    assert _joint_work(samples) == pytest.approx(mg * dz, rel=0.02, abs=0.05)
    if rise > 0:
        assert positive_work_of_samples(samples) >= mg * dz
    up, down = stair_steps[0.04][0], stair_steps[-0.04][0]
    q_up = up.joints.evaluate(np.linspace(0, up.duration, 50))
    q_down_reversed = down.joints.evaluate(np.linspace(down.duration, 0, 50))
    assert np.abs(q_up - q_down_reversed).max() > 0.05


def test_a_corrupted_tread_height_is_caught_by_the_verifier(stair_steps, tmp_path):
    """A stored stair step whose landing tread is edited 2 cm lower reads back and fails the
    dense verification (its sole then stands above its tread); the stored one passes."""
    import h5py

    from wpsynth.check.verify import verify
    from wpsynth.library.database import open_database
    from wpsynth.library.store import write_primitives

    prim, samples, rep, biped = stair_steps[0.04]
    path = tmp_path / "stairs.h5"
    write_primitives(path, biped, [(prim, samples, rep)])
    with h5py.File(path, "a") as f:
        h = f[f"primitives/{prim.name}"].attrs["terrain_heights"].copy()
        assert h[-1] == pytest.approx(0.04)
        h[-1] -= 0.02
        f[f"primitives/{prim.name}"].attrs["terrain_heights"] = h
    with open_database(path) as db:
        bad = db.primitive(prim.name)
    assert bad.terrain.heights[-1] == pytest.approx(0.02)
    again = verify(bad, biped)
    assert not again.passed
    # its sole is 2 cm off the (corrupted) tread it stands on
    assert not again.checks["contact_height"].passed
    assert again.checks["contact_height"].worst == pytest.approx(20.0, abs=1.0)  # [mm]


def test_build_families_choose_the_specifications(tmp_path):
    """``wpsynth build --families``: the default TULip library's 16 left-foot stair specs, its
    2 steps over a box, its 16 slope specs and its 12 at creases are the terrain family; an
    unknown family is one error naming the flag, before any solve."""
    from wpsynth.errors import SpecError
    from wpsynth.library.build import build_library, spec_family
    from wpsynth.library.expand import folder_specs

    specs = folder_specs(PROBLEMS / "tulip")
    fam = [spec_family(s) for s in specs]
    assert fam.count("terrain") == 46 and {"static", "moving"} <= set(fam)
    assert all(s.on_terrain == (f == "terrain") for s, f in zip(specs, fam, strict=True))
    # the terrain family alone brings the flat primitives it is entered from and left to
    from wpsynth.library.build import family_specs
    from wpsynth.synthesis.layouts import primitive_flags

    alone = family_specs(specs, {"terrain"})
    names = {s.name for s in alone}
    assert {"transition_left_L0.300_to_L0.560", "transition_left_L0.560_to_L0.300",
            "zmp_shift_to_left_L0.560", "start_left_L0.300"} <= names  # fmt: skip
    flat = [s for s in alone if not s.on_terrain]
    terrain_flags = {str(f) for s in alone if s.on_terrain for f in primitive_flags(s)}
    assert flat and all(  # each of them shares a flag with a terrain primitive (either foot)
        {str(f) for f in primitive_flags(s)} & terrain_flags
        or {str(f) for f in primitive_flags(s.mirrored())} & terrain_flags
        for s in flat
    )
    with pytest.raises(SpecError, match="--families.*slopes.*static,moving,terrain"):
        build_library(PROBLEMS / "tulip", tmp_path / "x.h5", families=["slopes"])
    assert not (tmp_path / "x.h5").exists()
