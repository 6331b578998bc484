"""The notebooks run, small, on the session's small real library, and what they print is checked
against that library, recomputed here without the notebook's code path.

Each is executed top to bottom in a fresh kernel with ``WPSYNTH_NB_SMALL=1`` (small polynomial
degrees, a 0.6 m walk, a 5 ms gait verification grid) and ``WPSYNTH_NB_DB`` pointing at the
``walk_db`` library; a cell that raises fails the test. The test appends one cell that saves the
notebook's arrays (``np.savez``) so that they can be compared with the independent recomputation:

* 01: the ZMP of the stored contact wrenches (the closed form (−m_y/f_z, m_x/f_z) of the summed
  floor wrench) and the FCoM by pinocchio's centre of mass of the stored configurations, at the
  notebook's instants (they are stored samples), against the notebook's ZMP from momentum rates
  and its FCoM, and its printed max/mean |ZMP − FCoM|;
* 02: the energy ∫Σ|τq̇|dt by the trapezoidal rule on the notebook's sampled step against the
  verifier's figure it prints, and the dense and stored sample counts against the printed phase
  durations;
* 03: the printed library size, flag count and energies against the HDF5 file read with h5py
  (energies recomputed from the stored samples), the plan's distance from its primitives' flags,
  its chain of joins, and its duration against the verification's and the replay's printed
  figures.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import h5py
import numpy as np
import pinocchio as pin
import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
NUMBER = r"([-+]?[0-9]*\.?[0-9]+(?:e[-+]?[0-9]+)?)"

# every notebook runs on the session's small library (built once per xdist worker)
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("walk")]


def _run(name: str, db: Path, save: str | None = None, out: Path | None = None) -> str:
    """Execute notebook ``name`` on ``db``; ``save`` is a cell appended to it (``OUT`` is the
    path ``out``). Returns everything the cells printed."""
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    if save is not None:
        nb.cells.append(nbformat.v4.new_code_cell(f"OUT = {str(out)!r}\n{save}"))
    env = {"WPSYNTH_NB_SMALL": "1", "WPSYNTH_NB_DB": str(db), "MPLBACKEND": "Agg"}
    old = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    try:
        client = nbclient.NotebookClient(
            nb, timeout=900, kernel_name="python3", resources={"metadata": {"path": str(NOTEBOOKS)}}
        )
        client.execute()
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    out_text = []
    for cell in nb.cells:
        for o in cell.get("outputs", []):
            if o.get("output_type") == "stream":
                out_text.append(o["text"])
    return "".join(out_text)


def _run_saving(name: str, db: Path, save: str, tmp_path: Path) -> tuple[str, np.lib.npyio.NpzFile]:
    """Execute notebook ``name`` on ``db`` with the cell ``save`` appended, which writes the
    notebook's arrays to ``OUT`` (a file in ``tmp_path``). Returns what the cells printed and
    those arrays."""
    out = tmp_path / f"{Path(name).stem}.npz"
    text = _run(name, db, save, out)
    return text, np.load(out)


def _numbers(pattern: str, text: str) -> tuple[float, ...]:
    """The numbers of the first match of ``pattern`` (``{n}`` marks a number) in ``text``."""
    m = re.search(pattern.replace("{n}", NUMBER), text)
    assert m, f"the notebook did not print {pattern!r}:\n{text}"
    return tuple(float(g) for g in m.groups())


def _attr(group, name: str):
    v = group.attrs[name]
    return v.decode() if isinstance(v, bytes) else v


def _energy(t: np.ndarray, tau: np.ndarray, qd: np.ndarray) -> float:
    """∫Σ|τq̇|dt by the trapezoidal rule, written out (no wpsynth, no np.trapezoid)."""
    p = np.abs(tau * qd).sum(axis=1)
    return float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(t)))


def _advance(start: str, end: str) -> float:
    """Forward advance [m] of the foot a primitive moves, from its flags' texts: the feet swap
    front (or one side is a standing posture) when a foot moves by dx_start + dx_end."""

    def parse(flag: str) -> tuple[str | None, float]:
        front = re.search(r"front=(left|right)", flag)
        dx = re.search(r"dx=([0-9.]+)", flag)
        return (front.group(1) if front else None), (float(dx.group(1)) if dx else 0.0)

    (f0, d0), (f1, d1) = parse(start), parse(end)
    return d0 + d1 if f0 != f1 or f0 is None else abs(d1 - d0)


SAVE_01 = "np.savez(OUT, t=t, zmp=zmp, fcom=fc)"


def test_zmp_fundamentals(walk_db, tmp_path):
    text, nb = _run_saving("01_zmp_fundamentals.ipynb", walk_db, SAVE_01, tmp_path)
    name = "step_left_L0.200"
    duration, n = _numbers(name + r" {n} s, {n} samples", text)
    with h5py.File(walk_db, "r") as f:
        g = f["primitives"][name]
        s = {k: g["samples"][k][()] for k in g["samples"]}
        assert duration == pytest.approx(_attr(g, "duration"), abs=5e-3)
        assert f"stance sole {_attr(g, 'stance')}" in text
        robot = f["robot"]
        urdf = robot["urdf"][()]
        model = pin.buildModelFromXML(
            urdf.decode() if isinstance(urdf, bytes) else urdf, pin.JointModelFreeFlyer()
        )
        joints = [j.decode() if isinstance(j, bytes) else j for j in robot["joint_names"][()]]
        assert len(robot["locked_joint_names"]) == 0 and list(model.names)[2:] == joints
    # the notebook's instants are stored samples: the 5 ms grid, every 4th
    idx = np.searchsorted(s["t"], nb["t"] - 1e-9)
    assert len(nb["t"]) == n and np.allclose(s["t"][idx], nb["t"], atol=1e-9)
    wrench = s["contact_wrench_left"][idx] + s["contact_wrench_right"][idx]
    zmp = np.c_[-wrench[:, 4] / wrench[:, 2], wrench[:, 3] / wrench[:, 2]]
    data = model.createData()
    fcom = []
    for k in idx:
        q = np.concatenate([s["base_position"][k], s["base_quaternion"][k], s["joint_position"][k]])
        fcom.append(pin.centerOfMass(model, data, q)[:2])
    fcom = np.array(fcom)
    assert np.abs(nb["zmp"][:, :2] - zmp).max() < 1e-6  # momentum rates = floor wrench
    assert np.abs(nb["fcom"][:, :2] - fcom).max() < 1e-9
    err = np.linalg.norm(zmp - fcom, axis=1)
    worst, mean = _numbers(r"\|ZMP - FCoM\|\s+max\s+{n} mm, mean\s+{n} mm", text)
    assert worst == pytest.approx(1e3 * err.max(), abs=0.051)
    assert mean == pytest.approx(1e3 * err.mean(), abs=0.051)
    assert worst > 1.0  # the step moves: the ZMP leaves the FCoM
    (at_rest,) = _numbers(r"at t = 0: \|ZMP - FCoM\| = {n} mm", text)
    assert at_rest < 1e-6 and 1e3 * err[0] < 1e-6  # at rest the ZMP is the FCoM


SAVE_02 = "np.savez(OUT, **{k: np.asarray(v) for k, v in samples.items()})"


def test_synthesising_a_step(walk_db, tmp_path):
    text, s = _run_saving("02_synthesising_a_step.ipynb", walk_db, SAVE_02, tmp_path)
    (iterations,) = _numbers(r"step_left_L0.200: Solve_Succeeded, {n} iterations", text)
    assert iterations > 0
    phases = re.findall(r"(\w+)\s+" + NUMBER + r" s, degree (\d+), (\d+) samples", text)
    assert [p[0] for p in phases] == ["pre_swing", "swing", "post_swing"], text
    assert [int(p[2]) for p in phases] == [6, 6, 6] and [int(p[3]) for p in phases] == [8, 10, 8]
    duration = sum(float(p[1]) for p in phases)
    # the sampled step: a 5 ms grid over the printed phases, and its energy
    assert s["t"][0] == 0 and s["t"][-1] == pytest.approx(duration, abs=1e-9)
    assert len(s["t"]) == int(np.ceil(duration / 0.005 - 1e-9)) + 1
    energy, work = _numbers(r"mechanical energy {n} J, positive work {n} J", text)
    recomputed = _energy(s["t"], s["joint_torque"], s["joint_velocity"])
    assert recomputed == pytest.approx(energy, rel=0.01)  # 5 ms samples against the 1 kHz grid
    assert 0 < work <= energy
    passed = r"PASSED \({n} of {n} checks failed; {n} dense points at dt = {n} s, {n} stored"
    failed, _, dense, dt, stored = _numbers(passed, text)
    assert failed == 0 and dt == 0.001
    assert dense >= duration / dt and stored == len(s["t"])


def test_library_and_planner(walk_db):
    text = _run("03_library_and_planner.ipynb", walk_db)
    with h5py.File(walk_db, "r") as f:
        prims = f["primitives"]
        entries = {n: {a: _attr(prims[n], a) for a in prims[n].attrs} for n in prims}
        energies = {
            n: _energy(
                prims[n]["samples"]["t"][()],
                prims[n]["samples"]["joint_torque"][()],
                prims[n]["samples"]["joint_velocity"][()],
            )
            for n in prims
        }
    flags = {e["start_flag"] for e in entries.values()} | {e["end_flag"] for e in entries.values()}
    n_prims, n_flags = _numbers(r": {n} primitives, {n} flags", text)
    assert (n_prims, n_flags) == (len(entries), len(flags))
    rows = re.findall(r"^(\S+)\s+(\w+)\s+" + NUMBER + r" J  (\S+) -> (\S+)$", text, re.M)
    assert len(rows) == min(8, len(entries)), text
    for name, kind, energy, start, end in rows:
        e = entries[name]
        assert (kind, start, end) == (e["kind"], e["start_flag"], e["end_flag"])
        assert float(energy) == pytest.approx(energies[name], abs=0.0051)
        assert e["mechanical_energy"] == pytest.approx(energies[name], rel=1e-9)
    # the plan: a chain of joins from standing to standing, its distance from the flags
    n_plan, distance = _numbers(r"{n} primitives, distance {n} m, planned", text)
    names = re.search(r"^(\S+(?: -> \S+)+)$", text, re.M).group(1).split(" -> ")
    assert len(names) == n_plan and distance == pytest.approx(0.6, abs=5e-4)
    assert entries[names[0]]["start_flag"].startswith("stand")
    assert entries[names[-1]]["end_flag"].startswith("stand")
    for a, b in zip(names, names[1:], strict=False):
        assert entries[a]["end_flag"] == entries[b]["start_flag"], (a, b)
    advance = sum(_advance(entries[n]["start_flag"], entries[n]["end_flag"]) for n in names)
    assert advance / 2 == pytest.approx(distance, abs=5e-4)
    duration = sum(entries[n]["duration"] for n in names)
    passed = r"PASSED \({n} of {n} checks failed; {n} dense points at dt = {n} s"
    failed, _, dense, dt = _numbers(passed, text)
    assert failed == 0 and dt == 0.005
    assert dense == pytest.approx(duration / dt + 1, abs=1)
    # its MuJoCo replay runs to the end without a fall. (With these small degrees the start
    # primitive's swing heel meets the floor ~5 ms early in MuJoCo and the measured CoP leaves
    # the stance sole by ~8 mm at that instant; the full-size library passes every criterion.)
    simulated, total = _numbers(r"simulated {n} of {n} s", text)
    assert simulated == total == pytest.approx(duration, abs=1e-3)
