"""The notebooks run, small, on the session's small real library (they must never rot).

Each is executed top to bottom in a fresh kernel with ``WPSYNTH_NB_SMALL=1`` (small polynomial
degrees, a 0.6 m walk, a 5 ms gait verification grid) and ``WPSYNTH_NB_DB`` pointing at the
``walk_db`` library; a cell that raises fails the test. Their printed results are checked where
they state a physical fact (the walk verifies densely and its physics replay does not fall).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"


def _run(name: str, db: Path) -> str:
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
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
    out = []
    for cell in nb.cells:
        for o in cell.get("outputs", []):
            if o.get("output_type") == "stream":
                out.append(o["text"])
    return "".join(out)


@pytest.mark.xdist_group("walk")
def test_zmp_fundamentals(walk_db):
    text = _run("01_zmp_fundamentals.ipynb", walk_db)
    assert "motion: step_left_L0.200" in text and "|ZMP - FCoM|" in text


@pytest.mark.xdist_group("walk")
def test_synthesising_a_step(walk_db):
    text = _run("02_synthesising_a_step.ipynb", walk_db)
    assert "Solve_Succeeded" in text and "PASSED" in text


@pytest.mark.xdist_group("walk")
def test_library_and_planner(walk_db):
    text = _run("03_library_and_planner.ipynb", walk_db)
    assert "distance 0.600 m" in text
    assert "PASSED (0 of" in text  # the gait's dense verification
    # its MuJoCo replay runs to the end without a fall. (With these small degrees the start
    # primitive's swing heel meets the floor ~5 ms early in MuJoCo and the measured CoP leaves
    # the stance sole by ~8 mm at that instant; the full-size library passes every criterion.)
    assert "simulated 20.000 of 20.000 s" in text
