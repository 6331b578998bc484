"""One self-contained HTML page of a primitive or a walk, made with meshcat.

The robot is loaded by pinocchio's :class:`~pinocchio.visualize.MeshcatVisualizer` from the
URDF's visual geometry (:meth:`~wpsynth.model.robot.Biped.visual_model`: meshes where the URDF
names them, boxes and cylinders otherwise), at the meshcat paths
``/meshcat/robot/visuals/<geometry name>``. The motion is a meshcat animation
(``meshcat.animation``) keyframed at the stored samples, or every k-th of them
(:func:`keyframe_indices`): for each geometry, the position and quaternion of its world
placement ``oMg`` (pinocchio ``updateGeometryPlacements``); three.js interpolates linearly
(slerp for rotations) between keyframes. The clips' time unit is the second (``fps = 1``), so
the page's time slider reads seconds of the motion.

Beside the robot, under ``/meshcat/overlays``: the floor, every footprint (left blue, right
red), the support polygon of each phase (visible only during its phase), the whole ZMP (black)
and FCoM (green) traces on the floor and moving markers for the ZMP, the FCoM and the CoM.

The page is meshcat's static HTML export (``Visualizer.static_html()``, asked of meshcat's own
server, which runs as a local subprocess while a :class:`PageBuilder` is open): it inlines
meshcat's JavaScript and every scene command (meshes included), so it opens from disk with no
server and no network. A caption (name, time, phase, legend), an orbit target that follows the
CoM along x and the space bar for play / pause are added to it; the animation plays in a loop,
and meshcat's "Animations" panel (top right) has play, pause, reset and the time slider.
"""

from __future__ import annotations

import contextlib
import html
import io
import json
import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import ViewError
from ..model.robot import Side
from ..motion.primitive import continuous_quaternions
from .motion import Motion

ROBOT_NODE = "robot"
"""meshcat path of the robot (below ``/meshcat``); its geometries are ``robot/visuals/<name>``."""

OVERLAY_NODE = "overlays"
"""meshcat path of the floor, footprints, support polygons and traces."""
#: colours of a walk's scene: stairs and platforms, obstacles stepped over, ramps, keep-out
SCENE_COLOURS = {"box": 0x9A9A9A, "step_over": 0xE08A2C, "slope": 0xB8A37A, "keep_out": 0xD03030}

SIDE_COLOURS = {Side.LEFT: 0x1F77B4, Side.RIGHT: 0xD62728}
SUPPORT_COLOUR = 0xE6B800
ZMP_COLOUR = 0x111111
FCOM_COLOUR = 0x2CA02C
COM_COLOUR = 0x2CA02C
FLOOR_COLOUR = 0xDDDDDD


def keyframe_indices(t: np.ndarray, max_rate: float | None = None) -> np.ndarray:
    """Indices of the samples that are keyframes: all, or every k-th (the last always) so that
    keyframes come at most ``max_rate`` per second.
    """
    n = len(t)
    if n < 2 or max_rate is None:
        return np.arange(n)
    if max_rate <= 0:
        raise ViewError(f"max_rate: need a rate > 0 keyframes per second, got {max_rate}")
    dt = float(t[1] - t[0])
    k = max(1, math.ceil(1.0 / (max_rate * dt) - 1e-9))
    idx = np.arange(0, n, k)
    return idx if idx[-1] == n - 1 else np.append(idx, n - 1)


def geometry_placements(
    motion: Motion, geom: pin.GeometryModel, indices: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """World positions (G x K x 3) and quaternions (G x K x 4, x y z w) of the G geometries of
    ``geom`` at the K samples ``indices`` (pinocchio ``updateGeometryPlacements``).
    """
    model = motion.biped.model
    data, gdata = model.createData(), geom.createData()
    pos = np.zeros((geom.ngeoms, len(indices), 3))
    quat = np.zeros((geom.ngeoms, len(indices), 4))
    for k, i in enumerate(indices):
        pin.forwardKinematics(model, data, motion.configuration(int(i)))
        pin.updateGeometryPlacements(model, data, geom, gdata)
        for g in range(geom.ngeoms):
            M = gdata.oMg[g]
            pos[g, k] = M.translation
            quat[g, k] = pin.Quaternion(M.rotation).coeffs()
    # one hemisphere from keyframe to keyframe, so that slerp takes the short way
    return pos, np.array([continuous_quaternions(q) for q in quat]).reshape(quat.shape)


def _fan(polygon_xyz: np.ndarray) -> np.ndarray:
    n = len(polygon_xyz)
    return np.array([[0, j, j + 1] for j in range(1, n - 1)], dtype=np.uint32)


def _visibility(t_from: float, t_to: float, t_end: float) -> tuple[list[float], list[bool]]:
    """Keyframes of a ``visible`` track: shown on ``[t_from, t_to)`` (to the end if it ends
    there).
    """
    frames, values = [0.0], [bool(t_from <= 0.0)]
    if t_from > 0.0:
        frames.append(float(t_from))
        values.append(True)
    if t_to < t_end:
        frames.append(float(t_to))
        values.append(False)
    return frames, values


class PageBuilder:
    """Turns motions into pages through one meshcat server (a local subprocess, ended by
    :meth:`close` or on leaving the ``with`` block).
    """

    def __init__(self) -> None:
        with warnings.catch_warnings():  # meshcat's server module imports a deprecated ioloop
            warnings.simplefilter("ignore", DeprecationWarning)
            import meshcat

        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL
            self.vis = meshcat.Visualizer()

    def __enter__(self) -> PageBuilder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """End the meshcat server."""
        proc = getattr(self.vis.window, "server_proc", None)
        if proc is not None and proc.poll() is None:
            proc.kill()
            proc.wait()

    @property
    def url(self) -> str:
        """The live meshcat page of the server (what the last :meth:`html` drew)."""
        return self.vis.url()

    def html(self, motion: Motion, max_rate: float | None = None) -> str:
        """The self-contained page of ``motion`` (keyframes at most ``max_rate`` per second)."""
        from meshcat.animation import Animation, AnimationClip, AnimationTrack
        from pinocchio.visualize import MeshcatVisualizer

        vis = self.vis
        vis.delete()
        biped = motion.biped
        geom = biped.visual_model()
        viz = MeshcatVisualizer(biped.model, geom, geom)
        viz.initViewer(viewer=vis)
        with contextlib.redirect_stdout(io.StringIO()):
            viz.loadViewerModel(rootNodeName=ROBOT_NODE)
        viz.display(motion.configuration(0))
        idx = keyframe_indices(motion.t, max_rate)
        times = (motion.t[idx] - motion.t[0]).tolist()
        anim = Animation(default_framerate=1)

        def clip(path: str, **tracks: tuple[str, list, list]) -> None:
            anim.clips[vis[path].path] = AnimationClip(
                tracks={k: AnimationTrack(k, js, f, v) for k, (js, f, v) in tracks.items()}, fps=1
            )

        pos, quat = geometry_placements(motion, geom, idx)
        for g, obj in enumerate(geom.geometryObjects):
            clip(
                viz.getViewerNodeName(obj, pin.GeometryType.VISUAL),
                position=("vector3", times, pos[g].tolist()),
                quaternion=("quaternion", times, quat[g].tolist()),
            )
        self._overlays(motion, idx, times, clip)
        self._tilt(motion)
        self._camera(motion)
        vis.set_animation(anim, play=True, repetitions=math.inf)
        return decorate(vis.static_html(), motion)

    def _overlays(self, motion: Motion, idx: np.ndarray, times: list[float], clip: Any) -> None:
        import meshcat.geometry as mg

        vis = self.vis[OVERLAY_NODE]
        s = motion.samples
        t_end = motion.duration
        zmp, com = np.asarray(s["zmp"], float), np.asarray(s["com"], float)
        pts = np.vstack([np.asarray(s["base_position"], float)[:, :2], zmp])
        lo, hi = pts.min(axis=0) - 1.0, pts.max(axis=0) + 1.0
        floor = vis["floor"]
        floor.set_object(
            mg.Box([hi[0] - lo[0], hi[1] - lo[1], 0.01]), mg.MeshLambertMaterial(color=FLOOR_COLOUR)
        )
        floor.set_transform(pin.SE3(np.eye(3), np.r_[(lo + hi) / 2, -0.0051]).homogeneous)
        if motion.scene is not None:
            self._scene(motion.scene)
        for i, fp in enumerate(motion.footprints):
            c = fp.corners + [0.0, 0.0, 0.0008]
            node = vis[f"footprints/{i:03d}_{fp.side.value}"]
            node.set_object(
                mg.TriangularMeshGeometry(c, _fan(c)),
                mg.MeshBasicMaterial(color=SIDE_COLOURS[fp.side], opacity=0.35),
            )
            edge = vis[f"footprints/{i:03d}_{fp.side.value}_edge"]
            edge.set_object(
                mg.LineLoop(
                    mg.PointsGeometry(c.T), mg.LineBasicMaterial(color=SIDE_COLOURS[fp.side])
                )
            )
        for k, ph in enumerate(motion.phases):
            poly = np.c_[ph.polygon, np.full(len(ph.polygon), 0.0016)]
            path = f"{OVERLAY_NODE}/support/{k:04d}"
            self.vis[path].set_object(
                mg.TriangularMeshGeometry(poly, _fan(poly)),
                mg.MeshBasicMaterial(color=SUPPORT_COLOUR, opacity=0.45),
            )
            frames, values = _visibility(ph.t_from - motion.t[0], ph.t_to - motion.t[0], t_end)
            clip(path, visible=("boolean", frames, values))
        for name, xy, z, colour in (
            ("zmp", zmp, 0.0024, ZMP_COLOUR),
            ("fcom", com[:, :2], 0.0020, FCOM_COLOUR),
        ):
            line = np.c_[xy, np.full(len(xy), z)]
            vis[f"{name}_trace"].set_object(
                mg.Line(mg.PointsGeometry(line.T), mg.LineBasicMaterial(color=colour))
            )
        height = float(np.max(com[:, 2])) * 2.0
        r = 0.012 * max(height, 0.5)
        for name, xyz, colour in (
            ("zmp_marker", np.c_[zmp, np.full(len(zmp), 0.003)], ZMP_COLOUR),
            ("fcom_marker", np.c_[com[:, :2], np.full(len(com), 0.003)], FCOM_COLOUR),
            ("com_marker", com, COM_COLOUR),
        ):
            path = f"{OVERLAY_NODE}/{name}"
            self.vis[path].set_object(mg.Sphere(r), mg.MeshLambertMaterial(color=colour))
            self.vis[path].set_transform(pin.SE3(np.eye(3), xyz[0]).homogeneous)
            clip(path, position=("vector3", times, xyz[idx].tolist()))

    def _tilt(self, motion: Motion) -> None:
        """On a slope, the robot and the overlays (drawn in the slope's plane, their samples'
        frame) turned together about y by the slope, so that the floor slopes and gravity
        points down the page's vertical.
        """
        if motion.slope:
            R = pin.utils.rotate("y", -np.radians(motion.slope))
            for node in (ROBOT_NODE, OVERLAY_NODE):
                self.vis[node].set_transform(pin.SE3(R, np.zeros(3)).homogeneous)

    def _scene(self, scene: Any) -> None:
        """A walk's scene (``wpsynth plan --scene``) under ``overlays/scene``: boxes (stairs,
        platforms) grey, step-overs orange, slopes as thin tilted plates, keep-out regions as
        translucent red patches on the floor.
        """
        import meshcat.geometry as mg

        vis = self.vis[OVERLAY_NODE]["scene"]

        def place(node, x: float, y: float, z: float, yaw: float, pitch: float = 0.0) -> None:
            R = pin.utils.rotate("z", np.radians(yaw)) @ pin.utils.rotate("y", -np.radians(pitch))
            node.set_transform(pin.SE3(R, np.array([x, y, z])).homogeneous)

        for key, solids, colour in (
            ("box", scene.boxes, SCENE_COLOURS["box"]),
            ("step_over", scene.step_overs, SCENE_COLOURS["step_over"]),
        ):
            for i, b in enumerate(solids):
                node = vis[f"{key}_{i:03d}"]
                node.set_object(mg.Box(list(b.size)), mg.MeshLambertMaterial(color=colour))
                place(node, *b.center, 0.5 * b.height, b.yaw)
        for i, s in enumerate(scene.slopes):
            node = vis[f"slope_{i:03d}"]
            length = s.size[0] / np.cos(np.radians(s.angle))  # along the plane
            node.set_object(
                mg.Box([length, s.size[1], 0.01]),
                mg.MeshLambertMaterial(color=SCENE_COLOURS["slope"]),
            )
            place(node, *s.center, s.height - 0.005, s.yaw, s.angle)
        red = mg.MeshBasicMaterial(color=SCENE_COLOURS["keep_out"], opacity=0.35)
        for i, r in enumerate(scene.keep_out.rectangles):
            node = vis[f"keep_out_rectangle_{i:03d}"]
            node.set_object(mg.Box([*r.size, 0.002]), red)
            place(node, *r.center, 0.001, r.yaw)
        for i, d in enumerate(scene.keep_out.discs):
            node = vis[f"keep_out_disc_{i:03d}"]
            node.set_object(mg.Cylinder(0.002, d.radius), red)
            # meshcat's cylinder stands along y: turn it upright
            R = pin.utils.rotate("x", np.pi / 2)
            node.set_transform(pin.SE3(R, np.array([*d.center, 0.001])).homogeneous)

    def _camera(self, motion: Motion) -> None:
        """Look at the robot from the front right, and light the background."""
        # three.js is y-up: meshcat's camera position (and orbit target) is (x, z, -y) there
        target, off = camera_view(motion)
        eye = target + off
        self.vis["/Cameras/default"].set_transform(np.eye(4))
        self.vis["/Cameras/default/rotated/<object>"].set_property(
            "position", [eye[0], eye[2], -eye[1]]
        )
        self.vis["/Background"].set_property("top_color", [0.97, 0.98, 1.0])
        self.vis["/Background"].set_property("bottom_color", [0.78, 0.82, 0.88])


def camera_view(motion: Motion) -> tuple[np.ndarray, np.ndarray]:
    """Where the camera looks at first (world, z up: the CoM's start x, its mean y, 45 % of the
    robot's height) and its offset from there (front right, slightly above).
    """
    com = np.asarray(motion.samples["com"], float)
    height = max(float(np.max(com[:, 2])) * 2.0, 0.5)
    target = np.array([com[0, 0], com[:, 1].mean(), 0.45 * height])
    return target, np.array([0.85, -1.25, 0.75]) * height


def decorate(page: str, motion: Motion) -> str:
    """Add the caption (title, time, phase, legend), a page title and the space bar as play /
    pause to meshcat's static page.
    """
    phases = [[p.t_from - motion.t[0], p.t_to - motion.t[0], p.name] for p in motion.phases]
    target, _ = camera_view(motion)
    title = f"{motion.biped.name}: {motion.kind} {motion.name}"
    caption = f"""
<div id="wpsynth-caption" style="position:absolute;left:10px;top:10px;padding:6px 10px;
  font:13px/1.45 sans-serif;background:rgba(255,255,255,0.85);border-radius:4px;z-index:10">
<b>{html.escape(title)}</b> &middot; {motion.duration:.2f} s, {len(motion.t)} samples<br>
t = <span id="wpsynth-time">0.000</span> s &middot; phase <span id="wpsynth-phase"></span><br>
<span style="color:#1f77b4">&#9632;</span> left and <span style="color:#d62728">&#9632;</span>
right footprints &middot; <span style="color:#e6b800">&#9632;</span> support polygon
&middot; <span style="color:#111">&#9679;</span> ZMP &middot;
<span style="color:#2ca02c">&#9679;</span> FCoM / CoM<br>
space: play / pause &middot; time slider: Open Controls &rarr; Animations
</div>
<script>
(function () {{
  var phases = {json.dumps(phases)};
  // the orbit controls look at the robot and follow its CoM along x (three.js is y-up)
  var target = {json.dumps([float(target[0]), float(target[2]), float(-target[1])])};
  viewer.controls.target.set(target[0], target[1], target[2]);
  viewer.controls.update();
  var com = viewer.scene_tree.find(["meshcat", "{OVERLAY_NODE}", "com_marker"]).object;
  var last = null;
  viewer.gui.open();
  document.addEventListener("keydown", function (e) {{
    if (e.code !== "Space") return;
    e.preventDefault();
    if (viewer.animator.playing) viewer.animator.pause(); else viewer.animator.play();
  }});
  function caption() {{
    var a = viewer.animator.actions, t = a.length ? a[0].time : 0, name = "";
    for (var i = 0; i < phases.length; i++)
      if (t >= phases[i][0] - 1e-6 && t <= phases[i][1] + 1e-6) name = phases[i][2];
    document.getElementById("wpsynth-time").textContent = t.toFixed(3);
    document.getElementById("wpsynth-phase").textContent = name;
    var x = com.position.x;
    if (last !== null && x !== last) {{
      viewer.controls.target.x += x - last;
      viewer.camera.position.x += x - last;
      viewer.controls.update();
      viewer.set_dirty();
    }}
    last = x;
    requestAnimationFrame(caption);
  }}
  caption();
}})();
</script>
"""
    page = page.replace("<title>MeshCat</title>", f"<title>{html.escape(title)}</title>", 1)
    head, sep, tail = page.rpartition("</body>")
    if not sep:
        raise ViewError("meshcat's static page has no </body>: unsupported meshcat version")
    return head + caption + sep + tail


def write_page(motion: Motion, out: str | Path, max_rate: float | None = None) -> Path:
    """Write the page of ``motion`` to ``out`` (created with its folder); returns the path."""
    out = Path(out)
    with PageBuilder() as pb:
        text = pb.html(motion, max_rate)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text, encoding="utf-8")
    return out
