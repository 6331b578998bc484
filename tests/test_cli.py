"""The ``wpsynth`` command line: summaries, solve/verify/plot round trip, bad input."""

from __future__ import annotations

import subprocess
import sys

import h5py
import pytest
from conftest import PROBLEMS

from wpsynth.cli import main

SMALL = """kind = "step"
robot = "{robot}"
swing = "left"
step_length = {L}
track_width = 0.16
clearance = 0.03
zmp_margin = 0.01
[phases.pre_swing]
duration = {d0}
degree = 6
samples = 8
[phases.swing]
duration = 0.6
degree = 7
samples = 12
[phases.post_swing]
duration = 0.3
degree = 6
samples = 8
"""


def _spec(tmp_path, robot=None, L=0.2, d0=0.3):
    robot = robot or (PROBLEMS / "tulip" / "robot.toml").as_posix()
    p = tmp_path / "step.toml"
    p.write_text(SMALL.format(robot=robot, L=L, d0=d0))
    return p


def test_robot_summary(capsys):
    assert main(["robot", str(PROBLEMS / "tulip" / "robot.toml")]) == 0
    out = capsys.readouterr().out
    for word in (
        "mass",
        "15.000 kg",
        "leg DoF",
        "left 6, right 6",
        "foot",
        "CoM",
        "statically stable",
    ):
        assert word in out, out


def test_console_script_and_module_entry():
    r = subprocess.run(
        [sys.executable, "-m", "wpsynth", "robot", str(PROBLEMS / "talos" / "robot.toml")],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert "talos" in r.stdout and "statically stable" in r.stdout


@pytest.mark.slow
def test_solve_verify_plot(tmp_path, capsys):
    out = tmp_path / "step.h5"
    assert main(["solve", str(_spec(tmp_path)), "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "verification     PASSED" in text and "min ZMP margin" in text, text
    with h5py.File(out) as f:
        assert f.attrs["format"] == "wpsynth.primitives"
        assert list(f["primitives"]) == ["step_left_L0.200"]
    assert main(["verify", str(out)]) == 0
    assert "PASSED" in capsys.readouterr().out
    assert main(["plot", str(out), "step_left_L0.200", "-o", str(tmp_path / "figs")]) == 0
    assert len(list((tmp_path / "figs").glob("*.png"))) == 3


@pytest.mark.parametrize(
    ("kw", "needle"),
    [
        ({"L": 2.0}, "posture"),  # a 2 m step on the TULip-like robot
        ({"d0": -0.1}, "phases.pre_swing.duration"),
        ({"robot": "/nonexistent/robot.toml"}, "robot file not found"),
    ],
)
def test_bad_input_exits_nonzero_without_output(tmp_path, capsys, kw, needle):
    out = tmp_path / "out.h5"
    code = main(["solve", str(_spec(tmp_path, **kw)), "-o", str(out)])
    err = capsys.readouterr().err
    assert code != 0
    assert needle in err, err
    assert not out.exists()


def test_corrupted_file_is_one_clear_line(tmp_path, capsys):
    bad = tmp_path / "bad.h5"
    bad.write_text("not hdf5")
    assert main(["verify", str(bad)]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(bad) in err[0], err


@pytest.mark.parametrize(
    ("edit", "needle"),
    [
        (lambda t: t.replace('kind = "step"', 'kind = "jump"'), "kind: unknown kind 'jump'"),
        (
            lambda t: t.replace('swing = "left"', 'swing = "left"\nfront = "right"'),
            "front: conflicts",
        ),
        (
            lambda t: t.replace("step_length = 0.2", "step_length = 0.2\nto_step_length = 0.25"),
            "to_step_length: conflicts",
        ),
        (lambda t: t.replace("track_width = 0.16", "track_width = 0.0"), "track_width"),
        (
            lambda t: t.replace("[phases.swing]\n", "[phases.swing]\nsampels = 3\n"),
            "phases.swing.sampels: unknown field",
        ),
    ],
)
def test_bad_spec_fields_are_one_line_errors(tmp_path, capsys, edit, needle):
    """Unknown kind, conflicting fields, an impossible flag: one line, non-zero, no output."""
    p = _spec(tmp_path)
    p.write_text(edit(p.read_text()))
    out = tmp_path / "out.h5"
    assert main(["solve", str(p), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0] and str(p) in err[0], err
    assert not out.exists()
