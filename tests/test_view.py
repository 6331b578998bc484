"""wpsynth view: the motion it shows, the self-contained page, the live server, and the page in a
real browser (headless Chromium driven by Playwright), whose rendered robot must stand where
pinocchio's forward kinematics puts it.

The walk is planned on the session's small library (``walk_db``; its users share one xdist worker:
``xdist_group("walk")``).
"""

from __future__ import annotations

import re
import shutil
import threading
import urllib.request
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from wpsynth.cli import main
from wpsynth.view.motion import load_motion, motion_names
from wpsynth.view.page import ROBOT_NODE, keyframe_indices
from wpsynth.walk.walk_file import read_walk

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = [pytest.mark.xdist_group("walk"), pytest.mark.slow]


@pytest.fixture(scope="module")
def walk_file(walk_db, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("view") / "walk.h5"
    rc = main(["plan", str(walk_db), "--distance", "0.4", "--step-length", "0.2", "-o", str(out)])
    assert rc == 0
    return out


@pytest.fixture(scope="module")
def walk_page(walk_file) -> tuple[Path, object]:
    motion = load_motion(walk_file)
    page = walk_file.with_suffix(".html")
    rc = main(["view", str(walk_file), "-o", str(page)])
    assert rc == 0
    return page, motion


def test_motion_of_a_walk_and_of_a_primitive(walk_file, walk_db):
    m = load_motion(walk_file)
    gf = read_walk(walk_file)
    assert (m.kind, m.name) == ("walk", "walk")
    assert len(m.footprints) == len(gf.footsteps["side"])
    for fp, p in zip(m.footprints, gf.footsteps["position"], strict=True):
        # the sole frame origin is inside its footprint, on the floor
        assert np.all(fp.corners[:, 2] == pytest.approx(p[2], abs=1e-12))
        assert (
            fp.corners[:, :2].min(0).tolist() < p[:2].tolist() < fp.corners[:, :2].max(0).tolist()
        )
    # the phases tile the walk
    assert m.phases[0].t_from == 0.0
    assert m.phases[-1].t_to == pytest.approx(m.duration)
    for a, b in zip(m.phases[:-1], m.phases[1:], strict=True):
        assert b.t_from == pytest.approx(a.t_to)
    names = motion_names(walk_db)
    assert names["walks"] == []
    step = next(n for n in names["primitives"] if n.startswith("step_left"))
    p = load_motion(walk_db, step)
    # stance foot throughout, the swing foot before lift-off and after touch-down
    assert len(p.footprints) == 3
    assert p.footprints[0].t_from == 0.0 and p.footprints[0].t_to == pytest.approx(p.duration)
    assert np.allclose(p.footprints[0].corners[:, 2], 0.0)
    assert [ph.name for ph in p.phases] == ["pre_swing", "swing", "post_swing"]


def test_unknown_name_is_one_line(walk_file, capsys):
    assert main(["view", str(walk_file), "nope", "-o", "x.html"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "no primitive or walk 'nope'" in err and "walk" in err
    assert main(["view", str(walk_file), "--rate", "-1"]) == 2
    assert "--rate" in capsys.readouterr().err


def test_keyframes():
    t = np.arange(0, 1.0001, 0.005)
    assert keyframe_indices(t).tolist() == list(range(201))
    idx = keyframe_indices(t, 50.0)
    assert idx[0] == 0 and idx[-1] == 200 and set(np.diff(idx)) == {4}
    idx = keyframe_indices(t[:-2], 30.0)  # the last sample is always a keyframe
    assert idx[-1] == 198 and np.diff(idx)[:-1].max() == 7


def test_page_is_self_contained(walk_page):
    page, motion = walk_page
    text = page.read_text()
    assert "new MeshCat.Viewer" in text and "set_animation" not in text[:1000]
    # no external script, stylesheet or image: nothing to fetch
    assert not re.search(r"<(script|link|img)[^>]+(src|href)=", text)
    assert f"<title>{motion.biped.name}: walk walk</title>" in text


def test_serve_picks_any_motion(walk_db):
    from wpsynth.view.serve import LibraryServer

    server = LibraryServer(walk_db, port=0)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        index = urllib.request.urlopen(server.url, timeout=30).read().decode()
        names = motion_names(walk_db)["primitives"]
        assert all(f'value="{n}"' in index for n in names)
        page = urllib.request.urlopen(server.url + "view/" + names[0], timeout=60).read().decode()
        assert "new MeshCat.Viewer" in page and names[0] in page
        with pytest.raises(urllib.error.HTTPError):
            urllib.request.urlopen(server.url + "view/nope", timeout=30)
    finally:
        server.close()
        thread.join(10)


# ---------------------------------------------------------------------------------------------
# in a real browser
# ---------------------------------------------------------------------------------------------
_READ_POSES = """(names) => {
  const root = viewer.scene_tree.find(["meshcat"]).object;
  root.updateMatrixWorld(true);
  const out = {root: Array.from(root.matrixWorld.elements)};
  for (const n of names) {
    const node = viewer.scene_tree.find(["meshcat", ...n.split("/")]);
    out[n] = Array.from(node.object.matrixWorld.elements);
  }
  return out;
}"""


def _browser():
    playwright = pytest.importorskip("playwright.sync_api")
    if CHROMIUM is None:
        pytest.skip("Chromium is not installed (apt-get install chromium; .ci/run installs it)")
    return playwright.sync_playwright()


def _open(pw, page_path: Path):
    browser = pw.chromium.launch(
        executable_path=CHROMIUM,
        args=["--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"],
    )
    tab = browser.new_page(viewport={"width": 1100, "height": 700})
    errors: list[str] = []
    tab.on("pageerror", lambda e: errors.append(str(e)))
    tab.route("http*://**", lambda route: (errors.append(route.request.url), route.abort()))
    tab.goto(page_path.resolve().as_uri())
    tab.wait_for_function("typeof viewer !== 'undefined' && viewer.animator.actions.length > 0")
    return browser, tab, errors


def test_browser_pose_matches_pinocchio(walk_page, tmp_path, record_property):
    page, motion = walk_page
    biped = motion.biped
    geom = biped.visual_model()
    gdata, data = geom.createData(), biped.model.createData()
    names = [f"{ROBOT_NODE}/visuals/{o.name}" for o in geom.geometryObjects]
    idx = keyframe_indices(motion.t, 50.0)  # the CLI's default rate
    with _browser() as pw:
        browser, tab, errors = _open(pw, page)
        try:
            # it plays: the animation time advances by itself
            tab.evaluate("viewer.animator.reset(); viewer.animator.play()")
            tab.wait_for_timeout(700)
            assert tab.evaluate("viewer.animator.actions[0].time") > 0.1
            for k in (len(idx) // 3, (2 * len(idx)) // 3):
                i = int(idx[k])
                t = float(motion.t[i] - motion.t[0])
                tab.evaluate(f"viewer.animator.pause(); viewer.animator.seek({t!r})")
                got = tab.evaluate(_READ_POSES, names)
                root_inv = np.linalg.inv(np.array(got["root"]).reshape(4, 4).T)
                pin.forwardKinematics(biped.model, data, motion.configuration(i))
                pin.updateGeometryPlacements(biped.model, data, geom, gdata)
                for g, n in enumerate(names):
                    M = root_inv @ np.array(got[n]).reshape(4, 4).T  # world (z up) of meshcat
                    ref = gdata.oMg[g]
                    assert np.abs(M[:3, 3] - ref.translation).max() < 1e-4, (t, n)
                    dR = pin.log3(ref.rotation.T @ M[:3, :3])
                    assert np.linalg.norm(dR) < 1e-3, (t, n)
            shot = tmp_path / "walk.png"
            tab.screenshot(path=str(shot))
            record_property("screenshot", str(shot))
            print(f"screenshot: {shot}")
            assert shot.stat().st_size > 10_000
            assert errors == [], errors
        finally:
            browser.close()


def test_ls_json_lists_the_walk(walk_file, capsys):
    import json

    assert main(["ls", str(walk_file), "--json"]) == 0
    (g,) = json.loads(capsys.readouterr().out)["walks"]
    gf = read_walk(walk_file, samples=False)
    assert g["name"] == "walk" and g["verified"] is True
    assert g["primitives"] == [str(n) for n in gf.sequence["name"]]
    assert g["duration"] == float(gf.attrs["duration"])
    assert g["distance"] == float(gf.attrs["distance"])


def test_view_of_a_robot_file_is_its_nominal_posture():
    """``wpsynth view robot.toml``: both soles flat on the floor (pinocchio FK of the shown
    configuration), the CoM of that configuration, its floor projection inside the hull of the
    eight sole corners."""
    import pinocchio as pin
    from scipy.spatial import ConvexHull, Delaunay

    from wpsynth.model.robot import load_robot
    from wpsynth.view.motion import load_motion

    robot_file = Path(__file__).resolve().parents[1] / "problems" / "tulip" / "robot.toml"
    m = load_motion(robot_file)
    assert m.kind == "posture" and len(m.t) == 2
    biped = load_robot(robot_file)
    q = m.configuration(0)
    data = biped.model.createData()
    pin.framesForwardKinematics(biped.model, data, q)
    corners = []
    for fp in m.footprints:
        M = data.oMf[biped.sole_frame_ids[fp.side]]
        assert abs(M.translation[2]) < 1e-9 and np.allclose(M.rotation[:, 2], [0, 0, 1], atol=1e-9)
        assert np.allclose(fp.corners[:, 2], 0.0, atol=1e-9)
        corners.append(fp.corners[:, :2])
    com = pin.centerOfMass(biped.model, biped.model.createData(), q)
    assert np.allclose(m.samples["com"][0], com, atol=1e-12)
    pts = np.vstack(corners)
    assert Delaunay(pts[ConvexHull(pts).vertices]).find_simplex(com[:2]) >= 0
