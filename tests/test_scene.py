"""Scenes (issue 26): the file, its one-line refusals, the risers it needs against a hand count,
what a flat-ground library serves, and ``wpsynth plan --scene`` on a small real library.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from wpsynth.errors import PlanningError, SpecError
from wpsynth.model.robot import FootGeometry
from wpsynth.walk.scene import Terrain, check_for_robot, load_scene, parse_scene, unserved

ROOT = Path(__file__).resolve().parents[1]
SCENES = sorted((ROOT / "problems").glob("*/scenes/*.toml"))
FOOT = FootGeometry(toe=0.12, heel=0.06, inner=0.04, outer=0.05)  # 0.18 m long


def _scene(text: str, tmp_path: Path, name: str = "scene.toml"):
    p = tmp_path / name
    p.write_text(text)
    return load_scene(p)


def test_the_shipped_scenes_read_and_need_what_their_comments_say():
    assert {p.parent.parent.name + "/" + p.stem for p in SCENES} >= {
        "tulip/stairs", "tulip/ramp", "tulip/step_over", "tulip/course", "talos/stairs",
    }  # fmt: skip
    need = {p.parent.parent.name + "/" + p.stem: unserved(load_scene(p), Terrain()) for p in SCENES}
    assert need["tulip/room"] is None  # keep-out regions only: flat ground serves it
    assert "0.040 m riser" in need["tulip/stairs"]
    assert "0.080 m riser" in need["tulip/course"]
    assert "10.0 deg" in need["tulip/ramp"]
    assert "0.040 x 0.060 m" in need["tulip/step_over"]
    assert "0.150 m riser" in need["talos/stairs"]


def test_risers_against_a_hand_count(tmp_path):
    """Three 0.04 m steps up, a landing, one 0.08 m step down: the risers are the height
    differences of touching boxes, and the floor under the first and the last."""
    s = _scene(
        "[[box]]\ncenter = [0.5, 0]\nsize = [0.2, 0.6, 0.04]\n"
        "[[box]]\ncenter = [0.7, 0]\nsize = [0.2, 0.6, 0.08]\n"
        "[[box]]\ncenter = [1.0, 0]\nsize = [0.4, 0.6, 0.12]\n"
        "[[box]]\ncenter = [1.3, 0]\nsize = [0.2, 0.6, 0.04]\n",
        tmp_path,
    )
    got = sorted(s.risers())
    assert got == sorted([
        ("box[0]", 0.04), ("box[0]-box[1]", 0.04), ("box[1]-box[2]", 0.04),
        ("box[2]-box[3]", 0.08), ("box[3]", 0.04),
    ])  # fmt: skip
    have = Terrain(risers=(0.04,))
    assert "0.080 m riser" in unserved(s, have) and "0.040 m" in unserved(s, have)
    assert unserved(s, Terrain(risers=(0.04, 0.08))) is None


def test_a_slope_normal_is_its_tilt():
    s = parse_scene({"slope": [{"center": [1, 0], "size": [1, 1], "angle": 10.0, "yaw": 90.0}]})
    n = s.slopes[0].normal
    # rising along world +y by 10 deg: the normal leans towards -y
    assert np.allclose(n, [0.0, -np.sin(np.radians(10)), np.cos(np.radians(10))], atol=1e-12)
    assert s.slopes[0].height == pytest.approx(0.5 * np.tan(np.radians(10.0)))


BAD = [
    ("[[box]]\ncenter = [1, 0]\nsize = [0.3, 0.6, 0.04]\ncolour = 'red'\n", r"box\[0\]\.colour"),
    ("[[box]]\ncenter = [1, 0]\nsize = [0.3, 0.6, 0.04]\n"
     "[[box]]\ncenter = [1.2, 0]\nsize = [0.3, 0.6, 0.08]\n", r"box\[1\]: overlaps box\[0\]"),
    ("[[step_over]]\ncenter = [1, 0]\nsize = [0.06, 0.6, 0.04]\n[goal]\nx = 1.0\n",
     "goal.*on no surface.*step_over"),
    ("[goal]\nx = 1.0\n[keep_out]\n[[keep_out.disc]]\ncenter = [1, 0]\nradius = 0.2\n",
     "goal.*on no surface.*keep_out.disc"),
    ("[[slope]]\ncenter = [1, 0]\nsize = [1, 1]\nangle = 50\n", r"slope\[0\]\.angle"),
    ("[[box]]\ncenter = [1, 0]\nsize = [0.3, 0.6]\n", r"box\[0\]\.size"),
    ("[stairs]\n", "stairs: unknown field"),
    ("[keep_out]\nclearence = 0.1\n", "keep_out.clearence"),
]  # fmt: skip


@pytest.mark.parametrize(("text", "match"), BAD)
def test_a_bad_scene_is_one_line_naming_the_file_and_field(text, match, tmp_path):
    with pytest.raises(SpecError, match=match) as err:
        _scene(text, tmp_path)
    assert "\n" not in str(err.value) and "scene.toml" in str(err.value)


def test_the_robot_checks_treads_and_the_standing_posture(tmp_path):
    short = _scene("[[box]]\ncenter = [1, 0]\nsize = [0.15, 0.6, 0.04]\n", tmp_path)
    with pytest.raises(SpecError, match=r"box\[0\]\.size\[0\].*shorter than the foot"):
        check_for_robot(short, FOOT, 0.16)
    under = _scene("[[box]]\ncenter = [0.05, -0.08]\nsize = [0.3, 0.1, 0.04]\n", tmp_path)
    with pytest.raises(SpecError, match=r"box\[0\]: intersects the right sole"):
        check_for_robot(under, FOOT, 0.16)
    near = _scene(
        "[keep_out]\nclearance = 0.05\n[[keep_out.disc]]\ncenter = [0, 0.25]\nradius = 0.1\n",
        tmp_path,
    )
    with pytest.raises(SpecError, match=r"keep_out.disc\[0\].*left sole"):
        check_for_robot(near, FOOT, 0.16)
    # the same box beside the feet is fine, and so is a start moved away from it
    check_for_robot(_scene("[[box]]\ncenter = [0.6, 0]\nsize = [0.3, 0.6, 0.04]\n", tmp_path),
                    FOOT, 0.16)  # fmt: skip
    moved = _scene("[start]\nx = -1.0\n[[box]]\ncenter = [0.05, -0.08]\nsize = [0.3, 0.1, 0.04]\n",
                   tmp_path)  # fmt: skip
    check_for_robot(moved, FOOT, 0.16)


@pytest.mark.slow
@pytest.mark.xdist_group("walk")
def test_plan_scene_cli(walk_db, tmp_path, capsys):
    """A flat scene with a keep-out region plans like --obstacles; a stair scene is refused in
    one line naming the riser, exits non-zero and writes nothing."""
    from wpsynth.cli import main
    from wpsynth.walk.walk_file import read_walk

    flat = tmp_path / "flat.toml"
    flat.write_text("[goal]\nx = 0.4\n[keep_out]\n[[keep_out.disc]]\ncenter = [0.3, 0.6]\n"
                    "radius = 0.1\n")  # fmt: skip
    out = tmp_path / "scene.h5"
    rc = main(["plan", str(walk_db), "--scene", str(flat), "-o", str(out)])
    text = capsys.readouterr().out
    assert rc == 0, text
    assert "scene            0 boxes" in text
    gf = read_walk(out, samples=False)
    assert np.abs(gf.attrs["achieved"] - [0.4, 0.0, 0.0]).max() < 1e-3
    import h5py

    from wpsynth.walk.scene import read_scene

    with h5py.File(out) as f:  # the scene it was planned through, stored with the walk
        stored = read_scene(f["walks/walk"])
    assert stored == load_scene(flat)
    stairs = ROOT / "problems" / "tulip" / "scenes" / "stairs.toml"
    bad = tmp_path / "stairs.h5"
    rc = main(["plan", str(walk_db), "--scene", str(stairs), "-o", str(bad)])
    err = capsys.readouterr().err
    assert rc != 0 and not bad.exists()
    assert "0.040 m riser" in err and len(err.strip().splitlines()) == 1, err


def test_unserved_names_the_nearest_the_library_has():
    s = parse_scene({"box": [{"center": [1, 0], "size": [0.3, 0.6, 0.11]}]}, "s.toml")
    why = unserved(s, Terrain(risers=(0.04, 0.08)))
    assert "0.110 m riser" in why and "nearest riser: 0.080 m (has 0.040, 0.080)" in why
    from wpsynth.walk.scene import serve

    with pytest.raises(PlanningError, match="0.110 m riser"):
        serve(s, FOOT, 0.16)  # a flat-ground library
    serve(s, FOOT, 0.16, Terrain(risers=(0.11,)))  # one that has the riser


def test_a_ramp_needs_its_angle_and_the_transitions_onto_it():
    """A 10 deg ramp: a library without slopes names the nearest it has; one with slope
    primitives of that angle still lacks the steps between the floor and the slope."""
    s = parse_scene({"slope": [{"center": [1, 0], "size": [1, 0.6], "angle": -10.0}]}, "s.toml")
    why = unserved(s, Terrain(slopes=(5.0,)))
    assert "slope primitives for 10.0 deg" in why and "nearest slope: 5.0 deg" in why
    why = unserved(s, Terrain(slopes=(5.0, 10.0)))
    assert "walks 10.0 deg slopes" in why and "no transitions between the floor and a slope" in why
    assert unserved(s, Terrain(slopes=(10.0,), slope_transitions=True)) is None


def test_a_stored_scene_reads_back_as_it_was(tmp_path):
    """write_scene / read_scene: every box, slope, step-over and keep-out region, the start and
    the goal, as plain rows (h5py only); the course scene of issue 26."""
    import h5py

    from wpsynth.walk.scene import read_scene, write_scene

    scene = load_scene(ROOT / "problems" / "tulip" / "scenes" / "course.toml")
    with h5py.File(tmp_path / "s.h5", "w") as f:
        write_scene(f.create_group("walk"), scene)
    with h5py.File(tmp_path / "s.h5") as f:
        g = f["walk/scene"]
        assert g["boxes"].shape == (6, 6) and g["slopes"].shape == (1, 7)
        assert g["boxes"].attrs["columns"] == "x y depth width height yaw"
        assert np.allclose(g["boxes"][0], [0.625, 0.0, 0.25, 0.8, 0.08, 0.0])
        back = read_scene(f["walk"])
        assert read_scene(f) is None
    assert back == scene


class _Node:
    """A stand-in for a meshcat visualizer node that records what is drawn where."""

    def __init__(self, log, path=""):
        self.log, self.path = log, path

    def __getitem__(self, key):
        return _Node(self.log, f"{self.path}/{key}")

    def set_object(self, geometry, material=None):
        self.log.setdefault(self.path, {})["geometry"] = geometry

    def set_transform(self, M):
        self.log.setdefault(self.path, {})["transform"] = np.asarray(M)


def test_the_viewer_draws_the_scene_where_it_is():
    """Every box, step-over, slope and keep-out region of the course (and the room) is drawn:
    a box's centre at half its height over its footprint's centre, a slope's plate tilted so
    that its normal is the slope's (independent: Slope.normal against the drawn z axis)."""
    from wpsynth.view.page import OVERLAY_NODE, PageBuilder

    course = load_scene(ROOT / "problems" / "tulip" / "scenes" / "course.toml")
    room = load_scene(ROOT / "problems" / "tulip" / "scenes" / "room.toml")
    for scene in (course, room):
        log: dict = {}
        builder = PageBuilder.__new__(PageBuilder)  # no meshcat server: only the drawing
        builder.vis = _Node(log)
        builder._scene(scene)
        drawn = {k.rsplit("/", 1)[-1] for k in log}
        n = len(scene.boxes) + len(scene.step_overs) + len(scene.slopes) + len(scene.keep_out)
        assert len(drawn) == n
        for i, b in enumerate(scene.boxes):
            M = log[f"/{OVERLAY_NODE}/scene/box_{i:03d}"]["transform"]
            assert np.allclose(M[:3, 3], [*b.center, b.height / 2])
        for i, s in enumerate(scene.slopes):
            M = log[f"/{OVERLAY_NODE}/scene/slope_{i:03d}"]["transform"]
            assert np.allclose(M[:3, 2], s.normal, atol=1e-12)
