"""Primitive specifications: derived fields follow the fields they derive from."""

from __future__ import annotations

from conftest import PROBLEMS

from wpsynth.motion.flags import PostureFlag
from wpsynth.synthesis.layouts import primitive_flags
from wpsynth.synthesis.spec import load_spec


def test_changing_a_steps_length_changes_both_ends():
    spec = load_spec(PROBLEMS / "tulip" / "step_L0.20.toml").with_changes(step_length=0.3)
    assert spec.name == "step_left_L0.300" and spec.to_length == 0.3
    start, end = primitive_flags(spec)
    assert start == PostureFlag.parse(str(start)) and start.dx == end.dx == 0.15


def test_a_transition_keeps_its_two_lengths():
    spec = load_spec(PROBLEMS / "tulip" / "transition_left_L0.20_to_L0.25.toml")
    assert (spec.step_length, spec.to_length) == (0.2, 0.25)
    start, end = primitive_flags(spec)
    assert (start.dx, end.dx) == (0.1, 0.125)


def _moving_text(kind: str, extra: str = "") -> str:
    phases = "".join(
        f"[phases.{n}]\nduration = 0.1\ndegree = 6\nsamples = 5\n"
        for n in ("pre_swing", "swing", "post_swing", "shift", "stand_shift")
    )
    return (
        f'kind = "{kind}"\nrobot = "{(PROBLEMS / "tulip" / "robot.toml").as_posix()}"\n'
        f'swing = "left"\nstep_length = 0.2\ntrack_width = 0.16\nmoving = true\n{extra}{phases}'
    )


def test_moving_specs_name_their_flags_and_reject_bad_fields(tmp_path):
    import pytest

    from wpsynth.errors import SpecError
    from wpsynth.motion.flags import Join, MovingFlag
    from wpsynth.synthesis.spec import parse_spec

    stop = parse_spec(_moving_text("stop", 'join = "touchdown"\n'), tmp_path / "s.toml")
    f0, f1 = primitive_flags(stop)
    assert isinstance(f0, MovingFlag) and f0.at is Join.TOUCHDOWN and f1.is_stand
    assert f0.front is stop.stance  # rooted at the foot that has just landed
    assert f0.period == pytest.approx(0.4)  # the cycle's four phases
    assert stop.name == "walk_stop_left_L0.200_from_touchdown"
    cycle = parse_spec(_moving_text("cycle"), tmp_path / "c.toml")
    a, b = primitive_flags(cycle)
    assert a.at is b.at is Join.LIFTOFF and a.front is cycle.stance and b.front is cycle.swing
    with pytest.raises(SpecError, match="moving"):
        parse_spec(_moving_text("step"), tmp_path / "x.toml")
    with pytest.raises(SpecError, match="join"):
        parse_spec(_moving_text("start", 'join = "liftoff"\n'), tmp_path / "y.toml")
    with pytest.raises(SpecError, match="join"):
        parse_spec(_moving_text("stop", 'join = "midair"\n'), tmp_path / "z.toml")


def test_phase_names_are_the_layouts_phases(tmp_path):
    from wpsynth.synthesis.layouts import layout_of
    from wpsynth.synthesis.spec import parse_spec

    for kind, extra in (
        ("cycle", ""),
        ("start", ""),
        ("stop", ""),
        ("stop", 'join = "touchdown"\n'),
    ):
        spec = parse_spec(_moving_text(kind, extra), tmp_path / "m.toml")
        assert spec.phase_names() == tuple(lay.name for lay in layout_of(spec)), (kind, extra)
    for name in ("step_L0.20.toml", "start_left_L0.20.toml", "stop_left_L0.20.toml"):
        spec = load_spec(PROBLEMS / "tulip" / name)
        assert spec.phase_names() == tuple(lay.name for lay in layout_of(spec))


def test_a_start_with_its_own_final_shift_joins_the_same_gait(tmp_path):
    """``[gait.phases.shift]``: the start's own shift is denser, its gait (cycle, joins, period)
    is the one every other primitive of the family joins; the library file's
    ``[moving.start.phases]`` writes it (Talos: 17 own samples, the gait's 13)."""
    import pytest

    from wpsynth.errors import SpecError
    from wpsynth.library.build import folder_specs, gaits_needed
    from wpsynth.synthesis.cycle import canonical_cycle
    from wpsynth.synthesis.spec import parse_spec

    gait = "[gait.phases.shift]\nduration = 0.1\ndegree = 6\nsamples = 5\n"
    dense = _moving_text("start").replace(
        "[phases.shift]\nduration = 0.1\ndegree = 6\nsamples = 5\n",
        "[phases.shift]\nduration = 0.1\ndegree = 6\nsamples = 9\n",
    )
    start = parse_spec(dense + gait, tmp_path / "s.toml")
    plain = parse_spec(_moving_text("start"), tmp_path / "p.toml")
    stop = parse_spec(_moving_text("stop"), tmp_path / "q.toml")
    assert start.phases["shift"].samples == 9 and start.gait_phase("shift").samples == 5
    assert start.spec_hash != plain.spec_hash
    c = canonical_cycle(start, 0.2)
    assert (
        c.spec_hash == canonical_cycle(plain, 0.2).spec_hash == canonical_cycle(stop, 0.2).spec_hash
    )
    assert c.phases["shift"].samples == 5 and start.period == plain.period
    # without the gait table the start's own shift would define another gait
    other = parse_spec(dense, tmp_path / "o.toml")
    assert canonical_cycle(other, 0.2).spec_hash != c.spec_hash
    with pytest.raises(SpecError, match=r"gait\.phases\.stand_shift"):
        parse_spec(dense + gait.replace("gait.phases.shift", "gait.phases.stand_shift"), tmp_path)
    with pytest.raises(SpecError, match="gait"):
        step = load_spec(PROBLEMS / "tulip" / "step_L0.20.toml")
        parse_spec(step.to_toml() + gait, step.path)
    # the shipped Talos family: the starts' own 17, the gait's 13, the same gaits as the stops
    specs = {s.name: s for s in folder_specs(PROBLEMS / "talos")}
    s, t = specs["walk_start_left_L0.400"], specs["walk_stop_left_L0.400"]
    assert (s.phases["shift"].samples, t.phases["shift"].samples) == (17, 13)
    needed = [[g.spec_hash for g in gaits_needed(x, False)] for x in (s, t)]
    assert needed[0] == needed[1]


def test_the_spec_hash_follows_the_urdf_the_robot_file_names(tmp_path):
    """Editing the URDF under an unchanged robot file makes every stored primitive of that
    robot stale (a resumed build compares spec hashes) and leaves its cached cycles unused
    (their files are named by the hash).
    """
    import re
    import shutil

    from wpsynth.synthesis.cycle import canonical_cycle

    for f in ("robot.toml", "tulip.urdf", "step_L0.20.toml"):
        shutil.copy(PROBLEMS / "tulip" / f, tmp_path / f)
    text = (tmp_path / "step_L0.20.toml").read_text()
    text = re.sub(r'(?m)^robot = ".*"$', 'robot = "robot.toml"', text)
    (tmp_path / "step_L0.20.toml").write_text(text)
    before = load_spec(tmp_path / "step_L0.20.toml").spec_hash
    # the same files elsewhere: the same hash (it hashes contents, not paths)
    assert before == load_spec(PROBLEMS / "tulip" / "step_L0.20.toml").spec_hash
    moving = tmp_path / "stop.toml"
    moving.write_text(
        _moving_text("stop").replace((PROBLEMS / "tulip").as_posix(), tmp_path.as_posix())
    )
    cycle = canonical_cycle(load_spec(moving), 0.2).spec_hash
    urdf = tmp_path / "tulip.urdf"
    heavier = re.sub(r'<mass value="([0-9.]+)"', r'<mass value="\g<1>1"', urdf.read_text(), count=1)
    assert heavier != urdf.read_text()
    urdf.write_text(heavier)
    after = load_spec(tmp_path / "step_L0.20.toml")
    assert after.robot_path.read_bytes() == (PROBLEMS / "tulip" / "robot.toml").read_bytes()
    assert after.spec_hash != before
    assert canonical_cycle(load_spec(moving), 0.2).spec_hash != cycle
    # files removed after they were read: one error line naming the robot file, no traceback
    import pytest

    from wpsynth.errors import SpecError
    from wpsynth.model.robot import robot_files_digest

    robot_files_digest(tmp_path / "robot.toml")  # its URDF's name is now cached
    urdf.unlink()
    with pytest.raises(SpecError, match=r"robot\.toml: urdf: URDF file cannot be read: .*tulip"):
        robot_files_digest(tmp_path / "robot.toml")
    (tmp_path / "robot.toml").unlink()
    with pytest.raises(SpecError, match=r"robot\.toml: robot: robot file cannot be read: No such"):
        robot_files_digest(tmp_path / "robot.toml")
