"""Primitive specifications: derived fields follow the fields they derive from."""

from __future__ import annotations

from conftest import PROBLEMS

from wpsynth.motion.flags import PostureFlag
from wpsynth.synthesis.layouts import primitive_flags
from wpsynth.synthesis.spec import load_spec


def test_changing_a_steps_length_changes_both_ends():
    spec = load_spec(PROBLEMS / "tulip" / "step_L0.20.toml").with_changes(step_length=0.3)
    assert spec.name == "step_left_L0.300" and spec.to_step_length == 0.3
    start, end = primitive_flags(spec)
    assert start == PostureFlag.parse(str(start)) and start.dx == end.dx == 0.15


def test_a_transition_keeps_its_two_lengths():
    spec = load_spec(PROBLEMS / "tulip" / "transition_left_L0.20_to_L0.25.toml")
    assert (spec.step_length, spec.to_step_length) == (0.2, 0.25)
    start, end = primitive_flags(spec)
    assert (start.dx, end.dx) == (0.1, 0.125)


def test_a_side_steps_end_is_its_own_a_straight_ones_follows_its_start():
    spec = load_spec(PROBLEMS / "tulip" / "step_L0.20.toml")
    wider = spec.with_changes(track_width=spec.track_width + 0.05)
    assert wider.to_track_width == wider.track_width and not wider.is_side_step
    side = spec.with_changes(to_track_width=spec.track_width + 0.05)
    assert (
        side.is_side_step
        and side.with_changes(track_width=0.3).to_track_width == side.to_track_width
    )
    assert "to_track_width" in side.to_data() and "to_track_width" not in wider.to_data()


def test_the_old_end_state_names_still_work_with_a_warning():
    """One release of the names before "one word per concept" (``start_yaw``, ``end_yaw``,
    ``end_step_length``, ``end_track_width``, ``to_length``): the same values, a
    DeprecationWarning naming the new one, and both spellings at once refused."""
    import pytest

    spec = load_spec(PROBLEMS / "tulip" / "transition_left_L0.20_to_L0.25.toml")
    with pytest.warns(DeprecationWarning, match="use PrimitiveSpec.to_step_length"):
        assert spec.end_step_length == spec.to_step_length == 0.25
    with pytest.warns(DeprecationWarning, match="to_yaw"):
        turned = spec.with_changes(end_yaw=10.0)
    assert turned == spec.with_changes(to_yaw=10.0) and turned.to_yaw == 10.0
    with pytest.warns(DeprecationWarning):
        assert (turned.start_yaw, turned.end_yaw, turned.to_length) == (0.0, 10.0, 0.25)
    with pytest.warns(DeprecationWarning):
        assert turned.end_track_width is None  # the old value of a straight primitive
    with pytest.raises(TypeError, match="same argument"):
        spec.with_changes(end_yaw=1.0, to_yaw=1.0)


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


def _library_specs():
    """Every spec the build of either shipped robot solves or derives: the folders' specs,
    their mirror images, the cycles, right halves and turn closings they join.
    """
    from wpsynth.library.build import folder_specs, gaits_needed

    out = []
    for robot in ("tulip", "talos"):
        for spec in folder_specs(PROBLEMS / robot):
            out += [spec, spec.mirrored(), *gaits_needed(spec, symmetric=False)]
    return out


def test_every_library_spec_round_trips_through_its_canonical_toml():
    """``parse_spec(spec.to_toml())`` is the same value (equal, same hash, same canonical
    text), for each of the 106 specs of both robots' libraries and what they derive; the text
    is what the database stores with every entry."""
    import tomllib

    from wpsynth.synthesis.spec import parse_spec

    specs = _library_specs()
    assert len({s.name for s in specs}) > 150
    for spec in specs:
        text = spec.to_toml()
        again = parse_spec(text, spec.path)
        assert again == spec, spec.name
        assert hash(again) == hash(spec) and again.spec_hash == spec.spec_hash, spec.name
        assert again.to_toml() == text and again.name == spec.name
        assert tomllib.loads(text) == spec.to_data()


def test_a_comment_or_the_layout_of_a_file_does_not_change_the_hash(tmp_path):
    """The identity is the data: comments, key order, ``0.20`` against ``0.2`` and a default
    written out leave the hash; a changed value changes it."""
    src = PROBLEMS / "tulip" / "step_L0.20.toml"
    spec = load_spec(src)
    lines = [ln.split("#")[0].rstrip() for ln in src.read_text().splitlines()]
    top = [ln for ln in lines[: lines.index("[phases.pre_swing]")] if ln]
    rest = lines[lines.index("[phases.pre_swing]") :]
    edited = "# another comment\n" + "\n".join(reversed(top)) + "\n" + "\n".join(rest) + "\n"
    edited = edited.replace("step_length = 0.20", "step_length = 0.2000")
    edited = edited.replace('robot = "robot.toml"', f'robot = "{src.parent.as_posix()}/robot.toml"')
    assert "zmp_margin" in edited and "moving" not in edited
    f = tmp_path / "step.toml"
    f.write_text(edited + "")
    same = load_spec(f)
    assert same == spec and same.spec_hash == spec.spec_hash
    f.write_text(edited.replace("zmp_margin = 0.01", "zmp_margin = 0.01\nmoving = false"))
    assert load_spec(f).spec_hash == spec.spec_hash
    f.write_text(edited.replace("clearance = 0.03", "clearance = 0.031"))
    other = load_spec(f)
    assert other != spec and other.spec_hash != spec.spec_hash


def test_the_readme_examples_neighbour_is_a_015_step_by_its_spec_and_hash(tmp_path):
    """README: ``near = spec.with_changes(step_length=0.15)`` is the spec of a file that says
    ``step_length = 0.15`` (its name, data, canonical text and hash), not the 0.20 m one's."""
    import re

    from wpsynth.synthesis.spec import parse_spec

    readme = (PROBLEMS.parent / "README.md").read_text()
    assert re.search(r"near = spec\.with_changes\(step_length=0\.15\)", readme)  # its doctest
    src = PROBLEMS / "tulip" / "step_L0.20.toml"
    spec = load_spec(src)
    near = spec.with_changes(step_length=0.15)
    text = src.read_text()
    assert text.count("step_length = 0.20") == 1
    f = src.parent / "step_L0.20.toml"  # the robot path is relative: parse it from its folder
    from_file = parse_spec(text.replace("step_length = 0.20", "step_length = 0.15"), f)
    assert near.name == "step_left_L0.150" and near.to_data()["step_length"] == 0.15
    assert near == from_file and near.spec_hash == from_file.spec_hash
    assert near.spec_hash != spec.spec_hash and near.to_toml() != spec.to_toml()
    assert parse_spec(near.to_toml(), tmp_path / "x.toml").step_length == 0.15
    # the primitives' flags follow: the feet 0.075 m apart at both ends
    start, end = primitive_flags(near)
    assert start.dx == end.dx == 0.075


def test_specs_are_frozen_hashable_values():
    import pickle

    import pytest

    spec = load_spec(PROBLEMS / "tulip" / "step_L0.20.toml")
    with pytest.raises(TypeError):
        spec.phases["swing"] = spec.phases["pre_swing"]
    with pytest.raises(TypeError):
        spec.ipopt["max_iter"] = 3
    assert pickle.loads(pickle.dumps(spec)) == spec
    assert len({spec, spec.with_changes(), spec.with_changes(clearance=0.04)}) == 2
    # the mirror image's mirror image is the spec; a side-step shift's explicit name mirrors
    from wpsynth.library.build import folder_specs

    for s in folder_specs(PROBLEMS / "tulip"):
        assert s.mirrored().mirrored() == s and s.mirrored() != s
    shift = next(s for s in folder_specs(PROBLEMS / "tulip") if s.explicit_name)
    assert shift.mirrored().name == shift.name.replace("left", "right")


def test_a_bad_library_field_names_the_library_file_and_field(tmp_path):
    """The library file's fields are read by the specs' declarations: a value out of range,
    an unknown key or weight is one error naming the library file and the field (before, a
    generated specification failed, or the key was ignored)."""
    import pytest

    from wpsynth.errors import SpecError
    from wpsynth.library.build import expand_library

    src = PROBLEMS / "tulip" / "library.toml"
    robot = (src.parent / "robot.toml").as_posix()
    text = src.read_text().replace('robot = "robot.toml"', f'robot = "{robot}"')
    f = tmp_path / "library.toml"
    for old, new, field in (
        ("track_width = 0.16", "track_width = 1.5", "track_width"),
        ("clearance = 0.03", "clearence = 0.03", "clearence"),
        ("force = 1e-7", "forces = 1e-7", "weights.forces"),
        ("step_lengths = [-0.15,", "step_lengths = [0.0,", r"step_lengths\[1\]"),  # sorted
        ("step_lengths = [-0.15,", "step_lengths = [-2.5,", r"step_lengths\[0\]"),
        ("yaws = [10.0, 20.0, 30.0]", "yaws = [10.0, 50.0]", r"turning.yaws\[1\]"),
        ("degree = 9", "degree = 5", "phases.zmp_shift.degree"),
        ("side_steps = [0.05]", "side_steps = [0.05]\nside_step = 1", "turning.side_step"),
    ):
        assert old in text, old
        f.write_text(text.replace(old, new, 1))
        with pytest.raises(SpecError, match=field) as err:
            expand_library(f)
        assert str(err.value).startswith(f"{f}: ") and "\n" not in str(err.value)
