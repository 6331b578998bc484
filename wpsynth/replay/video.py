"""Videos of a replay.

Video (:func:`save_video`): MuJoCo's offscreen renderer is used when an OpenGL context can be
created (``MUJOCO_GL=egl`` works headless with Mesa; the CLI sets it unless already set);
otherwise a matplotlib stick figure of the simulated bodies is animated. GIF files are written
with Pillow, MP4 files with matplotlib's ffmpeg writer (needs ``ffmpeg`` on the PATH).
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from ..errors import SimulationError
from .criteria import ReplayTrace
from .mjcf import SimModel
from .replay import ReplayReport


# -------------------------------------------------------------------------------------------------
# video
# -------------------------------------------------------------------------------------------------
def save_video(
    sim: SimModel, report: ReplayReport, path: str | Path, fps: int = 30, size=(480, 360)
) -> str:
    """Write the replay as a GIF or MP4; returns ``"mujoco"`` or ``"matplotlib"`` (the renderer).

    MuJoCo's offscreen renderer needs an OpenGL context (``MUJOCO_GL=egl`` headless); when it
    cannot be created, a matplotlib stick figure of the simulated bodies is drawn instead.
    """
    path = Path(path)
    ext = path.suffix.lower()
    if ext not in (".gif", ".mp4"):
        raise SimulationError(f"{path}: video must be .gif or .mp4")
    tr = report.trace
    if tr is None or len(tr.t) == 0:
        raise SimulationError("the report has no trace to render")
    step = max(1, int(round(1.0 / (fps * sim.params.timestep))))
    frames_k = list(range(0, len(tr.t), step))
    try:
        with warnings.catch_warnings():  # GLFW warns before failing without a display
            warnings.simplefilter("ignore")
            frames = _render_mujoco(sim, tr, frames_k, size)
        _write_frames(frames, path, fps)
        return "mujoco"
    except SimulationError:
        raise
    except Exception:  # no OpenGL context: fall back to matplotlib
        _render_matplotlib(sim, tr, frames_k, path, fps)
        return "matplotlib"


def _render_mujoco(sim: SimModel, tr: ReplayTrace, frames_k: list[int], size) -> list[np.ndarray]:
    import mujoco

    m = sim.model
    d = mujoco.MjData(m)
    renderer = mujoco.Renderer(m, size[1], size[0])
    cam = mujoco.MjvCamera()
    # the same view of the robot at any heading: the azimuth turns with the initial base yaw
    cam.distance, cam.elevation = 1.8 * _height(tr), -15.0
    cam.azimuth = 120.0 + _heading_deg(tr)
    frames = []
    try:
        for k in frames_k:
            d.qpos[:] = tr.qpos[k]
            mujoco.mj_kinematics(m, d)
            cam.lookat[:] = [tr.base_position[k, 0], tr.base_position[k, 1], 0.5 * _height(tr)]
            renderer.update_scene(d, camera=cam)
            frames.append(renderer.render().copy())
    finally:
        renderer.close()
    return frames


def _heading_deg(tr: ReplayTrace) -> float:
    """Yaw of the simulated base at the start [deg] (MuJoCo quaternion w x y z)."""
    w, x, y, z = tr.qpos[0, 3:7]
    return float(np.degrees(np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))))


def _height(tr: ReplayTrace) -> float:
    return max(0.5, float(np.max(tr.base_position[:, 2])) + 0.3)


def _write_frames(frames: list[np.ndarray], path: Path, fps: int) -> None:
    if path.suffix.lower() == ".gif":
        from PIL import Image

        imgs = [Image.fromarray(f) for f in frames]
        imgs[0].save(path, save_all=True, append_images=imgs[1:], duration=int(1000 / fps), loop=0)
        return
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.animation as animation
    import matplotlib.pyplot as plt

    if not animation.FFMpegWriter.isAvailable():
        raise SimulationError(f"{path}: writing MP4 needs ffmpeg on the PATH (use .gif)")
    fig = plt.figure(figsize=(frames[0].shape[1] / 100, frames[0].shape[0] / 100), dpi=100)
    ax = fig.add_axes([0, 0, 1, 1])
    ax.axis("off")
    im = ax.imshow(frames[0])
    writer = animation.FFMpegWriter(fps=fps)
    with writer.saving(fig, str(path), dpi=100):
        for f in frames:
            im.set_data(f)
            writer.grab_frame()
    plt.close(fig)


def _render_matplotlib(
    sim: SimModel, tr: ReplayTrace, frames_k: list[int], path: Path, fps: int
) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.animation as animation
    import matplotlib.pyplot as plt
    import mujoco

    m = sim.model
    d = mujoco.MjData(m)
    parents = [int(m.body_parentid[b]) for b in range(m.nbody)]
    fig = plt.figure(figsize=(6, 4.5))
    ax = fig.add_subplot(projection="3d")
    lines = [ax.plot([], [], [], "o-", color="C0", lw=2, ms=3)[0] for _ in range(1, m.nbody)]
    soles = [ax.plot([], [], [], "-", color="k", lw=2)[0] for _ in range(2)]
    lo = tr.base_position.min(axis=0) - 0.6
    hi = tr.base_position.max(axis=0) + 0.6
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(0.0, _height(tr))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.view_init(elev=30.0, azim=-60.0 + _heading_deg(tr))  # matplotlib's default at heading 0
    title = ax.set_title("")

    def draw(k: int):
        d.qpos[:] = tr.qpos[k]
        mujoco.mj_kinematics(m, d)
        for b, ln in zip(range(1, m.nbody), lines, strict=True):
            pb = parents[b]
            seg = np.array([d.xpos[pb] if pb > 0 else d.xpos[b], d.xpos[b]])
            ln.set_data(seg[:, 0], seg[:, 1])
            ln.set_3d_properties(seg[:, 2])
        for j, ln in enumerate(soles):
            c = tr.corners[k, j][[0, 1, 2, 3, 0]]
            ln.set_data(c[:, 0], c[:, 1])
            ln.set_3d_properties(c[:, 2])
        title.set_text(f"t = {tr.t[k]:.2f} s")
        return [*lines, *soles, title]

    anim = animation.FuncAnimation(fig, draw, frames=frames_k, blit=False)
    if path.suffix.lower() == ".gif":
        writer = animation.PillowWriter(fps=fps)
    else:
        if not animation.FFMpegWriter.isAvailable():
            plt.close(fig)
            raise SimulationError(f"{path}: writing MP4 needs ffmpeg on the PATH (use .gif)")
        writer = animation.FFMpegWriter(fps=fps)
    anim.save(str(path), writer=writer)
    plt.close(fig)
