"""The side view of a walk through a scene (``wpsynth plot``, issue 26): the ground profile,
the soles' paths, the CoM and each loaded foot's CoP on its tread.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from matplotlib.figure import Figure

from ..model.robot import Biped, Side
from .plotting import SIDE_COLORS, configuration_of

__all__ = ["plot_walk_side", "save_side_view"]


def plot_walk_side(biped: Biped, samples: dict[str, np.ndarray], scene, sequence=None) -> Figure:
    """Side view of a walk through a scene (world x-z, along the walk): the ground profile
    under the walking line (:meth:`~wpsynth.walk.scene.Scene.ground`), each sole's path (its
    centre), the CoM and the ZMP / the loaded feet's CoPs on the ground; below, the heights
    of the soles and of the CoM over time with the joins marked.
    """
    from .criteria import cop_of_wrench

    fig = Figure(figsize=(12, 7), layout="constrained")
    gs = fig.add_gridspec(2, 1, height_ratios=[1.6, 1])
    ax = fig.add_subplot(gs[0])
    com = samples["com"]
    y0 = float(np.median(com[:, 1]))
    x = np.linspace(com[:, 0].min() - 0.4, com[:, 0].max() + 0.4, 2000)
    ground = scene.ground(np.column_stack([x, np.full_like(x, y0)]))
    ax.fill_between(x, ground, -0.02, step="mid", color="0.85", lw=0, label="ground (scene)")
    ax.plot(x, ground, color="0.4", lw=0.8, gid="ground")
    m, d = biped.model, biped.model.createData()
    soles = {s: np.zeros((len(samples["t"]), 3)) for s in Side}
    centre = {s: np.append(biped.foot.vertices(s).mean(axis=0), 0.0) for s in Side}
    for i in range(len(samples["t"])):
        pin.framesForwardKinematics(m, d, configuration_of(samples, i))
        for s in Side:
            soles[s][i] = d.oMf[biped.sole_frame_ids[s]].act(centre[s])
    for s in Side:
        ax.plot(soles[s][:, 0], soles[s][:, 2], color=SIDE_COLORS[s], lw=1.0,
                label=f"{s.value} sole centre", gid=f"sole:{s.value}")  # fmt: skip
    ax.plot(com[:, 0], com[:, 2], color="tab:green", lw=1.0, ls="--", label="CoM", gid="com")
    mg = biped.mass * biped.gravity
    for s in Side:
        w = samples[f"contact_wrench_{s.value}"]
        h = soles[s][:, 2]
        cop = cop_of_wrench(w[:, :3], w[:, 3:], 0.05 * mg, h)
        ax.plot(cop[:, 0], h, ".", ms=1.5, color=SIDE_COLORS[s], alpha=0.5)
    zmp = samples["zmp"]
    ax.plot(zmp[:, 0], np.zeros(len(zmp)), color="k", lw=0.6, label="ZMP on the floor plane")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.legend(loc="upper left", fontsize=8, ncols=3)
    ax.set_title(f"{biped.name}: side view (dots: each loaded foot's CoP on its tread)")
    a = fig.add_subplot(gs[1])
    t = samples["t"]
    for s in Side:
        a.plot(t, soles[s][:, 2], color=SIDE_COLORS[s], lw=0.9, label=f"{s.value} sole z")
    a.plot(t, com[:, 2], color="tab:green", lw=0.9, ls="--", label="CoM z")
    for tj in [] if sequence is None else list(np.asarray(sequence["t_start"])[1:]):
        a.axvline(tj, color="0.8", lw=0.5, zorder=0)
    a.set_xlabel("t [s] (grey: joins between primitives)")
    a.set_ylabel("z [m]")
    a.legend(loc="upper left", fontsize=8)
    return fig


def save_side_view(biped: Biped, samples, scene, sequence, out_dir, stem: str):
    """Write ``{stem}_side.png`` (:func:`plot_walk_side`) and return its path."""
    from pathlib import Path

    from .plotting import DPI

    path = Path(out_dir) / f"{stem}_side.png"
    fig = plot_walk_side(biped, samples, scene, sequence)
    fig.savefig(path, dpi=DPI)
    fig.clear()
    return path
